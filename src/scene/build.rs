//! Turns a checked-as-it-goes scene into a `World`: materials, interactions,
//! walls, explicit bodies, then fills placed around everything before them.

use std::rc::Rc;

use glam::{DQuat, DVec3};

use super::check::{self, absent, direction, finite, non_negative, positive, required, Checked};
use super::clump::{
    clump_body, pack_spec, random_rotation, Placement, StoneTemplate, TemplateCache,
};
use super::error::Invalid;
use super::fill::{self, Placed};
use super::key::KeyPath;
use super::layout::{closed_faces, BOX_FACES};
use super::model::BodyShape;
use super::model::{
    Dt, InteractionSpec, MeasureSpec, ModelName, MotionSpec, Scene, StiffnessName, WallKind,
    WallSpec,
};
use super::rigid;
use super::source::SceneSource;
use crate::dem::clump::ClumpSpec;
use crate::dem::Damping;
use crate::dem::{
    Additions, BondStrength, ContactModel, DemError, Domain, EffectSwitches, HertzStiffness,
    Interaction, Material, Motion, Path, RigidWall, Servo, SphereSpec, TimeStep, TriMesh, Wall,
    WallShape, World, WorldBuilder, WorldConfig,
};
use crate::measure::MeasureSphere;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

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

/// Cylinder facets when a scene does not say.
const CYLINDER_SEGMENTS: usize = 48;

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
            let built = super::tamping::build(spec, &names, source)?;
            walls.push(built.sleeper.clone());
            walls.extend(built.tines.iter().cloned());
            Some(built.placed_at(first_wall, first_wall + 1, 0.0))
        }
        Some(spec) if enters(&stages, &spec.sleeper.stage) == 0 => {
            sleeper_wall = Some(walls.len());
            walls.push(super::tamping::sleeper(spec, &names)?.0);
            None
        }
        _ => None,
    };
    let mut templates = Vec::new();
    let mut cache = TemplateCache::default();
    let entering = Entering {
        scene,
        source,
        stages: &stages,
        stage: 0,
    };
    let (spheres, clumps) = entering.bodies(Vec::new(), &walls, &mut cache, &mut templates)?;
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
    let mut walls = Vec::new();
    for (i, spec) in scene.walls.iter().enumerate() {
        if enters(&stages, &spec.stage) == index {
            walls.extend(wall(
                &KeyPath::root("walls").index(i),
                spec,
                &names,
                source,
            )?);
        }
    }
    let sleeper = match &scene.tamping {
        Some(spec) if enters(&stages, &spec.sleeper.stage) == index => {
            walls.push(super::tamping::sleeper(spec, &names)?.0);
            true
        }
        _ => false,
    };
    let existing: Vec<Placed> = world
        .bodies
        .position
        .iter()
        .zip(&world.bodies.radius)
        .map(|(&position, &radius)| Placed { position, radius })
        .collect();
    let present = world.walls.iter().filter(|w| !w.is_withdrawn());
    let obstacles: Vec<Wall> = present.chain(&walls).cloned().collect();
    let mut templates = Vec::new();
    let entering = Entering {
        scene,
        source,
        stages: &stages,
        stage: index,
    };
    let (spheres, clumps) = entering.bodies(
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

/// The bodies and fills of one stage of a scene.
struct Entering<'a> {
    scene: &'a Scene,
    source: &'a SceneSource,
    stages: &'a [crate::stages::Stage],
    stage: usize,
}

