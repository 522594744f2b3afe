//! Keeping a rayon pool's threads awake through a run.
//!
//! A step forks a handful of short parallel stages. Between two of them a
//! rayon worker that found nothing to do for some tens of microseconds goes to
//! sleep, and waking it again costs more than a short stage takes on a
//! virtual machine's cores: on two threads the dense benchmark then ran
//! barely faster than on one, or slower. MPI codes such as LIGGGHTS busy-poll instead;
//! [`with_pool_awake`] does the same for one caller that has the pool to
//! itself. It changes who runs each piece of work, never what is computed,
//! so results stay bitwise those of any thread count.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Runs `work` on the current rayon pool with every other thread of the pool
/// polling for work instead of sleeping until `work` returns.
///
/// Meant for a caller that has the pool to itself (a headless run, the
/// benchmark); the polling threads keep their cores busy for the whole of
/// `work`, yielding them to any other thread that is ready to run. Callers
/// are served one at a time: two at once on one pool could each leave a
/// thread polling for the other, and deadlock.
///
/// Called from outside any pool it polls on every thread of the global pool,
/// one of which then runs the parallel work `work` injects (a [`World::run`]
/// moves its loop onto a worker).
///
/// [`World::run`]: crate::dem::World::run
pub fn with_pool_awake<R>(work: impl FnOnce() -> R) -> R {
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let caller = rayon::current_thread_index();
    let done = Arc::new(AtomicBool::new(false));
    let polling = done.clone();
    rayon::spawn_broadcast(move |ctx| {
        if Some(ctx.index()) == caller {
            return;
        }
        while !polling.load(Ordering::Acquire) {
            if rayon::yield_now() != Some(rayon::Yield::Executed) {
                // a yield, not a spin: the caller's own serial work (output,
                // frames) gets the core whenever it needs it
                std::thread::yield_now();
            }
        }
    });
    // stops the pollers however `work` ends, a panic included
    let _stop = StopOnDrop(done);
    work()
}

/// Sets its flag when dropped.
struct StopOnDrop(Arc<AtomicBool>);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn work_gives_the_same_result_and_leaves_the_pool_usable() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let sum = |n: u64| (0..n).into_par_iter().map(|x| x * x).sum::<u64>();
        let awake = pool.install(|| with_pool_awake(|| sum(100_000)));
        assert_eq!(awake, sum(100_000));
        // the pool is free again: a plain job on it completes
        assert_eq!(pool.install(|| sum(1000)), sum(1000));
        // and from outside any pool, on the global one
        assert_eq!(with_pool_awake(|| sum(100_000)), sum(100_000));
    }
}
