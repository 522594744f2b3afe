//! The World: bodies, walls, contacts and the clock; `step()` runs the stages
//! in a fixed order (integrate → walls move → neighbour → contacts → integrate).
//!
//! A step works on scratch copies of the state and commits them only when every
//! value is finite, so a blow-up leaves the world at its last good state.

use fearless_simd::{Level, Simd};
use glam::{DQuat, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::body::{Bodies, SphereSpec};
use super::buffers::resize_tight;
use super::clump::rigid::{ClumpSpec, Clumps, FREE};
use super::clump::step::ClumpScratch;
use super::clump::surface::ClumpSurfaces;
use super::contact::law::{dispatch, dispatch_bonded, BodyView, LawSet, PairTable};
use super::contact::law::{MixedLaw, NormalLaw};
use super::contact::near::{near_skin, PairLists, VerletInputs};
use super::contact::pairs::{PairHistory, PairInputs, PairStage};
use super::contact::store::{PairState, PairStore, PairSums};
use super::contact::walls::{WallHistory, WallInputs, WallStage, WallStore};
use super::domain::Domain;
use super::effects::{ActiveEffects, EffectSwitches};
use super::error::DemError;
use super::grid::Periodicity;
use super::integrate::{
    kick, kick_drift, sum_is_finite, AllFree, Drifted, KickInputs, Moved, StepStart, VerletCheck,
};
use super::material::{Interaction, LawKind, Material, PairParams};
use super::timers::{Stage, StageTimers};
use super::timestep::{critical_time_step, damping_factor, Critical};
use super::wall::{Motion, Pose, RigidWall, Wall, WallMotionState};

/// Smallest number of bodies a parallel pass hands to one task: below it,
/// waking another thread costs more than the work.
const PAR_MIN: usize = 4096;

/// The gather skips the pairs that do not touch when fewer than one listed
/// pair in this many touches (a falling or loose bed; a settled packing
/// touches in about six of ten).
const SPARSE_BELOW: usize = 4;

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// Safety × critical estimate.
    Auto,
    /// A given step, refused when above the critical estimate.
    Fixed(f64),
    /// A given step, used even above the critical estimate.
    Forced(f64),
}

/// World-wide settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Gravity, m/s² (default −9.81 ẑ).
    pub gravity: DVec3,
    /// Simulation box and periodic axes.
    pub domain: Domain,
    /// Verlet skin, m (default 5 mm).
    pub skin: f64,
    /// Time step choice (default automatic).
    pub time_step: TimeStep,
    /// Safety factor on the critical time step (default 0.2).
    pub dt_safety: f64,
    /// Effects switched on.
    pub effects: EffectSwitches,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            gravity: DVec3::new(0.0, 0.0, -9.81),
            domain: Domain::new(DVec3::ZERO, DVec3::ONE),
            skin: 0.005,
            time_step: TimeStep::Auto,
            dt_safety: 0.2,
            effects: EffectSwitches::default(),
        }
    }
}

/// Collects materials, interactions, bodies and walls, then checks and builds a [`World`].
#[derive(Debug, Clone, Default)]
pub struct WorldBuilder {
    config: WorldConfig,
    materials: Vec<Material>,
    interactions: Vec<(usize, usize, Interaction)>,
    spheres: Vec<SphereSpec>,
    clumps: Vec<ClumpSpec>,
    walls: Vec<Wall>,
}

impl WorldBuilder {
    /// Starts a world with these settings.
    pub fn new(config: WorldConfig) -> Self {
        WorldBuilder {
            config,
            ..Default::default()
        }
    }

    /// Adds a material, returning its index.
    pub fn material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// Sets the interaction between materials `a` and `b` (symmetric).
    pub fn interaction(&mut self, a: usize, b: usize, law: Interaction) -> &mut Self {
        self.interactions.push((a, b, law));
        self
    }

    /// Adds a sphere, returning its body index.
    pub fn sphere(&mut self, spec: SphereSpec) -> usize {
        self.spheres.push(spec);
        self.spheres.len() - 1
    }

    /// Adds a rigid clump, returning its clump index. Its member spheres follow
    /// all free spheres in the world's sphere order.
    pub fn clump(&mut self, spec: ClumpSpec) -> usize {
        self.clumps.push(spec);
        self.clumps.len() - 1
    }

    /// Adds a wall, returning its index.
    pub fn wall(&mut self, wall: Wall) -> usize {
        self.walls.push(wall);
        self.walls.len() - 1
    }

    /// Validates everything and builds the world (initial forces included).
    pub fn build(self) -> Result<World, DemError> {
        let n_mat = self.materials.len();
        for m in &self.materials {
            m.validate()?;
        }
        let mut table: Vec<Option<PairParams>> = vec![None; n_mat * n_mat];
        for (a, b, law) in &self.interactions {
            if *a >= n_mat || *b >= n_mat {
                return Err(bad_material("interaction material", (*a).max(*b), n_mat));
            }
            let between = format!(
                "'{}'–'{}'",
                self.materials[*a].name, self.materials[*b].name
            );
            law.validate(&between)?;
            let params = PairParams::new(&self.materials[*a], &self.materials[*b], law);
            table[a * n_mat + b] = Some(params);
            table[b * n_mat + a] = Some(params);
        }
        let mut bodies = Bodies::default();
        let mut clumps = Clumps::default();
        let mut surfaces = ClumpSurfaces::default();
        append_bodies(
            &self.spheres,
            &self.clumps,
            &self.materials,
            &mut bodies,
            (&mut clumps, &mut surfaces),
        )?;
        check_walls(&self.walls, 0, &self.materials)?;
        check_interactions(&bodies, &self.walls, &self.materials, &table)?;
        let cfg = self.config;
        if !(cfg.skin >= 0.0 && cfg.skin.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: "skin".into(),
                key: "skin",
                value: cfg.skin,
                allowed: ">= 0 m".into(),
            });
        }
        if !(cfg.dt_safety > 0.0 && cfg.dt_safety <= 1.0) {
            return Err(DemError::InvalidParameter {
                what: "dt_safety".into(),
                key: "dt_safety",
                value: cfg.dt_safety,
                allowed: "0 < dt_safety <= 1".into(),
            });
        }
        if !(0.0..1.0).contains(&cfg.effects.local_damping) {
            return Err(DemError::InvalidParameter {
                what: "local_damping".into(),
                key: "local_damping",
                value: cfg.effects.local_damping,
                allowed: "0 <= local_damping < 1".into(),
            });
        }
        if cfg.effects.bonds {
            if let Some(gap) = table
                .iter()
                .flatten()
                .filter_map(|p| p.bond)
                .map(|b| b.creation_gap)
                .find(|&g| g > cfg.skin)
            {
                return Err(DemError::InvalidParameter {
                    what: "bond creation_gap".into(),
                    key: "creation_gap",
                    value: gap,
                    allowed: format!("<= the neighbour skin ({} m)", cfg.skin),
                });
            }
        }
        let critical = critical_time_step(&bodies, &clumps, &self.materials, &table, &self.walls);
        let dt = choose_time_step(&cfg, &critical)?;
        let kinds: Vec<LawKind> = table.iter().flatten().map(|p| p.kind).collect();
        let laws = if kinds.iter().all(|&k| k == LawKind::Linear) && !kinds.is_empty() {
            LawSet::Linear
        } else if kinds.iter().all(|&k| k == LawKind::Hertz) {
            LawSet::Hertz
        } else {
            LawSet::Mixed
        };
        let mut world = World {
            active: ActiveEffects::resolve(&cfg.effects, &table),
            config: cfg,
            materials: self.materials,
            table,
            laws,
            bodies,
            clumps,
            surfaces,
            walls: self.walls,
            dt,
            critical,
            time: 0.0,
            steps: 0,
            pairs: PairLists::default(),
            wall_contacts: WallStore::default(),
            position_at_build: Vec::new(),
            needs_rebuild: true,
            scratch: Scratch::default(),
            timers: StageTimers::default(),
        };
        for w in &mut world.walls {
            w.update_geometry();
        }
        world.initial_forces()?;
        Ok(world)
    }
}

