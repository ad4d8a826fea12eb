//! Verifies every printed equation against the physics reference and writes ERRATA.md.
//!
//! Each printed equation — a vector component, a σ, an entry of M, a base-parameter
//! definition — is checked on its own: the spec is evaluated with that one equation in its
//! printed form and everything else corrected, and compared with the reference at
//! [`SAMPLES`] seeded random states and physical parameter sets. One residual is used
//! throughout, in the table and in every reason: `max |spec − reference| / ‖reference‖∞`,
//! where the reference is the whole quantity the equation is part of (the vector for Part
//! A, the matrix M for its entries and for base parameters, the matrix C for its entries,
//! the vector G for the derived gravity), so a small entry of a large matrix is not judged
//! on its own scale.
//!
//! A base parameter is checked on its own, independently of the entries of M and of the
//! other parameters' definitions: its printed and its corrected definition against the
//! values of p_k that single entries of the reference's M imply (`base_fit`: each entry of
//! M fitted over the functions of q that multiply each parameter in the corrected M); the
//! entry that agrees best counts, so one wrong entry of M cannot flip a parameter's
//! verdict that another entry also isolates (see `param_checks`).
//! A printed entry of C is compared with the Christoffel C of the corrected M and with
//! that of the printed M, which tells an error of the paper's C apart from one it
//! inherited from the paper's M.
//!
//! Every row is also proven exactly against the dynamics derived from the model section
//! ([`crate::proofs`]); a proof and the sampled residual must agree on every row, or
//! verify fails.
//!
//! [`run`] is the `verify` command: the binary is a thin wrapper, so that its exit status
//! and messages are tested as a library function.

use crate::base_fit::BaseFit;
use crate::double_double::DoubleDouble as Dd;
use crate::high_precision::Dual;
use crate::oracle::{set_base_params, set_geometry, set_inertials, set_joints};
use crate::proofs::{LONG_TERMS, Proof, Proofs, RowProof, SHORT_TERMS};
use crate::reference::{self, random_geometry, random_inertials};
use crate::rng::Rng;
use dynamics_gen::{BaseParams, Geometry, InertialParams};
use dynamics_spec::{
    Annotated, Definition, Evaluator, Expr, Group, INPUTS, InputId, InputKind, Key, Number,
    Printed, Spec,
};
use nalgebra::{Matrix6, Vector3, Vector6};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Number of random states and parameter sets per check.
pub const SAMPLES: usize = 1000;
/// A residual at or below this agrees with the reference.
pub const AGREE: f64 = 1e-9;
/// The longest first sentence of a `because` reason: it is the erratum's line in the list
/// at the top of ERRATA.md, which must stay readable.
pub const MAX_SUMMARY: usize = 300;

/// What the check found for one equation.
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
    /// A printed entry of C that differs from the C of the corrected M but is the C of the
    /// printed M: its error comes from M. (The generated C is derived, not this entry.)
    InheritedFromM,
    /// A printed entry of C that agrees with neither the C of the corrected M nor that of
    /// the printed M: an error of the printed C itself.
    WrongInC,
}

/// One checked equation and its verdict.
#[derive(Clone, Debug)]
pub struct Row {
    /// Equation number (printed, or D.n for the derived gravity).
    pub label: String,
    /// What it defines: `omega2.x`, `eps6 sigma1`, `M13`, `p4`, `C12`, `G3`.
    pub what: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Residual of the printed form (for C: against the C of the corrected M).
    pub printed: f64,
    /// Residual of the form in force (for C: against the C of the printed M).
    pub corrected: f64,
    /// For an erratum: (printed text, corrected text, reason).
    pub erratum: Option<(String, String, String)>,
    /// The generated value is derived (C from M), not this equation's corrected form.
    pub derived: bool,
    /// One line on what is wrong, or why the verdict holds; empty when nothing needs saying.
    pub why: String,
}

/// Everything ERRATA.md reports.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// One row per printed equation, in the paper's order.
    pub rows: Vec<Row>,
    /// One row per derived (not printed) gravity definition.
    pub derived_rows: Vec<Row>,
    /// OCR repairs: (label, what, repair).
    pub ocr: Vec<(String, String, String)>,
    /// Base parameters that no entry of M uses.
    pub unused: Vec<String>,
    /// Pairs of base parameters that are equal for every parameter set.
    pub coincide: Vec<(String, String)>,
    /// Base parameters the corrected M uses but no printed entry of M does, with the
    /// entries that need them.
    pub missing_from_printed: Vec<(String, Vec<String>)>,
    /// Per row i of C: residual of the printed (C q̇)_i against the true one, scale ‖C q̇‖∞.
    pub c_times_qd: Vec<f64>,
    /// Residual of the Christoffel C of the corrected M, computed here, against the
    /// generated `coriolis_matrix`: the check of the method.
    pub c_method: f64,
    /// Off-diagonal printed entries of C that would agree under the transposed convention
    /// (C_ji of the corrected or the printed M), and how many there are.
    pub c_transposed: (Vec<String>, usize),
    /// The exact proofs of every row, by its `what` (see [`crate::proofs`]).
    pub proofs: Proofs,
}

impl Report {
    /// The equations in force that disagree with the reference: `(label) what: residual`.
    pub fn disagreeing(&self) -> Vec<String> {
        self.rows
            .iter()
            .chain(&self.derived_rows)
            .filter_map(|r| {
                let sampled = (r.verdict == Verdict::Wrong)
                    .then(|| format!("residual {}", fmt_res(r.corrected)));
                let found: Vec<String> = sampled
                    .into_iter()
                    .chain(self.proven_wrong_in_force(r))
                    .collect();
                (!found.is_empty())
                    .then(|| format!("({}) {}: {}", r.label, r.what, found.join("; ")))
            })
            .collect()
    }
}

/// Why the verifier could not give every definition a verdict.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerifyError(pub Vec<String>);

impl std::fmt::Display for VerifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "error: {e}")?;
        }
        Ok(())
    }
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

/// Which reference vector a kinematic definition is checked against.
#[derive(Clone, Copy, Debug)]
pub(crate) enum KinematicQuantity {
    Omega(usize),
    Epsilon(usize),
    ComAcceleration(usize),
    ToolAcceleration,
}

impl KinematicQuantity {
    pub(crate) fn of(key: Key) -> Option<Self> {
        // The reference has six links.
        if key.link().is_some_and(|i| i >= 6) {
            return None;
        }
        match key {
            Key::Omega(_) => key.link().map(Self::Omega),
            Key::Epsilon(_) => key.link().map(Self::Epsilon),
            Key::ComAcceleration(_) => key.link().map(Self::ComAcceleration),
            Key::ToolAcceleration => Some(Self::ToolAcceleration),
            _ => None,
        }
    }

    fn get(self, k: &reference::Kinematics) -> Vector3<f64> {
        match self {
            Self::Omega(i) => k.omega[i],
            Self::Epsilon(i) => k.epsilon[i],
            Self::ComAcceleration(i) => k.a_com[i],
            Self::ToolAcceleration => k.a_tool,
        }
    }
}

