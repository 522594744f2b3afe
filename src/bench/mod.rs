//! `ballast bench`: the dense-packing benchmark of the engine issue.
//!
//! 10 000 monodisperse 40 mm basalt spheres (2750 kg/m³, E 50 GPa, ν 0.2, μ 0.6
//! with the floor too, e 0.5), Hertz–Mindlin with tangential history, periodic
//! in x and y with a 0.88 m × 0.88 m cell, a floor at z = 0, gravity, Δt 5 µs,
//! skin 5 mm, started from a 20 × 20 × 25 simple cubic lattice of spacing 44 mm
//! with ±2 mm seeded jitter, settled, then timed. The same initial state can be
//! written as a LAMMPS/LIGGGHTS data file so both codes start identically.

pub mod clumps;
pub mod cost;

use std::io::Write;
use std::time::{Duration, Instant};

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dem::awake::with_pool_awake;
use crate::dem::timers::{StepTimers, PARTS};
use crate::dem::{
    Domain, Interaction, Material, SphereSpec, TimeStep, Wall, WallShape, World, WorldBuilder,
    WorldConfig,
};

/// Benchmark settings (defaults: the figures).
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Settling steps before timing (200 000 = 1 s).
    pub settle_steps: u64,
    /// Timed steps per repeat (10 000).
    pub timed_steps: u64,
    /// Repeats per thread count; the median is reported.
    pub repeats: usize,
    /// Thread counts to time.
    pub threads: Vec<usize>,
    /// Lattice jitter seed.
    pub seed: u64,
    /// Copies of the periodic cell along x and along y (1: the issue's
    /// 10 000 spheres). A larger bed of the same depth settles the same way,
    /// so the memory it adds per sphere is the per-particle cost without the
    /// program's fixed part (code, thread stacks).
    pub tiles: usize,
    /// Checkpoint of the settled packing: read when it exists (and was settled
    /// the same way), written after settling when it does not, so repeated
    /// timings skip the settle.
    pub settled: Option<std::path::PathBuf>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            settle_steps: 200_000,
            timed_steps: 10_000,
            repeats: 3,
            threads: vec![1, 2],
            seed: 1,
            tiles: 1,
            settled: None,
        }
    }
}

/// Sphere radius, m.
pub const RADIUS: f64 = 0.02;
/// Lattice spacing, m.
pub const SPACING: f64 = 0.044;
/// Lattice size (x, y, z).
pub const LATTICE: [usize; 3] = [20, 20, 25];
/// Periodic cell edge, m.
pub const CELL: f64 = 0.88;
/// Time step, s.
pub const DT: f64 = 5e-6;

/// Initial sphere centres: the jittered lattice of the given size.
pub fn initial_positions(seed: u64, lattice: [usize; 3]) -> Vec<DVec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(lattice.iter().product());
    for k in 0..lattice[2] {
        for j in 0..lattice[1] {
            for i in 0..lattice[0] {
                let jitter = DVec3::new(
                    rng.random_range(-0.002..=0.002),
                    rng.random_range(-0.002..=0.002),
                    rng.random_range(-0.002..=0.002),
                );
                let base = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * SPACING;
                // keep the lowest layer off the floor
                let mut p = base + jitter;
                p.z = p.z.max(RADIUS);
                out.push(p);
            }
        }
    }
    out
}

/// The benchmark world at its initial state.
pub fn dense_packing(seed: u64) -> World {
    tiled_packing(seed, 1)
}

/// The benchmark's bed on `tiles` × `tiles` periodic cells, at its initial state.
pub fn tiled_packing(seed: u64, tiles: usize) -> World {
    let [nx, ny, nz] = LATTICE;
    packing(seed, [nx * tiles, ny * tiles, nz], 0.0)
}

/// A packing like the benchmark's on a lattice of another size (periodic cell
/// `lattice[0] × lattice[1]` spacings), with rolling friction `mu_r` available
/// to the rolling-resistance effect.
pub fn packing(seed: u64, lattice: [usize; 3], mu_r: f64) -> World {
    let (cx, cy) = (lattice[0] as f64 * SPACING, lattice[1] as f64 * SPACING);
    let height = (lattice[2] as f64 + 2.0) * SPACING;
    let mut b = WorldBuilder::new(WorldConfig {
        domain: Domain::new(DVec3::ZERO, DVec3::new(cx, cy, height))
            .with_periodic([true, true, false]),
        skin: 0.005,
        time_step: TimeStep::Fixed(DT),
        ..WorldConfig::default()
    });
    let basalt = b.material(Material::basalt());
    let mut law = Interaction::hertz(0.6, 0.5);
    law.rolling_friction = mu_r;
    b.interaction(basalt, basalt, law);
    for p in initial_positions(seed, lattice) {
        b.sphere(SphereSpec::at_rest(RADIUS, basalt, p));
    }
    b.wall(Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        basalt,
    ));
    b.build().expect("the benchmark scene is valid")
}

