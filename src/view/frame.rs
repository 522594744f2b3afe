//! The frame description: everything a picture of a world shows, in f32,
//! laid out as the GPU reads it (instances and vertices), built from the
//! World without touching it.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

use super::colour::{self, ColourBy};
use super::stones::{ClumpLook, Stones};
use crate::dem::{Wall, WallShape, World};
use crate::measure::chains;
use crate::measure::contacts::{body_of, body_slots, touching};

/// One sphere: centre, radius and colour (sRGB, alpha 1).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct SphereInstance {
    /// Centre, m.
    pub centre: [f32; 3],
    /// Radius as drawn, m.
    pub radius: f32,
    /// sRGB colour and alpha.
    pub colour: [f32; 4],
}

/// One load-path segment: a ribbon from `from` to `to`, `width` wide.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct SegmentInstance {
    /// One end, m.
    pub from: [f32; 3],
    /// Width, proportional to the force it carries, m.
    pub width: f32,
    /// Other end, m.
    pub to: [f32; 3],
    /// Force magnitude, N (what the colour encodes).
    pub force: f32,
    /// sRGB colour and alpha.
    pub colour: [f32; 4],
}

/// One vertex of a wall's triangles (flat shaded: each triangle has its own).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position, m.
    pub position: [f32; 3],
    /// Unit normal of the triangle; zero asks the shader to light both sides.
    pub normal: [f32; 3],
    /// 1 for a surface seen from its normal's side only (a plane wall, so
    /// the walls in front of the bodies hide nothing), 0 for both sides.
    pub one_sided: f32,
    /// sRGB colour and alpha.
    pub colour: [f32; 4],
}

/// A plane that hides what lies on its normal's side (a section view).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// A point of the plane, m.
    pub point: DVec3,
    /// Unit normal towards the hidden half.
    pub normal: DVec3,
}

impl Cut {
    /// Whether `p` is hidden.
    pub fn hides(&self, p: DVec3) -> bool {
        (p - self.point).dot(self.normal) > 0.0
    }
}

/// Drawn radius over true radius while load paths are shown, so the paths
/// between centroids are not hidden inside the spheres.
pub const CHAIN_PARTICLE_SCALE: f32 = 0.3;

/// The drawn radius over the true radius a view uses unless told
/// otherwise: [`CHAIN_PARTICLE_SCALE`] while load paths are shown, else 1.
pub fn default_particle_scale(chains_shown: bool) -> f32 {
    if chains_shown {
        CHAIN_PARTICLE_SCALE
    } else {
        1.0
    }
}

/// What a frame shows and how.
#[derive(Debug, Clone, Default)]
pub struct FrameOptions<'a> {
    /// The quantity spheres are coloured by.
    pub colour_by: ColourBy,
    /// Load paths carrying at least this share of the largest force, when shown.
    pub chains: Option<f64>,
    /// Radius drawn over true radius (1 normally, and when left 0; small
    /// with chains, so the chains between centroids are not hidden inside
    /// the spheres).
    pub particle_scale: f32,
    /// The section plane.
    pub cut: Option<Cut>,
    /// Sphere positions of the reference state, for [`ColourBy::Displacement`].
    pub reference: Option<&'a [DVec3]>,
    /// Clumps as stones or as their member spheres.
    pub clumps: ClumpLook,
}

/// What a colour ramp spans.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    /// The quantity.
    pub quantity: String,
    /// Its unit.
    pub unit: &'static str,
    /// Value at the ramp's start.
    pub min: f64,
    /// Value at the ramp's end.
    pub max: f64,
}

/// A picture's content.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// The spheres (free ones, and the members of clumps not drawn as
    /// stones), cut applied.
    pub spheres: Vec<SphereInstance>,
    /// The clumps drawn as stones, cut applied.
    pub stones: Stones,
    /// The walls as triangles, three vertices each.
    pub triangles: Vec<MeshVertex>,
    /// The load paths, when shown.
    pub segments: Vec<SegmentInstance>,
    /// Box holding the bodies and meshes, for framing, m.
    pub bounds: (Vec3, Vec3),
    /// The spheres' colour ramp (none when coloured by material).
    pub sphere_legend: Option<Legend>,
    /// The load paths' colour ramp.
    pub chain_legend: Option<Legend>,
    /// Simulated time, s.
    pub time: f64,
}

/// Colour of the walls: steel grey, a little translucent in spirit only
/// (drawn opaque; plane walls are one-sided instead).
const WALL: [f32; 4] = [0.55, 0.58, 0.62, 1.0];
/// Widest load path as a share of the smallest sphere diameter.
const WIDEST_CHAIN: f64 = 0.8;

