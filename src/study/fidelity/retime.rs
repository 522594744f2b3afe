//! `ballast study fidelity --retime`: every finished run's stages timed
//! again in one call, a sample of steps each, from the states the run
//! saved. A study of hours shares its machine with whatever else runs, so
//! its own wall times are upper bounds that mean little against each other;
//! samples taken one after another in one quiet call give speed-ups measured
//! against a reference timed in the same call, and the cost model's
//! per-step prediction beside each.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use super::results::{RunResult, StageCost};
use super::scenes::StudyRun;
use crate::dem::World;
use crate::io::csv::number;
use crate::run::estimate::Machine;
use crate::run::history::Marks;
use crate::run::{self, End, Outcome, Progress, RunOptions};
use crate::scene::{LoadedScene, SceneSource};

/// Steps timed per stage (all of a shorter stage): a few seconds of the
/// reference's stages.
pub const SAMPLE_STEPS: u64 = 2000;

/// Samples per stage, of which the median pace is kept: two samples of the
/// same steps on this 2-core machine differ by up to a third.
pub const REPEATS: usize = 3;

/// What a run's re-timing holds.
pub const RETIME: &str = "retime.csv";

/// Folder inside a run's own where a sample runs (removed after it).
const SAMPLE_DIR: &str = ".retime";

/// One stage timed again.
#[derive(Debug, Clone, PartialEq)]
pub struct StageSample {
    /// Its name.
    pub name: String,
    /// Steps the stage took in the study.
    pub stage_steps: u64,
    /// Steps timed.
    pub sampled_steps: u64,
    /// Wall-clock seconds per step: the median over [`REPEATS`] samples,
    /// each timed from its first report of progress to its last (the
    /// stage's setup and its first chunk of steps left out).
    pub seconds_per_step: f64,
    /// Touching contacts halfway through the first sample.
    pub contacts: usize,
    /// Pairs the contact stage looked at each step then (its near list).
    pub pairs: usize,
    /// The cost model's seconds per step for the state the stage starts
    /// from, on this machine and its threads.
    pub estimated_per_step: f64,
}

impl StageSample {
    /// The stage's steps at the sampled pace, s (its setup, a fill's
    /// templates packed or walls brought in, a second or two, left out).
    pub fn seconds(&self) -> f64 {
        self.stage_steps as f64 * self.seconds_per_step
    }
}

/// A run's stages timed again, all in one call of `--retime`.
#[derive(Debug, Clone, PartialEq)]
pub struct Retimed {
    /// When that call began (Unix seconds): samples of different calls are
    /// not compared.
    pub at: u64,
    /// Worker threads the samples ran on.
    pub threads: usize,
    /// Every stage.
    pub stages: Vec<StageSample>,
}

impl Retimed {
    /// The run's wall time at the sampled pace, s.
    pub fn seconds(&self) -> f64 {
        self.stages.iter().map(StageSample::seconds).sum()
    }

    /// The ratio of the cost model's time for the steps of every stage to
    /// the sampled one.
    pub fn model_ratio(&self) -> f64 {
        let estimated: f64 = self
            .stages
            .iter()
            .map(|s| s.stage_steps as f64 * s.estimated_per_step)
            .sum();

        estimated / self.seconds()
    }

    /// Reads the re-timing in `dir`, when there is one.
    pub fn read(dir: &Path) -> Result<Option<Retimed>, String> {
        let path = dir.join(RETIME);
        let Ok(text) = std::fs::read_to_string(&path) else {
            return Ok(None);
        };
        let bad = |line: usize, why: &str| format!("{}:{line}: {why}", path.display());
        let mut retimed = Retimed {
            at: 0,
            threads: 0,
            stages: Vec::new(),
        };
        for (k, line) in text.lines().enumerate().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let [at, threads, name, stage_steps, sampled, per_step, contacts, pairs, estimated] =
                f[..]
            else {
                return Err(bad(k + 1, "expected 9 fields"));
            };
            let int = |s: &str| s.parse::<u64>().map_err(|e| bad(k + 1, &e.to_string()));
            let real = |s: &str| s.parse::<f64>().map_err(|e| bad(k + 1, &e.to_string()));
            retimed.at = int(at)?;
            retimed.threads = int(threads)? as usize;
            retimed.stages.push(StageSample {
                name: name.to_string(),
                stage_steps: int(stage_steps)?,
                sampled_steps: int(sampled)?,
                seconds_per_step: real(per_step)?,
                contacts: int(contacts)? as usize,
                pairs: int(pairs)? as usize,
                estimated_per_step: real(estimated)?,
            });
        }
        Ok(Some(retimed))
    }

    fn write(&self, dir: &Path) -> Result<(), String> {
        let mut text = String::from(
            "retimed_at,threads,stage,stage_steps,sampled_steps,seconds_per_step,contacts,pairs,estimated_seconds_per_step\n",
        );
        for s in &self.stages {
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{}\n",
                self.at,
                self.threads,
                s.name,
                s.stage_steps,
                s.sampled_steps,
                number(s.seconds_per_step),
                s.contacts,
                s.pairs,
                number(s.estimated_per_step)
            ));
        }
        let path = dir.join(RETIME);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Times again every finished run of `results`, one after another, and
