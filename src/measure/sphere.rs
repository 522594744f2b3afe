//! Measurement spheres (thesis 5.5.1): solid fraction, coordination number and
//! average stress inside a sphere that never touches the physics.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use super::contacts::{body_slots, touching};
use crate::dem::clump::FREE;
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
    /// Distinct bodies and walls touched per body, over bodies whose centroid
    /// is inside (0 when none is).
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

/// Grid points per axis over a clump's bounds when the sphere cuts it.
const CUT_CLUMP_GRID: usize = 16;

impl MeasureSphere {
    /// Reads the world's last step.
    ///
    /// Solid fraction: exact partial volumes of the free spheres it cuts, the
    /// solid volume (mass / density) of each clump inside, a share of it for a
    /// clump it cuts, minus the lens volumes of the contacts whose contact
    /// point lies inside. The share of a cut clump is the share of its members'
    /// union inside, counted on a 16³ grid over the clump's bounds (midpoint
    /// rule: off by about one grid layer, 1/16 of the clump, at worst, and the
    /// errors of the clumps around the surface largely cancel).
    ///
    /// Coordination: distinct bodies and walls each body touches (two clumps
    /// touching at two members are one contact), over the bodies whose
    /// centroid is inside. Stress: σ = (1/V) Σ_c F^c ⊗ l^c over contacts
    /// inside, with F^c the force on a sphere and l^c its branch vector (to
    /// the other centre, or to the wall contact point).
    pub fn sample(&self, world: &World) -> SphereSample {
        let b = &world.bodies;
        let domain = &world.config.domain;
        let to = |x: DVec3| domain.min_image(x - self.center);
        let inside = |x: DVec3| to(x).length() < self.radius;
        let volume = 4.0 / 3.0 * PI * self.radius.powi(3);
        let free = |i: usize| world.clumps.owner.get(i).is_none_or(|&o| o == FREE);
        let mut solid = 0.0;
        let mut centroid_inside = vec![false; body_slots(world)];
        for (i, (x, r)) in b.position.iter().zip(&b.radius).enumerate() {
            if free(i) {
                let d = to(*x).length();
                solid += intersection_volume(self.radius, *r, d);
                centroid_inside[i] = d < self.radius;
            }
        }
        for c in 0..world.clumps.len() {
            centroid_inside[b.len() + c] = inside(world.clumps.position[c]);
            solid += self.clump_solid(world, c);
        }
        let mut sum = DMat3::ZERO;
        for (i, j, f, overlap) in world.pair_contacts() {
            let branch = domain.min_image(b.position[j] - b.position[i]);
            let point = b.position[i] + branch.normalize_or_zero() * (b.radius[i] - 0.5 * overlap);
            if inside(point) {
                solid -= intersection_volume(b.radius[i], b.radius[j], branch.length());
                sum += outer(f, branch);
            }
        }
        for (i, _, f, arm) in world.wall_contacts() {
            if inside(b.position[i] + arm) {
                sum += outer(f, arm);
            }
        }
        let contacts: usize = touching(world)
            .iter()
            .map(|&(p, q)| {
                usize::from(centroid_inside[p])
                    + centroid_inside.get(q).map_or(0, |&m| usize::from(m))
            })
            .sum();
        let count = centroid_inside.iter().filter(|&&m| m).count();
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

    /// Solid volume of clump `c` inside the sphere.
    fn clump_solid(&self, world: &World, c: usize) -> f64 {
        let b = &world.bodies;
        let domain = &world.config.domain;
        let first = world.clumps.first[c] as usize;
        let members = first..first + world.clumps.count[c] as usize;
        // member centres relative to the sphere's centre (nearest image)
        let at: Vec<(DVec3, f64)> = members
            .clone()
            .map(|i| (domain.min_image(b.position[i] - self.center), b.radius[i]))
            .collect();
        let solid = world.clumps.mass[c] / world.materials[b.material[first] as usize].density;
        if at.iter().all(|(x, r)| x.length() + r <= self.radius) {
            return solid;
        }
        if at.iter().all(|(x, r)| x.length() - r >= self.radius) {
            return 0.0;
        }
        let lo = at.iter().fold(DVec3::INFINITY, |m, (x, r)| m.min(*x - *r));
        let hi = at
            .iter()
            .fold(DVec3::NEG_INFINITY, |m, (x, r)| m.max(*x + *r));
        let cell = (hi - lo) / CUT_CLUMP_GRID as f64;
        let (mut in_union, mut in_both) = (0usize, 0usize);
        for k in 0..CUT_CLUMP_GRID.pow(3) {
            let ijk = DVec3::new(
                (k % CUT_CLUMP_GRID) as f64,
                (k / CUT_CLUMP_GRID % CUT_CLUMP_GRID) as f64,
                (k / CUT_CLUMP_GRID.pow(2)) as f64,
            );
            let p = lo + (ijk + 0.5) * cell;
            if at.iter().any(|(x, r)| p.distance_squared(*x) < r * r) {
                in_union += 1;
                in_both += usize::from(p.length() < self.radius);
            }
        }
        solid * in_both as f64 / in_union.max(1) as f64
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
