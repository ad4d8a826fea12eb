//! Operation counts of a generated function: as written in the spec, as a tree after
//! canonicalisation (no sharing), and as emitted (with common subexpressions shared).

use crate::dag::{Dag, Node, NodeId};
use dynamics_spec::{Definition, Expr};
use std::ops::AddAssign;

/// Counts of arithmetic operations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: u64,
    /// Multiplications.
    pub mul: u64,
    /// Divisions.
    pub div: u64,
    /// Evaluations of sin or cos (`sin_cos` counts two).
    pub trig: u64,
}

impl AddAssign for OpCount {
    fn add_assign(&mut self, o: Self) {
        self.add += o.add;
        self.mul += o.mul;
        self.div += o.div;
        self.trig += o.trig;
    }
}

impl OpCount {
    /// All operations together.
    pub fn total(&self) -> u64 {
        self.add + self.mul + self.div + self.trig
    }
}

/// Operations of a definition as written: every operator counted, locals once each.
pub fn written(def: &Definition) -> OpCount {
    fn walk(e: &Expr, c: &mut OpCount) {
        match e {
            Expr::Num(_) | Expr::Input(_) | Expr::Local(_) | Expr::Def(_) => {}
            Expr::Neg(a) => walk(a, c),
            Expr::Add(a, b) | Expr::Sub(a, b) => {
                c.add += 1;
                walk(a, c);
                walk(b, c);
            }
            Expr::Mul(a, b) => {
                c.mul += 1;
                walk(a, c);
                walk(b, c);
            }
            Expr::Div(a, b) => {
                c.div += 1;
                walk(a, c);
                walk(b, c);
            }
            Expr::Pow(a, n) => {
                c.mul += u64::from(n.saturating_sub(1));
                walk(a, c);
            }
            Expr::Sin(a) | Expr::Cos(a) => {
                c.trig += 1;
                walk(a, c);
            }
        }
    }
    let mut c = OpCount::default();
    for l in &def.locals {
        walk(&l.expr, &mut c);
    }
    for o in &def.outputs {
        walk(&o.expr, &mut c);
    }
    c
}

/// Operations of the roots evaluated as trees: every use of a node computes it again.
pub fn tree(dag: &Dag, roots: &[NodeId]) -> OpCount {
    let mut memo: Vec<Option<OpCount>> = vec![None; dag.len()];
    // Children have smaller ids, so one pass in id order fills the memo bottom-up.
    for i in 0..dag.len() {
        let id = NodeId(i as u32);
        let child = |m: &Vec<Option<OpCount>>, c: &NodeId| m[c.0 as usize].unwrap_or_default();
        let mut c = OpCount::default();
        match dag.node(id) {
            Node::Const(_) | Node::Input(_) => {}
            Node::SinQ(_) | Node::CosQ(_) => c.trig = 1,
            Node::Sin(a) | Node::Cos(a) => {
                c.trig = 1;
                c += child(&memo, a);
            }
            Node::Pow(b, n) => {
                c.mul = u64::from(n - 1);
                let b = child(&memo, b);
                for _ in 0..*n {
                    c += b;
                }
            }
            Node::Div(a, b) => {
                c.div = 1;
                c += child(&memo, a);
                c += child(&memo, b);
            }
            Node::Add(ts) => {
                c.add = ts.len() as u64 - 1;
                for t in ts {
                    c += child(&memo, t);
                }
            }
            Node::Mul(k, fs) => {
                c.mul = fs.len() as u64 - 1 + u64::from(f64::from_bits(*k).abs() != 1.0);
                for f in fs {
                    c += child(&memo, f);
                }
            }
        }
        memo[i] = Some(c);
    }
    let mut total = OpCount::default();
    for r in roots {
        total += memo[r.0 as usize].unwrap_or_default();
    }
    total
}
