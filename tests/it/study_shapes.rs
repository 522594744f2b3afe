//! `ballast study shapes` at a reduced scale (172 particles per gradation):
//! the sphere gradations run their three stages, the lid compacts the bed,
//! the tine reaches its depth, the report's tables and charts are written
//! (with how each stage ended);
//! the clump gradations' scenes build.

use std::sync::atomic::{AtomicBool, Ordering};

use ballast::dem::World;
use ballast::run::history::Marks;
use ballast::run::progress::{Progress, Silent};
use ballast::scene::{LoadedScene, SceneSource};
use ballast::stages::Ending;
use ballast::study::{self, ShapeStudy};

/// Width and height of a PNG, from its IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG signature");
    let be = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The sphere gradations run through (the clumps' smallest Hertz step makes
/// theirs minutes even at this scale; their scenes are built below).
#[test]
fn shape_study_runs_the_sphere_gradations_and_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let options = ShapeStudy {
        out: dir.path().to_path_buf(),
        scale: 0.04,
        only: vec!["identical_spheres".into(), "assorted_spheres".into()],
        resume: false,
        report_only: false,
    };
    let results = study::shapes(&options, &AtomicBool::new(false), &mut Silent).unwrap();
    assert_eq!(results.len(), 2);
    let setup = study::Setup::at(0.04).unwrap();
    for r in &results {
        let name = r.run.gradation.name;
        assert_eq!((r.bodies, r.spheres), (setup.count, setup.count), "{name}");
        assert!(r.is_complete(), "{name}: {:?}", r.stages);
        let compacted = r.compacted.as_ref().unwrap();
        let insertion = r.insertion.as_ref().unwrap();
        assert!(
            compacted.bed_height < r.settled.bed_height,
            "{name}: the lid presses the bed down ({} → {} m)",
            r.settled.bed_height,
            compacted.bed_height
        );
        for m in [&r.settled, compacted] {
            assert!(
                (0.45..0.7).contains(&m.solid.stone) && m.coordination > 2.0,
                "{name}: a granular bed ({} solid, coordination {})",
                m.solid.stone,
                m.coordination
            );
        }
        // pushed at 0.5 m/s for as long as its depth takes: the last row is there
        let depth = insertion.last().unwrap().0;
        let planned =
            r.stages[2].sim_seconds * study::shapes::INSERT_SPEED - study::shapes::CLEARANCE;
        assert!(
            (depth - planned).abs() < 0.01 * planned,
            "{name}: {depth} of {planned} m"
        );
        assert!(
            insertion.iter().any(|p| p.2 > 0.0),
            "{name}: the bed resists"
        );
        // the bed takes work from the tine, at most its peak force over the depth
        let work = study::metrics::work_over_depth(insertion);
        let peak = insertion.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!(
            work > 0.0 && work < peak * depth,
            "{name}: work {work} J, peak {peak} N over {depth} m"
        );
        assert!(r.stages.iter().all(|s| s.wall_seconds > 0.0));
        // a stage that ended by its criteria read a ratio within them
        assert_eq!(r.stages.len(), 3, "{name}");
        for e in &r.stages[..2] {
            assert!(
                e.by == Ending::MaxTime
                    || (e.by == Ending::Criteria
                        && e.unbalanced_force <= study::shapes::UNBALANCED_RATIO),
                "{name}: {e:?}"
            );
        }
        // the folder's scene is a scene ballast runs: the three stages
        let scene = r.run.dir.join("scene.toml");
        let loaded = LoadedScene::load(SceneSource::from_file(&scene).unwrap(), &[]).unwrap();
        let stages: Vec<String> = loaded
            .stages()
            .unwrap()
            .into_iter()
            .map(|s| s.name)
            .collect();
        assert_eq!(stages, study::shapes::STAGES);
    }
    let out = dir.path();
    let summary = std::fs::read_to_string(out.join("shapes.csv")).unwrap();
    assert_eq!(summary.lines().count(), 3, "a header and two gradations");
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|&c| c == name).unwrap();
    let ended = column("compact_ended_by");
    let (work, mean) = (column("tine_work"), column("mean_tine_force"));
    let (insert_dt, reached) = (column("insert_dt"), column("tine_depth"));
    for (row, r) in summary.lines().skip(1).zip(&results) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[ended], r.stages[1].by.name(), "{row}");
        let insertion = r.insertion.as_ref().unwrap();
        let depth = insertion.last().unwrap().0;
        let (w, f): (f64, f64) = (cells[work].parse().unwrap(), cells[mean].parse().unwrap());
        assert_eq!(w, study::metrics::work_over_depth(insertion), "{row}");
        assert!(
            (f * depth - w).abs() <= 1e-9 * w,
            "{row}: mean force × depth is the work"
        );
        assert_eq!(cells[reached].parse::<f64>().unwrap(), depth, "{row}");
        // the insert stage's step is its own, at most the settle stage's
        let dt: f64 = cells[insert_dt].parse().unwrap();
        assert!(
            dt > 0.0 && dt <= r.dt,
            "{row}: insert dt {dt} s, settle {} s",
            r.dt
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("6.0 diameters of 40 mm across, against 17.5 at full scale"),
        "the reduced-scale caveat"
    );
    for table in ["tine_force.csv", "force_distribution.csv", "report.md"] {
        assert!(
            std::fs::metadata(out.join(table)).unwrap().len() > 100,
            "{table}"
        );
    }
    for chart in [
        "solid_fraction.png",
        "coordination.png",
        "contacts.png",
        "tine_force.png",
        "force_distribution.png",
    ] {
        let bytes = std::fs::read(out.join(chart)).unwrap();
        assert_eq!(png_size(&bytes), (900, 520), "{chart}");
    }
    // one panel of 300 pixels per gradation below a 50-pixel title
    let panels = std::fs::read(out.join("tine_force_panels.png")).unwrap();
    assert_eq!(png_size(&panels), (900, 50 + 2 * 300), "the tine's panels");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("63.35 %") && report.contains("assorted spheres"));
    assert!(
        report.contains("the last bin holds every force from 4.75 times the mean up"),
        "the contact-force chart's caption"
    );
    let ends = format!(
        "| identical spheres | {}, ratio {:.4} | {}, ratio {:.4} |",
        results[0].stages[0].by.name(),
        results[0].stages[0].unbalanced_force,
        results[0].stages[1].by.name(),
        results[0].stages[1].unbalanced_force
    );
    assert!(report.contains(&ends), "{ends} missing from the report");
}

