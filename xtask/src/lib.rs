//! The commands behind `cargo xtask`, as a library so that tests can call them.

pub mod cli;
pub mod fuzz;
pub mod params;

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
/// stale, writing nothing (the rust-analyzer `ensure_file_contents` pattern). Either way it
/// prints (or, failing, reports) which outputs changed value compared with the files on
/// disk, so that a reviewer knows what to look for before reading the diff.
pub fn generate(check: bool) -> Result<(), String> {
    sync(&generated_files(&example_params()?)?, check)
}

/// The text of [`EXAMPLE_PARAMS`].
///
/// # Errors
/// The file cannot be read (named).
pub fn example_params() -> Result<String, String> {
    let path = workspace_root().join(EXAMPLE_PARAMS);
    std::fs::read_to_string(&path).map_err(|e| format!("cannot read {EXAMPLE_PARAMS}: {e}"))
}

/// The parameter file of the example robot (`DynamicParams::example()`), checked in.
pub const EXAMPLE_PARAMS: &str = "dynamics-spec/params/example_robot.json";

/// Where the functions specialised to [`EXAMPLE_PARAMS`] are generated.
pub const EXAMPLE_DIR: &str = "dynamics-gen/src/example_robot";

/// Every generated file: the appendix's functions, the other robots', and the functions
/// specialised to the example robot's parameters, `example_params` being the text of
/// [`EXAMPLE_PARAMS`].
pub fn generated_files(example_params: &str) -> Result<Vec<codegen::GeneratedFile>, String> {
    let spec = load_spec()?;
    let (mut files, _) = appendix_with_example(&spec, example_params)?;
    // Other robots, each from its model file alone, into a folder of its own.
    let puma = dynamics_spec::load_robot("puma560").map_err(|d| d.to_string())?;
    files.extend(codegen::robot::generate(&puma, &codegen::robot::PUMA560)?);
    Ok(files)
}

/// Writes `files` where they differ from the workspace, or with `check` fails naming the
/// stale ones, writing nothing.
pub fn sync(files: &[codegen::GeneratedFile], check: bool) -> Result<(), String> {
    let root = workspace_root();
    let mut stale = Vec::new();
    let mut on_disk = Vec::new();
    for f in files {
        let path = root.join(&f.path);
        let current = std::fs::read_to_string(&path)
            .ok()
            .map(|s| s.replace("\r\n", "\n"));
        if current.as_deref() == Some(f.contents.as_str()) {
            continue;
        }
        on_disk.push((f.path.clone(), current));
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
    for generated_dir in [
        codegen::GENERATED_DIR,
        codegen::robot::PUMA560.dir,
        EXAMPLE_DIR,
    ] {
        let dir = root.join(generated_dir);
        if let Ok(entries) = std::fs::read_dir(&dir) {
            let mut extra: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    let rel = format!(
                        "{}/{}",
                        generated_dir,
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
    }
    let summary = change_summary(&on_disk, files);
    if stale.is_empty() {
        if on_disk.is_empty() {
            eprintln!("all {} generated files are up to date", files.len());
        } else {
            eprintln!("{summary}");
        }
        Ok(())
    } else {
        Err(format!(
            "generated files are stale:\n  {}\n{summary}\nrun `cargo xtask regen` and commit the result",
            stale.join("\n  ")
        ))
    }
}

/// Which outputs of one generated file changed value.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FileChange {
    /// The module name (`mass_matrix`, `coriolis`, …).
    pub module: String,
    /// Outputs whose value fingerprint differs, by variable name, in output order.
    pub changed: Vec<String>,
    /// Outputs that the file on disk does not have.
    pub added: Vec<String>,
    /// Outputs of the file on disk that are no longer generated.
    pub removed: Vec<String>,
    /// The file on disk is missing or carries no fingerprints, so nothing was compared.
    pub new_file: bool,
}

/// The change summary of a regeneration: one entry per generated file whose contents
/// differ from the file on disk (files whose form changed only have empty lists).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ChangeSummary {
    /// The differing files, in path order.
    pub files: Vec<FileChange>,
}

impl ChangeSummary {
    /// `module → variable` of every output that changed value (added and removed ones
    /// included), for tests.
    pub fn changed_outputs(&self) -> Vec<(String, String)> {
        self.files
            .iter()
            .flat_map(|f| {
                f.changed
                    .iter()
                    .chain(&f.added)
                    .chain(&f.removed)
                    .map(|v| (f.module.clone(), v.clone()))
            })
            .collect()
    }
}

impl std::fmt::Display for ChangeSummary {
    /// `changed value: mass_matrix: m56 · coriolis: c65` (added outputs with `+`, removed
    /// ones with `-`), or `no output changed value`; then the files whose form changed
    /// only, and those that had nothing to compare with.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        let mut form_only = Vec::new();
        let mut new_files = Vec::new();
        for c in &self.files {
            let mut words: Vec<String> = c.changed.clone();
            words.extend(c.added.iter().map(|v| format!("+{v}")));
            words.extend(c.removed.iter().map(|v| format!("-{v}")));
            if c.new_file {
                new_files.push(c.module.as_str());
            } else if !words.is_empty() {
                parts.push(format!("{}: {}", c.module, words.join(" ")));
            } else if c.module != "mod" {
                form_only.push(c.module.as_str());
            }
        }
        if parts.is_empty() {
            write!(f, "no output changed value")?;
        } else {
            write!(f, "changed value: {}", parts.join(" · "))?;
        }
        if !form_only.is_empty() {
            write!(f, "\nchanged form only: {}", form_only.join(" "))?;
        }
        if !new_files.is_empty() {
            write!(
                f,
                "\nno value fingerprints on disk to compare with: {}",
                new_files.join(" ")
            )?;
        }
        Ok(())
    }
}

