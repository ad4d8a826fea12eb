//! Every printed equation of the appendix (A.1–A.26, B.1–B.109) is in the spec exactly
//! once, under the name the paper gives it, and nothing else is but the section derived
//! here (gravity, D.1–D.13).
//!
//! The expected list is written from the paper's numbering, not from the spec.

use dynamics_spec::load_appendix;

/// (what, label) for every printed equation, in the paper's order.
fn printed() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = Vec::new();
    let mut push = |what: &str, label: &str| v.push((what.to_string(), label.to_string()));
    for i in 1..=6 {
        push(&format!("omega{i}"), &format!("A.{i}"));
    }
    // ε is numbered from A.1 again; its σ's have numbers of their own.
    for (what, label) in [
        ("eps1", "A.1"),
        ("eps2", "A.2"),
        ("eps3", "A.3"),
        ("eps4", "A.4"),
        ("eps4 where", "A.5"),
        ("eps5", "A.6"),
        ("eps6", "A.7"),
        ("eps6 where", "A.8"),
        ("aS1", "A.9"),
        ("aS2", "A.10"),
        ("aS3", "A.11"),
        ("aS3 where", "A.12"),
        ("aS4", "A.13"),
        ("aS4 where", "A.14"),
        ("aS5", "A.15"),
        ("aS5 where", "A.16"),
        ("aS6", "A.17"),
        ("aS6.x", "A.18"),
        ("aS6.y", "A.19"),
        ("aS6.z", "A.20"),
        ("aS6 where", "A.21"),
        ("aST", "A.22"),
        ("aST.x", "A.23"),
        ("aST.y", "A.24"),
        ("aST.z", "A.25"),
        ("aST where", "A.26"),
        ("matrix M", "B.1"),
    ] {
        push(what, label);
    }
    let mut b = 2;
    for i in 1..=6 {
        for j in i..=6 {
            push(&format!("M{i}{j}"), &format!("B.{b}"));
            b += 1;
        }
    }
    for k in (1..=51).filter(|&k| k != 8) {
        push(&format!("p{k}"), &format!("B.{b}"));
        b += 1;
    }
    assert_eq!(b, 73, "B.2–B.72");
    push("matrix C", "B.73");
    b = 74;
    for i in 1..=6 {
        for j in 1..=6 {
            push(&format!("C{i}{j}"), &format!("B.{b}"));
            b += 1;
        }
    }
    assert_eq!(b, 110, "B.74–B.109");
    v
}

/// The section derived here, not in the paper: gravity parameters and G (D.1–D.13).
fn derived() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for k in 1..=7 {
        v.push((format!("pg{k}"), format!("D.{k}")));
    }
    for i in 1..=6 {
        v.push((format!("G{i}"), format!("D.{}", 7 + i)));
    }
    v
}

/// (what, label) for everything the spec defines.
fn transcribed() -> Vec<(String, String)> {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let mut v = Vec::new();
    for m in &spec.matrices {
        v.push((format!("matrix {}", m.name), m.label.clone()));
    }
    for d in &spec.defs {
        v.push((d.name.clone(), d.label.clone()));
        for o in &d.outputs {
            if o.label != d.label {
                let axis = o.component.map(String::from).unwrap_or_default();
                v.push((format!("{}.{axis}", d.name), o.label.clone()));
            }
        }
        if let Some(w) = &d.where_label {
            v.push((format!("{} where", d.name), w.clone()));
        }
    }
    v
}

#[test]
fn every_printed_equation_is_transcribed_exactly_once() {
    let mut want = printed();
    want.extend(derived());
    let mut got = transcribed();
    want.sort();
    got.sort();
    let missing: Vec<_> = want.iter().filter(|w| !got.contains(w)).collect();
    let extra: Vec<_> = got.iter().filter(|g| !want.contains(g)).collect();
    let mut dup = got.clone();
    dup.dedup();
    assert!(missing.is_empty(), "missing from the spec: {missing:?}");
    assert!(extra.is_empty(), "in the spec but not printed: {extra:?}");
    assert_eq!(dup.len(), got.len(), "an equation is transcribed twice");
    assert_eq!(got.len(), 6 + 27 + 21 + 50 + 37 + 13);
}
