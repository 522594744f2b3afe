//! The headless runner: builds (or resumes) a scene's world, steps it to the
//! end, writes outputs and checkpoints as it goes, and stops cleanly when asked
//! or when the physics blows up, saving the last good state either way.

pub mod outputs;
pub mod progress;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::dem::{DemError, World};
use crate::io::checkpoint::{self, Checkpoint, CheckpointError};
use crate::measure::history::TampingWalls;
use crate::measure::History;
use crate::scene::model::{OutputSpec, Scene};
use crate::scene::{LoadedScene, SceneError};
use crate::tamping::{PhaseRecord, Tamping};
use outputs::{OutputError, Outputs};
pub use progress::Progress;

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
    /// Checkpoint to continue from.
    pub resume: Option<PathBuf>,
    /// A fresh run may replace the results of an earlier run in `out`.
    pub overwrite: bool,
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
    /// Seconds spent per stage (neighbour, contacts, walls, integrate).
    pub stage_seconds: [(&'static str, f64); 4],
    /// Scene warnings (allowed but probably not meant); none when resumed.
    pub warnings: Vec<String>,
    /// One line per clump template; none when resumed (the checkpoint holds
    /// the clumps, so nothing is packed).
    pub templates: Vec<String>,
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
    #[error("{checkpoint}: written from another scene ({differs} differ); resume with the scene and --set values that wrote it (only [output] and simulation.duration may change)")]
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
    if options.resume.is_none() && !options.overwrite {
        let found: Vec<String> = [CHECKPOINT, "history.csv", "trajectory.csv"]
            .into_iter()
            .filter(|f| options.out.join(f).exists())
            .map(String::from)
            .collect();
        if !found.is_empty() {
            return Err(RunError::WouldOverwrite {
                folder: options.out.clone(),
                found,
            });
        }
    }
    let scene_toml = loaded.to_toml();
    // a resumed run takes its world from the checkpoint and never rebuilds it
    let (mut world, resume_step, measures, warnings, templates, mut cycle) = match &options.resume {
        Some(path) => {
            let ckpt = checkpoint::read(path)?;
            same_physics(&ckpt.scene, &loaded.scene, path)?;
            let measures = loaded.recording()?;
            let mut cycle = loaded.tamping(ckpt.world.walls.len())?;
            if let (Some(c), Some(state)) = (cycle.as_mut(), ckpt.cycle) {
                c.state = state;
            }
            let step = ckpt.world.steps();
            (
                ckpt.world,
                Some(step),
                measures,
                Vec::new(),
                Vec::new(),
                cycle,
            )
        }
        None => {
            let built = loaded.build()?;
            (
                built.world,
                None,
                built.measures,
                built.warnings,
                built.templates,
                built.tamping,
            )
        }
    };
    let spec = &loaded.scene.output;
    let history = History {
        spheres: measures,
        tamping: cycle.as_ref().map(|c| TampingWalls {
            sleeper: c.sleeper_wall(),
            tines: c.tine_walls().collect(),
        }),
    };
    let mut outputs = Outputs::open(&options.out, spec, history, resume_step)?;
    let phase = |c: &Option<Tamping>| c.as_ref().map(|c| c.state.phase);
    if resume_step.is_none() {
        outputs.record(&world, phase(&cycle))?;
    }
    let end_step = match options.end {
        End::Steps(n) => n,
        End::Time(t) => steps_until(&world, t),
        End::SceneDuration => steps_until(&world, loaded.scene.simulation.duration),
    };
    let ckpt_path = options.out.join(CHECKPOINT);
    let save = |world: &World, cycle: &Option<Tamping>| {
        if let Some(c) = cycle {
            write_phases(&options.out, &c.state.record)?;
        }
        checkpoint::write(
            &ckpt_path,
            &Checkpoint {
                program: env!("CARGO_PKG_VERSION").to_string(),
                scene: scene_toml.clone(),
                world: world.clone(),
                cycle: cycle.as_ref().map(|c| c.state.clone()),
            },
        )
        .map_err(RunError::from)
    };
    let first = world.steps();
    let started = Instant::now();
    let mut outcome = Outcome::Finished;
    while world.steps() < end_step {
        if stop.load(Ordering::Relaxed) {
            outcome = Outcome::Interrupted;
            break;
        }
        let step = world.steps();
        let chunk = CHUNK
            .min(end_step - step)
            .min(outputs.steps_to_next(step))
            .min(steps_to_checkpoint(spec, step));
        let stepped = match cycle.as_mut() {
            None => world.run(chunk).map(|()| chunk),
            Some(c) => world.run_driven(chunk, |w| {
                if c.done() {
                    return false;
                }
                c.before_step(w);
                true
            }),
        };
        if let Err(error) = stepped {
            outputs.flush()?;
            save(&world, &cycle)?;
            return Err(RunError::Engine {
                error,
                saved: ckpt_path.clone(),
                saved_step: world.steps(),
            });
        }
        outputs.record(&world, phase(&cycle))?;
        if spec.checkpoint_every > 0 && world.steps().is_multiple_of(spec.checkpoint_every) {
            outputs.flush()?;
            save(&world, &cycle)?;
        }
        progress.update(&world, end_step);
        if cycle.as_ref().is_some_and(Tamping::done) {
            break;
        }
    }
    let wall = started.elapsed();
    outputs.flush()?;
    save(&world, &cycle)?;
    progress.finish();
    let t = &world.timers;
    Ok(Summary {
        outcome,
        step: world.steps(),
        steps_run: world.steps() - first,
        time: world.time(),
        dt: world.dt(),
        bodies: world.body_count(),
        spheres: world.bodies.len(),
        wall,
        checkpoint: ckpt_path,
        stage_seconds: std::array::from_fn(|i| {
            (
                crate::dem::timers::StageTimers::NAMES[i],
                t.total[i].as_secs_f64(),
            )
        }),
        warnings,
        templates,
    })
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

/// Refuses a checkpoint whose physics differs from the scene being run. Only
/// `[output]` and `simulation.duration` may change between the two.
fn same_physics(saved: &str, scene: &Scene, path: &Path) -> Result<(), RunError> {
    let other = |differs: String| RunError::OtherScene {
        checkpoint: path.to_path_buf(),
        differs,
    };
    let saved: Scene =
        toml::from_str(saved).map_err(|e| other(format!("its scene does not parse: {e}")))?;
    let physics = |s: &Scene| {
        let mut s = s.clone();
        s.output = OutputSpec::default();
        s.simulation.duration = 1.0;
        toml::Table::try_from(&s).expect("a scene always serialises")
    };
    let (a, b) = (physics(&saved), physics(scene));
    let differs: Vec<String> = a
        .keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| format!("[{k}]"))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if differs.is_empty() {
        Ok(())
    } else {
        Err(other(differs.join(", ")))
    }
}
