//! The usage program in the root README is the one in `dynamics-gen/README.md`, which is
//! the crate's documentation and runs there as a doctest (and CI builds it as a
//! downstream crate): a newcomer's copy of the README compiles and runs as written.

use std::path::Path;

/// The ```rust blocks of the section of `markdown` headed `heading` (up to the next
/// heading of the same or a higher level), or of the whole text when `heading` is None.
fn rust_blocks(markdown: &str, heading: Option<&str>) -> Vec<String> {
    let mut in_section = heading.is_none();
    let mut level = 0;
    let (mut blocks, mut current, mut in_block) = (Vec::new(), String::new(), false);
    for line in markdown.lines() {
        if in_block {
            if line.trim_end() == "```" {
                blocks.push(std::mem::take(&mut current));
                in_block = false;
            } else {
                current.push_str(line);
                current.push('\n');
            }
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if hashes > 0
            && line[hashes..].starts_with(' ')
            && let Some(h) = heading
        {
            if line[hashes..].trim() == h {
                (in_section, level) = (true, hashes);
            } else if in_section && hashes <= level {
                in_section = false;
            }
        }
        if in_section && line.trim_end() == "```rust" {
            in_block = true;
        }
    }
    blocks
}

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn root_readme_usage_program_is_the_crate_readme_doctest() {
    let crate_blocks = rust_blocks(&read("dynamics-gen/README.md"), None);
    assert_eq!(
        crate_blocks.len(),
        1,
        "dynamics-gen/README.md should hold exactly one rust program (the usage example)"
    );
    let root_blocks = rust_blocks(&read("README.md"), Some("Using `dynamics-gen`"));
    assert_eq!(
        root_blocks, crate_blocks,
        "the rust program in README.md's `Using dynamics-gen` section differs from the one \
         in dynamics-gen/README.md (which is the doctest): copy it over"
    );
}

#[test]
fn rust_blocks_are_found_per_section() {
    let md = "# A\n```rust\nlet a = 1;\n```\n## B\ntext\n```rust\nlet b = 2;\n```\n\
              ### B.1\n```rust\nlet c = 3;\n```\n## C\n```rust\nlet d = 4;\n```\n";
    assert_eq!(rust_blocks(md, Some("B")), ["let b = 2;\n", "let c = 3;\n"]);
    assert_eq!(rust_blocks(md, None).len(), 4);
    assert!(rust_blocks(md, Some("missing")).is_empty());
}
