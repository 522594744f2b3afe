//! Measurement spheres (thesis 5.5.1): solid fraction, coordination number and
//! average stress inside a sphere that never touches the physics.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use super::contacts::{body_slots, distinct, sphere_contacts};
use crate::dem::clump::{union_mass_properties, FREE};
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
    /// Sphere–sphere and sphere–wall contacts per body, over the same
    /// bodies: two clumps touching at two members count twice, as a code
    /// whose contacts are between a clump's pebbles counts them (the same as
    /// `coordination` without clumps).
    pub contact_coordination: f64,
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
    /// centroid is inside; and the sphere contacts each of them has (two
    /// there). Stress: σ = (1/V) Σ_c F^c ⊗ l^c over contacts
    /// inside, with F^c the force on a sphere and l^c its branch vector (to
    /// the other centre, or to the wall contact point).
    pub fn sample(&self, world: &World) -> SphereSample {
        let b = &world.spheres;
        let domain = &world.config.domain;
        let inside = |x: DVec3| domain.min_image(x - self.center).length() < self.radius;
        let volume = 4.0 / 3.0 * PI * self.radius.powi(3);
        let solid = self.solid_volume(world, &|at, c| self.clump_part(at, stone_volume(world, c)));
        let mut centroid_inside = vec![false; body_slots(world)];
        for (i, x) in b.position.iter().enumerate() {
            centroid_inside[i] = is_free(world, i) && inside(*x);
        }
        for c in 0..world.clumps.len() {
            centroid_inside[b.len() + c] = inside(world.clumps.motion.position[c]);
        }
        let mut sum = DMat3::ZERO;
        for (_, _, f, branch) in self.contacts_inside(world) {
            sum += outer(f, branch);
        }
        for (i, _, f, arm) in world.wall_contacts() {
            if inside(b.position[i] + arm) {
                sum += outer(f, arm);
            }
        }
        // each end of a contact whose body has its centroid inside
        let ends = |(p, q): (usize, usize)| {
            usize::from(centroid_inside[p]) + centroid_inside.get(q).map_or(0, |&m| usize::from(m))
        };
        let count = centroid_inside.iter().filter(|&&m| m).count();
        let contacts: Vec<(usize, usize)> = sphere_contacts(world).collect();
        let per_body = |contacts: usize| {
            if count > 0 {
                contacts as f64 / count as f64
            } else {
                0.0
            }
        };
        let stress = sum / volume;
        SphereSample {
            solid_fraction: solid / volume,
            contact_coordination: per_body(contacts.iter().copied().map(ends).sum()),
            coordination: per_body(distinct(contacts).into_iter().map(ends).sum()),
            stress: (stress + stress.transpose()) * 0.5,
        }
    }

    /// Solid volume inside: exact partial volumes of the free spheres, plus
    /// `clump(members, c)` for each clump (members as [`Self::members`]
    /// gives them), minus the lens volumes of the contacts inside.
    fn solid_volume(&self, world: &World, clump: &ClumpVolume) -> f64 {
        let b = &world.spheres;
        let domain = &world.config.domain;
        let mut solid = 0.0;
        for (i, (x, r)) in b.position.iter().zip(&b.radius).enumerate() {
            if is_free(world, i) {
                let d = domain.min_image(*x - self.center).length();
                solid += intersection_volume(self.radius, *r, d);
            }
        }
        for c in 0..world.clumps.len() {
            solid += clump(&self.members(world, c), c);
        }
        for (i, j, _, branch) in self.contacts_inside(world) {
            solid -= intersection_volume(b.radius[i], b.radius[j], branch.length());
        }
        solid
    }

    /// Sphere–sphere contacts whose contact point lies inside: (i, j, force
    /// on i, branch vector from i to j).
    fn contacts_inside<'w>(
        &self,
        world: &'w World,
    ) -> impl Iterator<Item = (usize, usize, DVec3, DVec3)> + 'w {
        let b = &world.spheres;
        let domain = &world.config.domain;
        let (center, radius) = (self.center, self.radius);
        world.pair_contacts().filter_map(move |(i, j, f, overlap)| {
            let branch = domain.min_image(b.position[j] - b.position[i]);
            let point = b.position[i] + branch.normalize_or_zero() * (b.radius[i] - 0.5 * overlap);
            (domain.min_image(point - center).length() < radius).then_some((i, j, f, branch))
        })
    }

    /// Centres (relative to the sphere's centre, nearest image) and radii of
    /// clump `c`'s members.
    fn members(&self, world: &World, c: usize) -> Vec<(DVec3, f64)> {
        let b = &world.spheres;
        let first = world.clumps.first[c] as usize;
        (first..first + world.clumps.count[c] as usize)
            .map(|i| {
                let x = world.config.domain.min_image(b.position[i] - self.center);
                (x, b.radius[i])
            })
            .collect()
    }

    /// The part of `whole` (a clump's volume, counted some way) inside the
    /// sphere: all of it for a clump inside, none for one outside, and for a
    /// clump the sphere cuts the share of its members' union inside.
    fn clump_part(&self, at: &[(DVec3, f64)], whole: f64) -> f64 {
        if at.iter().all(|(x, r)| x.length() + r <= self.radius) {
            return whole;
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
        whole * in_both as f64 / in_union.max(1) as f64
    }

    /// The solid fraction with clumps counted three ways (free spheres and
    /// the lenses of contacts between bodies as in [`MeasureSphere::sample`]),
    /// because packings of clumps are compared by different conventions:
    /// - `stone`: each clump's solid volume (mass / density: the stone's own
    ///   volume for a clump packed from an STL), what `sample` reads;
    /// - `union`: the union of its members, the solid the engine simulates;
    ///   less than the stone where the packing leaves gaps under its
    ///   surface, so stones of the `stone` count may overlap there;
    /// - `pebbles`: the members' volumes summed, so the overlaps inside a
    ///   clump count twice, as a measurement that adds up member spheres
    ///   does; it shows how much such a count overstates.
    ///
    /// The union of each clump inside is integrated to 0.5 % (rigorous
    /// bound; [`union_mass_properties`]), so this is for reports, not for
    /// every history row.
    pub fn clump_fractions(&self, world: &World) -> ClumpFractions {
        let volume = 4.0 / 3.0 * PI * self.radius.powi(3);
        let fraction = |clump: &ClumpVolume| self.solid_volume(world, clump) / volume;
        let unions = UnionVolumes::default();
        ClumpFractions {
            stone: fraction(&|at, c| self.clump_part(at, stone_volume(world, c))),
            union: fraction(&|at, c| {
                // the union is integrated only for clumps with some share inside
                let share = self.clump_part(at, 1.0);
                if share > 0.0 {
                    share * unions.volume(world, c)
                } else {
                    0.0
                }
            }),
            pebbles: fraction(&|at, _| {
                at.iter()
                    .map(|(x, r)| intersection_volume(self.radius, *r, x.length()))
                    .sum()
            }),
        }
    }
}