/// Writes the initial state as a LAMMPS/LIGGGHTS `atom_style granular` data file.
pub fn write_lammps_data(path: &std::path::Path, seed: u64) -> std::io::Result<()> {
    let positions = initial_positions(seed, LATTICE);
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "ballast dense-packing benchmark, seed {seed}\n")?;
    writeln!(f, "{} atoms\n1 atom types\n", positions.len())?;
    writeln!(f, "0 {CELL} xlo xhi\n0 {CELL} ylo yhi\n0 1.2 zlo zhi\n")?;
    writeln!(f, "Atoms\n")?;
    for (i, p) in positions.iter().enumerate() {
        // id type diameter density x y z
        writeln!(
            f,
            "{} 1 {} 2750 {:.17e} {:.17e} {:.17e}",
            i + 1,
            2.0 * RADIUS,
            p.x,
            p.y,
            p.z
        )?;
    }
    Ok(())
}

/// Mean number of sphere–sphere contacts per sphere.
pub fn coordination_number(world: &World) -> f64 {
    2.0 * world.pair_contacts().count() as f64 / world.spheres.len() as f64
}

/// Solid fraction of the horizontal slab `z0 < z < z1` across the periodic cell
/// (exact sphere–slab intersection volumes; overlaps of contacts are negligible here).
pub fn slab_solid_fraction(world: &World, z0: f64, z1: f64) -> f64 {
    // volume of a sphere of radius r below height h above its bottom (a cap)
    let below = |r: f64, h: f64| {
        let h = h.clamp(0.0, 2.0 * r);
        std::f64::consts::PI * h * h * (3.0 * r - h) / 3.0
    };
    let b = &world.spheres;
    let solid: f64 = (0..b.len())
        .map(|i| {
            let (z, r) = (b.position[i].z, b.radius[i]);
            below(r, z1 - (z - r)) - below(r, z0 - (z - r))
        })
        .sum();
    let size = world.config.domain.size();
    solid / (size.x * size.y * (z1 - z0))
}

/// Timing of one thread count.
#[derive(Debug, Clone)]
pub struct ThreadTiming {
    /// Threads used.
    pub threads: usize,
    /// Median particle-steps per second over the repeats.
    pub particle_steps_per_second: f64,
    /// Every repeat's figure.
    pub all: Vec<f64>,
    /// Median time per step of each part (`StepTimers::NAMES`).
    pub stage_per_step: [Duration; PARTS],
}

/// What the benchmark measured.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// Bodies.
    pub particles: usize,
    /// Settling wall time (`None` when the settled state was read from a checkpoint).
    pub settle_time: Option<Duration>,
    /// Coordination number after settling.
    pub coordination: f64,
    /// Listed pairs per particle at the end of a timed run ([`World::neighbour_pairs`]).
    pub pairs_per_particle: f64,
    /// Solid fraction of the central slab (z in [0.2, 0.5] m) after settling.
    pub slab_fraction: f64,
    /// Timings per thread count.
    pub timings: Vec<ThreadTiming>,
    /// World heap bytes per particle after the timed runs.
    pub heap_bytes_per_particle: f64,
    /// Peak resident set size of the process, bytes (Linux only). The benchmark
    /// holds two worlds at once: the settled one and the copy being timed.
    pub peak_rss: Option<u64>,
    /// Process memory before the world was built (Linux only).
    pub baseline: Option<Memory>,
    /// Process memory after settling, one world held (Linux only).
    pub settled: Option<Memory>,
    /// Largest anonymous memory seen at the end of a timed run, while the
    /// settled world and the timed copy are both held, bytes (Linux only).
    pub two_worlds_anonymous: Option<u64>,
}

