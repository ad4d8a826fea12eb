//! Verifies every printed equation against the physics reference and writes ERRATA.md.
//!
//! Each printed equation — a vector component, a σ, an entry of M, a base-parameter
//! definition — is checked on its own: the spec is evaluated with that one equation in its
//! printed form and everything else corrected, and compared with the reference at
//! [`SAMPLES`] seeded random states and physical parameter sets. The residual is
//! `max |spec − reference| / ‖reference quantity‖∞` (the quantity is the whole vector for
//! kinematics, the whole matrix M for its entries and for base parameters), so a small
//! entry of a large matrix is not judged on its own scale.
//!
//! A base parameter is checked through the entries of M that use it: the printed
//! definition of p_k replaces the corrected one, and M is compared with the reference.

use crate::oracle::{set_base_params, set_geometry, set_inertials, set_joints};
use crate::reference::{self, random_geometry, random_inertials};
use crate::rng::Rng;
use dynamics_gen::{BaseParams, Geometry, InertialParams};
use dynamics_spec::{Evaluator, Expr, Group, InputKind, Printed, Spec};
use nalgebra::{Matrix6, Vector3};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// Number of random states and parameter sets per check.
pub const SAMPLES: usize = 1000;
/// A residual at or below this agrees with the reference.
pub const AGREE: f64 = 1e-9;

/// What the check found for one printed equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The printed form agrees with the reference.
    Agrees,
    /// The printed form disagrees; the spec's corrected form agrees.
    Corrected,
    /// The form in force still disagrees with the reference.
    Wrong,
    /// A base parameter that no entry of M uses, so M cannot check it.
    Unused,
    /// A printed entry of C that differs from C derived from the corrected M. The
    /// generated C is the derived one, so the printed form is recorded, not used.
    Differs,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Corrected => "**erratum**, corrected",
            Verdict::Wrong => "**DISAGREES**",
            Verdict::Unused => "unused",
            Verdict::Differs => "**erratum**, not used (C is derived from M)",
        }
    }
}

/// One printed equation and its verdict.
#[derive(Clone, Debug)]
pub struct Row {
    /// Printed equation number.
    pub label: String,
    /// What it defines: `omega2.x`, `eps6 sigma1`, `M13`, `p4`.
    pub what: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Residual of the printed form.
    pub printed: f64,
    /// Residual of the form in force.
    pub corrected: f64,
    /// For an erratum: (printed text, corrected text, reason).
    pub erratum: Option<(String, String, String)>,
    /// The generated value is derived (C from M), not this equation's corrected form.
    pub derived: bool,
}

/// Everything ERRATA.md reports.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// One row per printed equation, in the paper's order.
    pub rows: Vec<Row>,
    /// OCR repairs: (label, what, repair).
    pub ocr: Vec<(String, String, String)>,
    /// Base parameters that no entry of M uses.
    pub unused: Vec<String>,
    /// Pairs of base parameters that are equal for every parameter set.
    pub coincide: Vec<(String, String)>,
}

struct Sample {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    g: Geometry,
    ip: InertialParams,
}

fn samples(seed: u64) -> Vec<Sample> {
    let mut rng = Rng::new(seed);
    (0..SAMPLES)
        .map(|_| Sample {
            q: rng.angles(),
            qd: rng.vec6(-2.0, 2.0),
            qdd: rng.vec6(-5.0, 5.0),
            g: random_geometry(&mut rng),
            ip: random_inertials(&mut rng),
        })
        .collect()
}

fn verdict(printed: f64, corrected: f64) -> Verdict {
    // NaN never agrees.
    let ok = |r: f64| r <= AGREE;
    match (ok(printed), ok(corrected)) {
        (_, false) => Verdict::Wrong,
        (true, true) => Verdict::Agrees,
        (false, true) => Verdict::Corrected,
    }
}

fn rel(diff: f64, scale: f64) -> f64 {
    diff.abs() / scale.max(f64::MIN_POSITIVE)
}

