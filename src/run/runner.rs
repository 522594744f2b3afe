//! [`Runner`]: one run of a scene from its start to its summary. [`super::run`]
//! drives it: enter the stage, step a chunk, record and report, end the
//! stage, until the run's end or a stop.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::checkpoint::{self, Checkpoint};
use super::compat::{same_physics, same_until_stage};
use super::estimate::{self, Estimate, Machine, Planned};
use super::history::{History, Marks};
use super::outputs::Outputs;
use super::{
    crowded_tines, stage_names, staging, steps_to_checkpoint, steps_until, tines_above_the_floor,
    write_phases, End, Outcome, Progress, RunError, RunOptions, Summary, CHECKPOINT, CHUNK,
};
use crate::dem::timers::StepTimers;
use crate::dem::World;
use crate::measure::MeasureSphere;
use crate::scene::LoadedScene;
use crate::stages::{Stage, StageState};
use crate::tamping::Tamping;

/// The world and what a run carries with it from step to step.
struct RunState {
    world: World,
    /// The tamping cycle, once it is in.
    cycle: Option<Tamping>,
    /// Where a staged run is.
    stage: Option<StageState>,
}

impl RunState {
    /// What `history.csv` and the progress display say of where the run is.
    fn marks(&self) -> Marks {
        match (&self.cycle, &self.stage) {
            (Some(c), stage) => Marks {
                stage: stage.as_ref().map(|s| s.index),
                phase: Some(c.state.phase),
                sleeper: Some(c.sleeper_wall()),
                tines: Some(c.tine_walls()),
            },
            (None, Some(s)) => Marks {
                stage: Some(s.index),
                sleeper: s.sleeper_wall,
                ..Marks::default()
            },
            (None, None) => Marks::default(),
        }
    }
}

/// What a run starts from: a fresh build, a checkpoint to resume, or the end
/// of a stage of an earlier run.
struct Start {
    run: RunState,
    /// The step a resumed run continues from (`None`: fresh outputs).
    resume_step: Option<u64>,
    measures: Vec<MeasureSphere>,
    /// Warnings and template lines of the build (none when a checkpoint
    /// gives the world).
    warnings: Vec<String>,
    templates: Vec<String>,
}

/// A run in progress.
pub(super) struct Runner<'a> {
    loaded: &'a LoadedScene,
    options: &'a RunOptions,
    stages: Vec<Stage>,
    /// The scene as checkpoints keep it.
    scene_toml: String,
    run: RunState,
    measures: Vec<MeasureSphere>,
    warnings: Vec<String>,
    templates: Vec<String>,
    outputs: Outputs,
    /// The step the run ends at, when it is known before it runs.
    end_step: Option<u64>,
    /// Index of the stage the run stops after.
    last_stage: usize,
    /// Wall-clock seconds the world took to build or read.
    setup_seconds: f64,
    first_step: u64,
    first_stage: Option<usize>,
    started: Instant,
    stage_clock: Instant,
}