/// The clump gradations' scenes build: every clump placed, members more
/// than bodies, stones of the volume of 40 mm spheres on average.
#[test]
fn clump_gradation_scenes_build() {
    let setup = study::Setup::at(0.04).unwrap();
    for g in &study::GRADATIONS[2..] {
        let dir = tempfile::tempdir().unwrap();
        let stones = dir.path().join("stones");
        std::fs::create_dir_all(&stones).unwrap();
        let study::shapes::Shape::Clumps(names) = g.shape else {
            panic!("{} is a clump gradation", g.name)
        };
        for s in names {
            let bytes = ballast::scene::examples::asset(&format!("assets/stones/{s}.stl")).unwrap();
            std::fs::write(stones.join(format!("{s}.stl")), bytes).unwrap();
        }
        std::fs::write(
            dir.path().join("tine.stl"),
            study::shapes::tine(&setup).stl_bytes(),
        )
        .unwrap();
        let text = study::shapes::scene_text(g, &setup, Default::default());
        let source = SceneSource::from_text("scene.toml", &text, dir.path());
        let built = LoadedScene::load(source, &[]).unwrap().build().unwrap();
        let world = &built.world;
        assert_eq!(world.body_count(), setup.count, "{}", g.name);
        assert!(world.spheres.len() > 5 * setup.count, "{}: members", g.name);
        let volume: f64 = world.clumps.mass.iter().map(|m| m / 2750.0).sum::<f64>();
        let sphere = std::f64::consts::PI / 6.0 * 0.04f64.powi(3);
        let mean = volume / setup.count as f64;
        assert!(
            (0.6 * sphere..1.8 * sphere).contains(&mean),
            "{}: mean stone volume {mean} m³ vs a 40 mm sphere's {sphere}",
            g.name
        );
    }
}

#[test]
fn scales_out_of_range_are_refused() {
    for (scale, says) in [
        (0.0, "0 < scale <= 1"),
        (1.5, "0 < scale <= 1"),
        (0.001, "too few"),
    ] {
        let e = study::Setup::at(scale).unwrap_err();
        assert!(e.contains(says), "{e}");
    }
    let e = study::shapes(
        &ShapeStudy {
            out: std::env::temp_dir().join("ballast_study_unused"),
            scale: 0.04,
            only: vec!["cubes".into()],
            resume: false,
            report_only: false,
        },
        &AtomicBool::new(false),
        &mut Silent,
    )
    .unwrap_err();
    assert!(
        e.contains("--only cubes") && e.contains("identical_spheres"),
        "{e}"
    );
}

/// Sets the stop flag (as Ctrl-C does) once the run is `steps` steps into
/// the stage named `stage`.
struct StopIn<'a> {
    flag: &'a AtomicBool,
    stage: &'static str,
    steps: u64,
    first: Option<u64>,
}

impl Progress for StopIn<'_> {
    fn update(&mut self, world: &World, _: &Marks, _: Option<u64>, label: &str) {
        if label == self.stage {
            let first = *self.first.get_or_insert(world.steps());
            if world.steps() >= first + self.steps {
                self.flag.store(true, Ordering::Relaxed);
            }
        }
    }
    fn finish(&mut self) {}
}