/// Every definition must have a reference check; one without is an error, never "agrees".
fn coverage(spec: &Spec) -> Vec<String> {
    let mut errors = Vec::new();
    for def in &spec.defs {
        let checked = match def.group {
            Group::Kinematics => KinematicQuantity::of(def.key).is_some(),
            Group::MassMatrix | Group::Coriolis => def.key.entry().is_some(),
            Group::BaseParams => BaseParams::NAMES.contains(&def.name.as_str()),
            Group::GravityParams => matches!(def.key, Key::GravityParam(_)),
            Group::Gravity => def.key.gravity_joint().is_some(),
        };
        if !checked {
            errors.push(format!(
                "{} ({}) at {} has no reference check: the verifier cannot give it a verdict",
                def.name, def.label, def.location
            ));
        }
    }
    errors
}

/// The first sentence of a reason: the erratum's one line in ERRATA.md.
fn summary(def: &Definition, what: &str, reason: &str) -> Result<String, String> {
    let first = reason
        .find(". ")
        .map_or(reason, |i| &reason[..i])
        .trim_end_matches('.');
    if first.chars().count() > MAX_SUMMARY {
        return Err(format!(
            "the reason of {what} ({}) at {} starts with a sentence of {} characters; its first sentence is the erratum's line in ERRATA.md and may have at most {MAX_SUMMARY}",
            def.label,
            def.location,
            first.chars().count()
        ));
    }
    Ok(first.to_string())
}

/// The texts of an erratum and the one line that summarises it.
fn erratum_texts(
    def: &Definition,
    what: &str,
    e: Option<&dynamics_spec::Erratum>,
    errors: &mut Vec<String>,
) -> (Option<(String, String, String)>, String) {
    let Some(e) = e else {
        return (None, String::new());
    };
    let why = summary(def, what, &e.reason).unwrap_or_else(|msg| {
        errors.push(msg);
        String::new()
    });
    (
        Some((
            e.printed_text.clone(),
            e.corrected_text.clone(),
            e.reason.clone(),
        )),
        why,
    )
}

fn kinematics_rows(spec: &Spec, rows: &mut Vec<Row>, errors: &mut Vec<String>) {
    let data = samples(0xA0);
    for (d, def) in spec.group(Group::Kinematics) {
        // `coverage` has made sure that every kinematic definition has a reference.
        let Some(quantity) = KinematicQuantity::of(def.key) else {
            continue;
        };
        let n_loc = def.locals.len();
        let n_out = def.outputs.len();
        let mut worst_local_printed = vec![0.0f64; n_loc];
        let mut worst_out_printed = vec![0.0f64; n_out];
        let mut worst_out = vec![0.0f64; n_out];
        for s in &data {
            let k = reference::kinematics(&s.q, &s.qd, &s.qdd, &s.g);
            let want = quantity.get(&k);
            let mut ev = Evaluator::new(spec);
            set_geometry(&mut ev, &s.g);
            set_joints(&mut ev, &s.q, &s.qd, &s.qdd);
            let scale = want.amax();
            let residuals = |ev: &mut Evaluator<'_>, sel: Printed| -> Vec<f64> {
                ev.use_printed(sel);
                let got = ev.eval_def(d);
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
            let what = format!("{} {}", def.name, l.name);
            let (erratum, why) = erratum_texts(def, &what, l.erratum.as_ref(), errors);
            rows.push(Row {
                label: def.where_label.clone().unwrap_or_default(),
                verdict: verdict(worst_local_printed[i], vec_worst),
                printed: worst_local_printed[i],
                corrected: vec_worst,
                erratum,
                derived: false,
                why,
                what,
            });
        }
        for (o, out) in def.outputs.iter().enumerate() {
            let axis = out.component.map(String::from).unwrap_or_default();
            let what = format!("{}.{axis}", def.name);
            let (erratum, why) = erratum_texts(def, &what, out.erratum.as_ref(), errors);
            rows.push(Row {
                label: out.label.clone(),
                verdict: verdict(worst_out_printed[o], worst_out[o]),
                printed: worst_out_printed[o],
                corrected: worst_out[o],
                erratum,
                derived: false,
                why,
                what,
            });
        }
    }
}

/// Parameters (base or gravity, by `pick`) each expression uses, directly or through the
/// definitions of other parameters.
fn param_inputs(spec: &Spec, e: &Expr, pick: fn(InputKind) -> Option<u8>, out: &mut BTreeSet<u8>) {
    let mut defs = Vec::new();
    e.visit(&mut |x| match x {
        Expr::Input(id) => {
            if let Some(k) = pick(id.kind()) {
                out.insert(k);
            }
        }
        Expr::Def(i) => defs.push(*i),
        _ => {}
    });
    for i in defs {
        if let Some(k) = spec.defs[i].key.base_param() {
            out.insert(k);
        }
        for o in &spec.defs[i].outputs {
            param_inputs(spec, &o.expr, pick, out);
        }
    }
}

fn base_param(k: InputKind) -> Option<u8> {
    match k {
        InputKind::BaseParam(k) => Some(k),
        _ => None,
    }
}

