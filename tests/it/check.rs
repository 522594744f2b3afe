//! `ballast check` end to end: the stored baselines pass on 1 and 2 threads and
//! through a checkpoint/resume; a perturbed value is reported with its file,
//! column, step and body; manifest tolerances let small changes pass and
//! larger ones fail; missing or malformed baselines give clear errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SCENES: [&str; 7] = [
    "example:drop",
    "example:settle_box",
    "example:pour_on_mesh",
    "example:stones_drop",
    "example:assorted_stones",
    "example:tamp_bed",
    "example:half_track_small",
];

fn stored() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/baselines")
}

fn check(scenes: &[&str], baselines: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let o: Output = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .arg("check")
        .args(scenes)
        .arg("--baseline")
        .arg(baselines)
        .args(extra)
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(!err.contains("panicked"), "{err}");
    (o.status.code(), out, err)
}

/// A copy of one stored baseline in a fresh folder.
fn copy_of(name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let to = dir.path().join(name);
    std::fs::create_dir_all(&to).unwrap();
    for entry in std::fs::read_dir(stored().join(name)).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
    dir
}

/// Multiplies the value at (`step`, `body`, `column`) of a CSV by `factor`.
fn perturb(path: &Path, step: &str, body: Option<&str>, column: &str, factor: f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == column).unwrap();
    let id = header.iter().position(|h| *h == "id");
    let mut done = false;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            let mut v: Vec<String> = l.split(',').map(String::from).collect();
            let hit = v[0] == step && body.is_none_or(|b| id.is_some_and(|i| v[i] == b));
            if hit && !done {
                done = true;
                let x: f64 = v[c].parse().unwrap();
                v[c] = (x * factor).to_string();
            }
            v.join(",")
        })
        .collect();
    assert!(done, "no row at step {step}");
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

#[test]
fn stored_baselines_pass_on_one_and_two_threads_and_through_a_resume() {
    let (code, out, err) = check(&SCENES, &stored(), &["--threads", "1"]);
    assert_eq!(code, Some(0), "{out}{err}");
    let all = format!("{} passed, 0 failed", SCENES.len());
    assert!(out.contains(&all), "{out}");
    let (code, out, err) = check(
        &SCENES,
        &stored(),
        &["--threads", "2", "--resume-at", "23456"],
    );
    assert_eq!(code, Some(0), "{out}{err}");
}

#[test]
fn a_perturbed_value_is_reported_with_column_step_and_body() {
    let dir = copy_of("settle_box");
    let base = dir.path();
    perturb(
        &base.join("settle_box/final_state.csv"),
        "60000",
        Some("17"),
        "vy",
        1.0 + 1e-9,
    );
    let (code, out, _) = check(&["example:settle_box"], base, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("final_state.csv: first difference at step 60000, body 17, column vy"),
        "{out}"
    );
    assert!(out.contains("1 failed"), "{out}");

    perturb(
        &base.join("settle_box/history.csv"),
        "30000",
        None,
        "kinetic_energy",
        1.0 + 1e-9,
    );
    let (_, out, _) = check(&["example:settle_box"], base, &[]);
    assert!(
        out.contains("history.csv: first difference at step 30000, column kinetic_energy"),
        "{out}"
    );
}

#[test]
fn a_manifest_tolerance_lets_small_changes_pass_and_larger_ones_fail() {
    let dir = copy_of("drop");
    let base = dir.path();
    let manifest = base.join("drop/manifest.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let tolerant = text.replace(
        "[tolerances]",
        "[tolerances.\"history.csv\"]\nkinetic_energy = { rel = 1e-6 }",
    );
    assert_ne!(text, tolerant, "the manifest has a [tolerances] table");
    std::fs::write(&manifest, tolerant).unwrap();
    let history = base.join("drop/history.csv");
    let pristine = std::fs::read(&history).unwrap();
    perturb(&history, "20000", None, "kinetic_energy", 1.0 + 1e-8);
    let (code, out, _) = check(&["example:drop"], base, &[]);
    assert_eq!(code, Some(0), "within rel 1e-6: {out}");
    std::fs::write(&history, &pristine).unwrap();
    perturb(&history, "20000", None, "kinetic_energy", 1.0 + 1e-4);
    let (code, out, _) = check(&["example:drop"], base, &[]);
    assert_eq!(code, Some(1), "beyond rel 1e-6: {out}");
    assert!(out.contains("column kinetic_energy"), "{out}");
}

#[test]
fn missing_or_malformed_baselines_are_clear_errors() {
    let empty = tempfile::tempdir().unwrap();
    let (code, _, err) = check(&["example:drop"], empty.path(), &[]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("no baseline at") && err.contains("--bless"),
        "{err}"
    );
    assert!(!empty.path().join("drop").exists(), "checking never writes");

    let dir = copy_of("drop");
    let manifest = dir.path().join("drop/manifest.toml");
    std::fs::write(&manifest, "scene = \"example:drop\"\nsteps = \"many\"\n").unwrap();
    let (code, _, err) = check(&["example:drop"], dir.path(), &[]);
    assert_eq!(code, Some(1));
    assert!(err.contains("manifest.toml: line 2"), "{err}");

    let dir = copy_of("drop");
    std::fs::write(dir.path().join("drop/history.csv"), "step,time\n0,0\n").unwrap();
    let (code, out, _) = check(&["example:drop"], dir.path(), &[]);
    assert_eq!(code, Some(1));
    assert!(out.contains("history.csv: columns differ"), "{out}");
}

#[test]
fn bless_writes_a_baseline_that_then_passes() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = check(
        &["example:drop"],
        dir.path(),
        &["--bless", "--steps", "3000"],
    );
    assert_eq!(code, Some(0), "{out}{err}");
    let manifest = std::fs::read_to_string(dir.path().join("drop/manifest.toml")).unwrap();
    assert!(
        manifest.contains("steps = 3000") && manifest.contains("scene_hash = "),
        "{manifest}"
    );
    assert!(manifest.contains(&format!("program = \"{}\"", env!("CARGO_PKG_VERSION"))));
    let (code, out, _) = check(&["example:drop"], dir.path(), &[]);
    assert_eq!(code, Some(0), "{out}");
    // a changed scene no longer matches its baseline
    std::fs::write(
        dir.path().join("scene.toml"),
        ballast::scene::examples::scene_text("drop")
            .unwrap()
            .replace("radius = 0.02", "radius = 0.021"),
    )
    .unwrap();
    std::fs::rename(dir.path().join("drop"), dir.path().join("scene")).unwrap();
    let scene = dir.path().join("scene.toml");
    let (code, out, _) = check(&[scene.to_str().unwrap()], dir.path(), &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("the scene changed since the baseline was blessed"),
        "{out}"
    );
}
