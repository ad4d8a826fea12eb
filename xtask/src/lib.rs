//! The commands behind `cargo xtask`, as a library so that tests can call them.

pub mod cli;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The workspace root (the parent of this crate's folder).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn load_spec() -> Result<dynamics_spec::Spec, String> {
    dynamics_spec::load_appendix().map_err(|d| d.to_string())
}

/// Regenerates the generated files, or with `check` compares them and fails if any is
/// stale, writing nothing (the rust-analyzer `ensure_file_contents` pattern).
pub fn generate(check: bool) -> Result<(), String> {
    let spec = load_spec()?;
    let (files, _) = codegen::generate(&spec)?;
    let root = workspace_root();
    let mut stale = Vec::new();
    for f in &files {
        let path = root.join(&f.path);
        let current = std::fs::read_to_string(&path)
            .ok()
            .map(|s| s.replace("\r\n", "\n"));
        if current.as_deref() == Some(f.contents.as_str()) {
            continue;
        }
        if check {
            stale.push(f.path.clone());
        } else {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            std::fs::write(&path, &f.contents)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            eprintln!("updated {}", f.path);
        }
    }
    // A generated file that the spec no longer produces is stale too.
    let dir = root.join(codegen::GENERATED_DIR);
    if let Ok(entries) = std::fs::read_dir(&dir) {
        let mut extra: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let rel = format!(
                    "{}/{}",
                    codegen::GENERATED_DIR,
                    p.file_name()
                        .map(|n| n.to_string_lossy())
                        .unwrap_or_default()
                );
                !files.iter().any(|f| f.path == rel)
            })
            .collect();
        extra.sort();
        for p in extra {
            if check {
                stale.push(format!("{} (no longer generated)", p.display()));
            } else {
                std::fs::remove_file(&p)
                    .map_err(|e| format!("cannot remove {}: {e}", p.display()))?;
                eprintln!("removed {}", p.display());
            }
        }
    }
    if stale.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "generated files are stale:\n  {}\nrun `cargo xtask regen` and commit the result",
            stale.join("\n  ")
        ))
    }
}

/// Prints the operation-count table.
pub fn stats() -> Result<(), String> {
    let spec = load_spec()?;
    let (_, stats) = codegen::generate(&spec)?;
    // A closed pipe (`| head`) ends the output quietly.
    use std::io::Write as _;
    let _ = write!(std::io::stdout(), "{}", codegen::stats_table(&stats));
    Ok(())
}

/// Runs a binary of the test crate, which links the generated code and the physics
/// reference. It is a separate binary so that xtask itself never depends on generated code
/// (a broken generated file must not stop `cargo xtask regen` from building).
pub fn run_test_binary(name: &str, args: &[String]) -> ExitCode {
    run_bin(name, args, &[])
}

/// Builds the binary NAME of the test crate in release (cargo's progress on stderr, and
/// only when it compiles), then `cargo run --quiet --release … --bin NAME -- ARGS` with
/// extra environment. Stdout is the binary's alone: `eval` prints its JSON there.
fn run_bin(name: &str, args: &[String], env: &[(&str, std::ffi::OsString)]) -> ExitCode {
    let target = ["--release", "--package", "dynamics-tests", "--bin", name];
    let note = format!("building the {name} binary (release; a first build takes about 1–2 min)…");
    if let Err(code) = xtask_launch::build(&target, env, &workspace_root(), &note) {
        return code;
    }
    let status = std::process::Command::new(xtask_launch::cargo())
        .args(["run", "--quiet"])
        .args(target)
        .arg("--")
        .args(args)
        .envs(env.iter().map(|(k, v)| (*k, v)))
        .current_dir(workspace_root())
        .status();
    match status {
        Ok(s) => xtask_launch::exit_code(s.code()),
        Err(e) => {
            eprintln!("cannot run the {name} binary: {e}");
            ExitCode::from(1)
        }
    }
}

/// `cargo xtask bench`: builds the Pinocchio comparison (a throwaway venv with the `pin`
/// wheels, header-only C++ build; about 90 s the first time) unless `no_pinocchio`, then
/// runs the benchmark binary, which times everything in one run and prints one table.
pub fn bench(no_pinocchio: bool) -> ExitCode {
    let mut args = Vec::new();
    if !no_pinocchio {
        let script = workspace_root().join("tests/pinocchio/build.sh");
        let out = std::process::Command::new("bash")
            .arg(&script)
            .current_dir(workspace_root())
            .output();
        match out {
            Ok(o) if o.status.success() => {
                let text = String::from_utf8_lossy(&o.stdout);
                match text.lines().last() {
                    Some(path) => args.push(path.trim().to_string()),
                    None => {
                        eprintln!("{} printed no binary path", script.display());
                        return ExitCode::FAILURE;
                    }
                }
            }
            Ok(o) => {
                eprintln!(
                    "building Pinocchio failed:\n{}{}",
                    String::from_utf8_lossy(&o.stdout),
                    String::from_utf8_lossy(&o.stderr)
                );
                eprintln!("(run `cargo xtask bench --no-pinocchio` to time the Rust side alone)");
                return ExitCode::FAILURE;
            }
            Err(e) => {
                eprintln!("cannot run {}: {e}", script.display());
                return ExitCode::FAILURE;
            }
        }
    }
    // Pinocchio is built with -march=native; the Rust side is built the same way (in a
    // target folder of its own, so the rest of the workspace is not rebuilt).
    let env = [
        (
            "RUSTFLAGS",
            std::ffi::OsString::from("-C target-cpu=native"),
        ),
        (
            "CARGO_TARGET_DIR",
            workspace_root().join("target/native").into_os_string(),
        ),
    ];
    run_bin("bench", &args, &env)
}