fn choose_time_step(cfg: &WorldConfig, critical: &Critical) -> Result<f64, DemError> {
    let auto = cfg.dt_safety * critical.dt;
    match cfg.time_step {
        TimeStep::Auto if auto.is_finite() => Ok(auto),
        TimeStep::Auto => Err(DemError::InvalidParameter {
            what: "dt = \"auto\"".into(),
            key: "dt",
            value: f64::INFINITY,
            allowed: "a world with contacts to estimate from, or a fixed dt".into(),
        }),
        TimeStep::Fixed(dt) | TimeStep::Forced(dt) if !(dt > 0.0 && dt.is_finite()) => {
            Err(DemError::InvalidParameter {
                what: "dt".into(),
                key: "dt",
                value: dt,
                allowed: "> 0 s".into(),
            })
        }
        TimeStep::Fixed(dt) if dt > critical.dt => Err(DemError::TimeStepTooLarge {
            given: dt,
            critical: critical.dt,
            safety: cfg.dt_safety,
            limit: critical.limit.clone(),
        }),
        TimeStep::Fixed(dt) | TimeStep::Forced(dt) => Ok(dt),
    }
}

/// Bodies and walls to add to a running world ([`World::extend`]).
#[derive(Debug, Clone, Default)]
pub struct Additions {
    /// Free spheres.
    pub spheres: Vec<SphereSpec>,
    /// Rigid clumps.
    pub clumps: Vec<ClumpSpec>,
    /// Walls.
    pub walls: Vec<Wall>,
}

/// Energy of a world, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Translational + rotational kinetic energy of the bodies.
    pub kinetic: f64,
    /// Gravitational potential energy, −Σ m g·x.
    pub potential: f64,
    /// Elastic energy stored in normal contact springs.
    pub elastic: f64,
}

