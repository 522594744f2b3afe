//! Command handlers of the `ballast` binary that are more than a call.

pub mod check;
pub mod run;

use std::process::ExitCode;

use ballast::scene::examples;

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
