//! Project automation, run as `cargo xtask <command>` (see `.cargo/config.toml`);
//! `cargo xtask --help` lists the commands, [`xtask::cli`] parses them.
//!
//! - `regen`: regenerate `dynamics-gen/src/generated/` from the spec.
//! - `check`: fail, writing nothing, if the generated files are stale.
//! - `stats`: print the operation counts of every generated function.
//! - `eval`: read one state as JSON on stdin, print the model's values as JSON.
//! - `bench`: time the generated code against the interpreter, the reference and the
//!   peers (built on first use, tests/peers/README.md; `--no-peers` skips them all).
//! - `verify`: check every printed equation against the physics reference, write ERRATA.md
//!   (`--check`: fail if it is stale).
//! - `specialise`: the functions with parameters, specialised to a parameter file
//!   (`--params FILE --out DIR`).
//! - `identify`: identify the parameters from a CSV file of measured samples (runs the
//!   `identify` binary of the identification crate).
//! - `fuzz`: feed mutated spec files and random token streams to the spec loader
//!   (`--count N`, `--seed S`).

use std::io::Write as _;
use std::process::ExitCode;
use xtask::cli::Command;

/// The generator's many small, short-lived DAG nodes allocate faster with mimalloc than with
/// the system allocator (regen about 10 % faster on two cores).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = match xtask::cli::parse(&args) {
        Ok(c) => c,
        Err(e) => {
            eprint!("{e}");
            return ExitCode::from(2);
        }
    };
    let result = match command {
        Command::Help(text) => {
            // A closed pipe (`| head`) ends the help quietly.
            let _ = write!(std::io::stdout(), "{text}");
            return ExitCode::SUCCESS;
        }
        Command::Regen => xtask::generate(false),
        Command::Check => xtask::generate(true),
        Command::Stats => xtask::stats(),
        Command::Eval => return xtask::run_test_binary("eval", &[]),
        // Only flags the parser knows reach the binary, which would ignore any other.
        Command::Verify { check } => {
            let flags = if check {
                vec!["--check".to_string()]
            } else {
                vec![]
            };
            return xtask::run_test_binary("verify", &flags);
        }
        Command::Bench {
            no_pinocchio,
            no_casadi,
            no_dynibo,
        } => return xtask::bench(no_pinocchio, no_casadi, no_dynibo),
        Command::Fuzz { count, seed } => xtask::fuzz::fuzz(count, seed),
        Command::Specialise { params, out } => xtask::specialise(&params, &out),
        Command::Identify(args) => return xtask::identify(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