impl Entering<'_> {
    /// The explicit bodies, then the fills placed clear of `existing` bodies,
    /// of the explicit ones and of `walls`.
    fn bodies(
        &self,
        existing: Vec<Placed>,
        walls: &[Wall],
        cache: &mut TemplateCache,
        templates: &mut Vec<String>,
    ) -> Checked<(Vec<SphereSpec>, Vec<ClumpSpec>)> {
        let scene = self.scene;
        let source = self.source;
        let names = scene.material_names();
        let domain = world_config(scene)?.domain;
        let mut placed: Vec<(Placed, usize, DVec3, DVec3)> = Vec::new();
        let mut clumps = Vec::new();
        for (i, b) in scene.bodies.iter().enumerate() {
            if enters(self.stages, &b.stage) != self.stage {
                continue;
            }
            let key = KeyPath::root("bodies").index(i);
            let material = check::material(key.key("material"), &b.material, &names)?;
            let position = finite(key.key("position"), b.position)?;
            if b.shape == BodyShape::Clump {
                let density = scene.materials[material].density;
                let (clump, line) = clump_body(&key, b, material, density, source, cache)?;
                clumps.push(clump);
                templates.push(line);
                continue;
            }
            placed.push(sphere_body(&key, b, material, position, &domain)?);
        }
        for (i, f) in scene.fills.iter().enumerate() {
            if enters(self.stages, &f.stage) != self.stage {
                continue;
            }
            let key = KeyPath::root("fills").index(i);
            let material = check::material(key.key("material"), &f.material, &names)?;
            let velocity = finite(key.key("velocity"), f.velocity)?;
            let mut around_bodies = existing.clone();
            around_bodies.extend(placed.iter().map(|p| p.0));
            for c in &clumps {
                let c: &ClumpSpec = c;
                around_bodies.extend(c.members.iter().map(|(o, r)| Placed {
                    position: c.position + c.orientation * *o,
                    radius: *r,
                }));
            }
            let around = fill::Obstacles {
                bodies: &around_bodies,
                walls,
                domain: &domain,
            };
            let seed = f
                .seed
                .unwrap_or(scene.simulation.seed.wrapping_add(i as u64));
            if f.shape == BodyShape::Sphere {
                let sphere = "shape = \"sphere\" (they are for clump fills)";
                if !f.stones.is_empty() {
                    return Err(Invalid::at(
                        key.key("stones"),
                        format!("not used by {sphere}"),
                    ));
                }
                absent(key.key("scale"), &f.scale, sphere)?;
                absent(key.key("min_radius_ratio"), &f.min_radius_ratio, sphere)?;
                absent(key.key("smoothness"), &f.smoothness, sphere)?;
                for s in fill::place(&key, f, &around, seed, &mut fill::Spheres)? {
                    let p = Placed {
                        position: s.position,
                        radius: 0.5 * s.size,
                    };
                    placed.push((p, material, velocity, DVec3::ZERO));
                }
                continue;
            }
            clumps.extend(clump_fill(
                &key, f, material, &around, seed, self, cache, templates,
            )?);
        }
        let spheres = placed
            .into_iter()
            .map(|(p, material, velocity, angular_velocity)| SphereSpec {
                radius: p.radius,
                material,
                position: p.position,
                velocity,
                angular_velocity,
            })
            .collect();
        Ok((spheres, clumps))
    }
}

/// A scene's materials and interactions, checked.
pub struct Physics {
    /// The materials, in scene order.
    pub materials: Vec<Material>,
    /// The interactions: material indices and law.
    pub interactions: Vec<(usize, usize, Interaction)>,
    /// Values given for effects the scene switches off.
    pub warnings: Vec<String>,
}

