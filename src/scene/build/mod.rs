//! Turns a checked-as-it-goes scene into a `World`: the physics (materials,
//! interactions, settings), the walls and their motion, the explicit bodies,
//! then the fills placed around everything before them, and what the run
//! records. Each subject has a file of its own; this one puts them together,
//! at the start and when a stage begins.

mod bodies;
mod load;
mod physics;
mod recording;
mod walls;

pub use load::{stage_loads, MeshBox, StageLoad};
pub use physics::{physics, Physics};
pub use recording::{frame_style, recording};

use crate::dem::{Additions, DemError, Wall, World, WorldBuilder};
use crate::measure::MeasureSphere;
use crate::scene::check::Checked;
use crate::scene::clump::TemplateCache;
use crate::scene::error::Invalid;
use crate::scene::fill::PlacedSphere;
use crate::scene::key::KeyPath;
use crate::scene::model::Scene;
use crate::scene::source::SceneSource;

use bodies::StageBodies;
use physics::world_config;
use walls::wall;

/// A scene built into a world, with what the outputs need to know about it.
#[derive(Debug, Clone)]
pub struct Built {
    /// The world at step 0.
    pub world: World,
    /// Measurement spheres, in scene order.
    pub measures: Vec<MeasureSphere>,
    /// Things that are allowed but probably not meant.
    pub warnings: Vec<String>,
    /// One line per clump body: its template and how well it fits its STL.
    pub templates: Vec<String>,
    /// The tamping cycle of a scene without stages (a staged scene makes it
    /// when its tamp stage begins).
    pub tamping: Option<crate::tamping::Tamping>,
    /// Engine wall of the sleeper, when a staged scene puts it in from the start.
    pub sleeper_wall: Option<usize>,
}

/// Builds `scene`, reading the files it names through `source`.
pub fn build(scene: &Scene, source: &SceneSource) -> Checked<Built> {
    let mut warnings = Vec::new();
    let config = world_config(scene)?;
    let names = scene.material_names();
    let mut builder = WorldBuilder::new(config);
    let physics = physics(scene)?;
    warnings.extend(physics.warnings);
    for m in physics.materials {
        builder.material(m);
    }
    for (a, b, law) in physics.interactions {
        builder.interaction(a, b, law);
    }
    let stages = super::stage::plan(scene)?;
    let staged = !stages.is_empty();
    let mut walls = Vec::new();
    for (i, spec) in scene.walls.iter().enumerate() {
        let key = KeyPath::root("walls").index(i);
        if enters(&stages, &spec.stage) == 0 {
            walls.extend(wall(&key, spec, &names, source)?);
        }
    }
    // staged, the sleeper enters in its stage and the tines in the tamp stage
    let mut sleeper_wall = None;
    let tamping = match &scene.tamping {
        Some(spec) if !staged => {
            let first_wall = walls.len();
            let built = crate::scene::tamping::build(spec, &names, source)?;
            walls.push(built.sleeper.clone());
            walls.extend(built.tines.iter().cloned());
            Some(built.placed_at(first_wall, first_wall + 1, 0.0))
        }
        Some(spec) if enters(&stages, &spec.sleeper.stage) == 0 => {
            sleeper_wall = Some(walls.len());
            walls.push(crate::scene::tamping::sleeper(spec, &names)?.0);
            None
        }
        _ => None,
    };
    let mut templates = Vec::new();
    let mut cache = TemplateCache::default();
    let stage_bodies = StageBodies {
        scene,
        source,
        stages: &stages,
        stage: 0,
    };
    let (spheres, clumps) = stage_bodies.bodies(Vec::new(), &walls, &mut cache, &mut templates)?;
    for sphere in spheres {
        builder.sphere(sphere);
    }
    for c in clumps {
        builder.clump(c);
    }
    for w in walls {
        builder.wall(w);
    }
    let measures = recording(scene)?;
    let world = builder.build().map_err(|e| engine_error(e, scene))?;
    Ok(Built {
        world,
        measures,
        warnings,
        templates,
        tamping,
        sleeper_wall,
    })
}