/// A study cut off mid-stage reports the stages that finished (and so does
/// a report read alone from its folder), refuses to start again over its
/// results, and `resume` finishes it bitwise as the uninterrupted study does
/// (positions and velocities after the last stage, exactly); neither takes
/// a stage of another scale for this study's.
#[test]
fn a_cut_off_study_resumes_bitwise() {
    let study = |out: &std::path::Path, resume: bool| ShapeStudy {
        out: out.to_path_buf(),
        scale: 0.04,
        only: vec!["identical_spheres".into()],
        resume,
        report_only: false,
    };
    let whole = tempfile::tempdir().unwrap();
    study::shapes(
        &study(whole.path(), false),
        &AtomicBool::new(false),
        &mut Silent,
    )
    .unwrap();

    let cut = tempfile::tempdir().unwrap();
    let flag = AtomicBool::new(false);
    let mut stopper = StopIn {
        flag: &flag,
        stage: "compact",
        steps: 20_000,
        first: None,
    };
    let e = study::shapes(&study(cut.path(), false), &flag, &mut stopper).unwrap_err();
    assert!(e.contains("interrupted") && e.contains("--resume"), "{e}");
    assert!(e.contains("the report in"), "{e}");
    let report = || std::fs::read_to_string(cut.path().join("report.md")).unwrap();
    assert!(
        report().contains("**Not finished yet:** identical spheres (compact, insert)"),
        "{}",
        report()
    );
    let summary = std::fs::read_to_string(cut.path().join("shapes.csv")).unwrap();
    let row: Vec<&str> = summary.lines().nth(1).unwrap().split(',').collect();
    let settled: f64 = row[4].parse().unwrap();
    assert!(
        (0.45..0.7).contains(&settled),
        "settled solid fraction {settled}"
    );
    assert_eq!(row[5], "", "no compacted solid fraction yet: {summary}");
    // the report alone, read from what the cut-off study left, says the same
    let report_only = |out: &std::path::Path, scale: f64| {
        let only = ShapeStudy {
            scale,
            report_only: true,
            ..study(out, false)
        };
        study::shapes(&only, &AtomicBool::new(false), &mut Silent)
    };
    std::fs::remove_file(cut.path().join("report.md")).unwrap();
    let read = report_only(cut.path(), 0.04).unwrap();
    assert!(read.len() == 1 && read[0].compacted.is_none());
    assert!(
        report().contains("**Not finished yet:** identical spheres (compact, insert)"),
        "{}",
        report()
    );
    let empty = tempfile::tempdir().unwrap();
    let e = report_only(empty.path(), 0.04).unwrap_err();
    assert!(e.contains("nothing to report"), "{e}");
    let e = study::shapes(
        &study(cut.path(), false),
        &AtomicBool::new(false),
        &mut Silent,
    )
    .unwrap_err();
    assert!(
        e.contains("already holds results") && e.contains("--resume"),
        "{e}"
    );
    study::shapes(
        &study(cut.path(), true),
        &AtomicBool::new(false),
        &mut Silent,
    )
    .unwrap();
    assert!(!report().contains("Not finished"), "{}", report());

    let last = |dir: &std::path::Path| {
        let path = dir.join("identical_spheres/3_insert/03_insert.ckpt");
        ballast::run::checkpoint::read(&path).unwrap().world
    };
    let (a, b) = (last(whole.path()), last(cut.path()));
    assert_eq!(a.steps(), b.steps());
    assert!(a.spheres.position == b.spheres.position, "positions differ");
    assert!(
        a.spheres.velocity == b.spheres.velocity,
        "velocities differ"
    );
    let history = |dir: &std::path::Path| {
        std::fs::read_to_string(dir.join("identical_spheres/2_compact/history.csv")).unwrap()
    };
    assert_eq!(
        history(whole.path()),
        history(cut.path()),
        "the compact stage's history"
    );

    // a finished stage of another scene is not taken for this study's
    let other = ShapeStudy {
        scale: 0.05,
        ..study(cut.path(), true)
    };
    let e = study::shapes(&other, &AtomicBool::new(false), &mut Silent).unwrap_err();
    assert!(e.contains("written from another scene"), "{e}");
    let e = report_only(cut.path(), 0.05).unwrap_err();
    assert!(e.contains("written from another scene"), "{e}");
    assert!(report_only(cut.path(), 0.04).unwrap()[0].is_complete());
}

/// `--estimate` says each gradation's stages and writes nothing.
#[test]
fn the_shape_study_estimate_gives_each_stage_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let options = ShapeStudy {
        out: dir.path().join("study"),
        scale: 0.04,
        only: vec!["identical_spheres".into(), "identical_irregular".into()],
        resume: false,
        report_only: false,
    };
    let machine = ballast::run::estimate::Machine::cached();
    let estimates = study::estimate_shapes(&options, machine).unwrap();
    let names: Vec<&str> = estimates.iter().map(|e| e.0).collect();
    assert_eq!(names, ["identical_spheres", "identical_irregular"]);
    for (name, e) in &estimates {
        assert_eq!(e.stages.len(), 3, "{name}");
        assert!(e.total.likely > 0.0, "{name}");
    }
    // stones cost more than spheres of their size
    assert!(estimates[1].1.total.likely > estimates[0].1.total.likely);
    assert!(!options.out.exists(), "an estimate writes nothing");
}
