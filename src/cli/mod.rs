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