/// Checks and converts `[[materials]]` and `[[interactions]]`: cheap, so an
/// editor can refuse a bad value as it is typed, before any world is built.
pub fn physics(scene: &Scene) -> Checked<Physics> {
    let names = scene.material_names();
    let (mut materials, mut interactions, mut warnings) = (Vec::new(), Vec::new(), Vec::new());
    if scene.materials.is_empty() {
        return Err(Invalid::at(
            KeyPath::root("materials"),
            "allowed: at least one [[materials]]",
        ));
    }
    for (i, m) in scene.materials.iter().enumerate() {
        let key = KeyPath::root("materials").index(i);
        if names[..i].contains(&m.name) {
            return Err(Invalid::new(
                key.key("name"),
                format!("\"{}\"", m.name),
                "material names must be unique",
            ));
        }
        let material = Material {
            name: m.name.clone(),
            density: m.density,
            youngs_modulus: m.youngs_modulus,
            poisson: m.poisson,
        };
        material
            .validate()
            .map_err(|e| check::from_engine(key, e))?;
        materials.push(material);
    }
    let mut seen: Vec<(usize, usize)> = Vec::new();
    for (i, spec) in scene.interactions.iter().enumerate() {
        let key = KeyPath::root("interactions").index(i);
        let a = check::material(key.key("between").index(0), &spec.between[0], &names)?;
        let b = check::material(key.key("between").index(1), &spec.between[1], &names)?;
        if seen.contains(&(a.min(b), a.max(b))) {
            return Err(Invalid::new(
                key.key("between"),
                format!("{:?}", spec.between),
                "this pair already has an interaction",
            ));
        }
        seen.push((a.min(b), a.max(b)));
        let law = interaction(&key, spec)?;
        let between = format!("'{}'–'{}'", names[a], names[b]);
        law.validate(&between)
            .map_err(|e| check::from_engine(key.clone(), e))?;
        if law.rolling_friction > 0.0 && !scene.effects.rolling_resistance {
            warnings.push(format!("{key}.rolling_friction is set but effects.rolling_resistance = false: it is not simulated"));
        }
        if law.bond.is_some() && !scene.effects.bonds {
            warnings.push(format!(
                "{key}.bond is set but effects.bonds = false: no bonds are made"
            ));
        }
        interactions.push((a, b, law));
    }
    Ok(Physics {
        materials,
        interactions,
        warnings,
    })
}

/// An explicit sphere body, checked.
fn sphere_body(
    key: &KeyPath,
    b: &super::model::BodySpec,
    material: usize,
    position: DVec3,
    domain: &Domain,
) -> Checked<(Placed, usize, DVec3, DVec3)> {
    let sphere = "shape = \"sphere\"";
    for (name, given) in [
        ("stl", b.stl.is_some()),
        ("spheres", b.spheres.is_some()),
        ("scale", b.scale.is_some()),
        ("min_radius_ratio", b.min_radius_ratio.is_some()),
        ("smoothness", b.smoothness.is_some()),
        ("orientation", b.orientation.is_some()),
    ] {
        if given {
            return Err(Invalid::at(
                key.key(name),
                format!("not used by {sphere} (it is for shape = \"clump\")"),
            ));
        }
    }
    let radius = positive(
        key.key("radius"),
        required(key.key("radius"), &b.radius, sphere)?,
        "m",
    )?;
    if (0..3).any(|a| position[a] < domain.min[a] || position[a] > domain.max[a]) {
        return Err(Invalid::new(
            key.key("position"),
            format!("{:?}", b.position),
            "allowed: inside the domain (domain.min to domain.max)",
        ));
    }
    let velocity = finite(key.key("velocity"), b.velocity)?;
    let spin = finite(key.key("angular_velocity"), b.angular_velocity)?;
    Ok((Placed { position, radius }, material, velocity, spin))
}

/// The clumps of a clump fill: its stones packed (once each, through
/// `cache`), placed around `around`, each turned at random.
#[allow(clippy::too_many_arguments)]
fn clump_fill(
    key: &KeyPath,
    f: &super::model::FillSpec,
    material: usize,
    around: &fill::Obstacles,
    seed: u64,
    entering: &Entering,
    cache: &mut TemplateCache,
    templates: &mut Vec<String>,
) -> Checked<Vec<ClumpSpec>> {
    if f.stones.is_empty() {
        return Err(Invalid::at(
            key.key("stones"),
            "missing; shape = \"clump\" fills need at least one stone STL",
        ));
    }
    let scale = check::stl_scale(key.key("scale"), f.scale)?;
    let pack = pack_spec(f.min_radius_ratio, f.smoothness);
    let stones = f
        .stones
        .iter()
        .enumerate()
        .map(|(k, stl)| {
            cache.get(
                &key.key("stones").index(k),
                stl,
                scale,
                pack,
                entering.source,
                [key.key("min_radius_ratio"), key.key("smoothness")],
            )
        })
        .collect::<Checked<Vec<_>>>()?;
    for (k, t) in stones.iter().enumerate() {
        templates.push(format!(
            "{key}.stones[{k}]: template of {}",
            t.template.description
        ));
    }
    let density = entering.scene.materials[material].density;
    let velocity = DVec3::from_array(f.velocity);
    let mut bodies = Stones {
        factors: stones
            .iter()
            .map(|t| t.template.volume() / t.sieve_size.powi(3))
            .collect(),
        stones: &stones,
        turn: ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15),
    };
    let mut clumps = Vec::new();
    for c in fill::place(key, f, around, seed, &mut bodies)? {
        let t = &stones[c.kind];
        let at = Placement {
            position: c.position,
            orientation: c.pose,
            velocity,
            angular_velocity: DVec3::ZERO,
        };
        clumps.push(
            t.template
                .clump(c.size / t.sieve_size, density, material, at),
        );
    }
    Ok(clumps)
}