impl<'a> Runner<'a> {
    /// Builds or reads the world the run starts from and opens its outputs;
    /// refuses before anything is written when the options do not fit.
    pub(super) fn start(
        loaded: &'a LoadedScene,
        options: &'a RunOptions,
    ) -> Result<Self, RunError> {
        refuse_overwrite(options)?;
        let stages = loaded.stages()?;
        let named_walls = loaded.named_walls()?;
        let clock = Instant::now();
        let Start {
            run,
            resume_step,
            measures,
            mut warnings,
            templates,
        } = begin(loaded, options, &stages)?;
        let setup_seconds = clock.elapsed().as_secs_f64();
        if resume_step.is_none() {
            if let Some(c) = &run.cycle {
                warnings.extend(crowded_tines(c, &run.world));
                let floor = tines_above_the_floor(c, &run.world)
                    .map_err(|problem| RunError::Options(format!("[tamping]: {problem}")))?;
                warnings.extend(floor);
            }
        }
        let tamping = loaded.scene.tamping.as_ref();
        let history = History {
            spheres: measures.clone(),
            staged: !stages.is_empty(),
            tines: tamping.map(|t| 2 * t.tines.pairs.len()),
            walls: named_walls,
            sleeper_turns: tamping.is_some_and(|t| t.sleeper.free_rotation.contains(&true)),
        };
        let mut outputs = Outputs::open(&options.out, &loaded.scene.output, history, resume_step)?;
        // the state a run from a stage's end starts in is the last row of the run that wrote it
        if resume_step.is_none() && options.from.is_none() {
            outputs.record(&run.world, &run.marks())?;
        }
        let end_step = end_step(loaded, options, &stages, &run.world);
        let last_stage = last_stage(options, &stages, run.stage.as_ref())?;
        Ok(Runner {
            loaded,
            options,
            scene_toml: loaded.to_toml(),
            first_step: run.world.steps(),
            first_stage: run.stage.as_ref().map(|s| s.index),
            stages,
            run,
            measures,
            warnings,
            templates,
            outputs,
            end_step,
            last_stage,
            setup_seconds,
            started: Instant::now(),
            stage_clock: Instant::now(),
        })
    }

    /// What the rest of the run will cost on `machine`.
    pub(super) fn estimate(&self, machine: Machine) -> Result<Estimate, RunError> {
        estimate::estimate(
            &Planned {
                loaded: self.loaded,
                stages: &self.stages,
                world: &self.run.world,
                stage: self.run.stage.as_ref(),
                cycle: self.run.cycle.as_ref(),
                last_stage: self.last_stage,
                end_step: self.end_step,
                setup_seconds: self.setup_seconds,
            },
            machine,
        )
        .map_err(RunError::from)
    }

    /// Shows the state the run starts from, before the first step.
    pub(super) fn show_start(&self, progress: &mut dyn Progress) {
        let label = self
            .run
            .stage
            .as_ref()
            .and_then(|s| self.stages.get(s.index))
            .map_or("", |st| st.name.as_str());
        progress.update(&self.run.world, &self.run.marks(), self.end_step, label);
    }

    /// Enters the current stage if it has not been entered; `false` once the
    /// run is past its last stage.
    pub(super) fn enter_stage(&mut self) -> Result<bool, RunError> {
        let Some(state) = self.run.stage.as_mut() else {
            return Ok(true);
        };
        if state.index > self.last_stage {
            return Ok(false);
        }
        if state.entered {
            return Ok(true);
        }
        let index = state.index;
        let (cycle, lines) =
            staging::enter(self.loaded, &self.stages[index], state, &mut self.run.world)
                .map_err(|e| self.with_state_before(e, index))?;
        if let Some(c) = cycle {
            self.warnings.extend(crowded_tines(&c, &self.run.world));
            let floor = tines_above_the_floor(&c, &self.run.world).map_err(|problem| {
                let stage = self.stages[index].name.clone();
                self.with_state_before(RunError::Stage { stage, problem }, index)
            })?;
            self.warnings.extend(floor);
            self.run.cycle = Some(c);
        }
        self.templates.extend(lines);
        Ok(true)
    }

    /// A stage that cannot begin says where the state before it is saved,
    /// and how to continue from there once the scene is changed.
    fn with_state_before(&self, error: RunError, index: usize) -> RunError {
        let (RunError::Stage { stage, problem }, Some(before)) = (&error, index.checked_sub(1))
        else {
            return error;
        };
        let saved = match &self.options.from {
            Some(from) if Some(index) == self.first_stage => from.clone(),
            _ => self
                .options
                .out
                .join(self.stages[before].checkpoint_name(before)),
        };
        RunError::Stage {
            stage: stage.clone(),
            problem: format!(
                "{problem}\nthe state before it is saved in {0}: change the scene and continue with --from {0}",
                saved.display()
            ),
        }
    }

    /// Whether the world is at the step the run ends at.
    pub(super) fn at_end(&self) -> bool {
        let step = self.run.world.steps();
        self.end_step.is_some_and(|end| step >= end)
    }

