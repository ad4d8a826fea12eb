//! Project automation, run as `cargo xtask <command>` (see `.cargo/config.toml`).
//!
//! - `regen`: regenerate `dynamics-gen/src/generated/` from the spec.
//! - `check`: fail, writing nothing, if the generated files are stale.
//! - `stats`: print the operation counts of every generated function.
//! - `eval`: read one state as JSON on stdin, print the model's values as JSON.
//! - `bench`: time the generated code against the interpreter, the reference and
//!   Pinocchio (built on first use by `tests/pinocchio/build.sh`; `--no-pinocchio` skips it).
//! - `verify`: check every printed equation against the physics reference, write ERRATA.md
//!   (`--check`: fail if it is stale).

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("regen") => xtask::generate(false),
        Some("check") => xtask::generate(true),
        Some("stats") => xtask::stats(),
        Some("eval") => return xtask::run_test_binary("eval", &[]),
        Some("verify") => return xtask::run_test_binary("verify", &args[1..]),
        Some("bench") => return xtask::bench(args.iter().any(|a| a == "--no-pinocchio")),
        _ => {
            eprintln!(
                "usage: cargo xtask <regen | check | stats | eval | verify | bench>\n\n  regen   regenerate dynamics-gen/src/generated from dynamics-spec/spec\n  check   fail if the generated files are stale (writes nothing)\n  stats   print operation counts per generated function\n  eval    read a state as JSON on stdin, print the model's values as JSON\n  verify  check every printed equation against the physics reference, write ERRATA.md (--check: fail if stale)\n  bench   ns per call of the generated code, the interpreter, the reference and Pinocchio (--no-pinocchio)"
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