fn gravity_param(k: InputKind) -> Option<u8> {
    match k {
        InputKind::GravityParam(k) => Some(k),
        _ => None,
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

/// Entries `(definition, row, column)` of a matrix group.
pub(crate) fn matrix_entries(spec: &Spec, group: Group) -> Vec<(usize, usize, usize)> {
    spec.group(group)
        .filter_map(|(d, def)| def.key.entry().map(|(i, j)| (d, i, j)))
        .collect()
}

/// (parameter checked, parameter whose value checks it, entry of M giving that value),
/// the first two as indices into the verifier's parameter list and `BaseParams::NAMES`.
type WitnessKey = (usize, usize, (usize, usize));

/// The residuals of one base parameter's definition against the values the reference's M
/// implies for it, and how it was checked.
struct ParamCheck {
    printed: f64,
    corrected: f64,
    how: String,
}

/// Each base parameter's definition against the physics, independently of every other
/// definition: p_k's value, from its printed or its corrected definition, against the
/// values of p_k that single entries of the reference's M imply ([`BaseFit`]: each entry
/// of M fitted over the functions of q that multiply each parameter in the corrected M).
/// The residual is that of the entry that agrees best (max over the samples, relative to
/// ‖M‖∞ as everywhere), so an error in one entry of M, which that entry's own row reports,
/// changes no parameter's verdict that another entry isolates. A parameter that no entry
/// isolates but that acts inside one that is (p2, p9, p26 inside p4) is checked through that
/// one's values, with its own definition printed and the other's corrected. `None` for a
/// parameter neither way reaches.
fn param_checks(spec: &Spec, params: &[(usize, u8)], data: &[Sample]) -> Vec<Option<ParamCheck>> {
    let fit = BaseFit::new(spec);
    let index = |k: u8| BaseParams::NAMES.iter().position(|n| *n == format!("p{k}"));
    // For each parameter: the parameters whose values check it (itself, or those whose
    // definitions use it), as indices into `BaseParams::NAMES`.
    let through: Vec<Vec<usize>> = params
        .iter()
        .map(|&(_, k)| {
            let Some(i) = index(k) else {
                return Vec::new();
            };
            if fit.isolated(i) {
                return vec![i];
            }
            params
                .iter()
                .filter(|&&(d, j)| {
                    let mut used = BTreeSet::new();
                    for o in &spec.defs[d].outputs {
                        param_inputs(spec, &o.expr, base_param, &mut used);
                    }
                    j != k && used.contains(&k)
                })
                .filter_map(|&(_, j)| index(j))
                .filter(|&j| fit.isolated(j))
                .collect()
        })
        .collect();
    // worst[(parameter, via, entry)] = (printed, corrected): max over the samples.
    let mut worst: BTreeMap<WitnessKey, (f64, f64)> = BTreeMap::new();
    for s in data {
        let (estimates, scale) = fit.estimates(&s.g, &s.ip);
        let mut ev = Evaluator::new(spec);
        set_geometry(&mut ev, &s.g);
        set_inertials(&mut ev, &s.ip);
        let corrected = spec_params(&mut ev, spec, Printed::None).to_array();
        for (n, &(d, _)) in params.iter().enumerate() {
            let printed = if spec.defs[d].outputs[0].erratum.is_some() {
                spec_params(&mut ev, spec, Printed::Output(d, 0)).to_array()
            } else {
                corrected
            };
            for &j in &through[n] {
                for e in &estimates[j] {
                    let w = worst.entry((n, j, e.entry)).or_insert((0.0, 0.0));
                    // NaN never agrees: f64::max would drop it.
                    let r = |v: f64| {
                        let r = rel(v - e.value, scale);
                        if r.is_nan() { f64::INFINITY } else { r }
                    };
                    w.0 = w.0.max(r(printed[j]));
                    w.1 = w.1.max(r(corrected[j]));
                }
            }
        }
    }
    (0..params.len())
        .map(|n| {
            let of_n: Vec<(&WitnessKey, &(f64, f64))> =
                worst.range((n, 0, (0, 0))..(n + 1, 0, (0, 0))).collect();
            let best = |pick: fn(&(f64, f64)) -> f64| {
                of_n.iter()
                    .map(|(_, w)| pick(w))
                    .fold(f64::INFINITY, f64::min)
            };
            let (printed, corrected) = (best(|w| w.0), best(|w| w.1));
            let (key, _) = of_n.iter().min_by(|a, b| a.1.1.total_cmp(&b.1.1))?;
            let (_, j, _) = **key;
            let entries: BTreeSet<String> = of_n
                .iter()
                .map(|((_, _, (a, b)), _)| format!("M{}{}", a + 1, b + 1))
                .collect();
            let list = entries.into_iter().collect::<Vec<_>>().join(", ");
            // A parameter isolated by M needs no word (the method is ERRATA.md's preamble).
            let how = if index(params[n].1) == Some(j) {
                String::new()
            } else {
                format!(
                    "acts only inside {}, checked through its values in {list}",
                    BaseParams::NAMES[j]
                )
            };
            Some(ParamCheck {
                printed,
                corrected,
                how,
            })
        })
        .collect()
}

/// The base parameters' verdicts alone, from the first `samples` of the verifier's states:
/// `None` for a parameter that no entry of M reaches (unused). For tests that the verdicts
/// do not depend on the entries of M, without the cost of a whole [`verify`].
pub fn base_parameter_verdicts(spec: &Spec, samples: usize) -> Vec<(String, Option<Verdict>)> {
    let params: Vec<(usize, u8)> = spec
        .group(Group::BaseParams)
        .filter_map(|(d, def)| def.name[1..].parse().ok().map(|k| (d, k)))
        .collect();
    let mut data = self::samples(0xB0);
    data.truncate(samples);
    params
        .iter()
        .zip(param_checks(spec, &params, &data))
        .map(|((d, _), c)| {
            (
                spec.defs[*d].name.clone(),
                c.map(|c| verdict(c.printed, c.corrected)),
            )
        })
        .collect()
}

fn mass_rows(spec: &Spec, report: &mut Report, errors: &mut Vec<String>) {
    let data = samples(0xB0);
    let entries = matrix_entries(spec, Group::MassMatrix);
    // Which entries of M use each base parameter (directly, or through p4 = … + p2 + …),
    // in the corrected form or the printed one; and which the printed M uses directly.
    let mut uses: Vec<BTreeSet<u8>> = Vec::new();
    let mut used_corrected: Vec<BTreeSet<u8>> = Vec::new();
    let mut used_printed: BTreeSet<u8> = BTreeSet::new();
    for (d, ..) in &entries {
        let mut direct = BTreeSet::new();
        let mut corrected = BTreeSet::new();
        for o in &spec.defs[*d].outputs {
            param_inputs(spec, &o.expr, base_param, &mut direct);
            param_inputs(spec, &o.expr, base_param, &mut corrected);
            match &o.erratum {
                Some(e) => {
                    param_inputs(spec, &e.printed, base_param, &mut direct);
                    param_inputs(spec, &e.printed, base_param, &mut used_printed);
                }
                None => param_inputs(spec, &o.expr, base_param, &mut used_printed),
            }
        }
        let mut all = direct.clone();
        for k in &direct {
            if let Some(pd) = spec.index_of(&format!("p{k}")) {
                for o in &spec.defs[pd].outputs {
                    param_inputs(spec, &o.expr, base_param, &mut all);
                }
            }
        }
        uses.push(all);
        used_corrected.push(corrected);
    }
    let all_corrected: BTreeSet<u8> = used_corrected.iter().flatten().copied().collect();
    for k in all_corrected.difference(&used_printed) {
        let needing: Vec<String> = entries
            .iter()
            .zip(&used_corrected)
            .filter(|(_, u)| u.contains(k))
            .map(|((d, ..), _)| spec.defs[*d].name.clone())
            .collect();
        report.missing_from_printed.push((format!("p{k}"), needing));
    }
    let params: Vec<(usize, u8)> = spec
        .group(Group::BaseParams)
        .filter_map(|(d, def)| def.name[1..].parse().ok().map(|k| (d, k)))
        .collect();
    let mut m_printed = vec![0.0f64; entries.len()];
    let mut m_corrected = vec![0.0f64; entries.len()];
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
        let (erratum, why) = erratum_texts(def, &def.name, def.outputs[0].erratum.as_ref(), errors);
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict: verdict(m_printed[n], m_corrected[n]),
            printed: m_printed[n],
            corrected: m_corrected[n],
            erratum,
            derived: false,
            why,
        });
    }
    let checks = param_checks(spec, &params, &data);
    for ((d, k), check) in params.iter().zip(checks) {
        let def = &spec.defs[*d];
        let used = uses.iter().any(|u| u.contains(k));
        if !used {
            report.unused.push(def.name.clone());
        }
        let (erratum, mut why) =
            erratum_texts(def, &def.name, def.outputs[0].erratum.as_ref(), errors);
        let (verdict, printed, corrected) = match (&check, used) {
            (Some(c), true) => {
                if why.is_empty() {
                    why = c.how.clone();
                }
                (verdict(c.printed, c.corrected), c.printed, c.corrected)
            }
            (None, false) => {
                if why.is_empty() {
                    why = "used by no entry of M, so M cannot check it".to_string();
                }
                (Verdict::Unused, 0.0, 0.0)
            }
            (Some(_), false) | (None, true) => {
                errors.push(format!(
                    "{} ({}) at {}: {}",
                    def.name,
                    def.label,
                    def.location,
                    if used {
                        "used by M, but isolated by no entry of M, directly or through a parameter that uses it"
                    } else {
                        "used by no entry of M, yet an entry isolates it"
                    }
                ));
                (Verdict::Wrong, f64::NAN, f64::NAN)
            }
        };
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict,
            printed,
            corrected,
            erratum,
            derived: false,
            why,
        });
    }
    for (i, j) in equal_pairs.unwrap_or_default() {
        report.coincide.push((
            BaseParams::NAMES[i].to_string(),
            BaseParams::NAMES[j].to_string(),
        ));
    }
}

