//! A step's clump passes, run in parallel: each clump's kicks, rotation and
//! force sum read only that clump and its members, and each member sphere
//! is placed from its own clump alone, so the results are the same bits
//! whatever the number of threads.
//!
//! The members are placed inside the spheres' own kick passes
//! ([`Placement`]), so each member is written once per half step: kicked as
//! a free sphere and then overwritten in a pass of its own, it would cost a
//! second pass over the sphere arrays, as long as the kick itself.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::rigid::{spin, ClumpMotion, Clumps, FREE};
use crate::dem::domain::Domain;
use crate::dem::integrate::{KickInputs, Placement};

/// Clumps per parallel work item: a clump's five rotations cost about as
/// much as a dozen sphere kicks.
const CLUMPS_PER_TASK: usize = 64;
/// Spheres per parallel work item of the arms' pass.
const ARMS_PER_TASK: usize = 1024;

/// A step's working state for the clumps; never part of the saved state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClumpScratch {
    /// The clumps' motion after this step, while the world's stays the last
    /// good state.
    pub motion: ClumpMotion,
    /// Per clump: world angular velocity.
    spin: Vec<DVec3>,
    /// Per sphere: a member's offset turned by its clump's orientation
    /// after this step's first half, its arm from the clump's centre (zero
    /// for a free sphere). The placement, the spin and the member sums all
    /// use it, so it is turned once a step rather than three times.
    arm: Vec<DVec3>,
}

impl ClumpScratch {
    /// First half of a step for the clumps themselves: the half kick and
    /// drift of each from `clumps`' motion; [`Self::members`] then places
    /// their members.
    pub fn first_half(&mut self, clumps: &Clumps, loads: &KickInputs, dt: f64) {
        let n = clumps.len();
        let m = &mut self.motion;
        for v in [&mut m.position, &mut m.velocity, &mut m.momentum] {
            v.resize(n, DVec3::ZERO);
        }
        m.orientation.resize(n, DQuat::IDENTITY);
        self.spin.resize(n, DVec3::ZERO);
        let old = &clumps.motion;
        m.position
            .par_iter_mut()
            .zip(m.velocity.par_iter_mut())
            .zip(m.orientation.par_iter_mut())
            .zip(m.momentum.par_iter_mut())
            .zip(self.spin.par_iter_mut())
            .enumerate()
            .with_min_len(CLUMPS_PER_TASK)
            .for_each(|(c, ((((x, v), q), l), w))| {
                let (v_half, l_half) = clumps.half_kick(
                    c,
                    (old.force[c], old.torque[c]),
                    (old.velocity[c], old.momentum[c], old.orientation[c]),
                    loads,
                    dt,
                );
                (*q, *l) = clumps.rotate(c, old.orientation[c], l_half, dt);
                *v = v_half;
                *x = old.position[c] + v_half * dt;
                *w = spin(*q, *l, clumps.inertia[c]);
            });
        self.turn_arms(clumps);
    }

    /// Each member's arm by its clump's new orientation.
    fn turn_arms(&mut self, clumps: &Clumps) {
        let orientation = &self.motion.orientation;
        self.arm.resize(clumps.owner.len(), DVec3::ZERO);
        self.arm
            .par_chunks_mut(ARMS_PER_TASK)
            .enumerate()
            .for_each(|(c, arms)| {
                let base = c * ARMS_PER_TASK;
                let owner = &clumps.owner[base..base + arms.len()];
                let offset = &clumps.offset[base..base + arms.len()];
                for ((arm, &o), &offset) in arms.iter_mut().zip(owner).zip(offset) {
                    if o != FREE {
                        *arm = orientation[o as usize] * offset;
                    }
                }
            });
    }

    /// Second half of a step for the clumps themselves: each sums its
    /// members' new forces and torques and takes its second half kick;
    /// [`Self::members`] then spins their members.
    pub fn second_half(
        &mut self,
        clumps: &Clumps,
        loads: &KickInputs,
        dt: f64,
        (force, torque): (&[DVec3], &[DVec3]),
    ) {
        let ClumpMotion {
            velocity,
            orientation,
            momentum,
            force: clump_force,
            torque: clump_torque,
            ..
        } = &mut self.motion;
        let arm = &self.arm;
        let n = clumps.len();
        clump_force.resize(n, DVec3::ZERO);
        clump_torque.resize(n, DVec3::ZERO);
        velocity
            .par_iter_mut()
            .zip(momentum.par_iter_mut())
            .zip(clump_force.par_iter_mut())
            .zip(clump_torque.par_iter_mut())
            .zip(self.spin.par_iter_mut())
            .enumerate()
            .with_min_len(CLUMPS_PER_TASK)
            .for_each(|(c, ((((v, l), f), t), w))| {
                let q = orientation[c];
                (*f, *t) = clumps.member_sum(c, |p| arm[p], force, torque);
                (*v, *l) = clumps.half_kick(c, (*f, *t), (*v, *l, q), loads, dt);
                *w = spin(q, *l, clumps.inertia[c]);
            });
    }

    /// The members' placement by the clumps as this step's halves left
    /// them, for the sphere kicks.
    pub fn members<'a>(&'a self, clumps: &'a Clumps, domain: &Domain) -> Members<'a> {
        Members {
            clumps,
            motion: &self.motion,
            spin: &self.spin,
            arm: &self.arm,
            size: domain.size(),
            periodic: domain.periodic,
        }
    }
}

/// Clump members placed where their clumps put them.
pub struct Members<'a> {
    clumps: &'a Clumps,
    motion: &'a ClumpMotion,
    spin: &'a [DVec3],
    arm: &'a [DVec3],
    size: DVec3,
    periodic: [bool; 3],
}

impl Members<'_> {
    /// Sphere `i`'s clump and its offset from the clump's centre in the
    /// world frame, if it is a member.
    #[inline(always)]
    fn arm(&self, i: usize) -> Option<(usize, DVec3)> {
        let o = self.clumps.owner[i];
        (o != FREE).then(|| (o as usize, self.arm[i]))
    }
}

impl Placement for Members<'_> {
    #[inline(always)]
    fn placed(&self, i: usize, position: DVec3) -> Option<(DVec3, DVec3, DVec3)> {
        let (o, arm) = self.arm(i)?;
        let rigid = self.motion.position[o] + arm;
        // the member may sit one or more periods away (wrapped at a rebuild)
        let mut image = DVec3::ZERO;
        for a in 0..3 {
            if self.periodic[a] {
                let periods = (position[a] - rigid[a]) / self.size[a];
                // `round` is a library call, and nearly every member is in
                // its clump's period: the same bits, the sign of zero kept
                image[a] = self.size[a]
                    * match periods.abs() < 0.5 {
                        true => 0.0f64.copysign(periods),
                        false => periods.round(),
                    };
            }
        }
        let w = self.spin[o];
        Some((rigid + image, self.motion.velocity[o] + w.cross(arm), w))
    }

    #[inline(always)]
    fn spun(&self, i: usize) -> Option<(DVec3, DVec3)> {
        let (o, arm) = self.arm(i)?;
        let w = self.spin[o];
        Some((self.motion.velocity[o] + w.cross(arm), w))
    }
}