impl Energy {
    /// Sum of the parts.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential + self.elastic
    }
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
    table: Vec<Option<PairParams>>,
    laws: LawSet,
    active: ActiveEffects,
    /// Spheres: free ones, then clump members.
    pub bodies: Bodies,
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
    pairs: PairLists,
    wall_contacts: WallStore,
    position_at_build: Vec<DVec3>,
    needs_rebuild: bool,
    #[serde(skip)]
    scratch: Scratch,
    /// Stage timers (not saved).
    #[serde(skip)]
    pub timers: StageTimers,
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

    /// Changes the time step (same rules as at build: refused above critical unless `force`).
    pub fn set_time_step(&mut self, choice: TimeStep) -> Result<(), DemError> {
        self.critical = critical_time_step(
            &self.bodies,
            &self.clumps,
            &self.materials,
            &self.table,
            &self.walls,
        );
        let mut cfg = self.config;
        cfg.time_step = choice;
        let dt = choose_time_step(&cfg, &self.critical)?;
        if dt != self.dt && self.dt > 0.0 {
            self.rescale_rate_memories(dt / self.dt);
        }
        self.dt = dt;
        self.config = cfg;
        Ok(())
    }

    /// Carries the contacts' dashpot memories (`h F − δ̇/2`, h = dt / (2 m*))
    /// over to a step `ratio` times the old. Read unchanged with the new step
    /// they would predict every loaded contact to open or close at
    /// (h_old − h_new) F, and its dashpot would kick a packing at rest. The
    /// δ̇/2 part is rescaled too; it is small where the forces are balanced,
    /// and the one-step prediction error it leaves is of order δ̇ dt.
    fn rescale_rate_memories(&mut self, ratio: f64) {
        for m in &mut self.pairs.store.state.rate_memory {
            *m *= ratio;
        }
        for h in &mut self.wall_contacts.history {
            for m in &mut h.rate_memory[..h.count as usize] {
                *m *= ratio;
            }
        }
    }

    /// Switches effects on or off from the next step on. Histories of effects
    /// switched on start from zero; those of effects switched off are dropped.
    pub fn set_effects(&mut self, switches: EffectSwitches) -> Result<(), DemError> {
        if !(0.0..1.0).contains(&switches.local_damping) {
            return Err(DemError::InvalidParameter {
                what: "local_damping".into(),
                key: "local_damping",
                value: switches.local_damping,
                allowed: "0 <= local_damping < 1".into(),
            });
        }
        self.config.effects = switches;
        self.resolve_effects();
        Ok(())
    }

    /// Resolves the effects the step runs against the switches and the laws
    /// in use ([`ActiveEffects::resolve`]), from the next step on, when they
    /// changed: histories of effects switched on start from zero; those of
    /// effects switched off are dropped, and with friction off the
    /// tangential springs that other histories keep (bonded worlds, walls)
    /// go back to zero length, as a zero cap would have left them.
    pub(crate) fn resolve_effects(&mut self) {
        let active = ActiveEffects::resolve(&self.config.effects, &self.table);
        if active == self.active {
            return;
        }
        let friction_off = self.active.friction && !active.friction;
        self.active = active;
        // bonds are made from the whole Verlet list, so the near list goes
        if self.near_skin().is_none() && !self.pairs.widen() {
            self.needs_rebuild = true;
        }
        let keep = active.histories();
        let n = self.pairs.store.pairs.len();
        self.pairs.store.state.resize(n, keep);
        resize_tight(
            &mut self.pairs.store.rolling_out,
            if keep.rolling { n } else { 0 },
            DVec3::ZERO,
        );
        if friction_off {
            self.pairs.store.state.release_springs();
            for h in &mut self.wall_contacts.history {
                h.release_springs();
            }
        }
    }

    /// Coulomb friction between materials `a` and `b` (none without an interaction).
    pub fn friction(&self, a: usize, b: usize) -> Option<f64> {
        let n = self.materials.len();
        (a < n && b < n)
            .then(|| self.table[a * n + b].map(|p| p.friction))
            .flatten()
    }

    /// Sets the Coulomb friction between materials `a` and `b` from the next
    /// step on (what a compaction stage does with μ = 0). A pair without an
    /// interaction is left as it is. The kernels follow the laws, as at the
    /// build ([`ActiveEffects::resolve`]): with every μ zero the world runs
    /// the frictionless kernel, with its springs at zero length; a μ above
    /// zero brings the frictional one back, springs starting from zero.
    /// While some μ stays above zero the springs are kept and slide at the
    /// new cap.
    ///
    /// Why not keep the frictional kernel at μ = 0: its springs, capped at
    /// zero force, all stay at zero length, so it computes the same forces,
    /// but every contact falls off its four-lane path (a zero cap is off
    /// the common case) and is done twice, the second time one by one. In
    /// the shape study's compaction under the lid, its contact stage took a
    /// fifth longer.
    pub fn set_friction(&mut self, a: usize, b: usize, friction: f64) -> Result<(), DemError> {
        let n = self.materials.len();
        if a >= n || b >= n {
            return Err(DemError::InvalidParameter {
                what: "friction material".into(),
                key: "material",
                value: a.max(b) as f64,
                allowed: format!("a material index below {n}"),
            });
        }
        if !(friction >= 0.0 && friction.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: "friction".into(),
                key: "friction",
                value: friction,
                allowed: ">= 0".into(),
            });
        }
        for (i, j) in [(a, b), (b, a)] {
            if let Some(p) = self.table[i * n + j].as_mut() {
                p.friction = friction;
            }
        }
        self.resolve_effects();
        Ok(())
    }

    /// Gives wall `w` a new motion, starting now from its current pose.
    pub fn set_wall_motion(&mut self, w: usize, motion: Motion) {
        let wall = &mut self.walls[w];
        wall.motion = match motion {
            Motion::Prescribed { path, .. } => Motion::Prescribed {
                path,
                start_time: self.time,
                start_pose: wall.pose,
            },
            other => other,
        };
    }

    /// Takes wall `w` out of the world from the next step on: its contacts
    /// and bonds end (the neighbour lists are built again without it), and it
    /// stops moving where it is. It stays in `walls` as [`Motion::Withdrawn`],
    /// so no other wall's index changes. The time step stays as it is: a wall
    /// that leaves can only lower the wall speed bound.
    pub fn withdraw_wall(&mut self, w: usize) {
        let wall = &mut self.walls[w];
        wall.motion = Motion::Withdrawn;
        wall.velocity = DVec3::ZERO;
        wall.angular_velocity = DVec3::ZERO;
        wall.force = DVec3::ZERO;
        wall.moment = DVec3::ZERO;
        wall.stiffness = 0.0;
        self.needs_rebuild = true;
    }

    /// Adds bodies and walls after those the world has (what a stage adds:
    /// ballast, a sleeper, tines), checked as at build. Everything already
    /// there keeps its state, forces and contact histories; prescribed motions
    /// of the new walls start now; the critical time step is estimated again
    /// (and an automatic step follows it). The new bodies start without force,
    /// and they and the new walls first act at the next step's contact
    /// evaluation, as any contact that begins during a step does: evaluating
    /// forces here would give the resting contacts a force other than the
    /// step's own (its dashpot looks half a step ahead) and kick them.
    /// Bonds are made only at build. Returns the engine indices of the new
    /// walls; on error the world is left as it was.
    pub fn extend(&mut self, add: Additions) -> Result<std::ops::Range<usize>, DemError> {
        let saved = self.clone();
        let result = self.try_extend(add);
        if result.is_err() {
            *self = saved;
        }
        result
    }

    fn try_extend(&mut self, add: Additions) -> Result<std::ops::Range<usize>, DemError> {
        append_bodies(
            &add.spheres,
            &add.clumps,
            &self.materials,
            &mut self.bodies,
            (&mut self.clumps, &mut self.surfaces),
        )?;
        let first = self.walls.len();
        check_walls(&add.walls, first, &self.materials)?;
        self.walls.extend(add.walls);
        check_interactions(&self.bodies, &self.walls, &self.materials, &self.table)?;
        for w in first..self.walls.len() {
            self.walls[w].update_geometry();
            let motion = self.walls[w].motion.clone();
            self.set_wall_motion(w, motion);
        }
        // the same choice of step, estimated again for what came in
        self.set_time_step(self.config.time_step)?;
        self.needs_rebuild = true;
        Ok(first..self.walls.len())
    }

    /// Runs `n` steps, stopping at the first error.
    ///
    /// The loop runs on a rayon worker, so the parallel stages inside each step
    /// fork from there instead of being injected into the pool from outside
    /// (which costs a sleep and a wake-up per stage).
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        rayon::scope(|_| {
            for _ in 0..n {
                self.step()?;
            }
            Ok(())
        })
    }

    /// Runs up to `n` steps, calling `before` ahead of each (how `tamping`
    /// sets its walls' motions); stops early, without stepping, when `before`
    /// returns false. Returns the steps run.
    pub fn run_driven(
        &mut self,
        n: u64,
        mut before: impl FnMut(&mut World) -> bool + Send,
    ) -> Result<u64, DemError> {
        rayon::scope(|_| {
            for k in 0..n {
                if !before(self) {
                    return Ok(k);
                }
                self.step()?;
            }
            Ok(n)
        })
    }

    /// Touching sphere–sphere pairs at the last step: (first, second, force on first, overlap).
    pub fn pair_contacts(&self) -> impl Iterator<Item = (usize, usize, DVec3, f64)> + '_ {
        let period = Periodicity::of(&self.config.domain);
        let b = &self.bodies;
        self.pairs
            .store
            .pairs
            .iter()
            .zip(&self.pairs.store.out)
            .zip(&self.pairs.store.state.touching)
            .filter(|(_, &t)| t)
            .map(move |(([i, j], o), _)| {
                let (i, j) = (*i as usize, *j as usize);
                let d = period.min_image(b.position[j] - b.position[i]).length();
                (i, j, o.force, b.radius[i] + b.radius[j] - d)
            })
    }

    /// Touching sphere–wall contacts at the last step, one per (body, wall):
    /// (body, engine wall index, force on the body, centre-to-contact arm).
    pub fn wall_contacts(&self) -> impl Iterator<Item = (usize, usize, DVec3, DVec3)> + '_ {
        self.wall_contacts
            .slots
            .iter()
            .zip(&self.wall_contacts.out)
            .filter(|(_, o)| o.contacts > 0)
            .map(|(s, o)| (s.body as usize, s.wall as usize, o.force, o.arm))
    }

    /// Intact contact bonds: (first, second, force on first).
    pub fn bonds(&self) -> impl Iterator<Item = (usize, usize, DVec3)> + '_ {
        let st = &self.pairs.store.state;
        self.pairs
            .store
            .pairs
            .iter()
            .zip(&self.pairs.store.out)
            .zip(&st.bonded)
            .filter(|(_, &b)| b)
            .map(|(([i, j], o), _)| (*i as usize, *j as usize, o.force))
    }

    /// Intact sphere–wall bonds: (body, wall, force on the body).
    pub fn wall_bonds(&self) -> impl Iterator<Item = (usize, usize, DVec3)> + '_ {
        let store = &self.wall_contacts;
        store
            .slots
            .iter()
            .zip(&store.history)
            .zip(&store.out)
            .filter(|((_, h), _)| h.bonded)
            .map(|((s, _), o)| (s.body as usize, s.wall as usize, o.force))
    }

    /// Number of pairs the contact stage looks at each step: the near pairs
    /// of the Verlet list (`contact::near`), or all of it in a world with
    /// bonds.
    pub fn neighbour_pairs(&self) -> usize {
        self.pairs.store.pairs.len()
    }

    /// Number of touching contacts (pairs plus sphere–wall contacts).
    pub fn contact_count(&self) -> usize {
        self.pairs.store.touching()
            + self
                .wall_contacts
                .out
                .iter()
                .map(|o| o.contacts as usize)
                .sum::<usize>()
    }

    /// Deepest overlap of the last step, m.
    pub fn max_overlap(&self) -> f64 {
        let pairs = self.pair_contacts().map(|c| c.3).fold(0.0, f64::max);
        self.wall_contacts
            .out
            .iter()
            .map(|o| o.overlap)
            .fold(pairs, f64::max)
    }

    /// Heap bytes held by the state (capacities), scratch included.
    pub fn heap_bytes(&self) -> usize {
        let v3 = std::mem::size_of::<DVec3>();
        let s = &self.scratch;
        self.bodies.heap_bytes()
            + self.pairs.heap_bytes()
            + self.wall_contacts.heap_bytes()
            + self.position_at_build.capacity() * v3
            + (s.position.capacity()
                + s.velocity.capacity()
                + s.angular_velocity.capacity()
                + s.force.capacity()
                + s.torque.capacity())
                * v3
            + s.pairs.heap_bytes()
            + s.wall_history.capacity() * std::mem::size_of::<WallHistory>()
    }

    /// Kinetic, gravitational and elastic (normal springs) energy.
    pub fn energy(&self) -> Energy {
        let b = &self.bodies;
        let c = &self.clumps;
        let potential = (0..b.len())
            .map(|i| -b.mass[i] * self.config.gravity.dot(b.position[i]))
            .sum::<f64>()
            + (0..c.len())
                .map(|k| -c.mass[k] * self.config.gravity.dot(c.motion.position[k]))
                .sum::<f64>();
        let period = Periodicity::of(&self.config.domain);
        let n_mat = self.materials.len();
        let spring = MixedLaw::elastic_energy;
        let mut elastic = 0.0;
        for [i, j] in &self.pairs.store.pairs {
            let (i, j) = (*i as usize, *j as usize);
            let d = period.min_image(b.position[j] - b.position[i]).length();
            let reach = b.radius[i] + b.radius[j];
            if d < reach {
                let p =
                    self.table[b.material[i] as usize * n_mat + b.material[j] as usize].as_ref();
                if let Some(p) = p {
                    elastic += spring(p, reach - d, b.radius[i] * b.radius[j] / reach);
                }
            }
        }
        for (s, o) in self.wall_contacts.slots.iter().zip(&self.wall_contacts.out) {
            if o.contacts > 0 {
                let i = s.body as usize;
                let m = self.walls[s.wall as usize].material as usize;
                if let Some(p) = self.table[b.material[i] as usize * n_mat + m].as_ref() {
                    elastic += spring(p, o.overlap, b.radius[i]);
                }
            }
        }
        Energy {
            kinetic: self.kinetic_energy(),
            potential,
            elastic,
        }
    }

    /// Advances one time step. On error the world keeps its last good state.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.timers.begin_step();
        let n = self.bodies.len();
        let dt = self.dt;
        let near = self.near_skin();
        let s = &mut self.scratch;
        for v in [
            &mut s.position,
            &mut s.velocity,
            &mut s.angular_velocity,
            &mut s.force,
            &mut s.torque,
        ] {
            v.resize(n, DVec3::ZERO);
        }
        let kick_inputs = KickInputs {
            inv_mass: &self.bodies.inv_mass,
            inv_inertia: &self.bodies.inv_inertia,
            gravity: self.config.gravity,
            local_damping: self.active.local_damping,
        };
        let b = &self.bodies;
        let near = near.map(|skin| (self.pairs.position_at_filter(), skin));
        let verlet = VerletCheck::new(&self.position_at_build, self.config.skin, near, n);
        let drift = self.timers.time(Stage::Integrate, || {
            let start = StepStart {
                position: &b.position,
                velocity: &b.velocity,
                angular_velocity: &b.angular_velocity,
                force: &b.force,
                torque: &b.torque,
            };
            let out = Drifted {
                position: &mut s.position,
                velocity: &mut s.velocity,
                angular_velocity: &mut s.angular_velocity,
            };
            if self.clumps.is_empty() {
                kick_drift(&kick_inputs, &start, dt, out, &AllFree, &verlet)
            } else {
                s.clumps.first_half(&self.clumps, &kick_inputs, dt);
                let members = s.clumps.members(&self.clumps, &self.config.domain);
                kick_drift(&kick_inputs, &start, dt, out, &members, &verlet)
            }
        });
        // walls are few; a copy of their moving parts restores them after a failed step
        s.wall_state.clear();
        s.wall_state
            .extend(self.walls.iter().map(Wall::motion_state));
        let t_new = self.time + dt;
        let gravity = self.config.gravity;
        self.timers.time(Stage::Walls, || {
            for w in &mut self.walls {
                move_wall_first_half(w, t_new, dt, gravity);
            }
        });
        let result = self
            .contact_stage(dt, Some(drift.moved))
            .and_then(|forces_finite| self.finish_step(dt, forces_finite, drift.positions_finite));
        match result {
            Ok(()) => {
                let s = &mut self.scratch;
                let b = &mut self.bodies;
                std::mem::swap(&mut b.position, &mut s.position);
                std::mem::swap(&mut b.velocity, &mut s.velocity);
                std::mem::swap(&mut b.angular_velocity, &mut s.angular_velocity);
                std::mem::swap(&mut b.force, &mut s.force);
                std::mem::swap(&mut b.torque, &mut s.torque);
                std::mem::swap(&mut self.pairs.store.state, &mut s.pairs);
                std::mem::swap(&mut self.wall_contacts.history, &mut s.wall_history);
                std::mem::swap(&mut self.clumps.motion, &mut s.clumps.motion);
                self.time = t_new;
                self.steps += 1;
                Ok(())
            }
            Err(e) => {
                for (w, saved) in self.walls.iter_mut().zip(&self.scratch.wall_state) {
                    w.restore_motion(saved);
                }
                self.needs_rebuild = true;
                self.pairs.store.clear_outputs();
                Err(e)
            }
        }
    }

    /// Neighbour check and rebuild, then pair and wall contacts into scratch;
    /// returns whether every force and torque is certainly finite
    /// ([`sum_is_finite`]). `displaced` is the drift pass's
    /// [`VerletCheck`] of the bodies, if it made one.
    fn contact_stage(&mut self, dt: f64, displaced: Option<Moved>) -> Result<bool, DemError> {
        let started = std::time::Instant::now();
        let rebuild = self.rebuild_if_needed(displaced);
        self.timers.add(Stage::Neighbour, started.elapsed());
        let rebuild = rebuild?;
        if rebuild {
            self.timers.rebuilds += 1;
        }
        let ctx = LawContext {
            table: PairTable {
                entries: &self.table,
                n_materials: self.materials.len(),
            },
            active: self.active,
            laws: self.laws,
            dt,
        };
        let s = &mut self.scratch;
        let bodies = &self.bodies;
        let view = BodyView {
            position: &s.position,
            velocity: &s.velocity,
            angular_velocity: &s.angular_velocity,
            radius: &bodies.radius,
            inv_mass: &bodies.inv_mass,
            material: &bodies.material,
        };
        let period = Periodicity::of(&self.config.domain);
        let touching = self.timers.time(Stage::Contacts, || {
            pair_stage(&ctx, view, period, &mut self.pairs.store, &mut s.pairs)
        });
        if !self.walls.is_empty() {
            self.timers.time(Stage::Walls, || {
                wall_stage(
                    &ctx,
                    view,
                    &self.walls,
                    &mut self.wall_contacts,
                    &mut s.wall_history,
                );
            });
        }
        // skipping the pairs that do not touch costs a look at a flag each,
        // and a mispredicted branch wherever touching and not mix
        let sparse = touching < self.pairs.store.pairs.len() / SPARSE_BELOW;
        let forces_finite = self.timers.time(Stage::Contacts, || {
            gather(
                &self.pairs.store,
                sparse.then_some(&s.pairs.touching[..]),
                &self.wall_contacts,
                &bodies.radius,
                &mut s.force,
                &mut s.torque,
            )
        });
        self.timers.time(Stage::Walls, || {
            for w in &mut self.walls {
                w.force = DVec3::ZERO;
                w.moment = DVec3::ZERO;
                w.stiffness = 0.0;
            }
            for (slot, o) in self.wall_contacts.slots.iter().zip(&self.wall_contacts.out) {
                let w = &mut self.walls[slot.wall as usize];
                w.force -= o.force;
                w.moment += o.wall_moment;
                w.stiffness += o.stiffness;
            }
        });
        Ok(forces_finite)
    }

    /// Checks the new forces, applies the second kick and checks the result;
    /// the flags say which arrays the passes that wrote them found certainly
    /// finite, so that only the others are searched.
    fn finish_step(
        &mut self,
        dt: f64,
        forces_finite: bool,
        positions_finite: bool,
    ) -> Result<(), DemError> {
        let step = self.steps + 1;
        let s = &mut self.scratch;
        if let Some(i) = non_finite_unless(forces_finite, &[&s.force, &s.torque]) {
            return Err(self.blow_up(step, i, "contact force or torque is not finite"));
        }
        self.check_rigid_walls(step, dt)?;
        let s = &mut self.scratch;
        let kick_inputs = KickInputs {
            inv_mass: &self.bodies.inv_mass,
            inv_inertia: &self.bodies.inv_inertia,
            gravity: self.config.gravity,
            local_damping: self.active.local_damping,
        };
        let gravity = self.config.gravity;
        let velocities_finite = self.timers.time(Stage::Integrate, || {
            let forces = (&s.force[..], &s.torque[..]);
            let velocities = (&mut s.velocity[..], &mut s.angular_velocity[..]);
            let clumps = &self.clumps;
            if clumps.is_empty() {
                kick(&kick_inputs, forces, dt, velocities, &AllFree)
            } else {
                s.clumps.second_half(clumps, &kick_inputs, dt, forces);
                let members = s.clumps.members(clumps, &self.config.domain);
                kick(&kick_inputs, forces, dt, velocities, &members)
            }
        });
        for w in &mut self.walls {
            move_wall_second_half(w, dt, gravity);
        }
        let s = &self.scratch;
        let moved = &[&s.position[..], &s.velocity, &s.angular_velocity];
        if let Some(i) = non_finite_unless(positions_finite && velocities_finite, moved) {
            return Err(self.blow_up(step, i, "position or velocity is not finite"));
        }
        Ok(())
    }

    /// Refuses the step when a rigid-body wall is too light for the contacts
    /// now holding it. As a mass M on springs of total stiffness K it
    /// oscillates at ω ≤ √(K c), c its [`Wall::contact_compliance`] (1/M for a
    /// wall that only translates); central differences stay stable only while
    /// ω dt < 2 (less with dashpots), and past that its motion would grow
    /// step by step until it is not finite. The bodies' own estimate cannot
    /// foresee this: how many contacts a wall gathers is known only as it runs.
    fn check_rigid_walls(&self, step: u64, dt: f64) -> Result<(), DemError> {
        let n_mat = self.materials.len();
        for (index, w) in self.walls.iter().enumerate() {
            let Motion::RigidBody(body) = &w.motion else {
                continue;
            };
            if w.stiffness <= 0.0 {
                continue;
            }
            let m = w.material as usize;
            let damping = (0..n_mat)
                .filter_map(|b| self.table[m * n_mat + b].as_ref())
                .map(damping_factor)
                .fold(1.0, f64::min);
            let limit = 2.0 * damping / (w.stiffness * w.contact_compliance(body)).sqrt();
            if dt > limit {
                return Err(DemError::WallTooLight {
                    step,
                    last_good: self.steps,
                    wall: index,
                    mass: body.mass,
                    stiffness: w.stiffness,
                    dt,
                    limit,
                });
            }
        }
        Ok(())
    }

    fn blow_up(&self, step: u64, body: usize, what: &str) -> DemError {
        let r = self.bodies.radius[body];
        let deepest = self
            .pair_contacts()
            .filter(|c| c.0 == body || c.1 == body)
            .map(|c| c.3)
            .fold(0.0, f64::max);
        DemError::BlowUp {
            step,
            last_good: self.steps,
            body,
            cause: format!(
                "{what} (deepest overlap {deepest:e} m = {:.3} of its radius; time step {:e} s, critical {:e} s)",
                deepest / r,
                self.dt,
                self.critical.dt
            ),
        }
    }

    /// The near skin ([`near_skin`]) of this world, m; `None` where the
    /// contact stage keeps the whole Verlet list.
    fn near_skin(&self) -> Option<f64> {
        near_skin(self.config.skin, self.active.bonds)
    }

    /// Rebuilds neighbour and wall candidate lists when anything moved more
    /// than skin/2, and filters the near list again when a body moved more
    /// than half the near skin; whether a body did is `displaced` when the
    /// drift pass found it, else looked up here. Returns whether the lists
    /// were rebuilt.
    fn rebuild_if_needed(&mut self, displaced: Option<Moved>) -> Result<bool, DemError> {
        let half_skin = 0.5 * self.config.skin;
        let near_skin = self.near_skin();
        let moved = displaced.unwrap_or_else(|| {
            let position = &self.scratch.position;
            let near = near_skin.map(|skin| (self.pairs.position_at_filter(), skin));
            let verlet = VerletCheck::new(
                &self.position_at_build,
                self.config.skin,
                near,
                position.len(),
            );
            position
                .par_chunks(PAR_MIN)
                .enumerate()
                .map(|(c, x)| verlet.moved(x, c * PAR_MIN))
                .reduce(Moved::default, Moved::or)
        });
        let rebuild = self.needs_rebuild || moved.beyond_half_skin || {
            let reach = self.config.domain.size().length() + self.config.skin;
            self.walls
                .iter()
                .any(|w| w.moved_since_build(reach) > half_skin)
        };
        if rebuild {
            self.rebuild()?;
        }
        let Some(near_skin) = near_skin else {
            return Ok(rebuild);
        };
        if !(rebuild || moved.beyond_half_near_skin) {
            return Ok(false);
        }
        let lists = &mut self.pairs;
        if !lists.verlet_current() {
            // read from a snapshot: the list is the one built where the
            // bodies were at the last build
            let inputs = verlet_inputs(&self.bodies, &self.config, &self.clumps);
            lists.build_verlet(&self.position_at_build, inputs)?;
        }
        let s = &mut self.scratch;
        lists.list_near(
            (&s.position, &self.bodies.radius),
            (Periodicity::of(&self.config.domain), near_skin),
            self.active.histories(),
            &mut s.pairs,
        );
        Ok(rebuild)
    }

    /// Builds the neighbour and wall candidate lists at this step's
    /// positions (wrapped into the domain first); the contact store takes
    /// the whole Verlet list where the world keeps no near list.
    fn rebuild(&mut self) -> Result<(), DemError> {
        let keeps_near_list = self.near_skin().is_some();
        let s = &mut self.scratch;
        let domain = self.config.domain;
        if domain.any_periodic() {
            s.position
                .par_iter_mut()
                .with_min_len(PAR_MIN)
                .for_each(|p| *p = domain.wrap(*p));
        }
        let lists = &mut self.pairs;
        let inputs = verlet_inputs(&self.bodies, &self.config, &self.clumps);
        lists.build_verlet(&s.position, inputs)?;
        if !keeps_near_list {
            lists.list_all(self.bodies.len(), self.active.histories(), &mut s.pairs);
        }
        self.wall_contacts.rebuild(
            &s.position,
            &self.bodies.radius,
            &self.walls,
            self.config.skin,
        );
        self.position_at_build.clone_from(&s.position);
        for w in &mut self.walls {
            w.pose_at_build = w.pose;
        }
        self.needs_rebuild = false;
        Ok(())
    }

    /// Bonds every listed pair whose interaction has a bond and whose gap is
    /// below its creation gap (the list holds every pair within the skin, and
    /// the build checks the creation gap does not exceed it).
    fn create_bonds(&mut self) {
        let period = Periodicity::of(&self.config.domain);
        let (b, n_mat) = (&self.bodies, self.materials.len());
        let state = &mut self.pairs.store.state;
        for (p, [i, j]) in self.pairs.store.pairs.iter().enumerate() {
            let (i, j) = (*i as usize, *j as usize);
            let params =
                self.table[b.material[i] as usize * n_mat + b.material[j] as usize].as_ref();
            let Some(bond) = params.and_then(|p| p.bond) else {
                continue;
            };
            let gap = period.min_image(b.position[j] - b.position[i]).length()
                - b.radius[i]
                - b.radius[j];
            if gap < bond.creation_gap {
                state.bonded[p] = true;
                state.touching[p] = true;
            }
        }
        let table = PairTable {
            entries: &self.table,
            n_materials: n_mat,
        };
        // the wall stage's positions (wrapped into the domain at the rebuild)
        let position = &self.scratch.position;
        let (radius, material) = (&b.radius, &b.material);
        self.wall_contacts
            .create_bonds(position, radius, material, &self.walls, &table);
    }

    /// Contact forces of the initial state, histories frozen (as LAMMPS' setup does).
    fn initial_forces(&mut self) -> Result<(), DemError> {
        self.start_forces(true)
    }

    /// Evaluates the forces of step 0 again, before the first step: what a
    /// change of the contact laws at the start ([`World::set_friction`] for a
    /// first stage of its own friction) needs, so that the first step starts
    /// from forces of the new laws. Refused once the world has stepped.
    pub fn restart_forces(&mut self) -> Result<(), DemError> {
        if self.steps > 0 {
            return Err(DemError::InvalidParameter {
                what: "restart_forces after stepping".into(),
                key: "steps",
                value: self.steps as f64,
                allowed: "0 (only before the first step)".into(),
            });
        }
        self.start_forces(false)
    }

    fn start_forces(&mut self, make_bonds: bool) -> Result<(), DemError> {
        let s = &mut self.scratch;
        s.position.clone_from(&self.bodies.position);
        s.velocity.clone_from(&self.bodies.velocity);
        s.angular_velocity.clone_from(&self.bodies.angular_velocity);
        s.force.resize(self.bodies.len(), DVec3::ZERO);
        s.torque.resize(self.bodies.len(), DVec3::ZERO);
        self.rebuild_if_needed(None)?;
        if make_bonds && self.active.bonds {
            self.create_bonds();
        }
        let forces_finite = self.contact_stage(0.0, None)?;
        let s = &mut self.scratch;
        if let Some(i) = non_finite_unless(forces_finite, &[&s.force, &s.torque]) {
            return Err(self.blow_up(0, i, "initial contact force is not finite"));
        }
        // with dt = 0 no history advanced; the touching flags and wall
        // contacts of the initial state are real state
        let s = &mut self.scratch;
        std::mem::swap(&mut self.bodies.position, &mut s.position);
        std::mem::swap(&mut self.bodies.force, &mut s.force);
        std::mem::swap(&mut self.bodies.torque, &mut s.torque);
        std::mem::swap(&mut self.pairs.store.state, &mut s.pairs);
        std::mem::swap(&mut self.wall_contacts.history, &mut s.wall_history);
        self.clumps.gather(&self.bodies.force, &self.bodies.torque);
        Ok(())
    }

    /// Bodies: free spheres plus clumps (a clump's members are one body).
    pub fn body_count(&self) -> usize {
        let members: usize = self.clumps.count.iter().map(|&n| n as usize).sum();
        self.bodies.len() - members + self.clumps.len()
    }

    /// Kinetic energy of spheres and clumps, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.bodies.kinetic_energy() + self.clumps.kinetic_energy()
    }
}