/// M and ∂M/∂q_k from the spec's entries, in printed or corrected form: the interpreter
/// run on dual numbers (forward-mode differentiation, `high_precision::Dual`), so the
/// derivatives are exact up to rounding and the Christoffel symbols need no step size and
/// no looser tolerance.
fn dual_mass(
    spec: &Spec,
    entries: &[(usize, usize, usize)],
    inputs: &[f64],
    printed: bool,
) -> [[Dual; 6]; 6] {
    let mut ev: Evaluator<'_, Dual> = Evaluator::with_number(spec);
    for (i, &x) in inputs.iter().enumerate() {
        let id = InputId(i as u16);
        let mut v = Dual::from_f64(x);
        if let InputKind::Q(k) = id.kind() {
            v.d[usize::from(k) - 1] = Dd::from_f64(1.0);
        }
        ev.set(id, v);
    }
    ev.use_printed(if printed { Printed::All } else { Printed::None });
    let nan = Dual::from_f64(f64::NAN);
    let mut m = [[nan; 6]; 6];
    for &(d, i, j) in entries {
        let v = ev.eval_def(d).first().copied().unwrap_or(nan);
        m[i][j] = v;
        m[j][i] = v;
    }
    m
}

/// C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, the convention of the
/// generated `coriolis_matrix` (Ṁ − 2C skew-symmetric).
fn christoffel(m: &[[Dual; 6]; 6], qd: &[f64; 6]) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| {
        (0..6)
            .map(|k| {
                let d = m[i][j].d[k] + m[i][k].d[j] - m[j][k].d[i];
                0.5 * d.to_f64() * qd[k]
            })
            .sum()
    })
}

fn entry_list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// Each printed entry of C against the Christoffel C of the corrected M and of the
/// printed M.
fn coriolis_rows(spec: &Spec, report: &mut Report, errors: &mut Vec<String>) {
    let entries = matrix_entries(spec, Group::Coriolis);
    if entries.is_empty() {
        return;
    }
    let m_entries = matrix_entries(spec, Group::MassMatrix);
    let m_errata: Vec<(usize, usize, String)> = m_entries
        .iter()
        .filter(|(d, ..)| spec.defs[*d].outputs.iter().any(|o| o.erratum.is_some()))
        .map(|(d, i, j)| (*i, *j, spec.defs[*d].name.clone()))
        .collect();
    let data = samples(0xC0);
    let mut vs_corrected = vec![0.0f64; entries.len()];
    let mut vs_printed = vec![0.0f64; entries.len()];
    // The same against the transposes: is the printed C written in the other convention?
    let mut vs_transposed = vec![0.0f64; entries.len()];
    // For each entry of C, which errata of M change it (their printed form alone).
    let mut reached_by: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); entries.len()];
    let mut rows_cqd = [0.0f64; 6];
    let mut method = 0.0f64;
    let mut inputs = vec![f64::NAN; INPUTS.len()];
    let index = |name: &str| {
        INPUTS
            .iter()
            .position(|i| i.name == name)
            .unwrap_or_else(|| panic!("the spec has no input named {name}"))
    };
    let q_idx: Vec<usize> = (1..=6).map(|i| index(&format!("q{i}"))).collect();
    let p_idx: Vec<usize> = BaseParams::NAMES.iter().map(|n| index(n)).collect();
    for s in &data {
        let p = dynamics_gen::base_parameters(&s.g, &s.ip);
        for (k, &i) in q_idx.iter().enumerate() {
            inputs[i] = s.q[k];
        }
        for (&i, v) in p_idx.iter().zip(p.to_array()) {
            inputs[i] = v;
        }
        let m_corr = dual_mass(spec, &m_entries, &inputs, false);
        let m_pr = dual_mass(spec, &m_entries, &inputs, true);
        let c_corr = christoffel(&m_corr, &s.qd);
        let c_pr = christoffel(&m_pr, &s.qd);
        let c_gen = dynamics_gen::coriolis_matrix(&s.q.into(), &s.qd.into(), &p);
        method = method.max((c_corr - c_gen).amax() / c_gen.amax().max(f64::MIN_POSITIVE));
        let mut ev = Evaluator::new(spec);
        set_joints(&mut ev, &s.q, &s.qd, &[0.0; 6]);
        set_base_params(&mut ev, &p);
        ev.use_printed(Printed::All);
        let mut c_book = Matrix6::from_element(f64::NAN);
        for (n, (d, i, j)) in entries.iter().enumerate() {
            let v = ev.eval_def(*d).first().copied().unwrap_or(f64::NAN);
            c_book[(*i, *j)] = v;
            vs_corrected[n] = vs_corrected[n].max(rel(v - c_corr[(*i, *j)], c_corr.amax()));
            vs_printed[n] = vs_printed[n].max(rel(v - c_pr[(*i, *j)], c_pr.amax()));
            let t =
                rel(v - c_corr[(*j, *i)], c_corr.amax()).min(rel(v - c_pr[(*j, *i)], c_pr.amax()));
            vs_transposed[n] = vs_transposed[n].max(t);
        }
        let qd = Vector6::from(s.qd);
        let (book, truth) = (c_book * qd, c_corr * qd);
        for (i, r) in rows_cqd.iter_mut().enumerate() {
            *r = r.max(rel(book[i] - truth[i], truth.amax()));
        }
        // One erratum of M at a time, in its printed form: the entries of C it changes.
        for (e, (a, b, _)) in m_errata.iter().enumerate() {
            let mut m_one = m_corr;
            m_one[*a][*b] = m_pr[*a][*b];
            m_one[*b][*a] = m_pr[*b][*a];
            let c_one = christoffel(&m_one, &s.qd);
            for (n, (_, i, j)) in entries.iter().enumerate() {
                if rel(c_one[(*i, *j)] - c_corr[(*i, *j)], c_corr.amax()) > AGREE {
                    reached_by[n].insert(e);
                }
            }
        }
    }
    if method > AGREE {
        errors.push(format!(
            "the Christoffel C of the corrected M, computed by the verifier, differs from the generated coriolis_matrix by {} (more than {AGREE:.0e}): the printed C cannot be classified",
            fmt_res(method)
        ));
    }
    report.c_method = method;
    report.c_times_qd = rows_cqd.to_vec();
    let off_diagonal: Vec<usize> = (0..entries.len())
        .filter(|&n| entries[n].1 != entries[n].2)
        .collect();
    report.c_transposed = (
        off_diagonal
            .iter()
            .filter(|&&n| vs_transposed[n] <= AGREE)
            .map(|&n| spec.defs[entries[n].0].name.clone())
            .collect(),
        off_diagonal.len(),
    );
    for (n, (d, ..)) in entries.iter().enumerate() {
        let def = &spec.defs[*d];
        let (rc, rp) = (vs_corrected[n], vs_printed[n]);
        let from_m: Vec<String> = reached_by[n]
            .iter()
            .map(|&e| m_errata[e].2.clone())
            .collect();
        let reach = format!("errata of M that reach it: {}", entry_list(&from_m));
        let (verdict, why) = if rc <= AGREE {
            let why = if rp <= AGREE {
                "agrees with the C of the corrected M and with that of the printed M".to_string()
            } else {
                format!(
                    "agrees with the C of the corrected M, not with that of the printed M ({}; {reach})",
                    fmt_res(rp)
                )
            };
            (Verdict::Agrees, why)
        } else if rp <= AGREE {
            (
                Verdict::InheritedFromM,
                format!(
                    "is the C of the printed M ({}), off from that of the corrected M by {}: the error comes from M ({reach})",
                    fmt_res(rp),
                    fmt_res(rc)
                ),
            )
        } else {
            (
                Verdict::WrongInC,
                format!(
                    "agrees with neither the C of the corrected M ({}) nor that of the printed M ({}): an error of the printed C itself ({reach})",
                    fmt_res(rc),
                    fmt_res(rp)
                ),
            )
        };
        report.rows.push(Row {
            label: def.label.clone(),
            what: def.name.clone(),
            verdict,
            printed: rc,
            corrected: rp,
            erratum: None,
            derived: true,
            why,
        });
    }
}

