//! `ballast check`: runs scenes headless and compares every output with a
//! stored baseline (bitwise unless the baseline's manifest declares a column
//! tolerance), or blesses a new baseline.
//!
//! A baseline is a folder `BASELINES/NAME/` with `manifest.toml` (scene,
//! scene hash, program version, date, steps, `--set` values, tolerances) and
//! the outputs: `history.csv`, `trajectory.csv` when the scene writes it, and
//! `final_state.csv` (the final checkpoint's bodies, in trajectory columns).

pub mod compare;
pub mod manifest;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use thiserror::Error;

use crate::run::checkpoint;
use crate::run::outputs::{trajectory_rows, TRAJECTORY_COLUMNS};
use crate::run::progress::Silent;
use crate::run::{End, RunError, RunOptions, CHECKPOINT};
use crate::scene::{LoadedScene, SceneError, SceneSource};
use compare::{compare, TableDiff};
pub use manifest::Manifest;

/// Files a baseline may hold, in the order they are compared.
pub const OUTPUTS: [&str; 3] = ["history.csv", "trajectory.csv", "final_state.csv"];

/// A scene named on the command line: a file, or `example:NAME`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SceneRef {
    /// A scene file.
    File(PathBuf),
    /// An embedded example.
    Example(String),
}

impl SceneRef {
    /// Reads `example:NAME` as an example, anything else as a path.
    pub fn parse(text: &str) -> Self {
        match text.strip_prefix("example:") {
            Some(name) => SceneRef::Example(name.to_string()),
            None => SceneRef::File(PathBuf::from(text)),
        }
    }

    /// Baseline folder name: the example name or the file stem.
    pub fn name(&self) -> String {
        match self {
            SceneRef::Example(n) => n.clone(),
            SceneRef::File(p) => p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into()),
        }
    }

    fn source(&self) -> Result<SceneSource, SceneError> {
        match self {
            SceneRef::File(p) => SceneSource::from_file(p),
            SceneRef::Example(n) => SceneSource::example(n),
        }
    }

    fn spelled(&self) -> String {
        match self {
            SceneRef::File(p) => p.display().to_string(),
            SceneRef::Example(n) => format!("example:{n}"),
        }
    }
}

/// How to check.
#[derive(Debug, Clone, Default)]
pub struct CheckOptions {
    /// Folder holding one baseline folder per scene.
    pub baselines: PathBuf,
    /// Write (or refresh) baselines instead of comparing.
    pub bless: bool,
    /// Steps to run when blessing (default: the old baseline's).
    pub steps: Option<u64>,
    /// `--set` values when blessing (default: the old baseline's).
    pub sets: Vec<String>,
    /// Stop at this step, save, and resume from the checkpoint (checks resume).
    pub resume_at: Option<u64>,
}

/// What checking one scene found.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every output matches.
    Passed {
        /// Files compared.
        files: Vec<String>,
    },
    /// Something differs: one report per problem.
    Failed(Vec<String>),
    /// A baseline was written.
    Blessed(PathBuf),
}

