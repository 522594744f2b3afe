//! Sphere state in structure-of-arrays form: the hot loops stream these vectors.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A sphere to add to a world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereSpec {
    /// Radius, m.
    pub radius: f64,
    /// Index into the world's materials.
    pub material: usize,
    /// Centre, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity (world frame), rad/s.
    pub angular_velocity: DVec3,
}

impl SphereSpec {
    /// A sphere at rest.
    pub fn at_rest(radius: f64, material: usize, position: DVec3) -> Self {
        SphereSpec {
            radius,
            material,
            position,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }
}

/// All bodies of a world, one vector per quantity, indexed in scene order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Spheres {
    /// Centre of mass, m.
    pub position: Vec<DVec3>,
    /// Velocity, m/s.
    pub velocity: Vec<DVec3>,
    /// Angular velocity, world frame, rad/s.
    pub angular_velocity: Vec<DVec3>,
    /// Contact force of the last step, N.
    pub force: Vec<DVec3>,
    /// Contact torque of the last step, N·m.
    pub torque: Vec<DVec3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// 1 / mass, 1/kg.
    pub inv_mass: Vec<f64>,
    /// 1 / moment of inertia (2/5 m R² for a solid sphere), 1/(kg m²).
    pub inv_inertia: Vec<f64>,
    /// Material index.
    pub material: Vec<u16>,
}

impl Spheres {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a solid sphere of the given density.
    pub fn push_sphere(&mut self, spec: &SphereSpec, density: f64) {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * spec.radius.powi(3);
        let inertia = 0.4 * mass * spec.radius * spec.radius;
        self.position.push(spec.position);
        self.velocity.push(spec.velocity);
        self.angular_velocity.push(spec.angular_velocity);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(spec.radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / inertia);
        self.material.push(spec.material as u16);
    }

    /// Total kinetic energy (translation + rotation), J, summed in body order.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                // clump members carry no mass or inertia of their own
                let spin = if self.inv_inertia[i] > 0.0 {
                    0.5 * self.angular_velocity[i].length_squared() / self.inv_inertia[i]
                } else {
                    0.0
                };
                0.5 * self.mass[i] * self.velocity[i].length_squared() + spin
            })
            .sum()
    }

    /// Smallest radius, m (∞ when empty).
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Heap bytes held by the vectors (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        let v3 = std::mem::size_of::<DVec3>();
        (self.position.capacity()
            + self.velocity.capacity()
            + self.angular_velocity.capacity()
            + self.force.capacity()
            + self.torque.capacity())
            * v3
            + (self.radius.capacity()
                + self.mass.capacity()
                + self.inv_mass.capacity()
                + self.inv_inertia.capacity())
                * 8
            + self.material.capacity() * 2
    }
}
