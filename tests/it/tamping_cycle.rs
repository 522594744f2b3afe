//! The tamping cycle's kinematics through the real `ballast run`, on a sleeper
//! and one tine pair with no ballast (tests/scenes/tamping_in_air.toml): every
//! phase happens in order and lasts what its inputs say (within two steps);
//! positions and velocities follow the inputs (1e-9 m); the vibration's
//! frequency and amplitude, from a windowed DFT of the tine position during
//! the hold, are within 1 %; the squeezing limit is never crossed (1e-9 m);
//! and a cycle resumed from a mid-cycle checkpoint ends bitwise as one run
//! straight through.

use crate::common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/scenes/tamping_in_air.toml"
);
const DT: f64 = 2e-5;

fn run(out: &Path, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["run", SCENE, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
}

/// history.csv as columns.
fn history(out: &Path) -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: HashMap<String, Vec<f64>> =
        names.iter().map(|n| (n.clone(), Vec::new())).collect();
    for l in lines {
        for (n, v) in names.iter().zip(l.split(',')) {
            cols.get_mut(n).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

fn out_dir(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(name);
    (dir, out)
}

// inputs of the scene
const LIFT: f64 = 0.02;
const LIFT_VELOCITY: f64 = 0.1;
const INSERTION_VELOCITY: f64 = 0.5;
const TIP_START: f64 = 0.2 + 0.02; // sleeper top + 20 mm
const TIP_END: f64 = LIFT - 0.015 - 0.17; // lifted bottom − depth − blade height
const LIMIT_X: f64 = 0.5 - 0.15 - 0.004; // half the limit from the centre, less the amplitude
const START_X: f64 = 0.5 - 0.125 - 0.06;
const SQUEEZE_VELOCITY: f64 = 0.1;
const HOLD: f64 = 0.4;
const RELEASE_VELOCITY: f64 = 0.2;
const WITHDRAWAL_VELOCITY: f64 = 0.5;
const FREQUENCY: f64 = 35.0;
const AMPLITUDE: f64 = 0.004;

#[test]
fn every_phase_happens_in_order_for_as_long_as_its_inputs_say() {
    let (_dir, out) = out_dir("cycle");
    run(&out, &[]);
    let p = common::phases(&out);
    let names: Vec<(&str, &str)> = p.iter().map(|r| (r.0.as_str(), r.1.as_str())).collect();
    let mut expected = vec![("", "lift")];
    for phase in ["insertion", "squeeze", "hold", "release", "withdrawal"] {
        expected.extend([("0", phase), ("1", phase)]);
    }
    expected.push(("", "lowering"));
    assert_eq!(names, expected);
    let squeeze = LIMIT_X - START_X;
    let duration: HashMap<&str, f64> = [
        ("lift", LIFT / LIFT_VELOCITY),
        ("insertion", (TIP_START - TIP_END) / INSERTION_VELOCITY),
        ("squeeze", squeeze / SQUEEZE_VELOCITY),
        ("hold", HOLD),
        ("release", squeeze / RELEASE_VELOCITY),
        ("withdrawal", (TIP_START - TIP_END) / WITHDRAWAL_VELOCITY),
        ("lowering", 0.05),
    ]
    .into();
    let mut previous_end = 0.0;
    for (tine, phase, start, end) in &p {
        let want = duration[phase.as_str()];
        assert!(
            ((end - start) - want).abs() <= 2.0 * DT,
            "{tine} {phase}: {} s, expected {want} s",
            end - start
        );
        if tine != "1" {
            assert!(
                (start - previous_end).abs() < 1e-12,
                "{phase} starts when the last ended"
            );
            previous_end = *end;
        }
    }
}

#[test]
fn tines_and_sleeper_follow_the_inputs_and_never_cross_the_limit() {
    let (_dir, out) = out_dir("kinematics");
    run(&out, &[]);
    let h = history(&out);
    let p = common::phases(&out);
    let window = |phase: &str| {
        let r = p.iter().find(|r| r.0 == "0" && r.1 == phase).unwrap();
        let t = &h["time"];
        let ks: Vec<usize> = (0..t.len())
            .filter(|&k| t[k] > r.2 + 1e-4 && t[k] < r.3 - 1e-4)
            .collect();
        ks
    };
    let (t, x, z) = (&h["time"], &h["tine0_x"], &h["tine0_z"]);
    // the sleeper rises at the lift velocity, then holds the lift
    let lift = p[0].3;
    for k in 0..t.len() {
        let want = if t[k] <= lift {
            LIFT_VELOCITY * t[k]
        } else {
            LIFT
        };
        if t[k] < p.last().unwrap().2 {
            assert!(
                (h["sleeper_z"][k] - want.min(LIFT)).abs() < 1e-9,
                "sleeper at {}",
                t[k]
            );
        }
    }
    // insertion and withdrawal at their velocities (vibration is along x only)
    for (phase, v) in [
        ("insertion", -INSERTION_VELOCITY),
        ("withdrawal", WITHDRAWAL_VELOCITY),
    ] {
        let ks = window(phase);
        for w in ks.windows(2) {
            let rate = (z[w[1]] - z[w[0]]) / (t[w[1]] - t[w[0]]);
            assert!((rate - v).abs() < 1e-6, "{phase}: {rate} m/s");
        }
    }
    assert!((z[window("squeeze")[0]] - TIP_END).abs() < 1e-9);
    // the vibrating tip never comes closer than the limit; it touches it in the hold
    let closest = x.iter().fold(f64::MIN, |m, v| m.max(*v));
    assert!(closest <= LIMIT_X + AMPLITUDE + 1e-9, "{closest}");
    assert!(closest >= LIMIT_X + AMPLITUDE - 1e-6, "{closest}");
    let back = x
        .iter()
        .zip(&h["tine1_x"])
        .map(|(a, b)| b - a)
        .fold(f64::MAX, f64::min);
    assert!(back >= 0.3 - 1e-9, "opposing tines {back} m apart");
    // frequency and amplitude from the hold
    let ks = window("hold");
    let samples: Vec<f64> = ks.iter().map(|&k| x[k]).collect();
    let dt = t[ks[1]] - t[ks[0]];
    let (f, a) = dominant(&samples, dt);
    println!("vibration: {f:.4} Hz, amplitude {:.4} mm", 1e3 * a);
    assert!((f - FREQUENCY).abs() < 0.01 * FREQUENCY, "{f} Hz");
    assert!((a - AMPLITUDE).abs() < 0.01 * AMPLITUDE, "{a} m");
}

/// Frequency and amplitude of the strongest sinusoid in `x` (sampled every
/// `dt`): Hann-windowed DFT, peak refined by a parabola through the log
/// magnitudes of the three bins around it.
fn dominant(x: &[f64], dt: f64) -> (f64, f64) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / n as f64).cos())
        .collect();
    let magnitude = |bin: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for k in 0..n {
            let phase = std::f64::consts::TAU * bin * k as f64 / n as f64;
            re += w[k] * (x[k] - mean) * phase.cos();
            im -= w[k] * (x[k] - mean) * phase.sin();
        }
        (re * re + im * im).sqrt()
    };
    let bins: Vec<f64> = (1..n / 2).map(|b| magnitude(b as f64)).collect();
    let peak = (0..bins.len())
        .max_by(|&a, &b| bins[a].total_cmp(&bins[b]))
        .unwrap();
    let (l, c, r) = (bins[peak - 1].ln(), bins[peak].ln(), bins[peak + 1].ln());
    let shift = 0.5 * (l - r) / (l - 2.0 * c + r);
    let bin = (peak + 1) as f64 + shift;
    let amplitude = 2.0 * magnitude(bin) / w.iter().sum::<f64>();
    (bin / (n as f64 * dt), amplitude)
}

