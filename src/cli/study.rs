//! `ballast study`: fixed experiments with a report.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ballast::run::estimate::{duration, Machine};
use ballast::run::progress::Lines;
use ballast::scene::SceneSource;
use ballast::study::fidelity::{self, FidelityStudy};
use ballast::study::ShapeStudy;

/// The studies.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum Study {
    /// The thesis' shape study (chapter 4): four gradations settled,
    /// compacted under 25 kg with friction 0, and penetrated by a tine
    /// twisting at 45 Hz; writes report.md, CSV tables and PNG charts.
    Shapes {
        /// Share of the thesis' 4300 particles per gradation, (0, 1]; lengths
        /// scale with its cube root.
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
        /// Output folder.
        #[arg(long, default_value = "study_shapes")]
        out: PathBuf,
        /// Only these gradations (comma separated): identical_spheres,
        /// assorted_spheres, identical_irregular, assorted_irregular.
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Continues a study that was cut off (Ctrl-C, a crash) in --out:
        /// finished stages are kept, the one cut off goes on from its last
        /// checkpoint, bitwise as if it had not stopped.
        #[arg(long)]
        resume: bool,
        /// Only writes the report of the stages finished in --out and runs
        /// nothing: reads a study while it still runs, or after it stopped.
        #[arg(long, conflicts_with = "resume")]
        report: bool,
        /// Prints what the study will cost and runs nothing.
        #[arg(long, conflicts_with_all = ["resume", "report"])]
        estimate: bool,
    },
    /// What accuracy costs in time: a ladder of cheaper levels of a tamping
    /// scene (stone shape, Young's modulus, time step, contact law, skin),
    /// each run through all stages, against the reference and its
    /// seed-to-seed scatter; writes report.md, fidelity.csv and PNG charts.
    Fidelity {
        /// The reference tamping scene (its last stage of kind "tamp");
        /// default: the embedded half_track_stones.
        scene: Option<PathBuf>,
        /// Share of the reference's stones, (0, 1]; they grow by its inverse
        /// cube root, so the bed keeps its depth.
        #[arg(long, default_value_t = 1.0)]
        scale: f64,
        /// Only these levels (comma separated; the reference always runs):
        /// spheres, spheres_rolling, clumps_3, clumps_5, clumps_8, clumps_16,
        /// e_0.3, e_0.1, e_0.01, dt_0.1, dt_0.4, dt_0.7, dt_1, linear,
        /// skin_0.5, skin_2, or several of different kinds together joined
        /// by + (clumps_8+e_0.1).
        #[arg(long, value_delimiter = ',')]
        levels: Vec<String>,
        /// Fills of the reference, for its scatter.
        #[arg(long, default_value_t = 3)]
        seeds: usize,
        /// Output folder.
        #[arg(long, default_value = "study_fidelity")]
        out: PathBuf,
        /// Continues a study that was cut off in --out.
        #[arg(long)]
        resume: bool,
        /// Only writes the report of the runs finished in --out.
        #[arg(long, conflicts_with = "resume")]
        report: bool,
        /// Prints what the study will cost and runs nothing.
        #[arg(long, conflicts_with_all = ["resume", "report"])]
        estimate: bool,
        /// Times every finished run's stages again (a sample of steps each,
        /// from the states they saved), all in this one call, and writes the
        /// report with speed-ups of these samples: on a quiet machine, with
        /// the study itself paused, when its runs shared the machine.
        #[arg(long, conflicts_with_all = ["resume", "report", "estimate"])]
        retime: bool,
    },
}

/// Runs `ballast study ...`.
pub fn run(study: &Study) -> ExitCode {
    let done = match study {
        Study::Shapes { .. } => shapes(study),
        Study::Fidelity { .. } => fidelity(study),
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// A stop flag that Ctrl-C sets, and a study's progress lines.
fn stop_and_progress() -> Result<(Arc<AtomicBool>, Lines), String> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| format!("cannot catch Ctrl-C: {e}"))?;
    Ok((stop, Lines::new(Duration::from_secs(30))))
}

fn fidelity(study: &Study) -> Result<(), String> {
    let Study::Fidelity {
        scene,
        scale,
        levels,
        seeds,
        out,
        resume,
        report,
        estimate,
        retime,
    } = study
    else {
        unreachable!("called for the fidelity study")
    };
    let source = match scene {
        Some(path) => SceneSource::from_file(path),
        None => SceneSource::example(fidelity::DEFAULT_SCENE),
    }
    .map_err(|e| e.to_string())?;
    let options = FidelityStudy {
        source,
        scale: *scale,
        levels: levels.clone(),
        seeds: *seeds,
        out: out.clone(),
        resume: *resume,
        report_only: *report,
    };
    if *estimate {
        let e = fidelity::estimate(&options, Machine::cached())?;
        for (name, run) in &e.runs {
            match run {
                Ok(r) => println!("{name}: {}", duration(r.total.likely)),
                Err(why) => println!("{name}: no estimate: {why}"),
            }
        }
        println!(
            "estimated wall time: {:.0} s ({} likely, {} to {})",
            e.total.likely,
            duration(e.total.likely),
            duration(e.total.low),
            duration(e.total.high)
        );
        return Ok(());
    }
    let (stop, mut progress) = stop_and_progress()?;
    if *retime {
        let (timed, results) = fidelity::retimed(&options, &stop)?;
        let finished = results.iter().filter(|r| r.finished().is_some()).count();
        println!("timed {timed} of {finished} finished runs again");
        println!("report: {}", out.join("report.md").display());
        return Ok(());
    }
    let results = fidelity::fidelity(&options, &stop, &mut progress)?;
    let done = results.iter().filter(|r| r.finished().is_some()).count();
    println!("{done} of {} runs finished", results.len());
    println!("report: {}", out.join("report.md").display());
    Ok(())
}

fn shapes(study: &Study) -> Result<(), String> {
    let Study::Shapes {
        scale,
        out,
        only,
        resume,
        report,
        estimate,
    } = study
    else {
        unreachable!("called for the shape study")
    };
    let options = ShapeStudy {
        out: out.clone(),
        scale: *scale,
        only: only.clone(),
        resume: *resume,
        report_only: *report,
    };
    if *estimate {
        let gradations = ballast::study::estimate_shapes(&options, Machine::cached())?;
        let total: f64 = gradations.iter().map(|(_, e)| e.total.likely).sum();
        for (name, e) in &gradations {
            println!("{name}:\n{e}");
        }
        println!(
            "estimated wall time: {total:.0} s ({} likely)",
            duration(total)
        );
        return Ok(());
    }
    let (stop, mut progress) = stop_and_progress()?;
    let results = ballast::study::shapes(&options, &stop, &mut progress)?;
    for r in &results {
        let compacted = r.compacted.as_ref();
        let walls: Vec<String> = r
            .stages
            .iter()
            .map(|s| format!("{:.0}", s.wall_seconds))
            .collect();
        println!(
            "{}: solid fraction {:.2} % → {}, coordination {:.2} → {}, wall time {} s",
            r.run.gradation.name,
            100.0 * r.settled.solid.stone,
            compacted.map_or("—".into(), |c| format!("{:.2} %", 100.0 * c.solid.stone)),
            r.settled.coordination,
            compacted.map_or("—".into(), |c| format!("{:.2}", c.coordination)),
            walls.join(" / ")
        );
    }
    println!("report: {}", out.join("report.md").display());
    Ok(())
}
