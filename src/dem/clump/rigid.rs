//! Rigid clumps in motion: the state of each clump (centre of mass, velocity,
//! orientation, angular momentum in its principal frame) and how it moves its
//! member spheres.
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
use crate::dem::domain::Domain;
use crate::dem::integrate::locally_damped;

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

/// All clumps of a world, one vector per quantity.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Clumps {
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
        self.position.len()
    }

    /// True when the world has no clumps.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// World angular velocity of clump `c`, rad/s.
    pub fn angular_velocity(&self, c: usize) -> DVec3 {
        self.orientation[c] * (self.momentum[c] / self.inertia[c])
    }

    /// Translational + rotational kinetic energy, J, summed in clump order.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|c| {
                let l = self.momentum[c];
                0.5 * self.mass[c] * self.velocity[c].length_squared()
                    + 0.5 * (l * l / self.inertia[c]).element_sum()
            })
            .sum()
    }

    /// Members of clump `c`, as sphere indices.
    pub fn members(&self, c: usize) -> std::ops::Range<usize> {
        let f = self.first[c] as usize;
        f..f + self.count[c] as usize
    }

    /// Half kick of velocity and angular momentum under the stored force and
    /// torque, with local (Cundall) damping `alpha` as for spheres.
    pub fn half_kick(&mut self, gravity: DVec3, alpha: f64, dt: f64) {
        for c in 0..self.len() {
            let mut force = self.force[c] + gravity * self.mass[c];
            let mut torque = self.orientation[c].inverse() * self.torque[c];
            if alpha > 0.0 {
                let w = self.momentum[c] / self.inertia[c];
                force = locally_damped(force, self.velocity[c], alpha);
                torque = locally_damped(torque, w, alpha);
            }
            self.velocity[c] += force / self.mass[c] * (0.5 * dt);
            self.momentum[c] += torque * (0.5 * dt);
        }
    }

    /// Drift: translation by the half-step velocity, free rotation for `dt`.
    pub fn drift(&mut self, dt: f64) {
        for c in 0..self.len() {
            self.position[c] += self.velocity[c] * dt;
            let (mut q, mut l) = (self.orientation[c], self.momentum[c]);
            let inertia = self.inertia[c];
            for (axis, h) in [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
                let angle = h * dt * l[axis] / inertia[axis];
                let turn = DQuat::from_axis_angle(DVec3::AXES[axis], angle);
                q = (q * turn).normalize();
                l = turn.inverse() * l;
            }
            self.orientation[c] = q;
            self.momentum[c] = l;
        }
    }

    /// Sums member forces and torques (about the centre of mass) onto each clump.
    pub fn gather(&mut self, force: &[DVec3], torque: &[DVec3]) {
        for c in 0..self.len() {
            let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
            let q = self.orientation[c];
            for p in self.members(c) {
                f += force[p];
                t += (q * self.offset[p]).cross(force[p]) + torque[p];
            }
            self.force[c] = f;
            self.torque[c] = t;
        }
    }

    /// Writes member positions (keeping each member's periodic image), then
    /// their velocities, after the clumps moved (first half of a step).
    pub fn place_members(
        &self,
        domain: &Domain,
        position: &mut [DVec3],
        velocity: &mut [DVec3],
        angular_velocity: &mut [DVec3],
    ) {
        let size = domain.size();
        for c in 0..self.len() {
            let q = self.orientation[c];
            for p in self.members(c) {
                let rigid = self.position[c] + q * self.offset[p];
                // the member may sit one or more periods away (wrapped at a rebuild)
                let mut image = DVec3::ZERO;
                for a in 0..3 {
                    if domain.periodic[a] {
                        image[a] = size[a] * ((position[p][a] - rigid[a]) / size[a]).round();
                    }
                }
                position[p] = rigid + image;
            }
        }
        self.spin_members(velocity, angular_velocity);
    }

    /// Writes member velocities and angular velocities from the clumps'
    /// (after the second half kick, when only the velocities changed).
    pub fn spin_members(&self, velocity: &mut [DVec3], angular_velocity: &mut [DVec3]) {
        for c in 0..self.len() {
            let (q, w) = (self.orientation[c], self.angular_velocity(c));
            for p in self.members(c) {
                velocity[p] = self.velocity[c] + w.cross(q * self.offset[p]);
                angular_velocity[p] = w;
            }
        }
    }
}
