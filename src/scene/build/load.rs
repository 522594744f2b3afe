//! What each stage of a scene brings in, counted without placing anything:
//! a fill's bodies are drawn from its seed as the run will draw them, so the
//! cost estimate knows a stage's load before a run reaches it, and before the
//! bed its fill will fall on exists.

use glam::DVec3;

use crate::dem::Wall;
use crate::scene::check::{self, Checked};
use crate::scene::clump::{clump_body, TemplateCache};
use crate::scene::fill;
use crate::scene::key::KeyPath;
use crate::scene::model::{BodyShape, Scene};
use crate::scene::source::SceneSource;
use crate::stages::{Stage, StageKind};

use super::bodies::fill_stones;
use super::physics::world_config;
use super::{enters, stage_walls};

/// What one stage adds to the world.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageLoad {
    /// Free spheres.
    pub spheres: usize,
    /// Clumps.
    pub clumps: usize,
    /// Member spheres of those clumps.
    pub members: usize,
    /// Solid volume of the bodies, m³.
    pub volume: f64,
    /// The mesh walls (sleeper and tines included).
    pub meshes: Vec<MeshBox>,
}

/// A mesh wall as its cost sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshBox {
    /// Its triangles.
    pub triangles: usize,
    /// The box it fills where it is built, m.
    pub bounds: (DVec3, DVec3),
    /// The fastest any point of it moves under its first motion, m/s (a
    /// tine's carries the cycle's top speed, which may set the time step).
    pub speed: f64,
    /// Its material, which sets how hard its impacts are.
    pub material: usize,
}

impl MeshBox {
    /// `wall` as a box of triangles (none for a plane).
    pub fn of(wall: &Wall) -> Option<MeshBox> {
        Some(MeshBox {
            triangles: wall.triangle_count(),
            bounds: wall.mesh_bounds()?,
            speed: wall.speed_bound(),
            material: wall.material as usize,
        })
    }
}

/// What each stage of `scene` adds (one entry for a scene without stages).
pub fn stage_loads(scene: &Scene, source: &SceneSource) -> Checked<Vec<StageLoad>> {
    let stages = crate::scene::stage::plan(scene)?;
    let mut cache = TemplateCache::default();
    (0..stages.len().max(1))
        .map(|index| {
            let mut load = bodies(scene, source, &stages, index, &mut cache)?;
            load.meshes = walls(scene, source, &stages, index)?
                .iter()
                .filter_map(MeshBox::of)
                .collect();
            Ok(load)
        })
        .collect()
}

/// The bodies and fills that enter in stage `index`, counted.
fn bodies(
    scene: &Scene,
    source: &SceneSource,
    stages: &[Stage],
    index: usize,
    cache: &mut TemplateCache,
) -> Checked<StageLoad> {
    let names = scene.material_names();
    let domain = world_config(scene)?.domain;
    let mut load = StageLoad::default();
    for (i, b) in scene.bodies.iter().enumerate() {
        if enters(stages, &b.stage) != index {
            continue;
        }
        let key = KeyPath::root("bodies").index(i);
        if b.shape == BodyShape::Sphere {
            let radius = check::required(key.key("radius"), &b.radius, "a sphere body")?;
            load.spheres += 1;
            load.volume += ball(2.0 * radius);
            continue;
        }
        let material = check::material(key.key("material"), &b.material, &names)?;
        let density = scene.materials[material].density;
        let (clump, _) = clump_body(&key, b, material, density, source, cache)?;
        load.clumps += 1;
        load.members += clump.members.len();
        load.volume += clump.mass / density;
    }
    for (i, f) in scene.fills.iter().enumerate() {
        if enters(stages, &f.stage) != index {
            continue;
        }
        let key = KeyPath::root("fills").index(i);
        let seed = f
            .seed
            .unwrap_or(scene.simulation.seed.wrapping_add(i as u64));
        if f.shape == BodyShape::Sphere {
            let factors = [std::f64::consts::PI / 6.0];
            for (d, _) in fill::sizes(&key, f, &domain, seed, &factors)? {
                load.spheres += 1;
                load.volume += ball(d);
            }
            continue;
        }
        let (stones, factors) = fill_stones(&key, f, source, cache)?;
        for (d, kind) in fill::sizes(&key, f, &domain, seed, &factors)? {
            load.clumps += 1;
            load.members += stones[kind].template.member_count();
            load.volume += factors[kind] * d * d * d;
        }
    }
    Ok(load)
}

/// Volume of a ball of diameter `d`, m³.
fn ball(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

/// The walls that enter in stage `index`: the scene's, and the sleeper and
/// tines in the stages they enter in (all at the start without stages).
fn walls(
    scene: &Scene,
    source: &SceneSource,
    stages: &[Stage],
    index: usize,
) -> Checked<Vec<Wall>> {
    let names = scene.material_names();
    let mut walls = stage_walls(scene, source, stages, index)?;
    let Some(spec) = &scene.tamping else {
        return Ok(walls);
    };
    let tines_enter = match stages {
        [] => Some(0),
        _ => stages.iter().position(|s| s.kind == StageKind::Tamp),
    };
    let built = crate::scene::tamping::build(spec, &names, source)?;
    if enters(stages, &spec.sleeper.stage) == index {
        walls.push(built.sleeper.clone());
    }
    if tines_enter == Some(index) {
        walls.extend(built.tines.iter().cloned());
    }
    Ok(walls)
}
