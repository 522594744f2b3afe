//! `ballast bench --cost`: fits the cost model of `run::estimate` and checks
//! it on scenes it was not fitted on. Each fit scene runs on one thread for a
//! few seconds of wall time, sampled every half second: what a step worked on
//! then ([`Load`]) and what it cost. The fit minimises the relative error of
//! the seconds per step (a factor off matters as much in a small scene as in
//! a large one) with every coefficient at least zero. The held-out scenes
//! then run to their end, each after its estimate, on one thread and on all.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::dem::awake::with_pool_awake;
use crate::dem::World;
use crate::run::estimate::{CostModel, Load, Machine, TERM_NAMES};
use crate::run::history::Marks;
use crate::run::{Progress, RunOptions};
use crate::scene::{LoadedScene, SceneSource};

/// The scenes the model is fitted on (embedded examples, with `--set`s):
/// free spheres (from one to four hundred), clumps of many members and of
/// few, a mesh floor and tines, settling and shaken.
pub const FIT_SCENES: [(&str, &[&str]); 7] = [
    ("drop", &["simulation.duration=3.0"]),
    ("settle_box", &[]),
    ("settle_box", &["fills[0].count=40"]),
    ("assorted_stones", &["simulation.duration=0.5"]),
    (
        "assorted_stones",
        &[
            "simulation.duration=0.5",
            "fills[0].count=120",
            "fills[0].min_radius_ratio=0.8",
        ],
    ),
    ("pour_on_mesh", &[]),
    ("tamp_bed", &[]),
];

/// Scenes the model was not fitted on, run to their end: clumps among
/// spheres, and all five stages of the half-track model (spheres, its
/// sleeper and eight tines), cut short (small enough for the tests).
pub const HELD_OUT: [(&str, &[&str]); 2] = [
    ("stones_drop", &[]),
    (
        "half_track_small",
        &[
            "fills[0].count=350",
            "fills[1].count=150",
            "stages[0].until.max_time=0.3",
            "stages[1].until.max_time=0.1",
            "stages[2].until.max_time=0.25",
            "stages[3].traffic.cycles=1",
            "tamping.hold_time=0.05",
            "tamping.lift_velocity=0.2",
            "tamping.insertion_velocity=1.0",
        ],
    ),
];

/// Wall-clock seconds each fit scene is sampled for.
const FIT_SECONDS: f64 = 6.0;
/// Wall-clock seconds between two samples.
const WINDOW: f64 = 0.25;

/// What one window of a run cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// What a step worked on at the window's end.
    pub load: Load,
    /// Steps in the window.
    pub steps: u64,
    /// Wall-clock seconds they took.
    pub seconds: f64,
}

/// Samples a run and stops it once it has run its time.
struct Sampler<'a> {
    samples: Vec<Sample>,
    windows: Windows,
    started: Instant,
    budget: f64,
    stop: &'a AtomicBool,
}

impl Progress for Sampler<'_> {
    fn update(&mut self, world: &World, _: &Marks, _: Option<u64>, _: &str) {
        if let Some((steps, seconds)) = self.windows.close(Instant::now(), world.steps()) {
            self.samples.push(Sample {
                load: Load::of(world),
                steps,
                seconds,
            });
        }
        if self.started.elapsed().as_secs_f64() > self.budget {
            self.stop.store(true, Ordering::Relaxed);
        }
    }

    fn finish(&mut self) {}
}

/// The windows of [`WINDOW`] seconds a run is sampled in, from its reports.
/// The first window opens at the first report after stepping began: the
/// report before the first step comes before the first stage's setup (a
/// fill's templates packed, a tamping scene's tines built), which is no
/// step's cost.
#[derive(Debug, Default)]
struct Windows {
    first_report: Option<u64>,
    open: Option<(Instant, u64)>,
}

