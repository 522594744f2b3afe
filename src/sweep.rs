//! Parameter sweeps (`ballast sweep`): one run per combination of the values
//! given for each varied key, each from the same saved state (typically the
//! end of the load stage, so that only the tamping stage reruns), several at
//! once where cores allow, and one summary table of what each combination
//! did to the ballast and the tines.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::Instant;

use crate::dem::World;
use crate::io::csv::{number, ReadTable};
use crate::run::checkpoint;
use crate::run::estimate::{Estimate, Machine};
use crate::run::progress::Silent;
use crate::run::{self, RunOptions, CHECKPOINT};
use crate::scene::{LoadedScene, SceneSource};
use crate::tamping::span::Span;

/// One varied key and its values (TOML, as `--set` reads them).
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// Key path, e.g. `tamping.frequency`.
    pub key: String,
    /// Values in the order given.
    pub values: Vec<String>,
}

impl Vary {
    /// Reads `KEY=V1,V2,...`; commas inside brackets, braces or quotes belong
    /// to a value (`tamping.squeeze={kind="pivot",pivot_height=0.6}`).
    pub fn parse(text: &str) -> Result<Vary, String> {
        let (key, list) = text
            .split_once('=')
            .ok_or_else(|| format!("--vary {text}: expected KEY=VALUE,VALUE,..."))?;
        let mut values = Vec::new();
        let (mut depth, mut quoted, mut start) = (0i32, false, 0);
        for (i, c) in list.char_indices() {
            match c {
                '"' => quoted = !quoted,
                '[' | '{' if !quoted => depth += 1,
                ']' | '}' if !quoted => depth -= 1,
                ',' if !quoted && depth == 0 => {
                    values.push(list[start..i].trim().to_string());
                    start = i + 1;
                }
                _ => {}
            }
        }
        values.push(list[start..].trim().to_string());
        if key.trim().is_empty() || values.iter().any(String::is_empty) {
            return Err(format!(
                "--vary {text}: expected KEY=VALUE,VALUE,... with no empty value"
            ));
        }
        Ok(Vary {
            key: key.trim().to_string(),
            values,
        })
    }
}

/// Every combination of the varied values, first key slowest, as `--set`
/// assignments.
pub fn combinations(vary: &[Vary]) -> Vec<Vec<String>> {
    vary.iter().fold(vec![Vec::new()], |done, v| {
        done.iter()
            .flat_map(|head| {
                v.values.iter().map(move |value| {
                    let mut c = head.clone();
                    c.push(format!("{}={value}", v.key));
                    c
                })
            })
            .collect()
    })
}

/// What one run of a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Its `--set` assignments (the sweep's own `--set` first).
    pub sets: Vec<String>,
    /// Solid fraction change of the measurement spheres under the sleeper
    /// (centre within its footprint), mean; NaN without any.
    pub sleeper_gain: f64,
    /// The same for the other measurement spheres (the cribs).
    pub crib_gain: f64,
    /// Largest tine force magnitude over the history rows, N.
    pub peak_tine_force: f64,
    /// Mean tine force magnitude over the history rows with tines in, N.
    pub mean_tine_force: f64,
    /// Vertical sleeper position change over the run, m.
    pub sleeper_rise: f64,
    /// Steps run.
    pub steps: u64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

/// How to sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The scene.
    pub source: SceneSource,
    /// `--set` assignments every run gets.
    pub sets: Vec<String>,
    /// The varied keys.
    pub vary: Vec<Vary>,
    /// Saved state each run starts from (none: fresh runs).
    pub from: Option<PathBuf>,
    /// Folder of the runs (`run_001`, ...) and of `sweep.csv`.
    pub out: PathBuf,
    /// Runs at once.
    pub jobs: usize,
}