    /// Steps one chunk (at most `allowed` steps, and never past an output,
    /// a checkpoint or a stage boundary), then records it and saves the
    /// periodic checkpoint when one is due. A blow-up saves the last good
    /// state and says where.
    pub(super) fn advance(&mut self, allowed: u64) -> Result<(), RunError> {
        let step = self.run.world.steps();
        let spec = &self.loaded.scene.output;
        let stage = self.run.stage.as_ref().map(|s| (&self.stages[s.index], s));
        let chunk = CHUNK
            .min(allowed.max(1))
            .min(self.end_step.map_or(u64::MAX, |end| end - step))
            .min(self.outputs.steps_to_next(step))
            .min(steps_to_checkpoint(spec, step))
            .min(stage.map_or(u64::MAX, |(st, s)| {
                staging::steps_to_boundary(st, s, &self.run.world)
            }));
        let RunState {
            world,
            cycle,
            stage: state,
        } = &mut self.run;
        let stepped = match (cycle.as_mut(), state.as_ref()) {
            (Some(c), _) => world.run_driven(chunk, |w| {
                if c.done() {
                    return false;
                }
                c.before_step(w);
                true
            }),
            (None, Some(s)) => {
                let stage = &self.stages[s.index];
                world.run_driven(chunk, |w| {
                    staging::drive(stage, s, w);
                    true
                })
            }
            (None, None) => world.run(chunk).map(|()| chunk),
        };
        let checkpoint = self.checkpoint_path();
        if let Err(error) = stepped {
            self.outputs.flush()?;
            self.save(&checkpoint)?;
            return Err(RunError::Engine {
                error,
                saved: checkpoint,
                saved_step: self.run.world.steps(),
            });
        }
        self.outputs.record(&self.run.world, &self.run.marks())?;
        let every = self.loaded.scene.output.checkpoint_every;
        if every > 0 && self.run.world.steps().is_multiple_of(every) {
            self.outputs.flush()?;
            self.save(&checkpoint)?;
        }
        Ok(())
    }

    /// Tells `progress` where the run is and where its stage ends.
    pub(super) fn report(&self, progress: &mut dyn Progress) {
        let stage = self.run.stage.as_ref();
        let label = stage.map_or("", |s| self.stages[s.index].name.as_str());
        let stage_end =
            stage.and_then(|s| staging::end_step(&self.stages[s.index], s, &self.run.world));
        progress.update(
            &self.run.world,
            &self.run.marks(),
            self.end_step.or(stage_end),
            label,
        );
    }

    /// Ends the stage when its criteria or its time say so (its record, its
    /// friction restored, its checkpoint `NN_name.ckpt`), and names the
    /// criteria not met yet to `progress`; `true` when the run is done (an
    /// unstaged tamping cycle that has finished).
    pub(super) fn end_stage(&mut self, progress: &mut dyn Progress) -> Result<bool, RunError> {
        let Some(s) = self.run.stage.as_ref() else {
            return Ok(self.run.cycle.as_ref().is_some_and(Tamping::done));
        };
        let stage = &self.stages[s.index];
        let check = staging::ending(
            stage,
            s,
            &self.run.world,
            &self.measures,
            self.run.cycle.as_ref(),
        );
        if let Some(unmet) = &check.unmet {
            progress.criteria(unmet);
        }
        let Some(ended) = check.ending else {
            return Ok(false);
        };
        progress.criteria(&[]);
        let state = self.run.stage.as_mut().expect("matched above");
        state.wall_seconds += self.stage_clock.elapsed().as_secs_f64();
        self.stage_clock = Instant::now();
        let (record, warning) =
            staging::finish(stage, state, &self.run.world, &self.measures, ended);
        staging::restore_friction(self.loaded, stage, &mut self.run.world)?;
        let state = self.run.stage.as_mut().expect("matched above");
        state.records.push(record);
        state.ended = Some(ended);
        let index = state.index;
        self.warnings.extend(warning);
        self.outputs.flush()?;
        let name = self.stages[index].checkpoint_name(index);
        self.save(&self.options.out.join(name))?;
        self.run.stage.as_mut().expect("matched above").next();
        Ok(false)
    }