/// A clump fill's stones, used in turn, each enlarged so that it passes
/// exactly its drawn sieve size, and turned at random.
struct Stones<'a> {
    /// V / sieve size³ of each stone.
    factors: Vec<f64>,
    /// The fill's stones, in the scene's order.
    stones: &'a [Rc<StoneTemplate>],
    /// Draws the orientations.
    turn: ChaCha8Rng,
}

impl fill::Bodies for Stones<'_> {
    type Pose = DQuat;

    fn volume_factors(&self) -> &[f64] {
        &self.factors
    }

    fn reach(&self, kind: usize, d: f64) -> f64 {
        let t = &self.stones[kind];
        t.template.bounding_radius * d / t.sieve_size
    }

    fn largest_sphere(&self, kind: usize, d: f64) -> f64 {
        let t = &self.stones[kind];
        t.template.largest_member() * d / t.sieve_size
    }

    fn pose(&mut self, kind: usize, d: f64, spheres: &mut Vec<Placed>) -> DQuat {
        let t = &self.stones[kind];
        let turn = random_rotation(&mut self.turn);
        spheres.extend(t.template.spheres(d / t.sieve_size, turn));
        turn
    }
}

fn world_config(scene: &Scene) -> Checked<WorldConfig> {
    let sim = KeyPath::root("simulation");
    let s = &scene.simulation;
    let time_step = match s.dt {
        Dt::Auto => TimeStep::Auto,
        Dt::Seconds(dt) => {
            let dt = positive(sim.key("dt"), dt, "s (or \"auto\")")?;
            if s.force_dt {
                TimeStep::Forced(dt)
            } else {
                TimeStep::Fixed(dt)
            }
        }
    };
    if !(s.dt_safety > 0.0 && s.dt_safety <= 1.0) {
        return Err(Invalid::new(
            sim.key("dt_safety"),
            s.dt_safety,
            "allowed: 0 < dt_safety <= 1",
        ));
    }
    positive(sim.key("duration"), s.duration, "s")?;
    let gravity = finite(sim.key("gravity"), s.gravity)?;
    let skin = non_negative(sim.key("skin"), s.skin, "m")?;
    let d = KeyPath::root("domain");
    let min = finite(d.key("min"), scene.domain.min)?;
    let max = finite(d.key("max"), scene.domain.max)?;
    if (0..3).any(|a| max[a] <= min[a]) {
        return Err(Invalid::new(
            d.key("max"),
            format!("{:?}", scene.domain.max),
            "allowed: above domain.min on every axis",
        ));
    }
    let e = &scene.effects;
    if !(0.0..1.0).contains(&e.local_damping) {
        return Err(Invalid::new(
            KeyPath::root("effects").key("local_damping"),
            e.local_damping,
            "allowed: 0 <= local_damping < 1",
        ));
    }
    Ok(WorldConfig {
        gravity,
        domain: Domain::new(min, max).with_periodic(scene.domain.periodic),
        skin,
        time_step,
        dt_safety: s.dt_safety,
        effects: EffectSwitches {
            friction: e.friction,
            rolling_resistance: e.rolling_resistance,
            bonds: e.bonds,
            viscous_damping: e.viscous_damping,
            local_damping: e.local_damping,
        },
    })
}

