//! "Did you mean …?" for unknown names: the closest known name by edit distance.
//!
//! Used by the command line (`cargo xtask`) and the JSON interface (`eval`), so that a
//! typo is answered with the name that was meant rather than only with a refusal.

/// The candidate closest to `word`, if it is close enough to be the likely intent.
///
/// Distance is the optimal-string-alignment distance (insertions, deletions,
/// substitutions and swaps of two neighbours, one each), compared without case, so
/// `tua` → `tau`, `regn` → `regen` and `xs2` → `xS2`. A candidate counts as close when at
/// most a third of the word's letters (at least one) must change; on a tie the earlier
/// candidate wins, so the answer does not depend on anything but the order given.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() + 1) / 3;
    let mut best: Option<(usize, &'a str)> = None;
    for c in candidates {
        let d = distance(&word.to_lowercase(), &c.to_lowercase());
        if d <= limit.max(1) && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// Optimal-string-alignment distance between `a` and `b`, by characters.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // Three rows of the dynamic-programming table: the swap rule looks two rows back.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut row = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            row[j] = (prev[j] + 1).min(row[j - 1] + 1).min(prev[j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                row[j] = row[j].min(before[j - 2] + 1);
            }
        }
        before = std::mem::replace(&mut prev, row);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("", ""), 0);
        assert_eq!(distance("abc", ""), 3);
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("tua", "tau"), 1);
        assert_eq!(distance("regn", "regen"), 1);
        assert_eq!(distance("ca", "abc"), 3);
    }

    #[test]
    fn suggests_only_close_names() {
        let cmds = ["regen", "check", "stats", "eval", "verify", "bench"];
        assert_eq!(closest("regn", cmds), Some("regen"));
        assert_eq!(closest("chek", cmds), Some("check"));
        assert_eq!(closest("verfiy", cmds), Some("verify"));
        assert_eq!(closest("build", cmds), None);
        assert_eq!(closest("xs2", ["xS2", "yS2"]), Some("xS2"));
        assert_eq!(closest("tua", ["q", "qd", "tau"]), Some("tau"));
        // A tie goes to the earlier candidate.
        assert_eq!(closest("p1", ["p11", "p12"]), Some("p11"));
    }
}