/// Why a frame cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// Displacement asked for without a reference of the same bodies.
    #[error("colouring by displacement needs a reference state with the same {expected} spheres (it has {found})")]
    Reference {
        /// Spheres of the world.
        expected: usize,
        /// Spheres of the reference.
        found: usize,
    },
    /// A share outside [0, 1].
    #[error("the load-path threshold must be a share of the largest force in [0, 1], not {0}")]
    Threshold(f64),
}

impl Frame {
    /// The frame of `world` as `options` ask.
    pub fn of_world(world: &World, options: &FrameOptions) -> Result<Frame, FrameError> {
        let (values, legend) = body_values(world, options)?;
        let scale = if options.particle_scale > 0.0 {
            options.particle_scale
        } else {
            1.0
        };
        let b = &world.spheres;
        // body slot and material → colour
        let colour_of = |slot: usize, material: u16| match (&values, &legend) {
            (Some(v), Some(l)) => colour::ramp(unit_share(v[slot], l)),
            _ => colour::material(material as usize),
        };
        let stones = match options.clumps {
            ClumpLook::Stones => Stones::of_world(world, scale, options.cut, |c| {
                colour_of(b.len() + c, b.material[world.clumps.first[c] as usize])
            }),
            ClumpLook::Members => Stones::default(),
        };
        let as_stone = |i: usize| match world.clumps.owner.get(i) {
            Some(&c) if options.clumps == ClumpLook::Stones => {
                world.surfaces.index_of(c as usize).is_some()
            }
            _ => false,
        };
        let mut spheres = Vec::with_capacity(b.len());
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for i in 0..b.len() {
            let (p, r) = (b.position[i], b.radius[i] as f32);
            lo = lo.min(p.as_vec3() - r);
            hi = hi.max(p.as_vec3() + r);
            if options.cut.is_some_and(|c| c.hides(p)) || as_stone(i) {
                continue;
            }
            let rgb = colour_of(body_of(world, i), b.material[i]);
            spheres.push(SphereInstance {
                centre: p.as_vec3().to_array(),
                radius: r * scale,
                colour: [rgb[0], rgb[1], rgb[2], 1.0],
            });
        }
        let (lo, hi) = mesh_bounds(world, lo, hi);
        let triangles = wall_triangles(world, lo.as_dvec3(), hi.as_dvec3());
        let (segments, chain_legend) = match options.chains {
            Some(share) => load_paths(world, share, options.cut)?,
            None => (Vec::new(), None),
        };
        Ok(Frame {
            spheres,
            stones,
            triangles,
            segments,
            bounds: (lo, hi),
            sphere_legend: legend,
            chain_legend,
            time: world.time(),
        })
    }
}

/// Where `v` lies on `legend`'s ramp, 0..1.
fn unit_share(v: f64, legend: &Legend) -> f32 {
    let span = legend.max - legend.min;
    if span > 0.0 {
        ((v - legend.min) / span) as f32
    } else {
        0.5
    }
}

/// The coloured quantity of each body slot ([`body_of`] numbering) and its range.
fn body_values(
    world: &World,
    options: &FrameOptions,
) -> Result<(Option<Vec<f64>>, Option<Legend>), FrameError> {
    let b = &world.spheres;
    let mut v = vec![0.0; body_slots(world)];
    match options.colour_by {
        ColourBy::Material => return Ok((None, None)),
        ColourBy::Velocity => {
            for i in 0..b.len() {
                v[body_of(world, i)] = b.velocity[i].length();
            }
            for c in 0..world.clumps.len() {
                v[b.len() + c] = world.clumps.motion.velocity[c].length();
            }
        }
        ColourBy::Displacement => {
            let reference = options.reference.unwrap_or(&[]);
            if reference.len() != b.len() {
                return Err(FrameError::Reference {
                    expected: b.len(),
                    found: reference.len(),
                });
            }
            let domain = &world.config.domain;
            for i in 0..b.len() {
                let d = domain.min_image(b.position[i] - reference[i]).length();
                let slot = &mut v[body_of(world, i)];
                *slot = slot.max(d);
            }
        }
        ColourBy::Contacts => {
            let walls_from = body_slots(world);
            for (p, q) in touching(world) {
                v[p] += 1.0;
                if q < walls_from {
                    v[q] += 1.0;
                }
            }
        }
        ColourBy::Force => {
            for (i, j, f, _) in world.pair_contacts() {
                v[body_of(world, i)] += f.length();
                v[body_of(world, j)] += f.length();
            }
            for (i, _, f, _) in world.wall_contacts() {
                v[body_of(world, i)] += f.length();
            }
        }
    }
    let (min, max) = range(v.iter().copied());
    let legend = Legend {
        quantity: options.colour_by.name().to_string(),
        unit: options.colour_by.unit(),
        min,
        max,
    };
    Ok((Some(v), Some(legend)))
}

