//! Studies: fixed experiments that run several scenes and write one report
//! (`ballast study NAME`).

pub mod charts;
pub mod metrics;
mod report;
pub mod shapes;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use crate::run::Progress;
pub use metrics::GradationResult;
pub use shapes::{Gradation, Setup, GRADATIONS};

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
}

/// Runs the shape study and writes its report; returns what each gradation gave.
pub fn shapes(
    study: &ShapeStudy,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Vec<GradationResult>, String> {
    let setup = Setup::at(study.scale)?;
    let chosen: Vec<&Gradation> = match study.only.as_slice() {
        [] => GRADATIONS.iter().collect(),
        names => names
            .iter()
            .map(|n| {
                GRADATIONS.iter().find(|g| g.name == n).ok_or_else(|| {
                    let all: Vec<&str> = GRADATIONS.iter().map(|g| g.name).collect();
                    format!("--only {n}: no such gradation; allowed: {}", all.join(", "))
                })
            })
            .collect::<Result<_, _>>()?,
    };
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
    let mut results = Vec::new();
    for g in chosen {
        let dir = study.out.join(g.name);
        let run = shapes::run_gradation(g, &setup, &dir, study.resume, stop, progress)?;
        results.push(GradationResult::read(&run, &setup)?);
    }
    report::write(&study.out, &setup, study.scale, &results)?;
    Ok(results)
}
