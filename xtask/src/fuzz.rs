//! `cargo xtask fuzz`: the spec loader fed grammar-aware mutations of the real spec files
//! and random token streams, checking that it never panics and that every rejection is
//! a spanned error.
//!
//! The toolchain is stable only, so this is a seeded loop rather than cargo-fuzz: input
//! number `i` of seed `s` is a pure function of `(s, i)`, so any failure is replayable, and
//! the loop splits over threads without changing what is generated. A slice of the same
//! loop runs in `cargo test` (`xtask/tests/fuzz.rs`).
//!
//! **Spanned**, precisely: a rejected input has at least one diagnostic, and every
//! diagnostic has a span whose file index names one of the input files, whose byte range
//! `start ≤ end ≤ len` lies inside that file's text (the end of the file counts: "unexpected
//! end of the file" points there) on character boundaries, and a non-empty message; and
//! the rendered text contains, for each diagnostic, `--> FILE:LINE:COL` with the line and
//! column of `start` computed here independently (1-based, the column in characters),
//! followed by that source line as `LINE | text` and a caret line with at least one `^`
//! under column COL.
//!
//! A stack overflow aborts the process and cannot be caught, so it ends the run without a
//! report; the loader's limits on nesting and length exist for that, and the mutations
//! include nesting and chains around them and far beyond.

use dynamics_spec::{Diagnostics, SourceFile, load_sources};
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The default number of inputs of `cargo xtask fuzz`.
pub const DEFAULT_COUNT: u64 = 1_000_000;
/// The default seed of `cargo xtask fuzz`.
pub const DEFAULT_SEED: u64 = 1;
/// How many failing inputs a report keeps (and saves); the count covers all of them.
const KEPT_FAILURES: usize = 20;

/// SplitMix64: the fuzzer needs reproducible, well-spread choices, not a dependency.
struct Rng(u64);

impl Rng {
    /// The generator of input `index` of the run seeded `seed`: both are mixed, so that
    /// neighbouring indices do not give shifted copies of one sequence.
    fn for_input(seed: u64, index: u64) -> Self {
        Rng(mix(seed) ^ mix(index.wrapping_add(0x5851_F42D_4C95_7F2D)))
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }
    /// A uniform choice in `0..n` (0 when `n` is 0).
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

fn mix(x: u64) -> u64 {
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What a piece of source text is, as far as mutations care.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Ident,
    Number,
    Bracket,
    Punct,
    Str,
    /// Whitespace and comments: kept so that a mutated file reads like the original, but
    /// never chosen as a token to mutate.
    Trivia,
}

/// A seed file cut into pieces (tokens and trivia) and into top-level statements.
struct Seed {
    pieces: Vec<(Kind, String)>,
    /// Each statement as a range of piece indices, trivia before it included.
    statements: Vec<std::ops::Range<usize>>,
}

/// Cuts text into pieces whose concatenation is the text again. Deliberately simpler than
/// the real lexer: it only has to give mutations token-sized units.
fn pieces(text: &str) -> Vec<(Kind, String)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        let len = match c {
            '#' => rest.find('\n').unwrap_or(rest.len()),
            '"' => rest[1..].find(['"', '\n']).map_or(rest.len(), |i| i + 2),
            c if c.is_whitespace() => rest
                .find(|x: char| !x.is_whitespace())
                .unwrap_or(rest.len()),
            c if c.is_ascii_alphanumeric() || c == '_' || c == '.' => rest
                .find(|x: char| !(x.is_ascii_alphanumeric() || x == '_' || x == '.'))
                .unwrap_or(rest.len()),
            c => c.len_utf8(),
        };
        let len = len.min(rest.len()).max(c.len_utf8());
        let piece = &rest[..len];
        let kind = match c {
            '#' => Kind::Trivia,
            c if c.is_whitespace() => Kind::Trivia,
            '"' => Kind::Str,
            '(' | ')' | '{' | '}' => Kind::Bracket,
            c if c.is_ascii_digit() => Kind::Number,
            // `A.4` is a label; the mutations treat it like a name.
            c if c.is_ascii_alphabetic() || c == '_' => Kind::Ident,
            _ => Kind::Punct,
        };
        out.push((kind, piece.to_string()));
        rest = &rest[len..];
    }
    out
}

