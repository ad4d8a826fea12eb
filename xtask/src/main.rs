//! Project automation, run as `cargo xtask <command>` (see `.cargo/config.toml`).
//!
//! - `regen`: regenerate `dynamics-gen/src/generated/` from the spec.
//! - `check`: fail, writing nothing, if the generated files are stale.
//! - `stats`: print the operation counts of every generated function.
//! - `eval`: read one state as JSON on stdin, print the model's values as JSON.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("regen") => xtask::generate(false),
        Some("check") => xtask::generate(true),
        Some("stats") => xtask::stats(),
        Some("eval") => return xtask::eval(),
        _ => {
            eprintln!(
                "usage: cargo xtask <regen | check | stats | eval>\n\n  regen  regenerate dynamics-gen/src/generated from dynamics-spec/spec\n  check  fail if the generated files are stale (writes nothing)\n  stats  print operation counts per generated function\n  eval   read a state as JSON on stdin, print the model's values as JSON"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
