//! Command handlers of the `ballast` binary that are more than a call.

pub mod check;
pub mod frames;
pub mod render;
pub mod render_bench;
pub mod run;
pub mod study;
pub mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use ballast::scene::{examples, SceneSource};

/// The scene a command runs: a TOML file or one of the embedded examples.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArg {
    /// Scene file (TOML).
    #[arg(required_unless_present = "example", conflicts_with = "example")]
    pub scene: Option<PathBuf>,
    /// An embedded example scene instead (`ballast examples` lists them).
    #[arg(long)]
    pub example: Option<String>,
}

impl SceneArg {
    /// The embedded example `name`.
    pub fn example(name: &str) -> Self {
        SceneArg {
            scene: None,
            example: Some(name.to_string()),
        }
    }

    /// Reads the scene's text; a missing file or an unknown example is an
    /// error naming it.
    pub fn source(&self) -> Result<SceneSource, String> {
        match (&self.scene, &self.example) {
            (Some(path), _) => SceneSource::from_file(path),
            (None, Some(name)) => SceneSource::example(name),
            (None, None) => unreachable!("clap requires a scene or --example"),
        }
        .map_err(|e| e.to_string())
    }
}

/// `ballast bench --clumps`: the dense packing of free spheres, then the
/// bed of stones, timed in the same call on the same thread counts, and
/// what a member sphere costs against a free one.
pub fn clump_bench(
    spheres: &ballast::bench::BenchOptions,
    clumps: &ballast::bench::clumps::ClumpBenchOptions,
) -> ExitCode {
    let log = |line: &str| eprintln!("{line}");
    let free = match ballast::bench::run(spheres, log) {
        Ok(report) => report,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let stones = match ballast::bench::clumps::run(clumps, log) {
        Ok(report) => report,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    print!("{free}{stones}");
    for (s, c) in free.timings.iter().zip(&stones.timings) {
        println!(
            "{} thread(s): a member sphere's step costs {:.2} times a free sphere's",
            s.threads,
            s.particle_steps_per_second / c.particle_steps_per_second
        );
    }
    ExitCode::SUCCESS
}

/// `ballast bench --cost`: the cost model's fit, then its held-out scenes.
pub fn cost_bench() -> ExitCode {
    use ballast::bench::cost;
    let log = |line: &str| eprintln!("{line}");
    let fitted = match cost::fit_scenes(log) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    print!("{}", cost::describe(&fitted));
    match cost::held_out_scenes(1, log) {
        Ok(rows) => {
            println!("held-out scenes (the model compiled in, not the fit above): estimated and measured wall time");
            for r in rows {
                println!(
                    "  {:<18} {} thread(s)  {:>8.2} s  {:>8.2} s  ratio {:.2}",
                    r.name,
                    r.threads,
                    r.estimated,
                    r.measured,
                    r.estimated / r.measured
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `ballast examples [NAME]`.
pub fn examples(name: Option<&str>) -> ExitCode {
    match name {
        None => {
            for n in examples::names() {
                println!("{n}");
            }
            ExitCode::SUCCESS
        }
        Some(n) => match examples::scene_text(n) {
            Some(text) => {
                print!("{text}");
                ExitCode::SUCCESS
            }
            None => {
                eprintln!(
                    "error: no example '{n}'; the examples are: {}",
                    examples::names().collect::<Vec<_>>().join(", ")
                );
                ExitCode::FAILURE
            }
        },
    }
}

/// `ballast stones`: writes the seeded stone library and prints its summary.
pub fn stones(seed: u64, count: usize, out: &std::path::Path) -> ExitCode {
    let stones = match ballast::stones::generate(seed, count) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: a generated stone is not a solid ({e}); this is a bug");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = ballast::stones::write_library(out, seed, &stones) {
        eprintln!("error: cannot write {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    for s in &stones {
        let sh = &s.shape;
        println!(
            "{}  sieve {:5.1} mm  L×I×S {:5.1}×{:5.1}×{:5.1} mm  I/L {:.2}  S/I {:.2}  sphericity {:.2}",
            s.file,
            sh.sieve_size,
            sh.long,
            sh.intermediate,
            sh.short,
            sh.elongation(),
            sh.flatness(),
            sh.sphericity
        );
    }
    println!("{} stones written to {}", stones.len(), out.display());
    ExitCode::SUCCESS
}

/// `ballast tines`: writes the standard tine designs, or one design of the
/// given dimensions, as STL (mm) into `out`, and lists them in `index.toml`.
pub fn tines(
    out: &std::path::Path,
    custom: Option<(String, ballast::tamping::tine::TineDesign)>,
) -> ExitCode {
    use ballast::tamping::tine;
    let designs: Vec<(String, tine::TineDesign, String)> = match custom {
        Some((name, d)) => vec![(name, d, "custom design".to_string())],
        None => tine::standard()
            .into_iter()
            .map(|(n, d, what)| (n.to_string(), d, what.to_string()))
            .collect(),
    };
    if let Err(e) = std::fs::create_dir_all(out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    for (name, d, what) in &designs {
        if let Err(e) = d.check() {
            eprintln!("error: tine {name}: {e}");
            return ExitCode::FAILURE;
        }
        let path = out.join(format!("{name}.stl"));
        if let Err(e) = std::fs::write(&path, d.stl_bytes()) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        let index = out.join(format!("{name}.toml"));
        if let Err(e) = std::fs::write(&index, tine::describe(name, d, what)) {
            eprintln!("error: cannot write {}: {e}", index.display());
            return ExitCode::FAILURE;
        }
        println!(
            "{}: {what} (blade_height = {} m)",
            path.display(),
            d.blade_height
        );
    }
    ExitCode::SUCCESS
}
