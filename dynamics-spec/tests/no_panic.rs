//! The spec loader never panics: mutated copies of the real transcription (characters
//! deleted, duplicated, swapped in; lines cut) give either a spec or diagnostics. Every
//! `.eqs` file of the spec folder is a base, the largest (`part_b_coriolis.eqs`) and any
//! added later included; each mutated file is loaded alone and, every twelfth round, together
//! with the unmutated rest of the appendix (the checker's cross-file paths). The model
//! section (`model.eqs`, the `body` items) is mutated too.

use dynamics_spec::{SourceFile, load_sources};

/// A small deterministic generator (xorshift64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[test]
fn mutated_specs_give_diagnostics_not_panics() {
    let dir = dynamics_spec::spec_dir();
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("the spec folder")
        .map(|e| e.expect("a spec folder entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "eqs"))
        .map(|p| {
            let name = p
                .file_name()
                .expect("a file name")
                .to_string_lossy()
                .into_owned();
            (name, std::fs::read_to_string(&p).expect("spec file"))
        })
        .collect();
    // Sorted, so that each round's base does not depend on the folder's order.
    files.sort();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    for required in [
        "part_a_kinematics.eqs",
        "part_b_mass.eqs",
        "part_b_params.eqs",
        "part_b_coriolis.eqs",
        "derived_gravity.eqs",
        "model.eqs",
    ] {
        assert!(names.contains(&required), "{required} not among {names:?}");
    }
    let alphabet: Vec<char> =
        "()+-*/^;{}=., #\"abcxyzpqdsS0123456789printedcorrectedbecausewhereωé\nbodyparentnonefixedRxdeg"
            .chars()
            .collect();
    let mut rng = Rng(0x5eed);
    let mut rejected = 0;
    let mut rounds_per_file = vec![0usize; files.len()];
    for round in 0..400 {
        let which = round % files.len();
        rounds_per_file[which] += 1;
        let base = &files[which].1;
        let mut chars: Vec<char> = base.chars().collect();
        for _ in 0..1 + rng.below(8) {
            let at = rng.below(chars.len());
            match rng.below(4) {
                0 => {
                    chars.remove(at);
                }
                1 => chars.insert(at, alphabet[rng.below(alphabet.len())]),
                2 => chars[at] = alphabet[rng.below(alphabet.len())],
                _ => chars.truncate(at),
            }
            if chars.is_empty() {
                break;
            }
        }
        let text: String = chars.into_iter().collect();
        let mutated = SourceFile {
            name: "mutated.eqs".into(),
            text: text.clone(),
        };
        let sources: Vec<SourceFile> = if round % 12 != 11 {
            vec![mutated]
        } else {
            files
                .iter()
                .enumerate()
                .map(|(i, (name, t))| {
                    if i == which {
                        mutated.clone()
                    } else {
                        SourceFile {
                            name: name.clone(),
                            text: t.clone(),
                        }
                    }
                })
                .collect()
        };
        let result = std::panic::catch_unwind(|| load_sources(&sources));
        match result {
            Ok(Ok(_)) => {}
            Ok(Err(d)) => {
                rejected += 1;
                // Every message names a place or is about the spec as a whole.
                assert!(!d.items.is_empty());
            }
            Err(_) => panic!("the loader panicked on:\n{text}"),
        }
    }
    assert!(
        rounds_per_file.iter().all(|&n| n >= 40),
        "every spec file is mutated often: {rounds_per_file:?}"
    );
    assert!(
        rejected > 100,
        "the mutations should mostly be rejected ({rejected} were)"
    );
}
