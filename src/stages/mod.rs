//! Stages of a scene (`TAMPING.md`, thesis 5.1.1): the half-track model is
//! built in steps (ballast settled, sleeper placed and settled, cribs and
//! shoulder filled, traffic loaded, tamped), each ending in a saved state that
//! later stages, and parameter studies, start from.
//!
//! A stage adds what the scene tags with its name, then runs until its end:
//! its settling criteria (`until`), its traffic cycles then its criteria, or
//! the end of the tamping cycle.

pub mod until;

use serde::{Deserialize, Serialize};

use crate::tamping::Traffic;
pub use until::{Until, UntilReading};

/// What a stage does once its bodies and walls are in.
#[derive(Debug, Clone, PartialEq)]
pub enum StageKind {
    /// Runs until its criteria hold.
    Settle(Until),
    /// Loads the sleeper with traffic cycles, then runs until its criteria
    /// hold, when it has any (times counted from the end of the last cycle).
    Load(Traffic, Option<Until>),
    /// Runs the tamping cycle to its end.
    Tamp,
}

impl StageKind {
    /// Name as a scene writes it.
    pub fn name(&self) -> &'static str {
        match self {
            StageKind::Settle(_) => "settle",
            StageKind::Load(..) => "load",
            StageKind::Tamp => "tamp",
        }
    }
}

/// One checked stage.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// Its name (also the name of its checkpoint, `NN_name.ckpt`).
    pub name: String,
    /// What it does.
    pub kind: StageKind,
    /// Friction of every interaction while it runs, when it overrides the scene's.
    pub friction: Option<f64>,
}

impl Stage {
    /// File name of the checkpoint stage `index` (0-based) ends in.
    pub fn checkpoint_name(&self, index: usize) -> String {
        format!("{:02}_{}.ckpt", index + 1, self.name)
    }
}

/// How a stage ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ending {
    /// Its criteria held.
    Criteria,
    /// It reached its `max_time` first.
    MaxTime,
    /// Its cycles ended (the tamping cycle, or the traffic cycles of a load
    /// stage without criteria).
    Cycle,
}

impl Ending {
    /// Name in `stages.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Ending::Criteria => "criteria",
            Ending::MaxTime => "max_time",
            Ending::Cycle => "cycle",
        }
    }
}

/// Where a staged run is (saved with checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageState {
    /// Stage being run, or last finished (0-based).
    pub index: usize,
    /// Whether its bodies and walls are in.
    pub entered: bool,
    /// Step it was entered at.
    pub start_step: u64,
    /// Simulated time it was entered at, s.
    pub start_time: f64,
    /// How it ended, once it has.
    pub ended: Option<Ending>,
    /// Engine wall of the sleeper, once it is in.
    pub sleeper_wall: Option<usize>,
    /// First engine wall of the tines, once they are in.
    pub first_tine: Option<usize>,
    /// Wall-clock seconds spent in the stage being run so far.
    pub wall_seconds: f64,
    /// The stages finished so far.
    pub records: Vec<StageRecord>,
}

/// A finished stage, as `stages.csv` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// Its name.
    pub name: String,
    /// Its kind's name.
    pub kind: String,
    /// How it ended.
    pub ended: Ending,
    /// Step and simulated time it began at.
    pub start: (u64, f64),
    /// Step and simulated time it ended at.
    pub end: (u64, f64),
    /// Wall-clock seconds it took.
    pub wall_seconds: f64,
    /// What the criteria read at its end.
    pub reading: ReadingRecord,
}

/// [`UntilReading`] as saved (plain numbers; NaN where there is no value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReadingRecord {
    /// J.
    pub kinetic_energy: f64,
    /// m/s.
    pub max_speed: f64,
    /// Mean unbalanced / mean contact force.
    pub unbalanced_force: f64,
    /// Net force on the sleeper / its weight.
    pub sleeper_unbalanced: f64,
    /// Lowest over the measurement spheres.
    pub solid_fraction: f64,
}

impl From<UntilReading> for ReadingRecord {
    fn from(r: UntilReading) -> Self {
        ReadingRecord {
            kinetic_energy: r.kinetic_energy,
            max_speed: r.max_speed,
            unbalanced_force: r.unbalanced_force,
            sleeper_unbalanced: r.sleeper_unbalanced.unwrap_or(f64::NAN),
            solid_fraction: r.solid_fraction.unwrap_or(f64::NAN),
        }
    }
}

impl StageState {
    /// Before the first stage.
    pub fn new() -> Self {
        StageState {
            index: 0,
            entered: false,
            start_step: 0,
            start_time: 0.0,
            ended: None,
            sleeper_wall: None,
            first_tine: None,
            wall_seconds: 0.0,
            records: Vec::new(),
        }
    }

    /// Moves on to stage `index + 1`, not yet entered.
    pub fn next(&mut self) {
        self.index += 1;
        self.entered = false;
        self.ended = None;
        self.wall_seconds = 0.0;
    }
}

impl Default for StageState {
    fn default() -> Self {
        StageState::new()
    }
}