/// writes each one's [`RETIME`]; returns how many it timed. Runs that
/// failed or have not finished are left as they are. Ctrl-C stops it
/// between samples: the runs timed before keep a call of their own, which
/// the report does not mix with earlier ones.
pub fn retime(results: &[RunResult], stop: &AtomicBool, machine: Machine) -> Result<usize, String> {
    let at = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut timed = 0;
    for r in results {
        let Some(finished) = r.finished() else {
            continue;
        };
        let scene = r.run.dir.join("scene.toml");
        let source = SceneSource::from_file(&scene).map_err(|e| e.to_string())?;
        let loaded = LoadedScene::load(source, &[]).map_err(|e| e.to_string())?;
        let mut stages = Vec::new();
        for (k, stage) in finished.stages.iter().enumerate() {
            let before = k.checked_sub(1).map(|j| &finished.stages[j]);
            match sample(&loaded, &r.run, (before, k, stage), stop, machine)? {
                Some(s) => stages.push(s),
                None => return Ok(timed),
            }
        }
        Retimed {
            at,
            threads: rayon::current_num_threads(),
            stages,
        }
        .write(&r.run.dir)?;
        timed += 1;
    }
    Ok(timed)
}

/// Times the first [`SAMPLE_STEPS`] steps of stage `k` of `run` from the
/// state the stage before it saved (the scene's start for the first), and
/// asks the cost model for the same state; None when Ctrl-C stopped it.
fn sample(
    loaded: &LoadedScene,
    run: &StudyRun,
    (before, k, stage): (Option<&StageCost>, usize, &StageCost),
    stop: &AtomicBool,
    machine: Machine,
) -> Result<Option<StageSample>, String> {
    let fail = |e: String| format!("{}: timing stage {}: {e}", run.name, stage.name);
    let from: Option<PathBuf> = before.map(|b| run.dir.join(format!("{k:02}_{}.ckpt", b.name)));
    let sampled_steps = SAMPLE_STEPS.min(stage.steps).max(1);
    let out = run.dir.join(SAMPLE_DIR);
    let options = RunOptions {
        out: out.clone(),
        end: End::Steps(stage.start_step + sampled_steps),
        resume: None,
        from,
        stage: Some(stage.name.clone()),
        overwrite: true,
    };
    let estimate = run::estimate_run(loaded, &options, machine).map_err(|e| fail(e.to_string()))?;
    let first = estimate
        .stages
        .first()
        .ok_or_else(|| fail("the cost model estimated no stage".into()))?;
    let estimated_per_step = first.seconds.likely / first.steps.likely.max(1.0);
    let mut paces = Vec::new();
    let mut seen = None;
    for _ in 0..REPEATS {
        let mut clock = Clock {
            starts_after: stage.start_step,
            counts_at: stage.start_step + sampled_steps / 2,
            ..Clock::default()
        };
        let summary = run::run(loaded, &options, stop, &mut clock).map_err(|e| fail(e.to_string()));
        std::fs::remove_dir_all(&out).map_err(|e| fail(format!("{}: {e}", out.display())))?;
        let summary = summary?;
        if summary.outcome == Outcome::Interrupted {
            return Ok(None);
        }
        let whole = summary.wall.as_secs_f64() / summary.steps_run.max(1) as f64;
        paces.push(clock.pace().unwrap_or(whole));
        seen = seen.or(clock.counts.map(|c| (summary.steps_run, c)));
    }
    paces.sort_by(f64::total_cmp);
    let (steps_run, (contacts, pairs)) = seen.unwrap_or((sampled_steps, (0, 0)));
    Ok(Some(StageSample {
        name: stage.name.clone(),
        stage_steps: stage.steps,
        sampled_steps: steps_run,
        seconds_per_step: paces[paces.len() / 2],
        contacts,
        pairs,
        estimated_per_step,
    }))
}

/// Times a sample from its first report of progress after a step of the
/// stage (its setup, a fill's templates packed or tines built, and its
/// first chunk of steps left out: the report before the first step comes
/// before the setup) to its last, and counts the contacts and the pairs
/// looked at halfway through it.
#[derive(Debug, Default)]
struct Clock {
    first: Option<(Instant, u64)>,
    last: Option<(Instant, u64)>,
    starts_after: u64,
    counts_at: u64,
    counts: Option<(usize, usize)>,
}

impl Clock {
    /// Marks a report at `now` of a world at step `steps`.
    fn mark(&mut self, now: Instant, steps: u64) {
        if steps > self.starts_after {
            self.first.get_or_insert((now, steps));
            self.last = Some((now, steps));
        }
    }

    /// Seconds per step between the first report and the last, when they
    /// are apart.
    fn pace(&self) -> Option<f64> {
        let ((t0, s0), (t1, s1)) = (self.first?, self.last?);
        (s1 > s0).then(|| (t1 - t0).as_secs_f64() / (s1 - s0) as f64)
    }
}

impl Progress for Clock {
    fn update(&mut self, world: &World, _: &Marks, _: Option<u64>, _: &str) {
        self.mark(Instant::now(), world.steps());
        if self.counts.is_none() && world.steps() >= self.counts_at {
            self.counts = Some((world.contact_count(), world.neighbour_pairs()));
        }
    }

    fn finish(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_pace_leaves_out_the_setup_before_the_first_step() {
        let start = Instant::now();
        let at = |ms: u64| start + Duration::from_millis(ms);
        let mut clock = Clock {
            starts_after: 1000,
            ..Clock::default()
        };
        // the report before the first step, then 5 s of setup
        clock.mark(at(0), 1000);
        clock.mark(at(5000), 1100);
        clock.mark(at(5100), 1200);
        clock.mark(at(5300), 1400);
        // 300 ms for the 300 steps after the first report past the start
        let pace = clock.pace().unwrap();
        assert!((pace - 1e-3).abs() < 1e-12, "{pace} s a step");
        assert_eq!(Clock::default().pace(), None);
    }
}
