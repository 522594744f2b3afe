//! PNG charts of a study report (plotters, text in the font egui embeds, so
//! no system fonts are needed).

use std::ops::Range;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Chart size, pixels.
const SIZE: (u32, u32) = (900, 520);

/// Line colours, one per series in turn (matplotlib's ten, so a study of
/// many levels repeats them late).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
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

/// A labelled line of (x, y) points.
pub type Series = (String, Vec<(f64, f64)>);

/// How [`lines`] lays its series out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// All on one pair of axes, with a legend.
    Overlaid,
    /// One panel per series, stacked, on a shared x axis and each on its
    /// own y axis: a series hundreds of times smaller than another (spheres
    /// beside clumps at the tine) keeps its shape visible, which a shared y
    /// axis flattens to a line.
    Stacked,
}

/// Height of one panel of [`Layout::Stacked`], pixels.
const PANEL_HEIGHT: u32 = 300;
/// Height of the room for the title above the panels, pixels.
const TITLE_HEIGHT: u32 = 50;

/// Lines of (x, y) points, one series per label.
pub fn lines(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    series: &[Series],
    layout: Layout,
) -> Result<(), String> {
    register_font();
    let size = match layout {
        Layout::Overlaid => SIZE,
        Layout::Stacked => (
            SIZE.0,
            TITLE_HEIGHT + PANEL_HEIGHT * series.len().max(1) as u32,
        ),
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(path, e))?;
    let x = spread(series, |p| p.0);
    match layout {
        Layout::Overlaid => plot_lines(&root, (title, 24), axes, (x, series), (0, true)),
        Layout::Stacked => {
            let body = root
                .titled(title, ("sans-serif", 24))
                .map_err(|e| e.to_string())?;
            let areas = body.split_evenly((series.len().max(1), 1));
            areas
                .iter()
                .zip(series)
                .enumerate()
                .try_for_each(|(i, (area, one))| {
                    let one = std::slice::from_ref(one);
                    plot_lines(area, (&one[0].0, 18), axes, (x.clone(), one), (i, false))
                })
        }
    }
    .map_err(|e| error(path, e))?;
    root.present().map_err(|e| error(path, e))
}

/// Draws `series` on `area` over `x` under `caption` (text and size), colours from
/// the `first_colour`-th on, with a legend naming them when `with_legend`
/// (a panel's one series is named by its caption).
fn plot_lines(
    area: &DrawingArea<BitMapBackend, Shift>,
    (caption, caption_size): (&str, u32),
    (x_desc, y_desc): (&str, &str),
    (x, series): (Range<f64>, &[Series]),
    (first_colour, with_legend): (usize, bool),
) -> Result<(), String> {
    let y = spread(series, |p| p.1);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_size))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(x, y)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (label, points)) in series.iter().enumerate() {
        let colour = COLOURS[(first_colour + i) % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    if with_legend {
        legend(&mut chart)?;
    }
    Ok(())
}

/// A labelled point of [`error_against_time`]: level, wall seconds, error.
pub type Cost = (String, f64, f64);

/// Errors against wall time on log axes, one labelled point per level, the
/// Pareto front (no other level both faster and closer) joined by a line,
/// and the reference's scatter as a horizontal line where it is known.
/// Errors of exactly zero are drawn at `floor`, the axis' bottom.
pub fn error_against_time(
    path: &Path,
    title: &str,
    y_desc: &str,
    points: &[Cost],
    scatter: Option<f64>,
) -> Result<(), String> {
    register_font();
    let floor = points
        .iter()
        .map(|p| p.2)
        .chain(scatter)
        .filter(|e| *e > 0.0 && e.is_finite())
        .fold(f64::INFINITY, f64::min)
        .min(1.0)
        * 0.5;
    let shown: Vec<Cost> = points
        .iter()
        .filter(|p| p.1 > 0.0 && p.2.is_finite())
        .map(|(l, t, e)| (l.clone(), *t, e.max(floor)))
        .collect();
    let span = |values: Vec<f64>| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        match lo.is_finite() {
            true => lo / 1.5..hi * 1.5,
            false => 1.0..10.0,
        }
    };
    let x = span(shown.iter().map(|p| p.1).collect());
    let y = span(shown.iter().map(|p| p.2).chain(scatter).collect());
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(x.clone().log_scale(), y.log_scale())
        .map_err(|e| error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("wall time, s")
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| error(path, e))?;
    if let Some(s) = scatter.filter(|s| *s > 0.0) {
        chart
            .draw_series(LineSeries::new(
                [(x.start, s), (x.end, s)],
                BLACK.mix(0.5).stroke_width(1),
            ))
            .map_err(|e| error(path, e))?
            .label("reference's seed-to-seed scatter")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
    }
    let front = pareto_front(&shown);
    chart
        .draw_series(LineSeries::new(
            front.iter().map(|&i| (shown[i].1, shown[i].2)),
            COLOURS[3].stroke_width(2),
        ))
        .map_err(|e| error(path, e))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], COLOURS[3].stroke_width(2)));
    for (label, t, e) in &shown {
        chart
            .draw_series([Circle::new((*t, *e), 5, COLOURS[0].filled())])
            .map_err(|e| error(path, e))?;
        chart
            .draw_series([Text::new(label.clone(), (*t, *e), ("sans-serif", 14))])
            .map_err(|e| error(path, e))?;
    }
    legend(&mut chart).map_err(|e| error(path, e))?;
    root.present().map_err(|e| error(path, e))
}

/// Indices of the points no other point beats on both wall time and error
/// (the second and third fields), fastest first.
pub fn pareto_front(points: &[Cost]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].1.total_cmp(&points[b].1));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    // fastest first: a point is on the front when every faster one is further off
    for i in order {
        if points[i].2 < best {
            best = points[i].2;
            front.push(i);
        }
    }
    front
}

/// Draws the legend of `chart`'s labelled series, on linear or log axes.
fn legend<'a, 'b: 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// The [`padded`] span of one coordinate (`pick`) over all points of `series`.
fn spread(series: &[Series], pick: fn(&(f64, f64)) -> f64) -> Range<f64> {
    padded(series.iter().flat_map(|s| s.1.iter().map(pick)))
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
    use super::{padded, pareto_front};

    #[test]
    fn the_front_keeps_each_point_no_faster_one_beats() {
        let p = |t: f64, e: f64| (String::new(), t, e);
        // fast and rough, slower and closer, slower still but worse, slowest and exact
        let points = [p(10.0, 0.5), p(100.0, 0.1), p(200.0, 0.3), p(1000.0, 0.01)];
        assert_eq!(pareto_front(&points), vec![0, 1, 3]);
        assert!(pareto_front(&[]).is_empty());
    }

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