/// Top-level statements: a statement ends at a `;` outside braces, or at a `}` that closes
/// the outermost brace unless an erratum goes on (`corrected`, `because`).
fn statements(pieces: &[(Kind, String)]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut depth = 0usize;
    for (i, (kind, text)) in pieces.iter().enumerate() {
        let end = match text.as_str() {
            "{" => {
                depth += 1;
                false
            }
            "}" => {
                depth = depth.saturating_sub(1);
                let next = pieces[i + 1..].iter().find(|(k, _)| *k != Kind::Trivia);
                depth == 0
                    && !next.is_some_and(|(_, t)| t == "corrected" || t == "because" || t == ";")
            }
            ";" => depth == 0,
            _ => false,
        };
        if end && *kind != Kind::Trivia {
            out.push(start..i + 1);
            start = i + 1;
        }
    }
    out
}

/// Everything the generator draws from: the seeds and the symbols they use.
struct Corpus {
    seeds: Vec<Seed>,
    /// Every identifier of the seeds and every input symbol (sorted, deduplicated).
    known: Vec<String>,
}

impl Corpus {
    fn new(files: &[SourceFile]) -> Self {
        let seeds: Vec<Seed> = files
            .iter()
            .map(|f| {
                let pieces = pieces(&f.text);
                let statements = statements(&pieces);
                Seed { pieces, statements }
            })
            .collect();
        let mut known: Vec<String> = seeds
            .iter()
            .flat_map(|s| s.pieces.iter())
            .filter(|(k, _)| *k == Kind::Ident)
            .map(|(_, t)| t.clone())
            // The language's own input names; not the slots of declared parameters (`$k`),
            // hoisted values (`@k`) or lane constants (`%k`), which no spec can write.
            .chain(
                dynamics_spec::INPUTS
                    .iter()
                    .filter(|d| {
                        !matches!(
                            d.kind,
                            dynamics_spec::InputKind::Declared(_)
                                | dynamics_spec::InputKind::Hoisted(_)
                                | dynamics_spec::InputKind::Lane(_)
                        )
                    })
                    .map(|d| d.name.clone()),
            )
            .collect();
        known.sort();
        known.dedup();
        Corpus { seeds, known }
    }

    /// Up to `max` consecutive statements of one seed file, as pieces.
    fn window(&self, rng: &mut Rng, max: usize) -> Vec<(Kind, String)> {
        let seed = &self.seeds[rng.below(self.seeds.len())];
        if seed.statements.is_empty() {
            return seed.pieces.clone();
        }
        let first = rng.below(seed.statements.len());
        let last = (first + rng.below(max)).min(seed.statements.len() - 1);
        let range = seed.statements[first].start..seed.statements[last].end;
        seed.pieces[range].to_vec()
    }

    /// Statements drawn from different seed files, one after the other.
    fn splice(&self, rng: &mut Rng) -> Vec<(Kind, String)> {
        let mut out = Vec::new();
        for _ in 0..2 + rng.below(4) {
            out.extend(self.window(rng, 2));
        }
        out
    }

    /// A name that the spec knows, or one that it does not.
    fn symbol(&self, rng: &mut Rng) -> String {
        let known = rng.pick(&self.known).clone();
        match rng.below(6) {
            0..=2 => known,
            3 => format!("{known}{}", rng.below(10)),
            4 => known.chars().skip(1).collect::<String>() + "x",
            _ => rng
                .pick(&[
                    "p8", "p52", "q7", "qd0", "sigma99", "pg17", "I7xx", "M77", "C70", "omega7",
                    "eps0", "_", "Sin",
                ])
                .to_string(),
        }
    }

    /// One token of the random streams.
    fn random_token(&self, rng: &mut Rng) -> (Kind, String) {
        const PUNCT: &[&str] = &[
            "+", "-", "*", "/", "^", "=", ";", ",", ".", "\n", "é", "ω", "\t", "\r", "\0", "@",
            "\\", "'", "\"",
        ];
        const NUMBERS: &[&str] = &[
            "0",
            "1",
            "2",
            "0.5",
            "1.",
            ".5",
            "1.2.3",
            "2c3",
            "1e5",
            "99999999999999999999999999",
            "00",
            "3_0",
        ];
        const OTHER: &[&str] = &[
            "A.4",
            "B.13",
            "D.1",
            "X.99",
            "\"a reason\"",
            "\"open",
            "# note\n",
            "B.",
        ];
        match rng.below(10) {
            0..=3 => (Kind::Ident, self.symbol(rng)),
            4 | 5 => (Kind::Bracket, rng.pick(&["(", ")", "{", "}"]).to_string()),
            6 | 7 => (Kind::Punct, rng.pick(PUNCT).to_string()),
            8 => (Kind::Number, rng.pick(NUMBERS).to_string()),
            _ => (Kind::Str, rng.pick(OTHER).to_string()),
        }
    }

