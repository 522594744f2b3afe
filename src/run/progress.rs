//! How a run shows progress: a live bar on a terminal, plain periodic lines
//! in a log, nothing in tests.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use crate::dem::World;
use crate::run::estimate::Estimate;
use crate::run::history::Marks;

/// Told about the world after every chunk of steps.
pub trait Progress {
    /// The world has advanced in the part of the run named `label` (a stage,
    /// or empty), which ends at `end_step` when that is known; `marks` say
    /// which walls are the sleeper and tines and what phase the cycle is in.
    fn update(&mut self, world: &World, marks: &Marks, end_step: Option<u64>, label: &str);
    /// The most steps the run may take before its next update. A viewer
    /// that pauses the run blocks here (the run's stop flag still ends it
    /// once this returns); the default lets the run go at its own pace.
    fn allowance(&mut self) -> u64 {
        u64::MAX
    }
    /// The stage's criteria were just read and these are not met yet (empty
    /// once they hold or the stage ends). A stage can run for hours before
    /// its criteria hold, so a log should show how far they are; the default
    /// shows nothing.
    fn criteria(&mut self, _unmet: &[String]) {}
    /// Whether the run should say what it will cost before it starts (the
    /// probe that times the machine runs once per build; the default asks
    /// for nothing).
    fn wants_estimate(&self) -> bool {
        false
    }
    /// What the run will cost, before its first step.
    fn estimate(&mut self, _estimate: &Estimate) {}
    /// The run is over.
    fn finish(&mut self);
}

/// Shows nothing.
#[derive(Debug, Default)]
pub struct Silent;

impl Progress for Silent {
    fn update(&mut self, _: &World, _: &Marks, _: Option<u64>, _: &str) {}
    fn finish(&mut self) {}
}

/// A progress bar with simulated time, steps/s and ETA (for terminals).
#[derive(Debug)]
pub struct Bar {
    bar: Option<ProgressBar>,
    started: Instant,
    first_step: u64,
    unmet: String,
}

impl Bar {
    /// A bar drawn on stderr once the first update arrives.
    pub fn new() -> Self {
        Bar {
            bar: None,
            started: Instant::now(),
            first_step: 0,
            unmet: String::new(),
        }
    }
}

impl Default for Bar {
    fn default() -> Self {
        Self::new()
    }
}

impl Progress for Bar {
    fn update(&mut self, world: &World, _: &Marks, end_step: Option<u64>, label: &str) {
        if self.bar.is_none() {
            let b = ProgressBar::new(end_step.unwrap_or(world.steps()));
            b.set_style(
                ProgressStyle::with_template("{bar:30} {pos}/{len} steps  {msg}  ETA {eta}")
                    .expect("a valid template"),
            );
            b.set_position(world.steps());
            b.reset_eta();
            self.started = Instant::now();
            self.first_step = world.steps();
            self.bar = Some(b);
        }
        let rate = (world.steps() - self.first_step) as f64 / self.started.elapsed().as_secs_f64();
        let bar = self.bar.as_ref().expect("set above");
        bar.set_length(end_step.unwrap_or(world.steps()).max(world.steps()));
        bar.set_position(world.steps());
        bar.set_message(format!(
            "{label} t = {:.6} s  {rate:.0} steps/s{}",
            world.time(),
            self.unmet
        ));
    }

    fn criteria(&mut self, unmet: &[String]) {
        self.unmet = not_yet(unmet);
    }

    fn wants_estimate(&self) -> bool {
        true
    }

    fn estimate(&mut self, estimate: &Estimate) {
        eprintln!("{estimate}");
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

/// One plain line every `every` of wall time (for logs and pipes). Its rate
/// and ETA are those since the line before: a run of hours changes pace (a
/// bed that settles, a build beside it), and the average since the start
/// would hide that for as long again.
#[derive(Debug)]
pub struct Lines {
    every: Duration,
    /// Wall time and step of the last line (or of the first update).
    last: Option<(Instant, u64)>,
    unmet: String,
}

impl Lines {
    /// A line at most every `every`.
    pub fn new(every: Duration) -> Self {
        Lines {
            every,
            last: None,
            unmet: String::new(),
        }
    }
}

impl Progress for Lines {
    fn update(&mut self, world: &World, _: &Marks, end_step: Option<u64>, label: &str) {
        let (then, then_step) = *self.last.get_or_insert((Instant::now(), world.steps()));
        let since = then.elapsed();
        if since < self.every {
            return;
        }
        self.last = Some((Instant::now(), world.steps()));
        let rate = world.steps().saturating_sub(then_step) as f64 / since.as_secs_f64();
        let end = end_step.map_or(String::new(), |end| to_end(end, world.steps(), rate));
        eprintln!(
            "{label} step {}{end}  t = {:.6} s  {rate:.0} steps/s{}",
            world.steps(),
            world.time(),
            self.unmet
        );
    }

    fn criteria(&mut self, unmet: &[String]) {
        self.unmet = not_yet(unmet);
    }

    fn wants_estimate(&self) -> bool {
        true
    }

    fn estimate(&mut self, estimate: &Estimate) {
        eprintln!("{estimate}");
        // a run starts (the next of a sweep or study, on the same lines):
        // its pace is its own, from its first step on
        self.last = None;
    }

    fn finish(&mut self) {}
}

/// The end step and the time to it at `rate` steps/s, as a progress line
/// gives them.
fn to_end(end: u64, step: u64, rate: f64) -> String {
    if rate == 0.0 {
        // no step since the line before (a paused process): no pace to tell the end by
        return format!("/{end}  ETA unknown");
    }
    let eta = end.saturating_sub(step) as f64 / rate;
    format!("/{end}  ETA {eta:.0} s")
}

/// The tail of a progress line naming the criteria not met yet (empty when
/// there are none).
fn not_yet(unmet: &[String]) -> String {
    if unmet.is_empty() {
        String::new()
    } else {
        format!("  not yet: {}", unmet.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paused_run_has_no_eta_rather_than_an_endless_one() {
        assert_eq!(to_end(1000, 400, 200.0), "/1000  ETA 3 s");
        assert_eq!(to_end(1000, 400, 0.0), "/1000  ETA unknown");
    }

    #[test]
    fn a_progress_line_names_the_unmet_criteria_and_drops_them_once_met() {
        let unmet = ["unbalanced_force 2.3000e-2 above 1.0000e-2".to_string()];
        assert_eq!(
            not_yet(&unmet),
            "  not yet: unbalanced_force 2.3000e-2 above 1.0000e-2"
        );
        assert_eq!(not_yet(&[]), "");
    }
}
