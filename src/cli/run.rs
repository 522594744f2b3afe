//! `ballast run`: a scene from a file or the embedded examples, `--set`
//! overrides, an end, a resume; Ctrl-C saves a checkpoint and exits.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ballast::dem::awake::with_pool_awake;
use ballast::run::estimate::Machine;
use ballast::run::progress::{Bar, Lines};
use ballast::run::{End, Outcome, Progress, RunOptions};
use ballast::scene::LoadedScene;

use super::frames::FrameWriter;
use super::SceneArg;

/// Exit status after Ctrl-C (128 + SIGINT, as shells report it).
const INTERRUPTED: u8 = 130;

/// Arguments of `ballast run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArg,
    /// Output folder (default: the scene's output.dir).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Changes one scene value, KEY.PATH=VALUE (repeatable), e.g. simulation.dt=1e-6.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Ends after this many steps since the start of the simulation.
    #[arg(long, conflicts_with = "time")]
    pub steps: Option<u64>,
    /// Ends at this simulated time, s (default: simulation.duration).
    #[arg(long)]
    pub time: Option<f64>,
    /// Continues from a checkpoint written by an earlier run of the same scene.
    #[arg(long, conflicts_with = "from")]
    pub resume: Option<PathBuf>,
    /// Runs the stages after the one a stage checkpoint (`NN_name.ckpt`) ends;
    /// the scene may change what only those stages use (tamping inputs, tines).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Stops after this stage (default: the last).
    #[arg(long)]
    pub stage: Option<String>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Replaces the results of an earlier run in the output folder.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Prints what the run will cost (wall time of each stage and of the
    /// whole, steps, time step, what dominates) and exits without running.
    #[arg(long)]
    pub estimate: bool,
}

impl RunArgs {
    /// What `ballast` with no arguments runs.
    pub fn default_scene() -> Self {
        RunArgs {
            scene: SceneArg::example(ballast::scene::examples::DEFAULT),
            out: None,
            sets: Vec::new(),
            steps: None,
            time: None,
            resume: None,
            from: None,
            stage: None,
            threads: None,
            // the main job is a demonstration, rerun at will
            overwrite: true,
            estimate: false,
        }
    }
}

/// Runs `ballast run`, printing errors and the summary.
pub fn run(args: &RunArgs) -> ExitCode {
    match run_inner(args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run_inner(args: &RunArgs) -> Result<ExitCode, String> {
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| format!("--threads {n}: {e}"))?;
    }
    let source = args.scene.source()?;
    let loaded = LoadedScene::load(source, &args.sets).map_err(|e| e.to_string())?;
    let end = match (args.steps, args.time) {
        (Some(n), _) => End::Steps(n),
        (None, Some(t)) if t.is_finite() && t >= 0.0 => End::Time(t),
        (None, Some(t)) => return Err(format!("--time {t}: allowed: a simulated time >= 0 s")),
        (None, None) => End::SceneDuration,
    };
    let options = RunOptions {
        out: args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(&loaded.scene.output.dir)),
        end,
        resume: args.resume.clone(),
        from: args.from.clone(),
        stage: args.stage.clone(),
        overwrite: args.overwrite,
    };
    if args.estimate {
        let estimate = ballast::run::estimate_run(&loaded, &options, Machine::cached())
            .map_err(|e| e.to_string())?;
        println!("{estimate}");
        return Ok(ExitCode::SUCCESS);
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| format!("cannot catch Ctrl-C: {e}"))?;
    let mut progress: Box<dyn Progress> = if std::io::stderr().is_terminal() {
        Box::new(Bar::new())
    } else {
        Box::new(Lines::new(Duration::from_secs(5)))
    };
    eprintln!(
        "ballast: {} → {}",
        loaded.source.name,
        options.out.display()
    );
    let every = loaded.scene.output.frames_every;
    let (summary, frames) = if every > 0 {
        let style = loaded.frame_style().map_err(|e| e.to_string())?;
        let folder = options.out.join("frames");
        let mut writer = FrameWriter::new(progress.as_mut(), every, style, folder.clone())?;
        let summary = with_pool_awake(|| ballast::run::run(&loaded, &options, &stop, &mut writer));
        let frames = match writer.problem {
            Some(p) => format!("warning: frames stopped after {}: {p}", writer.written),
            None => format!("frames: {} in {}", writer.written, folder.display()),
        };
        (summary, Some(frames))
    } else {
        (
            with_pool_awake(|| ballast::run::run(&loaded, &options, &stop, progress.as_mut())),
            None,
        )
    };
    let summary = summary.map_err(|e| e.to_string())?;
    if let Some(line) = frames {
        eprintln!("{line}");
    }
    for t in &summary.templates {
        eprintln!("note: {t}");
    }
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    let secs = summary.wall.as_secs_f64();
    let rate = summary.steps_run as f64 / secs.max(1e-9);
    println!(
        "{}: step {} (t = {:.6} s, dt = {:.3e} s), {} bodies ({} spheres), {} steps in {:.2} s ({:.0} steps/s, {:.3} M sphere-steps/s)",
        match summary.outcome {
            Outcome::Finished => "finished",
            Outcome::Interrupted => "interrupted",
        },
        summary.step,
        summary.time,
        summary.dt,
        summary.bodies,
        summary.spheres,
        summary.steps_run,
        secs,
        rate,
        rate * summary.spheres as f64 / 1e6
    );
    let stages: Vec<String> = summary
        .part_seconds
        .iter()
        .map(|(name, s)| format!("{name} {s:.2} s"))
        .collect();
    println!("timers: {}", stages.join(", "));
    for (i, r) in summary.stages.iter().enumerate() {
        println!(
            "stage {} {} ({}): ended by {} at t = {:.6} s (step {}), {:.1} s wall",
            i + 1,
            r.name,
            r.kind,
            r.ended.name(),
            r.end.1,
            r.end.0,
            r.wall_seconds
        );
    }
    println!("checkpoint: {}", summary.checkpoint.display());
    Ok(match summary.outcome {
        Outcome::Finished => ExitCode::SUCCESS,
        Outcome::Interrupted => {
            eprintln!(
                "interrupted: resume with --resume {}",
                summary.checkpoint.display()
            );
            ExitCode::from(INTERRUPTED)
        }
    })
}