#[test]
fn a_cycle_resumed_mid_squeeze_ends_as_one_run_straight_through() {
    let (_dir, straight) = out_dir("straight");
    run(&straight, &[]);
    let (_dir2, split) = out_dir("split");
    // stop in the squeeze (t = 1.1 s), then resume to the end
    run(
        &split,
        &["--steps", "55000", "--set", "output.checkpoint_every=5000"],
    );
    let ckpt = split.join("checkpoint.ckpt");
    run(&split, &["--resume", ckpt.to_str().unwrap()]);
    for file in ["history.csv", "phases.csv"] {
        let a = std::fs::read(straight.join(file)).unwrap();
        let b = std::fs::read(split.join(file)).unwrap();
        assert!(a == b, "{file} differs");
    }
}

#[test]
fn a_pivot_squeeze_keeps_the_limit_too() {
    let (_dir, out) = out_dir("pivot");
    run(
        &out,
        &["--set", "tamping.squeeze={kind=\"pivot\",pivot_height=0.6}"],
    );
    let h = history(&out);
    let closest = h["tine0_x"].iter().fold(f64::MIN, |m, v| m.max(*v));
    assert!(closest <= LIMIT_X + AMPLITUDE + 1e-9, "{closest}");
    let names: Vec<String> = common::phases(&out).iter().map(|r| r.1.clone()).collect();
    assert_eq!(names.last().map(String::as_str), Some("lowering"));
}