/// The reference vector of a kinematic definition.
fn reference_vector(k: &reference::Kinematics, name: &str) -> Option<Vector3<f64>> {
    let idx = |p: &str| {
        name.strip_prefix(p)
            .and_then(|i| i.parse::<usize>().ok())
            .filter(|i| (1..=6).contains(i))
    };
    if name == "aST" {
        return Some(k.a_tool);
    }
    if let Some(i) = idx("omega") {
        return Some(k.omega[i - 1]);
    }
    if let Some(i) = idx("eps") {
        return Some(k.epsilon[i - 1]);
    }
    idx("aS").map(|i| k.a_com[i - 1])
}

fn erratum_texts(e: Option<&dynamics_spec::Erratum>) -> Option<(String, String, String)> {
    e.map(|e| {
        (
            e.printed_text.clone(),
            e.corrected_text.clone(),
            e.reason.clone(),
        )
    })
}

fn kinematics_rows(spec: &Spec, rows: &mut Vec<Row>) {
    let data = samples(0xA0);
    for (d, def) in spec.group(Group::Kinematics) {
        // Selections to evaluate: each local and each output with a printed form, and none.
        let n_loc = def.locals.len();
        let n_out = def.outputs.len();
        let mut worst_local_printed = vec![0.0f64; n_loc];
        let mut worst_out_printed = vec![0.0f64; n_out];
        let mut worst_out = vec![0.0f64; n_out];
        for s in &data {
            let k = reference::kinematics(&s.q, &s.qd, &s.qdd, &s.g);
            let Some(want) = reference_vector(&k, &def.name) else {
                continue;
            };
            let mut ev = Evaluator::new(spec);
            set_geometry(&mut ev, &s.g);
            set_joints(&mut ev, &s.q, &s.qd, &s.qdd);
            let residuals = |ev: &mut Evaluator<'_>, sel: Printed| -> Vec<f64> {
                ev.use_printed(sel);
                let got = ev.eval_def(d);
                let scale = want
                    .amax()
                    .max(got.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                got.iter()
                    .zip(want.iter())
                    .map(|(g, w)| rel(g - w, scale))
                    .collect()
            };
            let base = residuals(&mut ev, Printed::None);
            for (w, r) in worst_out.iter_mut().zip(&base) {
                *w = w.max(*r);
            }
            for (i, l) in def.locals.iter().enumerate() {
                let r = if l.erratum.is_some() {
                    residuals(&mut ev, Printed::Local(d, i))
                } else {
                    base.clone()
                };
                let m = r.iter().fold(0.0f64, |a, b| a.max(*b));
                worst_local_printed[i] = worst_local_printed[i].max(m);
            }
            for (o, out) in def.outputs.iter().enumerate() {
                let r = if out.erratum.is_some() {
                    residuals(&mut ev, Printed::Output(d, o))[o]
                } else {
                    base[o]
                };
                worst_out_printed[o] = worst_out_printed[o].max(r);
            }
        }
        let vec_worst = worst_out.iter().fold(0.0f64, |a, b| a.max(*b));
        for (i, l) in def.locals.iter().enumerate() {
            let corrected = vec_worst;
            rows.push(Row {
                label: def.where_label.clone().unwrap_or_default(),
                what: format!("{} {}", def.name, l.name),
                verdict: verdict(worst_local_printed[i], corrected),
                printed: worst_local_printed[i],
                corrected,
                erratum: erratum_texts(l.erratum.as_ref()),
                derived: false,
            });
        }
        for (o, out) in def.outputs.iter().enumerate() {
            let axis = out.component.map(String::from).unwrap_or_default();
            rows.push(Row {
                label: out.label.clone(),
                what: format!("{}.{axis}", def.name),
                verdict: verdict(worst_out_printed[o], worst_out[o]),
                printed: worst_out_printed[o],
                corrected: worst_out[o],
                erratum: erratum_texts(out.erratum.as_ref()),
                derived: false,
            });
        }
    }
}

