//! `ballast render` off-screen on the software adapter: the PNG has the size
//! asked for, and the pixels where the scene's spheres project are drawn
//! (not background) while the frame is not all one colour; bad arguments
//! are refused with what is allowed.

use std::process::Command;

use ballast::scene::{LoadedScene, SceneSource};
use ballast::view::{Camera, Frame, FrameOptions, NamedView};

/// The background, sRGB bytes (the renderer's clear colour).
const BACKGROUND: [u8; 3] = [31, 33, 38];

fn ballast() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
}

fn is_background(p: &image::Rgb<u8>) -> bool {
    p.0.iter().zip(BACKGROUND).all(|(a, b)| a.abs_diff(b) <= 2)
}

#[test]
fn a_rendered_scene_has_its_size_and_its_spheres_where_they_project() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("frame.png");
    let out = ballast()
        .args([
            "render",
            "example:settle_box",
            "--view",
            "iso",
            "--size",
            "320x240",
            "--out",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (320, 240));

    // where the camera puts the nearest spheres' centres
    let loaded = LoadedScene::load(SceneSource::example("settle_box").unwrap(), &[]).unwrap();
    let world = loaded.build().unwrap().world;
    let frame = Frame::of_world(
        &world,
        &FrameOptions {
            particle_scale: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    let camera = Camera::framing(frame.bounds.0, frame.bounds.1, NamedView::Iso);
    let clip = camera.view_projection(320.0 / 240.0);
    let mut spheres = frame.spheres.clone();
    let eye = camera.eye();
    spheres.sort_by(|a, b| {
        let d = |s: &ballast::view::SphereInstance| (glam::Vec3::from(s.centre) - eye).length();
        d(a).total_cmp(&d(b))
    });
    for s in spheres.iter().take(20) {
        let q = clip * glam::Vec3::from(s.centre).extend(1.0);
        let (x, y) = (q.x / q.w, q.y / q.w);
        let px = ((x + 1.0) * 0.5 * 320.0) as u32;
        let py = ((1.0 - y) * 0.5 * 240.0) as u32;
        let p = img.get_pixel(px.min(319), py.min(239));
        assert!(
            !is_background(p),
            "sphere at {:?} projects to ({px}, {py}), which is background",
            s.centre
        );
    }
    let background = img.pixels().filter(|p| is_background(p)).count() as f64 / (320.0 * 240.0);
    assert!(
        (0.05..0.95).contains(&background),
        "background share {background}"
    );
}

#[test]
fn render_refuses_bad_arguments_with_what_is_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("frame.png");
    let cases: [(&[&str], &str); 5] = [
        (
            &["render", "example:settle_box", "--size", "big"],
            "WIDTHxHEIGHT",
        ),
        (
            &["render", "example:settle_box", "--view", "front"],
            "iso, section, side, top",
        ),
        (&["render", "example:settle_box", "--chains", "2"], "[0, 1]"),
        (
            &["render", "example:stones_drop", "--clumps", "rocks"],
            "stones, members",
        ),
        (
            &["render", "no/such/scene.toml"],
            "cannot read the scene file",
        ),
    ];
    for (args, expected) in cases {
        let out = ballast()
            .args(args)
            .arg("--out")
            .arg(&png)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    assert!(!png.exists(), "a refused render wrote a file");
}

#[test]
fn a_run_with_frames_every_writes_a_frame_at_each_multiple() {
    let dir = tempfile::tempdir().unwrap();
    let out = ballast()
        .args([
            "run",
            "--example",
            "drop",
            "--steps",
            "250",
            "--set",
            "output.frames_every=100",
        ])
        .args([
            "--set",
            "output.frames.size=[64, 48]",
            "--set",
            "output.frames.view=\"side\"",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut frames: Vec<String> = std::fs::read_dir(dir.path().join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    frames.sort();
    assert_eq!(
        frames,
        [
            "frame_0000000000.png",
            "frame_0000000100.png",
            "frame_0000000200.png"
        ]
    );
    let img = image::open(dir.path().join("frames").join(&frames[2])).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
}

#[test]
fn a_bad_frame_style_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    for (set, expected) in [
        ("output.frames.view=\"front\"", "iso, section, side, top"),
        ("output.frames.size=[8, 8]", "16 to 8192"),
        ("output.frames.chains=1.5", "output.frames.chains"),
        ("output.frames.clumps=\"rocks\"", "stones, members"),
    ] {
        let out = ballast()
            .args([
                "run",
                "--example",
                "drop",
                "--steps",
                "10",
                "--set",
                "output.frames_every=5",
                "--set",
                set,
            ])
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{set} was accepted");
        assert!(err.contains(expected), "{set}: {err}");
        assert!(
            !dir.path().join("history.csv").exists(),
            "{set}: the run started"
        );
    }
}