/// Engine error for a material index out of range.
fn bad_material(what: &str, i: usize, n_mat: usize) -> DemError {
    DemError::InvalidParameter {
        what: what.into(),
        key: "material",
        value: i as f64,
        allowed: format!("a material index below {n_mat}"),
    }
}

/// Checks and appends free spheres, then clumps (and their surfaces), after
/// the bodies already in `bodies` and `clumps`: a world grows only at its
/// end, so every index (contacts, histories, outputs) of what was there
/// stays valid.
fn append_bodies(
    spheres: &[SphereSpec],
    specs: &[ClumpSpec],
    materials: &[Material],
    bodies: &mut Bodies,
    (clumps, surfaces): (&mut Clumps, &mut ClumpSurfaces),
) -> Result<(), DemError> {
    let n_mat = materials.len();
    let first_body = bodies.len();
    for (n, s) in spheres.iter().enumerate() {
        let i = first_body + n;
        if s.material >= n_mat {
            return Err(bad_material(
                &format!("body {i} material"),
                s.material,
                n_mat,
            ));
        }
        if !(s.radius > 0.0 && s.radius.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: format!("body {i} radius"),
                key: "radius",
                value: s.radius,
                allowed: "> 0 m".into(),
            });
        }
        if !(s.position.is_finite() && s.velocity.is_finite() && s.angular_velocity.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: format!("body {i} position/velocity"),
                key: "position",
                value: f64::NAN,
                allowed: "finite values".into(),
            });
        }
        bodies.push_sphere(s, materials[s.material].density);
    }
    if specs.is_empty() && clumps.is_empty() {
        return Ok(());
    }
    // with clumps in the world, every sphere says whether it belongs to one
    let c = clumps;
    c.owner.resize(bodies.len(), FREE);
    c.offset.resize(bodies.len(), DVec3::ZERO);
    let first_clump = c.len();
    let mut surfaces_seen = Vec::new();
    for (n, spec) in specs.iter().enumerate() {
        let k = first_clump + n;
        let bad = |key: &'static str, value: f64, allowed: &str| DemError::InvalidParameter {
            what: format!("clump {k} {key}"),
            key,
            value,
            allowed: allowed.into(),
        };
        if spec.material >= n_mat {
            return Err(bad("material", spec.material as f64, "a material index"));
        }
        if !(spec.mass > 0.0 && spec.mass.is_finite()) {
            return Err(bad("mass", spec.mass, "> 0 kg"));
        }
        if !(spec.inertia.min_element() > 0.0 && spec.inertia.is_finite()) {
            return Err(bad(
                "inertia",
                spec.inertia.min_element(),
                "> 0 kg m² on every axis",
            ));
        }
        if spec.members.is_empty() {
            return Err(bad("members", 0.0, "at least one sphere"));
        }
        if let Some(surface) = &spec.surface {
            if !(surface.scale > 0.0 && surface.scale.is_finite()) {
                return Err(bad("surface scale", surface.scale, "> 0"));
            }
        }
        let q = spec.orientation.normalize();
        if !(q.is_finite()
            && spec.position.is_finite()
            && spec.velocity.is_finite()
            && spec.angular_velocity.is_finite())
        {
            return Err(bad("position", f64::NAN, "finite pose and velocities"));
        }
        c.first.push(bodies.len() as u32);
        c.count.push(spec.members.len() as u32);
        for &(offset, radius) in &spec.members {
            if !(radius > 0.0 && radius.is_finite() && offset.is_finite()) {
                return Err(bad("members", radius, "finite offsets and radii > 0 m"));
            }
            let arm = q * offset;
            let member = SphereSpec {
                radius,
                material: spec.material,
                position: spec.position + arm,
                velocity: spec.velocity + spec.angular_velocity.cross(arm),
                angular_velocity: spec.angular_velocity,
            };
            // members carry no mass of their own (the clump does); their inverse
            // mass is the clump's, which is what a contact with them feels
            bodies.push_sphere(&member, materials[spec.material].density);
            let p = bodies.len() - 1;
            bodies.mass[p] = 0.0;
            bodies.inv_mass[p] = 1.0 / spec.mass;
            bodies.inv_inertia[p] = 0.0;
            c.owner.push(k as u32);
            c.offset.push(offset);
        }
        c.motion.position.push(spec.position);
        c.motion.velocity.push(spec.velocity);
        c.motion.orientation.push(q);
        c.motion
            .momentum
            .push(spec.inertia * (q.inverse() * spec.angular_velocity));
        c.motion.force.push(DVec3::ZERO);
        c.motion.torque.push(DVec3::ZERO);
        c.mass.push(spec.mass);
        c.inertia.push(spec.inertia);
        surfaces.push(spec.surface.as_ref(), &mut surfaces_seen);
    }
    Ok(())
}