/// Base parameters each definition uses, directly or through other base parameters.
fn param_inputs(spec: &Spec, e: &Expr, out: &mut BTreeSet<u8>) {
    let mut defs = Vec::new();
    e.visit(&mut |x| match x {
        Expr::Input(id) => {
            if let InputKind::BaseParam(k) = id.kind() {
                out.insert(k);
            }
        }
        Expr::Def(i) => defs.push(*i),
        _ => {}
    });
    for i in defs {
        if let Some(k) = spec.defs[i]
            .name
            .strip_prefix('p')
            .and_then(|k| k.parse().ok())
        {
            out.insert(k);
        }
        for o in &spec.defs[i].outputs {
            param_inputs(spec, &o.expr, out);
        }
    }
}

/// p values from the spec's definitions, with one definition optionally in printed form.
fn spec_params(ev: &mut Evaluator<'_>, spec: &Spec, sel: Printed) -> BaseParams {
    ev.use_printed(sel);
    let a: [f64; BaseParams::LEN] = std::array::from_fn(|i| {
        let name = BaseParams::NAMES[i];
        spec.index_of(name)
            .and_then(|d| ev.eval_def(d).first().copied())
            .unwrap_or(f64::NAN)
    });
    BaseParams::from_array(a)
}

fn mass_rows(spec: &Spec, report: &mut Report) {
    let data = samples(0xB0);
    let entries: Vec<(usize, usize, usize)> = spec
        .group(Group::MassMatrix)
        .map(|(d, def)| {
            let b = def.name.as_bytes();
            (d, usize::from(b[1] - b'1'), usize::from(b[2] - b'1'))
        })
        .collect();
    // Which entries of M use each base parameter (directly, or through p4 = … + p2 + …).
    let mut uses: Vec<BTreeSet<u8>> = Vec::new();
    for (d, ..) in &entries {
        let mut direct = BTreeSet::new();
        for o in &spec.defs[*d].outputs {
            param_inputs(spec, &o.expr, &mut direct);
            if let Some(e) = &o.erratum {
                param_inputs(spec, &e.printed, &mut direct);
            }
        }
        let mut all = direct.clone();
        for k in &direct {
            if let Some(pd) = spec.index_of(&format!("p{k}")) {
                for o in &spec.defs[pd].outputs {
                    param_inputs(spec, &o.expr, &mut all);
                }
            }
        }
        uses.push(all);
    }
    let params: Vec<(usize, u8)> = spec
        .group(Group::BaseParams)
        .filter_map(|(d, def)| def.name[1..].parse().ok().map(|k| (d, k)))
        .collect();
    let mut m_printed = vec![0.0f64; entries.len()];
    let mut m_corrected = vec![0.0f64; entries.len()];
    let mut p_printed = vec![0.0f64; params.len()];
    let mut p_corrected = vec![0.0f64; params.len()];
    let mut equal_pairs: Option<Vec<(usize, usize)>> = None;
    for s in &data {
        let m_ref = reference::mass_matrix(&s.q, &s.g, &s.ip);
        let scale = m_ref.amax();
        let mut ev_p = Evaluator::new(spec);
        set_geometry(&mut ev_p, &s.g);
        set_inertials(&mut ev_p, &s.ip);
        let p = spec_params(&mut ev_p, spec, Printed::None);
        let mut ev_m = Evaluator::new(spec);
        set_joints(&mut ev_m, &s.q, &[0.0; 6], &[0.0; 6]);
        set_base_params(&mut ev_m, &p);
        let eval_m = |ev: &mut Evaluator<'_>, sel: Printed| -> Matrix6<f64> {
            ev.use_printed(sel);
            let mut m = Matrix6::from_element(f64::NAN);
            for (d, i, j) in &entries {
                let v = ev.eval_def(*d).first().copied().unwrap_or(f64::NAN);
                m[(*i, *j)] = v;
                m[(*j, *i)] = v;
            }
            m
        };
        let m = eval_m(&mut ev_m, Printed::None);
        for (n, (d, i, j)) in entries.iter().enumerate() {
            let r = rel(m[(*i, *j)] - m_ref[(*i, *j)], scale);
            m_corrected[n] = m_corrected[n].max(r);
            let rp = if spec.defs[*d].outputs[0].erratum.is_some() {
                let mp = eval_m(&mut ev_m, Printed::Output(*d, 0));
                rel(mp[(*i, *j)] - m_ref[(*i, *j)], scale)
            } else {
                r
            };
            m_printed[n] = m_printed[n].max(rp);
        }
        ev_m.use_printed(Printed::None);
        for (n, (d, k)) in params.iter().enumerate() {
            let users: Vec<usize> = (0..entries.len())
                .filter(|&e| uses[e].contains(k))
                .collect();
            let worst = |m: &Matrix6<f64>| {
                users
                    .iter()
                    .map(|&e| {
                        rel(
                            m[(entries[e].1, entries[e].2)] - m_ref[(entries[e].1, entries[e].2)],
                            scale,
                        )
                    })
                    .fold(0.0f64, f64::max)
            };
            let rc = worst(&m);
            p_corrected[n] = p_corrected[n].max(rc);
            let rp = if spec.defs[*d].outputs[0].erratum.is_some() {
                let pp = spec_params(&mut ev_p, spec, Printed::Output(*d, 0));
                let mut ev = Evaluator::new(spec);
                set_joints(&mut ev, &s.q, &[0.0; 6], &[0.0; 6]);
                set_base_params(&mut ev, &pp);
                worst(&eval_m(&mut ev, Printed::None))
            } else {
                rc
            };
            p_printed[n] = p_printed[n].max(rp);
        }
        // Pairs of parameters equal in every sample.
        let a = p.to_array();
        let same =
            |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(f64::MIN_POSITIVE);
        let pairs = equal_pairs.get_or_insert_with(|| {
            (0..a.len())
                .flat_map(|i| (i + 1..a.len()).map(move |j| (i, j)))
                .collect()
        });
        pairs.retain(|&(i, j)| same(a[i], a[j]));
    }
    for (n, (d, ..)) in entries.iter().enumerate() {
        let def = &spec.defs[*d];
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict: verdict(m_printed[n], m_corrected[n]),
            printed: m_printed[n],
            corrected: m_corrected[n],
            erratum: erratum_texts(def.outputs[0].erratum.as_ref()),
            derived: false,
        });
    }
    for (n, (d, k)) in params.iter().enumerate() {
        let def = &spec.defs[*d];
        let used = uses.iter().any(|u| u.contains(k));
        if !used {
            report.unused.push(def.name.clone());
        }
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict: if used {
                verdict(p_printed[n], p_corrected[n])
            } else {
                Verdict::Unused
            },
            printed: p_printed[n],
            corrected: p_corrected[n],
            erratum: erratum_texts(def.outputs[0].erratum.as_ref()),
            derived: false,
        });
    }
    for (i, j) in equal_pairs.unwrap_or_default() {
        report.coincide.push((
            BaseParams::NAMES[i].to_string(),
            BaseParams::NAMES[j].to_string(),
        ));
    }
}