impl Windows {
    /// The steps and seconds of the window a report at `now` of a world at
    /// step `steps` closes, if it closes one.
    fn close(&mut self, now: Instant, steps: u64) -> Option<(u64, f64)> {
        let first = *self.first_report.get_or_insert(steps);
        if steps <= first {
            return None;
        }
        let (then, from) = *self.open.get_or_insert((now, steps));
        let seconds = (now - then).as_secs_f64();
        if seconds < WINDOW || steps <= from {
            return None;
        }
        self.open = Some((now, steps));
        Some((steps - from, seconds))
    }
}

/// The embedded example `name` with `sets` applied.
pub fn example(name: &str, sets: &[&str]) -> Result<LoadedScene, String> {
    let source = SceneSource::example(name).map_err(|e| e.to_string())?;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedScene::load(source, &sets).map_err(|e| e.to_string())
}

fn options(out: &Path) -> RunOptions {
    RunOptions {
        overwrite: true,
        ..RunOptions::whole(out.to_path_buf())
    }
}

/// Samples `loaded` for `budget` wall-clock seconds on the current pool.
pub fn sample(loaded: &LoadedScene, budget: f64) -> Result<Vec<Sample>, String> {
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a scratch folder: {e}"))?;
    let stop = AtomicBool::new(false);
    let mut sampler = Sampler {
        samples: Vec::new(),
        windows: Windows::default(),
        started: Instant::now(),
        budget,
        stop: &stop,
    };
    crate::run::run(loaded, &options(dir.path()), &stop, &mut sampler)
        .map_err(|e| e.to_string())?;
    Ok(sampler.samples)
}

/// The coefficients (in the order of [`Load::terms`]), each at least zero,
/// that minimise the summed squared relative error of the samples' seconds
/// per step: an active-set least squares (a term whose coefficient would be
/// negative is dropped and the rest fitted again).
pub fn fit(samples: &[Sample]) -> [f64; 6] {
    let mut active = [true; 6];
    loop {
        let c = solve_weighted(samples, &active);
        let Some(worst) = (0..6)
            .filter(|&i| active[i] && c[i] < 0.0)
            .min_by(|&a, &b| c[a].total_cmp(&c[b]))
        else {
            return c;
        };
        active[worst] = false;
    }
}

/// Least squares over the active terms of rows x / t against 1 (each
/// sample's relative error), by the normal equations.
fn solve_weighted(samples: &[Sample], active: &[bool; 6]) -> [f64; 6] {
    let idx: Vec<usize> = (0..6).filter(|&i| active[i]).collect();
    let n = idx.len();
    let mut a = vec![vec![0.0; n + 1]; n];
    for s in samples {
        let t = s.seconds / s.steps as f64;
        let x = s.load.terms();
        for (r, &i) in idx.iter().enumerate() {
            for (c, &j) in idx.iter().enumerate() {
                a[r][c] += x[i] * x[j] / (t * t);
            }
            a[r][n] += x[i] / t;
        }
    }
    // Gaussian elimination with partial pivoting on the small normal matrix
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        let d = a[col][col];
        if d.abs() < 1e-300 {
            continue;
        }
        let pivot_row = a[col].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / d;
                for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut out = [0.0; 6];
    for (r, &i) in idx.iter().enumerate() {
        out[i] = if a[r][r].abs() < 1e-300 {
            0.0
        } else {
            a[r][n] / a[r][r]
        };
    }
    out
}

/// What the fit gave.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The model, in seconds of this machine.
    pub model: CostModel,
    /// Per fit scene: its name, samples, and the median and worst ratio of
    /// predicted to measured seconds per step over them.
    pub scenes: Vec<(String, usize, f64, f64)>,
    /// Contacts per free sphere and per clump member at the end of each fit
    /// scene's sampling.
    pub contacts: Vec<(String, f64)>,
}

