//! Clumps drawn as the stones they stand for: each distinct surface once, as
//! an indexed triangle mesh in the clump's frame, and one instance per clump
//! (pose, enlargement, colour), so the GPU draws thousands of stones from a
//! few dozen meshes. Vertices are shared between triangles (a sixth of the
//! vertex work of one vertex per corner); the shader finds each triangle's
//! flat normal from the screen-space derivatives of the position.

use std::ops::Range;

use bytemuck::{Pod, Zeroable};

use super::frame::Cut;
use crate::dem::World;

/// How clumps are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClumpLook {
    /// As the surface of the solid they stand for, where they have one
    /// (clumps given as spheres have none and show their members).
    #[default]
    Stones,
    /// As their member spheres, the bodies the contacts see.
    Members,
}

impl ClumpLook {
    /// Every choice, in menu order.
    pub const ALL: [ClumpLook; 2] = [ClumpLook::Stones, ClumpLook::Members];

    /// The name on the command line, in scenes and in menus.
    pub fn name(self) -> &'static str {
        match self {
            ClumpLook::Stones => "stones",
            ClumpLook::Members => "members",
        }
    }
}

named_choices!(ClumpLook, "clump look");

/// One clump drawn as its stone.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct StoneInstance {
    /// Principal frame → world, as a unit quaternion x, y, z, w.
    pub rotation: [f32; 4],
    /// Centre of mass, m.
    pub position: [f32; 3],
    /// Enlargement of the surface (the clump's, times the drawn scale).
    pub scale: f32,
    /// sRGB colour and alpha.
    pub colour: [f32; 4],
}

/// The surfaces of a frame's stones and their clumps, grouped by surface for
/// instanced drawing.
#[derive(Debug, Clone, Default)]
pub struct Stones {
    /// Vertices of every surface in its clump's principal frame at the
    /// template's size, m.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles of every surface, three indices into `vertices` each,
    /// counter-clockwise seen from outside.
    pub indices: Vec<u32>,
    /// Per surface: its triangles in `indices` and its clumps in `instances`.
    pub batches: Vec<StoneBatch>,
    /// The clumps drawn, surface by surface.
    pub instances: Vec<StoneInstance>,
}

/// The clumps of one surface: one instanced draw.
#[derive(Debug, Clone, PartialEq)]
pub struct StoneBatch {
    /// The surface's triangles, as a range of `Stones::indices`.
    pub indices: Range<u32>,
    /// Its clumps, as a range of `Stones::instances`.
    pub instances: Range<u32>,
}

impl Stones {
    /// The clumps of `world` that have a surface, except those whose centre
    /// `cut` hides, drawn `scale` times their size in `colour(c)` (sRGB), at
    /// their centre of mass mapped into the primary cell.
    pub fn of_world(
        world: &World,
        scale: f32,
        cut: Option<Cut>,
        colour: impl Fn(usize) -> [f32; 3],
    ) -> Stones {
        let surfaces = &world.surfaces;
        let clumps = &world.clumps;
        let mut by_surface: Vec<Vec<StoneInstance>> = vec![Vec::new(); surfaces.shapes.len()];
        for c in 0..clumps.len() {
            let Some(s) = surfaces.index_of(c) else {
                continue;
            };
            // the centre of mass is never wrapped (the members are, one by
            // one): drawn in the primary cell, a stone across a periodic
            // boundary shows whole on one side
            let p = world.config.domain.wrap(clumps.motion.position[c]);
            if cut.is_some_and(|cut| cut.hides(p)) {
                continue;
            }
            let rgb = colour(c);
            by_surface[s].push(StoneInstance {
                rotation: clumps.motion.orientation[c].as_quat().to_array(),
                position: p.as_vec3().to_array(),
                scale: (surfaces.scale[c] as f32) * scale,
                colour: [rgb[0], rgb[1], rgb[2], 1.0],
            });
        }
        let mut stones = Stones::default();
        for (shape, instances) in surfaces.shapes.iter().zip(by_surface) {
            if instances.is_empty() {
                continue;
            }
            let (v0, t0) = (stones.vertices.len() as u32, stones.indices.len() as u32);
            stones
                .vertices
                .extend(shape.vertices.iter().map(|v| v.as_vec3().to_array()));
            stones
                .indices
                .extend(shape.triangles.iter().flatten().map(|i| v0 + i));
            let i0 = stones.instances.len() as u32;
            stones.instances.extend(instances);
            stones.batches.push(StoneBatch {
                indices: t0..stones.indices.len() as u32,
                instances: i0..stones.instances.len() as u32,
            });
        }
        stones
    }

    /// Triangles drawn: each surface's, once per instance.
    pub fn triangles_drawn(&self) -> usize {
        self.batches
            .iter()
            .map(|b| (b.indices.len() / 3) * b.instances.len())
            .sum()
    }
}