/// The `(variable, fingerprint)` pairs of a generated file: each fingerprint follows
/// [`codegen::VALUE_MARK`] in the comment just above its output's `let`.
pub fn fingerprints_in(contents: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut pending: Option<&str> = None;
    for line in contents.lines() {
        let t = line.trim_start();
        if t.starts_with("//") {
            pending = t.rsplit_once(codegen::VALUE_MARK).map(|(_, fp)| fp.trim());
            continue;
        }
        if let (Some(fp), Some(rest)) = (pending.take(), t.strip_prefix("let ")) {
            let name = rest.split([' ', ':']).next().unwrap_or("");
            out.push((name.to_string(), fp.to_string()));
        }
    }
    out
}

/// Compares the generated files with what was on disk (`None`: no file), by the value
/// fingerprints of their outputs. `old` lists the differing files only.
pub fn change_summary(
    old: &[(String, Option<String>)],
    new: &[codegen::GeneratedFile],
) -> ChangeSummary {
    let mut files = Vec::new();
    for (path, before) in old {
        let module = path
            .rsplit('/')
            .next()
            .unwrap_or(path)
            .trim_end_matches(".rs")
            .to_string();
        let Some(now) = new.iter().find(|f| &f.path == path) else {
            continue;
        };
        let before = before.as_deref().map(fingerprints_in).unwrap_or_default();
        let mut change = FileChange {
            module,
            new_file: before.is_empty() && !now.values.is_empty(),
            ..FileChange::default()
        };
        if !change.new_file {
            let old_map: std::collections::BTreeMap<&str, &str> = before
                .iter()
                .map(|(v, f)| (v.as_str(), f.as_str()))
                .collect();
            for (var, fp) in &now.values {
                match old_map.get(var.as_str()) {
                    Some(old_fp) if old_fp == fp => {}
                    Some(_) => change.changed.push(var.clone()),
                    None => change.added.push(var.clone()),
                }
            }
            change.removed = before
                .iter()
                .filter(|(v, _)| !now.values.iter().any(|(w, _)| w == v))
                .map(|(v, _)| v.clone())
                .collect();
        }
        files.push(change);
    }
    ChangeSummary { files }
}

/// `cargo xtask specialise --params FILE --out DIR`: the functions that take parameters,
/// specialised to those of FILE, as a module in DIR (`mod.rs` and one file per function)
/// for a crate that depends on `dynamics-gen`. A bad parameter file writes nothing.
pub fn specialise(params_file: &str, out_dir: &str) -> Result<(), String> {
    let spec = load_spec()?;
    let text = std::fs::read_to_string(params_file)
        .map_err(|e| format!("cannot read {params_file}: {e}"))?;
    // The header names the file, not its folder: a path outside the crate it goes into
    // would mean nothing there.
    let name = Path::new(params_file)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| params_file.to_string());
    let s = codegen::specialise::Specialisation {
        dir: out_dir.trim_end_matches('/').to_string(),
        values: params::parse(&spec, params_file, &text)?,
        source: name,
        source_text: text,
        real_crate: "dynamics_gen",
        command: "cargo xtask specialise",
    };
    if params::has_drives(&s.source_text) {
        eprintln!(
            "note: {params_file}: `drives` is not folded in (the specialised functions are the \
             rigid-body ones): add the drive terms with dynamics_gen::inverse_dynamics_with_drives"
        );
    }
    let (files, _) = codegen::generate_with(&spec, std::slice::from_ref(&s))?;
    let prefix = format!("{}/", s.dir);
    std::fs::create_dir_all(&s.dir).map_err(|e| format!("cannot create {}: {e}", s.dir))?;
    for f in files.iter().filter(|f| f.path.starts_with(&prefix)) {
        std::fs::write(&f.path, &f.contents)
            .map_err(|e| format!("cannot write {}: {e}", f.path))?;
        eprintln!("wrote {}", f.path);
    }
    Ok(())
}

