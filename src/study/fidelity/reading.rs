//! What an engineer reads from one tamping run, taken from its `history.csv`:
//! the bed's solid fraction and coordination in the measurement spheres, the
//! sleeper's rise and the tines' forces and work.

use std::path::Path;

use crate::io::csv::ReadTable;
use crate::study::metrics::moving_average;

/// The metrics of one run, in [`METRICS`] order.
pub type Values = [f64; METRICS.len()];

/// One metric: its `fidelity.csv` key, its name in the report and its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// Column name.
    pub key: &'static str,
    /// Name in the report.
    pub label: &'static str,
    /// Unit as shown (after `shown`).
    pub unit: &'static str,
    /// Factor from SI to the unit shown.
    pub shown: f64,
}

const fn metric(key: &'static str, label: &'static str, unit: &'static str, shown: f64) -> Metric {
    Metric {
        key,
        label,
        unit,
        shown,
    }
}

/// What the study compares, in order.
pub const METRICS: [Metric; 10] = [
    metric(
        "settled_solid_fraction",
        "settled solid fraction",
        "%",
        100.0,
    ),
    metric(
        "sleeper_gain",
        "solid-fraction gain under the sleeper",
        "points",
        100.0,
    ),
    metric(
        "crib_gain",
        "solid-fraction gain in the crib",
        "points",
        100.0,
    ),
    metric(
        "coordination_before",
        "coordination before tamping",
        "",
        1.0,
    ),
    metric("coordination_dip", "coordination at its dip", "", 1.0),
    metric("coordination_after", "coordination after tamping", "", 1.0),
    metric("sleeper_rise", "sleeper rise retained", "mm", 1e3),
    metric("tine_work", "tine work", "J", 1.0),
    metric("peak_tine_force", "peak tine force", "N", 1.0),
    metric("mean_tine_force", "mean tine force", "N", 1.0),
];

/// What one run read.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The metrics, in [`METRICS`] order.
    pub values: Values,
    /// Mean tine force magnitude against time since the tamping stage began,
    /// averaged over one vibration period: (s, N).
    pub tine_force: Vec<(f64, f64)>,
}

/// Where the measurement spheres are: under the sleeper or not, in history order.
pub type UnderSleeper = [bool];

/// Where a run's rows are: the settled bed's (the end of stage `stage` in
/// the history at `path`), and the tamping's, stage `tamp` in the history
/// `tamping` with the stage before it.
#[derive(Debug, Clone, Copy)]
pub struct Histories<'a> {
    /// History holding the settled bed.
    pub bed: &'a Path,
    /// The stage whose end is the settled bed (0-based).
    pub bed_stage: usize,
    /// History holding the tamping and the stage before it.
    pub tamping: &'a Path,
    /// The tamping stage (0-based).
    pub tamp: usize,
}

/// Reads the histories of a run whose tamping vibrates at `frequency` Hz;
/// `under` says which measurement spheres lie under the sleeper.
pub fn read(histories: Histories, frequency: f64, under: &UnderSleeper) -> Result<Reading, String> {
    let Histories {
        bed,
        bed_stage,
        tamping: path,
        tamp,
    } = histories;
    let settled = settled_solid_fraction(bed, bed_stage, under.len())?;
    let table = ReadTable::read(path)?;
    let at = |name: &str| table.column(name);
    let (time, stage, sleeper) = (at("time")?, at("stage")?, at("sleeper_z")?);
    let solid: Vec<usize> = (0..under.len())
        .map(|i| at(&format!("m{i}_solid_fraction")))
        .collect::<Result<_, _>>()?;
    let coordination: Vec<usize> = (0..under.len())
        .map(|i| at(&format!("m{i}_coordination")))
        .collect::<Result<_, _>>()?;
    let tines = tine_columns(&table)?;
    let value = |row: usize, c: usize| table.number(row, c);
    let stage_of = |row: usize| value(row, stage).map(|s| s as usize);
    let rows = 0..table.len();
    let before = rows.clone().rfind(|&r| stage_of(r) < Some(tamp));
    let tamping: Vec<usize> = rows.filter(|&r| stage_of(r) == Some(tamp)).collect();
    let (Some(before), Some(&after)) = (before, tamping.last()) else {
        return Err(format!(
            "{}: no rows of the stage before the tamping, or of the tamping",
            path.display()
        ));
    };
    let mean_of = |row: usize, columns: &[usize], keep: &dyn Fn(usize) -> bool| {
        let v: Vec<f64> = columns
            .iter()
            .enumerate()
            .filter(|(i, _)| keep(*i))
            .filter_map(|(_, &c)| value(row, c))
            .collect();
        mean(&v)
    };
    let all = |_: usize| true;
    let gain =
        |keep: &dyn Fn(usize) -> bool| mean_of(after, &solid, keep) - mean_of(before, &solid, keep);
    let start_time = value(before, time).unwrap_or(0.0);
    let spacing = match tamping.as_slice() {
        [a, b, ..] => value(*b, time).unwrap_or(0.0) - value(*a, time).unwrap_or(0.0),
        _ => 0.0,
    };
    let half = match spacing > 0.0 {
        true => ((0.5 / frequency) / spacing).round() as usize,
        false => 0,
    };
    let coordination_history: Vec<f64> = tamping
        .iter()
        .map(|&r| mean_of(r, &coordination, &all))
        .collect();
    let coordination_dip = moving_average(&coordination_history, half)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let force_rows: Vec<(f64, f64)> = tamping
        .iter()
        .filter_map(|&r| {
            let forces: Vec<f64> = tines.iter().filter_map(|t| value(r, t.f)).collect();
            (!forces.is_empty())
                .then(|| (value(r, time).unwrap_or(0.0) - start_time, mean(&forces)))
        })
        .collect();
    let raw: Vec<f64> = force_rows.iter().map(|p| p.1).collect();
    let averaged = moving_average(&raw, half);
    let tine_force: Vec<(f64, f64)> = force_rows.iter().map(|p| p.0).zip(averaged).collect();
    let sleeper_rise =
        value(after, sleeper).unwrap_or(f64::NAN) - value(before, sleeper).unwrap_or(f64::NAN);
    let values = [
        settled,
        gain(&|i| under[i]),
        gain(&|i| !under[i]),
        mean_of(before, &coordination, &all),
        coordination_dip,
        mean_of(after, &coordination, &all),
        sleeper_rise,
        work(&table, &tamping, &tines),
        tine_force.iter().map(|p| p.1).fold(f64::NAN, f64::max),
        mean(&raw),
    ];
    Ok(Reading { values, tine_force })
}

