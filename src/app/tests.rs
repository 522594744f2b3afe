//! UI tests of the app through egui_kittest on the software adapter: each
//! drives the widgets (AccessKit actions, clicks, dropped files) and checks
//! the scene, the run and what is shown.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ballast::scene::SceneSource;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

use super::document::Document;
use super::BallastApp;

/// Longest wait for the simulation thread.
const PATIENCE: Duration = Duration::from_secs(120);

/// The app on the embedded example `name`, its runs writing into `out`.
fn app(name: &str, out: &Path) -> Harness<'static, BallastApp> {
    app_on(SceneSource::example(name).unwrap(), out)
}

/// The app on scene `source`, its runs writing into `out`.
fn app_on(source: SceneSource, out: &Path) -> Harness<'static, BallastApp> {
    let doc = Document::open(source, None).unwrap();
    let out = out.to_path_buf();
    Harness::builder()
        .with_size([1400.0, 900.0])
        .wgpu()
        .build_eframe(move |cc| BallastApp::writing_to(cc, doc, out))
}

/// Steps the UI until `done` holds of the app (the run is on its own thread).
fn wait_for(h: &mut Harness<'_, BallastApp>, what: &str, done: impl Fn(&BallastApp) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(start.elapsed() < PATIENCE, "timed out waiting for {what}");
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
}

fn tine_stl(app: &BallastApp) -> String {
    app.doc
        .loaded
        .scene
        .tamping
        .as_ref()
        .unwrap()
        .tines
        .stl
        .clone()
}

fn frequency(app: &BallastApp) -> f64 {
    app.doc.loaded.scene.tamping.as_ref().unwrap().frequency
}

#[test]
fn a_tamping_input_changes_the_scene_and_a_refused_one_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("tamp_bed", dir.path());
    h.run_steps(2);
    assert_eq!(frequency(h.state()), 35.0);
    assert!(!h.state().doc.dirty);
    h.get_by_label("vibration frequency")
        .set_value_accesskit(42.0);
    h.run_steps(2);
    assert_eq!(frequency(h.state()), 42.0);
    assert!(h.state().doc.dirty && h.state().stale);
    // the rerun button appears for the changed scene
    h.get_by_label("Rerun with the changed scene");
    h.get_by_label("vibration frequency")
        .set_value_accesskit(-5.0);
    h.run_steps(2);
    assert_eq!(
        frequency(h.state()),
        42.0,
        "a refused value changed the scene"
    );
    let problem = h
        .state()
        .inputs
        .problem()
        .expect("the refusal is shown")
        .to_string();
    assert!(problem.contains("frequency"), "{problem}");
    h.get_by_label(&problem);
}

#[test]
fn the_trajectory_plot_follows_frequency_and_amplitude() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("tamp_bed", dir.path());
    h.run_steps(2);
    // 35 Hz, 4 mm along the track
    h.get_by_label_contains("period 28.57 ms · peak offset 4.00 mm");
    h.get_by_label("vibration frequency")
        .set_value_accesskit(50.0);
    h.run_steps(2);
    h.get_by_label_contains("period 20.00 ms · peak offset 4.00 mm");
    h.get_by_label("vibration amplitude")
        .set_value_accesskit(0.0025);
    h.run_steps(2);
    h.get_by_label_contains("period 20.00 ms · peak offset 2.50 mm");
}

#[test]
fn the_tip_path_spans_one_period_and_the_amplitude() {
    let doc = Document::open(SceneSource::example("tamp_bed").unwrap(), None).unwrap();
    let built = doc.loaded.built_tamping().unwrap().unwrap();
    let path = super::trajectory::tip_path(built.inputs());
    assert!((path.period - 1.0 / 35.0).abs() < 1e-12);
    let last = path.offsets[0].last().unwrap();
    assert!((last[0] - 1e3 / 35.0).abs() < 1e-9, "ends after one period");
    assert!(
        (path.peak_offset - 0.004).abs() < 0.004 * 1e-3,
        "{}",
        path.peak_offset
    );
    assert_eq!(path.peak_angle, 0.0);
}

/// A file dropped on the window.
#[derive(Debug)]
struct Dropped(PathBuf);

impl eframe::egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_malformed_tine_stl_shows_the_error_and_keeps_the_tines() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.stl");
    std::fs::write(
        &bad,
        b"solid tine\n  facet normal 0 0 1\n  outer loop\n  vertex 0 0\nendsolid\n",
    )
    .unwrap();
    let mut h = app("tamp_bed", dir.path());
    h.run_steps(2);
    let before = tine_stl(h.state());
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(bad.clone())));
    h.run_steps(2);
    let app = h.state();
    assert_eq!(tine_stl(app), before);
    assert!(!app.doc.dirty);
    let Some(Err(message)) = &app.message else {
        panic!("no error shown: {:?}", app.message);
    };
    assert!(message.contains("broken.stl was not imported"), "{message}");
    h.get_by_label(message);
    // a good one is taken
    let good = dir.path().join("good.stl");
    std::fs::write(&good, ballast::tamping::tine::standard()[1].1.stl_bytes()).unwrap();
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(good.clone())));
    h.run_steps(2);
    let stl = tine_stl(h.state());
    assert!(stl.ends_with("good.stl"), "{stl}");
}