/// Samples every fit scene on one thread and fits the model to them.
pub fn fit_scenes(mut log: impl FnMut(&str)) -> Result<Fitted, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?;
    let mut all = Vec::new();
    let mut per_scene = Vec::new();
    for (name, sets) in FIT_SCENES {
        log(&format!("sampling {name} for {FIT_SECONDS} s"));
        let loaded = example(name, sets)?;
        let samples = pool.install(|| sample(&loaded, FIT_SECONDS))?;
        per_scene.push((name.to_string(), samples.clone()));
        all.extend(samples);
    }
    let probe = pool.install(Machine::probe);
    let model = CostModel::from_terms(fit(&all), probe.one_thread, probe.overhead);
    let scenes = per_scene
        .iter()
        .map(|(name, samples)| {
            let mut ratios: Vec<f64> = samples
                .iter()
                .map(|s| model.seconds_per_step(&s.load) / (s.seconds / s.steps as f64))
                .collect();
            ratios.sort_by(f64::total_cmp);
            let worst = ratios
                .iter()
                .copied()
                .max_by(|a, b| a.ln().abs().total_cmp(&b.ln().abs()))
                .unwrap_or(f64::NAN);
            (
                name.clone(),
                samples.len(),
                ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN),
                worst,
            )
        })
        .collect();
    let contacts = per_scene
        .iter()
        .filter_map(|(name, s)| {
            let l = s.last()?.load;
            Some((name.clone(), l.contacts / (l.spheres + l.members).max(1.0)))
        })
        .collect();
    Ok(Fitted {
        model,
        scenes,
        contacts,
    })
}

/// A held-out scene, estimated and then run to its end.
#[derive(Debug, Clone)]
pub struct HeldOut {
    /// Its name.
    pub name: String,
    /// Threads.
    pub threads: usize,
    /// Estimated wall-clock seconds (likely).
    pub estimated: f64,
    /// Measured wall-clock seconds (build and run).
    pub measured: f64,
}

/// Runs `loaded` to its end on the current pool, then estimates it on the
/// machine as the probe found it just before and just after the run (not
/// as the cache holds it): a shared machine's speed drifts by tens of
/// percent within minutes, and this measures the model, not the drift.
pub fn held_out(name: &str, loaded: &LoadedScene) -> Result<HeldOut, String> {
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a scratch folder: {e}"))?;
    let options = options(dir.path());
    let before = Machine::probe();
    let started = Instant::now();
    let stop = AtomicBool::new(false);
    crate::run::run(loaded, &options, &stop, &mut crate::run::progress::Silent)
        .map_err(|e| e.to_string())?;
    let measured = started.elapsed().as_secs_f64();
    let machine = before.mean(&Machine::probe());
    let fresh = options.out.join("estimate");
    let estimate = crate::run::estimate_run(
        loaded,
        &RunOptions {
            out: fresh,
            ..options
        },
        machine,
    )
    .map_err(|e| e.to_string())?;
    Ok(HeldOut {
        name: name.to_string(),
        threads: rayon::current_num_threads(),
        estimated: estimate.total.likely,
        measured,
    })
}

/// Every held-out scene on one thread and on the global pool, each run
/// `repeats` times, the run of the median ratio of estimated to measured
/// wall time kept: a run on this shared machine now and then takes half
/// again as long as the same run a minute later, more often on two threads,
/// whose steps wait for the slower.
pub fn held_out_scenes(repeats: usize, mut log: impl FnMut(&str)) -> Result<Vec<HeldOut>, String> {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?;
    let all = rayon::current_num_threads();
    let median = |mut runs: Vec<HeldOut>| {
        runs.sort_by(|a, b| (a.estimated / a.measured).total_cmp(&(b.estimated / b.measured)));
        runs.swap_remove(runs.len() / 2)
    };
    let mut out = Vec::new();
    for (name, sets) in HELD_OUT {
        let loaded = example(name, sets)?;
        log(&format!("running {name} on 1 thread, {repeats} times"));
        let runs = (0..repeats.max(1))
            .map(|_| one.install(|| held_out(name, &loaded)))
            .collect::<Result<Vec<_>, _>>()?;
        out.push(median(runs));
        if all > 1 {
            log(&format!("running {name} on {all} threads, {repeats} times"));
            // as `ballast run` runs: the pool's threads kept awake
            let runs = (0..repeats.max(1))
                .map(|_| with_pool_awake(|| held_out(name, &loaded)))
                .collect::<Result<Vec<_>, _>>()?;
            out.push(median(runs));
        }
    }
    Ok(out)
}

