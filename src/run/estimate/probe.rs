//! How fast this machine and this build step: a fixed world (a periodic
//! lattice of touching spheres, so that every part of a step has work) is
//! timed on one thread and on the run's threads for a fraction of a second
//! each. The ratio to the same probe on the machine the cost model was
//! fitted on rescales the model; the ratio of the two timings is the
//! speed-up the run's threads give here, busy cores included. The result is
//! kept per machine and build in the user's cache folder, so only the first
//! estimate of a build pays for the probe.

use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::dem::{
    Domain, Interaction, Material, SphereSpec, TimeStep, World, WorldBuilder, WorldConfig,
};

/// Spheres along each edge of the probe's lattice: a world large enough
/// that the threads share its work.
const EDGE: usize = 14;
/// Spheres of the engine's smallest parallel chunk: a world of no more
/// gives its threads nothing to share.
const CHUNK_SPHERES: f64 = 512.0;
/// Sphere radius, m.
const RADIUS: f64 = 0.01;
/// Lattice spacing over the diameter: every sphere touches its six neighbours.
const SQUEEZE: f64 = 0.998;
/// Wall-clock seconds each timing runs for, at least.
const TIMING: f64 = 0.25;
/// Timings per thread count; the fastest counts (a machine is never faster
/// than it can be, only slower when something else runs).
const REPEATS: usize = 3;

/// The probe's timings on this machine and build.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// Seconds per step of the large probe world on one thread.
    pub one_thread: f64,
    /// Threads of the run.
    pub threads: usize,
    /// Seconds per step of the large probe world on them.
    pub all_threads: f64,
    /// Seconds per step of a world of one sphere on one thread: what a step
    /// costs whatever it holds. It is timed apart because it drifts apart:
    /// a shared machine slows the large world's memory traffic by tens of
    /// percent within minutes and leaves this nearly as it was.
    pub overhead: f64,
}

impl Machine {
    /// How much faster the run's threads step the large probe world than
    /// one thread.
    pub fn speedup(&self) -> f64 {
        self.one_thread / self.all_threads
    }

    /// Seconds a step of a world of `spheres` spheres that takes `one`
    /// seconds on one thread takes on the run's threads: none faster up to
    /// one parallel chunk of spheres, then faster in proportion to the
    /// spheres up to the probe world's speed-up, reached at its size. (Small
    /// worlds on several threads time as anything from a little faster to
    /// half again slower from one run to the next, with where the threads
    /// happen to sleep; one thread's time is the fair middle.)
    pub fn on_threads(&self, one: f64, spheres: f64) -> f64 {
        let big = (EDGE * EDGE * EDGE) as f64;
        let along = ((spheres - CHUNK_SPHERES) / (big - CHUNK_SPHERES)).clamp(0.0, 1.0);
        one / (1.0 + along * (self.speedup().max(1.0) - 1.0))
    }

    /// The geometric mean of two probes of the same machine.
    pub fn mean(&self, other: &Machine) -> Machine {
        let mean = |a: f64, b: f64| (a * b).sqrt();
        Machine {
            one_thread: mean(self.one_thread, other.one_thread),
            threads: self.threads,
            all_threads: mean(self.all_threads, other.all_threads),
            overhead: mean(self.overhead, other.overhead),
        }
    }

    /// The probe timed now on one thread and on the global pool's threads.
    pub fn probe() -> Machine {
        let threads = rayon::current_num_threads();
        let one = |edge: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .map(|pool| pool.install(|| time_probe(edge)))
                .unwrap_or_else(|_| time_probe(edge))
        };
        let one_thread = one(EDGE);
        // the fastest of the repeats is taken, so the pool's threads waking
        // up in the first one do not count
        let all_threads = if threads == 1 {
            one_thread
        } else {
            time_probe(EDGE)
        };
        Machine {
            one_thread,
            threads,
            all_threads,
            overhead: one(1),
        }
    }

    /// The probe of this machine and build on the global pool's threads:
    /// read from the cache when it holds it, else timed and kept there.
    pub fn cached() -> Machine {
        let key = identity();
        let threads = rayon::current_num_threads();
        let path = cache_file();
        let mut cache: Cache = path
            .as_ref()
            .and_then(|p| std::fs::read_to_string(p).ok())
            .and_then(|text| toml::from_str(&text).ok())
            .unwrap_or_default();
        if let Some(e) = cache
            .entries
            .iter()
            .find(|e| e.key == key && e.machine.threads == threads)
        {
            return e.machine;
        }
        let machine = Machine::probe();
        cache.entries.retain(|e| e.key == key);
        cache.entries.push(Entry { key, machine });
        // a cache that cannot be written costs the next estimate a probe, nothing more
        if let (Some(path), Ok(text)) = (path, toml::to_string(&cache)) {
            let _ = path
                .parent()
                .map(std::fs::create_dir_all)
                .transpose()
                .and_then(|_| std::fs::write(&path, text));
        }
        machine
    }
}

