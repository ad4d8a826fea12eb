//! `cargo xtask verify`: checks every printed equation against the physics reference and
//! writes ERRATA.md (`--check`: fail, writing nothing, if ERRATA.md is stale). The logic
//! is `dynamics_tests::verify::run`, where the tests call it.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = dynamics_tests::verify::workspace_root();
    ExitCode::from(dynamics_tests::verify::run(
        &args,
        &root,
        &mut std::io::stderr(),
    ))
}
