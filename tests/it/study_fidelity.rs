//! `ballast study fidelity` on a tiny tamping scene of stones
//! (tests/scenes/fidelity_tiny.toml): every run goes through all five
//! stages, the report, `fidelity.csv` and every chart are written, each
//! level's scene is an ordinary scene in its folder, a level that does not
//! apply says why, `--report` reads the study again and `--resume` runs
//! nothing twice. The levels and the reference run their stages, so each
//! metric read is a measured one: the test checks where each must lie.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use ballast::run::progress::Silent;
use ballast::scene::SceneSource;
use ballast::study::fidelity::retime::SAMPLE_STEPS;
use ballast::study::fidelity::{self, FidelityStudy};

fn study(out: &Path, levels: &[&str]) -> FidelityStudy {
    FidelityStudy {
        source: SceneSource::from_file(Path::new("tests/scenes/fidelity_tiny.toml")).unwrap(),
        scale: 1.0,
        levels: levels.iter().map(|l| l.to_string()).collect(),
        seeds: 2,
        out: out.to_path_buf(),
        resume: false,
        report_only: false,
    }
}

#[test]
fn fidelity_study_runs_its_levels_and_writes_every_column_and_chart() {
    let dir = tempfile::tempdir().unwrap();
    let options = study(dir.path(), &["spheres"]);
    let results = fidelity::fidelity(&options, &AtomicBool::new(false), &mut Silent).unwrap();
    let names: Vec<&str> = results.iter().map(|r| r.run.name.as_str()).collect();
    assert_eq!(names, ["reference", "reference_seed2", "spheres"]);
    for r in &results {
        let f = r
            .finished()
            .unwrap_or_else(|| panic!("{} did not finish: {:?}", r.run.name, r.state));
        assert_eq!(f.stages.len(), 5, "{}", r.run.name);
        assert!(f.wall_seconds() > 0.0 && f.steps() > 0);
        let v = f.reading.values;
        // a settled bed of stones or spheres, read in the measurement spheres
        assert!(
            (0.1..0.9).contains(&v[0]),
            "{}: settled {}",
            r.run.name,
            v[0]
        );
        // coordination: a bed's before and after, its dip no higher
        assert!(
            v[3] > 0.5 && v[4] <= v[3] && v[5] > 0.0,
            "{}: {v:?}",
            r.run.name
        );
        // the tines pushed into the bed: work done on it, forces read
        assert!(
            v[7] > 0.0 && v[8] >= v[9] && v[9] > 0.0,
            "{}: {v:?}",
            r.run.name
        );
        assert!(!f.reading.tine_force.is_empty());
        // a level's scene is an ordinary scene in its folder, its files beside it
        let scene = r.run.dir.join("scene.toml");
        ballast::scene::LoadedScene::load(SceneSource::from_file(&scene).unwrap(), &[]).unwrap();
    }
    let spheres = results[2].finished().unwrap();
    let reference = results[0].finished().unwrap();
    assert_eq!(
        spheres.spheres, spheres.bodies,
        "the spheres level is spheres"
    );
    assert!(
        reference.spheres > 2 * reference.bodies,
        "the reference is clumps"
    );
    assert!(reference.template.is_some() && spheres.template.is_none());
    // spheres of the stones' volume are larger than the stones' members: a longer step
    assert!(spheres.tamp_dt > reference.tamp_dt);
    let csv = std::fs::read_to_string(dir.path().join("fidelity.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for metric in &fidelity::reading::METRICS {
        for suffix in ["", "_error", "_scatter"] {
            let column = format!("{}{suffix}", metric.key);
            assert!(
                header.contains(&column.as_str()),
                "fidelity.csv has {column}"
            );
        }
    }
    for column in [
        "wall_seconds",
        "speed_up",
        "estimated_seconds",
        "thrown_speed",
        "tine_force_l2",
        "tamp_wall_seconds",
    ] {
        assert!(header.contains(&column), "fidelity.csv has {column}");
    }
    assert_eq!(csv.lines().count(), 1 + results.len());
    // every row has every column, filled for a finished run
    for line in csv.lines().skip(1) {
        let cells = split_csv(line);
        assert_eq!(cells.len(), header.len(), "{line}");
        let at = |name: &str| &cells[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(at("state"), "finished");
        assert!(at("speed_up").parse::<f64>().unwrap() > 0.0);
        assert!(at("tine_work_error").parse::<f64>().is_ok());
    }
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for part in [
        "## Recommendation",
        "## Cost",
        "## Accuracy",
        "## Stone templates",
        "within the scatter",
    ] {
        assert!(report.contains(part), "report.md has {part}");
    }
    for metric in &fidelity::reading::METRICS {
        let chart = dir.path().join(format!("error_{}.png", metric.key));
        assert!(
            std::fs::read(&chart).unwrap().starts_with(b"\x89PNG"),
            "{}",
            chart.display()
        );
    }
    for chart in ["error_tine_force_l2.png", "tine_force.png"] {
        assert!(std::fs::read(dir.path().join(chart))
            .unwrap()
            .starts_with(b"\x89PNG"));
    }

    // --report reads the same study again, running nothing
    let again = FidelityStudy {
        report_only: true,
        ..options.clone()
    };
    let read = fidelity::fidelity(&again, &AtomicBool::new(false), &mut Silent).unwrap();
    assert_eq!(read, results);
    // --resume finds everything done and runs nothing
    let resumed = FidelityStudy {
        resume: true,
        ..options.clone()
    };
    let rerun = fidelity::fidelity(&resumed, &AtomicBool::new(false), &mut Silent).unwrap();
    assert_eq!(rerun, results);
    // without --resume a folder with results is refused
    let err = fidelity::fidelity(&options, &AtomicBool::new(false), &mut Silent).unwrap_err();
    assert!(err.contains("--resume"), "{err}");

    // a combined level run later into the same study joins its report,
    // the levels run before it kept there
    let combined = FidelityStudy {
        levels: vec!["e_0.1+spheres".into()],
        resume: true,
        ..options.clone()
    };
    let with_pair = fidelity::fidelity(&combined, &AtomicBool::new(false), &mut Silent).unwrap();
    let names: Vec<&str> = with_pair.iter().map(|r| r.run.name.as_str()).collect();
    assert_eq!(
        names,
        ["reference", "reference_seed2", "spheres", "spheres+e_0.1"]
    );
    assert_eq!(with_pair[..3], results[..]);
    let pair = with_pair[3]
        .finished()
        .expect("the combined level finished");
    // spheres at a tenth of the modulus: the bed's step, set by the
    // spheres' Rayleigh time, longer by √10 (the tamping's is cut by the
    // tines' speed, so it gains less)
    let bed_dt = |f: &fidelity::LevelResult| f.stages[0].sim_seconds / f.stages[0].steps as f64;
    let ratio = bed_dt(pair) / bed_dt(spheres);
    assert!((ratio - 10f64.sqrt()).abs() < 1e-3, "{ratio}");
    assert!(pair.tamp_dt >= spheres.tamp_dt);
    let every = FidelityStudy {
        report_only: true,
        ..options.clone()
    };
    let read = fidelity::fidelity(&every, &AtomicBool::new(false), &mut Silent).unwrap();
    assert_eq!(read, with_pair);
    let csv = std::fs::read_to_string(dir.path().join("fidelity.csv")).unwrap();
    assert!(csv.contains("spheres+e_0.1,combined,"), "{csv}");

    // --retime samples every finished run's stages in one call from the
    // states they saved, changing no run, and the report's speed-ups are
    // then of those samples
    let (timed, retimed) = fidelity::retimed(&options, &AtomicBool::new(false)).unwrap();
    assert_eq!(timed, 4);
    for (r, before) in retimed.iter().zip(&with_pair) {
        let (f, b) = (r.finished().unwrap(), before.finished().unwrap());
        assert_eq!((&f.reading, &f.stages), (&b.reading, &b.stages));
        let t = f.retimed.as_ref().expect("every run sampled");
        assert_eq!(t.stages.len(), f.stages.len());
        for (s, stage) in t.stages.iter().zip(&f.stages) {
            assert_eq!((&s.name, s.stage_steps), (&stage.name, stage.steps));
            // a stage shorter than the sample ends where it ended in the run
            assert_eq!(s.sampled_steps, stage.steps.min(SAMPLE_STEPS));
            assert!(s.seconds_per_step > 0.0 && s.estimated_per_step > 0.0);
        }
        assert!(!r.run.dir.join(".retime").exists(), "samples leave nothing");
    }
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for part in ["## Cost model", "| sampled, s |", "of the sampled times"] {
        assert!(report.contains(part), "report.md has {part}");
    }
    let csv = std::fs::read_to_string(dir.path().join("fidelity.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in csv.lines().skip(1) {
        let cells = split_csv(line);
        for name in ["sampled_seconds", "model_over_sampled"] {
            assert!(cells[column(name)].parse::<f64>().unwrap() > 0.0, "{line}");
        }
    }
    // a study cut off after a level's bed, before the rest of it saved a
    // state of its own (the folder's checkpoint is still the bed run's last),
    // runs the rest again from the bed, to the same figures
    let level = &retimed[2];
    let first = level.finished().unwrap();
    for (k, stage) in first.stages.iter().enumerate().skip(1) {
        let saved = level
            .run
            .dir
            .join(format!("{:02}_{}.ckpt", k + 1, stage.name));
        std::fs::remove_file(saved).unwrap();
    }
    let bed = level
        .run
        .dir
        .join(format!("01_{}.ckpt", first.stages[0].name));
    std::fs::copy(&bed, level.run.dir.join("checkpoint.ckpt")).unwrap();
    let again = fidelity::fidelity(&resumed, &AtomicBool::new(false), &mut Silent).unwrap();
    let rerun = again[2]
        .finished()
        .expect("the level cut off after its bed finished");
    let steps = |f: &fidelity::LevelResult| f.stages.iter().map(|s| s.steps).collect::<Vec<_>>();
    assert_eq!(
        (&rerun.reading, steps(rerun)),
        (&first.reading, steps(first))
    );

    // Ctrl-C before the first sample times nothing and keeps the last call's samples
    let kept = std::fs::read(retimed[0].run.dir.join("retime.csv")).unwrap();
    let (timed, _) = fidelity::retimed(&options, &AtomicBool::new(true)).unwrap();
    assert_eq!(timed, 0);
    assert_eq!(
        std::fs::read(retimed[0].run.dir.join("retime.csv")).unwrap(),
        kept
    );
}

/// Splits a CSV line at commas outside quotes.
fn split_csv(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

#[test]
fn levels_that_do_not_apply_say_why_and_bad_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let spheres_reference = FidelityStudy {
        source: SceneSource::example("half_track_small").unwrap(),
        levels: vec!["spheres".into(), "clumps_8".into()],
        seeds: 1,
        ..study(dir.path(), &[])
    };
    let e = fidelity::estimate(
        &spheres_reference,
        ballast::run::estimate::Machine::cached(),
    )
    .unwrap();
    let why = |name: &str| {
        e.runs
            .iter()
            .find(|r| r.0 == name)
            .unwrap()
            .1
            .as_ref()
            .err()
            .cloned()
    };
    assert!(why("spheres").unwrap().contains("spheres already"));
    assert!(why("clumps_8").unwrap().contains("not stones"));
    assert!(why("reference").is_none());
    assert!(e.total.likely > 0.0);
    assert!(
        !dir.path().join("reference").exists(),
        "an estimate writes nothing"
    );

    let bad = |f: FidelityStudy| {
        fidelity::fidelity(&f, &AtomicBool::new(false), &mut Silent).unwrap_err()
    };
    let base = study(dir.path(), &[]);
    assert!(bad(FidelityStudy {
        scale: 0.0,
        ..base.clone()
    })
    .contains("allowed: 0 < scale <= 1"));
    assert!(bad(FidelityStudy {
        seeds: 0,
        ..base.clone()
    })
    .contains("--seeds 0"));
    assert!(bad(FidelityStudy {
        levels: vec!["e_2".into()],
        ..base.clone()
    })
    .contains("allowed: reference"));
    let untamped = FidelityStudy {
        source: SceneSource::example("settle_box").unwrap(),
        ..base
    };
    assert!(bad(untamped).contains("last stage"));
}