#[test]
fn play_pause_and_step_advance_simulated_time_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("settle_box", dir.path());
    wait_for(&mut h, "the initial state", |a| {
        !a.snapshot.frame.spheres.is_empty()
    });
    assert_eq!(h.state().snapshot.step, 0);
    h.get_by_label("Step").click();
    wait_for(&mut h, "one step", |a| a.snapshot.step == 1);
    let dt = h.state().snapshot.dt;
    assert!((h.state().snapshot.time - dt).abs() < 1e-15);
    h.get_by_label("Step N").click();
    wait_for(&mut h, "100 more steps", |a| a.snapshot.step == 101);
    assert!((h.state().snapshot.time - 101.0 * dt).abs() < 1e-12);
    h.get_by_label("Play").click();
    wait_for(&mut h, "playing", |a| a.snapshot.step > 1000);
    h.get_by_label("Pause").click();
    h.run_steps(1);
    let paused_at = {
        wait_for(&mut h, "the pause", |a| {
            a.sim.as_ref().unwrap().pace().paused
        });
        std::thread::sleep(Duration::from_millis(300));
        h.run_steps(3);
        h.state().snapshot.step
    };
    std::thread::sleep(Duration::from_millis(500));
    h.run_steps(3);
    assert_eq!(h.state().snapshot.step, paused_at, "a paused run went on");
    assert!(h.state().snapshot.time > 1000.0 * dt);
}

#[test]
fn the_clumps_switch_shows_stones_or_their_member_spheres() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("stones_drop", dir.path());
    wait_for(&mut h, "the initial state", |a| {
        !a.snapshot.frame.stones.instances.is_empty()
    });
    let free = h.state().snapshot.frame.spheres.len();
    assert_eq!(h.state().snapshot.frame.stones.instances.len(), 4);
    // the paused run draws its state again, as members
    h.get_by_label("members").click_accesskit();
    wait_for(&mut h, "a frame of members", |a| {
        a.snapshot.frame.stones.instances.is_empty()
    });
    assert!(h.state().snapshot.frame.spheres.len() > free + 4);
    h.get_by_label("stones").click_accesskit();
    wait_for(&mut h, "a frame of stones again", |a| {
        a.snapshot.frame.stones.instances.len() == 4
    });
    assert_eq!(h.state().snapshot.frame.spheres.len(), free);
}

#[test]
fn a_saved_checkpoint_reopens_at_its_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("settle_box", dir.path());
    wait_for(&mut h, "the initial state", |a| {
        !a.snapshot.frame.spheres.is_empty()
    });
    h.get_by_label("Step N").click();
    wait_for(&mut h, "100 steps", |a| a.snapshot.step == 100);
    let saved = dir.path().join("state.ckpt");
    let ctx = h.ctx.clone();
    h.state_mut().save_checkpoint(&saved, &ctx);
    wait_for(&mut h, "the continued run", |a| {
        a.snapshot.step == 100 && a.sim.as_ref().is_some_and(|s| !s.ended())
    });
    assert_eq!(h.state().doc.checkpoint.as_deref(), Some(saved.as_path()));
    let doc = Document::open_any(&saved).unwrap();
    let out = dir.path().join("reopened");
    let mut h2 = Harness::builder()
        .with_size([1400.0, 900.0])
        .wgpu()
        .build_eframe(move |cc| BallastApp::writing_to(cc, doc, out));
    wait_for(&mut h2, "the reopened state", |a| {
        !a.snapshot.frame.spheres.is_empty()
    });
    assert_eq!(h2.state().snapshot.step, 100);
}

#[test]
fn previewing_draws_the_scenes_tines_and_sleeper_over_the_viewport() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("tamp_bed", dir.path());
    wait_for(&mut h, "the initial state", |a| {
        !a.snapshot.frame.spheres.is_empty()
    });
    h.get_by_label("Tines").click_accesskit();
    h.run_steps(2);
    h.get_by_label("preview tines and sleeper in the viewport")
        .click_accesskit();
    h.run_steps(2);
    let app = h.state();
    let built = app.doc.loaded.built_tamping().unwrap().unwrap();
    let expected: usize = std::iter::once(&built.sleeper)
        .chain(&built.tines)
        .map(|w| match &w.shape {
            ballast::dem::WallShape::Mesh(m) => 3 * m.triangles.len(),
            _ => 0,
        })
        .sum();
    assert!(expected > 0);
    assert_eq!(app.preview.as_ref().map(Vec::len), Some(expected));
    if std::env::var_os("BALLAST_SAVE_APP_SHOT").is_some() {
        h.render().unwrap().save("/tmp/app_preview.png").unwrap();
    }
}

