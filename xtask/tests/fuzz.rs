//! A slice of `cargo xtask fuzz` in `cargo test`: the same loop, seeds and checks, on
//! 10^4 inputs; and the check itself, on rejections that are and are not spanned.

use dynamics_spec::{SourceFile, load_sources};
use xtask::fuzz::{Outcome, check, run, seeds_in, unspanned};

#[test]
fn ten_thousand_fuzzed_inputs_give_no_panic_and_only_spanned_errors() {
    let seeds = seeds_in(&dynamics_spec::spec_dir()).expect("the spec folder");
    // Every spec file is a seed, whatever the folder holds.
    let listed = std::fs::read_dir(dynamics_spec::spec_dir())
        .expect("the spec folder")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "eqs"))
        })
        .count();
    assert_eq!(seeds.len(), listed);
    let report = run(&seeds, 10_000, 7);
    assert_eq!(report.inputs, 10_000);
    let failures: Vec<String> = report
        .failures
        .iter()
        .map(|f| {
            let text: Vec<&str> = f.files.iter().map(|s| s.text.as_str()).collect();
            format!(
                "input {}: {}\n{}",
                f.index,
                f.what,
                text.join("\n=== next file\n")
            )
        })
        .collect();
    assert_eq!(report.failed, 0, "{}", failures.join("\n\n"));
    // The mix reaches both sides of the loader: the mutations are not all rejected by the
    // lexer, and not all harmless.
    assert!(report.accepted > 200, "{report:?}");
    assert!(report.rejected > 5_000, "{report:?}");
}

fn file(text: &str) -> Vec<SourceFile> {
    vec![SourceFile {
        name: "t.eqs".into(),
        text: text.into(),
    }]
}

#[test]
fn a_rejection_is_spanned_when_its_place_is_rendered_with_the_line_and_caret() {
    let files = file("M22 (B.8) = p51;\nM23 (B.9) = p51 +\n  qq3;\n");
    let d = load_sources(&files).expect_err("an unknown symbol");
    assert_eq!(unspanned(&d, &files), None, "{d}");
    assert_eq!(check(&files), Outcome::Rejected);
    // The same diagnostics checked against another text: the place no longer matches
    // what is rendered, or lies outside the text.
    let moved = file("M22 (B.8) = p51;\n\nM23 (B.9) = p51 +\n  qq3;\n");
    let why = unspanned(&d, &moved).expect("not the rendered place");
    assert!(why.starts_with("not rendered as `--> t.eqs:4:2`"), "{why}");
    let short = file("M22;");
    let why = unspanned(&d, &short).expect("outside the text");
    assert!(why.contains("outside the 4 bytes"), "{why}");
    assert_eq!(check(&file("M22 (B.8) = p51;\n")), Outcome::Accepted);
}

#[test]
fn the_seed_folder_is_listed_not_named() {
    let dir = std::env::temp_dir().join(format!("fuzz-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("b.eqs"), "M22 (B.8) = p51;\n").expect("write");
    std::fs::write(dir.join("a.eqs"), "M11 (B.2) = p1;\n").expect("write");
    std::fs::write(dir.join("notes.txt"), "not a seed").expect("write");
    let seeds = seeds_in(&dir).expect("seeds");
    let names: Vec<&str> = seeds.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["a.eqs", "b.eqs"]);
    let report = run(&seeds, 500, 3);
    assert_eq!((report.inputs, report.failed), (500, 0), "{report:?}");
    // Input i of a seed is always the same input, whatever the threads did.
    let again = run(&seeds, 500, 3);
    assert_eq!(
        (again.accepted, again.rejected),
        (report.accepted, report.rejected)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
