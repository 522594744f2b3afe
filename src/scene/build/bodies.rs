//! The explicit bodies and the fills of a stage: spheres and clumps, each
//! checked, then placed clear of what is already there.

use std::rc::Rc;

use glam::{DQuat, DVec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::dem::clump::ClumpSpec;
use crate::dem::{Domain, SphereSpec, Wall};
use crate::scene::check::{self, absent, finite, positive, required, Checked};
use crate::scene::clump::{
    clump_body, pack_spec, random_rotation, Placement, StoneTemplate, TemplateCache,
};
use crate::scene::error::Invalid;
use crate::scene::fill::{self, PlacedSphere};
use crate::scene::key::KeyPath;
use crate::scene::model::{BodyShape, Scene};
use crate::scene::source::SceneSource;

use super::enters;
use super::physics::world_config;

/// The bodies and fills of one stage of a scene.
pub(super) struct StageBodies<'a> {
    pub(super) scene: &'a Scene,
    pub(super) source: &'a SceneSource,
    pub(super) stages: &'a [crate::stages::Stage],
    pub(super) stage: usize,
}

impl StageBodies<'_> {
    /// The explicit bodies, then the fills placed clear of `existing` bodies,
    /// of the explicit ones and of `walls`.
    pub(super) fn bodies(
        &self,
        existing: Vec<PlacedSphere>,
        walls: &[Wall],
        cache: &mut TemplateCache,
        templates: &mut Vec<String>,
    ) -> Checked<(Vec<SphereSpec>, Vec<ClumpSpec>)> {
        let scene = self.scene;
        let source = self.source;
        let names = scene.material_names();
        let domain = world_config(scene)?.domain;
        let mut placed: Vec<(PlacedSphere, usize, DVec3, DVec3)> = Vec::new();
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
                around_bodies.extend(c.members.iter().map(|(o, r)| PlacedSphere {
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
                for s in fill::place(&key, f, &around, seed, &mut fill::SphereFill)? {
                    let p = PlacedSphere {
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

/// An explicit sphere body, checked.
pub(super) fn sphere_body(
    key: &KeyPath,
    b: &crate::scene::model::BodySpec,
    material: usize,
    position: DVec3,
    domain: &Domain,
) -> Checked<(PlacedSphere, usize, DVec3, DVec3)> {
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
    Ok((PlacedSphere { position, radius }, material, velocity, spin))
}

/// The clumps of a clump fill: its stones packed (once each, through
/// `cache`), placed around `around`, each turned at random.
#[allow(clippy::too_many_arguments)]
pub(super) fn clump_fill(
    key: &KeyPath,
    f: &crate::scene::model::FillSpec,
    material: usize,
    around: &fill::Obstacles,
    seed: u64,
    stage_bodies: &StageBodies,
    cache: &mut TemplateCache,
    templates: &mut Vec<String>,
) -> Checked<Vec<ClumpSpec>> {
    let (stones, factors) = fill_stones(key, f, stage_bodies.source, cache)?;
    for (k, t) in stones.iter().enumerate() {
        templates.push(format!(
            "{key}.stones[{k}]: template of {}",
            t.template.description
        ));
    }
    let density = stage_bodies.scene.materials[material].density;
    let velocity = DVec3::from_array(f.velocity);
    let mut bodies = StoneFill {
        factors,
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

/// The stones of clump fill `f` (at key `key`), packed once each through
/// `cache`, and V / sieve size³ of each (the fill draws them in turn).
pub(super) fn fill_stones(
    key: &KeyPath,
    f: &crate::scene::model::FillSpec,
    source: &SceneSource,
    cache: &mut TemplateCache,
) -> Checked<(Vec<Rc<StoneTemplate>>, Vec<f64>)> {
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
                source,
                [key.key("min_radius_ratio"), key.key("smoothness")],
            )
        })
        .collect::<Checked<Vec<_>>>()?;
    let factors = stones
        .iter()
        .map(|t| t.template.volume() / t.sieve_size.powi(3))
        .collect();
    Ok((stones, factors))
}

/// A clump fill's stones, used in turn, each enlarged so that it passes
/// exactly its drawn sieve size, and turned at random.
pub(super) struct StoneFill<'a> {
    /// V / sieve size³ of each stone.
    factors: Vec<f64>,
    /// The fill's stones, in the scene's order.
    stones: &'a [Rc<StoneTemplate>],
    /// Draws the orientations.
    turn: ChaCha8Rng,
}

impl fill::FillKind for StoneFill<'_> {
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

    fn pose(&mut self, kind: usize, d: f64, spheres: &mut Vec<PlacedSphere>) -> DQuat {
        let t = &self.stones[kind];
        let turn = random_rotation(&mut self.turn);
        spheres.extend(t.template.spheres(d / t.sieve_size, turn));
        turn
    }
}