    /// Saves the last state and sums the run up.
    pub(super) fn finish(
        mut self,
        outcome: Outcome,
        progress: &mut dyn Progress,
    ) -> Result<Summary, RunError> {
        if let Some(state) = self.run.stage.as_mut().filter(|s| s.entered) {
            state.wall_seconds += self.stage_clock.elapsed().as_secs_f64();
        }
        let wall = self.started.elapsed();
        self.outputs.flush()?;
        let checkpoint = self.checkpoint_path();
        self.save(&checkpoint)?;
        progress.finish();
        let world = &self.run.world;
        let t = &world.timers;
        Ok(Summary {
            outcome,
            step: world.steps(),
            steps_run: world.steps() - self.first_step,
            time: world.time(),
            dt: world.dt(),
            bodies: world.body_count(),
            spheres: world.spheres.len(),
            wall,
            checkpoint,
            part_seconds: std::array::from_fn(|i| (StepTimers::NAMES[i], t.total[i].as_secs_f64())),
            warnings: self.warnings,
            templates: self.templates,
            stages: self.run.stage.map(|s| s.records).unwrap_or_default(),
        })
    }

    fn checkpoint_path(&self) -> PathBuf {
        self.options.out.join(CHECKPOINT)
    }

    /// Writes the state to the checkpoint at `path`, with the tables of
    /// phases and stages finished so far.
    fn save(&self, path: &Path) -> Result<(), RunError> {
        let run = &self.run;
        if let Some(c) = &run.cycle {
            write_phases(&self.options.out, &c.state.record)?;
        }
        if let Some(s) = &run.stage {
            staging::write_stages(&self.options.out, &s.records)?;
        }
        checkpoint::write(
            path,
            &Checkpoint {
                program: env!("CARGO_PKG_VERSION").to_string(),
                scene: self.scene_toml.clone(),
                world: run.world.clone(),
                cycle: run.cycle.as_ref().map(|c| c.state.clone()),
                stage: run.stage.clone(),
            },
        )
        .map_err(RunError::from)
    }
}

/// Builds the world, or reads it from the checkpoint `--resume` or `--from`
/// names, checked against the scene.
/// What a run of `loaded` as `options` say will cost on `machine`, from the
/// world it would start from; nothing is written.
pub(super) fn estimate(
    loaded: &LoadedScene,
    options: &RunOptions,
    machine: Machine,
) -> Result<Estimate, RunError> {
    let stages = loaded.stages()?;
    let clock = Instant::now();
    let start = begin(loaded, options, &stages)?;
    let setup_seconds = clock.elapsed().as_secs_f64();
    let world = &start.run.world;
    estimate::estimate(
        &Planned {
            loaded,
            stages: &stages,
            world,
            stage: start.run.stage.as_ref(),
            cycle: start.run.cycle.as_ref(),
            last_stage: last_stage(options, &stages, start.run.stage.as_ref())?,
            end_step: end_step(loaded, options, &stages, world),
            setup_seconds,
        },
        machine,
    )
    .map_err(RunError::from)
}

/// The step the run ends at, when it is known before it runs (a staged
/// run ends with its stages).
fn end_step(
    loaded: &LoadedScene,
    options: &RunOptions,
    stages: &[Stage],
    world: &World,
) -> Option<u64> {
    match options.end {
        End::Steps(n) => Some(n),
        End::Time(t) => Some(steps_until(world, t)),
        End::SceneDuration if stages.is_empty() => {
            Some(steps_until(world, loaded.scene.simulation.duration))
        }
        End::SceneDuration => None,
    }
}