/// Index of the stage a `stage = "..."` tag names (0 untagged or unstaged;
/// tags are checked by `stage::plan`).
fn enters(stages: &[crate::stages::Stage], tag: &Option<String>) -> usize {
    tag.as_ref()
        .and_then(|name| stages.iter().position(|s| s.name == *name))
        .unwrap_or(0)
}

/// What stage `index` of a staged scene adds to `world` when it begins: its
/// walls, the sleeper when it enters then, and its bodies and fills, placed
/// clear of everything already in the world (nothing for the first stage,
/// whose things the world is built with). Returns the additions, whether
/// the sleeper is the last of their walls, and one line per clump template.
pub fn stage_additions(
    scene: &Scene,
    source: &SceneSource,
    index: usize,
    world: &World,
) -> Checked<(Additions, bool, Vec<String>)> {
    if index == 0 {
        // the first stage's walls and bodies are the world's from its build
        return Ok((Additions::default(), false, Vec::new()));
    }
    let stages = super::stage::plan(scene)?;
    let names = scene.material_names();
    let mut walls = stage_walls(scene, source, &stages, index)?;
    let sleeper = match &scene.tamping {
        Some(spec) if enters(&stages, &spec.sleeper.stage) == index => {
            walls.push(crate::scene::tamping::sleeper(spec, &names)?.0);
            true
        }
        _ => false,
    };
    let existing: Vec<PlacedSphere> = world
        .spheres
        .position
        .iter()
        .zip(&world.spheres.radius)
        .map(|(&position, &radius)| PlacedSphere { position, radius })
        .collect();
    let present = world.walls.iter().filter(|w| !w.is_withdrawn());
    let obstacles: Vec<Wall> = present.chain(&walls).cloned().collect();
    let mut templates = Vec::new();
    let stage_bodies = StageBodies {
        scene,
        source,
        stages: &stages,
        stage: index,
    };
    let (spheres, clumps) = stage_bodies.bodies(
        existing,
        &obstacles,
        &mut TemplateCache::default(),
        &mut templates,
    )?;
    let additions = Additions {
        spheres,
        clumps,
        walls,
    };
    Ok((additions, sleeper, templates))
}

/// The scene's `[[walls]]` that enter in stage `index`.
fn stage_walls(
    scene: &Scene,
    source: &SceneSource,
    stages: &[crate::stages::Stage],
    index: usize,
) -> Checked<Vec<Wall>> {
    let names = scene.material_names();
    let mut walls = Vec::new();
    for (i, spec) in scene.walls.iter().enumerate() {
        if enters(stages, &spec.stage) == index {
            walls.extend(wall(
                &KeyPath::root("walls").index(i),
                spec,
                &names,
                source,
            )?);
        }
    }
    Ok(walls)
}

/// Places an engine error from the final build under the key it comes from.
fn engine_error(e: DemError, scene: &Scene) -> Invalid {
    let sim = KeyPath::root("simulation");
    match e {
        DemError::TimeStepTooLarge {
            given,
            critical,
            safety,
            limit,
        } => Invalid::new(
            sim.key("dt"),
            given,
            format!(
                "above the critical time step {critical:.4e} s ({limit}; safety {safety} is applied only to dt = \"auto\"); \
                 allowed: dt <= {critical:.4e} s, or set simulation.force_dt = true to run it anyway"
            ),
        ),
        DemError::InvalidParameter { key: "dt", value, allowed, .. } => {
            Invalid::new(sim.key("dt"), value, format!("allowed: {allowed}"))
        }
        DemError::InvalidParameter { key: "creation_gap", value, allowed, .. } => {
            let i = scene.interactions.iter().position(|s| s.bond.as_ref().is_some_and(|b| b.creation_gap == value));
            let at = KeyPath::root("interactions").index(i.unwrap_or(0)).key("bond").key("creation_gap");
            Invalid::new(at, value, format!("allowed: {allowed} (simulation.skin)"))
        }
        DemError::MissingInteraction { a, b } => Invalid::at(
            KeyPath::root("interactions"),
            format!("no interaction between \"{a}\" and \"{b}\"; add [[interactions]] with between = [\"{a}\", \"{b}\"]"),
        ),
        DemError::PeriodTooShort { .. } => Invalid::at(KeyPath::root("domain").key("periodic"), e.to_string()),
        other => Invalid::at(KeyPath::default(), other.to_string()),
    }
}
