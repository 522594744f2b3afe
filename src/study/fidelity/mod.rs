//! `ballast study fidelity`: what each way of making a tamping run cheaper
//! costs in accuracy. Each level of a ladder changes one knob of a reference
//! tamping scene (stone shape, stiffness, time step, contact law, skin); every
//! level runs all of the scene's stages as an ordinary scene in its own
//! folder, and the report sets each one's wall time against its error on
//! what an engineer reads from the tamping, beside the reference's own
//! seed-to-seed scatter.

pub mod levels;
pub mod reading;
mod report;
mod results;
pub mod retime;
mod scenes;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::run::estimate::Machine;
use crate::run::{self, checkpoint, Outcome, Progress, RunOptions, CHECKPOINT};
use crate::scene::SceneSource;
use crate::tamping::span::Span;
pub use levels::{Level, LADDER};
pub use results::{LevelResult, RunResult};
pub use scenes::{Reference, StudyRun};

/// The example scene the study takes when none is given.
pub const DEFAULT_SCENE: &str = "half_track_stones";

/// Options of `ballast study fidelity`.
#[derive(Debug, Clone, PartialEq)]
pub struct FidelityStudy {
    /// The reference tamping scene (its stages end with a tamping stage).
    pub source: SceneSource,
    /// Share of the reference's stones, (0, 1]: they grow by its inverse
    /// cube root, so the bed keeps its depth.
    pub scale: f64,
    /// Levels by name (all when empty); the reference always runs.
    pub levels: Vec<String>,
    /// Fills of the reference (its scatter), ≥ 1.
    pub seeds: usize,
    /// Output folder: a folder per level, the report beside them.
    pub out: PathBuf,
    /// Continue a study cut off in `out`.
    pub resume: bool,
    /// Only write the report of what `out` holds, running nothing.
    pub report_only: bool,
}

