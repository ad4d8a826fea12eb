//! Bad inputs as data: each `tests/bad/NAME.eqs` must fail with exactly the messages in
//! `tests/bad/NAME.expected`. A file whose first line is `# check: complete` is also
//! checked as a whole spec (missing equations).
//!
//! After a deliberate change of a message, `BLESS=1 cargo test -p dynamics-spec --test
//! bad_inputs` rewrites the `.expected` files; review their diff. CI never sets BLESS.

use dynamics_spec::{SourceFile, load_sources};
use std::path::Path;

fn diagnostics_for(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("readable test input");
    let name = format!(
        "bad/{}",
        path.file_name().expect("file name").to_string_lossy()
    );
    let complete = text.starts_with("# check: complete");
    let files = [SourceFile { name, text }];
    match load_sources(&files) {
        Err(d) => format!("{d}\n"),
        Ok(spec) if complete => {
            let missing = spec.completeness();
            assert!(
                !missing.is_empty(),
                "{} should fail the completeness check",
                path.display()
            );
            missing
                .iter()
                .map(|d| format!("error: {}\n", d.message))
                .collect()
        }
        Ok(_) => panic!("{} was accepted but must be rejected", path.display()),
    }
}

#[test]
fn bad_inputs_fail_with_their_expected_messages() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let mut cases: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/bad exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "eqs"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 10, "the bad-input corpus has gone missing");
    let bless = std::env::var_os("BLESS").is_some();
    let mut failures = Vec::new();
    for case in &cases {
        let got = diagnostics_for(case);
        let expected_path = case.with_extension("expected");
        if bless {
            std::fs::write(&expected_path, &got).expect("write expected");
            continue;
        }
        let expected = std::fs::read_to_string(&expected_path).unwrap_or_default();
        if got != expected {
            failures.push(format!(
                "=== {}\n--- expected\n{expected}--- got\n{got}",
                case.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