/// Bad tamping inputs stop the run before it starts, naming the key, the
/// value and what is allowed.
#[test]
fn bad_tamping_inputs_name_the_key_and_what_is_allowed() {
    for (set, parts) in [
        (
            "tamping.frequency=500",
            &["tamping.frequency = 500", "allowed: 1 to 200 Hz"][..],
        ),
        (
            "tamping.insertion_depth=-0.01",
            &["tamping.insertion_depth", "allowed: 0 to 0.2 m"][..],
        ),
        (
            "tamping.vibration={kind=\"expression\",x=\"a*sin(2*PI*f*s)\"}",
            &["tamping.vibration.x", "unknown variable 's'"][..],
        ),
        (
            "tamping.squeeze_limit=0.5",
            &["tamping.squeeze_limit", "below the opening distance"][..],
        ),
        (
            "tamping.tines.tilt=60",
            &["tamping.tines.tilt = 60", "allowed: -45 to 45 degrees"][..],
        ),
    ] {
        let (_dir, out) = out_dir("bad");
        let run = Command::new(env!("CARGO_BIN_EXE_ballast"))
            .args(["run", SCENE, "--set", set, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{set}: {stderr}");
        for p in parts {
            assert!(stderr.contains(p), "{set}: '{p}' missing from {stderr}");
        }
        assert!(!out.join("checkpoint.ckpt").exists());
    }
}

#[test]
fn a_tilted_tine_leans_its_top_towards_the_sleeper_about_its_tip() {
    use ballast::scene::{LoadedScene, SceneSource};
    let tines = |tilt: f64| {
        let source = SceneSource::from_file(Path::new(SCENE)).unwrap();
        let loaded = LoadedScene::load(source, &[format!("tamping.tines.tilt={tilt}")]).unwrap();
        loaded.built_tamping().unwrap().unwrap().tines
    };
    // mean vertex (a rotation about the tip moves it as it moves the tine)
    // and the tip's height
    let extent = |w: &ballast::dem::Wall| match &w.shape {
        ballast::dem::WallShape::Mesh(m) => {
            let n = m.vertices.len() as f64;
            let mean = m.vertices.iter().copied().sum::<glam::DVec3>() / n;
            let tip = m.vertices.iter().map(|v| v.z).fold(f64::MAX, f64::min);
            (mean, tip)
        }
        _ => unreachable!("tines are meshes"),
    };
    let (upright, tilted) = (tines(0.0), tines(10.0));
    // the front tine faces +x, the back one -x: both lean towards the sleeper
    for (k, sign) in [(0, 1.0), (1, -1.0)] {
        let (m0, tip0) = extent(&upright[k]);
        let (m1, tip1) = extent(&tilted[k]);
        let lean = sign * (m1.x - m0.x);
        let expected = (m0.z - tip0) * 10f64.to_radians().sin();
        assert!(
            (lean - expected).abs() < 0.05 * expected,
            "tine {k}: lean {lean}, expected {expected}"
        );
        assert!(m1.z < m0.z, "tine {k}: the tilted tine is not lower");
        assert!(
            (tip1 - tip0).abs() < 0.05 * (m0.z - tip0),
            "tine {k}: the tip moved from {tip0} to {tip1}"
        );
    }
}

/// The run's stderr and whether it succeeded, the scene's floor at `floor_z`
/// and its one sphere out of the way above it.
fn run_with_floor(out: &Path, floor_z: f64) -> (bool, String) {
    let floor = format!("walls.0.point=[0.0,0.0,{floor_z}]");
    let args = ["--set", &floor, "--set", "bodies.0.position=[0.9,0.9,0.5]"];
    let o = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["run", SCENE, "--time", "0.01", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn tines_that_would_end_below_the_subgrade_are_refused_and_near_it_warned() {
    let (_dir, out) = out_dir("floor");
    // the tips end 165 mm below a floor at the sleeper's bottom: no depth helps
    let (ok, err) = run_with_floor(&out, 0.0);
    assert!(!ok, "{err}");
    assert!(
        err.contains("165.0 mm below the subgrade")
            && err.contains("at least 150.0 mm higher")
            && err.contains("tamping.tines.blade_height"),
        "{err}"
    );
    assert!(!out.join("history.csv").exists(), "nothing ran");
    // 5 mm below a floor at -0.16: a depth of at most 10 mm keeps them above it
    let (ok, err) = run_with_floor(&out, -0.16);
    assert!(
        !ok && err.contains("insertion_depth of at most 0.0100 m"),
        "{err}"
    );
    // 25 mm above the floor, less than the 40 mm sphere: a warning, and the run goes on
    let (ok, err) = run_with_floor(&out, -0.19);
    assert!(ok, "{err}");
    assert!(
        err.contains("25.0 mm above the subgrade, less than the largest sphere (40.0 mm)"),
        "{err}"
    );
}