/// The fit as the source of `FITTED` writes it, and its errors.
pub fn describe(fitted: &Fitted) -> String {
    let m = &fitted.model;
    let mut text = String::from("fitted cost model (seconds on one thread of this machine):\n");
    for (name, c) in TERM_NAMES.iter().zip(m.terms()) {
        text += &format!("  {name:<22} {c:.3e}\n");
    }
    text += &format!("  probe                  {:.3e} s per step\n", m.probe);
    text += &format!("  overhead probe         {:.3e} s per step\n", m.overhead);
    text += "fit scenes: samples, median and worst predicted/measured seconds per step:\n";
    for (name, n, median, worst) in &fitted.scenes {
        text += &format!("  {name:<18} {n:>4}  {median:.2}  {worst:.2}\n");
    }
    text += "contacts per sphere at the end of sampling:\n";
    for (name, c) in &fitted.contacts {
        text += &format!("  {name:<18} {c:.2}\n");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(load: Load, per_step: f64) -> Sample {
        Sample {
            load,
            steps: 1000,
            seconds: 1000.0 * per_step,
        }
    }

    fn load(spheres: f64, members: f64, clumps: f64, contacts: f64, mesh_pairs: f64) -> Load {
        Load {
            spheres,
            members,
            clumps,
            contacts,
            triangles: 0.0,
            mesh_pairs,
        }
    }

    fn loads() -> Vec<Load> {
        vec![
            load(10.0, 0.0, 0.0, 5.0, 0.0),
            load(400.0, 0.0, 0.0, 800.0, 0.0),
            load(60.0, 200.0, 10.0, 50.0, 0.0),
            load(0.0, 900.0, 160.0, 300.0, 0.0),
            load(500.0, 0.0, 0.0, 900.0, 40_000.0),
            load(200.0, 0.0, 0.0, 100.0, 90_000.0),
            load(1.0, 0.0, 0.0, 0.0, 0.0),
        ]
    }

    #[test]
    fn the_windows_leave_out_the_setup_before_the_first_step() {
        let start = Instant::now();
        let at = |ms: u64| start + std::time::Duration::from_millis(ms);
        let mut windows = Windows::default();
        // the report before the first step, then 5 s of setup and a chunk
        assert_eq!(windows.close(at(0), 0), None);
        assert_eq!(windows.close(at(5000), 200), None, "the setup is left out");
        assert_eq!(windows.close(at(5100), 400), None, "shorter than a window");
        let (steps, seconds) = windows.close(at(5300), 600).expect("a window");
        assert_eq!(steps, 400);
        assert!((seconds - 0.3).abs() < 1e-9, "{seconds}");
        assert_eq!(windows.close(at(5400), 800), None);
        assert_eq!(windows.close(at(5600), 1000).map(|w| w.0), Some(400));
    }

    #[test]
    fn the_fit_recovers_the_coefficients_of_exact_samples() {
        let truth = [1e-6, 1.2e-8, 1.4e-8, 1.7e-7, 4.4e-8, 4.3e-10];
        let samples: Vec<Sample> = loads()
            .into_iter()
            .map(|l| {
                sample(
                    l,
                    CostModel::from_terms(truth, 1.0, 1.0).seconds_per_step(&l),
                )
            })
            .collect();
        let c = fit(&samples);
        for (got, want) in c.iter().zip(truth) {
            assert!((got - want).abs() <= 1e-6 * want, "{c:?} against {truth:?}");
        }
    }

    #[test]
    fn a_term_that_would_cost_less_than_nothing_is_dropped() {
        // seconds that fall as the contacts grow: the free fit's contact term is negative
        let samples: Vec<Sample> = loads()
            .into_iter()
            .map(|l| sample(l, 1e-6 + 2e-8 * l.spheres - 1e-9 * l.contacts))
            .collect();
        let c = fit(&samples);
        assert!(c.iter().all(|&x| x >= 0.0), "{c:?}");
        assert_eq!(c[4], 0.0);
    }
}
