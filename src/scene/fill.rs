//! Fills: bodies placed at random in a region, without overlaps, by count or
//! up to a solid fraction, reproducibly for a seed.
//!
//! Random sequential insertion, largest bodies first: each body is tried at
//! uniformly random centres (a clump also in a fresh random orientation) until
//! none of its spheres touches anything (bodies, walls) and its bounding ball
//! lies in the region. Such packings stop near a solid fraction of 0.3 for
//! equal spheres (more with a wide gradation); denser beds come from letting
//! them settle. Clumps are checked member by member, not by their bounding
//! balls: a ballast stone fills only about a fifth of its ball, so balls
//! would stop its fill near 0.06, and the stones would then fall far.

use std::collections::HashMap;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::check::{positive, Checked};
use super::error::Invalid;
use super::gradation::Gradation;
use super::key::KeyPath;
use super::model::{FillSpec, RegionSpec};
use crate::dem::{Domain, Wall};

/// A placed sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedSphere {
    /// Centre, m.
    pub position: DVec3,
    /// Radius, m.
    pub radius: f64,
}

/// Largest solid fraction a fill may ask for.
pub const MAX_SOLID_FRACTION: f64 = 0.55;

/// A checked fill region.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Box {
        min: DVec3,
        max: DVec3,
    },
    Cylinder {
        base: DVec3,
        radius: f64,
        height: f64,
    },
}

impl Region {
    fn from_spec(key: KeyPath, spec: &RegionSpec, domain: &Domain) -> Checked<Self> {
        let region = match spec {
            RegionSpec::Box { min, max } => {
                let (min, max) = (DVec3::from_array(*min), DVec3::from_array(*max));
                for a in 0..3 {
                    if max[a] <= min[a] || !min[a].is_finite() || !max[a].is_finite() {
                        return Err(Invalid::new(
                            key.key("max"),
                            format!("{:?}", max.to_array()),
                            "allowed: above min on every axis",
                        ));
                    }
                }
                Region::Box { min, max }
            }
            RegionSpec::Cylinder {
                center,
                radius,
                height,
            } => Region::Cylinder {
                base: DVec3::from_array(*center),
                radius: positive(key.key("radius"), *radius, "m")?,
                height: positive(key.key("height"), *height, "m")?,
            },
        };
        let (lo, hi) = region.bounds();
        if (0..3).any(|a| lo[a] < domain.min[a] || hi[a] > domain.max[a]) || !lo.is_finite() {
            return Err(Invalid::at(
                key,
                format!(
                    "the region {:?}..{:?} reaches outside the domain {:?}..{:?}",
                    lo.to_array(),
                    hi.to_array(),
                    domain.min.to_array(),
                    domain.max.to_array()
                ),
            ));
        }
        Ok(region)
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Region::Box { min, max } => (min, max),
            Region::Cylinder {
                base,
                radius,
                height,
            } => (
                base - DVec3::new(radius, radius, 0.0),
                base + DVec3::new(radius, radius, height),
            ),
        }
    }

    fn volume(&self) -> f64 {
        match *self {
            Region::Box { min, max } => (max - min).element_product(),
            Region::Cylinder { radius, height, .. } => {
                std::f64::consts::PI * radius * radius * height
            }
        }
    }

    /// A random centre for a sphere of radius `r` wholly inside the region
    /// (except along periodic axes, where the region may wrap), or None when
    /// the sphere cannot fit.
    fn sample(&self, r: f64, periodic: [bool; 3], rng: &mut ChaCha8Rng) -> Option<DVec3> {
        let inset = |a: usize| if periodic[a] { 0.0 } else { r };
        let range = |lo: f64, hi: f64, rng: &mut ChaCha8Rng| {
            if hi > lo {
                Some(rng.random_range(lo..hi))
            } else {
                None
            }
        };
        match *self {
            Region::Box { min, max } => Some(DVec3::new(
                range(min.x + inset(0), max.x - inset(0), rng)?,
                range(min.y + inset(1), max.y - inset(1), rng)?,
                range(min.z + inset(2), max.z - inset(2), rng)?,
            )),
            Region::Cylinder {
                base,
                radius,
                height,
            } => {
                let reach = radius - r;
                if reach <= 0.0 {
                    return None;
                }
                let z = range(base.z + r, base.z + height - r, rng)?;
                loop {
                    let x = rng.random_range(-reach..reach);
                    let y = rng.random_range(-reach..reach);
                    if x * x + y * y <= reach * reach {
                        return Some(DVec3::new(base.x + x, base.y + y, z));
                    }
                }
            }
        }
    }
}