/// A process's memory at one moment, from /proc/self/status.
#[derive(Debug, Clone, Copy)]
pub struct Memory {
    /// Resident set size (VmRSS), bytes.
    pub resident: u64,
    /// Resident anonymous memory (RssAnon): heap, stacks and allocator
    /// reserves, without the program's code and data mapped from its file,
    /// which do not grow with the particle count, bytes.
    pub anonymous: u64,
}

impl Memory {
    /// This process's memory now (`None` off Linux).
    fn now() -> Option<Self> {
        let status = process_status()?;
        Some(Memory {
            resident: status_bytes(&status, "VmRSS:")?,
            anonymous: status_bytes(&status, "RssAnon:")?,
        })
    }
}

/// Why the benchmark stopped.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The engine refused a step.
    #[error(transparent)]
    Engine(#[from] crate::dem::DemError),
    /// The settled checkpoint could not be read or written.
    #[error(transparent)]
    Checkpoint(#[from] crate::run::checkpoint::CheckpointError),
    /// No cell to lay the bed on.
    #[error("tiles is 0; the bed needs at least 1 x 1 periodic cells (allowed: 1 or more)")]
    NoTiles,
    /// The settled checkpoint holds another packing.
    #[error("{path} holds '{found}', not '{expected}'; remove it or give another {flag} path")]
    OtherPacking {
        /// File.
        path: std::path::PathBuf,
        /// What the file says it holds.
        found: String,
        /// What this run needs.
        expected: String,
        /// The option that names the file.
        flag: &'static str,
    },
}

/// What a settled checkpoint records as its scene, so a file settled with
/// another seed or step count is never timed by mistake.
fn settled_label(opts: &BenchOptions) -> String {
    let cells = match opts.tiles {
        1 => String::new(),
        t => format!(", {t} x {t} cells"),
    };
    format!(
        "ballast bench dense packing{cells}, seed {}, settled {} steps",
        opts.seed, opts.settle_steps
    )
}

/// The settled packing: read from `opts.settled` when it exists, else settled
/// here (and written there when a path is given).
fn settled_packing(
    opts: &BenchOptions,
    pool: &rayon::ThreadPool,
    log: &mut impl FnMut(&str),
) -> Result<(World, Option<Duration>), BenchError> {
    let label = settled_label(opts);
    if let Some(path) = opts.settled.as_ref().filter(|p| p.exists()) {
        let world = read_settled(path, &label, "--settled")?;
        log(&format!("settled packing read from {}", path.display()));
        return Ok((world, None));
    }
    let mut world = tiled_packing(opts.seed, opts.tiles);
    let start = Instant::now();
    let chunk = 10_000;
    let mut done = 0;
    while done < opts.settle_steps {
        let k = chunk.min(opts.settle_steps - done);
        pool.install(|| with_pool_awake(|| world.run(k)))?;
        done += k;
        log(&format!(
            "settling: step {done}/{} (t = {:.3} s), kinetic energy {:.3e} J, {:.0} s elapsed",
            opts.settle_steps,
            world.time(),
            world.spheres.kinetic_energy(),
            start.elapsed().as_secs_f64()
        ));
    }
    if let Some(path) = &opts.settled {
        world = write_settled(path, label, world)?;
        log(&format!("settled packing written to {}", path.display()));
    }
    Ok((world, Some(start.elapsed())))
}

/// A benchmark's settled state read from `path`, refused when it was
/// settled another way (its recorded scene is not `label`); `flag` is the
/// option that named the file.
pub fn read_settled(
    path: &std::path::Path,
    label: &str,
    flag: &'static str,
) -> Result<World, BenchError> {
    let saved = crate::run::checkpoint::read(path)?;
    if saved.scene != label {
        return Err(BenchError::OtherPacking {
            path: path.to_path_buf(),
            found: saved.scene,
            expected: label.to_string(),
            flag,
        });
    }
    Ok(saved.world)
}

/// Writes `world` to `path` as the settled state `label` (what
/// [`read_settled`] checks), and gives it back.
pub fn write_settled(
    path: &std::path::Path,
    label: String,
    world: World,
) -> Result<World, crate::run::checkpoint::CheckpointError> {
    use crate::run::checkpoint;
    let saved = checkpoint::Checkpoint {
        program: env!("CARGO_PKG_VERSION").to_string(),
        scene: label,
        world,
        cycle: None,
        stage: None,
    };
    checkpoint::write(path, &saved)?;
    Ok(saved.world)
}

/// Runs the benchmark, reporting progress through `log`.
pub fn run(opts: &BenchOptions, mut log: impl FnMut(&str)) -> Result<BenchReport, BenchError> {
    if opts.tiles == 0 {
        return Err(BenchError::NoTiles);
    }
    let baseline = Memory::now();
    let settle_threads = opts.threads.iter().copied().max().unwrap_or(1);
    let pool = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .expect("thread pool")
    };
    let (world, settle_time) = settled_packing(opts, &pool(settle_threads), &mut log)?;
    let n = world.spheres.len();
    let settled = Memory::now();
    let coordination = coordination_number(&world);
    let slab_fraction = slab_solid_fraction(&world, 0.2, 0.5);
    log(&format!(
        "settled: coordination {coordination:.3}, slab solid fraction {slab_fraction:.4}"
    ));
    let mut heap_bytes = world.heap_bytes();
    // as a timed run lists them: a world read from a checkpoint lists the
    // whole Verlet list until its first step filters it
    let mut pairs_per_particle = world.neighbour_pairs() as f64 / n as f64;
    let mut two_worlds_anonymous = None;
    let timings = time_threads(
        &world,
        (&opts.threads, opts.repeats, opts.timed_steps),
        &mut log,
        |w| {
            heap_bytes = w.heap_bytes();
            pairs_per_particle = w.neighbour_pairs() as f64 / n as f64;
            two_worlds_anonymous = two_worlds_anonymous.max(resident("RssAnon:"));
        },
    )?;
    Ok(BenchReport {
        particles: n,
        settle_time,
        coordination,
        pairs_per_particle,
        slab_fraction,
        timings,
        heap_bytes_per_particle: heap_bytes as f64 / n as f64,
        peak_rss: peak_rss(),
        baseline,
        settled,
        two_worlds_anonymous,
    })
}