fn begin(loaded: &LoadedScene, options: &RunOptions, stages: &[Stage]) -> Result<Start, RunError> {
    let staged = !stages.is_empty();
    let (path, resuming) = match (&options.resume, &options.from) {
        (None, None) => {
            let built = loaded.build()?;
            let stage = staged.then(|| StageState {
                sleeper_wall: built.sleeper_wall,
                ..StageState::new()
            });
            let run = RunState {
                world: built.world,
                cycle: built.tamping,
                stage,
            };
            return Ok(Start {
                run,
                resume_step: None,
                measures: built.measures,
                warnings: built.warnings,
                templates: built.templates,
            });
        }
        (Some(path), _) => (path, true),
        (None, Some(path)) => (path, false),
    };
    let ckpt = checkpoint::read(path)?;
    let measures = loaded.recording()?;
    let mut stage = ckpt.stage.clone();
    if resuming {
        same_physics(&ckpt.scene, &loaded.scene, path)?;
    } else {
        let state = stage.as_mut().filter(|s| s.ended.is_some() || !s.entered);
        let Some(state) = state else {
            return Err(RunError::Options(format!(
                "--from {}: not the state at the end of a stage (those are the NN_name.ckpt files a staged run writes); continue it with --resume",
                path.display()
            )));
        };
        if state.ended.is_some() {
            state.next();
        }
        if state.index == 0 {
            return Err(RunError::Options(format!(
                "--from {}: no stage has ended in it",
                path.display()
            )));
        }
        if state.index >= stages.len() {
            return Err(RunError::Options(format!(
                "--from {}: every stage has ended in it; nothing is left to run",
                path.display()
            )));
        }
        same_until_stage(&ckpt.scene, &loaded.scene, stages, state.index - 1, path)?;
    }
    if stage.is_some() != staged {
        return Err(RunError::OtherScene {
            checkpoint: path.clone(),
            differs: "[[stages]]".into(),
        });
    }
    let mut cycle = match &stage {
        None => loaded.tamping(ckpt.world.walls.len())?,
        Some(s) => match (s.sleeper_wall, s.first_tine) {
            (Some(sleeper), Some(first)) if s.entered && resuming => {
                loaded.tamping_at(sleeper, first, s.start_time)?
            }
            _ => None,
        },
    };
    if let (Some(c), Some(state)) = (cycle.as_mut(), ckpt.cycle) {
        c.state = state;
    }
    let step = ckpt.world.steps();
    let run = RunState {
        world: ckpt.world,
        cycle,
        stage,
    };
    // a run from a stage's end writes fresh outputs from where it starts
    let resume_step = resuming.then_some(step);
    Ok(Start {
        run,
        resume_step,
        measures,
        warnings: Vec::new(),
        templates: Vec::new(),
    })
}

/// A fresh run refuses a folder that holds an earlier run's results, unless
/// told to replace them.
fn refuse_overwrite(options: &RunOptions) -> Result<(), RunError> {
    if options.resume.is_some() || options.overwrite {
        return Ok(());
    }
    let found: Vec<String> = [CHECKPOINT, "history.csv", "trajectory.csv"]
        .into_iter()
        .filter(|f| options.out.join(f).exists())
        .map(String::from)
        .collect();
    if found.is_empty() {
        Ok(())
    } else {
        Err(RunError::WouldOverwrite {
            folder: options.out.clone(),
            found,
        })
    }
}

/// The index of the stage the run stops after (`--stage`, or the last),
/// refused when the state it starts from is past it.
fn last_stage(
    options: &RunOptions,
    stages: &[Stage],
    state: Option<&StageState>,
) -> Result<usize, RunError> {
    let last = match &options.stage {
        Some(name) => stages.iter().position(|s| s.name == *name).ok_or_else(|| {
            RunError::Options(format!(
                "--stage {name}: the scene has no such stage; allowed: {}",
                stage_names(stages)
            ))
        })?,
        None => stages.len().saturating_sub(1),
    };
    if let Some(state) = state {
        if state.index > last {
            return Err(RunError::Options(format!(
                "--stage {}: that stage is already done in the state this run starts from (it is at stage {} of {})",
                stages[last].name,
                state.index + 1,
                stages.len()
            )));
        }
    }
    Ok(last)
}