    /// One grammar-aware mutation of a list of pieces.
    fn mutate(&self, rng: &mut Rng, p: &mut Vec<(Kind, String)>) {
        let tokens: Vec<usize> = (0..p.len()).filter(|&i| p[i].0 != Kind::Trivia).collect();
        if tokens.is_empty() {
            p.push(self.random_token(rng));
            return;
        }
        let at = *rng.pick(&tokens);
        match rng.below(10) {
            0 => {
                let other = *rng.pick(&tokens);
                p.swap(at, other);
            }
            1 => {
                let t = p[at].clone();
                p.insert(at, t);
            }
            2 => {
                p.remove(at);
            }
            3 | 4 => {
                // A name replaced by a known or an unknown symbol (any token, if the
                // chosen one is not a name, to move symbols into odd places too).
                let idents: Vec<usize> = tokens
                    .iter()
                    .copied()
                    .filter(|&i| p[i].0 == Kind::Ident)
                    .collect();
                let i = if idents.is_empty() {
                    at
                } else {
                    *rng.pick(&idents)
                };
                p[i] = (Kind::Ident, self.symbol(rng));
            }
            5 => {
                // Unbalance the brackets: drop one, or add one somewhere.
                let brackets: Vec<usize> = tokens
                    .iter()
                    .copied()
                    .filter(|&i| p[i].0 == Kind::Bracket)
                    .collect();
                if !brackets.is_empty() && rng.below(2) == 0 {
                    p.remove(*rng.pick(&brackets));
                } else {
                    p.insert(
                        at,
                        (Kind::Bracket, rng.pick(&["(", ")", "{", "}"]).to_string()),
                    );
                }
            }
            6 => p.truncate(at),
            7 => p.insert(at, self.random_token(rng)),
            8 if rng.below(8) == 0 => {
                // Deep nesting or a long chain, around the loader's limits and beyond.
                let n = *rng.pick(&[10, 64, 65, 300, 1000, 4097, 20_000]);
                let unit = *rng.pick(&["(", "sin(", "-", "+p1", "*c2"]);
                p.insert(at, (Kind::Punct, unit.repeat(n)));
            }
            8 => {
                // A statement of another file spliced in here.
                let w = self.window(rng, 1);
                let _ = p.splice(at..at, w);
            }
            _ => p[at] = self.random_token(rng),
        }
    }

    /// Input `index` of the run seeded `seed`: one or two files of source text.
    fn input(&self, seed: u64, index: u64) -> Vec<SourceFile> {
        let mut rng = Rng::for_input(seed, index);
        let file = |name: &str, text: String| SourceFile {
            name: format!("fuzz/{name}.eqs"),
            text,
        };
        let join = |p: &[(Kind, String)]| p.iter().map(|(_, t)| t.as_str()).collect::<String>();
        let choice = rng.below(100);
        let mut p = match choice {
            0..=59 => self.window(&mut rng, 6),
            60..=74 => self.splice(&mut rng),
            75..=89 => {
                let n = 1 + rng.below(60);
                let mut v = Vec::with_capacity(2 * n);
                for _ in 0..n {
                    v.push(self.random_token(&mut rng));
                    if rng.below(3) > 0 {
                        v.push((Kind::Trivia, " ".to_string()));
                    }
                }
                return vec![file(&format!("random{index}"), join(&v))];
            }
            90..=98 => self.window(&mut rng, 3),
            _ => {
                let s = &self.seeds[rng.below(self.seeds.len())];
                s.pieces.clone()
            }
        };
        let mutations = match choice {
            0..=59 => 1 + rng.below(3),
            _ => rng.below(3),
        };
        for _ in 0..mutations {
            self.mutate(&mut rng, &mut p);
        }
        let mut text = join(&p);
        if (75..=89).contains(&choice) || rng.below(8) == 0 {
            bytes_mutation(&mut rng, &mut text);
        }
        if (90..=98).contains(&choice) {
            // Two files: the second one mutated, so that spans in file 1 are checked too.
            let mut q = self.window(&mut rng, 3);
            self.mutate(&mut rng, &mut q);
            return vec![
                file(&format!("a{index}"), text),
                file(&format!("b{index}"), join(&q)),
            ];
        }
        vec![file(&format!("input{index}"), text)]
    }
}

