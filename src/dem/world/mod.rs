//! The World: bodies, walls, contacts and the clock, and [`World::step`],
//! which runs one step's stages in a fixed order: the first half kick and
//! drift, the walls' motion, the neighbour lists and contact forces, then
//! the second half kick.
//!
//! A step works on scratch copies of the state and commits them only when
//! every value is finite, so a blow-up leaves the world at its last good
//! state. Each stage lives in a file named for its job:
//!
//! - `config`: the settings and their ranges, the choice of time step;
//! - `build`: [`WorldBuilder`], its checks and how bodies are appended;
//! - `edit`: changes to a built world (time step, effects, friction, walls,
//!   bodies added by a stage);
//! - `query`: what a world reports (contacts, bonds, energy, counts);
//! - `step`: the halves of the step and its commit or roll-back;
//! - `neighbours`: the Verlet and near lists and bond creation;
//! - `contacts`: the contact stage (pair and wall laws, the per-body gather);
//! - `guards`: the finiteness and rigid-wall checks that refuse a bad step;
//! - `timestep`: the critical time step estimate.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::clump::rigid::Clumps;
use super::clump::step::ClumpScratch;
use super::clump::surface::ClumpSurfaces;
use super::contact::active::ActiveEffects;
use super::contact::dispatch::LawSet;
use super::contact::near::PairLists;
use super::contact::params::PairTable;
use super::contact::store::PairState;
use super::contact::walls::{WallHistory, WallStore};
use super::error::DemError;
use super::material::Material;
use super::spheres::Spheres;
use super::timers::StepTimers;
use super::wall::{Wall, WallMotionState};

mod build;
mod config;
mod contacts;
mod edit;
mod guards;
mod neighbours;
mod query;
mod step;
#[cfg(test)]
mod tests;
pub mod timestep;

pub use build::WorldBuilder;
pub use config::{TimeStep, WorldConfig, DT_SAFETY, SKIN};
pub use edit::Additions;
pub use query::Energy;
use timestep::Critical;

/// Smallest number of bodies a parallel pass hands to one task: below it,
/// waking another thread costs more than the work.
const PAR_MIN: usize = 4096;

/// Whether a step writes its clump members' new velocities and spins, or
/// leaves them to the next step's first half, which writes them anyway.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MemberVelocities {
    Written,
    LeftForNextStep,
}

/// Working copies for one step; never part of the saved state.
#[derive(Debug, Clone, Default, PartialEq)]
struct Scratch {
    position: Vec<DVec3>,
    velocity: Vec<DVec3>,
    angular_velocity: Vec<DVec3>,
    force: Vec<DVec3>,
    torque: Vec<DVec3>,
    pairs: PairState,
    wall_history: Vec<WallHistory>,
    wall_state: Vec<WallMotionState>,
    clumps: ClumpScratch,
}

/// A DEM world: everything that defines its state, serialisable as a snapshot.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct World {
    /// Settings it was built with.
    pub config: WorldConfig,
    /// Materials.
    pub materials: Vec<Material>,
    table: PairTable,
    laws: LawSet,
    active: ActiveEffects,
    /// Spheres: free ones, then clump members.
    pub spheres: Spheres,
    /// Rigid clumps (their members are spheres in `bodies`).
    pub clumps: Clumps,
    /// The surfaces clumps are drawn with (apart from `clumps`, which each
    /// step copies).
    pub surfaces: ClumpSurfaces,
    /// Walls.
    pub walls: Vec<Wall>,
    dt: f64,
    critical: Critical,
    time: f64,
    steps: u64,
    neighbours: PairLists,
    wall_store: WallStore,
    position_at_build: Vec<DVec3>,
    needs_rebuild: bool,
    /// True while the clump members' velocities and spins in `spheres` are
    /// those of the last step's first half, left to the next step: only
    /// inside [`World::run`] and [`World::run_driven`], which write them
    /// before they return.
    #[serde(skip)]
    members_behind: bool,
    #[serde(skip)]
    scratch: Scratch,
    /// Stage timers (not saved).
    #[serde(skip)]
    pub timers: StepTimers,
}

impl World {
    /// Time step in use, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Critical time step estimate (before safety) and what limits it.
    pub fn critical(&self) -> &Critical {
        &self.critical
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Completed steps.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Runs `n` steps, stopping at the first error; the world it leaves is
    /// the one `n` calls of [`World::step`] leave, to the last bit.
    ///
    /// The loop runs on a rayon worker, so the parallel stages inside each step
    /// fork from there instead of being injected into the pool from outside
    /// (which costs a sleep and a wake-up per stage). Between its steps the
    /// clump members' velocities are left to the next step's first half,
    /// which writes them before anything reads them, and written once at the
    /// end: a stone's members cost one write a step instead of two.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        self.run_driven(n, |_| true).map(|_| ())
    }

    /// Runs up to `n` steps, calling `before` ahead of each (how `tamping`
    /// sets its walls' motions); stops early, without stepping, when `before`
    /// returns false. Returns the steps run.
    ///
    /// As in [`World::run`], from its second call on the clump members'
    /// velocities and spins that `before` sees are those of the last step's
    /// first half (the walls, the clumps themselves and every position are
    /// the step's end); they are the step's end again when this returns.
    pub fn run_driven(
        &mut self,
        n: u64,
        mut before: impl FnMut(&mut World) -> bool + Send,
    ) -> Result<u64, DemError> {
        let result = rayon::scope(|_| {
            for k in 0..n {
                if !before(self) {
                    return Ok(k);
                }
                self.advance(MemberVelocities::LeftForNextStep)?;
            }
            Ok(n)
        });
        self.catch_up_members();
        result
    }

    /// Advances one time step. On error the world keeps its last good state.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.advance(MemberVelocities::Written)
    }

    /// One step, its clump members' new velocities written or left to the
    /// next step as `members` says.
    fn advance(&mut self, members: MemberVelocities) -> Result<(), DemError> {
        self.timers.begin_step();
        let dt = self.dt;
        let drift = self.kick_and_drift(dt);
        let t_new = self.time + dt;
        self.move_walls_first_half(t_new, dt);
        let result = self
            .contact_stage(dt, Some(drift.moved))
            .and_then(|forces_finite| {
                self.kick_second_half(dt, forces_finite, drift.positions_finite, members)
            });
        match result {
            Ok(()) => {
                self.commit(t_new, members);
                Ok(())
            }
            Err(e) => {
                self.roll_back();
                Err(e)
            }
        }
    }
}
