//! The repository is self-contained: no text file names a file or path outside it (a
//! machine's absolute path, a notes file kept elsewhere, a relative path that climbs out of
//! the repository). The kinematic model such references used to point to is MODEL.md.

use std::path::{Path, PathBuf};

/// Substrings no file may contain. Each is written in two pieces so that this file does
/// not match itself.
const FORBIDDEN: [(&str, &str); 12] = [
    (
        concat!("/wo", "rk/"),
        "an absolute path of the build machine",
    ),
    (
        concat!("/ho", "me/"),
        "an absolute path of a user's machine",
    ),
    (
        concat!("/Use", "rs/"),
        "an absolute path of a user's machine",
    ),
    (
        concat!("/t", "mp/"),
        "an absolute path of a temporary folder",
    ),
    (concat!("C:", "\\"), "an absolute Windows path"),
    (concat!("sha", "red/"), "a folder outside the repository"),
    (
        concat!("robot", "-model"),
        "the model sheet outside the repository (use MODEL.md)",
    ),
    (
        concat!("seed", "/appendix"),
        "the appendix's text outside the repository",
    ),
    (
        concat!("pinocchio", "-notes"),
        "notes outside the repository",
    ),
    (concat!("casadi", "-peer"), "notes outside the repository"),
    (
        concat!("STY", "LE.md"),
        "a style guide outside the repository",
    ),
    (
        concat!("DEVELO", "PERS.md"),
        "a guide outside the repository",
    ),
];

/// Every file under `dir`, skipping build output and version-control folders.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name == "target" || name == ".git" {
            continue;
        }
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// How far a relative path such as `../../x` climbs: the number of leading `../`.
fn climb(s: &str) -> usize {
    let mut n = 0;
    let mut rest = s;
    while let Some(r) = rest.strip_prefix("../") {
        n += 1;
        rest = r;
    }
    n
}

/// Every forbidden reference in the text files under `root`, as `file:line: why`.
pub fn outside_references(root: &Path) -> Vec<String> {
    let mut all = Vec::new();
    files(root, &mut all);
    all.sort();
    let mut found = Vec::new();
    for path in all {
        // Binary files cannot name a path in a way a reader would follow.
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let rel = path.strip_prefix(root).unwrap_or(&path);
        // A relative path may climb at most to the repository root from the file's folder.
        let depth = rel.components().count() - 1;
        for (n, line) in text.lines().enumerate() {
            let at = format!("{}:{}", rel.display(), n + 1);
            for (pattern, why) in FORBIDDEN {
                if line.contains(pattern) {
                    found.push(format!("{at}: `{pattern}` ({why})"));
                }
            }
            for (i, _) in line.match_indices("../") {
                // Only the start of a chain of `../` counts.
                if line[..i].ends_with("../") {
                    continue;
                }
                let up = climb(&line[i..]);
                if up > depth {
                    found.push(format!(
                        "{at}: a relative path climbs {up} folders from a file {depth} deep (out of the repository)"
                    ));
                }
            }
        }
    }
    found
}

#[test]
fn no_file_names_a_path_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let found = outside_references(&root);
    assert!(
        found.is_empty(),
        "files that name paths outside the repository:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_path_outside_the_repository_is_found() {
    // The check itself, on a folder made for it: a file two deep that climbs three levels,
    // and one that names the model sheet kept elsewhere, are both found; a climb to the
    // root is allowed.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("self_contained");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a/b")).expect("a test folder");
    let up3 = "../".repeat(3);
    std::fs::write(
        dir.join("a/b/x.rs"),
        format!("// see {up3}notes\n// ../../ok\n"),
    )
    .expect("a test file");
    std::fs::write(
        dir.join("a/y.md"),
        format!("the {} sheet\n", concat!("robot", "-model")),
    )
    .expect("a test file");
    let found = outside_references(&dir);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[0].starts_with("a/b/x.rs:1:"), "{found:?}");
    assert!(found[1].starts_with("a/y.md:1:"), "{found:?}");
}
