//! The headless runner: builds (or resumes) a scene's world, steps it to the
//! end, writes outputs and checkpoints as it goes, and stops cleanly when asked
//! or when the physics blows up, saving the last good state either way.

pub mod checkpoint;
mod compat;
pub mod estimate;
pub mod history;
pub mod outputs;
pub mod progress;
mod runner;
pub mod staging;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use thiserror::Error;

use crate::dem::timers::PARTS;
use crate::dem::{DemError, World};
use crate::scene::model::OutputSpec;
use crate::scene::{LoadedScene, SceneError};
use crate::stages::{Stage, StageRecord};
use crate::tamping::{PhaseRecord, Tamping};
use checkpoint::CheckpointError;
use outputs::OutputError;
pub use progress::Progress;
use runner::Runner;

/// Name of the checkpoint a run keeps in its output folder.
pub const CHECKPOINT: &str = "checkpoint.ckpt";

/// Most steps run between two looks at the stop flag and the progress display.
const CHUNK: u64 = 200;

/// When a run ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// At the scene's `simulation.duration`.
    SceneDuration,
    /// After this many steps since the start of the simulation.
    Steps(u64),
    /// At this simulated time, s.
    Time(f64),
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// When to stop.
    pub end: End,
    /// Checkpoint to continue from (same scene).
    pub resume: Option<PathBuf>,
    /// State at the end of a stage to run the next stages from (`NN_name.ckpt`);
    /// the scene may change what only those stages use.
    pub from: Option<PathBuf>,
    /// Stage to stop after (default: the last).
    pub stage: Option<String>,
    /// A fresh run may replace the results of an earlier run in `out`.
    pub overwrite: bool,
}