/// Checks the materials of `walls`, numbered from `first` in the world.
fn check_walls(walls: &[Wall], first: usize, materials: &[Material]) -> Result<(), DemError> {
    let n_mat = materials.len();
    for (w, wall) in walls.iter().enumerate() {
        if wall.material as usize >= n_mat {
            let what = format!("wall {} material", first + w);
            return Err(bad_material(&what, wall.material as usize, n_mat));
        }
    }
    Ok(())
}

/// Every material pair that can touch needs an interaction.
fn check_interactions(
    bodies: &Bodies,
    walls: &[Wall],
    materials: &[Material],
    table: &[Option<PairParams>],
) -> Result<(), DemError> {
    let n_mat = materials.len();
    let mut used = vec![false; n_mat];
    for &m in &bodies.material {
        used[m as usize] = true;
    }
    let wall_mats: Vec<usize> = walls.iter().map(|w| w.material as usize).collect();
    for a in (0..n_mat).filter(|&a| used[a]) {
        for b in (0..n_mat)
            .filter(|&b| used[b])
            .chain(wall_mats.iter().copied())
        {
            if table[a * n_mat + b].is_none() {
                return Err(DemError::MissingInteraction {
                    a: materials[a].name.clone(),
                    b: materials[b].name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// Pair parameters, effects and step shared by the contact stages.
struct LawContext<'a> {
    table: PairTable<'a>,
    active: ActiveEffects,
    laws: LawSet,
    dt: f64,
}

/// Runs the pair stage into `new`; returns about how many pairs touch.
fn pair_stage(
    ctx: &LawContext,
    bodies: BodyView,
    period: Periodicity,
    store: &mut PairStore,
    new: &mut PairState,
) -> usize {
    let PairStore {
        pairs,
        state: old,
        out,
        rolling_out,
        ..
    } = store;
    new.resize(pairs.len(), old.histories());
    let inputs = PairInputs {
        bodies,
        table: ctx.table,
        period,
        dt: ctx.dt,
        simd: fearless_simd::Level::new(),
    };
    let stage = PairStage {
        inputs: &inputs,
        history: PairHistory {
            pairs,
            old,
            new,
            out,
            rolling_out,
        },
    };
    if ctx.active.bonds {
        dispatch_bonded(ctx.laws, &ctx.active, stage)
    } else {
        dispatch(ctx.laws, &ctx.active, stage)
    }
}

fn wall_stage(
    ctx: &LawContext,
    bodies: BodyView,
    walls: &[Wall],
    store: &mut WallStore,
    history_new: &mut Vec<WallHistory>,
) {
    history_new.resize(store.history.len(), WallHistory::default());
    let inputs = WallInputs {
        bodies,
        walls,
        table: ctx.table,
        dt: ctx.dt,
    };
    let WallStore {
        slots,
        triangles,
        history,
        out,
        ..
    } = store;
    let stage = WallStage {
        inputs: &inputs,
        slots,
        triangles,
        history_old: history,
        history_new,
        out,
    };
    if ctx.active.bonds {
        dispatch_bonded(ctx.laws, &ctx.active, stage);
    } else {
        dispatch(ctx.laws, &ctx.active, stage);
    }
}

/// What a world's Verlet list is built from besides positions, taken from
/// its parts (so that its scratch and lists can be borrowed besides).
fn verlet_inputs<'a>(
    bodies: &'a Bodies,
    config: &'a WorldConfig,
    clumps: &'a Clumps,
) -> VerletInputs<'a> {
    VerletInputs {
        radius: &bodies.radius,
        domain: &config.domain,
        skin: config.skin,
        owner: (!clumps.is_empty()).then_some(&clumps.owner[..]),
    }
}

/// Per-body sums of pair and wall contributions, in a fixed order, reading
/// only the pairs that touch when given this step's flags (walking them,
/// [`PairStore::sums_of_touching`], unless rolling torques are summed too);
/// returns whether every force and torque is certainly finite
/// ([`sum_is_finite`]).
fn gather(
    pairs: &PairStore,
    touching: Option<&[bool]>,
    walls: &WallStore,
    radius: &[f64],
    force: &mut [DVec3],
    torque: &mut [DVec3],
) -> bool {
    const CHUNK: usize = 1024;
    let walked = touching.filter(|_| pairs.rolling_out.is_empty());
    if let Some(touching) = walked {
        pairs.sums_of_touching(touching, force, torque);
    }
    let level = Level::new();
    force
        .par_chunks_mut(CHUNK)
        .zip(torque.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (f, t))| {
            let (base, n) = (c * CHUNK, f.len());
            let radius = &radius[base..base + n];
            if walked.is_some() {
                // the walk left each body's pair torque before its radius factor
                for (t, r) in t.iter_mut().zip(radius) {
                    *t *= *r;
                }
            } else {
                let sums = BodySums {
                    pairs: pairs.sums(base, n),
                    touching,
                    radius,
                };
                fearless_simd::dispatch!(level, simd => sums.write(simd, f, t));
            }
            if !walls.out.is_empty() {
                walls.sums(base, n).add_to(f, t);
            }
            sum_is_finite(f) & sum_is_finite(t)
        })
        .reduce(|| true, |a, b| a & b)
}

/// The pair sums of a run of bodies.
struct BodySums<'a> {
    pairs: PairSums<'a>,
    /// This step's flag per pair, when the pair sums read only the pairs that touch.
    touching: Option<&'a [bool]>,
    radius: &'a [f64],
}

impl BodySums<'_> {
    /// Writes the run's forces and torques into `force` and `torque`. A
    /// method, not a closure, so that the pair sums inline into `simd`'s
    /// target features.
    #[inline(always)]
    fn write<S: Simd>(&self, simd: S, force: &mut [DVec3], torque: &mut [DVec3]) {
        // chosen once per run of bodies, so each choice compiles to a loop of its own
        match self.touching {
            None => self.write_counting(simd, force, torque, |_| true),
            Some(touching) => self.write_counting(simd, force, torque, |p| touching[p]),
        }
    }

    /// [`Self::write`], the pair sums over the pairs that `counts`.
    #[inline(always)]
    fn write_counting<S: Simd>(
        &self,
        simd: S,
        force: &mut [DVec3],
        torque: &mut [DVec3],
        counts: impl Fn(usize) -> bool + Copy,
    ) {
        let n = self.radius.len();
        let (force, torque) = (&mut force[..n], &mut torque[..n]);
        for k in 0..n {
            (force[k], torque[k]) = self.pairs.of(simd, k, self.radius[k], counts);
        }
    }
}

