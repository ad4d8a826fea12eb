//! Cargo builds that stay silent when there is nothing to build and show cargo's own
//! progress when there is: the first `cargo xtask regen` compiles syn and the generator
//! (a minute or two), and `cargo xtask eval` a release build of the test crate.
//!
//! `cargo run --quiet` hides the "Compiling …" lines too, and without `--quiet` every warm
//! run prints "Finished …" and "Running …". So the build runs as a separate
//! `cargo build` whose stderr passes through [`Progress`], which drops a lone
//! "Finished" line and announces the build before its first "Compiling" line. Cargo
//! writes all of this to stderr; stdout stays the data of the command that follows.
//! This crate has no dependencies so that building it is instant.

use std::ffi::OsString;
use std::io::{BufRead as _, IsTerminal as _, Write as _};
use std::process::{Command, ExitCode, Stdio};

/// Decides, line by line, which of cargo's stderr lines of a build to show.
#[derive(Debug)]
pub struct Progress {
    /// The announcement printed before the first "Compiling" line.
    note: String,
    compiling: bool,
}

impl Progress {
    /// A filter that prints `note` when the build turns out to compile something.
    pub fn new(note: impl Into<String>) -> Self {
        Progress {
            note: note.into(),
            compiling: false,
        }
    }

    /// The lines to print for one line of cargo's stderr (colours allowed).
    ///
    /// "Finished" of a build that compiled nothing is dropped: it is all a warm build
    /// prints. Everything else passes (errors, warnings, "Blocking waiting for file lock",
    /// downloads), and the first "Compiling" line is preceded by the note.
    pub fn line(&mut self, line: &str) -> Vec<String> {
        let word = status_word(line);
        if word == "Finished" && !self.compiling {
            return Vec::new();
        }
        let mut out = Vec::new();
        if word == "Compiling" && !self.compiling {
            self.compiling = true;
            out.push(self.note.clone());
        }
        out.push(line.to_string());
        out
    }
}

/// The first word of a line without its ANSI colour codes: cargo's status word
/// ("Compiling", "Finished") for status lines.
fn status_word(line: &str) -> String {
    let mut plain = String::new();
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            // A colour code is ESC [ … m.
            for c in chars.by_ref() {
                if c == 'm' {
                    break;
                }
            }
        } else {
            plain.push(c);
        }
    }
    plain
        .split_whitespace()
        .next()
        .unwrap_or_default()
        .to_string()
}

/// The cargo that runs us (`$CARGO`), or `cargo` from the path.
pub fn cargo() -> OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// Runs `cargo build ARGS` in `dir` with extra environment, its stderr filtered by
/// [`Progress`] with `note`. On failure, returns the exit code to end with.
pub fn build(
    args: &[&str],
    env: &[(&str, OsString)],
    dir: &std::path::Path,
    note: &str,
) -> Result<(), ExitCode> {
    let mut cmd = Command::new(cargo());
    cmd.arg("build");
    // Cargo colours only a terminal; its stderr is our pipe now, so pass the choice on.
    if std::io::stderr().is_terminal() && std::env::var_os("CARGO_TERM_COLOR").is_none() {
        cmd.arg("--color=always");
    }
    let child = cmd
        .args(args)
        .envs(env.iter().map(|(k, v)| (*k, v)))
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: cannot run cargo: {e}");
            return Err(ExitCode::FAILURE);
        }
    };
    let mut progress = Progress::new(note);
    if let Some(err) = child.stderr.take() {
        let mut stderr = std::io::stderr().lock();
        for line in std::io::BufReader::new(err).lines().map_while(Result::ok) {
            for l in progress.line(&line) {
                // A closed stderr is no reason to stop the build half-way.
                let _ = writeln!(stderr, "{l}");
            }
        }
    }
    match child.wait() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(exit_code(s.code())),
        Err(e) => {
            eprintln!("error: cargo did not finish: {e}");
            Err(ExitCode::FAILURE)
        }
    }
}

/// The exit code to end with for a child's code (1 if it has none or it does not fit).
pub fn exit_code(code: Option<i32>) -> ExitCode {
    ExitCode::from(code.and_then(|c| u8::try_from(c).ok()).unwrap_or(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(lines: &[&str]) -> Vec<String> {
        let mut p = Progress::new("building…");
        lines.iter().flat_map(|l| p.line(l)).collect()
    }

    #[test]
    fn a_warm_build_prints_nothing() {
        let finished = "    Finished `dev` profile [unoptimized + debuginfo] target(s) in 0.06s";
        assert!(feed(&[finished]).is_empty());
        let coloured = "\u{1b}[1m\u{1b}[32m    Finished\u{1b}[0m `dev` profile in 0.06s";
        assert!(feed(&[coloured]).is_empty());
    }

    #[test]
    fn a_cold_build_is_announced_once_and_shown() {
        let lines = [
            "   Compiling proc-macro2 v1.0.95",
            "\u{1b}[1m\u{1b}[32m   Compiling\u{1b}[0m syn v2.0.0",
            "    Finished `dev` profile [unoptimized + debuginfo] target(s) in 97s",
        ];
        let out = feed(&lines);
        assert_eq!(out[0], "building…");
        assert_eq!(out[1..], lines.map(String::from));
    }

    #[test]
    fn errors_and_waits_pass() {
        let lines = [
            "    Blocking waiting for file lock on build directory",
            "error[E0425]: cannot find value `x` in this scope",
        ];
        assert_eq!(feed(&lines), lines.map(String::from));
    }
}
