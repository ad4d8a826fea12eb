//! `cargo xtask` (the alias in `.cargo/config.toml`): builds the `xtask` binary, showing
//! cargo's progress only if it has to compile, then runs it with the arguments given.

use std::process::ExitCode;

fn main() -> ExitCode {
    let Ok(me) = std::env::current_exe() else {
        eprintln!("error: cannot find the xtask-launch binary itself");
        return ExitCode::FAILURE;
    };
    // `cargo run` has built us in the profile folder that the xtask binary goes to.
    let Some(dir) = me.parent() else {
        eprintln!("error: {} has no folder", me.display());
        return ExitCode::FAILURE;
    };
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    if let Err(code) = xtask_launch::build(
        &["--package", "xtask", "--bin", "xtask"],
        &[],
        &workspace,
        "building xtask (a first build takes about 1–2 min)…",
    ) {
        return code;
    }
    let xtask = dir.join(format!("xtask{}", std::env::consts::EXE_SUFFIX));
    match std::process::Command::new(&xtask)
        .args(std::env::args_os().skip(1))
        .status()
    {
        Ok(s) => xtask_launch::exit_code(s.code()),
        Err(e) => {
            eprintln!("error: cannot run {}: {e}", xtask.display());
            ExitCode::FAILURE
        }
    }
}
