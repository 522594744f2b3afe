//! Measurement spheres (thesis 5.5.1): solid fraction, coordination number and
//! average stress inside a sphere that never touches the physics.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use crate::dem::World;

/// A measurement sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasureSphere {
    /// Centre, m.
    pub center: DVec3,
    /// Radius, m.
    pub radius: f64,
}

/// What a measurement sphere reads at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereSample {
    /// Solid volume inside / sphere volume.
    pub solid_fraction: f64,
    /// Contacts per body, over bodies whose centre is inside (0 when none is).
    pub coordination: f64,
    /// Average stress, Pa, compression negative (symmetric).
    pub stress: DMat3,
}

/// Volume common to two spheres of radii `a`, `b` whose centres are `d` apart.
pub fn intersection_volume(a: f64, b: f64, d: f64) -> f64 {
    if d >= a + b {
        0.0
    } else if d <= (a - b).abs() {
        let r = a.min(b);
        4.0 / 3.0 * PI * r * r * r
    } else {
        let h = a + b - d;
        PI * h * h * (d * d + 2.0 * d * (a + b) - 3.0 * (a - b) * (a - b)) / (12.0 * d)
    }
}

impl MeasureSphere {
    /// Reads the world's last step.
    ///
    /// Solid fraction: exact partial volumes of the spheres it cuts, minus the
    /// lens volumes of the contacts whose contact point lies inside. Stress:
    /// σ = (1/V) Σ_c F^c ⊗ l^c over contacts inside, with F^c the force on a body
    /// and l^c its branch vector (to the other centre, or to the wall contact point).
    pub fn sample(&self, world: &World) -> SphereSample {
        let b = &world.bodies;
        let domain = &world.config.domain;
        let to = |x: DVec3| domain.min_image(x - self.center);
        let inside = |x: DVec3| to(x).length() < self.radius;
        let volume = 4.0 / 3.0 * PI * self.radius.powi(3);
        let mut solid = 0.0;
        let mut members = Vec::with_capacity(b.len());
        for (x, r) in b.position.iter().zip(&b.radius) {
            let d = to(*x).length();
            solid += intersection_volume(self.radius, *r, d);
            members.push(d < self.radius);
        }
        let mut contacts = 0usize;
        let mut sum = DMat3::ZERO;
        for (i, j, f, overlap) in world.pair_contacts() {
            contacts += usize::from(members[i]) + usize::from(members[j]);
            let branch = domain.min_image(b.position[j] - b.position[i]);
            let point = b.position[i] + branch.normalize_or_zero() * (b.radius[i] - 0.5 * overlap);
            if inside(point) {
                solid -= intersection_volume(b.radius[i], b.radius[j], branch.length());
                sum += outer(f, branch);
            }
        }
        for (body, _, f, arm) in world.wall_contacts() {
            contacts += usize::from(members[body]);
            if inside(b.position[body] + arm) {
                sum += outer(f, arm);
            }
        }
        let count = members.iter().filter(|&&m| m).count();
        let stress = sum / volume;
        SphereSample {
            solid_fraction: solid / volume,
            coordination: if count > 0 {
                contacts as f64 / count as f64
            } else {
                0.0
            },
            stress: (stress + stress.transpose()) * 0.5,
        }
    }
}

/// a ⊗ b (column j of the result is a · b_j).
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lens_volume_limits() {
        let full = 4.0 / 3.0 * PI;
        assert_eq!(intersection_volume(1.0, 1.0, 2.0), 0.0);
        assert!((intersection_volume(3.0, 1.0, 1.0) - full).abs() < 1e-12);
        // two unit spheres, centres 1 apart: 5π/12
        assert!((intersection_volume(1.0, 1.0, 1.0) - 5.0 * PI / 12.0).abs() < 1e-12);
        // continuous at internal tangency
        assert!((intersection_volume(3.0, 1.0, 2.0 - 1e-12) - full).abs() < 1e-9);
    }
}