#[test]
fn recording_writes_the_viewport_at_each_multiple_of_its_interval() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("settle_box", dir.path());
    wait_for(&mut h, "the initial state", |a| {
        !a.snapshot.frame.spheres.is_empty()
    });
    h.state_mut().record_every = 40;
    h.get_by_label("Record").click();
    h.run_steps(1);
    h.get_by_label("Play").click();
    wait_for(&mut h, "three recorded frames", |a| {
        a.recording.as_ref().is_some_and(|r| r.frames >= 3)
    });
    h.get_by_label("Record").click();
    h.run_steps(3);
    assert!(h.state().recording.is_none(), "recording did not stop");
    let message = match &h.state().message {
        Some(Ok(m)) => m.clone(),
        other => panic!("no report of the recording: {other:?}"),
    };
    let frames = dir.path().join("frames");
    assert!(message.contains(&frames.display().to_string()), "{message}");
    let mut names: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    names.sort();
    assert!(names.len() >= 3, "{names:?}");
    for (k, n) in names.iter().take(3).enumerate() {
        // the first frame is the step recording began at, then every 40
        let step: u64 = n["frame_".len()..n.len() - 4].parse().unwrap();
        assert_eq!(step % 40, 0, "{n}");
        if k > 0 {
            let before: u64 = names[k - 1]["frame_".len()..names[k - 1].len() - 4]
                .parse()
                .unwrap();
            assert_eq!(step - before, 40, "{names:?}");
        }
    }
    // the viewport as it was shown (the status line may since have wrapped)
    let img = image::open(frames.join(&names[0])).unwrap();
    let (w, h) = h.state().viewport.as_ref().unwrap().target().unwrap().size;
    assert_eq!(img.width(), w);
    assert!(
        img.height().abs_diff(h) < h / 10,
        "{} against {h}",
        img.height()
    );
}

#[test]
fn unsaved_changes_are_asked_about_before_another_scene_opens() {
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        ballast::scene::examples::scene_text("drop").unwrap(),
    )
    .unwrap();
    let mut h = app("tamp_bed", dir.path());
    h.run_steps(2);
    h.get_by_label("vibration frequency")
        .set_value_accesskit(40.0);
    h.run_steps(2);
    h.state_mut().pending = Some(super::Pending::Open(other.clone()));
    h.run_steps(2);
    h.get_by_label_contains("changes that are not saved");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(frequency(h.state()), 40.0, "cancel kept the edited scene");
    assert!(h
        .query_by_label_contains("changes that are not saved")
        .is_none());
    h.state_mut().pending = Some(super::Pending::Open(other.clone()));
    h.run_steps(2);
    h.get_by_label("Discard").click();
    h.run_steps(2);
    assert!(
        h.state().doc.loaded.scene.tamping.is_none(),
        "the other scene is open"
    );
    assert_eq!(h.state().doc.path.as_deref(), Some(other.as_path()));
}

#[test]
fn a_scene_damped_by_ratios_edits_its_ratios() {
    let dir = tempfile::tempdir().unwrap();
    let text = ballast::scene::examples::scene_text("drop")
        .unwrap()
        .replace(
            "restitution = 0.5",
            "damping_normal = 0.3\ndamping_shear = 0.2",
        );
    let mut h = app_on(
        SceneSource::from_text("ratios", &text, dir.path()),
        dir.path(),
    );
    h.run_steps(2);
    h.get_by_label("Materials").click();
    h.run_steps(2);
    let ratios = |app: &BallastApp| {
        let it = &app.doc.loaded.scene.interactions[1];
        (it.damping_normal, it.damping_shear)
    };
    assert_eq!(ratios(h.state()), (Some(0.3), Some(0.2)));
    h.get_all_by_label("β_s")
        .nth(1)
        .unwrap()
        .set_value_accesskit(0.4);
    h.run_steps(2);
    assert_eq!(ratios(h.state()), (Some(0.3), Some(0.4)));
    assert!(h.state().stale, "the run is marked for a rerun");
    // a negative ratio is the scene's to refuse, and changes nothing
    h.get_all_by_label("β_n")
        .nth(1)
        .unwrap()
        .set_value_accesskit(-1.0);
    h.run_steps(2);
    assert_eq!(ratios(h.state()), (Some(0.3), Some(0.4)));
    let refusal = match &h.state().message {
        Some(Err(e)) => e.clone(),
        other => panic!("no refusal shown: {other:?}"),
    };
    assert!(refusal.contains("damping_normal"), "{refusal}");
}

/// Before Play the app shows what the run will cost, and once it runs, what
/// is left of it.
#[test]
fn the_estimate_shows_before_play_and_the_time_left_after() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app("settle_box", dir.path());
    wait_for(&mut h, "the estimate", |a| {
        a.sim.as_ref().unwrap().estimate().is_some()
    });
    let e = h.state().sim.as_ref().unwrap().estimate().unwrap();
    assert!(e.total.likely > 0.0 && e.total.low <= e.total.likely);
    h.run_steps(2);
    assert!(h.query_by_label_contains("estimated wall time").is_some());
    h.get_by_label("Step N").click();
    wait_for(&mut h, "100 steps", |a| a.snapshot.step == 100);
    h.run_steps(2);
    assert!(h.query_by_label_contains("to the end of the run").is_some());
}
