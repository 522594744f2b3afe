//! Stages without running them through: bad `[[stages]]` and `stage = "..."`
//! inputs name the key and what is allowed; `World::extend` adds bodies and
//! walls to a running world, keeps what was there, and leaves the world as
//! it was when what it adds is refused.

use crate::common;

use ballast::dem::{Additions, SphereSpec, TimeStep, WorldBuilder};
use ballast::scene::{LoadedScene, SceneSource};
use glam::DVec3;

/// The error `half_track_small` with `sets` applied gives when its stages are checked.
fn stage_error(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let source = SceneSource::example("half_track_small").unwrap();
    match LoadedScene::load(source, &sets) {
        Err(e) => e.to_string(),
        Ok(loaded) => loaded
            .stages()
            .expect_err("the stages are refused")
            .to_string(),
    }
}

fn says(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "'{p}' missing from: {message}");
    }
}

#[test]
fn bad_stage_inputs_name_the_key_and_what_is_allowed() {
    let e = stage_error(&["fills[1].stage=\"cribs\""]);
    says(
        &e,
        &[
            "fills[1].stage",
            "\"cribs\"",
            "\"ballast\", \"sleeper\", \"drown\", \"load\", \"tamp\"",
        ],
    );
    let e = stage_error(&["tamping.sleeper.stage=\"tamp2\""]);
    says(&e, &["tamping.sleeper.stage", "a stage name"]);
    let e = stage_error(&["stages[1].name=\"ballast\""]);
    says(&e, &["stages[1].name", "unique"]);
    let e = stage_error(&["stages[1].name=\"sleeper 1\""]);
    says(&e, &["stages[1].name", "letters, digits"]);
    let e = stage_error(&["stages[3].kind=\"settle\""]);
    says(&e, &["stages[3].traffic", "not used by kind = \"settle\""]);
    let e = stage_error(&["stages[4].kind=\"settle\""]);
    says(&e, &["stages[4].until", "missing"]);
    let e = stage_error(&["stages[2].kind=\"tamp\""]);
    says(&e, &["stages[2].until", "not used by kind = \"tamp"]);
    let e = stage_error(&["stages[0].until.max_time=0"]);
    says(&e, &["stages[0].until.max_time", "> 0 s"]);
    let e = stage_error(&["stages[0].until.min_time=2"]);
    says(&e, &["stages[0].until.min_time", "up to max_time"]);
    let e = stage_error(&["stages[0].until.solid_fraction=1.5"]);
    says(&e, &["stages[0].until.solid_fraction", "0 to 1"]);
    let e = stage_error(&["stages[3].traffic.cycles=0"]);
    says(&e, &["stages[3].traffic.cycles", ">= 1"]);
    let e = stage_error(&["stages[3].traffic.share=0"]);
    says(&e, &["stages[3].traffic.share", "0 < share <= 1"]);
    let e = stage_error(&["tamping.sleeper.stage=\"tamp\""]);
    says(
        &e,
        &[
            "tamping.sleeper.stage",
            "after stage \"load\", which loads it",
        ],
    );
}

#[test]
fn a_scene_without_stages_refuses_stage_tags() {
    let source = SceneSource::example("tamp_bed").unwrap();
    let loaded = LoadedScene::load(source, &["fills[0].stage=\"ballast\"".to_string()]).unwrap();
    let e = loaded.stages().unwrap_err().to_string();
    says(&e, &["fills[0].stage", "only in a scene with [[stages]]"]);
}

#[test]
fn extend_adds_bodies_and_walls_to_a_running_world() {
    let mut b = WorldBuilder::new(ballast::dem::WorldConfig {
        gravity: DVec3::new(0.0, 0.0, -9.81),
        ..common::config(TimeStep::Auto)
    });
    let basalt = b.material(common::basalt());
    b.interaction(basalt, basalt, ballast::dem::Interaction::hertz(0.6, 0.5));
    b.sphere(SphereSpec::at_rest(
        0.02,
        basalt,
        DVec3::new(0.0, 0.0, 0.02),
    ));
    b.wall(common::floor());
    let mut world = b.build().unwrap();
    let steps = |seconds: f64, dt: f64| (seconds / dt) as u64;
    world.run(steps(0.3, world.dt())).unwrap();
    let resting = world.spheres.position[0];
    let force = world.spheres.force[0];
    let weight = world.spheres.mass[0] * 9.81;
    // a second sphere above the first, and a wall the world did not have
    let add = Additions {
        spheres: vec![SphereSpec::at_rest(
            0.02,
            basalt,
            resting + DVec3::new(0.0, 0.0, 0.05),
        )],
        walls: vec![ballast::dem::Wall::new(
            ballast::dem::WallShape::Plane {
                point: DVec3::new(0.5, 0.0, 0.0),
                normal: -DVec3::X,
            },
            0,
        )],
        ..Additions::default()
    };
    let walls = world.extend(add).unwrap();
    assert_eq!(walls, 1..2);
    assert_eq!(world.spheres.len(), 2);
    // the first sphere still rests: its force is its weight, its contact kept
    assert!(
        (force.z - weight).abs() < 1e-3 * weight,
        "{force} vs {weight}"
    );
    assert_eq!(world.spheres.force[0], force);
    assert_eq!(world.contact_count(), 1);
    world.run(steps(0.4, world.dt())).unwrap();
    // the new one has fallen onto it and both rest on the floor
    assert_eq!(world.contact_count(), 2);
    assert!((-world.walls[0].force.z - 2.0 * weight).abs() < 1e-2 * weight);
    assert!(world.spheres.velocity.iter().all(|v| v.length() < 1e-3));

    // a material without an interaction is refused and nothing changes
    let before = (world.spheres.len(), world.walls.len(), world.dt());
    let wrong = Additions {
        spheres: vec![SphereSpec::at_rest(0.02, 7, DVec3::new(0.2, 0.0, 0.3))],
        ..Additions::default()
    };
    let e = world.extend(wrong).unwrap_err().to_string();
    says(&e, &["material"]);
    assert_eq!(before, (world.spheres.len(), world.walls.len(), world.dt()));
    world.run(10).unwrap();
}