/// The appendix's files and counts with the functions specialised to the example robot,
/// `example_params` being the text of [`EXAMPLE_PARAMS`].
///
/// # Errors
/// A parameter file that does not parse, or a spec that cannot be generated.
pub fn appendix_with_example(
    spec: &dynamics_spec::Spec,
    example_params: &str,
) -> Result<(Vec<codegen::GeneratedFile>, Vec<codegen::FunctionStats>), String> {
    let example = codegen::specialise::Specialisation {
        dir: EXAMPLE_DIR.to_string(),
        values: params::parse(spec, EXAMPLE_PARAMS, example_params)?,
        source: EXAMPLE_PARAMS.to_string(),
        source_text: example_params.to_string(),
        real_crate: "crate",
        command: "cargo xtask regen",
    };
    codegen::generate_with(spec, &[example])
}

/// Prints the operation-count table, with the counts specialised to the example robot.
pub fn stats() -> Result<(), String> {
    let spec = load_spec()?;
    let (_, stats) = appendix_with_example(&spec, &example_params()?)?;
    // A closed pipe (`| head`) ends the output quietly.
    use std::io::Write as _;
    let _ = write!(std::io::stdout(), "{}", codegen::stats_table(&stats));
    Ok(())
}

/// Runs a binary of the test crate, which links the generated code and the physics
/// reference. It is a separate binary so that xtask itself never depends on generated code
/// (a broken generated file must not stop `cargo xtask regen` from building).
pub fn run_test_binary(name: &str, args: &[String]) -> ExitCode {
    run_bin("dynamics-tests", name, args, &[])
}

/// `cargo xtask identify`: runs the `identify` binary of the identification crate (xtask
/// does not link it: the solver and the generated code stay out of xtask's build). Paths
/// are made absolute first, because the binary runs in the workspace root.
pub fn identify(a: &cli::IdentifyArgs) -> ExitCode {
    let here = std::env::current_dir().unwrap_or_default();
    let absolute = |p: &str| here.join(p).display().to_string();
    let mut args = vec![
        absolute(&a.data),
        "--out".to_string(),
        absolute(a.out.as_deref().unwrap_or("identification")),
    ];
    if let Some(c) = &a.cutoff {
        args.extend(["--cutoff".to_string(), c.clone()]);
    }
    if let Some(r) = &a.robot {
        args.extend(["--robot".to_string(), absolute(r)]);
    }
    if a.no_drives {
        args.push("--no-drives".to_string());
    }
    if let Some(v) = &a.coulomb_velocity {
        args.extend(["--coulomb-velocity".to_string(), v.clone()]);
    }
    run_bin("identify", "identify", &args, &[])
}

