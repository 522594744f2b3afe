//! The halves of a step around its contact stage, and what ends it: the
//! new state committed, or the old one kept.

use glam::DVec3;

use super::guards::non_finite_unless;
use super::{MemberVelocities, World, WorldConfig};
use crate::dem::clump::step::{free_runs, place_member_velocities, MemberFrame};
use crate::dem::contact::active::ActiveEffects;
use crate::dem::error::DemError;
use crate::dem::integrate::{
    kick, kick_drift, DriftCheck, Drifted, KickInputs, StepStart, VerletCheck,
};
use crate::dem::spheres::Spheres;
use crate::dem::timers::StepPart;
use crate::dem::wall::Wall;

impl World {
    /// The first half kick and the drift of every body into scratch, with
    /// what the drift found of the bodies' travel since the last build.
    pub(super) fn kick_and_drift(&mut self, dt: f64) -> DriftCheck {
        let n = self.spheres.len();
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
        let kick_inputs = kick_inputs(&self.spheres, &self.config, &self.active);
        let b = &self.spheres;
        let near = near.map(|skin| (self.neighbours.position_at_filter(), skin));
        let verlet = VerletCheck::new(&self.position_at_build, self.config.skin, near, n);
        let mut found = DriftCheck::NOTHING;
        if !self.clumps.is_empty() {
            let frame = MemberFrame {
                position: &b.position,
                domain: &self.config.domain,
                verlet: &verlet,
            };
            let members = self.timers.time(StepPart::Clumps, || {
                let out = Drifted {
                    position: &mut s.position,
                    velocity: &mut s.velocity,
                    angular_velocity: &mut s.angular_velocity,
                };
                s.clumps
                    .first_half(&self.clumps, (&kick_inputs, dt), out, &frame)
            });
            found = found.and(members);
        }
        self.timers.time(StepPart::Integrate, || {
            let start = StepStart {
                position: &b.position,
                velocity: &b.velocity,
                angular_velocity: &b.angular_velocity,
                force: &b.force,
                torque: &b.torque,
            };
            for run in free_runs(&self.clumps, n) {
                let out = Drifted {
                    position: &mut s.position,
                    velocity: &mut s.velocity,
                    angular_velocity: &mut s.angular_velocity,
                };
                found = found.and(kick_drift(&kick_inputs, &start, dt, out, run, &verlet));
            }
        });
        found
    }

    /// Moves the walls to `t_new`, first keeping a copy of their moving
    /// parts (walls are few) that restores them after a failed step.
    pub(super) fn move_walls_first_half(&mut self, t_new: f64, dt: f64) {
        let s = &mut self.scratch;
        s.wall_state.clear();
        s.wall_state
            .extend(self.walls.iter().map(Wall::motion_state));
        let gravity = self.config.gravity;
        self.timers.time(StepPart::Walls, || {
            for w in &mut self.walls {
                w.move_first_half(t_new, dt, gravity);
            }
        });
    }

    /// Checks the new forces, applies the second half kick and checks the result;
    /// the flags say which arrays the passes that wrote them found certainly
    /// finite, so that only the others are searched. The clump members'
    /// new velocities are left to the next step where `members` says so.
    pub(super) fn kick_second_half(
        &mut self,
        dt: f64,
        forces_finite: bool,
        positions_finite: bool,
        members: MemberVelocities,
    ) -> Result<(), DemError> {
        let step = self.steps + 1;
        let s = &mut self.scratch;
        if let Some(i) = non_finite_unless(forces_finite, &[&s.force, &s.torque]) {
            return Err(self.blow_up(step, i, "contact force or torque is not finite"));
        }
        self.check_rigid_walls(step, dt)?;
        let s = &mut self.scratch;
        let kick_inputs = kick_inputs(&self.spheres, &self.config, &self.active);
        let gravity = self.config.gravity;
        let clumps = &self.clumps;
        let mut velocities_finite = true;
        if !clumps.is_empty() {
            velocities_finite = self.timers.time(StepPart::Clumps, || {
                s.clumps.second_half(
                    clumps,
                    (&kick_inputs, dt),
                    (&s.force, &s.torque),
                    (&mut s.velocity, &mut s.angular_velocity),
                    members == MemberVelocities::Written,
                )
            });
        }
        self.timers.time(StepPart::Integrate, || {
            for run in free_runs(clumps, s.velocity.len()) {
                let forces = (&s.force[..], &s.torque[..]);
                let velocities = (&mut s.velocity[..], &mut s.angular_velocity[..]);
                velocities_finite &= kick(&kick_inputs, forces, dt, velocities, run);
            }
        });
        for w in &mut self.walls {
            w.move_second_half(dt, gravity);
        }
        let s = &self.scratch;
        let moved = &[&s.position[..], &s.velocity, &s.angular_velocity];
        if let Some(i) = non_finite_unless(positions_finite && velocities_finite, moved) {
            return Err(self.blow_up(step, i, "position or velocity is not finite"));
        }
        Ok(())
    }

    /// Makes the scratch state the world's: the step at `t_new` is done.
    pub(super) fn commit(&mut self, t_new: f64, members: MemberVelocities) {
        let s = &mut self.scratch;
        let b = &mut self.spheres;
        std::mem::swap(&mut b.position, &mut s.position);
        std::mem::swap(&mut b.velocity, &mut s.velocity);
        std::mem::swap(&mut b.angular_velocity, &mut s.angular_velocity);
        std::mem::swap(&mut b.force, &mut s.force);
        std::mem::swap(&mut b.torque, &mut s.torque);
        std::mem::swap(&mut self.neighbours.store.state, &mut s.pairs);
        std::mem::swap(&mut self.wall_store.history, &mut s.wall_history);
        std::mem::swap(&mut self.clumps.motion, &mut s.clumps.motion);
        self.time = t_new;
        self.steps += 1;
        self.members_behind =
            members == MemberVelocities::LeftForNextStep && !self.clumps.is_empty();
    }

    /// Writes the clump members' velocities where the steps since the last
    /// write left them to the next step.
    pub(super) fn catch_up_members(&mut self) {
        if std::mem::take(&mut self.members_behind) {
            let b = &mut self.spheres;
            self.timers.time(StepPart::Clumps, || {
                place_member_velocities(&self.clumps, (&mut b.velocity, &mut b.angular_velocity))
            });
        }
    }

    /// Keeps the world's state after a failed step: the walls go back to
    /// where they were, and the lists are built again at the next step.
    pub(super) fn roll_back(&mut self) {
        for (w, saved) in self.walls.iter_mut().zip(&self.scratch.wall_state) {
            w.restore_motion(saved);
        }
        self.needs_rebuild = true;
        self.neighbours.store.clear_outputs();
    }
}

/// What both half kicks read of the bodies and the settings.
fn kick_inputs<'a>(
    bodies: &'a Spheres,
    config: &WorldConfig,
    active: &ActiveEffects,
) -> KickInputs<'a> {
    KickInputs {
        inv_mass: &bodies.inv_mass,
        inv_inertia: &bodies.inv_inertia,
        gravity: config.gravity,
        local_damping: active.local_damping,
    }
}
