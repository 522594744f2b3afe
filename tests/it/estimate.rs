//! `--estimate`: it runs nothing and writes nothing, it says the wall time
//! of each stage and of the whole, and the bodies it counts before placing
//! them are the ones a run places. (Its accuracy against measured wall time
//! is tests/cost.rs, a test binary of its own so that its timings have the
//! machine to themselves.)

use std::path::Path;
use std::process::Command;

use ballast::run::estimate::{Load, Machine};
use ballast::run::{estimate_run, RunOptions};
use ballast::scene::{LoadedScene, SceneSource};

fn scene(name: &str, sets: &[&str]) -> LoadedScene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let path = format!("assets/scenes/{name}.toml");
    LoadedScene::load(SceneSource::from_file(Path::new(&path)).unwrap(), &sets).unwrap()
}

fn options(out: &Path) -> RunOptions {
    RunOptions::whole(out.to_path_buf())
}

/// A machine that steps the probe as the fit's machine did, with two
/// threads twice as fast: the estimate's arithmetic without a probe.
fn reference() -> Machine {
    let fitted = ballast::run::estimate::FITTED;
    let probe = fitted.probe;
    Machine {
        one_thread: probe,
        threads: 2,
        all_threads: probe / 2.0,
        overhead: fitted.overhead,
    }
}

#[test]
fn an_estimate_runs_nothing_and_ends_with_the_wall_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let o = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args([
            "run",
            "assets/scenes/half_track_small.toml",
            "--estimate",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists(), "--estimate wrote {}", out.display());
    for stage in ["ballast", "sleeper", "drown", "load", "tamp"] {
        assert!(
            text.lines().any(|l| l.starts_with(&format!("  {stage}: "))),
            "no line for stage {stage}:\n{text}"
        );
    }
    let last = text.lines().last().unwrap();
    let seconds: f64 = last
        .strip_prefix("estimated wall time: ")
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("last line {last:?}"));
    assert!(seconds > 0.0);
}

#[test]
fn the_steps_of_each_stage_are_its_simulated_time_over_the_time_step() {
    let dir = tempfile::tempdir().unwrap();
    let loaded = scene("half_track_small", &[]);
    let e = estimate_run(&loaded, &options(dir.path()), reference()).unwrap();
    assert_eq!(e.stages.len(), 5);
    // the first stage settles until its criteria hold, from min_time 0.3 s to max_time 0.6 s
    let ballast = &e.stages[0];
    assert_eq!((ballast.time.low, ballast.time.high), (0.3, 0.6));
    for s in &e.stages {
        assert!(
            (s.steps.likely - s.time.likely / s.dt).abs() < 1e-6,
            "{}",
            s.name
        );
        // at 50 GPa the stones' Rayleigh time sets every stage's step, tines or not
        assert_eq!(s.dt, e.dt, "{}", s.name);
        assert!(s.seconds.low <= s.seconds.likely && s.seconds.likely <= s.seconds.high);
    }
    // the drown stage's fill of 200 spheres joins the 470 of the first
    assert_eq!(e.stages[0].load.spheres, 470.0);
    assert_eq!(e.stages[2].load.spheres, 670.0);
    // the tines enter with the tamping stage
    assert!(e.stages[4].load.triangles > e.stages[3].load.triangles);
    let sum: f64 = e.stages.iter().map(|s| s.seconds.likely).sum::<f64>() + e.setup_seconds;
    assert!((e.total.likely - sum).abs() <= 1e-9 * sum);
}

#[test]
fn a_stage_whose_tines_set_the_time_step_is_estimated_at_the_step_they_set() {
    // at a ten-thousandth of the modulus the stones' step grows a hundredfold,
    // past what the tines' impacts at the cycle's top speed allow (their
    // step grows as the modulus to the -2/5 only)
    let dir = tempfile::tempdir().unwrap();
    let loaded = scene("half_track_stones", &["materials.0.youngs_modulus=5e6"]);
    let e = estimate_run(&loaded, &options(dir.path()), reference()).unwrap();
    let (tamp, bed) = e.stages.split_last().unwrap();
    assert!(bed.iter().all(|s| s.dt == e.dt));
    assert!(tamp.dt < 0.95 * e.dt, "{} against {}", tamp.dt, e.dt);
    assert!((tamp.steps.likely - tamp.time.likely / tamp.dt).abs() < 1e-6);
    // the step the world takes once the tamping stage brings its tines in
    let mut world = loaded.build().unwrap().world;
    let tines = loaded.built_tamping().unwrap().unwrap().tines;
    world
        .extend(ballast::dem::Additions {
            walls: tines,
            ..Default::default()
        })
        .unwrap();
    assert!(
        (world.dt() - tamp.dt).abs() <= 1e-12 * tamp.dt,
        "{} against {}",
        world.dt(),
        tamp.dt
    );
    assert!(world.critical().limit.contains("fastest wall"));
    let text = e.to_string();
    assert!(
        text.contains("(the fastest wall it brings in sets it)"),
        "{text}"
    );
}

#[test]
fn a_fill_by_solid_fraction_is_counted_as_the_build_places_it() {
    for (name, sets) in [
        ("pour_on_mesh", &[][..]),
        ("half_track", &["fills[0].region.max=[0.61, 0.4, 0.25]"][..]),
    ] {
        let loaded = scene(name, sets);
        let counted = &loaded.stage_loads().unwrap()[0];
        let built = loaded.build().unwrap().world;
        let placed = Load::of(&built);
        assert_eq!(counted.spheres as f64, placed.spheres, "{name}");
        assert_eq!(counted.clumps as f64, placed.clumps, "{name}");
        assert_eq!(counted.members as f64, placed.members, "{name}");
        assert!(counted.volume > 0.0);
    }
}
