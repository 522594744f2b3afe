//! Studies: fixed experiments that run several scenes and write one report
//! (`ballast study NAME`).

pub mod charts;
pub mod fidelity;
pub mod metrics;
mod report;
pub mod shapes;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::run::estimate::{Estimate, Machine};
use crate::run::Progress;
pub use metrics::GradationResult;
pub use shapes::{Gradation, GradationRun, Setup, GRADATIONS};

/// Options of `ballast study shapes`.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeStudy {
    /// Output folder: one folder per gradation, the report beside them.
    pub out: PathBuf,
    /// Share of the thesis' 4300 particles, (0, 1].
    pub scale: f64,
    /// Gradations to run, by name (all four when empty).
    pub only: Vec<String>,
    /// Continue a study that was cut off in `out` (finished stages are kept,
    /// the one cut off goes on from its last checkpoint); without it, a
    /// folder that holds results is refused rather than written over.
    pub resume: bool,
    /// Only write the report of the stages finished in `out`, running
    /// nothing: a study of days can be read while it runs, or after it
    /// stopped, without cutting it off.
    pub report_only: bool,
}

/// Runs the shape study and writes its report (with `report_only`, only
/// writes the report of what `out` holds); returns what each gradation gave.
/// A study cut off by Ctrl-C still writes the report of the stages that
/// finished before it says where it stopped.
pub fn shapes(
    study: &ShapeStudy,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Vec<GradationResult>, String> {
    let setup = Setup::at(study.scale)?;
    let chosen = chosen(&study.only)?;
    let runs: Vec<GradationRun> = chosen
        .iter()
        .map(|g| GradationRun {
            gradation: **g,
            dir: study.out.join(g.name),
        })
        .collect();
    if study.report_only {
        return report_finished(study, &setup, &runs);
    }
    if !study.resume {
        let found: Vec<PathBuf> = chosen
            .iter()
            .flat_map(|g| shapes::earlier_results(&study.out.join(g.name)))
            .collect();
        if let Some(first) = found.first() {
            return Err(format!(
                "{} already holds results of a study run ({} stage folders, e.g. {}); continue it \
                 with --resume, or run into another --out",
                study.out.display(),
                found.len(),
                first.display()
            ));
        }
    }
    std::fs::create_dir_all(&study.out)
        .map_err(|e| format!("cannot create {}: {e}", study.out.display()))?;
    let mut ran = 0;
    let mut cut_off = None;
    for r in &runs {
        ran += 1;
        let done =
            shapes::run_gradation(&r.gradation, &setup, &r.dir, study.resume, stop, progress);
        if let Err(why) = done {
            // only an interrupted run vouches for what it leaves: the stages
            // before it were run or checked against this study's scenes
            if !stop.load(Ordering::Relaxed) {
                return Err(why);
            }
            cut_off = Some(why);
            break;
        }
    }
    let mut results = Vec::new();
    for run in &runs[..ran] {
        results.extend(GradationResult::read(run, &setup)?);
    }
    if !results.is_empty() {
        report::write(&study.out, &setup, study.scale, &results)?;
    }
    match cut_off {
        None => Ok(results),
        Some(why) if results.is_empty() => Err(why),
        Some(why) => Err(format!(
            "{why}\nthe report in {} gives the stages that finished",
            study.out.display()
        )),
    }
}

/// The gradations `--only` names (all four when none).
fn chosen(only: &[String]) -> Result<Vec<&'static Gradation>, String> {
    match only {
        [] => Ok(GRADATIONS.iter().collect()),
        names => names
            .iter()
            .map(|n| {
                GRADATIONS.iter().find(|g| g.name == n).ok_or_else(|| {
                    let all: Vec<&str> = GRADATIONS.iter().map(|g| g.name).collect();
                    format!("--only {n}: no such gradation; allowed: {}", all.join(", "))
                })
            })
            .collect(),
    }
}

/// What the shape study will cost, running and writing nothing: each
/// chosen gradation's estimate, by name.
pub fn estimate_shapes(
    study: &ShapeStudy,
    machine: Machine,
) -> Result<Vec<(&'static str, Estimate)>, String> {
    let setup = Setup::at(study.scale)?;
    chosen(&study.only)?
        .into_iter()
        .map(|g| Ok((g.name, shapes::estimate(g, &setup, machine)?)))
        .collect()
}

/// Writes the report of the stages of `runs` that finished, each checked
/// against the scene the study gives it, and returns what they gave.
fn report_finished(
    study: &ShapeStudy,
    setup: &Setup,
    runs: &[GradationRun],
) -> Result<Vec<GradationResult>, String> {
    let mut results = Vec::new();
    for run in runs {
        shapes::check_finished(&run.gradation, setup, run)?;
        results.extend(GradationResult::read(run, setup)?);
    }
    if results.is_empty() {
        let names: Vec<&str> = runs.iter().map(|r| r.gradation.name).collect();
        return Err(format!(
            "{}: no stage of {} has finished yet, so there is nothing to report",
            study.out.display(),
            names.join(", ")
        ));
    }
    report::write(&study.out, setup, study.scale, &results)?;
    Ok(results)
}