/// Why a scene could not be checked at all.
#[derive(Debug, Error)]
pub enum CheckError {
    /// No baseline for this scene.
    #[error("no baseline at {0} (make one with --bless)")]
    MissingBaseline(PathBuf),
    /// The manifest is unreadable or invalid.
    #[error("{path}: {message}")]
    Manifest {
        /// Manifest file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A new baseline needs a step count.
    #[error("{0}: a new baseline needs --steps N")]
    NoSteps(String),
    /// The scene is invalid.
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// The run failed.
    #[error("{0}")]
    Run(#[from] RunError),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckError + '_ {
    move |source| CheckError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Checks (or blesses) one scene.
pub fn check(scene: &SceneRef, options: &CheckOptions) -> Result<Verdict, CheckError> {
    let dir = options.baselines.join(scene.name());
    let manifest_path = dir.join(manifest::FILE);
    let old = if manifest_path.exists() {
        Some(Manifest::read(&manifest_path)?)
    } else if options.bless {
        None
    } else {
        return Err(CheckError::MissingBaseline(dir));
    };
    let sets = match (&old, options.bless && !options.sets.is_empty()) {
        (Some(m), false) => m.sets.clone(),
        _ => options.sets.clone(),
    };
    let steps = match (options.bless.then_some(options.steps).flatten(), &old) {
        (Some(n), _) => n,
        (None, Some(m)) => m.steps,
        (None, None) => return Err(CheckError::NoSteps(scene.spelled())),
    };
    let loaded = LoadedScene::load(scene.source()?, &sets)?;
    let hash = manifest::scene_hash(&loaded);
    let work = tempfile::tempdir().map_err(io(&std::env::temp_dir()))?;
    let produced = run_outputs(&loaded, work.path(), steps, options.resume_at)?;

    if options.bless {
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        for file in OUTPUTS {
            let target = dir.join(file);
            if produced.iter().any(|p| p == file) {
                std::fs::copy(work.path().join(file), &target).map_err(io(&target))?;
            } else if target.exists() {
                std::fs::remove_file(&target).map_err(io(&target))?;
            }
        }
        let manifest = Manifest::new(
            scene.spelled(),
            hash,
            steps,
            sets,
            old.map(|m| m.tolerances).unwrap_or_default(),
        );
        manifest.write(&manifest_path)?;
        return Ok(Verdict::Blessed(dir));
    }

    let manifest = old.expect("checked above");
    let mut reports = Vec::new();
    if manifest.scene_hash != hash {
        reports.push(format!(
            "the scene changed since the baseline was blessed (hash {} then, {hash} now); fix it or --bless again",
            manifest.scene_hash
        ));
    }
    let mut files = Vec::new();
    for file in OUTPUTS {
        let (base, now) = (dir.join(file), work.path().join(file));
        match (base.exists(), produced.iter().any(|p| p == file)) {
            (false, false) => continue,
            (true, false) => reports.push(format!("{file}: in the baseline but not written now")),
            (false, true) => reports.push(format!("{file}: written now but not in the baseline")),
            (true, true) => {
                let b = std::fs::read_to_string(&base).map_err(io(&base))?;
                let n = std::fs::read_to_string(&now).map_err(io(&now))?;
                let tolerances = manifest.tolerances.get(file).cloned().unwrap_or_default();
                match compare(&b, &n, &tolerances) {
                    TableDiff::Same => files.push(file.to_string()),
                    diff => reports.push(diff.report(file)),
                }
            }
        }
    }
    Ok(if reports.is_empty() {
        Verdict::Passed { files }
    } else {
        Verdict::Failed(reports)
    })
}

/// Runs `steps` steps into `out` (through a checkpoint at `resume_at` if
/// given) and writes `final_state.csv`; returns the output files written.
fn run_outputs(
    loaded: &LoadedScene,
    out: &Path,
    steps: u64,
    resume_at: Option<u64>,
) -> Result<Vec<String>, CheckError> {
    let stop = AtomicBool::new(false);
    let mut options = RunOptions {
        out: out.to_path_buf(),
        end: End::Steps(steps),
        resume: None,
        from: None,
        stage: None,
        overwrite: true,
    };
    if let Some(k) = resume_at.filter(|&k| k < steps) {
        let first = RunOptions {
            end: End::Steps(k),
            ..options.clone()
        };
        crate::run::run(loaded, &first, &stop, &mut Silent)?;
        options.resume = Some(out.join(CHECKPOINT));
        options.overwrite = false;
    }
    crate::run::run(loaded, &options, &stop, &mut Silent)?;
    let ckpt = checkpoint::read(&out.join(CHECKPOINT)).map_err(RunError::from)?;
    let mut state = TRAJECTORY_COLUMNS.join(",");
    state.push('\n');
    for row in trajectory_rows(&ckpt.world) {
        state.push_str(&row);
        state.push('\n');
    }
    let path = out.join("final_state.csv");
    std::fs::write(&path, state).map_err(io(&path))?;
    Ok(OUTPUTS
        .iter()
        .filter(|f| out.join(f).exists())
        .map(|f| f.to_string())
        .collect())
}
