//! Exact proofs: a spec expression and a derived one are brought into one canonical normal
//! form ([`normal_form::Poly`]) and compared; their difference is zero exactly when they
//! are equal as functions, and otherwise it is printed: the wrong terms themselves.

pub mod normal_form;
pub mod rational;

use crate::dag::{Dag, NodeId};
use dynamics_spec::Definition;
use normal_form::Poly;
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
/// its locals (σ's) substituted: as in force (`printed` false) or with every printed form
/// of the definition in place of its correction (`printed` true).
pub fn definition_forms(def: &Definition, printed: bool) -> Result<Vec<Poly>, ProofError> {
    let mut locals = Vec::with_capacity(def.locals.len());
    for l in &def.locals {
        let e = match (&l.erratum, printed) {
            (Some(err), true) => &err.printed,
            _ => &l.expr,
        };
        let p = Poly::from_expr(e, &locals)
            .map_err(|e| ProofError(format!("{} {}: {e}", def.name, l.name)))?;
        locals.push(p);
    }
    def.outputs
        .iter()
        .map(|o| {
            let e = match (&o.erratum, printed) {
                (Some(err), true) => &err.printed,
                _ => &o.expr,
            };
            Poly::from_expr(e, &locals).map_err(|e| ProofError(format!("{}: {e}", def.name)))
        })
        .collect()
}

/// Normal forms of derived DAG nodes (one memo for all, so shared subterms expand once).
pub fn node_forms(dag: &Dag, roots: &[NodeId]) -> Result<Vec<Poly>, ProofError> {
    let mut memo = HashMap::new();
    roots
        .iter()
        .map(|&r| Poly::from_node(dag, r, &mut memo))
        .collect()
}
