//! Exact proofs: a spec expression and a derived one are brought into one canonical normal
//! form ([`normal_form::Poly`]) and compared; their difference is zero exactly when they
//! are equal as functions, and otherwise it is printed: the wrong terms themselves.

pub mod normal_form;
pub mod rational;

use crate::dag::{Dag, NodeId};
use dynamics_spec::{Definition, Group, InputId, InputKind, Printed, Spec, input_by_name};
use normal_form::{Poly, Substitution};
use std::collections::HashMap;
use std::fmt;

/// Why an expression could not be brought into the normal form.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProofError(pub String);

impl fmt::Display for ProofError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ProofError {}

/// The outcome of comparing a spec expression with the derived one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Proven equal: the difference is zero in the normal form.
    Equal,
    /// Proven different; the difference spec − derived in normal form.
    Different(Poly),
}

/// Compares the normal forms of a spec expression and a derived one.
pub fn compare(spec: &Poly, derived: &Poly) -> Result<Verdict, ProofError> {
    let d = spec.sub(derived)?;
    Ok(if d.is_zero() {
        Verdict::Equal
    } else {
        Verdict::Different(d)
    })
}

/// Normal forms of a definition's outputs (one for a scalar; x, y, z for a vector), with
/// its locals (σ's) and `subst` substituted: as in force (`printed` false) or with every
/// printed form of the definition in place of its correction (`printed` true).
pub fn definition_forms(
    def: &Definition,
    printed: bool,
    subst: &Substitution,
) -> Result<Vec<Poly>, ProofError> {
    let pick = if printed { Printed::All } else { Printed::None };
    definition_forms_with(def, usize::MAX, pick, subst)
}

/// As [`definition_forms`], for definition number `index` with the printed forms `pick`
/// selects (one local's or one output's alone, all of them, or none).
pub fn definition_forms_with(
    def: &Definition,
    index: usize,
    pick: Printed,
    subst: &Substitution,
) -> Result<Vec<Poly>, ProofError> {
    let local_printed = |i: usize| match pick {
        Printed::All => true,
        Printed::Local(d, l) => d == index && l == i,
        _ => false,
    };
    let output_printed = |o: usize| match pick {
        Printed::All => true,
        Printed::Output(d, k) => d == index && k == o,
        _ => false,
    };
    let mut locals = Vec::with_capacity(def.locals.len());
    for (i, l) in def.locals.iter().enumerate() {
        let e = match &l.erratum {
            Some(err) if local_printed(i) => &err.printed,
            _ => &l.expr,
        };
        let p = Poly::from_expr(e, &locals, subst)
            .map_err(|e| ProofError(format!("{} {}: {e}", def.name, l.name)))?;
        locals.push(p);
    }
    def.outputs
        .iter()
        .enumerate()
        .map(|(o, out)| {
            let e = match &out.erratum {
                Some(err) if output_printed(o) => &err.printed,
                _ => &out.expr,
            };
            Poly::from_expr(e, &locals, subst).map_err(|e| ProofError(format!("{}: {e}", def.name)))
        })
        .collect()
}

/// The base parameters (the definitions of `group`, which may use each other) as normal
/// forms of the symbols they are defined in, keyed by the input symbol each one is where
/// it is used (p_k in M): the substitution that expands M into physical parameters.
pub fn parameter_substitution(
    spec: &Spec,
    group: Group,
    printed: bool,
) -> Result<Substitution, ProofError> {
    let pick = if printed { Printed::All } else { Printed::None };
    parameter_substitution_with(spec, group, pick)
}

/// As [`parameter_substitution`], with the printed forms `pick` selects (one parameter's
/// printed definition alone, with the others corrected, is `Printed::Output(k, 0)`): a
/// parameter that uses the selected one sees its printed form too.
pub fn parameter_substitution_with(
    spec: &Spec,
    group: Group,
    pick: Printed,
) -> Result<Substitution, ProofError> {
    let mut subst = Substitution::default();
    let defs: Vec<usize> = spec.group(group).map(|(i, _)| i).collect();
    let mut pending = defs.clone();
    // A parameter may use parameters defined after it: resolve in passes (the checker has
    // ruled out cycles, so every pass resolves at least one).
    while !pending.is_empty() {
        let before = pending.len();
        let mut last_error = None;
        pending.retain(
            |&i| match definition_forms_with(&spec.defs[i], i, pick, &subst) {
                Ok(mut forms) if forms.len() == 1 => {
                    subst.defs.insert(i, forms.remove(0));
                    false
                }
                Ok(_) => {
                    last_error = Some(ProofError(format!("{} is not a scalar", spec.defs[i].name)));
                    true
                }
                Err(e) => {
                    last_error = Some(e);
                    true
                }
            },
        );
        if pending.len() == before {
            return Err(
                last_error.unwrap_or_else(|| ProofError("the parameters do not resolve".into()))
            );
        }
    }
    for i in defs {
        let name = &spec.defs[i].name;
        let id = input_by_name(name)
            .ok_or_else(|| ProofError(format!("no input symbol is named `{name}`")))?;
        if let Some(p) = subst.defs.get(&i) {
            subst.inputs.insert(id, p.clone());
        }
    }
    Ok(subst)
}

/// The Christoffel-symbol Coriolis matrix of a mass matrix in normal form:
/// C_rs = Σ_k ½ (∂M_rs/∂q_k + ∂M_rk/∂q_s − ∂M_sk/∂q_r) q̇_k, where row and column r
/// belong to joint coordinate `joints[r]`.
pub fn christoffel(m: &[Vec<Poly>], joints: &[u8]) -> Result<Vec<Vec<Poly>>, ProofError> {
    let n = joints.len();
    if m.len() != n || m.iter().any(|row| row.len() != n) {
        return Err(ProofError(format!("M is not {n} × {n}")));
    }
    // dm[k][r][s] = ∂M_rs/∂q_k
    let mut dm = Vec::with_capacity(n);
    for &j in joints {
        let d: Result<Vec<Vec<Poly>>, ProofError> = m
            .iter()
            .map(|row| row.iter().map(|e| e.diff_q(j)).collect())
            .collect();
        dm.push(d?);
    }
    let half = rational::Rational::new(1, 2).ok_or_else(|| ProofError("½".into()))?;
    let mut c = vec![vec![Poly::default(); n]; n];
    for r in 0..n {
        for s in 0..n {
            for (k, &j) in joints.iter().enumerate() {
                let qd = InputId::of(InputKind::Qd(j))
                    .ok_or_else(|| ProofError(format!("no velocity input for joint {j}")))?;
                let sym = dm[k][r][s].add(&dm[s][r][k])?.sub(&dm[r][s][k])?;
                let term = sym
                    .mul(&Poly::var(normal_form::Var::Input(qd)))?
                    .scale(half)?;
                c[r][s] = c[r][s].add(&term)?;
            }
        }
    }
    Ok(c)
}

/// Normal forms of derived DAG nodes (one memo for all, so shared subterms expand once).
pub fn node_forms(dag: &Dag, roots: &[NodeId]) -> Result<Vec<Poly>, ProofError> {
    let mut memo = HashMap::new();
    roots
        .iter()
        .map(|&r| Poly::from_node(dag, r, &mut memo))
        .collect()
}
