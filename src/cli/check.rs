//! `ballast check SCENE… --baseline DIR [--bless]`: regression runs against
//! stored baselines; exit status 0 when every scene matches.

use std::path::PathBuf;
use std::process::ExitCode;

use ballast::check::{check, CheckOptions, SceneRef, Verdict};

/// Arguments of `ballast check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// Scene files, or `example:NAME` for an embedded example.
    #[arg(required = true)]
    pub scenes: Vec<String>,
    /// Folder with one baseline folder per scene.
    #[arg(long)]
    pub baseline: PathBuf,
    /// Writes or refreshes the baselines instead of comparing.
    #[arg(long)]
    pub bless: bool,
    /// Steps to run when blessing (default: the existing baseline's).
    #[arg(long, requires = "bless")]
    pub steps: Option<u64>,
    /// Changes a scene value when blessing, KEY.PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "bless")]
    pub sets: Vec<String>,
    /// Stops at this step, saves a checkpoint and resumes from it before comparing.
    #[arg(long)]
    pub resume_at: Option<u64>,
    /// Worker threads; results must not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Runs `ballast check`.
pub fn run(args: &CheckArgs) -> ExitCode {
    if let Some(n) = args.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: --threads {n}: {e}");
            return ExitCode::FAILURE;
        }
    }
    let options = CheckOptions {
        baselines: args.baseline.clone(),
        bless: args.bless,
        steps: args.steps,
        sets: args.sets.clone(),
        resume_at: args.resume_at,
    };
    let (mut passed, mut failed) = (0, 0);
    for spelled in &args.scenes {
        let scene = SceneRef::parse(spelled);
        match check(&scene, &options) {
            Ok(Verdict::Passed { files }) => {
                passed += 1;
                println!("{spelled}: ok ({} match the baseline)", files.join(", "));
            }
            Ok(Verdict::Blessed(dir)) => {
                passed += 1;
                println!("{spelled}: blessed into {}", dir.display());
            }
            Ok(Verdict::Failed(reports)) => {
                failed += 1;
                println!("{spelled}: DIFFERS");
                for r in reports {
                    println!("  {}", r.replace('\n', "\n  "));
                }
            }
            Err(e) => {
                failed += 1;
                println!("{spelled}: ERROR");
                eprintln!("error: {spelled}: {e}");
            }
        }
    }
    println!("{passed} passed, {failed} failed");
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
