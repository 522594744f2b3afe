//! Rigid clumps in motion: the state of each clump (centre of mass, velocity,
//! orientation, angular momentum in its principal frame) and the rigid-body
//! steps of one clump ([`super::step`] runs them over all clumps).
//!
//! Members are ordinary spheres for contact detection and contact laws; after
//! the contacts, their forces and torques are summed onto the clump, which is
//! integrated as one rigid body, and the members are placed where the clump
//! puts them. Rotation uses the NO_SQUISH splitting (Miller et al. 2002): free
//! rotations about one principal axis at a time, x·½, y·½, z, y·½, x·½, each
//! exact, so the scheme is symplectic and time-reversible and keeps |L| exact
//! and the energy of a free asymmetric top bounded.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::surface::ScaledSurface;
use super::turn::turn_about;
use crate::dem::integrate::{locally_damped, KickInputs};

/// Marks a sphere that belongs to no clump.
pub const FREE: u32 = u32::MAX;

/// A clump to add to a world.
#[derive(Debug, Clone, PartialEq)]
pub struct ClumpSpec {
    /// Member spheres: centre in the principal frame (relative to the centre of mass), radius.
    pub members: Vec<(DVec3, f64)>,
    /// Material index of the members.
    pub material: usize,
    /// Mass, kg (of the solid it represents).
    pub mass: f64,
    /// Principal moments of inertia, kg m².
    pub inertia: DVec3,
    /// Centre of mass, m.
    pub position: DVec3,
    /// Principal frame → world.
    pub orientation: DQuat,
    /// m/s.
    pub velocity: DVec3,
    /// World frame, rad/s.
    pub angular_velocity: DVec3,
    /// The surface of the solid it stands for, when it has one (an STL
    /// stone); pictures draw it instead of the members.
    pub surface: Option<ScaledSurface>,
}

/// What a step changes of the clumps, one vector per quantity: kept apart
/// from their fixed shape so that a step's working copy is only this.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClumpMotion {
    /// Centre of mass, m.
    pub position: Vec<DVec3>,
    /// m/s.
    pub velocity: Vec<DVec3>,
    /// Principal frame → world.
    pub orientation: Vec<DQuat>,
    /// Angular momentum in the principal frame, kg m²/s.
    pub momentum: Vec<DVec3>,
    /// Contact force of the last step, N.
    pub force: Vec<DVec3>,
    /// Contact torque about the centre of mass of the last step, N m.
    pub torque: Vec<DVec3>,
}

/// All clumps of a world, one vector per quantity. (Postcard writes a
/// nested struct as its fields in order, so checkpoints read as when the
/// motion's fields stood here.)
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Clumps {
    /// Position, velocity, orientation, momentum and the last forces.
    pub motion: ClumpMotion,
    /// kg.
    pub mass: Vec<f64>,
    /// Principal moments, kg m².
    pub inertia: Vec<DVec3>,
    /// First member sphere of each clump (members are contiguous).
    pub first: Vec<u32>,
    /// Member count of each clump.
    pub count: Vec<u32>,
    /// Per sphere of the world: its member offset in the principal frame.
    pub offset: Vec<DVec3>,
    /// Per sphere of the world: its clump, or [`FREE`].
    pub owner: Vec<u32>,
}

impl Clumps {
    /// Number of clumps.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True when the world has no clumps.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// World angular velocity of clump `c`, rad/s.
    pub fn angular_velocity(&self, c: usize) -> DVec3 {
        spin(
            self.motion.orientation[c],
            self.motion.momentum[c],
            self.inertia[c],
        )
    }

    /// Translational + rotational kinetic energy, J, summed in clump order.
    pub fn kinetic_energy(&self) -> f64 {
        let m = &self.motion;
        (0..self.len())
            .map(|c| {
                let l = m.momentum[c];
                0.5 * self.mass[c] * m.velocity[c].length_squared()
                    + 0.5 * (l * l / self.inertia[c]).element_sum()
            })
            .sum()
    }

    /// Members of clump `c`, as sphere indices.
    pub fn members(&self, c: usize) -> std::ops::Range<usize> {
        let f = self.first[c] as usize;
        f..f + self.count[c] as usize
    }

    /// Clump `c`'s half kick of velocity and angular momentum under `force`
    /// and `torque` (world frame), with gravity and local (Cundall) damping
    /// from the spheres' `loads`.
    pub fn half_kick(
        &self,
        c: usize,
        (force, torque): (DVec3, DVec3),
        (velocity, momentum, q): (DVec3, DVec3, DQuat),
        loads: &KickInputs,
        dt: f64,
    ) -> (DVec3, DVec3) {
        let alpha = loads.local_damping;
        let mut force = force + loads.gravity * self.mass[c];
        let mut torque = q.inverse() * torque;
        if alpha > 0.0 {
            let w = momentum / self.inertia[c];
            force = locally_damped(force, velocity, alpha);
            torque = locally_damped(torque, w, alpha);
        }
        (
            velocity + force / self.mass[c] * (0.5 * dt),
            momentum + torque * (0.5 * dt),
        )
    }

    /// Clump `c`'s free rotation for `dt` from orientation `q` and principal
    /// momentum `l`.
    pub fn rotate(&self, c: usize, mut q: DQuat, mut l: DVec3, dt: f64) -> (DQuat, DVec3) {
        let inertia = self.inertia[c];
        for (axis, h) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
            let angle = h * dt * l[axis] / inertia[axis];
            (q, l) = turn_about(axis, angle, q, l);
        }
        (q.normalize(), l)
    }

    /// Force and torque (about the centre of mass) of clump `c`'s members,
    /// summed in member order, with member `p`'s arm from the centre of
    /// mass `arm(p)`.
    pub fn member_sum(
        &self,
        c: usize,
        arm: impl Fn(usize) -> DVec3,
        force: &[DVec3],
        torque: &[DVec3],
    ) -> (DVec3, DVec3) {
        let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
        for p in self.members(c) {
            f += force[p];
            t += arm(p).cross(force[p]) + torque[p];
        }
        (f, t)
    }

    /// Sums member forces and torques onto each clump as it stands (the
    /// initial state; a step sums them into its working copy).
    pub fn gather(&mut self, force: &[DVec3], torque: &[DVec3]) {
        for c in 0..self.len() {
            let q = self.motion.orientation[c];
            let arm = |p: usize| q * self.offset[p];
            (self.motion.force[c], self.motion.torque[c]) = self.member_sum(c, arm, force, torque);
        }
    }
}

/// World angular velocity of a clump turned by `q` with principal momentum
/// `l` and principal moments `inertia`.
pub fn spin(q: DQuat, l: DVec3, inertia: DVec3) -> DVec3 {
    q * (l / inertia)
}