/// Each printed entry of C against C derived from the corrected M (the generated
/// `coriolis_matrix`, itself checked against the reference: C q̇ = bias, Ṁ − 2C skew).
fn coriolis_rows(spec: &Spec, report: &mut Report) {
    let entries: Vec<(usize, usize, usize)> = spec
        .group(Group::Coriolis)
        .map(|(d, def)| {
            let b = def.name.as_bytes();
            (d, usize::from(b[1] - b'1'), usize::from(b[2] - b'1'))
        })
        .collect();
    if entries.is_empty() {
        return;
    }
    let data = samples(0xC0);
    let mut worst = vec![0.0f64; entries.len()];
    for s in &data {
        let p = dynamics_gen::base_parameters(&s.g, &s.ip);
        let c = dynamics_gen::coriolis_matrix(&s.q.into(), &s.qd.into(), &p);
        let scale = c.amax();
        let mut ev = Evaluator::new(spec);
        set_joints(&mut ev, &s.q, &s.qd, &[0.0; 6]);
        set_base_params(&mut ev, &p);
        ev.use_printed(Printed::All);
        for (n, (d, i, j)) in entries.iter().enumerate() {
            let v = ev.eval_def(*d).first().copied().unwrap_or(f64::NAN);
            worst[n] = worst[n].max(rel(v - c[(*i, *j)], scale));
        }
    }
    for (n, (d, ..)) in entries.iter().enumerate() {
        let def = &spec.defs[*d];
        let agrees = worst[n] <= AGREE;
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict: if agrees {
                Verdict::Agrees
            } else {
                Verdict::Differs
            },
            printed: worst[n],
            corrected: 0.0,
            erratum: None,
            derived: true,
        });
    }
}