/// The cache file: probes of one build of one machine.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Cache {
    entries: Vec<Entry>,
}

#[derive(Debug, Serialize, Deserialize)]
struct Entry {
    /// The machine and build it was timed on.
    key: String,
    machine: Machine,
}

/// `$XDG_CACHE_HOME/ballast/probe.toml`, or under `~/.cache`.
fn cache_file() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("ballast").join("probe.toml"))
}

/// The processor, its core count and the running program (path, size and
/// modification time: another build is another program).
fn identity() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let program = std::env::current_exe().ok().and_then(|exe| {
        let meta = std::fs::metadata(&exe).ok()?;
        let modified = meta
            .modified()
            .ok()?
            .duration_since(std::time::UNIX_EPOCH)
            .ok()?;
        Some(format!(
            "{} {} {}",
            exe.display(),
            meta.len(),
            modified.as_nanos()
        ))
    });
    format!("{cpu}; {cores} cores; {}", program.unwrap_or_default())
}

/// The probe world: a fully periodic simple-cubic lattice of slightly
/// squeezed basalt spheres under no gravity, at rest by symmetry (one
/// sphere alone in a closed box for `edge` 1).
pub fn probe_world(edge: usize) -> World {
    let spacing = 2.0 * RADIUS * SQUEEZE;
    let side = edge as f64 * spacing;
    let domain = Domain::new(DVec3::ZERO, DVec3::splat(side.max(4.0 * RADIUS)));
    let mut b = WorldBuilder::new(WorldConfig {
        gravity: DVec3::ZERO,
        domain: domain.with_periodic([edge > 1; 3]),
        time_step: TimeStep::Auto,
        ..WorldConfig::default()
    });
    let basalt = b.material(Material::basalt());
    b.interaction(basalt, basalt, Interaction::hertz(0.6, 0.5));
    for i in 0..edge * edge * edge {
        let (x, y, z) = (i % edge, (i / edge) % edge, i / (edge * edge));
        let p = match edge {
            1 => 0.5 * (domain.min + domain.max),
            _ => (DVec3::new(x as f64, y as f64, z as f64) + 0.5) * spacing,
        };
        b.sphere(SphereSpec::at_rest(RADIUS, basalt, p));
    }
    b.build().expect("the probe world is valid")
}

/// Fastest seconds per step of the probe world of `edge` spheres a side
/// over [`REPEATS`] timings, on the current pool.
fn time_probe(edge: usize) -> f64 {
    let mut world = probe_world(edge);
    // the first steps build the neighbour lists and touch the memory
    let _ = world.run(20);
    (0..REPEATS)
        .map(|_| {
            let (start, mut steps) = (Instant::now(), 0u64);
            while start.elapsed().as_secs_f64() < TIMING {
                if world.run(20).is_err() {
                    break;
                }
                steps += 20;
            }
            start.elapsed().as_secs_f64() / steps.max(1) as f64
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_up_grows_from_one_chunk_of_spheres_to_the_probe_world() {
        let m = Machine {
            one_thread: 4e-4,
            threads: 2,
            all_threads: 2e-4,
            overhead: 1e-6,
        };
        let big = (EDGE * EDGE * EDGE) as f64;
        // one chunk or less: as on one thread; the probe world's size or more: its speed-up
        assert_eq!(m.on_threads(1e-6, 1.0), 1e-6);
        assert_eq!(m.on_threads(1e-6, CHUNK_SPHERES), 1e-6);
        assert_eq!(m.on_threads(1e-3, 1e6), 5e-4);
        // half way: half way between 1 and 2
        let half = m.on_threads(1e-4, 0.5 * (big + CHUNK_SPHERES));
        assert!((half - 1e-4 / 1.5).abs() < 1e-15, "{half}");
    }
}
