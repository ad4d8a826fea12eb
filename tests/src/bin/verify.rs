//! `cargo xtask verify`: checks every printed equation against the physics reference and
//! writes ERRATA.md (`--check`: fail, writing nothing, if ERRATA.md is stale).

use std::process::ExitCode;

fn main() -> ExitCode {
    let check = std::env::args().any(|a| a == "--check");
    let spec = match dynamics_spec::load_appendix() {
        Ok(s) => s,
        Err(d) => {
            eprintln!("{d}");
            return ExitCode::FAILURE;
        }
    };
    let report = dynamics_tests::verify::verify(&spec);
    let text = dynamics_tests::verify::markdown(&report);
    let path = dynamics_tests::verify::errata_path();
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    let wrong = report
        .rows
        .iter()
        .filter(|r| r.verdict == dynamics_tests::verify::Verdict::Wrong)
        .count();
    if current == text {
        eprintln!("ERRATA.md is up to date");
    } else if check {
        eprintln!("ERRATA.md is stale: run `cargo xtask verify` and commit the result");
        return ExitCode::FAILURE;
    } else if let Err(e) = std::fs::write(&path, &text) {
        eprintln!("cannot write {}: {e}", path.display());
        return ExitCode::FAILURE;
    } else {
        eprintln!("updated ERRATA.md");
    }
    if wrong > 0 {
        eprintln!("{wrong} printed equations still disagree with the reference (see ERRATA.md)");
    }
    ExitCode::SUCCESS
}