fn interaction(key: &KeyPath, spec: &InteractionSpec) -> Checked<Interaction> {
    let model = match spec.model {
        ModelName::Hertz => {
            absent(
                key.key("normal_stiffness"),
                &spec.normal_stiffness,
                "model = \"hertz\"",
            )?;
            absent(
                key.key("shear_stiffness"),
                &spec.shear_stiffness,
                "model = \"hertz\"",
            )?;
            ContactModel::Hertz {
                stiffness: match spec.stiffness.unwrap_or_default() {
                    StiffnessName::Textbook => HertzStiffness::Textbook,
                    StiffnessName::Pfc => HertzStiffness::Pfc,
                },
            }
        }
        ModelName::Linear => {
            absent(key.key("stiffness"), &spec.stiffness, "model = \"linear\"")?;
            ContactModel::Linear {
                normal_stiffness: required(
                    key.key("normal_stiffness"),
                    &spec.normal_stiffness,
                    "model = \"linear\"",
                )?,
                shear_stiffness: required(
                    key.key("shear_stiffness"),
                    &spec.shear_stiffness,
                    "model = \"linear\"",
                )?,
            }
        }
    };
    let damping = match (spec.restitution, spec.damping_normal, spec.damping_shear) {
        (Some(e), None, None) => Damping::Restitution(e),
        (None, Some(normal), Some(shear)) => Damping::Ratio { normal, shear },
        (Some(_), _, _) => {
            return Err(Invalid::at(key.key("restitution"), "give either restitution or damping_normal + damping_shear, not both"))
        }
        _ => {
            return Err(Invalid::at(key.clone(), "missing damping: give restitution (0 < e <= 1) or both damping_normal and damping_shear (>= 0)"))
        }
    };
    Ok(Interaction {
        model,
        friction: spec.friction,
        damping,
        rolling_friction: spec.rolling_friction,
        bond: spec.bond.as_ref().map(|b| BondStrength {
            tensile: b.tensile,
            shear: b.shear,
            creation_gap: b.creation_gap,
        }),
    })
}

/// Which optional keys each wall kind takes.
fn wall_keys(kind: WallKind) -> &'static [&'static str] {
    match kind {
        WallKind::Plane => &["point", "normal"],
        WallKind::Box => &["min", "max", "open"],
        WallKind::Cylinder => &["center", "radius", "height", "segments"],
        WallKind::Mesh => &["stl", "scale", "position", "orientation"],
    }
}

