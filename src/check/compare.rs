//! Compares a CSV output with its baseline: bitwise by default, or within the
//! absolute/relative tolerance a baseline declares for a column.

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::{Deserialize, Serialize};

/// A column's allowed deviation: |now − baseline| ≤ abs + rel·|baseline|.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Absolute part.
    #[serde(default)]
    pub abs: f64,
    /// Relative part.
    #[serde(default)]
    pub rel: f64,
}

/// The first value that differs beyond its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstDifference {
    /// Data row (0-based, header excluded).
    pub row: usize,
    /// Column name.
    pub column: String,
    /// The row's `step` value.
    pub step: String,
    /// The row's `id` value (body), where the table has one.
    pub body: Option<String>,
    /// Baseline value, as written.
    pub baseline: String,
    /// New value, as written.
    pub now: String,
}

/// Largest deviation seen in one column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deviation {
    /// Values beyond tolerance.
    pub count: usize,
    /// Largest |now − baseline|.
    pub abs: f64,
    /// Largest |now − baseline| / |baseline|.
    pub rel: f64,
    /// Step of the largest absolute deviation.
    pub step: String,
}

/// Outcome of comparing one table.
#[derive(Debug, Clone, PartialEq)]
pub enum TableDiff {
    /// Every value within tolerance (bitwise where none is declared).
    Same,
    /// The tables do not have the same shape.
    Shape(String),
    /// Values differ.
    Values {
        /// The first one.
        first: FirstDifference,
        /// Per column that differs.
        columns: BTreeMap<String, Deviation>,
    },
}

/// Compares CSV text `now` with `baseline`, using `tolerances` per column.
pub fn compare(baseline: &str, now: &str, tolerances: &BTreeMap<String, Tolerance>) -> TableDiff {
    let mut b_lines = baseline.lines();
    let mut n_lines = now.lines();
    let (bh, nh) = (b_lines.next().unwrap_or(""), n_lines.next().unwrap_or(""));
    if bh != nh {
        return TableDiff::Shape(format!("columns differ: baseline [{bh}], now [{nh}]"));
    }
    let header: Vec<&str> = bh.split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name);
    let (step_col, id_col) = (col("step"), col("id"));
    let (b_rows, n_rows): (Vec<&str>, Vec<&str>) = (b_lines.collect(), n_lines.collect());
    if b_rows.len() != n_rows.len() {
        return TableDiff::Shape(format!(
            "{} rows in the baseline, {} now",
            b_rows.len(),
            n_rows.len()
        ));
    }
    let mut first = None;
    let mut columns: BTreeMap<String, Deviation> = BTreeMap::new();
    for (r, (br, nr)) in b_rows.iter().zip(&n_rows).enumerate() {
        if br == nr {
            continue;
        }
        let (bv, nv): (Vec<&str>, Vec<&str>) = (br.split(',').collect(), nr.split(',').collect());
        if bv.len() != header.len() || nv.len() != header.len() {
            return TableDiff::Shape(format!(
                "row {} has {} values in the baseline, {} now, for {} columns",
                r + 1,
                bv.len(),
                nv.len(),
                header.len()
            ));
        }
        for (c, name) in header.iter().enumerate() {
            if bv[c] == nv[c] {
                continue;
            }
            let (x, y) = (bv[c].parse::<f64>().ok(), nv[c].parse::<f64>().ok());
            let (abs, rel) = match (x, y) {
                (Some(x), Some(y)) => ((y - x).abs(), (y - x).abs() / x.abs()),
                _ => (f64::INFINITY, f64::INFINITY),
            };
            if let (Some(t), Some(x)) = (tolerances.get(*name), x) {
                if abs <= t.abs + t.rel * x.abs() {
                    continue;
                }
            }
            let step = step_col.map(|s| bv[s].to_string()).unwrap_or_default();
            first.get_or_insert_with(|| FirstDifference {
                row: r,
                column: name.to_string(),
                step: step.clone(),
                body: id_col.map(|i| bv[i].to_string()),
                baseline: bv[c].to_string(),
                now: nv[c].to_string(),
            });
            let d = columns.entry(name.to_string()).or_default();
            d.count += 1;
            if abs > d.abs || d.count == 1 {
                d.abs = abs;
                d.step = step;
            }
            d.rel = d.rel.max(rel);
        }
    }
    match first {
        None => TableDiff::Same,
        Some(first) => TableDiff::Values { first, columns },
    }
}

impl TableDiff {
    /// A short report: the first difference and the largest deviation per column.
    pub fn report(&self, table: &str) -> String {
        match self {
            TableDiff::Same => format!("{table}: same"),
            TableDiff::Shape(why) => format!("{table}: {why}"),
            TableDiff::Values { first, columns } => {
                let mut s = format!(
                    "{table}: first difference at step {}{}, column {}: baseline {}, now {}\n",
                    first.step,
                    first
                        .body
                        .as_ref()
                        .map(|b| format!(", body {b}"))
                        .unwrap_or_default(),
                    first.column,
                    first.baseline,
                    first.now
                );
                writeln!(
                    s,
                    "  {:<20} {:>8} {:>14} {:>14} {:>10}",
                    "column", "values", "largest abs", "largest rel", "at step"
                )
                .unwrap();
                for (name, d) in columns {
                    writeln!(
                        s,
                        "  {:<20} {:>8} {:>14.4e} {:>14.4e} {:>10}",
                        name, d.count, d.abs, d.rel, d.step
                    )
                    .unwrap();
                }
                s.pop();
                s
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "step,id,x,y\n0,0,1.5,2\n0,1,3,4\n10,0,1.25,2\n10,1,3,4.5\n";

    #[test]
    fn finds_the_first_difference_with_step_and_body() {
        let now = BASE.replace("10,1,3,4.5", "10,1,3,4.6");
        let d = compare(BASE, &now, &BTreeMap::new());
        let TableDiff::Values { first, columns } = &d else {
            panic!("{d:?}")
        };
        assert_eq!(
            (
                first.step.as_str(),
                first.body.as_deref(),
                first.column.as_str()
            ),
            ("10", Some("1"), "y")
        );
        assert!((columns["y"].abs - 0.1).abs() < 1e-12);
        assert!(d
            .report("t.csv")
            .contains("first difference at step 10, body 1, column y"));
        assert_eq!(compare(BASE, BASE, &BTreeMap::new()), TableDiff::Same);
    }

    #[test]
    fn tolerances_let_small_changes_pass() {
        let now = BASE.replace("10,1,3,4.5", "10,1,3,4.5001");
        let mut tol = BTreeMap::new();
        tol.insert(
            "y".to_string(),
            Tolerance {
                abs: 0.0,
                rel: 1e-4,
            },
        );
        assert_eq!(compare(BASE, &now, &tol), TableDiff::Same);
        let far = BASE.replace("10,1,3,4.5", "10,1,3,4.51");
        assert!(matches!(
            compare(BASE, &far, &tol),
            TableDiff::Values { .. }
        ));
        let short = BASE.replace("10,1,3,4.5\n", "");
        assert!(matches!(compare(BASE, &short, &tol), TableDiff::Shape(_)));
    }
}