/// `# OCR:` comments of the spec files, each with the statement that follows it.
fn ocr_repairs(spec: &Spec) -> Vec<(String, String, String)> {
    // Anchors: (file, line, label, what) of every definition, local and output.
    let mut anchors: Vec<(String, usize, String, String)> = Vec::new();
    for def in &spec.defs {
        let (file, line) = def
            .location
            .rsplit_once(':')
            .map_or((def.location.as_str(), 0), |(f, l)| {
                (f, l.parse().unwrap_or(0))
            });
        anchors.push((file.to_string(), line, def.label.clone(), def.name.clone()));
        for l in &def.locals {
            anchors.push((
                file.to_string(),
                l.line,
                def.where_label.clone().unwrap_or_default(),
                format!("{} {}", def.name, l.name),
            ));
        }
        for o in &def.outputs {
            let what = o
                .component
                .map_or_else(|| def.name.clone(), |a| format!("{}.{a}", def.name));
            anchors.push((file.to_string(), o.line, o.label.clone(), what));
        }
    }
    anchors.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
    let mut files: Vec<&String> = anchors.iter().map(|a| &a.0).collect();
    files.dedup();
    let mut out = Vec::new();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for file in files {
        let Ok(text) = std::fs::read_to_string(root.join(file)) else {
            continue;
        };
        let lines: Vec<&str> = text.lines().collect();
        let mut n = 0;
        while n < lines.len() {
            let t = lines[n].trim_start();
            if let Some(rest) = t.strip_prefix("# OCR:") {
                let mut repair = rest.trim().to_string();
                // A repair note may continue on following comment lines.
                while n + 1 < lines.len() {
                    let next = lines[n + 1].trim_start();
                    if next.starts_with('#')
                        && !next.starts_with("# OCR:")
                        && !next.starts_with("# As printed")
                        && !next.starts_with("# NOTE")
                    {
                        repair.push(' ');
                        repair.push_str(next.trim_start_matches('#').trim());
                        n += 1;
                    } else {
                        break;
                    }
                }
                let line = n + 1;
                if let Some(a) = anchors.iter().find(|a| &a.0 == file && a.1 > line) {
                    out.push((a.2.clone(), a.3.clone(), repair));
                }
            }
            n += 1;
        }
    }
    out
}

/// Runs every check.
pub fn verify(spec: &Spec) -> Report {
    let mut report = Report::default();
    kinematics_rows(spec, &mut report.rows);
    mass_rows(spec, &mut report);
    coriolis_rows(spec, &mut report);
    report.ocr = ocr_repairs(spec);
    report
}