/// Times copies of `world` for `steps` steps on each of `threads`, `repeats`
/// times each, and keeps each count's median: sphere-steps per second
/// (clump members counted, as contact detection sees them) and the median
/// time per step of each part. `after` sees each timed copy at its end.
pub fn time_threads(
    world: &World,
    (threads, repeats, steps): (&[usize], usize, u64),
    log: &mut impl FnMut(&str),
    mut after: impl FnMut(&World),
) -> Result<Vec<ThreadTiming>, crate::dem::DemError> {
    let n = world.spheres.len() as f64;
    let mut timings = Vec::new();
    for &count in threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(count)
            .build()
            .expect("thread pool");
        let mut rates = Vec::new();
        let mut parts = Vec::new();
        for rep in 0..repeats.max(1) {
            let mut w = world.clone();
            w.timers = StepTimers::default();
            let t0 = Instant::now();
            pool.install(|| with_pool_awake(|| w.run(steps)))?;
            let rate = n * steps as f64 / t0.elapsed().as_secs_f64();
            log(&format!(
                "{count} thread(s), repeat {}: {:.3} M sphere-steps/s",
                rep + 1,
                rate / 1e6
            ));
            rates.push(rate);
            parts.push(w.timers.total.map(|d| d / steps as u32));
            after(&w);
        }
        let mut sorted = rates.clone();
        sorted.sort_by(f64::total_cmp);
        let stage_per_step = std::array::from_fn(|s| {
            let mut v: Vec<Duration> = parts.iter().map(|p| p[s]).collect();
            v.sort();
            v[v.len() / 2]
        });
        timings.push(ThreadTiming {
            threads: count,
            particle_steps_per_second: sorted[sorted.len() / 2],
            all: rates,
            stage_per_step,
        });
    }
    Ok(timings)
}

/// What one effect costs on a settled packing.
#[derive(Debug, Clone)]
pub struct EffectCost {
    /// The effect, or what was timed.
    pub name: &'static str,
    /// Median seconds per step (for an output: per sample).
    pub seconds: f64,
    /// Median particle-steps per second (for an output: particles read per
    /// second).
    pub rate: f64,
}

