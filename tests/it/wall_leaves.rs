//! A wall that leaves at a stage (`leaves = "..."`), run through `ballast
//! run`'s runner: a sphere resting on a shelf falls freely once the shelf
//! has left (the drop within 0.05 % of g t²/2: the first step's half kick
//! still carries the shelf's last force), the shelf's `history.csv` columns
//! are empty from then on, and a run `--from` the end of a stage may change
//! a leaving that is still to come, not one that has happened.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use ballast::dem::Motion;
use ballast::run::checkpoint;
use ballast::run::{self, progress::Silent, End, RunOptions};
use ballast::scene::{LoadedScene, SceneSource};

const SCENE: &str = concat!(
    one_basalt_sphere_scene!("[-0.5, -0.5, -0.5]", "[0.5, 0.5, 0.5]"),
    r#"position = [0.0, 0.0, 0.0199997]   # about its resting overlap

[[walls]]
kind = "plane"
name = "shelf"
material = "basalt"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
leaves = "drop"

[[walls]]
kind = "plane"
name = "floor"
material = "basalt"
point = [0.0, 0.0, -0.4]
normal = [0.0, 0.0, 1.0]

[[stages]]
name = "rest"
until = { max_time = 0.05, min_time = 0.05 }

[[stages]]
name = "drop"
until = { max_time = 0.1, min_time = 0.1 }

[[stages]]
name = "after"
until = { max_time = 0.01, min_time = 0.01 }

[output]
history_every = 1000
"#
);

const G: f64 = 9.81;

/// Runs the scene with `sets` into `out`, from the end-of-stage checkpoint `from`.
fn run_scene(dir: &Path, out: &str, sets: &[&str], from: Option<PathBuf>) -> Result<(), String> {
    let source = SceneSource::from_text("shelf.toml", SCENE, dir);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = LoadedScene::load(source, &sets).map_err(|e| e.to_string())?;
    let options = RunOptions {
        out: dir.join(out),
        end: End::SceneDuration,
        resume: None,
        from,
        stage: None,
        overwrite: false,
    };
    run::run(&loaded, &options, &AtomicBool::new(false), &mut Silent)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn world(path: PathBuf) -> ballast::dem::World {
    checkpoint::read(&path).unwrap().world
}

/// How far the sphere fell over stage `stage` of the run in `out`, against
/// the free fall from its state at the stage's start, m.
fn drop_over(out: &Path, before: &str, after: &str) -> (f64, f64) {
    let (a, b) = (world(out.join(before)), world(out.join(after)));
    let t = b.time() - a.time();
    let v0 = a.spheres.velocity[0].z;
    let fell = a.spheres.position[0].z - b.spheres.position[0].z;
    (fell, -v0 * t + 0.5 * G * t * t)
}

#[test]
fn a_wall_that_leaves_stops_acting_and_is_no_longer_recorded() {
    let dir = tempfile::tempdir().unwrap();
    run_scene(dir.path(), "out", &[], None).unwrap();
    let out = dir.path().join("out");
    let rested = world(out.join("01_rest.ckpt"));
    assert!(
        rested.spheres.velocity[0].length() < 1e-3,
        "the sphere rests on the shelf"
    );
    let (fell, free) = drop_over(&out, "01_rest.ckpt", "02_drop.ckpt");
    assert!(
        (fell - free).abs() < 5e-4 * free,
        "fell {fell} m, free fall {free} m"
    );
    let dropped = world(out.join("02_drop.ckpt"));
    assert_eq!(dropped.walls[0].motion, Motion::Withdrawn);
    assert_eq!(dropped.walls[0].pose, rested.walls[0].pose, "it stays put");
    assert_eq!(dropped.walls.len(), 2, "the floor keeps its index");

    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = history.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (stage, shelf_fz, floor_dz) = (column("stage"), column("shelf_fz"), column("floor_dz"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().any(|r| r[stage] == "0") && rows.iter().any(|r| r[stage] == "1"));
    for row in &rows {
        let gone = row[stage] != "0";
        assert_eq!(
            row[shelf_fz].is_empty(),
            gone,
            "shelf columns while it is in"
        );
        assert!(!row[floor_dz].is_empty(), "the floor stays");
    }
}

#[test]
fn a_run_from_a_stage_may_change_only_a_leaving_still_to_come() {
    let dir = tempfile::tempdir().unwrap();
    run_scene(dir.path(), "out", &[], None).unwrap();
    let out = dir.path().join("out");

    // from the end of "rest", the shelf may leave later: it holds the sphere through "drop"
    let later = ["walls[0].leaves=\"after\""];
    run_scene(dir.path(), "later", &later, Some(out.join("01_rest.ckpt"))).unwrap();
    let later_out = dir.path().join("later");
    let held = world(later_out.join("02_drop.ckpt"));
    assert!(
        held.spheres.velocity[0].length() < 1e-3,
        "still on the shelf"
    );
    let (fell, free) = drop_over(&later_out, "02_drop.ckpt", "03_after.ckpt");
    assert!(
        (fell - free).abs() < 5e-3 * free,
        "fell {fell} m, free fall {free} m"
    );

    // from the end of "drop", the shelf has left: keeping it is another scene
    let e = run_scene(dir.path(), "kept", &later, Some(out.join("02_drop.ckpt"))).unwrap_err();
    assert!(
        e.contains("written from another scene") && e.contains("[walls]"),
        "{e}"
    );
}

#[test]
fn a_wall_must_leave_after_it_enters() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |sets: &[&str]| run_scene(dir.path(), "bad", sets, None).unwrap_err();
    let e = refused(&["walls[0].leaves=\"rest\""]);
    for part in ["walls[0].leaves", "\"rest\"", "one of \"drop\", \"after\""] {
        assert!(e.contains(part), "'{part}' missing from: {e}");
    }
    let e = refused(&["walls[0].leaves=\"gone\""]);
    assert!(
        e.contains("walls[0].leaves") && e.contains("a stage name"),
        "{e}"
    );
    let e = refused(&["walls[0].stage=\"after\"", "walls[0].leaves=\"after\""]);
    assert!(e.contains("allowed: none"), "{e}");
}