/// Builds the binary NAME of PACKAGE (the test crate or the identification crate) in release (cargo's progress on stderr, and
/// only when it compiles), then `cargo run --quiet --release … --bin NAME -- ARGS` with
/// extra environment. Stdout is the binary's alone: `eval` prints its JSON there.
fn run_bin(
    package: &str,
    name: &str,
    args: &[String],
    env: &[(&str, std::ffi::OsString)],
) -> ExitCode {
    let target = ["--release", "--package", package, "--bin", name];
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

/// The peers of `cargo xtask bench`: a label for messages, the build script (relative to
/// the workspace root) and whether the script takes the peers' input file (the CasADi
/// builds fold the parameters in). Each script prints `peer LABEL PATH` per binary.
const PEERS: &[(&str, &str, bool)] = &[
    ("Pinocchio", "tests/pinocchio/build.sh", false),
    ("CasADi", "tests/peers/casadi/build.sh", true),
    ("dynibo", "tests/peers/dynibo/build.sh", false),
];

/// Builds one peer; its binaries as `LABEL=PATH`, or why it could not be built (the
/// script's `error:` line, which names what is missing).
fn build_peer(script: &str, input: Option<&Path>) -> Result<Vec<String>, String> {
    let mut cmd = std::process::Command::new("bash");
    cmd.arg(workspace_root().join(script))
        .current_dir(workspace_root());
    if let Some(input) = input {
        cmd.arg(input);
    }
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run bash {script}: {e} (needs bash)"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let log = String::from_utf8_lossy(&out.stderr);
    eprint!("{log}");
    if !out.status.success() {
        return Err(log
            .lines()
            .rev()
            .find(|l| l.contains("error:"))
            .map_or_else(
                || format!("{script} failed ({})", out.status),
                str::to_string,
            ));
    }
    let bins: Vec<String> = text
        .lines()
        .filter_map(|l| l.strip_prefix("peer "))
        .filter_map(|l| l.split_once(' '))
        .map(|(label, path)| format!("{label}={path}"))
        .collect();
    if bins.is_empty() {
        return Err(format!("{script} printed no `peer LABEL PATH` line"));
    }
    Ok(bins)
}

/// `cargo xtask bench`: writes the peers' input, builds each peer not skipped (on first
/// use: a throwaway venv with the `pin` and `casadi` wheels and C++ builds of a few
/// minutes, a cargo project for dynibo), then runs the benchmark binary, which checks every
/// peer's values against ours and times everything in one run, printing one table. A peer
/// that cannot be built is named with its error and the others run.
pub fn bench(no_pinocchio: bool, no_casadi: bool, no_dynibo: bool) -> ExitCode {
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
    let skip = [no_pinocchio, no_casadi, no_dynibo];
    let mut args = Vec::new();
    if skip.contains(&false) {
        let dir = workspace_root().join("target/peers");
        let dir_arg = dir.display().to_string();
        let code = run_bin(
            "dynamics-tests",
            "bench",
            &["--write-input".to_string(), dir_arg.clone()],
            &env,
        );
        if code != ExitCode::SUCCESS {
            eprintln!("could not write the peers' input into {dir_arg}");
            return code;
        }
        args.extend(["--peer-dir".to_string(), dir_arg]);
        for (&(label, script, takes_input), &skipped) in PEERS.iter().zip(&skip) {
            if skipped {
                continue;
            }
            eprintln!("building the {label} peer ({script})…");
            match build_peer(
                script,
                takes_input.then(|| dir.join("input.txt")).as_deref(),
            ) {
                Ok(bins) => {
                    for b in bins {
                        args.extend(["--peer".to_string(), b]);
                    }
                }
                Err(why) => {
                    eprintln!("{label}: not run: {why}; the bench goes on without it");
                    args.extend(["--not-run".to_string(), format!("{label}={why}")]);
                }
            }
        }
    }
    run_bin("dynamics-tests", "bench", &args, &env)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(values: &[(&str, &str)]) -> codegen::GeneratedFile {
        codegen::GeneratedFile {
            path: "dynamics-gen/src/generated/mass_matrix.rs".into(),
            contents: String::new(),
            values: values
                .iter()
                .map(|&(v, f)| (v.to_string(), f.to_string()))
                .collect(),
        }
    }

    const ON_DISK: &str = "    // M11: (B.2) x.eqs:1 · value #00000001\n    let m11 = a;\n    // M12: (B.3) x.eqs:2 · value #00000002\n    let m12 = T::fma(\n        b,\n        c,\n    );\n    // M22: (B.8) x.eqs:3 · value #00000003\n    let m22 = d;\n    let t_12345 = e;\n";

    #[test]
    fn fingerprints_are_read_from_the_comment_above_each_output() {
        let got = fingerprints_in(ON_DISK);
        let want: Vec<(String, String)> = [
            ("m11", "00000001"),
            ("m12", "00000002"),
            ("m22", "00000003"),
        ]
        .iter()
        .map(|&(v, f)| (v.to_string(), f.to_string()))
        .collect();
        assert_eq!(got, want);
    }

    #[test]
    fn the_summary_names_changed_added_and_removed_outputs() {
        let old = [(
            "dynamics-gen/src/generated/mass_matrix.rs".to_string(),
            Some(ON_DISK.to_string()),
        )];
        let new = [file(&[
            ("m11", "00000001"),
            ("m12", "0000000f"),
            ("m13", "00000004"),
        ])];
        let s = change_summary(&old, &new);
        assert_eq!(s.to_string(), "changed value: mass_matrix: m12 +m13 -m22");
        let same = [file(&[
            ("m11", "00000001"),
            ("m12", "00000002"),
            ("m22", "00000003"),
        ])];
        assert_eq!(
            change_summary(&old, &same).to_string(),
            "no output changed value\nchanged form only: mass_matrix"
        );
        let missing = [(
            "dynamics-gen/src/generated/mass_matrix.rs".to_string(),
            None,
        )];
        assert_eq!(
            change_summary(&missing, &same).to_string(),
            "no output changed value\nno value fingerprints on disk to compare with: mass_matrix"
        );
    }
}