/// [`first_non_finite`], unless the passes that wrote the arrays found them
/// `certain`ly finite ([`sum_is_finite`]).
fn non_finite_unless(certain: bool, arrays: &[&[DVec3]]) -> Option<usize> {
    if certain {
        None
    } else {
        first_non_finite(arrays)
    }
}

/// First body index whose value in any of the arrays is not finite.
///
/// Chunks of bodies are screened by summing their components (a NaN or
/// infinity anywhere makes the sum non-finite), all arrays in one parallel
/// pass (a pass per array cost a fork–join each); the search starts at the
/// first failing chunk.
fn first_non_finite(arrays: &[&[DVec3]]) -> Option<usize> {
    const CHUNK: usize = 4096;
    let n = arrays.iter().map(|a| a.len()).max().unwrap_or(0);
    fn part(a: &[DVec3], c: usize) -> &[DVec3] {
        &a[(c * CHUNK).min(a.len())..((c + 1) * CHUNK).min(a.len())]
    }
    let bad_chunk = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .position_first(|c| arrays.iter().any(|a| !sum_is_finite(part(a, c))))?;
    // earlier chunks are clean; a finite sum that overflowed only moves the search on
    (bad_chunk * CHUNK..n).find(|&i| {
        arrays
            .iter()
            .any(|a| a.get(i).is_some_and(|v| !v.is_finite()))
    })
}

