//! Lowers checked spec expressions into the DAG; locals and referenced definitions are
//! lowered once and shared.

use crate::dag::{Dag, NodeId};
use dynamics_spec::{Expr, InputId, InputKind, Spec};

/// The joint index of a position input.
pub fn joint_of(id: InputId) -> Option<u8> {
    match id.kind() {
        InputKind::Q(i) => Some(i),
        _ => None,
    }
}

/// Lowers definitions of one spec into one DAG.
pub struct Lowerer<'a> {
    spec: &'a Spec,
    /// The dag being built.
    pub dag: Dag,
    defs: Vec<Option<Vec<NodeId>>>,
}

impl<'a> Lowerer<'a> {
    /// A lowerer that adds to an existing DAG.
    pub fn with_dag(spec: &'a Spec, dag: Dag) -> Self {
        Lowerer {
            spec,
            dag,
            defs: vec![None; spec.defs.len()],
        }
    }

    /// A lowerer with an empty DAG.
    pub fn new(spec: &'a Spec) -> Self {
        Lowerer {
            spec,
            dag: Dag::default(),
            defs: vec![None; spec.defs.len()],
        }
    }

    /// The nodes of a definition's outputs (one for a scalar, x, y, z for a vector).
    pub fn definition(&mut self, index: usize) -> Vec<NodeId> {
        if let Some(v) = &self.defs[index] {
            return v.clone();
        }
        let spec = self.spec;
        let def = &spec.defs[index];
        let mut locals = Vec::with_capacity(def.locals.len());
        for l in &def.locals {
            let n = self.expr(&l.expr, &locals);
            locals.push(n);
        }
        let out: Vec<NodeId> = def
            .outputs
            .iter()
            .map(|o| self.expr(&o.expr, &locals))
            .collect();
        self.defs[index] = Some(out.clone());
        out
    }

    /// Lowers one expression.
    pub fn expr(&mut self, e: &Expr, locals: &[NodeId]) -> NodeId {
        match e {
            Expr::Num(n) => self.dag.constant(*n),
            Expr::Input(id) => self.dag.input(*id),
            Expr::Local(i) => locals[*i],
            Expr::Def(i) => {
                let v = self.definition(*i);
                // Only scalar definitions are referenced (base parameters).
                v.first()
                    .copied()
                    .unwrap_or_else(|| self.dag.constant(f64::NAN))
            }
            Expr::Neg(a) => {
                let a = self.expr(a, locals);
                self.dag.neg(a)
            }
            Expr::Add(a, b) => {
                let (a, b) = (self.expr(a, locals), self.expr(b, locals));
                self.dag.add(&[a, b])
            }
            Expr::Sub(a, b) => {
                let (a, b) = (self.expr(a, locals), self.expr(b, locals));
                self.dag.sub(a, b)
            }
            Expr::Mul(a, b) => {
                let (a, b) = (self.expr(a, locals), self.expr(b, locals));
                self.dag.mul(&[a, b])
            }
            Expr::Div(a, b) => {
                let (a, b) = (self.expr(a, locals), self.expr(b, locals));
                self.dag.div(a, b)
            }
            Expr::Pow(a, n) => {
                let a = self.expr(a, locals);
                self.dag.pow(a, *n)
            }
            Expr::Sin(a) | Expr::Cos(a) => {
                let sine = matches!(e, Expr::Sin(_));
                let a = self.expr(a, locals);
                self.dag.trig(a, sine, &joint_of)
            }
        }
    }
}
