//! One test per kind of invalid scene input, through the real `ballast run`:
//! the message names the file, the line, the key and what is allowed, and the
//! process exits with status 1 without panicking.

use std::path::Path;
use std::process::Command;

use ballast::scene::examples;

/// Runs `ballast run` on the drop example changed by `edit`; returns stderr.
fn fails_with(edit: impl Fn(&str) -> String, extra: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let text = edit(examples::scene_text("drop").unwrap());
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .arg("run")
        .arg(&scene)
        .args(["--steps", "10", "--out"])
        .arg(dir.path().join("out"))
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!Path::new(&dir.path().join("out/checkpoint.ckpt")).exists());
    stderr
}

/// Asserts `stderr` names `bad.toml:LINE:`, then contains every part.
fn names(stderr: &str, line: usize, parts: &[&str]) {
    assert!(
        stderr.contains(&format!("bad.toml:{line}: ")),
        "line {line}: {stderr}"
    );
    for p in parts {
        assert!(stderr.contains(p), "'{p}' missing from: {stderr}");
    }
}

/// Line (1-based) of the first occurrence of `needle` in the drop example.
fn line_of(needle: &str) -> usize {
    let text = examples::scene_text("drop").unwrap();
    text.lines()
        .position(|l| l.contains(needle))
        .expect("in the example")
        + 1
}

#[test]
fn negative_radius() {
    let e = fails_with(|t| t.replace("radius = 0.02", "radius = -0.02"), &[]);
    names(
        &e,
        line_of("radius = 0.02"),
        &["bodies[0].radius = -0.02", "allowed: > 0 m"],
    );
}

#[test]
fn poisson_ratio_of_one_half() {
    let e = fails_with(|t| t.replacen("poisson = 0.2", "poisson = 0.5", 1), &[]);
    names(
        &e,
        line_of("poisson = 0.2"),
        &["materials[0].poisson = 0.5", "0 <= poisson < 0.5"],
    );
}

#[test]
fn negative_friction() {
    let e = fails_with(|t| t.replacen("friction = 0.6", "friction = -0.1", 1), &[]);
    names(
        &e,
        line_of("friction = 0.6"),
        &["interactions[0].friction = -0.1", "allowed: >= 0"],
    );
}

#[test]
fn unknown_material() {
    let e = fails_with(
        |t| {
            t.replace(
                "material = \"basalt\"\nposition",
                "material = \"granite\"\nposition",
            )
        },
        &[],
    );
    names(
        &e,
        line_of("material = \"basalt\""),
        &[
            "bodies[0].material = \"granite\"",
            "unknown material",
            "allowed: \"basalt\", \"steel\"",
        ],
    );
}

#[test]
fn missing_stl() {
    let e = fails_with(
        |t| {
            t.replace(
                "kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]",
                "kind = \"mesh\"\nstl = \"tines/missing.stl\"",
            )
        },
        &[],
    );
    names(
        &e,
        line_of("kind = \"plane\"") + 1,
        &[
            "walls[0].stl = \"tines/missing.stl\"",
            "cannot read",
            "missing.stl",
        ],
    );
}

#[test]
fn unknown_key() {
    let e = fails_with(
        |t| t.replacen("restitution = 0.5", "restitution = 0.5\nfrction = 1.0", 1),
        &[],
    );
    names(
        &e,
        line_of("restitution = 0.5") + 1,
        &[
            "interactions[0].frction",
            "unknown field `frction`",
            "`friction`",
        ],
    );
}

#[test]
fn time_step_above_critical_names_the_estimate() {
    let e = fails_with(|t| t.replace("dt = \"auto\"", "dt = 1e-3"), &[]);
    names(
        &e,
        line_of("dt = \"auto\""),
        &[
            "simulation.dt = 0.001",
            "critical time step",
            "allowed: dt <= ",
            "force_dt",
        ],
    );
}

#[test]
fn syntax_error_names_the_line() {
    let e = fails_with(|t| t.replace("[domain]", "[domain"), &[]);
    names(&e, line_of("[domain]"), &["expected `]`"]);
}

#[test]
fn bad_value_from_the_command_line_names_the_option() {
    let e = fails_with(|t| t.to_string(), &["--set", "materials[0].poisson=0.7"]);
    assert!(
        e.contains("bad.toml (--set): materials[0].poisson = 0.7"),
        "{e}"
    );
    let e = fails_with(|t| t.to_string(), &["--set", "materials[4].poisson=0.3"]);
    assert!(e.contains("materials has 2 entries"), "{e}");
}

#[test]
fn a_clump_from_an_open_mesh_is_refused() {
    // the ridge is an open surface: fine as a wall, not as a stone
    let text = examples::scene_text("stones_drop").unwrap().replacen(
        "stl = \"../stones/s04.stl\"",
        "stl = \"../meshes/ridge.stl\"",
        1,
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    let source = ballast::scene::SceneSource::from_text("bad.toml", &text, &dir);
    let e = ballast::scene::LoadedScene::load(source, &[])
        .unwrap()
        .build()
        .unwrap_err()
        .to_string();
    let line = text.lines().position(|l| l.contains("ridge.stl")).unwrap() + 1;
    names(
        &e,
        line,
        &[
            "bodies[0].stl = \"../meshes/ridge.stl\"",
            "not a closed solid",
            "open",
        ],
    );
    let with_radius = examples::scene_text("stones_drop").unwrap().replacen(
        "scale = 0.001\nmin_radius_ratio",
        "radius = 0.02\nscale = 0.001\nmin_radius_ratio",
        1,
    );
    let source = ballast::scene::SceneSource::from_text("bad.toml", &with_radius, &dir);
    let e = ballast::scene::LoadedScene::load(source, &[])
        .unwrap()
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bodies[0].radius: not used by shape = \"clump\""),
        "{e}"
    );
}
