//! PNG charts of a study report (plotters, text in the font egui embeds, so
//! no system fonts are needed).

use std::ops::Range;
use std::path::Path;
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Chart size, pixels.
const SIZE: (u32, u32) = (900, 520);

/// Line colours, one per series in turn.
const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

static FONT: Once = Once::new();

/// Makes "sans-serif" plotters text use the embedded Ubuntu font (once per
/// process): charts and headless frames need no system fonts.
pub fn register_font() {
    FONT.call_once(|| {
        // the font is valid TrueType embedded at compile time; a failure here
        // would show as missing text, never as a wrong figure
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn error(path: &Path, e: impl std::fmt::Display) -> String {
    format!("cannot draw {}: {e}", path.display())
}

/// A row of [`ranges`]: its label, where it starts and, once known, where it ends.
pub type Span = (String, f64, Option<f64>);

/// A range between two values per row (as the thesis' figures 4.7–4.9 show
/// settled → compacted; a row whose end is not known yet shows its start),
/// with labelled vertical reference lines.
pub fn ranges(
    path: &Path,
    title: &str,
    x_desc: &str,
    rows: &[Span],
    references: &[(String, f64)],
) -> Result<(), String> {
    register_font();
    let values = rows
        .iter()
        .flat_map(|r| [Some(r.1), r.2])
        .flatten()
        .chain(references.iter().map(|r| r.1));
    let x = padded(values);
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(path, e))?;
    let n = rows.len() as f64;
    let labels: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(170)
        .build_cartesian_2d(x, -0.5..n - 0.5)
        .map_err(|e| error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_labels(rows.len().max(1))
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 16))
        .disable_y_mesh()
        .draw()
        .map_err(|e| error(path, e))?;
    for (i, (_, from, to)) in rows.iter().enumerate() {
        let y = i as f64;
        let colour = COLOURS[i % COLOURS.len()];
        if let Some(to) = *to {
            chart
                .draw_series([Rectangle::new(
                    [(from.min(to), y - 0.25), (from.max(to), y + 0.25)],
                    colour.mix(0.6).filled(),
                )])
                .map_err(|e| error(path, e))?;
        }
        let ends = [Some((*from, colour)), to.map(|to| (to, BLACK))];
        chart
            .draw_series(
                ends.into_iter()
                    .flatten()
                    .map(|(x, c)| Circle::new((x, y), 6, c.filled())),
            )
            .map_err(|e| error(path, e))?;
    }
    for (label, value) in references {
        chart
            .draw_series(LineSeries::new(
                [(*value, -0.5), (*value, n - 0.5)],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| error(path, e))?
            .label(label.as_str())
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    }
    if !references.is_empty() {
        legend(&mut chart).map_err(|e| error(path, e))?;
    }
    root.present().map_err(|e| error(path, e))
}

/// Lines of (x, y) points, one series per label.
pub fn lines(
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    register_font();
    let points = || series.iter().flat_map(|s| s.1.iter());
    let x = padded(points().map(|p| p.0));
    let y = padded(points().map(|p| p.1));
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(x, y)
        .map_err(|e| error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| error(path, e))?;
    for (i, (label, points)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(|e| error(path, e))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    legend(&mut chart).map_err(|e| error(path, e))?;
    root.present().map_err(|e| error(path, e))
}

/// A chart on a bitmap with f64 axes.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// The span of `values` with 5 % room either side (5 % of the value, at
/// least 0.5, when they are all equal; a unit span when there are none).
fn padded(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        (0.05 * lo.abs()).max(0.5)
    };
    lo - pad..hi + pad
}

#[cfg(test)]
mod tests {
    use super::padded;

    #[test]
    fn a_span_has_room_in_proportion_to_its_values() {
        let spread = padded([1.0, 3.0].into_iter());
        assert!((spread.start - 0.9).abs() < 1e-12 && (spread.end - 3.1).abs() < 1e-12);
        // one value (a single gradation's contacts): 5 % of it, not ±0.5
        let one = padded([10_000.0].into_iter());
        assert!((one.start - 9_500.0).abs() < 1e-9 && (one.end - 10_500.0).abs() < 1e-9);
        assert_eq!(padded([0.0].into_iter()), -0.5..0.5);
        assert_eq!(padded([f64::NAN].into_iter()), 0.0..1.0);
    }
}