/// Least and greatest of `values` (0, 0 when there are none).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if lo > hi {
        (0.0, 0.0)
    } else {
        (lo, hi)
    }
}

/// `lo..hi` grown to hold every mesh wall in the world.
fn mesh_bounds(world: &World, mut lo: Vec3, mut hi: Vec3) -> (Vec3, Vec3) {
    for w in world.walls.iter().filter(|w| !w.is_withdrawn()) {
        if let WallShape::Mesh(m) = &w.shape {
            let (a, b) = m.world_bounds();
            lo = lo.min(a.as_vec3());
            hi = hi.max(b.as_vec3());
        }
    }
    if lo.x > hi.x {
        let d = &world.config.domain;
        (d.min.as_vec3(), d.max.as_vec3())
    } else {
        (lo, hi)
    }
}

/// Every wall in the world (none withdrawn) as triangles: meshes at their pose, planes as a square
/// covering the bounds `lo..hi` where the plane crosses them.
fn wall_triangles(world: &World, lo: DVec3, hi: DVec3) -> Vec<MeshVertex> {
    let mut out = Vec::new();
    let vertex = |p: DVec3, n: DVec3, one_sided: f32| MeshVertex {
        position: p.as_vec3().to_array(),
        normal: n.as_vec3().to_array(),
        one_sided,
        colour: WALL,
    };
    for w in world.walls.iter().filter(|w| !w.is_withdrawn()) {
        match &w.shape {
            WallShape::Mesh(_) => out.extend(mesh_triangles(w, WALL)),
            WallShape::Plane { .. } => {
                let (point, normal) = w.plane().expect("a plane wall");
                let centre = 0.5 * (lo + hi);
                let centre = centre - (centre - point).dot(normal) * normal;
                let half = 0.5 * (hi - lo).length();
                let u = normal.any_orthonormal_vector();
                let v = normal.cross(u);
                let corner = |s: f64, t: f64| vertex(centre + half * (s * u + t * v), normal, 1.0);
                let (p00, p10, p11, p01) = (
                    corner(-1.0, -1.0),
                    corner(1.0, -1.0),
                    corner(1.0, 1.0),
                    corner(-1.0, 1.0),
                );
                out.extend([p00, p10, p11, p00, p11, p01]);
            }
        }
    }
    out
}

/// A mesh wall's triangles at its pose, in `colour` (none for a plane):
/// also how the app previews tines and a sleeper not yet in the world.
pub fn mesh_triangles(wall: &Wall, colour: [f32; 4]) -> Vec<MeshVertex> {
    let WallShape::Mesh(m) = &wall.shape else {
        return Vec::new();
    };
    let mut out = Vec::with_capacity(3 * m.triangles.len());
    for t in 0..m.triangles.len() {
        let [a, b, c] = m.corners(t);
        let n = (b - a)
            .cross(c - a)
            .normalize_or_zero()
            .as_vec3()
            .to_array();
        out.extend([a, b, c].map(|p| MeshVertex {
            position: p.as_vec3().to_array(),
            normal: n,
            one_sided: 0.0,
            colour,
        }));
    }
    out
}

/// The load paths carrying at least `share` of the largest force, as
/// ribbons as wide as their force allows, and their colour ramp.
fn load_paths(
    world: &World,
    share: f64,
    cut: Option<Cut>,
) -> Result<(Vec<SegmentInstance>, Option<Legend>), FrameError> {
    if !(0.0..=1.0).contains(&share) {
        return Err(FrameError::Threshold(share));
    }
    let all = chains::segments(world);
    let kept = chains::strongest(&all, share);
    let max = kept.iter().map(|s| s.force.length()).fold(0.0, f64::max);
    let widest = WIDEST_CHAIN * 2.0 * world.spheres.min_radius();
    let legend = Legend {
        quantity: "contact force".to_string(),
        unit: "N",
        min: 0.0,
        max,
    };
    let segments = kept
        .iter()
        .filter(|s| !cut.is_some_and(|c| c.hides(s.from) && c.hides(s.to)))
        .map(|s| {
            let f = s.force.length();
            let rgb = colour::ramp(unit_share(f, &legend));
            SegmentInstance {
                from: s.from.as_vec3().to_array(),
                width: if max > 0.0 {
                    (widest * f / max) as f32
                } else {
                    0.0
                },
                to: s.to.as_vec3().to_array(),
                force: f as f32,
                colour: [rgb[0], rgb[1], rgb[2], 1.0],
            }
        })
        .collect();
    Ok((segments, Some(legend)))
}
