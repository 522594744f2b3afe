//! `ballast bench --clumps`: what irregular stones cost. The bed is the
//! first stage of `half_track_stones`, the fidelity study's reference: 470
//! library stones as clumps of about 36 spheres (17 030 members) poured into
//! the half-track's periodic cell and settled by the stage's own criteria.
//! It is timed as the sphere benchmark is, in member-sphere steps per second,
//! so that a stone's cost can be set against the free spheres of the dense
//! packing timed in the same call: a member that costs no more than a free
//! sphere is the target (issue 48).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use super::{read_settled, time_threads, write_settled, ThreadTiming};
use crate::dem::World;
use crate::run::checkpoint;
use crate::run::{progress::Silent, RunOptions};
use crate::scene::{LoadedScene, SceneSource};

/// The scene whose first stage is the bed.
pub const SCENE: &str = "half_track_stones";

/// Options of the clump benchmark.
#[derive(Debug, Clone)]
pub struct ClumpBenchOptions {
    /// Timed steps per repeat.
    pub timed_steps: u64,
    /// Repeats per thread count; the median is reported.
    pub repeats: usize,
    /// Thread counts to time.
    pub threads: Vec<usize>,
    /// Checkpoint of the settled bed: read when it exists (and was settled
    /// from the same scene), written after settling when it does not.
    pub settled: Option<PathBuf>,
    /// `--set` values on the scene (a smaller bed for tests).
    pub sets: Vec<String>,
}

/// What the clump benchmark measured.
#[derive(Debug, Clone)]
pub struct ClumpReport {
    /// Stones.
    pub clumps: usize,
    /// Their member spheres.
    pub members: usize,
    /// Settling wall time (`None` when read from its checkpoint).
    pub settle_time: Option<Duration>,
    /// Touching contacts per stone at the end of a timed run.
    pub contacts_per_clump: f64,
    /// Timings per thread count, in member-sphere steps per second.
    pub timings: Vec<ThreadTiming>,
}

/// What a settled bed's checkpoint records as its scene, so that a bed of
/// another scene or other `--set` values is never timed by mistake.
fn label(sets: &[String]) -> String {
    format!(
        "ballast bench --clumps: the first stage of {SCENE}{}",
        match sets.is_empty() {
            true => String::new(),
            false => format!(" with --set {}", sets.join(" --set ")),
        }
    )
}

/// The settled bed: read from `opts.settled` when it exists, else the scene's
/// first stage run here (and written there when a path is given).
fn settled_bed(
    opts: &ClumpBenchOptions,
    log: &mut impl FnMut(&str),
) -> Result<(World, Option<Duration>), String> {
    let label = label(&opts.sets);
    if let Some(path) = opts.settled.as_ref().filter(|p| p.exists()) {
        let world = read_settled(path, &label, "--settled-clumps").map_err(|e| e.to_string())?;
        log(&format!("settled bed read from {}", path.display()));
        return Ok((world, None));
    }
    let source = SceneSource::example(SCENE).map_err(|e| e.to_string())?;
    let loaded = LoadedScene::load(source, &opts.sets).map_err(|e| e.to_string())?;
    let first = loaded
        .scene
        .stages
        .first()
        .map(|s| s.name.clone())
        .ok_or_else(|| format!("{SCENE} has no stages"))?;
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a scratch folder: {e}"))?;
    let options = RunOptions {
        stage: Some(first.clone()),
        ..RunOptions::whole(dir.path().to_path_buf())
    };
    log(&format!(
        "settling the bed: stage '{first}' of {SCENE} (a minute or two)"
    ));
    let start = Instant::now();
    crate::run::run(&loaded, &options, &AtomicBool::new(false), &mut Silent)
        .map_err(|e| e.to_string())?;
    let settle_time = start.elapsed();
    let end = dir.path().join(format!("01_{first}.ckpt"));
    let mut world = checkpoint::read(&end).map_err(|e| e.to_string())?.world;
    if let Some(path) = &opts.settled {
        world = write_settled(path, label, world).map_err(|e| e.to_string())?;
        log(&format!("settled bed written to {}", path.display()));
    }
    Ok((world, Some(settle_time)))
}

/// Runs the clump benchmark, reporting progress through `log`.
pub fn run(opts: &ClumpBenchOptions, mut log: impl FnMut(&str)) -> Result<ClumpReport, String> {
    let (world, settle_time) = settled_bed(opts, &mut log)?;
    let clumps = world.clumps.len();
    if clumps == 0 {
        return Err(format!("the bed of {SCENE} holds no clumps"));
    }
    let members = (0..clumps).map(|c| world.clumps.members(c).len()).sum();
    let mut contacts = 0;
    let timings = time_threads(
        &world,
        (&opts.threads, opts.repeats, opts.timed_steps),
        &mut log,
        |w| contacts = w.contact_count(),
    )
    .map_err(|e| e.to_string())?;
    Ok(ClumpReport {
        clumps,
        members,
        settle_time,
        contacts_per_clump: contacts as f64 / clumps as f64,
        timings,
    })
}

impl std::fmt::Display for ClumpReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let settled = match self.settle_time {
            Some(t) => format!("settled in {:.1} s", t.as_secs_f64()),
            None => "settled state read from its checkpoint".into(),
        };
        writeln!(
            f,
            "clump bed ({SCENE}, first stage): {} stones of {} member spheres ({:.1} a stone), {settled}; {:.2} contacts a stone",
            self.clumps,
            self.members,
            self.members as f64 / self.clumps as f64,
            self.contacts_per_clump
        )?;
        super::write_timings(f, &self.timings, "member-sphere-steps/s")
    }
}
