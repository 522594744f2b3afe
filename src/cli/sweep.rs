//! `ballast sweep`: a parameter study over the tamping inputs (or any scene
//! value), from one saved state, with one summary table.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ballast::sweep::{SweepOptions, Vary, SUMMARY};

use super::SceneArg;

/// Arguments of `ballast sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArg,
    /// State to start every run from, e.g. out/04_load.ckpt (default: fresh runs).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// A key and its values, KEY=V1,V2,... (repeatable; every combination runs).
    #[arg(long = "vary", value_name = "KEY=VALUES", required = true)]
    pub vary: Vec<String>,
    /// Changes one scene value for every run, KEY.PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output folder: run_001, run_002, ... and sweep.csv.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Runs at once (default: one per two cores, at least one).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Prints what each run and the whole sweep will cost, and exits
    /// without running.
    #[arg(long)]
    pub estimate: bool,
}

/// Runs `ballast sweep`.
pub fn run(args: &SweepArgs) -> ExitCode {
    match run_inner(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run_inner(args: &SweepArgs) -> Result<(), String> {
    let source = args.scene.source()?;
    let vary = args
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.unwrap_or((cores / 2).max(1));
    if jobs == 0 {
        return Err("--jobs 0: allowed: at least 1".into());
    }
    let options = SweepOptions {
        source,
        sets: args.sets.clone(),
        vary,
        from: args.from.clone(),
        out: args.out.clone(),
        jobs,
    };
    if args.estimate {
        let machine = ballast::run::estimate::Machine::cached();
        let e = ballast::sweep::estimate(&options, machine)?;
        for (i, (sets, run)) in e.runs.iter().enumerate() {
            let varied = &sets[sets.len() - options.vary.len()..];
            println!(
                "run_{:03} [{}]: {:.0} s likely ({:.0} to {:.0} s)",
                i + 1,
                varied.join(" "),
                run.total.likely,
                run.total.low,
                run.total.high
            );
        }
        println!("{jobs} at once");
        println!("{}", ballast::run::estimate::wall_time(e.total));
        return Ok(());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| format!("cannot catch Ctrl-C: {e}"))?;
    let runs = ballast::sweep::combinations(&options.vary).len();
    eprintln!(
        "ballast sweep: {runs} runs, {jobs} at once → {}",
        options.out.display()
    );
    let outcomes = ballast::sweep::sweep(&options, &stop)?;
    for (i, o) in outcomes.iter().enumerate() {
        println!(
            "run_{:03} [{}]: sleeper {:+.4}, crib {:+.4} solid fraction; tine force peak {:.0} N, mean {:.0} N; sleeper {:+.1} mm; {:.1} s",
            i + 1,
            o.sets[o.sets.len() - options.vary.len()..].join(" "),
            o.sleeper_gain,
            o.crib_gain,
            o.peak_tine_force,
            o.mean_tine_force,
            o.sleeper_rise * 1e3,
            o.wall_seconds
        );
    }
    println!("summary: {}", options.out.join(SUMMARY).display());
    Ok(())
}
