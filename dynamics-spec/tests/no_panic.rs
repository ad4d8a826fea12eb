//! The spec loader never panics: mutated copies of the real transcription (characters
//! deleted, duplicated, swapped in; lines cut) give either a spec or diagnostics. The model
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
    let mut texts = Vec::new();
    for name in [
        "part_a_kinematics.eqs",
        "part_b_mass.eqs",
        "part_b_params.eqs",
        "derived_gravity.eqs",
        "model.eqs",
    ] {
        texts.push(std::fs::read_to_string(dir.join(name)).expect("spec file"));
    }
    let alphabet: Vec<char> =
        "()+-*/^;{}=., #\"abcxyzpqdsS0123456789printedcorrectedbecausewhereωé\nbodyparentnonefixedRxdeg"
            .chars()
            .collect();
    let mut rng = Rng(0x5eed);
    let mut rejected = 0;
    for round in 0..400 {
        let base = &texts[round % texts.len()];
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
        let result = std::panic::catch_unwind(|| {
            load_sources(&[SourceFile {
                name: "mutated.eqs".into(),
                text: text.clone(),
            }])
        });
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
        rejected > 100,
        "the mutations should mostly be rejected ({rejected} were)"
    );
}