/// The derived gravity (not printed): G against the static RNEA torques of the reference,
/// and each gravity parameter through the entries of G that use it.
fn gravity_rows(spec: &Spec, report: &mut Report) {
    let g_defs: Vec<(usize, usize)> = spec
        .group(Group::Gravity)
        .filter_map(|(d, def)| def.key.gravity_joint().map(|i| (d, i)))
        .collect();
    let pg_defs: Vec<usize> = spec.group(Group::GravityParams).map(|(d, _)| d).collect();
    if g_defs.is_empty() && pg_defs.is_empty() {
        return;
    }
    let data = samples(0xD0);
    let g0 = 9.80665;
    let uses: Vec<BTreeSet<u8>> = g_defs
        .iter()
        .map(|(d, _)| {
            let mut u = BTreeSet::new();
            for o in &spec.defs[*d].outputs {
                param_inputs(spec, &o.expr, gravity_param, &mut u);
            }
            u
        })
        .collect();
    let mut worst_g = vec![0.0f64; g_defs.len()];
    for s in &data {
        let want = reference::rnea(&s.q, &[0.0; 6], &[0.0; 6], &s.g, &s.ip, g0);
        let mut ev = Evaluator::new(spec);
        set_geometry(&mut ev, &s.g);
        set_inertials(&mut ev, &s.ip);
        let pg: Vec<(String, f64)> = pg_defs
            .iter()
            .map(|&d| {
                let v = ev.eval_def(d).first().copied().unwrap_or(f64::NAN);
                (spec.defs[d].name.clone(), v)
            })
            .collect();
        let mut ev = Evaluator::new(spec);
        set_joints(&mut ev, &s.q, &[0.0; 6], &[0.0; 6]);
        for (name, v) in &pg {
            ev.set_named(name, *v);
        }
        ev.set_named("g0", g0);
        for (n, (d, i)) in g_defs.iter().enumerate() {
            let v = ev.eval_def(*d).first().copied().unwrap_or(f64::NAN);
            worst_g[n] = worst_g[n].max(rel(v - want[*i], want.amax()));
        }
    }
    let row = |def: &Definition, r: f64, why: String| Row {
        label: def.label.clone(),
        what: def.name.clone(),
        verdict: verdict(r, r),
        printed: r,
        corrected: r,
        erratum: None,
        derived: false,
        why,
    };
    for &d in &pg_defs {
        let def = &spec.defs[d];
        let k: Option<u8> = def.name[2..].parse().ok();
        let users: Vec<usize> = (0..g_defs.len())
            .filter(|&n| k.is_some_and(|k| uses[n].contains(&k)))
            .collect();
        let r = users.iter().map(|&n| worst_g[n]).fold(0.0f64, f64::max);
        let names: Vec<String> = users
            .iter()
            .map(|&n| spec.defs[g_defs[n].0].name.clone())
            .collect();
        report.derived_rows.push(if users.is_empty() {
            // Nothing checks it: that is a disagreement, not a pass.
            row(
                def,
                f64::NAN,
                "used by no entry of G, so nothing checks it".into(),
            )
        } else {
            row(def, r, format!("checked through {}", names.join(", ")))
        });
    }
    for (n, (d, _)) in g_defs.iter().enumerate() {
        let why = "against the static torques of the reference's RNEA".to_string();
        report
            .derived_rows
            .push(row(&spec.defs[*d], worst_g[n], why));
    }
}

/// The `# OCR:` notes of the spec, each as (label, what, repair) of the statement it
/// annotates, in source order.
fn ocr_repairs(spec: &Spec) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for def in &spec.defs {
        let where_label = def.where_label.clone().unwrap_or_default();
        for note in &def.ocr {
            let (label, what) = match note.on {
                Annotated::Definition => (def.label.clone(), def.name.clone()),
                Annotated::Where => (where_label.clone(), format!("{} where", def.name)),
                Annotated::Local(k) => {
                    let local = def.locals.get(k).map_or("", |l| l.name.as_str());
                    (where_label.clone(), format!("{} {local}", def.name))
                }
                Annotated::Component(axis) => {
                    let label = def
                        .outputs
                        .iter()
                        .find(|o| o.component == Some(axis))
                        .map_or_else(|| def.label.clone(), |o| o.label.clone());
                    (label, format!("{}.{axis}", def.name))
                }
            };
            out.push((label, what, note.text.clone()));
        }
    }
    out
}