/// Runs every combination and writes `sweep.csv`; returns the outcomes in
/// combination order. Each run's own outputs stay in its folder.
pub fn sweep(options: &SweepOptions, stop: &AtomicBool) -> Result<Vec<Outcome>, String> {
    let combos = combinations(&options.vary);
    // every combination is checked before any runs
    let scenes: Vec<(Vec<String>, LoadedScene)> = combos
        .into_iter()
        .map(|c| {
            let sets: Vec<String> = options.sets.iter().cloned().chain(c).collect();
            LoadedScene::load(options.source.clone(), &sets)
                .and_then(|l| l.stages().map(|_| l))
                .map(|l| (sets.clone(), l))
                .map_err(|e| format!("with --set {}: {e}", sets.join(" --set ")))
        })
        .collect::<Result<_, _>>()?;
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<Option<Result<Outcome, String>>>> = Mutex::new(vec![None; scenes.len()]);
    std::thread::scope(|s| {
        for _ in 0..options.jobs.clamp(1, scenes.len().max(1)) {
            s.spawn(|| loop {
                let i = {
                    let mut n = next.lock().expect("no job panics");
                    *n += 1;
                    *n - 1
                };
                let Some((sets, loaded)) = scenes.get(i) else {
                    return;
                };
                let dir = options.out.join(format!("run_{:03}", i + 1));
                let outcome = one(loaded, sets, options.from.as_deref(), &dir, stop);
                results.lock().expect("no job panics")[i] = Some(outcome);
            });
        }
    });
    let outcomes: Vec<Outcome> = results
        .into_inner()
        .expect("no job panics")
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.unwrap_or_else(|| Err("not run".into()))
                .map_err(|e| format!("run_{:03}: {e}", i + 1))
        })
        .collect::<Result<_, _>>()?;
    write_summary(&options.out, &options.vary, &outcomes)?;
    Ok(outcomes)
}

/// How each run of a sweep runs: into `dir`, from `from`, to its end.
fn run_options(dir: &Path, from: Option<&Path>) -> RunOptions {
    RunOptions {
        from: from.map(Path::to_path_buf),
        overwrite: true,
        ..RunOptions::whole(dir.to_path_buf())
    }
}

/// What a sweep will cost, said without running it: each run's estimate
/// (as if it ran alone), and the whole with `jobs` runs at once sharing the
/// machine, so taking the sum over the jobs.
pub fn estimate(options: &SweepOptions, machine: Machine) -> Result<SweepEstimate, String> {
    let runs = combinations(&options.vary)
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            let sets: Vec<String> = options.sets.iter().cloned().chain(c).collect();
            let loaded = LoadedScene::load(options.source.clone(), &sets)
                .map_err(|e| format!("with --set {}: {e}", sets.join(" --set ")))?;
            let dir = options.out.join(format!("run_{:03}", i + 1));
            let estimate = run::estimate_run(
                &loaded,
                &run_options(&dir, options.from.as_deref()),
                machine,
            )
            .map_err(|e| format!("run_{:03}: {e}", i + 1))?;
            Ok((sets, estimate))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let at_once = options.jobs.clamp(1, runs.len().max(1)) as f64;
    let sum = |f: fn(&Estimate) -> f64| runs.iter().map(|(_, e)| f(e)).sum::<f64>() / at_once;
    Ok(SweepEstimate {
        total: Span {
            low: sum(|e| e.total.low),
            likely: sum(|e| e.total.likely),
            high: sum(|e| e.total.high),
        },
        runs,
    })
}

/// What a sweep will cost.
#[derive(Debug, Clone)]
pub struct SweepEstimate {
    /// Each run's `--set`s and estimate.
    pub runs: Vec<(Vec<String>, Estimate)>,
    /// Wall-clock seconds of the whole sweep.
    pub total: Span,
}