/// Mean solid fraction of the `spheres` measurement spheres at the last row
/// of stage `stage` in the history at `path`.
fn settled_solid_fraction(path: &Path, stage: usize, spheres: usize) -> Result<f64, String> {
    let table = ReadTable::read(path)?;
    let stage_column = table.column("stage")?;
    let columns: Vec<usize> = (0..spheres)
        .map(|i| table.column(&format!("m{i}_solid_fraction")))
        .collect::<Result<_, _>>()?;
    let row = (0..table.len())
        .rfind(|&r| table.number(r, stage_column) == Some(stage as f64))
        .ok_or_else(|| format!("{}: no rows of stage {}", path.display(), stage + 1))?;
    let v: Vec<f64> = columns
        .iter()
        .filter_map(|&c| table.number(row, c))
        .collect();
    Ok(mean(&v))
}

/// A tine's columns in a history.
struct TineColumns {
    position: [usize; 3],
    force: [usize; 3],
    f: usize,
}

fn tine_columns(table: &ReadTable) -> Result<Vec<TineColumns>, String> {
    let mut tines = Vec::new();
    while let Ok(f) = table.column(&format!("tine{}_f", tines.len())) {
        let i = tines.len();
        let c = |name: &str| table.column(&format!("tine{i}_{name}"));
        tines.push(TineColumns {
            position: [c("x")?, c("y")?, c("z")?],
            force: [c("fx")?, c("fy")?, c("fz")?],
            f,
        });
    }
    match tines.is_empty() {
        true => Err("the history has no tine columns: a tamping scene is needed".into()),
        false => Ok(tines),
    }
}

/// Work the tines do on the ballast over `rows`, J: −∫ F · dx, F the force
/// the ballast puts on a tine, by the trapezoid rule between successive rows
/// where the tine is in.
fn work(table: &ReadTable, rows: &[usize], tines: &[TineColumns]) -> f64 {
    let vector = |row: usize, c: [usize; 3]| -> Option<[f64; 3]> {
        Some([
            table.number(row, c[0])?,
            table.number(row, c[1])?,
            table.number(row, c[2])?,
        ])
    };
    let mut total = 0.0;
    for t in tines {
        for pair in rows.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (Some(xa), Some(xb), Some(fa), Some(fb)) = (
                vector(a, t.position),
                vector(b, t.position),
                vector(a, t.force),
                vector(b, t.force),
            ) else {
                continue;
            };
            total -= (0..3)
                .map(|k| 0.5 * (fa[k] + fb[k]) * (xb[k] - xa[k]))
                .sum::<f64>();
        }
    }
    total
}

/// Mean of `v`; NaN when empty.
pub fn mean(v: &[f64]) -> f64 {
    match v.is_empty() {
        true => f64::NAN,
        false => v.iter().sum::<f64>() / v.len() as f64,
    }
}

/// Relative L2 distance of the history `a` from `reference`, over the times
/// both cover: ‖a − ref‖ / ‖ref‖, `a` interpolated linearly to the
/// reference's times.
pub fn l2_distance(a: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let (mut difference, mut norm) = (0.0, 0.0);
    for &(t, r) in reference {
        let Some(v) = interpolate(a, t) else {
            continue;
        };
        difference += (v - r).powi(2);
        norm += r * r;
    }
    match norm > 0.0 {
        true => (difference / norm).sqrt(),
        false => f64::NAN,
    }
}

/// The value of the history `h` (increasing times) at `t`, linear between
/// its samples; None outside them.
pub fn interpolate(h: &[(f64, f64)], t: f64) -> Option<f64> {
    let after = h.partition_point(|p| p.0 < t);
    match (after.checked_sub(1).and_then(|i| h.get(i)), h.get(after)) {
        (_, Some(b)) if b.0 == t => Some(b.1),
        (Some(a), Some(b)) => Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_of_a_history_from_itself_is_zero_and_scales_with_the_difference() {
        let reference: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64 * 0.01, 10.0 + i as f64))
            .collect();
        assert_eq!(l2_distance(&reference, &reference), 0.0);
        // 10 % larger everywhere, sampled at other times: 10 %
        let larger: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64 * 0.005, 1.1 * (10.0 + 100.0 * i as f64 * 0.005)))
            .collect();
        assert!((l2_distance(&larger, &reference) - 0.1).abs() < 1e-9);
    }

    #[test]
    fn interpolation_is_linear_inside_and_none_outside() {
        let h = [(0.0, 0.0), (1.0, 2.0), (3.0, 6.0)];
        assert_eq!(interpolate(&h, 0.5), Some(1.0));
        assert_eq!(interpolate(&h, 1.0), Some(2.0));
        assert_eq!(interpolate(&h, 2.0), Some(4.0));
        assert_eq!(interpolate(&h, 0.0), Some(0.0));
        assert_eq!(interpolate(&h, 3.5), None);
        assert_eq!(interpolate(&h, -1.0), None);
    }
}
