//! The half-track model at a reduced scale (example `half_track_small`),
//! through the real `ballast run`: all five stages run in order, each ends in
//! its checkpoint and a row of `stages.csv`; the tamping changes the
//! compaction under the sleeper (mean solid fraction of the two measurement
//! spheres under it up by more than 1 percentage point from the end of the
//! load stage to the end of the cycle); a sweep from `04_load.ckpt` reruns
//! the tamping alone, bitwise as in the run straight through for the scene's
//! own inputs and differently for another squeeze force, and tabulates both;
//! a change to what the earlier stages used is refused.

use std::path::Path;
use std::process::{Command, Output};

fn ballast(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["run", "--example", "half_track_small"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

/// Rows of a CSV as (header, rows of fields).
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

#[test]
fn five_stages_run_in_order_and_the_tamping_stage_reruns_from_the_loaded_state() {
    let dir = tempfile::tempdir().unwrap();
    let all = dir.path().join("all");
    ok(&ballast(&[], &all));
    let (h, stages) = table(&all.join("stages.csv"));
    let names: Vec<&str> = stages
        .iter()
        .map(|r| r[column(&h, "name")].as_str())
        .collect();
    assert_eq!(names, ["ballast", "sleeper", "drown", "load", "tamp"]);
    assert_eq!(stages[4][column(&h, "ended_by")], "cycle");
    for (i, name) in names.iter().enumerate() {
        assert!(all.join(format!("{:02}_{name}.ckpt", i + 1)).exists());
        if i > 0 {
            // each stage begins where the one before it ended
            assert_eq!(
                stages[i][column(&h, "start_step")],
                stages[i - 1][column(&h, "end_step")]
            );
        }
    }
    let (hh, rows) = table(&all.join("history.csv"));
    let stage = column(&hh, "stage");
    let stage_of = |r: &Vec<String>| r[stage].parse::<usize>().unwrap();
    assert!(rows.windows(2).all(|w| stage_of(&w[0]) <= stage_of(&w[1])));
    // the sleeper's and the tines' columns fill in when they come in
    let sleeper_z = column(&hh, "sleeper_z");
    let tine_x = column(&hh, "tine0_x");
    for r in &rows {
        assert_eq!(r[sleeper_z].is_empty(), stage_of(r) < 1, "{r:?}");
        assert_eq!(r[tine_x].is_empty(), stage_of(r) < 4, "{r:?}");
    }
    // m0 and m1 lie under the sleeper, m2 under the crib
    let under = [
        column(&hh, "m0_solid_fraction"),
        column(&hh, "m1_solid_fraction"),
    ];
    let mean = |r: &Vec<String>| {
        under
            .iter()
            .map(|&c| r[c].parse::<f64>().unwrap())
            .sum::<f64>()
            / 2.0
    };
    let loaded = mean(rows.iter().rfind(|r| stage_of(r) == 3).unwrap());
    let tamped = mean(rows.last().unwrap());
    println!("solid fraction under the sleeper: {loaded:.4} loaded, {tamped:.4} tamped");
    assert!(tamped - loaded > 0.01, "{loaded} → {tamped}");

    // the tamping stage alone, from the loaded state, as a sweep over the
    // squeeze force: its first run has the scene's own inputs
    let from = all.join("04_load.ckpt");
    let from = from.to_str().unwrap();
    let study = dir.path().join("study");
    let sweep = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["sweep", "--example", "half_track_small", "--from", from])
        .args([
            "--vary",
            "tamping.squeeze_force=150,100",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(&study)
        .output()
        .unwrap();
    ok(&sweep);
    let (h2, rerun) = table(&study.join("run_001/history.csv"));
    assert_eq!(h2, hh);
    let first = rerun[0][0].clone();
    let straight: Vec<&Vec<String>> = rows.iter().skip_while(|r| r[0] != first).collect();
    assert_eq!(straight.len(), rerun.len());
    for (a, b) in straight.iter().zip(&rerun) {
        assert_eq!(*a, b, "the rerun differs from the run straight through");
    }
    assert_eq!(
        std::fs::read_to_string(all.join("phases.csv")).unwrap(),
        std::fs::read_to_string(study.join("run_001/phases.csv")).unwrap()
    );
    let (hs, summary) = table(&study.join("sweep.csv"));
    assert_eq!(summary.len(), 2);
    assert_eq!(summary[1][column(&hs, "tamping.squeeze_force")], "100");
    let gain = |r: &Vec<String>| r[column(&hs, "sleeper_gain")].parse::<f64>().unwrap();
    // the sweep's gain (checkpoint to checkpoint) is the straight run's over
    // its tamping (history rows up to 1000 steps from either end): 0.5 points
    let sleeper_gain = gain(&summary[0]);
    assert!(
        (sleeper_gain - (tamped - loaded)).abs() < 0.005,
        "{sleeper_gain} vs {}",
        tamped - loaded
    );
    // the insertion (and its peak force) is the same; the squeeze is not
    assert_ne!(
        summary[0][column(&hs, "mean_tine_force")],
        summary[1][column(&hs, "mean_tine_force")]
    );

    // what earlier stages used may not change; stages are named as they are
    let refused = ballast(
        &[
            "--from",
            from,
            "--stage",
            "tamp",
            "--set",
            "materials[0].density=2600",
        ],
        &dir.path().join("refused"),
    );
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(
        err.contains("[materials]") && err.contains("04_load.ckpt"),
        "{err}"
    );
    let done = ballast(
        &["--from", from, "--stage", "drown"],
        &dir.path().join("done"),
    );
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(
        err.contains("--stage drown") && err.contains("already done"),
        "{err}"
    );
    // tines lowered into the ballast are refused, pointing back at the saved state
    let low = ["--from", from, "--set", "tamping.tines.tip_start=0.2"];
    let low = ballast(&low, &dir.path().join("low"));
    let err = String::from_utf8_lossy(&low.stderr);
    assert!(
        err.contains("tine 0 cuts into") && err.contains(&format!("--from {from}")),
        "{err}"
    );
    let unknown = ballast(&["--stage", "squeeze"], &dir.path().join("unknown"));
    let err = String::from_utf8_lossy(&unknown.stderr);
    assert!(err.contains("ballast, sleeper, drown, load, tamp"), "{err}");
}
