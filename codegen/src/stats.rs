//! Operation counts of a generated function: as written in the spec, as a tree after
//! canonicalisation (no sharing), and as emitted (with common subexpressions shared),
//! the last computed on the DAG by the emitter's rules, so that the optimiser can cost a
//! form without emitting it.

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
    /// Reads of one SIMD lane into every lane (a broadcast; vectorised functions only).
    pub lane: u64,
}

impl AddAssign for OpCount {
    fn add_assign(&mut self, o: Self) {
        self.add += o.add;
        self.mul += o.mul;
        self.div += o.div;
        self.trig += o.trig;
        self.lane += o.lane;
    }
}

impl OpCount {
    /// All operations together.
    pub fn total(&self) -> u64 {
        self.add + self.mul + self.div + self.trig + self.lane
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
            Node::LaneOf(a, _) => {
                c.lane = 1;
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

/// Operations of the roots as `emit` writes them, computed on the DAG without emitting:
/// every temporary (a node used twice or more that is not a leaf or a negation, see
/// `emit::is_temporary`) once, every other node once per inlined use, sums of
/// products as fused chains costing what the unfused sum costs, a product's coefficient of
/// ±1 free, and one sin or cos per joint whose sine or cosine is used. `emit` checks its
/// own count against this one for every function it writes.
pub fn emitted(dag: &Dag, roots: &[NodeId]) -> OpCount {
    let uses = crate::emit::count_uses(dag, roots);
    let temporary: Vec<bool> = (0..dag.len())
        .map(|i| crate::emit::is_temporary(dag, &uses, NodeId(i as u32)))
        .collect();
    // The cost of writing a node inline, operands that are temporaries free. Children have
    // smaller ids, so one pass in id order over the used nodes fills it bottom-up.
    let mut inline = vec![OpCount::default(); dag.len()];
    let mut total = OpCount::default();
    for i in 0..dag.len() {
        if uses[i] == 0 {
            continue;
        }
        let operand = |inline: &[OpCount], c: NodeId| {
            if temporary[c.0 as usize] {
                OpCount::default()
            } else {
                inline[c.0 as usize]
            }
        };
        let mut c = OpCount::default();
        match dag.node(NodeId(i as u32)) {
            Node::Const(_) | Node::Input(_) => {}
            Node::SinQ(_) | Node::CosQ(_) => total.trig += 1,
            Node::Sin(a) | Node::Cos(a) => {
                c.trig = 1;
                c += operand(&inline, *a);
            }
            Node::LaneOf(a, _) => {
                c.lane = 1;
                c += operand(&inline, *a);
            }
            // The base is written once and repeated: it is a temporary unless a leaf.
            Node::Pow(b, n) => {
                c.mul = u64::from(n - 1);
                c += operand(&inline, *b);
            }
            Node::Div(a, b) => {
                c.div = 1;
                c += operand(&inline, *a);
                c += operand(&inline, *b);
            }
            Node::Add(ts) => {
                c.add = ts.len() as u64 - 1;
                for &t in ts {
                    c += operand(&inline, t);
                }
            }
            Node::Mul(k, fs) => {
                let parts = fs.len() + usize::from(f64::from_bits(*k).abs() != 1.0);
                c.mul = parts.saturating_sub(1) as u64;
                for &f in fs {
                    c += operand(&inline, f);
                }
            }
        }
        inline[i] = c;
        if temporary[i] {
            total += c;
        }
    }
    for r in roots {
        if !temporary[r.0 as usize] {
            total += inline[r.0 as usize];
        }
    }
    total
}
