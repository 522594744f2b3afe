//! Per-stage wall-clock timers, readable after every step.

use std::time::{Duration, Instant};

/// The stages of one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Neighbour-list rebuilds and the walls' Verlet check (the bodies'
    /// displacement check runs in the drift pass, under [`Stage::Integrate`]).
    Neighbour,
    /// Sphere–sphere contacts and the per-body gather.
    Contacts,
    /// Sphere–wall contacts and wall motion.
    Walls,
    /// Time integration and the finite-state check.
    Integrate,
}

/// Times of the last step and totals since the world was built (or restored).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageTimers {
    /// Last step, per stage: neighbour, contacts, walls, integrate.
    pub last: [Duration; 4],
    /// Totals, same order.
    pub total: [Duration; 4],
    /// Number of neighbour list rebuilds.
    pub rebuilds: u64,
    /// Steps timed.
    pub steps: u64,
}

impl StageTimers {
    /// Names of the stages, in the order of the arrays.
    pub const NAMES: [&'static str; 4] = ["neighbour", "contacts", "walls", "integrate"];

    /// Runs `f`, adding its time to `stage`.
    #[inline]
    pub fn time<T>(&mut self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.add(stage, start.elapsed());
        out
    }

    /// Adds a measured duration to `stage`.
    pub fn add(&mut self, stage: Stage, d: Duration) {
        self.last[stage as usize] += d;
        self.total[stage as usize] += d;
    }

    pub(crate) fn begin_step(&mut self) {
        self.last = [Duration::ZERO; 4];
        self.steps += 1;
    }
}
