//! Every example scene parses, builds, runs a few hundred steps and writes
//! outputs whose columns are the ones `DESIGN.md` names.

use std::sync::atomic::AtomicBool;

use ballast::run::progress::Silent;
use ballast::run::{End, RunOptions, Summary};
use ballast::scene::{examples, LoadedScene, SceneSource};

/// Runs `loaded` to step `steps` into a fresh folder.
fn run_steps(loaded: &LoadedScene, steps: u64) -> (tempfile::TempDir, Summary) {
    let dir = tempfile::tempdir().unwrap();
    let options = RunOptions {
        out: dir.path().to_path_buf(),
        end: End::Steps(steps),
        resume: None,
        from: None,
        stage: None,
        overwrite: false,
    };
    let summary = ballast::run::run(loaded, &options, &AtomicBool::new(false), &mut Silent)
        .unwrap_or_else(|e| panic!("{}: {e}", loaded.source.name));
    (dir, summary)
}

const HISTORY_START: [&str; 5] = ["step", "time", "kinetic_energy", "contacts", "max_overlap"];
const TRAJECTORY: &str = "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz,qw,qx,qy,qz";

#[test]
fn every_example_runs_and_writes_design_columns() {
    let names: Vec<&str> = examples::names().collect();
    assert_eq!(names.len(), 8, "{names:?}");
    for name in names {
        // write every output often so each one is exercised
        let sets = [
            "output.history_every=50",
            "output.trajectory_every=100",
            "output.vtk_every=100",
            "output.checkpoint_every=150",
        ]
        .map(String::from);
        let loaded = LoadedScene::load(SceneSource::example(name).unwrap(), &sets)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (dir, summary) = run_steps(&loaded, 300);
        assert_eq!(summary.step, 300, "{name}");
        assert!(summary.bodies > 0, "{name}");

        let history = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
        let mut lines = history.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[..5], HISTORY_START, "{name}");
        let measures = loaded.scene.measure.len();
        // a tamping scene adds phase, sleeper_z and 7 columns per tine
        let tamping = loaded
            .scene
            .tamping
            .as_ref()
            .map_or(0, |t| 2 + 7 * 2 * t.tines.pairs.len());
        // a staged scene adds the stage column
        let staged = usize::from(!loaded.scene.stages.is_empty());
        assert_eq!(
            header.len(),
            5 + staged + 8 * measures + tamping,
            "{name}: {header:?}"
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 7, "{name}: rows at steps 0, 50, …, 300");
        for row in &rows {
            assert_eq!(row.split(',').count(), header.len(), "{name}: {row}");
        }
        assert!(rows[6].starts_with("300,"), "{name}: {}", rows[6]);

        let trajectory = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
        let mut lines = trajectory.lines();
        assert_eq!(lines.next().unwrap(), TRAJECTORY, "{name}");
        assert_eq!(
            lines.count(),
            4 * summary.bodies,
            "{name}: steps 0, 100, 200, 300"
        );

        let clumps = summary.bodies != summary.spheres;
        let kinds: &[&str] = if clumps {
            &["particles", "contacts", "walls", "clumps"]
        } else {
            &["particles", "contacts", "walls"]
        };
        for kind in kinds {
            let f = dir.path().join(format!("vtk/{kind}_0000000300.vtk"));
            let text = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{f:?}: {e}"));
            assert!(
                text.starts_with("# vtk DataFile Version 3.0"),
                "{name} {kind}"
            );
        }
        let ckpt = ballast::run::checkpoint::read(&dir.path().join("checkpoint.ckpt")).unwrap();
        assert_eq!(ckpt.world.steps(), 300, "{name}");
    }
}

#[test]
fn the_readme_walkthrough_scene_builds_and_runs() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme
        .find("```toml\n[simulation]")
        .expect("the walkthrough block")
        + 8;
    let end = start + readme[start..].find("```").unwrap();
    let source =
        SceneSource::from_text("README.md", &readme[start..end], std::path::Path::new("."));
    let loaded = LoadedScene::load(source, &[]).unwrap_or_else(|e| panic!("{e}"));
    let (_dir, summary) = run_steps(&loaded, 50);
    assert_eq!(summary.bodies, 251);
}
