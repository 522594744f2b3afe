//! The reduced tamping cycle on a settled bed (example `tamp_bed`), through
//! the real `ballast run`: every phase of the sleeper and of both tines
//! happens in order, the vibrating tips never cross the squeezing limit
//! (1e-9 m), each tine's squeeze ends with the ballast pushing back at the
//! squeeze force (its mean over a vibration period within 5 %), and the
//! tamping changes the solid fraction under the sleeper (by more than 0.5
//! percentage points between the start of the cycle and the end).

use crate::common;

use std::collections::HashMap;
use std::process::Command;

#[test]
fn a_reduced_cycle_runs_every_phase_and_changes_the_compaction_under_the_sleeper() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tamp");
    let run = Command::new(env!("CARGO_BIN_EXE_ballast"))
        // rows every 10 steps: about 700 per vibration period. The push of a
        // vibrating tine comes in blows a few tens of steps long, so rows 50
        // steps apart alias them: on one bed whose per-step period mean was
        // 147 N, those rows gave anywhere from 113 to 167 N depending on which
        // step they started at (10 steps apart: 145 to 149 N).
        .args([
            "run",
            "--example",
            "tamp_bed",
            "--set",
            "output.history_every=10",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let phases = common::phases(&out);
    for who in ["", "0", "1"] {
        let mine: Vec<&str> = phases
            .iter()
            .filter(|p| p.0 == who)
            .map(|p| p.1.as_str())
            .collect();
        let expected: &[&str] = if who.is_empty() {
            &["lift", "lowering"]
        } else {
            &["insertion", "squeeze", "hold", "release", "withdrawal"]
        };
        assert_eq!(mine, expected, "phases of '{who}'");
        let times: Vec<(f64, f64)> = phases
            .iter()
            .filter(|p| p.0 == who)
            .map(|p| (p.2, p.3))
            .collect();
        assert!(times
            .windows(2)
            .all(|w| w[0].1 <= w[1].0 && w[0].0 < w[0].1));
    }
    // history columns
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<HashMap<&str, f64>> = lines
        .map(|l| {
            names
                .iter()
                .copied()
                .zip(l.split(',').map(|v| v.parse().unwrap()))
                .collect()
        })
        .collect();
    // limit: sleeper centre x 0.25, half the default limit (its width 0.2) each side
    for r in &rows {
        assert!(
            r["tine0_x"] <= 0.25 - 0.1 + 1e-9,
            "front tine at {}",
            r["tine0_x"]
        );
        assert!(
            r["tine1_x"] >= 0.25 + 0.1 - 1e-9,
            "back tine at {}",
            r["tine1_x"]
        );
        assert!(r["tine0_f"].is_finite() && r["tine1_f"].is_finite());
    }
    // force control: over the last vibration period (35 Hz) of each tine's
    // squeeze, the ballast pushes back with the squeeze force, 150 N (5 %)
    for (k, toward) in [(0, 1.0), (1, -1.0)] {
        let end = phases
            .iter()
            .find(|p| p.0 == k.to_string() && p.1 == "squeeze")
            .unwrap()
            .3;
        let fx = format!("tine{k}_fx");
        let window: Vec<f64> = rows
            .iter()
            .filter(|r| r["time"] > end - 1.0 / 35.0 && r["time"] <= end)
            .map(|r| -r[fx.as_str()] * toward)
            .collect();
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        assert!(
            window.len() >= 100 && (mean - 150.0).abs() < 0.05 * 150.0,
            "tine {k} ends its squeeze at {mean} N (mean of {} rows)",
            window.len()
        );
    }
    let start = phases[0].2;
    let before = rows.iter().rfind(|r| r["time"] <= start).unwrap()["m0_solid_fraction"];
    let after = rows.last().unwrap()["m0_solid_fraction"];
    println!("solid fraction under the sleeper: {before:.4} before the cycle, {after:.4} after");
    assert!((after - before).abs() > 0.005, "{before} → {after}");
}
