//! Changes to a built world: its time step, effects and friction, its
//! walls' motions, and the bodies and walls a stage adds. Each is checked as
//! at build and takes effect from the next step on.

use glam::DVec3;

use super::build::{append_bodies, check_interactions, check_walls};
use super::config::choose_time_step;
use super::timestep::{critical_time_step, with_wall_at};
use super::{TimeStep, World};
use crate::dem::buffers::resize_tight;
use crate::dem::clump::rigid::ClumpSpec;
use crate::dem::contact::active::ActiveEffects;
use crate::dem::effects::EffectSwitches;
use crate::dem::error::DemError;
use crate::dem::spheres::SphereSpec;
use crate::dem::wall::{Motion, Wall};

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

impl World {
    /// Changes the time step (same rules as at build: refused above critical unless `force`).
    pub fn set_time_step(&mut self, choice: TimeStep) -> Result<(), DemError> {
        self.critical = critical_time_step(
            &self.spheres,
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

    /// The time step [`World::set_time_step`]'s choice comes to once a
    /// wall of material `material` moving at up to `speed` m/s joins the
    /// world (a stage adding tines), its bodies and other walls as they
    /// are: what an estimate needs before the wall is in. A fixed step that
    /// the wall would make too large stays as it is here; the stage refuses it.
    pub fn time_step_with_wall_at(&self, material: usize, speed: f64) -> f64 {
        let critical = with_wall_at(
            &self.critical,
            (&self.spheres, &self.clumps),
            &self.materials,
            &self.table,
            (material, speed),
        );
        choose_time_step(&self.config, &critical).unwrap_or(self.dt)
    }

    /// Carries the contacts' dashpot memories (`h F − δ̇/2`, h = dt / (2 m*))
    /// over to a step `ratio` times the old. Read unchanged with the new step
    /// they would predict every loaded contact to open or close at
    /// (h_old − h_new) F, and its dashpot would kick a packing at rest. The
    /// δ̇/2 part is rescaled too; it is small where the forces are balanced,
    /// and the one-step prediction error it leaves is of order δ̇ dt.
    fn rescale_rate_memories(&mut self, ratio: f64) {
        for m in &mut self.neighbours.store.state.rate_memory {
            *m *= ratio;
        }
        for h in &mut self.wall_store.history {
            for m in &mut h.rate_memory[..h.count as usize] {
                *m *= ratio;
            }
        }
    }

    /// Switches effects on or off from the next step on. Histories of effects
    /// switched on start from zero; those of effects switched off are dropped.
    pub fn set_effects(&mut self, switches: EffectSwitches) -> Result<(), DemError> {
        switches.validate()?;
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
        if self.near_skin().is_none() && !self.neighbours.widen() {
            self.needs_rebuild = true;
        }
        let keep = active.histories();
        let n = self.neighbours.store.pairs.len();
        self.neighbours.store.state.resize(n, keep);
        resize_tight(
            &mut self.neighbours.store.rolling_out,
            if keep.rolling { n } else { 0 },
            DVec3::ZERO,
        );
        if friction_off {
            self.neighbours.store.state.release_springs();
            for h in &mut self.wall_store.history {
                h.release_springs();
            }
        }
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
    /// the common case) and is done twice, the second time one by one.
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
        self.table.update(a, b, |p| p.friction = friction);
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
            (&add.spheres, &add.clumps),
            &self.materials,
            &mut self.spheres,
            (&mut self.clumps, &mut self.surfaces),
        )?;
        let first = self.walls.len();
        check_walls(&add.walls, first, &self.materials)?;
        self.walls.extend(add.walls);
        check_interactions(&self.spheres, &self.walls, &self.materials, &self.table)?;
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
}