fn fmt_res(r: f64) -> String {
    if r.is_nan() {
        "NaN".into()
    } else if r < 1e-12 {
        "< 1e-12".into()
    } else {
        format!("{r:.1e}")
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// ERRATA.md.
pub fn markdown(report: &Report) -> String {
    let mut s = String::new();
    let count = |v: Verdict| report.rows.iter().filter(|r| r.verdict == v).count();
    let _ = writeln!(
        s,
        "<!-- @generated by `cargo xtask verify` from dynamics-spec/spec/*.eqs and the physics reference; do not edit. -->"
    );
    let _ = writeln!(s, "# Errata of the appendix\n");
    let _ = writeln!(
        s,
        "Every printed equation, checked against the independent physics reference (`tests/src/reference.rs`, built from \
         `shared/robot-model.md` only) at {SAMPLES} seeded random states and physical parameter sets. Each equation is \
         checked on its own: printed, with everything else in its corrected form. Residual = max |spec − reference| / \
         ‖reference quantity‖∞ (the whole vector for Part A, the whole matrix M for its entries and for base parameters, \
         which are checked through the entries of M that use them). A residual ≤ {AGREE:.0e} agrees.\n"
    );
    let _ = writeln!(
        s,
        "Summary: {} printed equations; {} agree as printed, {} are errata of the paper (corrected in the spec), {} printed entries of C differ from C derived from M, {} still disagree, {} base parameters are unused by M; {} OCR repairs (below, not errors of the paper).\n",
        report.rows.len(),
        count(Verdict::Agrees),
        count(Verdict::Corrected),
        count(Verdict::Differs),
        count(Verdict::Wrong),
        count(Verdict::Unused),
        report.ocr.len()
    );
    let _ = writeln!(s, "## Every printed equation\n");
    let _ = writeln!(
        s,
        "| label | equation | verdict | residual as printed | residual corrected | what is wrong |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for r in &report.rows {
        let why = r.erratum.as_ref().map(|e| cell(&e.2)).unwrap_or_default();
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {} | {} |",
            r.label,
            r.what,
            r.verdict.text(),
            fmt_res(r.printed),
            if r.derived {
                "derived from M".to_string()
            } else {
                fmt_res(r.corrected)
            },
            why
        );
    }
    let _ = writeln!(s, "\n## Errata in detail\n");
    for r in report.rows.iter().filter(|r| r.erratum.is_some()) {
        if let Some((printed, corrected, why)) = &r.erratum {
            let _ = writeln!(s, "### ({}) `{}`\n", r.label, r.what);
            let _ = writeln!(s, "{why}\n");
            let _ = writeln!(
                s,
                "Printed (residual {}):\n\n```text\n{printed}\n```\n",
                fmt_res(r.printed)
            );
            let _ = writeln!(
                s,
                "Correct (residual {}):\n\n```text\n{corrected}\n```\n",
                fmt_res(r.corrected)
            );
        }
    }
    let _ = writeln!(s, "## OCR repairs (not errors of the paper)\n");
    let _ = writeln!(
        s,
        "Brackets lost or misplaced by OCR, and 6-row matrices joined, placed as the printed structure requires.\n"
    );
    let _ = writeln!(s, "| label | equation | repair |");
    let _ = writeln!(s, "|---|---|---|");
    for (label, what, repair) in &report.ocr {
        let _ = writeln!(s, "| {label} | `{what}` | {} |", cell(repair));
    }
    let _ = writeln!(s, "\n## Base parameters\n");
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let _ = writeln!(
        s,
        "- Defined but used by no entry of M: {}.",
        list(&report.unused)
    );
    let pairs: Vec<String> = report
        .coincide
        .iter()
        .map(|(a, b)| format!("{a} = {b}"))
        .collect();
    let _ = writeln!(
        s,
        "- Equal for every parameter set (cannot be identified separately): {}.",
        list(&pairs)
    );
    s
}

/// Path of ERRATA.md.
pub fn errata_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../ERRATA.md")
}