impl RunOptions {
    /// A fresh run of every stage to the scene's end into `out`, refusing a
    /// folder that holds results (change a field to run otherwise).
    pub fn whole(out: PathBuf) -> RunOptions {
        RunOptions {
            out,
            end: End::SceneDuration,
            resume: None,
            from: None,
            stage: None,
            overwrite: false,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Reached its end.
    Finished,
    /// Stopped by the stop flag (Ctrl-C).
    Interrupted,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Finished or interrupted.
    pub outcome: Outcome,
    /// Step the world is at.
    pub step: u64,
    /// Steps this run advanced.
    pub steps_run: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step, s.
    pub dt: f64,
    /// Bodies (free spheres and clumps).
    pub bodies: usize,
    /// Spheres (free ones and clump members): what contact detection sees.
    pub spheres: usize,
    /// Wall-clock time of the stepping loop.
    pub wall: Duration,
    /// Checkpoint written last.
    pub checkpoint: PathBuf,
    /// Seconds spent per part of a step (`StepTimers::NAMES`: neighbour,
    /// contacts, walls, integrate, clumps).
    pub part_seconds: [(&'static str, f64); PARTS],
    /// Scene warnings (allowed but probably not meant); none when resumed.
    pub warnings: Vec<String>,
    /// One line per clump template; none when resumed (the checkpoint holds
    /// the clumps, so nothing is packed) but those of stages entered since.
    pub templates: Vec<String>,
    /// Stages finished so far, in a staged scene.
    pub stages: Vec<StageRecord>,
}

/// Why a run failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// The scene is invalid.
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// A checkpoint could not be read or written.
    #[error("{0}")]
    Checkpoint(#[from] CheckpointError),
    /// An output could not be written.
    #[error("{0}")]
    Output(#[from] OutputError),
    /// The checkpoint comes from another scene.
    #[error("{checkpoint}: written from another scene ({differs} differ); continue it with the scene and --set values that wrote it (only [output] and simulation.duration may change, and, from the end of a stage, what only later stages use)")]
    OtherScene {
        /// Checkpoint file.
        checkpoint: PathBuf,
        /// Which sections differ.
        differs: String,
    },
    /// A fresh run would replace an earlier run's results.
    #[error("{} already holds the results of a run ({}); continue it with --resume {}, write elsewhere with --out, or replace it with --overwrite", folder.display(), found.join(", "), folder.join(CHECKPOINT).display())]
    WouldOverwrite {
        /// Output folder.
        folder: PathBuf,
        /// Result files found there.
        found: Vec<String>,
    },
    /// The run's options do not fit the scene or the checkpoint.
    #[error("{0}")]
    Options(String),
    /// A stage cannot begin.
    #[error("stage \"{stage}\": {problem}")]
    Stage {
        /// Its name.
        stage: String,
        /// What is wrong.
        problem: String,
    },
    /// The simulation blew up; the last good state was saved.
    #[error("{error}\nthe last good state (step {saved_step}) is saved in {}", saved.display())]
    Engine {
        /// What went wrong.
        error: DemError,
        /// Where the last good state went.
        saved: PathBuf,
        /// Its step.
        saved_step: u64,
    },
}

/// Runs `loaded` as `options` say; `stop` is polled between chunks of steps.
pub fn run(
    loaded: &LoadedScene,
    options: &RunOptions,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<Summary, RunError> {
    let mut runner = Runner::start(loaded, options)?;
    if progress.wants_estimate() {
        progress.estimate(&runner.estimate(estimate::Machine::cached())?);
    }
    runner.show_start(progress);
    let outcome = loop {
        if !runner.enter_stage()? || runner.at_end() {
            break Outcome::Finished;
        }
        if stop.load(Ordering::Relaxed) {
            break Outcome::Interrupted;
        }
        let allowed = progress.allowance();
        if stop.load(Ordering::Relaxed) {
            break Outcome::Interrupted;
        }
        runner.advance(allowed)?;
        runner.report(progress);
        if runner.end_stage(progress)? {
            break Outcome::Finished;
        }
    };
    runner.finish(outcome, progress)
}

/// What a run of `loaded` as `options` say will cost, said without running
/// it and without writing anything: the world is built (or read) as the run
/// would, and nothing else is done with it.
pub fn estimate_run(
    loaded: &LoadedScene,
    options: &RunOptions,
    machine: estimate::Machine,
) -> Result<estimate::Estimate, RunError> {
    runner::estimate(loaded, options, machine)
}

/// A warning when the tines of the next crib (periodic images) leave a gap
/// narrower than the largest sphere between themselves and these tines.
fn crowded_tines(cycle: &Tamping, world: &World) -> Option<String> {
    let gap = cycle.image_gap(world)?;
    let largest = largest_diameter(world);
    (gap < largest).then(|| {
        format!(
            "the tines come within {:.1} mm of the periodic images of the tines across the crib (the largest sphere is {:.1} mm): \
             bodies caught between them are crushed between prescribed walls; lower tamping.tines.opening or lengthen the period",
            gap.max(0.0) * 1e3,
            largest * 1e3
        )
    })
}

/// A tamping whose tines would end their insertion below the subgrade is
/// refused (the prescribed tines would drive bodies into a fixed plane with
/// meganewtons); one whose tips end closer to it than the largest sphere
/// (a clump's largest member) gets a warning, since the bodies under them
/// are pressed against it.
fn tines_above_the_floor(cycle: &Tamping, world: &World) -> Result<Option<String>, String> {
    let Some((tine, clearance, wall)) = cycle.floor_clearance(world) else {
        return Ok(None);
    };
    let largest = largest_diameter(world);
    let depth = cycle.inputs.insertion_depth;
    if clearance < 0.0 {
        let deepest = depth + clearance;
        let allowed = match deepest >= 0.0 {
            true => format!("tamping.insertion_depth of at most {deepest:.4} m for this bed, or a deeper bed"),
            false => format!(
                "a bed that puts the sleeper's bottom at least {:.1} mm higher (at insertion_depth = 0 the tips \
                 still end below the subgrade), or shorter blades (tamping.tines.blade_height)",
                -deepest * 1e3
            ),
        };
        return Err(format!(
            "tine {tine}'s tip would end its insertion {:.1} mm below the subgrade (engine wall {wall}, a plane \
             facing up): the sleeper's bottom after the lift, less tamping.insertion_depth = {depth} m and the \
             blade's height, lies there; allowed: {allowed}",
            -clearance * 1e3
        ));
    }
    Ok((clearance < largest).then(|| {
        format!(
            "tine {tine}'s tip ends its insertion {:.1} mm above the subgrade, less than the largest sphere ({:.1} mm): \
             bodies under it are pressed against the subgrade by a prescribed wall, and the tine forces read that",
            clearance * 1e3,
            largest * 1e3
        )
    }))
}

/// Diameter of the world's largest sphere (a clump's largest member), m.
fn largest_diameter(world: &World) -> f64 {
    2.0 * world.spheres.radius.iter().copied().fold(0.0, f64::max)
}

fn stage_names(stages: &[Stage]) -> String {
    if stages.is_empty() {
        return "none (the scene has no [[stages]])".into();
    }
    stages
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Name of the table of the tamping cycle's phases in the output folder.
pub const PHASES: &str = "phases.csv";

/// Writes the phases finished so far: `tine,phase,start,end` (tine empty for
/// the sleeper's own phases).
fn write_phases(dir: &Path, record: &[PhaseRecord]) -> Result<(), RunError> {
    use crate::io::csv::number;
    let mut text = String::from("tine,phase,start,end\n");
    for r in record {
        let tine = r.tine.map(|t| t.to_string()).unwrap_or_default();
        text += &format!(
            "{tine},{},{},{}\n",
            r.phase.name(),
            number(r.start),
            number(r.end)
        );
    }
    let path = dir.join(PHASES);
    std::fs::write(&path, text).map_err(|source| OutputError { path, source }.into())
}

/// Step count at which the world reaches simulated time `t`.
fn steps_until(world: &World, t: f64) -> u64 {
    let more = ((t - world.time()) / world.dt()).round();
    world.steps() + more.max(0.0) as u64
}

fn steps_to_checkpoint(spec: &OutputSpec, step: u64) -> u64 {
    match spec.checkpoint_every {
        0 => u64::MAX,
        e => e - step % e,
    }
}
