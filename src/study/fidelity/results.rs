//! What each run of the study left: its cost (wall time, steps, speed) and
//! its reading of the tamping.

use super::reading::{self, Reading};
use super::retime::Retimed;
use super::scenes::{Reference, StudyRun};
use crate::run::checkpoint;
use crate::scene::clump::{pack_report, pack_spec};
use crate::scene::model::BodyShape;
use crate::scene::{LoadedScene, SceneSource};

/// One stage's cost.
#[derive(Debug, Clone, PartialEq)]
pub struct StageCost {
    /// Its name.
    pub name: String,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Step it began at.
    pub start_step: u64,
    /// Steps.
    pub steps: u64,
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Speed of the fastest body at its end, m/s.
    pub end_max_speed: f64,
}

/// How well a level's clump templates represent the stones (means over
/// the stones its fills name).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemplateFit {
    /// Spheres per stone.
    pub members: f64,
    /// Volume error of the union, share of the stone's.
    pub volume_error: f64,
    /// Inertia error, share (Frobenius).
    pub inertia_error: f64,
}

/// A run that finished.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelResult {
    /// Bodies at the end.
    pub bodies: usize,
    /// Spheres in the engine (clump members included).
    pub spheres: usize,
    /// Its templates, when its fills are clumps.
    pub template: Option<TemplateFit>,
    /// Time step at the end (the tamping's: moving tines may cut it), s.
    pub tamp_dt: f64,
    /// Every stage.
    pub stages: Vec<StageCost>,
    /// What the cost model said before it ran, s.
    pub estimated_seconds: Option<f64>,
    /// Its stages timed again by `--retime`, when they were.
    pub retimed: Option<Retimed>,
    /// What it read.
    pub reading: Reading,
}

/// A body faster than this at the end of a stage was thrown by a contact
/// (nothing in a tamping scene drives one faster than a few m/s): the run's
/// metrics are suspect, and so is its time.
pub const THROWN_SPEED: f64 = 10.0;

impl LevelResult {
    /// The first stage that ended with a body faster than [`THROWN_SPEED`],
    /// and that speed.
    pub fn thrown(&self) -> Option<(&str, f64)> {
        self.stages
            .iter()
            .find(|s| s.end_max_speed > THROWN_SPEED)
            .map(|s| (s.name.as_str(), s.end_max_speed))
    }

    /// Wall-clock seconds of all stages.
    pub fn wall_seconds(&self) -> f64 {
        self.stages.iter().map(|s| s.wall_seconds).sum()
    }

    /// Steps of all stages.
    pub fn steps(&self) -> u64 {
        self.stages.iter().map(|s| s.steps).sum()
    }

    /// Sphere steps per wall-clock second over the run (the spheres at its
    /// end: a fill that enters later counts as if there from the start).
    pub fn particle_steps_per_second(&self) -> f64 {
        self.spheres as f64 * self.steps() as f64 / self.wall_seconds()
    }
}

/// Where a run of the study stands.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    /// Every stage ran.
    Finished(Box<LevelResult>),
    /// It stopped with this error.
    Failed(String),
    /// The level does not apply to the reference, for this reason.
    NotApplicable(String),
    /// Not run (yet).
    Pending,
}

/// A run and where it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The run.
    pub run: StudyRun,
    /// Its state.
    pub state: State,
}

impl RunResult {
    /// Its result, when it finished.
    pub fn finished(&self) -> Option<&LevelResult> {
        match &self.state {
            State::Finished(r) => Some(r),
            _ => None,
        }
    }

    /// Reads where `run` stands from its folder.
    pub fn read(run: &StudyRun, reference: &Reference) -> Result<RunResult, String> {
        let state = if let Some(why) = &run.not_applicable {
            State::NotApplicable(why.clone())
        } else if run.finished() {
            State::Finished(Box::new(read_finished(run, reference)?))
        } else if let Some(why) = run.failed() {
            State::Failed(why)
        } else {
            State::Pending
        };
        Ok(RunResult {
            run: run.clone(),
            state,
        })
    }
}