/// Runs every check.
///
/// Errors — a definition without a reference check, a
/// reason whose first sentence is too long for the list of errata — are returned, never
/// turned into a verdict.
pub fn verify(spec: &Spec) -> Result<Report, VerifyError> {
    // The cheap checks first, so that an error is reported at once.
    let mut errors = coverage(spec);
    let ocr = ocr_repairs(spec);
    if !errors.is_empty() {
        return Err(VerifyError(errors));
    }
    let mut report = Report {
        ocr,
        ..Report::default()
    };
    kinematics_rows(spec, &mut report.rows, &mut errors);
    mass_rows(spec, &mut report, &mut errors);
    coriolis_rows(spec, &mut report, &mut errors);
    gravity_rows(spec, &mut report);
    attach_proofs(spec, &mut report, &mut errors);
    if errors.is_empty() {
        Ok(report)
    } else {
        Err(VerifyError(errors))
    }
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

fn names_of<'a>(rows: impl Iterator<Item = &'a Row>) -> Vec<String> {
    rows.map(|r| r.what.clone()).collect()
}

/// ERRATA.md.
pub fn markdown(report: &Report) -> String {
    let mut s = String::new();
    let count = |v: Verdict| report.rows.iter().filter(|r| r.verdict == v).count();
    let c_rows: Vec<&Row> = report.rows.iter().filter(|r| r.derived).collect();
    let c_of = |v: Verdict| names_of(c_rows.iter().copied().filter(|r| r.verdict == v));
    let disagreeing = report.disagreeing();
    let _ = writeln!(
        s,
        "<!-- @generated by `cargo xtask verify` from dynamics-spec/spec/*.eqs and the physics reference; do not edit. -->"
    );
    let _ = writeln!(s, "# Errata of the appendix\n");
    let _ = writeln!(
        s,
        "Every printed equation of the appendix (numbers as in MODEL.md), checked against the independent physics \
         reference (`tests/src/reference.rs`, built from the model of MODEL.md alone) at {SAMPLES} seeded random \
         states and physical parameter sets. Each equation is checked on its own: printed, with everything else \
         corrected. One residual throughout: max |spec − reference| / ‖reference‖∞, the reference being the whole \
         quantity (the vector for Part A; the matrix M for its entries and for the base parameters; the matrix C \
         for its entries). Each base parameter is checked on its own too: its definition against the values \
         that single entries of the reference's M imply for it (each entry fitted by least squares over the \
         functions of q that multiply each parameter in the corrected M; the entry that agrees best counts), so \
         an error in one entry of M changes no parameter's verdict. A residual ≤ {AGREE:.0e} agrees.\n"
    );
    let _ = writeln!(
        s,
        "Each printed equation is also proven, exactly, printed and corrected, against the dynamics derived from \
         the model section (`codegen::derive`, Newton–Euler): the difference of the two is brought into a \
         canonical normal form and is zero (\"proven equal\") or is printed (\"proven wrong\", the wrong terms \
         themselves). Proof and sampling are independent, and verify fails if they disagree on any row.\n"
    );
    let _ = writeln!(
        s,
        "Summary: {} printed equations; {} agree as printed; {} are errata of the paper, corrected in the spec; \
         {} printed entries of C are wrong ({} only because M was wrong, {} on their own); {} base parameters are \
         unused by M; {} equations in force disagree with the reference; {} OCR repairs (not errors of the paper).\n",
        report.rows.len(),
        count(Verdict::Agrees),
        count(Verdict::Corrected),
        count(Verdict::InheritedFromM) + count(Verdict::WrongInC),
        count(Verdict::InheritedFromM),
        count(Verdict::WrongInC),
        count(Verdict::Unused),
        disagreeing.len(),
        report.ocr.len()
    );
    let _ = writeln!(s, "Proofs: {}.\n", proof_counts(report));
    if !disagreeing.is_empty() {
        let _ = writeln!(
            s,
            "**In force and disagreeing:** {}.\n",
            disagreeing.join("; ")
        );
    }

    let _ = writeln!(s, "## The errata\n");
    for r in report.rows.iter().filter(|r| r.erratum.is_some()) {
        let _ = writeln!(
            s,
            "- ({}) `{}`: {}.{}",
            r.label,
            r.what,
            r.why,
            short_difference(report, r)
        );
    }

    let _ = writeln!(
        s,
        "\n## C (B.74–B.109): which printed entries are wrong, and why\n"
    );
    let _ = writeln!(
        s,
        "The generated C is not the printed one: it is the Christoffel C of the corrected M, \
         C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k. Each printed entry is compared with the \
         Christoffel C of the corrected M and with that of the printed M (every printed entry of M at once). \
         Both are computed here by forward-mode differentiation of the interpreter's M (dual numbers): the \
         derivatives are exact up to rounding, with no step size, so the same tolerance {AGREE:.0e} applies; \
         as a check of the method, the C of the corrected M equals the generated `coriolis_matrix` to {}.\n",
        fmt_res(report.c_method)
    );
    let line = |s: &mut String, what: &str, v: &[String]| {
        let _ = writeln!(s, "- {what}: {} ({}).", v.len(), entry_list(v));
    };
    line(
        &mut s,
        "Agree with the C of the corrected M",
        &c_of(Verdict::Agrees),
    );
    line(
        &mut s,
        "Wrong only because the printed M was wrong (they are the C of the printed M)",
        &c_of(Verdict::InheritedFromM),
    );
    line(
        &mut s,
        "Wrong on their own (they agree with neither)",
        &c_of(Verdict::WrongInC),
    );
    let not_of_printed: Vec<String> =
        names_of(c_rows.iter().copied().filter(|r| r.corrected > AGREE));
    let _ = writeln!(
        s,
        "- The printed C is not the Christoffel C of the printed M in {} of its {} entries.",
        not_of_printed.len(),
        c_rows.len()
    );
    let bad_rows: Vec<String> = report
        .c_times_qd
        .iter()
        .enumerate()
        .filter(|(_, r)| **r > AGREE)
        .map(|(i, _)| format!("{}", i + 1))
        .collect();
    let (transposed, off_diagonal) = &report.c_transposed;
    if transposed.is_empty() {
        let _ = writeln!(
            s,
            "- In the transposed convention (C_ji of either M), none of the {off_diagonal} off-diagonal printed entries would agree: the convention is not the cause."
        );
    } else {
        let _ = writeln!(
            s,
            "- In the transposed convention (C_ji of either M), {} of the {off_diagonal} off-diagonal printed entries would agree: {}.",
            transposed.len(),
            transposed.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "- A Coriolis matrix is not unique, but C q̇ is: the printed C q̇ differs from the true one in {} of 6 \
         rows ({}), so the printed C is not merely another valid factorisation.",
        bad_rows.len(),
        entry_list(&bad_rows)
    );

    let _ = writeln!(s, "\n## Base parameters\n");
    for (p, needing) in &report.missing_from_printed {
        let _ = writeln!(
            s,
            "- {p} is needed by M ({}) but used by no printed entry of M.",
            needing.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "- Defined but used by no entry of M: {}.",
        entry_list(&report.unused)
    );
    let pairs: Vec<String> = report
        .coincide
        .iter()
        .map(|(a, b)| format!("{a} = {b}"))
        .collect();
    let _ = writeln!(
        s,
        "- Equal for every parameter set (the same definition): {}.",
        entry_list(&pairs)
    );

    let _ = writeln!(s, "\n## Conventions the verdicts depend on\n");
    for c in [
        "Joint coordinates q1…q6 are the paper's; q3 is the absolute forearm angle (parallelogram), so link 3 turns relative to link 2 by q3 − q2.",
        "Every vector of Part A is in its link's own frame (a_ST in frame T, oriented as frame 6); accelerations are absolute and without gravity.",
        "Inertia tensors are about the link's centre of mass, in the link's frame, and their off-diagonal entries are the tensor's own: I_xy = −∫xy dm.",
        "C is compared with the Christoffel C above (Ṁ − 2C skew-symmetric), with the row index that of the torque.",
        "Random states: q uniform in (−π, π], q̇ in (−2, 2), q̈ in (−5, 5); lengths in [0.05, 1) m, centre-of-mass offsets in ±0.3 m, masses in [0.5, 20) kg, inertia tensors with positive principal moments obeying the strict triangle inequality, randomly oriented.",
    ] {
        let _ = writeln!(s, "- {c}");
    }
    let _ = writeln!(s, "\nMODEL.md states the whole model.");

    let _ = writeln!(s, "\n## Every printed equation\n");
    let _ = writeln!(
        s,
        "For C: \"residual as printed\" is against the C of the corrected M, and the next column against the C of the printed M.\n"
    );
    let _ = writeln!(
        s,
        "| label | equation | verdict (exact proof) | residual as printed | residual corrected | what is wrong, or why | proven |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in &report.rows {
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {} | {} | {} |",
            r.label,
            r.what,
            proof_verdict(report, r),
            fmt_res(r.printed),
            if r.derived {
                format!("{} (printed M)", fmt_res(r.corrected))
            } else {
                fmt_res(r.corrected)
            },
            cell(&r.why),
            cell(report.proofs.get(&r.what).map_or("", |p| p.how.as_str()))
        );
    }

    if !report.derived_rows.is_empty() {
        let _ = writeln!(s, "\n## Derived here, not printed: gravity\n");
        let _ = writeln!(
            s,
            "The appendix has no gravity; `dynamics-spec/spec/derived_gravity.eqs` derives it (gravity along base −z, g0 = 9.80665). Residual: max |spec − reference| / ‖G_reference‖∞.\n"
        );
        let _ = writeln!(
            s,
            "| label | definition | verdict (exact proof) | residual | checked | proven |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for r in &report.derived_rows {
            let _ = writeln!(
                s,
                "| {} | `{}` | {} | {} | {} | {} |",
                r.label,
                r.what,
                proof_verdict(report, r),
                fmt_res(r.corrected),
                cell(&r.why),
                cell(report.proofs.get(&r.what).map_or("", |p| p.how.as_str()))
            );
        }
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
    proof_section(&mut s, report);
    let _ = writeln!(s, "\n## OCR repairs (not errors of the paper)\n");
    let _ = writeln!(
        s,
        "Brackets lost or misplaced by OCR, and 6-row matrices joined, placed as the printed structure requires.\n"
    );
    let _ = writeln!(s, "| label | equation | repair |");
    let _ = writeln!(s, "|---|---|---|");
    for (label, what, repair) in &report.ocr {
        let _ = writeln!(s, "| {label} | `{what}` | {} |", cell(repair));
    }
    s
}

impl Report {
    /// For an equation in force (not C, which is derived) whose corrected form is proven
    /// wrong: `proven wrong, corrected − derived = …`.
    fn proven_wrong_in_force(&self, r: &Row) -> Option<String> {
        match self.proofs.get(&r.what).map(|p| &p.corrected) {
            Some(Proof::Different(d)) if !r.derived => Some(format!(
                "proven wrong, corrected − derived = {}",
                d.text(SHORT_TERMS)
            )),
            _ => None,
        }
    }
}

/// Proves every row exactly (`crate::proofs`) and requires each proof to agree with the
/// sampled residual: equal exactly when the residual agrees. A row without a proof, a
/// proof that cannot be made, or a disagreement between the two is an error.
fn attach_proofs(spec: &Spec, report: &mut Report, errors: &mut Vec<String>) {
    match crate::proofs::prove_all(spec) {
        Ok(p) => report.proofs = p,
        Err(e) => {
            errors.extend(e);
            return;
        }
    }
    for r in report.rows.iter().chain(&report.derived_rows) {
        let Some(proof) = report.proofs.get(&r.what) else {
            errors.push(format!(
                "({}) {} has no proof: the verifier cannot give it a proven verdict",
                r.label, r.what
            ));
            continue;
        };
        if r.verdict == Verdict::Unused {
            if !matches!(
                (&proof.printed, &proof.corrected),
                (Proof::NotProvable(_), Proof::NotProvable(_))
            ) {
                errors.push(format!(
                    "({}) {}: sampling finds it unused, the proof does not",
                    r.label, r.what
                ));
            }
            continue;
        }
        for (form, sampled, proven) in [
            ("printed", r.printed, &proof.printed),
            ("corrected", r.corrected, &proof.corrected),
        ] {
            if (sampled <= AGREE) != proven.is_equal() {
                errors.push(format!(
                    "({}) {}: the {form} form is {} but its sampled residual is {}: proof and sampling disagree",
                    r.label,
                    r.what,
                    proven.word(),
                    fmt_res(sampled)
                ));
            }
        }
    }
}

/// The verdict column of a row: what the proofs say.
fn proof_verdict(report: &Report, r: &Row) -> String {
    let Some(p) = report.proofs.get(&r.what) else {
        return "**no proof**".into();
    };
    let bold = |p: &Proof| match p {
        Proof::Equal => p.word().to_string(),
        _ => format!("**{}**", p.word()),
    };
    if r.derived {
        return match (p.printed.is_equal(), p.corrected.is_equal()) {
            (true, _) => "proven equal to C(derived M)".into(),
            (false, true) => "**proven wrong**, from M (proven = C(printed M))".into(),
            (false, false) => "**proven wrong** in C itself".into(),
        };
    }
    if r.verdict == Verdict::Unused {
        return "not provable (no entry of M uses it)".into();
    }
    if r.verdict == Verdict::Wrong {
        return format!("**DISAGREES**: corrected {}", bold(&p.corrected));
    }
    if r.erratum.is_some() {
        format!(
            "**erratum**: printed {}, corrected {}",
            bold(&p.printed),
            bold(&p.corrected)
        )
    } else if p.printed == p.corrected {
        bold(&p.corrected)
    } else {
        format!(
            "printed {}, corrected {}",
            bold(&p.printed),
            bold(&p.corrected)
        )
    }
}

/// The short difference on an erratum's line: ` Exact difference, printed − derived: `…`.`
fn short_difference(report: &Report, r: &Row) -> String {
    match report.proofs.get(&r.what).map(|p| &p.printed) {
        Some(Proof::Different(d)) => {
            let more = if d.terms() > SHORT_TERMS * d.parts.len() {
                format!(" ({} terms in {})", d.terms(), d.written_in)
            } else {
                format!(" (in {})", d.written_in)
            };
            format!(" Printed − derived: `{}`{more}.", d.text(SHORT_TERMS))
        }
        _ => String::new(),
    }
}

/// Counts of the proofs per section, for the summary: `Part A: 60 equal, 8 wrong as printed; …`.
fn proof_counts(report: &Report) -> String {
    let mut sections: Vec<(&str, [usize; 4])> = Vec::new();
    for r in report.rows.iter().chain(&report.derived_rows) {
        let Some(p) = report.proofs.get(&r.what) else {
            continue;
        };
        let at = match sections.iter().position(|(s, _)| *s == p.section) {
            Some(at) => at,
            None => {
                sections.push((p.section, [0; 4]));
                sections.len() - 1
            }
        };
        let c = &mut sections[at].1;
        match (&p.printed, r.derived) {
            (Proof::Equal, _) => c[0] += 1,
            (Proof::Different(_), _) => c[1] += 1,
            (Proof::NotProvable(_), _) => c[3] += 1,
        }
        // For C, the count of wrong entries that are the Christoffel C of the printed M.
        if p.corrected.is_equal() && !(r.derived && p.printed.is_equal()) {
            c[2] += 1;
        }
    }
    sections
        .iter()
        .map(|(s, [eq, wrong, corr, np])| {
            let mut t = if *s == "C" {
                format!(
                    "C: {eq} proven equal to C(derived M), {wrong} proven wrong ({corr} of them proven equal to C(printed M): inherited from M)"
                )
            } else {
                format!(
                    "{s}: as printed {eq} proven equal, {wrong} proven wrong; as corrected {corr} proven equal"
                )
            };
            if *np > 0 {
                t.push_str(&format!(", {np} not provable (unused)"));
            }
            t
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The appendix of ERRATA.md: every nonzero exact difference, and how it was proven.
fn proof_section(s: &mut String, report: &Report) {
    let _ = writeln!(s, "\n## Exact differences\n");
    let _ = writeln!(
        s,
        "Every difference a proof found, in the normal form (polynomials in s_i = sin q_i, c_i = cos q_i and the \
         other symbols, exact rational coefficients, c_i² written 1 − s_i²), at most {LONG_TERMS} terms of each \
         written out. For M and C they are written in base parameters (printed − corrected, or printed C − the \
         Christoffel C of the corrected or printed M in p's) where the corrected M is proven equal to the derived \
         one, so that they read as the paper's terms; the verdicts themselves are decided in physical parameters.\n"
    );
    for r in report.rows.iter().chain(&report.derived_rows) {
        let Some(p) = report.proofs.get(&r.what) else {
            continue;
        };
        let pairs: [(&str, &Proof); 2] = if r.derived {
            [
                ("printed − C(derived M)", &p.printed),
                ("printed − C(printed M)", &p.corrected),
            ]
        } else {
            [
                ("printed − derived", &p.printed),
                ("corrected − derived", &p.corrected),
            ]
        };
        for (what, proof) in pairs {
            if let Proof::Different(d) = proof {
                let _ = writeln!(
                    s,
                    "- ({}) `{}`, {what} ({} term{}, in {}; {}): `{}`",
                    r.label,
                    r.what,
                    d.terms(),
                    if d.terms() == 1 { "" } else { "s" },
                    d.written_in,
                    p.how,
                    d.text(LONG_TERMS)
                );
            }
        }
    }
}

/// A row's proofs (for tests): `None` when the row has none.
pub fn proof_of<'r>(report: &'r Report, what: &str) -> Option<&'r RowProof> {
    report.proofs.get(what)
}

/// The workspace root (the spec's locations and ERRATA.md are relative to it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Path of ERRATA.md.
pub fn errata_path() -> PathBuf {
    workspace_root().join("ERRATA.md")
}

/// The usage text of `cargo xtask verify`.
pub const USAGE: &str = "usage: cargo xtask verify [--check]

Checks every printed equation of the appendix against the physics reference and writes
ERRATA.md.

  --check   write nothing; fail if ERRATA.md is not what verify would write
  --help    print this text

Exit status: 0 when every equation in force agrees with the reference (and, with --check,
ERRATA.md is up to date); 1 when one disagrees, ERRATA.md is stale or the check cannot be
made; 2 for an unknown argument.";

/// The `verify` command on the workspace at `root`: loads `root/dynamics-spec/spec`,
/// checks it, writes (or with `--check` compares) `root/ERRATA.md`, and returns the exit
/// status. Messages go to `err`.
pub fn run(args: &[String], root: &Path, err: &mut dyn std::io::Write) -> u8 {
    let mut check = false;
    for a in args {
        match a.as_str() {
            "--check" => check = true,
            "--help" | "-h" => {
                let _ = writeln!(err, "{USAGE}");
                return 0;
            }
            other => {
                let _ = writeln!(
                    err,
                    "error: unknown argument `{other}` for verify\n\n{USAGE}"
                );
                return 2;
            }
        }
    }
    let spec =
        match dynamics_spec::load_dir(&root.join("dynamics-spec/spec"), "dynamics-spec/spec/") {
            Ok(s) => s,
            Err(d) => {
                let _ = writeln!(err, "{d}");
                return 1;
            }
        };
    let report = match verify(&spec) {
        Ok(r) => r,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            return 1;
        }
    };
    let text = markdown(&report);
    let path = root.join("ERRATA.md");
    let current = std::fs::read_to_string(&path).unwrap_or_default();
    let mut status = 0;
    if current == text {
        let _ = writeln!(err, "ERRATA.md is up to date");
    } else if check {
        let _ = writeln!(
            err,
            "error: ERRATA.md is stale: run `cargo xtask verify` and commit the result"
        );
        status = 1;
    } else if let Err(e) = std::fs::write(&path, &text) {
        let _ = writeln!(err, "error: cannot write {}: {e}", path.display());
        return 1;
    } else {
        let _ = writeln!(err, "updated ERRATA.md");
    }
    let wrong = report.disagreeing();
    if !wrong.is_empty() {
        let _ = writeln!(
            err,
            "error: {} equation{} in force disagree{} with the physics reference:",
            wrong.len(),
            if wrong.len() == 1 { "" } else { "s" },
            if wrong.len() == 1 { "s" } else { "" }
        );
        for w in &wrong {
            let _ = writeln!(err, "  {w}");
        }
        status = 1;
    }
    status
}
