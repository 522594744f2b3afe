//! Helpers shared by the integration tests: the thesis' basalt and steel, and
//! small worlds with one or two spheres.
#![allow(dead_code)]

use ballast::dem::{
    Domain, Interaction, Material, SphereSpec, TimeStep, Wall, WallShape, World, WorldBuilder,
    WorldConfig,
};
use glam::DVec3;

/// Basalt ballast (thesis Table 4.1), as the engine's benchmark has it.
pub fn basalt() -> Material {
    Material::basalt()
}

/// A config without gravity in a 1 m box, with the given time step.
pub fn config(dt: TimeStep) -> WorldConfig {
    WorldConfig {
        gravity: DVec3::ZERO,
        domain: Domain::new(DVec3::splat(-1.0), DVec3::splat(1.0)),
        time_step: dt,
        ..WorldConfig::default()
    }
}

/// A floor plane z = 0 of material 0.
pub fn floor() -> Wall {
    Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        0,
    )
}

/// One sphere of radius `r` moving at `v` towards the floor from just above contact.
pub fn sphere_on_floor(law: Interaction, r: f64, v: DVec3, w: DVec3, dt: TimeStep) -> World {
    let mut b = WorldBuilder::new(config(dt));
    let m = b.material(basalt());
    b.interaction(m, m, law);
    b.sphere(SphereSpec {
        radius: r,
        material: m,
        position: DVec3::new(0.0, 0.0, r * 1.000001),
        velocity: v,
        angular_velocity: w,
    });
    b.wall(floor());
    b.build().expect("valid world")
}

/// Runs until the sphere has touched and left the floor (or `max_steps`);
/// returns (max overlap, max normal force, contact duration).
pub fn run_impact(
    world: &mut World,
    max_steps: u64,
    mut probe: impl FnMut(&World) -> (f64, f64),
) -> (f64, f64, f64) {
    let (mut max_overlap, mut max_force) = (0.0f64, 0.0f64);
    let mut first: Option<f64> = None;
    let mut last = 0.0;
    let mut touching_before = false;
    for _ in 0..max_steps {
        world.step().expect("step");
        let (overlap, force) = probe(world);
        let touching = overlap > 0.0;
        if touching {
            if first.is_none() {
                first = Some(world.time() - world.dt());
            }
            last = world.time();
            max_overlap = max_overlap.max(overlap);
            max_force = max_force.max(force);
        }
        if touching_before && !touching {
            break;
        }
        touching_before = touching;
    }
    (max_overlap, max_force, last - first.unwrap_or(0.0))
}

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The twelve outward triangles (counter-clockwise from outside) of the box `a`–`b`.
pub fn box_soup(a: DVec3, b: DVec3) -> Vec<[DVec3; 3]> {
    let corner = |i: u32| {
        DVec3::new(
            if i & 1 == 1 { b.x } else { a.x },
            if i & 2 == 2 { b.y } else { a.y },
            if i & 4 == 4 { b.z } else { a.z },
        )
    };
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .map(|t| t.map(corner))
        .collect()
}

/// Rows of a tamping run's phases.csv: (tine, phase, start, end); tine is
/// empty for the sleeper's own phases.
pub fn phases(out: &std::path::Path) -> Vec<(String, String, f64, f64)> {
    std::fs::read_to_string(out.join("phases.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].into(),
                f[1].into(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
            )
        })
        .collect()
}

/// Scene TOML: basalt (Table 4.1) and its interaction with itself, friction
/// 0.5 and restitution 0.5. A macro, so that `concat!` can build a test's
/// scene constant from it.
#[macro_export]
macro_rules! basalt_scene_materials {
    () => {
        r#"
[[materials]]
name = "basalt"
density = 2750.0
youngs_modulus = 50e9
poisson = 0.2

[[interactions]]
between = ["basalt", "basalt"]
friction = 0.5
restitution = 0.5
"#
    };
}

/// Scene TOML up to one basalt sphere of radius 0.02 m, which the test goes
/// on to place: a 2 µs step, gravity, the domain from `$min` to `$max` (TOML
/// arrays as string literals) and [`basalt_scene_materials`].
#[macro_export]
macro_rules! one_basalt_sphere_scene {
    ($min:literal, $max:literal) => {
        concat!(
            r#"
[simulation]
dt = 2e-6
gravity = [0.0, 0.0, -9.81]

[domain]
min = "#,
            $min,
            "\nmax = ",
            $max,
            "\n",
            basalt_scene_materials!(),
            r#"
[[bodies]]
shape = "sphere"
material = "basalt"
radius = 0.02
"#
        )
    };
}
