//! A stage's own friction and named walls, run through `ballast run`'s
//! runner: a sphere sliding on a floor keeps its speed exactly while the
//! stage sets friction 0, then rolls at 5/7 of it once the scene's friction
//! is back (the rigid-body result for a sliding solid sphere; 1 %), and the
//! named walls' columns of `history.csv` fill in once they are in the world
//! (the floor carries the sphere's weight, 1 %).

mod common;

use std::sync::atomic::AtomicBool;

use ballast::io::checkpoint;
use ballast::run::{self, progress::Silent, End, RunOptions};
use ballast::scene::{LoadedScene, SceneSource};

const SCENE: &str = concat!(
    r#"
[simulation]
dt = 2e-6
gravity = [0.0, 0.0, -9.81]

[domain]
min = [-1.0, -0.5, -0.1]
max = [3.0, 0.5, 0.5]
"#,
    basalt_scene_materials!(),
    r#"
[[bodies]]
shape = "sphere"
material = "basalt"
radius = 0.02
position = [0.0, 0.0, 0.01998]
velocity = [1.0, 0.0, 0.0]

[[walls]]
kind = "plane"
name = "floor"
material = "basalt"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
kind = "box"
name = "fence"
material = "basalt"
min = [-0.9, -0.4, -0.05]
max = [2.9, 0.4, 0.45]
open = ["-z", "+z"]
stage = "roll"

[[stages]]
name = "slide"
friction = 0.0
until = { max_time = 0.05, min_time = 0.05 }

[[stages]]
name = "roll"
until = { max_time = 0.25, min_time = 0.25 }

[output]
history_every = 1000
"#
);

#[test]
fn a_stage_sets_friction_and_named_walls_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let source = SceneSource::from_text("slide.toml", SCENE, dir.path());
    let loaded = LoadedScene::load(source, &[]).unwrap();
    let options = RunOptions {
        out: dir.path().join("out"),
        end: End::SceneDuration,
        resume: None,
        from: None,
        stage: None,
        overwrite: false,
    };
    run::run(&loaded, &options, &AtomicBool::new(false), &mut Silent).unwrap();
    let slid = checkpoint::read(&options.out.join("01_slide.ckpt"))
        .unwrap()
        .world;
    let v = slid.bodies.velocity[0];
    assert!((v.x - 1.0).abs() < 1e-9, "no friction, no slowing: {v}");
    assert_eq!(
        slid.friction(0, 0),
        Some(0.5),
        "the scene's friction is back"
    );
    let rolled = checkpoint::read(&options.out.join("02_roll.ckpt"))
        .unwrap()
        .world;
    let v = rolled.bodies.velocity[0].x;
    assert!(
        (v - 5.0 / 7.0).abs() < 0.01 * 5.0 / 7.0,
        "rolling at {v} m/s"
    );

    let history = std::fs::read_to_string(options.out.join("history.csv")).unwrap();
    let mut lines = history.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (stage, floor_fz, fence_fx) = (column("stage"), column("floor_fz"), column("fence_fx"));
    assert!(header.contains(&"floor_dz") && header.contains(&"fence_fz"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for row in &rows {
        let in_roll = row[stage] == "1";
        assert_eq!(
            row[fence_fx].is_empty(),
            !in_roll,
            "fence columns only once it is in"
        );
    }
    let last = rows.last().unwrap();
    let weight = 2750.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.02f64.powi(3) * 9.81;
    let fz: f64 = last[floor_fz].parse().unwrap();
    assert!(
        (-fz - weight).abs() < 0.01 * weight,
        "floor carries {fz} N of {weight} N"
    );
    let fx: f64 = last[fence_fx].parse().unwrap();
    assert_eq!(fx, 0.0, "the fence is never touched");
}