/// Runs the study (or, with `report_only`, reads it) and writes the report;
/// returns what each run gave. A study cut off by Ctrl-C writes the report
/// of the runs that finished before it says where it stopped.
pub fn fidelity(
    study: &FidelityStudy,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Vec<RunResult>, String> {
    let (reference, runs) = planned(study)?;
    if !study.report_only {
        if !study.resume {
            if let Some(first) = runs.iter().find(|r| r.dir.exists()) {
                return Err(format!(
                    "{} already holds a study's runs (e.g. {}); continue it with --resume, or run \
                     into another --out",
                    study.out.display(),
                    first.dir.display()
                ));
            }
        }
        let cut_off = run_all(&reference, &runs, &study.out, stop, progress)?;
        let results = report::write(&study.out, &reference, &shown(&reference, &runs, study)?)?;
        return match cut_off {
            None => Ok(results),
            Some(why) => Err(format!(
                "{why}\nthe report in {} gives the runs that finished",
                study.out.display()
            )),
        };
    }
    let results = report::write(&study.out, &reference, &shown(&reference, &runs, study)?)?;
    match results.iter().any(|r| r.finished().is_some()) {
        true => Ok(results),
        false => Err(format!(
            "{}: no run of the study has finished yet, so there is nothing to report",
            study.out.display()
        )),
    }
}

/// Times every finished run of the study in `study.out` again, one after
/// another in this call ([`retime`]), and writes the report, whose
/// speed-ups are then of these samples; returns how many runs it timed and
/// what each run gave. Runs nothing else: a study still running elsewhere
/// should be paused while this times.
pub fn retimed(
    study: &FidelityStudy,
    stop: &AtomicBool,
) -> Result<(usize, Vec<RunResult>), String> {
    let (reference, runs) = planned(study)?;
    let shown = shown(&reference, &runs, study)?;
    let results: Vec<RunResult> = shown
        .iter()
        .map(|r| RunResult::read(r, &reference))
        .collect::<Result<_, _>>()?;
    if results.iter().all(|r| r.finished().is_none()) {
        return Err(format!(
            "{}: no run of the study has finished yet, so there is nothing to time",
            study.out.display()
        ));
    }
    let timed = retime::retime(&results, stop, Machine::cached())?;
    Ok((timed, report::write(&study.out, &reference, &shown)?))
}

/// The study's reference and its runs.
fn planned(study: &FidelityStudy) -> Result<(Reference, Vec<StudyRun>), String> {
    let reference = Reference::of(&study.source, study.scale)?;
    let levels = levels::chosen(&study.levels)?;
    let runs = scenes::plan(&reference, &levels, study.seeds, &study.out)?;
    Ok((reference, runs))
}

/// The runs the report shows, in the ladder's order: those planned, and
/// every other level's run that `out` holds from a call with other
/// `--levels` or `--seeds`, so that no run is lost from the report.
fn shown(
    reference: &Reference,
    runs: &[StudyRun],
    study: &FidelityStudy,
) -> Result<Vec<StudyRun>, String> {
    let mut every = levels::chosen(&[])?;
    every.extend(levels::combined_in(&study.out));
    let seeds_held = (1..)
        .take_while(|k| study.out.join(format!("reference_seed{}", k + 1)).exists())
        .count();
    let all = scenes::plan(
        reference,
        &every,
        study.seeds.max(1 + seeds_held),
        &study.out,
    )?;
    let planned = |r: &StudyRun| runs.iter().any(|p| p.name == r.name);
    let mut shown: Vec<StudyRun> = all
        .into_iter()
        .filter(|r| planned(r) || r.dir.exists())
        .collect();
    // a combined level named now that has no folder yet
    let unlisted: Vec<StudyRun> = runs
        .iter()
        .filter(|r| !shown.iter().any(|s| s.name == r.name))
        .cloned()
        .collect();
    shown.extend(unlisted);
    Ok(shown)
}

/// Runs every level that has not finished; returns why it stopped early,
/// when Ctrl-C stopped it.
fn run_all(
    reference: &Reference,
    runs: &[StudyRun],
    out: &Path,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Option<String>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let machine = Machine::cached();
    for run in runs {
        if run.finished() || run.failed().is_some() || run.not_applicable.is_some() {
            continue;
        }
        match run_level(reference, run, out, machine, stop, progress) {
            Ok(()) => {}
            Err(why) if stop.load(Ordering::Relaxed) => return Ok(Some(why)),
            // a level that cannot run (unstable at its time step, a fill
            // that cannot place its bodies) is a finding, not the study's end
            Err(why) => scenes::record_failure(run, &why)?,
        }
    }
    Ok(None)
}

/// Name of the history of the stages before the sleeper is laid.
pub const BED_HISTORY: &str = "history_bed.csv";

/// Runs all stages of one level into its folder, going on from where it
/// was cut off: first the stages up to the bed the sleeper is laid on, then,
/// with the sleeper laid on that bed, the rest from its checkpoint.
fn run_level(
    reference: &Reference,
    run: &StudyRun,
    out: &Path,
    machine: Machine,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<(), String> {
    let stages = &reference.scene.stages;
    let fail = |e: String| format!("{}: {e}", run.name);
    let history = run.dir.join("history.csv");
    let cut_off = run.dir.join(CHECKPOINT);
    let Some(bed) = scenes::bed_stage(&reference.scene) else {
        let loaded = scenes::write(reference, run, out, machine, (None, true))?;
        let options = RunOptions {
            resume: cut_off.exists().then_some(cut_off),
            overwrite: true,
            ..RunOptions::whole(run.dir.clone())
        };
        return finish(
            run::run(&loaded, &options, stop, progress).map_err(|e| fail(e.to_string()))?,
        )
        .map_err(fail);
    };
    let bed_checkpoint = run
        .dir
        .join(format!("{:02}_{}.ckpt", bed + 1, stages[bed].name));
    let bed_history = run.dir.join(BED_HISTORY);
    if !bed_checkpoint.exists() {
        let loaded = scenes::write(reference, run, out, machine, (None, true))?;
        let options = RunOptions {
            resume: cut_off.exists().then_some(cut_off.clone()),
            stage: Some(stages[bed].name.clone()),
            overwrite: true,
            ..RunOptions::whole(run.dir.clone())
        };
        finish(run::run(&loaded, &options, stop, progress).map_err(|e| fail(e.to_string()))?)
            .map_err(fail)?;
    }
    if !bed_history.exists() {
        std::fs::rename(&history, &bed_history)
            .map_err(|e| fail(format!("{}: {e}", history.display())))?;
    }
    let world = checkpoint::read(&bed_checkpoint)
        .map_err(|e| fail(format!("{}: {e}", bed_checkpoint.display())))?
        .world;
    let begun = history.exists() && saved_after(&cut_off, world.steps())?;
    let loaded = scenes::write(reference, run, out, machine, (Some(&world), begun))?;
    let options = RunOptions {
        resume: begun.then_some(cut_off),
        from: (!begun).then_some(bed_checkpoint),
        overwrite: true,
        ..RunOptions::whole(run.dir.clone())
    };
    finish(run::run(&loaded, &options, stop, progress).map_err(|e| fail(e.to_string()))?)
        .map_err(fail)
}

/// Whether the checkpoint at `path` holds a state after step `bed`: the
/// rest of a level has begun once it has saved a state of its own, and until
/// then the folder's checkpoint is the last state of the bed's run (a study
/// cut off between the two starts the rest again from the bed).
fn saved_after(path: &Path, bed: u64) -> Result<bool, String> {
    if !path.exists() {
        return Ok(false);
    }
    let saved = checkpoint::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(saved.world.steps() > bed)
}

/// A run's end as the study sees it: interrupted, or done.
fn finish(summary: run::Summary) -> Result<(), String> {
    match summary.outcome {
        Outcome::Interrupted => Err(format!(
            "interrupted; the state is in {}: continue with the same options and --resume",
            summary.checkpoint.display()
        )),
        _ => Ok(()),
    }
}

/// What the study will cost, said without running or writing anything:
/// each run's estimate and the sum.
pub fn estimate(study: &FidelityStudy, machine: Machine) -> Result<StudyEstimate, String> {
    let (reference, runs) = planned(study)?;
    let mut estimates = Vec::new();
    for run in &runs {
        if let Some(why) = &run.not_applicable {
            estimates.push((run.name.clone(), Err(why.clone())));
            continue;
        }
        // a level whose scene cannot be built is a finding of the estimate, as of the study
        let options = RunOptions::whole(run.dir.clone());
        let e = reference.level_scene(run).and_then(|loaded| {
            run::estimate_run(&loaded, &options, machine).map_err(|e| e.to_string())
        });
        estimates.push((run.name.clone(), e));
    }
    let sum = |f: fn(&Span) -> f64| {
        estimates
            .iter()
            .filter_map(|(_, e)| e.as_ref().ok())
            .map(|e| f(&e.total))
            .sum::<f64>()
    };
    Ok(StudyEstimate {
        total: Span {
            low: sum(|s| s.low),
            likely: sum(|s| s.likely),
            high: sum(|s| s.high),
        },
        runs: estimates,
    })
}

/// What a study will cost.
#[derive(Debug, Clone)]
pub struct StudyEstimate {
    /// Each run by name: its estimate, or why the level does not apply or
    /// cannot be built.
    pub runs: Vec<(String, Result<run::estimate::Estimate, String>)>,
    /// Wall-clock seconds of the whole study.
    pub total: Span,
}
