//! A stage's own friction and named walls, run through `ballast run`'s
//! runner: a sphere sliding on a floor keeps its speed exactly while the
//! stage sets friction 0, then rolls at 5/7 of it once the scene's friction
//! is back (the rigid-body result for a sliding solid sphere; 1 %), and the
//! named walls' columns of `history.csv` fill in once they are in the world
//! (the floor carries the sphere's weight, 1 %). The runner also tells its
//! progress which criteria of a stage are not met at each check, and none
//! once they hold.

use std::sync::atomic::AtomicBool;

use ballast::dem::World;
use ballast::run::checkpoint;
use ballast::run::history::Marks;
use ballast::run::progress::{Progress, Silent};
use ballast::run::{self, End, RunOptions};
use ballast::scene::{LoadedScene, SceneSource};

const SCENE: &str = concat!(
    one_basalt_sphere_scene!("[-1.0, -0.5, -0.1]", "[3.0, 0.5, 0.5]"),
    r#"position = [0.0, 0.0, 0.01998]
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

/// Runs `scene` through `ballast run`'s runner into `dir`/out, telling `progress`.
fn run_scene(scene: &str, dir: &std::path::Path, progress: &mut dyn Progress) -> RunOptions {
    let source = SceneSource::from_text("stages.toml", scene, dir);
    let loaded = LoadedScene::load(source, &[]).unwrap();
    let options = RunOptions {
        out: dir.join("out"),
        end: End::SceneDuration,
        resume: None,
        from: None,
        stage: None,
        overwrite: false,
    };
    run::run(&loaded, &options, &AtomicBool::new(false), progress).unwrap();
    options
}

#[test]
fn a_stage_sets_friction_and_named_walls_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let options = run_scene(SCENE, dir.path(), &mut Silent);
    let slid = checkpoint::read(&options.out.join("01_slide.ckpt"))
        .unwrap()
        .world;
    let v = slid.spheres.velocity[0];
    assert!((v.x - 1.0).abs() < 1e-9, "no friction, no slowing: {v}");
    assert_eq!(
        slid.friction(0, 0),
        Some(0.5),
        "the scene's friction is back"
    );
    let rolled = checkpoint::read(&options.out.join("02_roll.ckpt"))
        .unwrap()
        .world;
    let v = rolled.spheres.velocity[0].x;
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

/// A sphere thrown down onto the floor, settled until it is nearly still.
const DROP: &str = concat!(
    one_basalt_sphere_scene!("[-0.5, -0.5, -0.1]", "[0.5, 0.5, 0.5]"),
    r#"position = [0.0, 0.0, 0.05]
velocity = [0.0, 0.0, -0.5]

[[walls]]
kind = "plane"
material = "basalt"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[stages]]
name = "settle"
until = { max_time = 1.0, min_time = 0.0, max_speed = 0.005, check_every = 500 }
"#
);

/// Keeps what the runner says of the criteria, one entry per call.
#[derive(Default)]
struct Readings(Vec<Vec<String>>);

impl Progress for Readings {
    fn update(&mut self, _: &World, _: &Marks, _: Option<u64>, _: &str) {}
    fn criteria(&mut self, unmet: &[String]) {
        self.0.push(unmet.to_vec());
    }
    fn finish(&mut self) {}
}

#[test]
fn progress_hears_the_unmet_criteria_at_each_check_and_none_once_they_hold() {
    let dir = tempfile::tempdir().unwrap();
    let mut readings = Readings::default();
    let options = run_scene(DROP, dir.path(), &mut readings);
    let stages = std::fs::read_to_string(options.out.join("stages.csv")).unwrap();
    let row: Vec<&str> = stages.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[3], "criteria", "{stages}");
    let end_step: u64 = row[6].parse().unwrap();
    let readings = readings.0;
    // one reading per check (every 500 steps), then the stage's end clears it
    assert_eq!(readings.len() as u64, end_step / 500 + 1, "{readings:?}");
    let (met, unmet) = readings.split_last().unwrap();
    assert!(met.is_empty());
    let (last_check, falling) = unmet.split_last().unwrap();
    assert!(last_check.is_empty(), "the criteria held at the last check");
    assert!(!falling.is_empty());
    for r in falling {
        assert!(
            r.len() == 1 && r[0].starts_with("max_speed ") && r[0].ends_with("above 5.0000e-3 m/s"),
            "{r:?}"
        );
    }
}