/// Moves a wall to time `t_new`: prescribed poses exactly, other motions by
/// their velocity over the first half of a velocity Verlet step.
fn move_wall_first_half(w: &mut Wall, t_new: f64, dt: f64, gravity: DVec3) {
    match &w.motion {
        Motion::Static | Motion::Withdrawn => return,
        Motion::Prescribed {
            path,
            start_time,
            start_pose,
        } => {
            let at = path.at(t_new - start_time);
            // rates at mid-step, consistent with the bodies' half-step velocities
            let mid = path.at(t_new - 0.5 * dt - start_time);
            w.pose = Pose {
                offset: start_pose.offset + at.pose.offset,
                rotation: (at.pose.rotation * start_pose.rotation).normalize(),
            };
            w.velocity = mid.velocity;
            w.angular_velocity = mid.angular_velocity;
        }
        Motion::Velocity { linear, angular } => {
            w.velocity = *linear;
            w.angular_velocity = *angular;
            w.pose.offset += *linear * dt;
            let turn = *angular * dt;
            if turn != DVec3::ZERO {
                w.pose.rotation = (DQuat::from_scaled_axis(turn) * w.pose.rotation).normalize();
            }
        }
        Motion::Servo(servo) => {
            let reaction = -w.force.dot(servo.direction);
            let speed = if w.stiffness > 0.0 && dt > 0.0 {
                servo.gain * (servo.target - reaction) / (w.stiffness * dt)
            } else {
                servo.max_speed
            };
            w.velocity = servo.direction * speed.clamp(-servo.max_speed, servo.max_speed);
            w.pose.offset += w.velocity * dt;
        }
        Motion::RigidBody(body) => {
            let body = *body;
            kick_rigid_wall(w, &body, dt, gravity);
            w.pose.offset += w.velocity * dt;
            if body.rotates() && w.angular_velocity != DVec3::ZERO {
                let turn = DQuat::from_scaled_axis(w.angular_velocity * dt);
                w.pose.rotation = (turn * w.pose.rotation).normalize();
            }
        }
    }
    w.update_geometry();
}

/// Second half kick of rigid-body walls from the new contact force.
fn move_wall_second_half(w: &mut Wall, dt: f64, gravity: DVec3) {
    if let Motion::RigidBody(body) = w.motion {
        kick_rigid_wall(w, &body, dt, gravity);
    }
}