/// Uniform hash grid of placed spheres, for overlap checks.
struct Occupancy {
    cell: f64,
    domain: Domain,
    cells: HashMap<[i64; 3], Vec<usize>>,
    spheres: Vec<PlacedSphere>,
}

impl Occupancy {
    fn new(cell: f64, domain: Domain, spheres: &[PlacedSphere]) -> Self {
        let mut o = Occupancy {
            cell,
            domain,
            cells: HashMap::new(),
            spheres: Vec::new(),
        };
        for s in spheres {
            o.insert(*s);
        }
        o
    }

    fn cell_of(&self, p: DVec3) -> [i64; 3] {
        let q = self.domain.wrap(p);
        [0, 1, 2].map(|a| ((q[a] - self.domain.min[a]) / self.cell).floor() as i64)
    }

    /// Cells on periodic axes wrap around; the count along a periodic axis is
    /// rounded down so that no cell is narrower than `cell`.
    fn wrapped(&self, mut c: [i64; 3]) -> [i64; 3] {
        for (a, ca) in c.iter_mut().enumerate() {
            if self.domain.periodic[a] {
                let n = ((self.domain.size()[a] / self.cell).floor() as i64).max(1);
                *ca = ca.rem_euclid(n);
            }
        }
        c
    }

    fn insert(&mut self, s: PlacedSphere) {
        let c = self.wrapped(self.cell_of(s.position));
        self.cells.entry(c).or_default().push(self.spheres.len());
        self.spheres.push(s);
    }

