//! The `ballast` command line.

mod app;
mod cli;
mod render;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "ballast",
    version,
    about = "Discrete element simulation of railway ballast tamping"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Opens the desktop app on a scene file or a checkpoint (default: the
    /// embedded example scene); what `ballast` with no command does where
    /// there is a display.
    App {
        /// Scene file (TOML) or checkpoint.
        scene: Option<PathBuf>,
    },
    /// Runs a scene headless: outputs, checkpoints, progress, a summary.
    Run(cli::run::RunArgs),
    /// Runs a scene once per combination of the values varied (from a saved
    /// stage, typically the loaded state before tamping) and tabulates them.
    Sweep(cli::sweep::SweepArgs),
    /// Runs a fixed study of several scenes and writes its report.
    #[command(subcommand)]
    Study(cli::study::Study),
    /// Draws a checkpoint or a scene's initial state into a PNG, headless.
    Render(cli::render::RenderArgs),
    /// Checks scenes against stored baselines (bitwise unless tolerated), or blesses them.
    Check(cli::check::CheckArgs),
    /// Generates the stone library (STL files and index.toml), seeded.
    Stones {
        /// Seed of the library.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of stones.
        #[arg(long, default_value_t = 24)]
        count: usize,
        /// Output folder.
        #[arg(long, default_value = "assets/stones")]
        out: PathBuf,
    },
    /// Writes the standard tine designs (flat, wide, slanted) as STL, or one
    /// design of the dimensions given (all six, in metres and degrees).
    Tines {
        /// Output folder.
        #[arg(long, default_value = "tines")]
        out: PathBuf,
        /// Name of a custom design (then every dimension is required).
        #[arg(long, requires_all = ["blade_width", "blade_height", "thickness", "slant", "shaft_length", "shaft_section"])]
        name: Option<String>,
        /// Blade width across the sleeper, m.
        #[arg(long)]
        blade_width: Option<f64>,
        /// Blade height from tip to top edge, m.
        #[arg(long)]
        blade_height: Option<f64>,
        /// Blade thickness along the squeeze, m.
        #[arg(long)]
        thickness: Option<f64>,
        /// Slant of the blade underside, degrees.
        #[arg(long)]
        slant: Option<f64>,
        /// Shaft length above the blade, m.
        #[arg(long)]
        shaft_length: Option<f64>,
        /// Side of the square shaft, m.
        #[arg(long)]
        shaft_section: Option<f64>,
    },
    /// Lists the embedded example scenes, or prints one (to copy and edit).
    Examples {
        /// Example to print.
        name: Option<String>,
    },
    /// Times the engine on the dense-packing benchmark (10 000 spheres).
    Bench {
        /// Settling steps before timing.
        #[arg(long, default_value_t = 200_000)]
        settle_steps: u64,
        /// Timed steps per repeat.
        #[arg(long, default_value_t = 10_000)]
        timed_steps: u64,
        /// Repeats per thread count (the median is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Thread counts to time, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Writes the initial state as a LIGGGHTS data file and exits.
        #[arg(long)]
        export_lammps: Option<PathBuf>,
        /// Times each effect on a small settled packing instead.
        #[arg(long)]
        effects: bool,
        /// Fits the cost model of `--estimate` on its fit scenes (one thread,
        /// a few seconds each), then runs its held-out scenes to their end
        /// and sets their estimates beside their wall times.
        #[arg(long, conflicts_with_all = ["effects", "render", "export_lammps", "settled"])]
        cost: bool,
        /// Times the renderer on the packing instead (1280×720 off-screen
        /// frames after --settle-steps; try --settle-steps 20000), then on
        /// 4300 stones as surfaces and as member spheres.
        #[arg(long, conflicts_with = "effects")]
        render: bool,
        /// Checkpoint of the settled packing: read when it exists, written
        /// after settling when it does not (repeated timings skip the settle).
        #[arg(long, conflicts_with_all = ["effects", "render", "export_lammps"])]
        settled: Option<PathBuf>,
        /// Copies of the periodic cell along x and along y (1 to 8): the
        /// same bed, tiles² times the spheres. Comparing the memory with
        /// --tiles 1 gives what each added sphere costs.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=8),
              conflicts_with_all = ["effects", "render", "export_lammps"])]
        tiles: u8,
        /// Times the bed of irregular stones too (the first stage of
        /// half_track_stones: 470 clumps, 17 030 member spheres) after the
        /// packing of free spheres, in the same call on the same threads,
        /// and says what a member sphere costs against a free one.
        #[arg(long, conflicts_with_all = ["effects", "render", "export_lammps", "cost"])]
        clumps: bool,
        /// Checkpoint of the settled bed of stones, as --settled is of the packing.
        #[arg(long, requires = "clumps")]
        settled_clumps: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    ballast::allocator::fix_large_block_threshold();
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Run(args)) => cli::run::run(&args),
        Some(Command::Check(args)) => cli::check::run(&args),
        Some(Command::Render(args)) => cli::render::run(&args),
        Some(Command::Sweep(args)) => cli::sweep::run(&args),
        Some(Command::Study(study)) => cli::study::run(&study),
        Some(Command::Examples { name }) => cli::examples(name.as_deref()),
        Some(Command::Stones { seed, count, out }) => cli::stones(seed, count, &out),
        Some(Command::Tines {
            out,
            name,
            blade_width,
            blade_height,
            thickness,
            slant,
            shaft_length,
            shaft_section,
        }) => {
            let custom = name.map(|n| {
                let d = ballast::tamping::tine::TineDesign {
                    blade_width: blade_width.unwrap_or_default(),
                    blade_height: blade_height.unwrap_or_default(),
                    thickness: thickness.unwrap_or_default(),
                    slant: slant.unwrap_or_default(),
                    shaft_length: shaft_length.unwrap_or_default(),
                    shaft_section: shaft_section.unwrap_or_default(),
                };
                (n, d)
            });
            cli::tines(&out, custom)
        }
        Some(Command::Bench {
            settle_steps,
            timed_steps,
            repeats,
            threads,
            export_lammps,
            effects,
            cost,
            render,
            settled,
            tiles,
            clumps,
            settled_clumps,
        }) => {
            if cost {
                return cli::cost_bench();
            }
            if render {
                return cli::render_bench::run(settle_steps, repeats);
            }
            if effects {
                return match ballast::bench::effect_costs(timed_steps, repeats, |line| {
                    eprintln!("{line}")
                }) {
                    Ok(costs) => {
                        println!("cost of each effect alone (1728 settled spheres, {timed_steps} steps, median of {repeats}):");
                        let base = costs[0].seconds;
                        for c in costs {
                            println!(
                                "  {:<46} {:>8.2} µs  {:>+7.1} % of the baseline step  {:>7.3} M particle-steps/s",
                                c.name,
                                c.seconds * 1e6,
                                100.0 * (c.seconds - base) / base,
                                c.rate / 1e6
                            );
                        }
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                };
            }
            if let Some(path) = export_lammps {
                return match ballast::bench::write_lammps_data(&path, 1) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => {
                        eprintln!("error: cannot write {}: {e}", path.display());
                        ExitCode::FAILURE
                    }
                };
            }
            let spheres = ballast::bench::BenchOptions {
                settle_steps,
                timed_steps,
                repeats,
                threads: threads.clone(),
                settled,
                tiles: tiles.into(),
                ..Default::default()
            };
            if clumps {
                let stones = ballast::bench::clumps::ClumpBenchOptions {
                    timed_steps,
                    repeats,
                    threads,
                    settled: settled_clumps,
                    sets: Vec::new(),
                };
                return cli::clump_bench(&spheres, &stones);
            }
            bench(&spheres)
        }
        Some(Command::App { scene }) => app::run(scene),
        None if app::has_display() => app::run(None),
        None => {
            eprintln!(
                "ballast: no display, so no app; running the example scene '{}' headless into out/ (see --help)",
                ballast::scene::examples::DEFAULT
            );
            cli::run::run(&cli::run::RunArgs::default_scene())
        }
    }
}

/// Runs the benchmark, progress on stderr, the report on stdout.
fn bench(opts: &ballast::bench::BenchOptions) -> ExitCode {
    match ballast::bench::run(opts, |line| eprintln!("{line}")) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