/// Half kick of a rigid-body wall: its velocity under the force, and its
/// angular velocity under the moment about its pivot on the free rotation
/// axes (zero on the others, whatever motion it had before).
fn kick_rigid_wall(w: &mut Wall, body: &RigidWall, dt: f64, gravity: DVec3) {
    w.velocity += body.acceleration(w.force, gravity) * (0.5 * dt);
    w.angular_velocity = if body.rotates() {
        let alpha = body.angular_acceleration(w.moment, w.angular_velocity, w.pose.rotation);
        (w.angular_velocity + alpha * (0.5 * dt)) * body.free_rotation
    } else {
        DVec3::ZERO
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::wall::WallShape;

    /// A builder of `config` with basalt, its Hertz contacts of friction
    /// `friction` and restitution 0.5.
    fn basalt(config: WorldConfig, friction: f64) -> (WorldBuilder, usize) {
        let mut b = WorldBuilder::new(config);
        let m = b.material(Material {
            name: "basalt".into(),
            density: 2750.0,
            youngs_modulus: 50e9,
            poisson: 0.2,
        });
        b.interaction(m, m, Interaction::hertz(friction, 0.5));
        (b, m)
    }

    #[test]
    fn the_near_list_holds_every_touching_pair_and_is_filtered_between_builds() {
        // a periodic gas of 216 spheres of 10 mm, 4 mm apart, at up to
        // 2 m/s: they collide all the time, and move a near half skin
        // (0.625 mm) every 60 steps or so
        let (mut b, m) = basalt(
            WorldConfig {
                gravity: DVec3::ZERO,
                domain: Domain::new(DVec3::ZERO, DVec3::splat(0.144)).with_periodic([true; 3]),
                ..WorldConfig::default()
            },
            0.6,
        );
        let mut k = 0u64;
        for i in 0..6 {
            for j in 0..6 {
                for l in 0..6 {
                    k += 1;
                    let u = |s: u64| ((k * s) % 1000) as f64 / 500.0 - 1.0;
                    b.sphere(SphereSpec {
                        velocity: DVec3::new(u(7919), u(104729), u(1299709)) * 1.15,
                        ..SphereSpec::at_rest(
                            0.01,
                            m,
                            DVec3::new(i as f64, j as f64, l as f64) * 0.024 + 0.012,
                        )
                    });
                }
            }
        }
        let mut w = b.build().expect("a valid world");
        assert_eq!(w.near_skin(), Some(0.00125));
        let (mut filters, mut shorter, mut touches) = (0, 0, 0);
        let period = Periodicity::of(&w.config.domain);
        for _ in 0..3000 {
            w.step().expect("a stable step");
            let (x, store) = (&w.bodies.position, &w.pairs.store);
            filters += usize::from(w.pairs.position_at_filter() == &x[..]);
            shorter += usize::from(store.pairs.len() < w.pairs.verlet.pairs().count());
            for i in 0..x.len() {
                for j in i + 1..x.len() {
                    if period.min_image(x[j] - x[i]).length() >= 0.02 {
                        continue;
                    }
                    touches += 1;
                    let listed = store.pairs.binary_search(&[i as u32, j as u32]);
                    assert!(
                        listed.is_ok_and(|p| store.state.touching[p]),
                        "step {}: pair ({i}, {j}) touches unlisted",
                        w.steps()
                    );
                }
            }
        }
        let rebuilds = w.timers.rebuilds as usize;
        eprintln!("{touches} touches, {rebuilds} builds, {filters} filterings, {shorter} steps with a shorter list");
        assert!(touches > 3000, "the gas collides: {touches} touches");
        assert!(rebuilds >= 3, "{rebuilds} builds");
        assert!(
            filters > 3 * rebuilds,
            "{filters} filterings, {rebuilds} builds"
        );
        assert_eq!(
            shorter, 3000,
            "the near list is shorter than the Verlet list"
        );
    }

    /// Four columns of two spheres of 10 mm on a floor, each sphere
    /// spinning its own way, their surfaces at up to 0.2 m/s: after a few
    /// hundred steps both the pairs' and the floor's tangential springs are
    /// stretched.
    fn spinning_columns(friction: f64) -> World {
        let (mut b, m) = basalt(
            WorldConfig {
                domain: Domain::new(DVec3::splat(-0.1), DVec3::splat(0.1)),
                ..WorldConfig::default()
            },
            friction,
        );
        for k in 0..8 {
            let (column, level) = ((k / 2) as f64, (k % 2) as f64);
            b.sphere(SphereSpec {
                angular_velocity: DVec3::new(
                    10.0 - 3.0 * k as f64,
                    5.0 * k as f64 - 15.0,
                    k as f64,
                ),
                ..SphereSpec::at_rest(
                    0.01,
                    m,
                    DVec3::new(
                        column * 0.03,
                        0.0,
                        0.01 + level * 0.02 - (1.0 + level) * 1e-7,
                    ),
                )
            });
        }
        b.wall(Wall::new(
            WallShape::Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            m,
        ));
        b.build().expect("a valid world")
    }

    fn floor_springs_stretched(w: &World) -> bool {
        w.wall_contacts
            .history
            .iter()
            .any(|h| h.shear.iter().any(|s| *s != DVec3::ZERO))
    }

    #[test]
    fn at_zero_friction_the_frictionless_kernel_runs_as_the_frictional_one_capped_at_zero() {
        let mut w = spinning_columns(0.5);
        for _ in 0..300 {
            w.step().expect("a stable step");
        }
        assert!(w.active.friction);
        assert!(w.pairs.store.state.shear.iter().any(|s| *s != DVec3::ZERO));
        assert!(floor_springs_stretched(&w));
        // the frictional kernel with μ = 0, as set_friction left it before
        // it resolved the effects
        let mut capped = w.clone();
        capped.table[0].as_mut().expect("basalt on basalt").friction = 0.0;
        w.set_friction(0, 0, 0.0).expect("a valid friction");
        assert!(!w.active.friction, "the frictionless kernel runs");
        assert!(w.pairs.store.state.shear.is_empty(), "no pair springs kept");
        assert!(!floor_springs_stretched(&w), "the floor's springs let go");
        let same = |a: &World, b: &World| {
            a.bodies.position == b.bodies.position
                && a.bodies.velocity == b.bodies.velocity
                && a.bodies.angular_velocity == b.bodies.angular_velocity
        };
        for _ in 0..300 {
            w.step().expect("a stable step");
            capped.step().expect("a stable step");
            assert!(same(&w, &capped), "step {}", w.steps());
        }
        // friction back: the springs start from zero length in both, the
        // capped ones because a zero cap left them there
        w.set_friction(0, 0, 0.5).expect("a valid friction");
        capped.set_friction(0, 0, 0.5).expect("a valid friction");
        assert!(w.active.friction);
        for _ in 0..300 {
            w.step().expect("a stable step");
            capped.step().expect("a stable step");
            assert!(same(&w, &capped), "step {}", w.steps());
        }
        assert!(
            floor_springs_stretched(&w),
            "the floor's springs hold again"
        );
    }

    #[test]
    fn a_checkpoint_of_the_frictional_kernel_at_zero_friction_reads_back_frictionless() {
        use crate::io::checkpoint::{decode, encode, Checkpoint};
        let mut w = spinning_columns(0.5);
        for _ in 0..300 {
            w.step().expect("a stable step");
        }
        w.table[0].as_mut().expect("basalt on basalt").friction = 0.0;
        let saved = Checkpoint {
            program: String::new(),
            scene: String::new(),
            world: w,
            cycle: None,
            stage: None,
        };
        let read = decode(&encode(&saved), std::path::Path::new("old.ckpt"))
            .expect("a valid checkpoint")
            .world;
        assert!(!read.active.friction);
        assert!(read.pairs.store.state.shear.is_empty());
        assert!(!floor_springs_stretched(&read));
    }

    #[test]
    fn a_chunk_sum_flags_every_non_finite_value_and_the_search_clears_an_overflow() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let v = [DVec3::X, DVec3::new(0.0, bad, 0.0), -DVec3::X];
            assert!(!sum_is_finite(&v));
            assert_eq!(non_finite_unless(sum_is_finite(&v), &[&v]), Some(1));
        }
        // finite values whose sum overflows: flagged, then cleared by the search
        let big = [DVec3::splat(f64::MAX); 2];
        assert!(!sum_is_finite(&big));
        assert_eq!(non_finite_unless(sum_is_finite(&big), &[&big]), None);
        assert!(sum_is_finite(&[DVec3::X, -DVec3::X]));
        // at every place of a run longer than the eight partial sums, and
        // infinities of both signs in different partial sums
        for at in 0..40 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut v = vec![DVec3::new(1.0, -2.0, 3.0); 37];
                v[at % 37][at % 3] = bad;
                assert!(!sum_is_finite(&v), "{bad} at {at}");
            }
            let mut v = vec![DVec3::ONE; 37];
            v[at % 37].x = f64::INFINITY;
            v[(at + 5) % 37].y = f64::NEG_INFINITY;
            assert!(!sum_is_finite(&v), "opposite infinities at {at}");
        }
    }

    #[test]
    fn the_first_non_finite_body_is_found_across_arrays_and_chunks() {
        let n = 10_000;
        let mut a = vec![DVec3::ONE; n];
        let mut b = vec![DVec3::ONE; n];
        assert_eq!(first_non_finite(&[&a, &b]), None);
        a[7000].y = f64::INFINITY;
        b[5000].z = f64::NAN;
        assert_eq!(first_non_finite(&[&a, &b]), Some(5000));
        assert_eq!(first_non_finite(&[&a]), Some(7000));
        // finite values whose chunk sum overflows only move the search on
        let mut c = vec![DVec3::splat(1e308); n];
        assert_eq!(first_non_finite(&[&c]), None);
        c[9000].x = f64::NEG_INFINITY;
        assert_eq!(first_non_finite(&[&c, &b[..0]]), Some(9000));
    }
}