    fn is_free(&self, p: DVec3, r: f64) -> bool {
        let c = self.cell_of(p);
        let mut seen: Vec<[i64; 3]> = Vec::with_capacity(27);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let n = self.wrapped([c[0] + dx, c[1] + dy, c[2] + dz]);
                    if seen.contains(&n) {
                        continue;
                    }
                    seen.push(n);
                    let Some(list) = self.cells.get(&n) else {
                        continue;
                    };
                    for &i in list {
                        let s = &self.spheres[i];
                        if self.domain.min_image(p - s.position).length() < r + s.radius {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}

/// What a fill must keep clear of.
#[derive(Debug, Clone, Copy)]
pub struct Obstacles<'a> {
    /// Bodies already placed.
    pub bodies: &'a [PlacedSphere],
    /// Walls.
    pub walls: &'a [Wall],
    /// The domain (its periodic axes wrap).
    pub domain: &'a Domain,
}

/// The kinds of body a fill places, as the spheres its overlap checks see.
pub trait FillKind {
    /// What places a body besides its centre (a clump's orientation).
    type Pose;
    /// V / d³ of each kind, for a body of size d (π/6 for spheres): the fill
    /// draws the kinds in turn.
    fn volume_factors(&self) -> &[f64];
    /// Radius of the ball about its centre that holds a body of kind `kind`
    /// and size `d` (diameter, or sieve size), m.
    fn reach(&self, kind: usize, d: f64) -> f64;
    /// Radius of its largest sphere, m.
    fn largest_sphere(&self, kind: usize, d: f64) -> f64;
    /// Draws a pose for such a body and writes its spheres, placed relative
    /// to its centre, into `spheres`.
    fn pose(&mut self, kind: usize, d: f64, spheres: &mut Vec<PlacedSphere>) -> Self::Pose;
}

/// A fill of spheres: one kind, size the diameter.
pub struct SphereFill;

/// V / d³ of a sphere.
const SPHERE_FACTORS: [f64; 1] = [std::f64::consts::PI / 6.0];

impl FillKind for SphereFill {
    type Pose = ();

    fn volume_factors(&self) -> &[f64] {
        &SPHERE_FACTORS
    }

    fn reach(&self, _: usize, d: f64) -> f64 {
        0.5 * d
    }

    fn largest_sphere(&self, _: usize, d: f64) -> f64 {
        0.5 * d
    }

    fn pose(&mut self, _: usize, d: f64, spheres: &mut Vec<PlacedSphere>) {
        spheres.push(PlacedSphere {
            position: DVec3::ZERO,
            radius: 0.5 * d,
        });
    }
}

/// A body a fill placed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitted<P> {
    /// Centre, m.
    pub position: DVec3,
    /// Drawn size (diameter, or sieve size), m.
    pub size: f64,
    /// Kind (index into `FillKind::volume_factors`).
    pub kind: usize,
    /// Its pose.
    pub pose: P,
}

/// Places the bodies of fill `spec` (at key `key`) clear of `around`, drawing
/// from `seed`, and returns them largest first.
pub fn place<B: FillKind>(
    key: &KeyPath,
    spec: &FillSpec,
    around: &Obstacles,
    seed: u64,
    bodies: &mut B,
) -> Checked<Vec<Fitted<B::Pose>>> {
    let (existing, walls, domain) = (around.bodies, around.walls, around.domain);
    let region = Region::from_spec(key.key("region"), &spec.region, domain)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let diameters = draw_sizes(key, spec, &region, bodies.volume_factors(), &mut rng)?;
    let largest = existing
        .iter()
        .map(|p| p.radius)
        .chain(diameters.iter().map(|&(d, k)| bodies.largest_sphere(k, d)))
        .fold(0.0, f64::max)
        * 2.0;
    let mut grid = Occupancy::new(largest, *domain, existing);
    let mut placed = Vec::with_capacity(diameters.len());
    let mut spheres = Vec::new();
    for (n, &(d, kind)) in diameters.iter().enumerate() {
        let r = bodies.reach(kind, d);
        let spot = (0..spec.max_attempts).find_map(|_| {
            let p = region.sample(r, domain.periodic, &mut rng)?;
            let p = domain.wrap(p);
            spheres.clear();
            let pose = bodies.pose(kind, d, &mut spheres);
            let free = spheres.iter().all(|s| {
                let c = p + s.position;
                grid.is_free(c, s.radius) && walls.iter().all(|w| w.distance_to(c) >= s.radius)
            });
            free.then_some((p, pose))
        });
        let Some((p, pose)) = spot else {
            return Err(Invalid::at(
                key.clone(),
                format!(
                    "placed {n} of {} bodies, then found no free spot for a {:.1} mm body in {} tries; \
                     enlarge the region, ask for fewer bodies or a lower solid fraction \
                     (random placement stops near 0.3 for equal spheres), or raise max_attempts",
                    diameters.len(),
                    d * 1e3,
                    spec.max_attempts
                ),
            ));
        };
        for s in &spheres {
            grid.insert(PlacedSphere {
                position: p + s.position,
                radius: s.radius,
            });
        }
        placed.push(Fitted {
            position: p,
            size: d,
            kind,
            pose,
        });
    }
    Ok(placed)
}

/// The sizes and kinds fill `spec` draws from `seed`, largest first, placing
/// none of them: what the fill will hold, known before a run places it (the
/// cost estimate counts a stage's bodies so, without the bed they fall on).
pub fn sizes(
    key: &KeyPath,
    spec: &FillSpec,
    domain: &Domain,
    seed: u64,
    volume_factors: &[f64],
) -> Checked<Vec<(f64, usize)>> {
    let region = Region::from_spec(key.key("region"), &spec.region, domain)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    draw_sizes(key, spec, &region, volume_factors, &mut rng)
}

/// Draws the fill's sizes and kinds (by count or up to its solid fraction of
/// `region`) from `rng`, largest first: small bodies fill the gaps big ones
/// leave, not the reverse.
fn draw_sizes(
    key: &KeyPath,
    spec: &FillSpec,
    region: &Region,
    volume_factors: &[f64],
    rng: &mut ChaCha8Rng,
) -> Checked<Vec<(f64, usize)>> {
    let gradation = Gradation::from_spec(key.key("gradation"), &spec.gradation)?;
    if spec.max_attempts == 0 {
        return Err(Invalid::new(key.key("max_attempts"), 0, "allowed: >= 1"));
    }
    let mut sampler = gradation.sampler();
    let mut diameters: Vec<(f64, usize)> = Vec::new();
    let sphere = SPHERE_FACTORS[0];
    let mut draw = |n: usize, rng: &mut ChaCha8Rng| {
        let kind = n % volume_factors.len();
        (sampler.next(rng, volume_factors[kind] / sphere), kind)
    };
    match (spec.count, spec.solid_fraction) {
        (Some(n), None) if n > 0 => diameters.extend((0..n).map(|i| draw(i, rng))),
        (None, Some(f)) if f > 0.0 && f <= MAX_SOLID_FRACTION => {
            let target = f * region.volume();
            let mut volume = 0.0;
            while volume < target {
                let (d, kind) = draw(diameters.len(), rng);
                volume += volume_factors[kind] * d * d * d;
                diameters.push((d, kind));
            }
        }
        (Some(0), None) => return Err(Invalid::new(key.key("count"), 0, "allowed: >= 1")),
        (None, Some(f)) => {
            return Err(Invalid::new(
                key.key("solid_fraction"),
                f,
                format!("allowed: 0 < solid_fraction <= {MAX_SOLID_FRACTION}"),
            ))
        }
        _ => {
            return Err(Invalid::at(
                key.clone(),
                "give exactly one of count or solid_fraction",
            ))
        }
    }
    diameters.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(diameters)
}
