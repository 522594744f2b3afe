//! Text and colour bars drawn onto a finished frame's pixels (headless
//! frames carry their legend; the app draws its own in egui).

use ballast::view::colour::ramp;
use ballast::view::{Frame, Legend};
use plotters::prelude::*;

/// Width of a colour bar, pixels.
const BAR: u32 = 16;
/// Height of the bar as a share of the frame height.
const BAR_SHARE: f64 = 0.4;

/// Draws the simulated time, and each legend the frame has, onto `rgb`
/// (3 bytes a pixel, `size` pixels).
pub fn draw(rgb: &mut [u8], size: (u32, u32), frame: &Frame) -> Result<(), String> {
    ballast::study::charts::register_font();
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    let font_size = (size.1 / 40).clamp(10, 28) as f64;
    let style = ("sans-serif", font_size).into_font().color(&WHITE);
    root.draw(&Text::new(
        format!("t = {:.4} s", frame.time),
        (10, 10),
        style.clone(),
    ))
    .map_err(|e| e.to_string())?;
    let legends: Vec<&Legend> = [&frame.sphere_legend, &frame.chain_legend]
        .into_iter()
        .flatten()
        .collect();
    let bar_height = (BAR_SHARE * size.1 as f64) as i32;
    for (k, legend) in legends.iter().enumerate() {
        let x = size.0 as i32 - (k as i32 + 1) * (BAR as i32 + 6 * font_size as i32);
        let top = (size.1 as i32 - bar_height) / 2;
        for dy in 0..bar_height {
            let c = ramp(1.0 - dy as f32 / (bar_height - 1).max(1) as f32);
            let colour = RGBColor(
                (c[0] * 255.0) as u8,
                (c[1] * 255.0) as u8,
                (c[2] * 255.0) as u8,
            );
            root.draw(&Rectangle::new(
                [(x, top + dy), (x + BAR as i32, top + dy + 1)],
                colour.filled(),
            ))
            .map_err(|e| e.to_string())?;
        }
        let label = |v: f64| format!("{} {}", short(v), legend.unit);
        root.draw(&Text::new(
            label(legend.max),
            (x, top - 2 * font_size as i32),
            style.clone(),
        ))
        .map_err(|e| e.to_string())?;
        root.draw(&Text::new(
            label(legend.min),
            (x, top + bar_height + 4),
            style.clone(),
        ))
        .map_err(|e| e.to_string())?;
        root.draw(&Text::new(
            legend.quantity.clone(),
            (x, top - 3 * font_size as i32 - 4),
            style.clone(),
        ))
        .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A legend value in three significant figures.
fn short(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if (1e-2..1e4).contains(&v.abs()) {
        format!("{v:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v:.2e}")
    }
}