fn wall(
    key: &KeyPath,
    spec: &WallSpec,
    names: &[String],
    source: &SceneSource,
) -> Checked<Vec<Wall>> {
    let kind = format!("kind = \"{}\"", kind_name(spec.kind));
    let given: [(&str, bool); 13] = [
        ("point", spec.point.is_some()),
        ("normal", spec.normal.is_some()),
        ("min", spec.min.is_some()),
        ("max", spec.max.is_some()),
        ("open", spec.open.is_some()),
        ("center", spec.center.is_some()),
        ("radius", spec.radius.is_some()),
        ("height", spec.height.is_some()),
        ("segments", spec.segments.is_some()),
        ("stl", spec.stl.is_some()),
        ("scale", spec.scale.is_some()),
        ("position", spec.position.is_some()),
        ("orientation", spec.orientation.is_some()),
    ];
    if let Some((name, _)) = given
        .iter()
        .find(|(n, g)| *g && !wall_keys(spec.kind).contains(n))
    {
        return Err(Invalid::at(
            key.key(name),
            format!(
                "not used by {kind} (it takes: {})",
                wall_keys(spec.kind).join(", ")
            ),
        ));
    }
    let material = check::material(key.key("material"), &spec.material, names)?;
    let motion = match &spec.motion {
        Some(m) => motion(&key.key("motion"), m)?,
        None => Motion::Static,
    };
    let (shapes, default_pivot): (Vec<WallShape>, DVec3) = match spec.kind {
        WallKind::Plane => {
            let point = finite(
                key.key("point"),
                required(key.key("point"), &spec.point, &kind)?,
            )?;
            let normal = direction(
                key.key("normal"),
                required(key.key("normal"), &spec.normal, &kind)?,
            )?;
            (vec![WallShape::Plane { point, normal }], point)
        }
        WallKind::Box => {
            let min = finite(key.key("min"), required(key.key("min"), &spec.min, &kind)?)?;
            let max = finite(key.key("max"), required(key.key("max"), &spec.max, &kind)?)?;
            if (0..3).any(|a| max[a] <= min[a]) {
                return Err(Invalid::new(
                    key.key("max"),
                    format!("{:?}", max.to_array()),
                    "allowed: above min on every axis",
                ));
            }
            if !matches!(motion, Motion::Static | Motion::Prescribed { .. }) {
                return Err(Invalid::at(
                    key.key("motion"),
                    "a box moves as six planes: only static or prescribed motion",
                ));
            }
            let open = spec.open.clone().unwrap_or_default();
            if let Some(bad) = open.iter().find(|f| !BOX_FACES.contains(&f.as_str())) {
                return Err(Invalid::new(
                    key.key("open"),
                    format!("\"{bad}\""),
                    "allowed faces: \"-x\", \"+x\", \"-y\", \"+y\", \"-z\", \"+z\"",
                ));
            }
            let planes = closed_faces(&open)
                .map(|i| {
                    let axis = DVec3::AXES[i / 2];
                    let (point, normal) = if i % 2 == 0 {
                        (min, axis)
                    } else {
                        (max, -axis)
                    };
                    WallShape::Plane { point, normal }
                })
                .collect();
            (planes, 0.5 * (min + max))
        }
        WallKind::Cylinder => {
            let center = finite(
                key.key("center"),
                required(key.key("center"), &spec.center, &kind)?,
            )?;
            let radius = positive(
                key.key("radius"),
                required(key.key("radius"), &spec.radius, &kind)?,
                "m",
            )?;
            let height = positive(
                key.key("height"),
                required(key.key("height"), &spec.height, &kind)?,
                "m",
            )?;
            let segments = spec.segments.unwrap_or(CYLINDER_SEGMENTS);
            if segments < 3 {
                return Err(Invalid::new(key.key("segments"), segments, "allowed: >= 3"));
            }
            let mesh = TriMesh::from_soup(
                &cylinder_soup(center, radius, height, segments),
                1e-9 * radius,
            )
            .map_err(|e| check::from_engine(key.clone(), e))?;
            (vec![WallShape::Mesh(mesh)], center)
        }
        WallKind::Mesh => {
            let stl = required(key.key("stl"), &spec.stl, &kind)?;
            let scale = check::stl_scale(key.key("scale"), spec.scale)?;
            let position = finite(key.key("position"), spec.position.unwrap_or_default())?;
            let orientation = check::orientation(key.key("orientation"), spec.orientation)?;
            let (soup, size) = source
                .read_stl(&stl, scale, orientation, position)
                .map_err(|e| Invalid::new(key.key("stl"), format!("\"{stl}\""), e))?;
            let mesh = TriMesh::from_soup(&soup, 1e-9 * size.max(1e-3))
                .map_err(|e| Invalid::new(key.key("stl"), format!("\"{stl}\""), e.to_string()))?;
            (vec![WallShape::Mesh(mesh)], position)
        }
    };
    let given_pivot = spec
        .pivot
        .map(|p| finite(key.key("pivot"), p))
        .transpose()?;
    let mut pivot = given_pivot.unwrap_or(default_pivot);
    let mut motion = motion;
    if let (Motion::RigidBody(body), Some(MotionSpec::RigidBody { inertia, .. })) =
        (&motion, &spec.motion)
    {
        if body.rotates() {
            let (body, centre) = rigid::turning(
                (&key.key("motion"), &key.key("pivot")),
                *body,
                *inertia,
                &shapes[0],
                given_pivot,
            )?;
            (motion, pivot) = (Motion::RigidBody(body), centre);
        }
    }
    Ok(shapes
        .into_iter()
        .map(|s| {
            Wall::new(s, material)
                .with_pivot(pivot)
                .with_motion(motion.clone())
        })
        .collect())
}

