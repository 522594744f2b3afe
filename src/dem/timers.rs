//! Wall-clock timers of the parts of a step, readable after every step.

use std::time::{Duration, Instant};

/// The parts of one step that are timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepPart {
    /// Neighbour-list rebuilds and the walls' Verlet check (the bodies'
    /// displacement check runs in the drift passes, under
    /// [`StepPart::Integrate`] and [`StepPart::Clumps`]).
    Neighbour,
    /// Sphere–sphere contacts and the per-body gather.
    Contacts,
    /// Sphere–wall contacts and wall motion.
    Walls,
    /// Time integration of the free spheres and their finite-state check.
    Integrate,
    /// The clumps: their kicks and rotations, their members placed, moved
    /// and spun with them (and checked as the free spheres are), and the
    /// sums of member forces onto each clump.
    Clumps,
}

/// How many parts [`StepPart`] has.
pub const PARTS: usize = 5;

/// Times of the last step and totals since the world was built (or restored).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepTimers {
    /// Last step, per part, in the order of [`StepTimers::NAMES`].
    pub last: [Duration; PARTS],
    /// Totals, same order.
    pub total: [Duration; PARTS],
    /// Number of neighbour list rebuilds.
    pub rebuilds: u64,
    /// Steps timed.
    pub steps: u64,
}

impl StepTimers {
    /// Names of the parts, in the order of the arrays.
    pub const NAMES: [&'static str; PARTS] =
        ["neighbour", "contacts", "walls", "integrate", "clumps"];

    /// Runs `f`, adding its time to `part`.
    #[inline]
    pub fn time<T>(&mut self, part: StepPart, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.add(part, start.elapsed());
        out
    }

    /// Adds a measured duration to `part`.
    pub fn add(&mut self, part: StepPart, d: Duration) {
        self.last[part as usize] += d;
        self.total[part as usize] += d;
    }

    pub(crate) fn begin_step(&mut self) {
        self.last = [Duration::ZERO; PARTS];
        self.steps += 1;
    }
}
