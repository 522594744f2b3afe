//! Checkpoints through the real `ballast run`: resuming continues bitwise
//! (outputs and final state) even on another thread count and from a
//! checkpoint of the earlier, undeflated format, Ctrl-C saves and
//! exits, a kill at any moment leaves a readable checkpoint, and damaged
//! checkpoints are refused with a clear message.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use ballast::run::checkpoint;

fn ballast(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

const SCENE: [&str; 8] = [
    "run",
    "--example",
    "settle_box",
    "--set",
    "output.history_every=50",
    "--set",
    "output.trajectory_every=400",
    "--set=output.checkpoint_every=0",
];

/// Starts the settling example with no end in sight.
fn endless_run(out: &Path, extra: &[&str], output: impl Fn() -> Stdio) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["run", "--example", "settle_box", "--steps", "100000000"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdout(output())
        .stderr(output())
        .spawn()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs the settling example uninterrupted to step 1600 on one thread into `out`.
fn whole_run(out: &Path) {
    let mut args = SCENE.to_vec();
    args.extend(["--steps", "1600", "--threads", "1"]);
    ok(&ballast(&args, out));
}

/// Resumes the checkpoint in `out` to step 1600 on two threads.
fn resume_to_1600(out: &Path) {
    let mut args = SCENE.to_vec();
    let checkpoint = out.join("checkpoint.ckpt");
    let checkpoint = checkpoint.to_str().unwrap();
    args.extend(["--steps", "1600", "--threads", "2", "--resume", checkpoint]);
    ok(&ballast(&args, out));
}

/// What a run of `SCENE` writes.
const OUTPUTS: [&str; 3] = ["history.csv", "trajectory.csv", "checkpoint.ckpt"];

/// Asserts that the outputs in `whole` and `split` are the same bytes.
fn assert_same_outputs(whole: &Path, split: &Path) {
    for file in OUTPUTS {
        let a = std::fs::read(whole.join(file)).unwrap();
        let b = std::fs::read(split.join(file)).unwrap();
        assert!(
            a == b,
            "{file} differs between the whole run and the resumed one"
        );
    }
    let end = checkpoint::read(&whole.join("checkpoint.ckpt")).unwrap();
    assert_eq!(end.world.steps(), 1600);
}

#[test]
fn resume_equals_uninterrupted_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, split) = (dir.path().join("whole"), dir.path().join("split"));
    whole_run(&whole);
    let mut first = SCENE.to_vec();
    first.extend(["--steps", "700", "--threads", "1"]);
    ok(&ballast(&first, &split));
    resume_to_1600(&split);
    assert_same_outputs(&whole, &split);
}

/// `tests/fixtures/settle_box_700_format6` is the first half of the run above
/// (700 steps, one thread) as the program before deflated checkpoints
/// (db7142f) wrote it: a user's saved state of format 6 still resumes, and
/// ends bitwise where the uninterrupted run ends, in a format 7 checkpoint
/// several times smaller. Should the example change, the fixture is refused
/// as another scene; it is remade by the db7142f build with the `SCENE`
/// arguments, `--steps 700 --threads 1`.
#[test]
fn a_format_6_checkpoint_still_resumes_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, split) = (dir.path().join("whole"), dir.path().join("split"));
    whole_run(&whole);
    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/settle_box_700_format6");
    std::fs::create_dir(&split).unwrap();
    for file in OUTPUTS {
        std::fs::copy(fixture.join(file), split.join(file)).unwrap();
    }
    let old = std::fs::read(split.join("checkpoint.ckpt")).unwrap();
    assert_eq!(old[8], 6, "the fixture is of format 6");
    resume_to_1600(&split);
    assert_same_outputs(&whole, &split);
    let new = std::fs::read(split.join("checkpoint.ckpt")).unwrap();
    assert_eq!(new[8], 7, "a checkpoint is written in format 7");
    assert!(
        new.len() * 3 < old.len(),
        "the deflated checkpoint has {} bytes, the format 6 one of the same bodies {}",
        new.len(),
        old.len()
    );
}

#[test]
fn ctrl_c_saves_a_checkpoint_and_exits_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let child = endless_run(&out, &[], Stdio::piped);
    // wait until it is stepping (history rows appear), then interrupt
    let history = out.join("history.csv");
    let start = Instant::now();
    while std::fs::metadata(&history).map(|m| m.len()).unwrap_or(0) < 2000 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    let saved = checkpoint::read(&out.join("checkpoint.ckpt")).unwrap();
    let step = saved.world.steps();
    assert!(step > 0);
    // and it resumes from there
    let resume = out.join("checkpoint.ckpt");
    let until = (step + 100).to_string();
    let o = ballast(
        &[
            "run",
            "--example",
            "settle_box",
            "--steps",
            &until,
            "--resume",
            resume.to_str().unwrap(),
        ],
        &out,
    );
    ok(&o);
    assert_eq!(checkpoint::read(&resume).unwrap().world.steps(), step + 100);
}