/// Axis flags as a 0/1 mask.
pub fn axes(free: [bool; 3]) -> DVec3 {
    DVec3::from_array(free.map(|f| if f { 1.0 } else { 0.0 }))
}

fn kind_name(kind: WallKind) -> &'static str {
    match kind {
        WallKind::Plane => "plane",
        WallKind::Box => "box",
        WallKind::Cylinder => "cylinder",
        WallKind::Mesh => "mesh",
    }
}

fn cylinder_soup(base: DVec3, radius: f64, height: f64, segments: usize) -> Vec<[DVec3; 3]> {
    let at = |i: usize, z: f64| {
        let a = std::f64::consts::TAU * (i % segments) as f64 / segments as f64;
        base + DVec3::new(radius * a.cos(), radius * a.sin(), z)
    };
    (0..segments)
        .flat_map(|i| {
            let (a0, a1, b0, b1) = (at(i, 0.0), at(i + 1, 0.0), at(i, height), at(i + 1, height));
            [[a0, a1, b1], [a0, b1, b0]]
        })
        .collect()
}

fn motion(key: &KeyPath, spec: &MotionSpec) -> Checked<Motion> {
    Ok(match spec {
        MotionSpec::Static => Motion::Static,
        MotionSpec::Servo {
            direction: d,
            target_force,
            gain,
            max_speed,
        } => {
            if !target_force.is_finite() {
                return Err(Invalid::new(
                    key.key("target_force"),
                    target_force,
                    "allowed: a finite force in N",
                ));
            }
            if !(*gain > 0.0 && *gain <= 1.0) {
                return Err(Invalid::new(
                    key.key("gain"),
                    gain,
                    "allowed: 0 < gain <= 1 (0.02 holds a Hertz bed)",
                ));
            }
            Motion::Servo(Servo {
                direction: direction(key.key("direction"), *d)?,
                target: *target_force,
                gain: *gain,
                max_speed: positive(key.key("max_speed"), *max_speed, "m/s")?,
            })
        }
        MotionSpec::RigidBody {
            mass,
            applied_force,
            free_axes,
            free_rotation,
            inertia: _,
        } => Motion::RigidBody(RigidWall {
            free_rotation: axes(*free_rotation),
            ..RigidWall::translating(
                positive(key.key("mass"), *mass, "kg")?,
                finite(key.key("applied_force"), *applied_force)?,
                axes(*free_axes),
            )
        }),
        prescribed => Motion::Prescribed {
            path: path(key, prescribed)?,
            start_time: 0.0,
            start_pose: Default::default(),
        },
    })
}