/// The cost of each effect alone: a 1728-sphere packing (12 × 12 × 12
/// lattice) settled with every default effect, then timed for `steps` steps
/// with nothing but elastic frictionless contacts, with each effect alone
/// added to that, and with all of them; then what each output costs per
/// sample (a measurement sphere's reading, the force chains' segments), on
/// the current thread pool. Medians of `repeats`.
pub fn effect_costs(
    steps: u64,
    repeats: usize,
    mut log: impl FnMut(&str),
) -> Result<Vec<EffectCost>, crate::dem::DemError> {
    use crate::dem::EffectSwitches;
    let mut settled = packing(1, [12, 12, 12], 0.05);
    settled.run(60_000)?;
    let none = EffectSwitches {
        friction: false,
        rolling_resistance: false,
        bonds: false,
        viscous_damping: false,
        local_damping: 0.0,
    };
    let variants = [
        ("elastic, frictionless (baseline)", none),
        (
            "+ viscous damping alone",
            EffectSwitches {
                viscous_damping: true,
                ..none
            },
        ),
        (
            "+ friction alone (tangential history)",
            EffectSwitches {
                friction: true,
                ..none
            },
        ),
        (
            "+ rolling resistance alone",
            EffectSwitches {
                rolling_resistance: true,
                ..none
            },
        ),
        (
            "+ local damping 0.3 alone",
            EffectSwitches {
                local_damping: 0.3,
                ..none
            },
        ),
        (
            "all of them",
            EffectSwitches {
                viscous_damping: true,
                friction: true,
                rolling_resistance: true,
                local_damping: 0.3,
                ..none
            },
        ),
    ];
    let n = settled.spheres.len() as f64;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut out = Vec::new();
    let mut report = |name: &'static str, seconds: f64, log: &mut dyn FnMut(&str)| {
        let rate = n / seconds;
        log(&format!(
            "{name}: {:.2} µs per step, {:.3} M particle-steps/s",
            seconds * 1e6,
            rate / 1e6
        ));
        out.push(EffectCost {
            name,
            seconds,
            rate,
        });
    };
    for (name, switches) in variants {
        let mut times = Vec::new();
        for _ in 0..repeats.max(1) {
            let mut w = settled.clone();
            w.set_effects(switches)?;
            let t0 = Instant::now();
            w.run(steps)?;
            times.push(t0.elapsed().as_secs_f64() / steps as f64);
        }
        report(name, median(times), &mut log);
    }
    let sphere = crate::measure::MeasureSphere {
        center: settled.config.domain.min
            + 0.5 * (settled.config.domain.max - settled.config.domain.min),
        radius: 0.1,
    };
    let samples = 100;
    let per_sample = |f: &dyn Fn()| {
        let times: Vec<f64> = (0..repeats.max(1))
            .map(|_| {
                let t0 = Instant::now();
                (0..samples).for_each(|_| f());
                t0.elapsed().as_secs_f64() / samples as f64
            })
            .collect();
        median(times)
    };
    let reading = per_sample(&|| {
        std::hint::black_box(sphere.sample(&settled));
    });
    report(
        "a measurement sphere's reading (per sample)",
        reading,
        &mut log,
    );
    let chains = per_sample(&|| {
        std::hint::black_box(crate::measure::chains::segments(&settled));
    });
    report("force-chain segments (per sample)", chains, &mut log);
    Ok(out)
}

/// Peak resident set size (VmHWM) of this process, bytes.
pub fn peak_rss() -> Option<u64> {
    resident("VmHWM:")
}

/// A memory line of /proc/self/status, bytes.
fn resident(key: &str) -> Option<u64> {
    status_bytes(&process_status()?, key)
}

/// This process's /proc/self/status (`None` off Linux).
fn process_status() -> Option<String> {
    std::fs::read_to_string("/proc/self/status").ok()
}