#[test]
fn a_kill_at_any_moment_leaves_a_readable_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let ckpt = out.join("checkpoint.ckpt");
    let mut seen = 0;
    for delay_ms in [150u64, 230, 310, 390, 470, 550, 630, 710] {
        // a checkpoint every 10 steps: most of the time is spent writing one
        let mut child = endless_run(
            &out,
            &["--set", "output.checkpoint_every=10", "--overwrite"],
            Stdio::null,
        );
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL: no chance to clean up
        child.wait().unwrap();
        if ckpt.exists() {
            let c = checkpoint::read(&ckpt).unwrap_or_else(|e| panic!("after {delay_ms} ms: {e}"));
            assert_eq!(c.world.steps() % 10, 0);
            seen += 1;
        }
    }
    assert!(
        seen >= 4,
        "only {seen} kills happened after a first checkpoint"
    );
}

#[test]
fn damaged_checkpoints_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&ballast(
        &["run", "--example", "drop", "--steps", "50"],
        &out,
    ));
    let good = std::fs::read(out.join("checkpoint.ckpt")).unwrap();
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let mut version = good.clone();
    version[8] = 99;
    let cases: [(&str, Vec<u8>, &str); 4] = [
        ("truncated", good[..good.len() - 7].to_vec(), "truncated"),
        ("flipped", flipped, "corrupted"),
        ("version", version, "version 99"),
        ("garbage", b"hello".to_vec(), "not a ballast checkpoint"),
    ];
    let refused = |resume: &Path, extra: &[&str], out: &str| {
        let mut args = vec!["run", "--example", "drop", "--steps", "100", "--resume"];
        args.push(resume.to_str().unwrap());
        args.extend(extra);
        let o = ballast(&args, &dir.path().join(out));
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(1), "{out}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        stderr
    };
    for (name, bytes, expect) in cases {
        let path = dir.path().join(format!("{name}.ckpt"));
        std::fs::write(&path, bytes).unwrap();
        let stderr = refused(&path, &[], name);
        assert!(stderr.contains(expect), "{name}: {stderr}");
    }
    // a checkpoint of another scene
    let other = ["--set", "materials[0].density=3000"];
    let stderr = refused(&out.join("checkpoint.ckpt"), &other, "other");
    assert!(
        stderr.contains("another scene ([materials] differ)"),
        "{stderr}"
    );
}

#[test]
fn a_new_run_never_replaces_results_silently() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&ballast(
        &["run", "--example", "drop", "--steps", "200"],
        &out,
    ));
    let before = std::fs::read(out.join("history.csv")).unwrap();
    let o = ballast(&["run", "--example", "drop", "--steps", "100"], &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("already holds the results") && stderr.contains("--overwrite"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(out.join("history.csv")).unwrap(), before);
    ok(&ballast(
        &["run", "--example", "drop", "--steps", "100", "--overwrite"],
        &out,
    ));
    assert_eq!(
        checkpoint::read(&out.join("checkpoint.ckpt"))
            .unwrap()
            .world
            .steps(),
        100
    );
}

#[test]
fn a_blow_up_names_body_and_step_and_saves_the_last_good_state() {
    // a sphere so fast that one (forced, long) step takes it past the largest
    // float: the position is not finite, so step 1 must fail and step 0 be kept
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = ballast(
        &[
            "run",
            "--example",
            "drop",
            "--set",
            "simulation.dt=1000.0",
            "--set",
            "simulation.force_dt=true",
            "--set",
            "bodies[0].velocity=[0.0, 0.0, -1e306]",
            "--steps",
            "5",
        ],
        &out,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("step 1 blew up at body 0"), "{stderr}");
    assert!(stderr.contains("not finite"), "{stderr}");
    let saved = checkpoint::read(&out.join("checkpoint.ckpt")).unwrap();
    assert_eq!(saved.world.steps(), 0);
    assert!(
        stderr.contains(&format!("last good state (step {})", saved.world.steps())),
        "{stderr}"
    );
    assert!(saved.world.spheres.position.iter().all(|p| p.is_finite()));
}