fn path(key: &KeyPath, spec: &MotionSpec) -> Checked<Path> {
    let wave = |amplitude: f64, frequency: f64, phase: f64| -> Checked<()> {
        non_negative(key.key("amplitude"), amplitude, "")?;
        non_negative(key.key("frequency"), frequency, "Hz")?;
        if !phase.is_finite() {
            return Err(Invalid::new(
                key.key("phase"),
                phase,
                "allowed: a finite angle in rad",
            ));
        }
        Ok(())
    };
    Ok(match spec {
        MotionSpec::Translate { velocity } => Path::Translate {
            velocity: finite(key.key("velocity"), *velocity)?,
        },
        MotionSpec::Rotate { axis, rate } => Path::Rotate {
            axis: direction(key.key("axis"), *axis)?,
            rate: if rate.is_finite() {
                *rate
            } else {
                return Err(Invalid::new(
                    key.key("rate"),
                    rate,
                    "allowed: a finite rate in rad/s",
                ));
            },
        },
        MotionSpec::Vibrate {
            direction: d,
            amplitude,
            frequency,
            phase,
        } => {
            wave(*amplitude, *frequency, *phase)?;
            Path::Vibrate {
                direction: direction(key.key("direction"), *d)?,
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
        }
        MotionSpec::Twist {
            axis,
            amplitude,
            frequency,
            phase,
        } => {
            wave(*amplitude, *frequency, *phase)?;
            Path::Twist {
                axis: direction(key.key("axis"), *axis)?,
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
        }
        MotionSpec::Samples { times, offsets } => {
            if times.is_empty() || times.len() != offsets.len() {
                return Err(Invalid::at(
                    key.clone(),
                    format!(
                        "times ({}) and offsets ({}) need the same, non-zero length",
                        times.len(),
                        offsets.len()
                    ),
                ));
            }
            if let Some(i) = times.windows(2).position(|w| w[1] <= w[0] || w[1].is_nan()) {
                return Err(Invalid::new(
                    key.key("times").index(i + 1),
                    times[i + 1],
                    "allowed: strictly increasing times",
                ));
            }
            let offsets = offsets
                .iter()
                .enumerate()
                .map(|(i, o)| finite(key.key("offsets").index(i), *o))
                .collect::<Checked<Vec<_>>>()?;
            Path::Samples {
                times: times.clone(),
                offsets,
            }
        }
        MotionSpec::Sum { parts } => Path::Sum(
            parts
                .iter()
                .enumerate()
                .map(|(i, p)| path(&key.key("parts").index(i), p))
                .collect::<Checked<Vec<_>>>()?,
        ),
        MotionSpec::Static | MotionSpec::Servo { .. } | MotionSpec::RigidBody { .. } => {
            return Err(Invalid::at(
                key.key("kind"),
                "allowed in a sum: translate, rotate, vibrate, twist, samples, sum",
            ))
        }
    })
}

/// What a run of `scene` records besides the world: its measurement spheres
/// (a tamping scene without `[[measure]]` measures under the sleeper), once
/// `[output]` is checked. A resumed run needs only this, not a new world.
pub fn recording(scene: &Scene) -> Checked<Vec<MeasureSphere>> {
    frame_style(&scene.output.frames)?;
    match &scene.tamping {
        Some(spec) if scene.measure.is_empty() => Ok(super::tamping::default_measures(spec)),
        _ => scene
            .measure
            .iter()
            .enumerate()
            .map(|(i, m)| measure(KeyPath::root("measure").index(i), m))
            .collect(),
    }
}

fn measure(key: KeyPath, spec: &MeasureSpec) -> Checked<MeasureSphere> {
    Ok(MeasureSphere {
        center: finite(key.key("center"), spec.center)?,
        radius: positive(key.key("radius"), spec.radius, "m")?,
    })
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

/// `[output.frames]`, checked.
pub fn frame_style(spec: &super::model::FramesSpec) -> Checked<crate::view::FrameStyle> {
    let key = KeyPath::root("output").key("frames");
    let view = spec
        .view
        .parse()
        .map_err(|e: String| Invalid::new(key.key("view"), &spec.view, e))?;
    let colour_by = spec
        .colour_by
        .parse()
        .map_err(|e: String| Invalid::new(key.key("colour_by"), &spec.colour_by, e))?;
    let [w, h] = spec.size;
    if !crate::view::frame_size_allowed(w, h) {
        return Err(Invalid::new(
            key.key("size"),
            format!("[{w}, {h}]"),
            format!(
                "allowed: [width, height], {}",
                crate::view::frame_sides_text()
            ),
        ));
    }
    if let Some(share) = spec.chains {
        check::within(key.key("chains"), share, 0.0, 1.0, "")?;
    }
    let clumps = spec
        .clumps
        .parse()
        .map_err(|e: String| Invalid::new(key.key("clumps"), &spec.clumps, e))?;
    Ok(crate::view::FrameStyle {
        view,
        size: (w, h),
        colour_by,
        chains: spec.chains,
        clumps,
    })
}