/// A character-level change: a stray or non-ASCII character, a deleted character, or the
/// text cut at an arbitrary character.
fn bytes_mutation(rng: &mut Rng, text: &mut String) {
    let bounds: Vec<usize> = text
        .char_indices()
        .map(|(i, _)| i)
        .chain([text.len()])
        .collect();
    let at = *rng.pick(&bounds);
    match rng.below(3) {
        0 => text.insert(
            at,
            *rng.pick(&[
                'é', 'ω', '\u{0}', '\u{7f}', '\r', '\t', '$', '"', '#', '.', '\u{feff}',
            ]),
        ),
        1 if at < text.len() => {
            text.remove(at);
        }
        _ => text.truncate(at),
    }
}

/// Line (1-based), column (1-based, in characters) and the text of the line at `offset`,
/// computed here rather than taken from the loader, so that the check is independent.
fn position(text: &str, offset: usize) -> (usize, usize, &str) {
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    (
        line,
        before[line_start..].chars().count() + 1,
        &text[line_start..line_end],
    )
}

/// Why a rejection is not spanned (see the module documentation), or `None` if it is.
pub fn unspanned(d: &Diagnostics, files: &[SourceFile]) -> Option<String> {
    if d.items.is_empty() {
        return Some("rejected without any diagnostic".to_string());
    }
    let rendered = d.to_string();
    for item in &d.items {
        let what = &item.message;
        let Some(span) = item.span else {
            return Some(format!("no span: {what}"));
        };
        let Some(file) = files.get(span.file) else {
            return Some(format!(
                "span names file {} of {}: {what}",
                span.file,
                files.len()
            ));
        };
        let text = &file.text;
        if span.start > span.end || span.end > text.len() {
            return Some(format!(
                "span {}..{} outside the {} bytes: {what}",
                span.start,
                span.end,
                text.len()
            ));
        }
        if !text.is_char_boundary(span.start) || !text.is_char_boundary(span.end) {
            return Some(format!(
                "span {}..{} splits a character: {what}",
                span.start, span.end
            ));
        }
        if what.trim().is_empty() {
            return Some(format!("empty message at {}..{}", span.start, span.end));
        }
        let (line, col, source) = position(text, span.start);
        let place = format!("--> {}:{line}:{col}", file.name);
        let gutter = line.to_string().len();
        let shown = format!(
            "{line} | {source}\n{:gutter$} | {}^",
            "",
            " ".repeat(col - 1)
        );
        if !rendered.contains(&place) || !rendered.contains(&shown) {
            return Some(format!(
                "not rendered as `{place}` with its line and caret: {what}\n{rendered}"
            ));
        }
    }
    None
}

/// What happened to one input.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The loader accepted it (and the interpreter evaluated every definition).
    Accepted,
    /// The loader rejected it with spanned errors.
    Rejected,
    /// A panic, or a rejection that is not spanned: what went wrong.
    Failed(String),
}

thread_local! {
    /// The message of the last panic on this thread, recorded by the fuzzer's panic hook.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
    /// Whether this thread is a fuzzing worker, whose panics are recorded, not printed.
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Installs, once per process, a panic hook that records the panics of fuzzing workers
/// quietly (a million inputs could print a million backtraces) and passes every other
/// panic to the hook that was there before.
fn quiet_panics() {
    static INSTALLED: std::sync::Once = std::sync::Once::new();
    INSTALLED.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                return previous(info);
            }
            let place = info
                .location()
                .map(|l| format!(" at {l}"))
                .unwrap_or_default();
            let payload = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_default();
            LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{payload}{place}")));
        }));
    });
}

/// Loads one input (and evaluates it, if accepted), catching any panic.
///
/// Inside [`run`] a panic is recorded quietly; alone, its message is printed by the usual
/// hook as well.
pub fn check(files: &[SourceFile]) -> Outcome {
    let result = catch_unwind(AssertUnwindSafe(|| match load_sources(files) {
        Ok(spec) => {
            // An accepted spec must also evaluate without panicking, whatever its inputs.
            let mut eval = dynamics_spec::Evaluator::new(&spec);
            for k in 0..dynamics_spec::INPUTS.len() {
                eval.set(dynamics_spec::InputId(k as u16), 0.25 + k as f64 / 64.0);
            }
            for i in 0..spec.defs.len() {
                eval.eval_def(i);
            }
            Ok(())
        }
        Err(d) => Err(d),
    }));
    match result {
        Ok(Ok(())) => Outcome::Accepted,
        Ok(Err(d)) => match unspanned(&d, files) {
            None => Outcome::Rejected,
            Some(why) => Outcome::Failed(format!("unspanned error: {why}")),
        },
        Err(_) => {
            let msg = LAST_PANIC
                .with(|p| p.borrow_mut().take())
                .unwrap_or_default();
            Outcome::Failed(format!("panic: {msg}"))
        }
    }
}