fn read_finished(run: &StudyRun, reference: &Reference) -> Result<LevelResult, String> {
    let path = run.dir.join(&run.final_checkpoint);
    let saved = checkpoint::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let scene_path = run.dir.join("scene.toml");
    let source = SceneSource::from_file(&scene_path).map_err(|e| e.to_string())?;
    let loaded = LoadedScene::load(source, &[]).map_err(|e| e.to_string())?;
    if saved.scene != loaded.to_toml() {
        return Err(format!(
            "{}: written from another scene than {}",
            path.display(),
            scene_path.display()
        ));
    }
    let records = saved.stage.as_ref().map_or(&[][..], |s| &s.records[..]);
    let stages = records
        .iter()
        .map(|r| StageCost {
            name: r.name.clone(),
            wall_seconds: r.wall_seconds,
            start_step: r.start.0,
            steps: r.end.0 - r.start.0,
            sim_seconds: r.end.1 - r.start.1,
            end_max_speed: r.reading.max_speed,
        })
        .collect();
    let spheres = loaded.recording().map_err(|e| e.to_string())?;
    let sleeper = loaded.scene.tamping.as_ref().map(|t| &t.sleeper);
    let under: Vec<bool> = spheres
        .iter()
        .map(|m| sleeper.is_some_and(|s| s.covers(m.center.to_array())))
        .collect();
    let history = run.dir.join("history.csv");
    let bed_history = run.dir.join(super::BED_HISTORY);
    let split = super::scenes::bed_stage(&reference.scene).filter(|_| bed_history.exists());
    let histories = reading::Histories {
        bed: if split.is_some() {
            &bed_history
        } else {
            &history
        },
        bed_stage: split.unwrap_or(0),
        tamping: &history,
        tamp: reference.tamp,
    };
    let reading = reading::read(histories, reference.frequency(), &under)?;
    let estimated_seconds = std::fs::read_to_string(run.dir.join("estimate.txt"))
        .ok()
        .and_then(|t| t.lines().next().and_then(|l| l.trim().parse().ok()));
    Ok(LevelResult {
        bodies: saved.world.body_count(),
        spheres: saved.world.spheres.len(),
        template: template_fit(&loaded)?,
        tamp_dt: saved.world.dt(),
        stages,
        estimated_seconds,
        retimed: Retimed::read(&run.dir)?,
        reading,
    })
}

/// The mean fit of the templates of the stones `loaded`'s clump fills name
/// (each stone and detail counted once).
fn template_fit(loaded: &LoadedScene) -> Result<Option<TemplateFit>, String> {
    let mut fits = Vec::new();
    let mut packed = Vec::new();
    for fill in loaded
        .scene
        .fills
        .iter()
        .filter(|f| f.shape == BodyShape::Clump)
    {
        let pack = pack_spec(fill.min_radius_ratio, fill.smoothness);
        let scale = fill.scale.unwrap_or(1.0);
        for stone in &fill.stones {
            // fills that name the same stones alike pack them alike
            let key = (
                stone.clone(),
                scale.to_bits(),
                pack.min_radius_ratio.to_bits(),
                pack.smoothness.to_bits(),
            );
            if !packed.contains(&key) {
                fits.push(pack_report(&loaded.source, stone, scale, pack)?);
                packed.push(key);
            }
        }
    }
    if fits.is_empty() {
        return Ok(None);
    }
    let n = fits.len() as f64;
    let mean = |f: fn(&crate::dem::clump::PackReport) -> f64| fits.iter().map(f).sum::<f64>() / n;
    Ok(Some(TemplateFit {
        members: mean(|r| r.spheres as f64),
        volume_error: mean(|r| r.volume_error),
        inertia_error: mean(|r| r.inertia_error),
    }))
}