/// The memory line `key` of a /proc/self/status text, bytes.
fn status_bytes(status: &str, key: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Each thread count's median rate in millions of `unit`, every repeat's
/// beside it, and the median time per step of each part.
pub fn write_timings(
    f: &mut std::fmt::Formatter<'_>,
    timings: &[ThreadTiming],
    unit: &str,
) -> std::fmt::Result {
    for t in timings {
        writeln!(
            f,
            "{} thread(s): {:.3} M {unit} (median of {:?})",
            t.threads,
            t.particle_steps_per_second / 1e6,
            t.all
                .iter()
                .map(|r| format!("{:.3}", r / 1e6))
                .collect::<Vec<_>>()
        )?;
        let parts: Vec<String> = StepTimers::NAMES
            .iter()
            .zip(&t.stage_per_step)
            .map(|(name, d)| format!("{name} {:.1} µs", d.as_secs_f64() * 1e6))
            .collect();
        writeln!(f, "  per step: {}", parts.join(", "))?;
    }
    Ok(())
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.settle_time {
            Some(t) => writeln!(
                f,
                "dense packing: {} spheres, settled in {:.1} s",
                self.particles,
                t.as_secs_f64()
            )?,
            None => writeln!(
                f,
                "dense packing: {} spheres, settled state read from its checkpoint",
                self.particles
            )?,
        }
        writeln!(
            f,
            "settled coordination number: {:.3} ({:.2} listed pairs per particle)",
            self.coordination, self.pairs_per_particle
        )?;
        writeln!(
            f,
            "solid fraction of the slab 0.2 m < z < 0.5 m: {:.4}",
            self.slab_fraction
        )?;
        write_timings(f, &self.timings, "particle-steps/s")?;
        writeln!(
            f,
            "world memory: {:.0} bytes per particle",
            self.heap_bytes_per_particle
        )?;
        let Some(base) = self.baseline else {
            return Ok(());
        };
        let per_particle = |bytes: u64, worlds: f64| bytes as f64 / worlds / self.particles as f64;
        let mib = |bytes: u64| bytes as f64 / 1048576.0;
        if let Some(settled) = self.settled {
            let grown = settled.resident.saturating_sub(base.resident);
            let anonymous = settled.anonymous.saturating_sub(base.anonymous);
            writeln!(
                f,
                "resident memory after settling (one world): {:.1} MiB above the start, {:.0} bytes per \
                 particle; anonymous (without the program's code): {:.1} MiB, {:.0} bytes per particle",
                mib(grown),
                per_particle(grown, 1.0),
                mib(anonymous),
                per_particle(anonymous, 1.0)
            )?;
        }
        if let Some(peak) = self.peak_rss {
            let grown = peak.saturating_sub(base.resident);
            writeln!(
                f,
                "peak resident memory: {:.1} MiB, {:.1} MiB above the start; with two worlds held \
                 that is {:.0} bytes per particle per world",
                mib(peak),
                mib(grown),
                per_particle(grown, 2.0)
            )?;
        }
        if let Some(two) = self.two_worlds_anonymous {
            let grown = two.saturating_sub(base.anonymous);
            writeln!(
                f,
                "anonymous memory with two worlds held: {:.1} MiB above the start, {:.0} bytes per \
                 particle per world",
                mib(grown),
                per_particle(grown, 2.0)
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick(settle_steps: u64, settled: &std::path::Path) -> BenchOptions {
        BenchOptions {
            settle_steps,
            timed_steps: 2,
            repeats: 1,
            threads: vec![1],
            seed: 1,
            tiles: 1,
            settled: Some(settled.to_path_buf()),
        }
    }

    #[test]
    fn tiles_repeat_the_cell_not_the_depth() {
        let (one, four) = (dense_packing(1), tiled_packing(1, 2));
        assert_eq!(four.spheres.len(), 4 * one.spheres.len());
        let (a, b) = (one.config.domain.size(), four.config.domain.size());
        assert_eq!([b.x, b.y, b.z], [2.0 * a.x, 2.0 * a.y, a.z]);
        assert!((a.x - CELL).abs() < 1e-12, "one tile is the issue's cell");
        let opts = |tiles| BenchOptions {
            tiles,
            ..BenchOptions::default()
        };
        assert_ne!(
            settled_label(&opts(1)),
            settled_label(&opts(2)),
            "a settled checkpoint of one bed is never read as the other's"
        );
        let e = run(&opts(0), |_| {}).unwrap_err().to_string();
        assert!(e.contains("tiles is 0") && e.contains("allowed: 1"), "{e}");
    }

    #[test]
    fn a_settled_checkpoint_is_written_then_read_and_never_mistaken() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("settled.ckpt");
        let written = run(&quick(3, &path), |_| {}).unwrap();
        assert!(written.settle_time.is_some() && path.exists());
        if cfg!(target_os = "linux") {
            let text = written.to_string();
            assert!(
                text.contains("anonymous (without the program's code)")
                    && text.contains("anonymous memory with two worlds held"),
                "{text}"
            );
        }
        let read = run(&quick(3, &path), |_| {}).unwrap();
        assert_eq!(
            read.settle_time, None,
            "the second run must skip the settle"
        );
        assert_eq!(read.coordination, written.coordination);
        assert_eq!(read.slab_fraction, written.slab_fraction);
        let err = run(&quick(4, &path), |_| {}).unwrap_err().to_string();
        assert!(
            err.contains("settled 3 steps") && err.contains("settled 4 steps"),
            "{err}"
        );
    }
}