/// One run of a sweep into `dir`, summarised.
fn one(
    loaded: &LoadedScene,
    sets: &[String],
    from: Option<&Path>,
    dir: &Path,
    stop: &AtomicBool,
) -> Result<Outcome, String> {
    let tines = loaded
        .scene
        .tamping
        .as_ref()
        .map_or(0, |t| 2 * t.tines.pairs.len());
    // the sleeper's wall: where the stages put it, or, without stages, just
    // before the tines, which are the world's last walls
    let sleeper = |world: &World, stage: Option<crate::stages::StageState>| match stage {
        Some(s) => s.sleeper_wall,
        None => (tines > 0).then(|| world.walls.len() - tines - 1),
    };
    let (start, start_sleeper) = match from {
        Some(path) => {
            let c = checkpoint::read(path).map_err(|e| e.to_string())?;
            let s = sleeper(&c.world, c.stage);
            (c.world, s)
        }
        None => {
            let built = loaded.build().map_err(|e| e.to_string())?;
            let staged = !loaded.scene.stages.is_empty();
            let s = match staged {
                true => built.sleeper_wall,
                false => sleeper(&built.world, None),
            };
            (built.world, s)
        }
    };
    let options = run_options(dir, from);
    let started = Instant::now();
    let summary = run::run(loaded, &options, stop, &mut Silent).map_err(|e| e.to_string())?;
    if summary.outcome == run::Outcome::Interrupted {
        return Err("interrupted".into());
    }
    let end = checkpoint::read(&dir.join(CHECKPOINT)).map_err(|e| e.to_string())?;
    let end_sleeper = sleeper(&end.world, end.stage);
    let end = end.world;
    let (sleeper_gain, crib_gain) = gains(loaded, &start, &end)?;
    let (peak, mean) = tine_forces(&dir.join("history.csv"))?;
    let rise = match (start_sleeper, end_sleeper) {
        (Some(a), Some(b)) => end.walls[b].pose.offset.z - start.walls[a].pose.offset.z,
        _ => f64::NAN,
    };
    Ok(Outcome {
        sets: sets.to_vec(),
        sleeper_gain,
        crib_gain,
        peak_tine_force: peak,
        mean_tine_force: mean,
        sleeper_rise: rise,
        steps: summary.steps_run,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// Mean solid fraction change of the measurement spheres under the sleeper's
/// footprint and of the others.
fn gains(loaded: &LoadedScene, start: &World, end: &World) -> Result<(f64, f64), String> {
    let spheres = loaded.recording().map_err(|e| e.to_string())?;
    let sleeper = loaded.scene.tamping.as_ref().map(|t| &t.sleeper);
    let (mut under, mut crib) = (Vec::new(), Vec::new());
    for m in &spheres {
        let gain = m.sample(end).solid_fraction - m.sample(start).solid_fraction;
        match sleeper {
            Some(s) if s.covers(m.center.to_array()) => under.push(gain),
            _ => crib.push(gain),
        }
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    Ok((mean(&under), mean(&crib)))
}

/// Peak and mean of the `tine{i}_f` columns of a history (rows with tines in).
fn tine_forces(path: &Path) -> Result<(f64, f64), String> {
    let history = ReadTable::read(path)?;
    let columns = history.columns_where(|c| c.starts_with("tine") && c.ends_with("_f"));
    let (mut peak, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for row in 0..history.len() {
        for f in columns.iter().filter_map(|&c| history.number(row, c)) {
            peak = peak.max(f);
            sum += f;
            n += 1;
        }
    }
    if n == 0 {
        return Ok((f64::NAN, f64::NAN));
    }
    Ok((peak, sum / n as f64))
}

/// Name of the summary table.
pub const SUMMARY: &str = "sweep.csv";

fn write_summary(out: &Path, vary: &[Vary], outcomes: &[Outcome]) -> Result<(), String> {
    let mut text = String::from("run");
    for v in vary {
        text += &format!(",{}", v.key);
    }
    text +=
        ",sleeper_gain,crib_gain,peak_tine_force,mean_tine_force,sleeper_rise,steps,wall_seconds\n";
    for (i, o) in outcomes.iter().enumerate() {
        text += &format!("run_{:03}", i + 1);
        let varied = &o.sets[o.sets.len() - vary.len()..];
        for s in varied {
            let value = s.split_once('=').map_or("", |(_, v)| v);
            // a value with commas is quoted so the table keeps its columns
            if value.contains(',') {
                text += &format!(",\"{}\"", value.replace('"', "\"\""));
            } else {
                text += &format!(",{value}");
            }
        }
        for x in [
            o.sleeper_gain,
            o.crib_gain,
            o.peak_tine_force,
            o.mean_tine_force,
            o.sleeper_rise,
        ] {
            text += &format!(",{}", number(x));
        }
        text += &format!(",{},{:.3}\n", o.steps, o.wall_seconds);
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let path = out.join(SUMMARY);
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_top_level_commas_and_combine_first_key_slowest() {
        let v =
            Vary::parse("tamping.squeeze={kind=\"pivot\",pivot_height=0.6},\"parallel\"").unwrap();
        assert_eq!(
            v.values,
            ["{kind=\"pivot\",pivot_height=0.6}", "\"parallel\""]
        );
        let a = Vary::parse("a=1,2").unwrap();
        let b = Vary::parse("b=x,y,z").unwrap();
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], ["a=1", "b=x"]);
        assert_eq!(c[1], ["a=1", "b=y"]);
        assert_eq!(c[5], ["a=2", "b=z"]);
        assert!(Vary::parse("a=1,,2").is_err());
        assert!(Vary::parse("novalues").is_err());
    }

    #[test]
    fn tine_forces_skip_rows_before_the_tines_are_in() {
        let dir = std::env::temp_dir().join(format!("ballast-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("history.csv");
        let text = "step,tine1_fz,tine1_f,tine2_f,sleeper_dz\n0,,,,0\n1,5,3,,0\n2,5,1,8,0\n";
        std::fs::write(&path, text).unwrap();
        let (peak, mean) = tine_forces(&path).unwrap();
        assert_eq!((peak, mean), (8.0, 4.0));
        std::fs::write(&path, "step,tine1_f\n0,\n").unwrap();
        assert!(tine_forces(&path).unwrap().0.is_nan());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