/// How much of clump `c`, its members given as [`MeasureSphere::members`]
/// gives them, a solid fraction counts.
type ClumpVolume<'a> = dyn Fn(&[(DVec3, f64)], usize) -> f64 + 'a;

/// Relative bound to which [`MeasureSphere::clump_fractions`] integrates
/// each clump's union.
const UNION_TOLERANCE: f64 = 5e-3;

/// Union volumes of clump shapes, each integrated once: a shape is its
/// members in the clump's own frame divided by its largest radius (to 1e-9),
/// so the clumps of one template share it whatever their size or pose
/// (a fill sizes each stone on its own; 0.2 s a 32-sphere shape).
#[derive(Default)]
struct UnionVolumes(std::cell::RefCell<std::collections::HashMap<Vec<i64>, f64>>);

impl UnionVolumes {
    /// Union volume of clump `c`, m³.
    fn volume(&self, world: &World, c: usize) -> f64 {
        let first = world.clumps.first[c] as usize;
        let members = first..first + world.clumps.count[c] as usize;
        let radius = &world.spheres.radius[members.clone()];
        let largest = radius.iter().copied().fold(0.0, f64::max);
        let unit: Vec<(DVec3, f64)> = members
            .clone()
            .map(|i| {
                (
                    world.clumps.offset[i] / largest,
                    world.spheres.radius[i] / largest,
                )
            })
            .collect();
        let key = unit
            .iter()
            .flat_map(|(x, r)| [x.x, x.y, x.z, *r])
            .map(|v| (v * 1e9).round() as i64)
            .collect();
        let mut known = self.0.borrow_mut();
        let volume = *known.entry(key).or_insert_with(|| {
            union_mass_properties(&unit, UNION_TOLERANCE)
                .properties
                .volume
        });
        volume * largest.powi(3)
    }
}

/// Solid fraction with clumps counted as stones, as member unions and as
/// summed pebbles ([`MeasureSphere::clump_fractions`]); all three are equal
/// without clumps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClumpFractions {
    /// Clumps by solid volume (mass / density).
    pub stone: f64,
    /// Clumps by their members' union.
    pub union: f64,
    /// Clumps by their members' volumes summed.
    pub pebbles: f64,
}

/// Solid volume (mass / density) of clump `c`, density its first member's.
fn stone_volume(world: &World, c: usize) -> f64 {
    let material = world.spheres.material[world.clumps.first[c] as usize] as usize;
    world.clumps.mass[c] / world.materials[material].density
}

/// Whether sphere `i` belongs to no clump.
fn is_free(world: &World, i: usize) -> bool {
    world.clumps.owner.get(i).is_none_or(|&o| o == FREE)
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