/// One failing input.
#[derive(Clone, Debug)]
pub struct Failure {
    /// The input's index in the run.
    pub index: u64,
    /// What went wrong.
    pub what: String,
    /// The input.
    pub files: Vec<SourceFile>,
}

/// The outcome of a run.
#[derive(Debug, Default)]
pub struct Report {
    /// Inputs tried.
    pub inputs: u64,
    /// Inputs the loader accepted.
    pub accepted: u64,
    /// Inputs rejected with spanned errors.
    pub rejected: u64,
    /// How many inputs failed.
    pub failed: u64,
    /// The first failures, by index.
    pub failures: Vec<Failure>,
    /// Wall-clock time of the run.
    pub elapsed: Duration,
}

/// The seed files: every `*.eqs` file of `dir`, in name order, so that a new spec file
/// becomes a seed without editing the fuzzer.
pub fn seeds_in(dir: &Path) -> Result<Vec<SourceFile>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "eqs"))
        .collect();
    paths.sort();
    let mut files = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        files.push(SourceFile { name, text });
    }
    if files.is_empty() {
        return Err(format!("no .eqs files in {}", dir.display()));
    }
    Ok(files)
}

/// Runs inputs `0..count` of `seed` over the seed files, on every available core.
pub fn run(seeds: &[SourceFile], count: u64, seed: u64) -> Report {
    let corpus = Corpus::new(seeds);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let started = Instant::now();
    quiet_panics();
    let parts: Vec<Report> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let corpus = &corpus;
                s.spawn(move || {
                    QUIET.with(|q| q.set(true));
                    let mut r = Report::default();
                    let mut index = t;
                    while index < count {
                        let files = corpus.input(seed, index);
                        r.inputs += 1;
                        match check(&files) {
                            Outcome::Accepted => r.accepted += 1,
                            Outcome::Rejected => r.rejected += 1,
                            Outcome::Failed(what) => {
                                r.failed += 1;
                                if r.failures.len() < KEPT_FAILURES {
                                    r.failures.push(Failure { index, what, files });
                                }
                            }
                        }
                        index += threads;
                    }
                    r
                })
            })
            .collect();
        handles.into_iter().filter_map(|h| h.join().ok()).collect()
    });
    let mut report = Report::default();
    for p in parts {
        report.inputs += p.inputs;
        report.accepted += p.accepted;
        report.rejected += p.rejected;
        report.failed += p.failed;
        report.failures.extend(p.failures);
    }
    report.failures.sort_by_key(|f| f.index);
    report.failures.truncate(KEPT_FAILURES);
    report.elapsed = started.elapsed();
    report
}

/// Writes each kept failure's files to `dir` (`SEED-INDEX-K.eqs`) and returns the paths.
pub fn save_failures(report: &Report, seed: u64, dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut paths = Vec::new();
    for f in &report.failures {
        for (k, file) in f.files.iter().enumerate() {
            let path = dir.join(format!("{seed}-{}-{k}.eqs", f.index));
            std::fs::write(&path, &file.text)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            paths.push(path);
        }
    }
    Ok(paths)
}

/// `cargo xtask fuzz`: runs the loop over the spec folder, prints a summary, saves failing
/// inputs under `target/fuzz/` and fails if there were any.
pub fn fuzz(count: u64, seed: u64) -> Result<(), String> {
    let root = crate::workspace_root();
    let seeds = seeds_in(&dynamics_spec::spec_dir())?;
    let names: Vec<&str> = seeds.iter().map(|s| s.name.as_str()).collect();
    println!(
        "fuzzing the spec loader: {count} inputs, seed {seed}, seeds {}",
        names.join(" ")
    );
    let report = run(&seeds, count, seed);
    println!(
        "{} inputs in {:.1} s: {} accepted, {} rejected with spanned errors, {} failed",
        report.inputs,
        report.elapsed.as_secs_f64(),
        report.accepted,
        report.rejected,
        report.failed
    );
    if report.failed == 0 {
        return Ok(());
    }
    let paths = save_failures(&report, seed, &root.join("target/fuzz"))?;
    let mut msg = String::new();
    for f in &report.failures {
        msg.push_str(&format!("input {} of seed {seed}: {}\n", f.index, f.what));
    }
    for p in paths {
        msg.push_str(&format!(
            "saved {}\n",
            p.strip_prefix(&root).unwrap_or(&p).display()
        ));
    }
    Err(format!(
        "{msg}error: {} of {} inputs failed",
        report.failed, report.inputs
    ))
}
