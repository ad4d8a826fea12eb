//! Greedy factorisation of sums: `a·b·x + a·b·y + a·z → a·(b·(x + y) + z)`.
//!
//! The canonical DAG keeps products flat, so a factor shared by many terms of a sum is
//! multiplied in again for every term. This pass rebuilds each sum by repeatedly taking
//! out the factor that occurs in the most terms (ties broken by the smaller node id, so the
//! result is deterministic), which is where most multiplications of the expanded
//! trigonometric polynomials of M, C and τ go. The rebuilt nodes are hash-consed into the
//! same DAG, so equal inner sums of different outputs are still shared.

use crate::dag::{Dag, Node, NodeId};
use std::collections::{BTreeMap, HashMap};

/// One term of a sum: a coefficient and its factors with their powers.
#[derive(Clone)]
struct Term {
    coef: f64,
    factors: BTreeMap<NodeId, u32>,
}

/// Which factor a sum gives up first, among those that occur in at least two terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// The factor in the most terms.
    Frequent,
    /// Joint velocities and accelerations first (Part A: Σ q̇_i q̇_j · f(q) + Σ q̈_i · g(q)).
    VelocitiesFirst,
    /// Parameters and geometry first (M and τ: Σ p_k · f(q)).
    ParametersFirst,
    /// sin q_i and cos q_i first, the highest joint first (wrist terms nest inside arm terms).
    TrigFirst,
    /// sin q_i and cos q_i first, the lowest joint first (arm terms outside).
    TrigLowFirst,
    /// Joint velocities and accelerations first, then sines and cosines lowest joint first.
    VelocitiesThenTrigLow,
}

/// All strategies, in the order they are tried.
pub const STRATEGIES: [Strategy; 6] = [
    Strategy::VelocitiesThenTrigLow,
    Strategy::Frequent,
    Strategy::VelocitiesFirst,
    Strategy::ParametersFirst,
    Strategy::TrigFirst,
    Strategy::TrigLowFirst,
];

impl Strategy {
    fn priority(self, dag: &Dag, f: NodeId) -> u8 {
        use dynamics_spec::InputKind;
        let kind = match dag.node(f) {
            Node::Input(i) => Some(i.kind()),
            _ => None,
        };
        if self == Strategy::TrigFirst {
            return match dag.node(f) {
                Node::SinQ(q) | Node::CosQ(q) => 1 + q,
                _ => 0,
            };
        }
        if self == Strategy::TrigLowFirst {
            return match dag.node(f) {
                Node::SinQ(q) | Node::CosQ(q) => 8 - q,
                _ => 0,
            };
        }
        if self == Strategy::VelocitiesThenTrigLow {
            return match dag.node(f) {
                Node::Input(i) if matches!(i.kind(), InputKind::Qd(_) | InputKind::Qdd(_)) => 10,
                Node::SinQ(q) | Node::CosQ(q) => 8 - q,
                _ => 0,
            };
        }
        match (self, kind) {
            (
                Strategy::Frequent
                | Strategy::TrigFirst
                | Strategy::TrigLowFirst
                | Strategy::VelocitiesThenTrigLow,
                _,
            ) => 0,
            (Strategy::VelocitiesFirst, Some(InputKind::Qd(_) | InputKind::Qdd(_))) => 1,
            (Strategy::ParametersFirst, Some(k))
                if !matches!(k, InputKind::Q(_) | InputKind::Qd(_) | InputKind::Qdd(_)) =>
            {
                1
            }
            _ => 0,
        }
    }
}

/// Rebuilds the roots with every sum factorised; returns the new roots.
pub fn factorise(dag: &mut Dag, roots: &[NodeId], strategy: Strategy) -> Vec<NodeId> {
    let mut memo: HashMap<NodeId, NodeId> = HashMap::new();
    roots
        .iter()
        .map(|&r| rebuild(dag, r, &mut memo, strategy))
        .collect()
}

fn rebuild(
    dag: &mut Dag,
    id: NodeId,
    memo: &mut HashMap<NodeId, NodeId>,
    strategy: Strategy,
) -> NodeId {
    if let Some(&n) = memo.get(&id) {
        return n;
    }
    let out = match dag.node(id).clone() {
        Node::Const(_) | Node::Input(_) | Node::SinQ(_) | Node::CosQ(_) => id,
        Node::Sin(a) => {
            let a = rebuild(dag, a, memo, strategy);
            dag.sin_of(a)
        }
        Node::Cos(a) => {
            let a = rebuild(dag, a, memo, strategy);
            dag.cos_of(a)
        }
        Node::LaneOf(a, k) => {
            let a = rebuild(dag, a, memo, strategy);
            dag.lane_of(a, k)
        }
        Node::Pow(b, n) => {
            let b = rebuild(dag, b, memo, strategy);
            dag.pow(b, n)
        }
        Node::Div(a, b) => {
            let (a, b) = (
                rebuild(dag, a, memo, strategy),
                rebuild(dag, b, memo, strategy),
            );
            dag.div(a, b)
        }
        Node::Mul(c, fs) => {
            let mut items: Vec<NodeId> = fs
                .iter()
                .map(|&f| rebuild(dag, f, memo, strategy))
                .collect();
            items.push(dag.constant(f64::from_bits(c)));
            dag.mul(&items)
        }
        Node::Add(ts) => {
            let terms: Vec<Term> = ts
                .iter()
                .map(|&t| {
                    let (coef, factors) = split(dag, t);
                    let factors = factors
                        .into_iter()
                        .map(|(f, n)| (rebuild(dag, f, memo, strategy), n))
                        .fold(BTreeMap::new(), |mut m, (f, n)| {
                            *m.entry(f).or_insert(0) += n;
                            m
                        });
                    Term { coef, factors }
                })
                .collect();
            factor_sum(dag, terms, strategy)
        }
    };
    memo.insert(id, out);
    out
}

/// A term as coefficient and factor powers (bases of powers unfolded).
fn split(dag: &Dag, t: NodeId) -> (f64, BTreeMap<NodeId, u32>) {
    let mut m = BTreeMap::new();
    let mut add = |f: NodeId| match dag.node(f) {
        Node::Pow(b, n) => *m.entry(*b).or_insert(0) += *n,
        _ => *m.entry(f).or_insert(0) += 1,
    };
    match dag.node(t) {
        Node::Const(b) => return (f64::from_bits(*b), BTreeMap::new()),
        Node::Mul(c, fs) => {
            for &f in fs {
                add(f);
            }
            let c = f64::from_bits(*c);
            return (c, m);
        }
        _ => add(t),
    }
    (1.0, m)
}

/// Builds Σ coef · Π factor^power, factorised. Factors must already be final nodes.
pub fn factor_terms(
    dag: &mut Dag,
    terms: Vec<(f64, BTreeMap<NodeId, u32>)>,
    strategy: Strategy,
) -> NodeId {
    factor_sum(
        dag,
        terms
            .into_iter()
            .map(|(coef, factors)| Term { coef, factors })
            .collect(),
        strategy,
    )
}

fn build_term(dag: &mut Dag, t: &Term) -> NodeId {
    let mut items = vec![dag.constant(t.coef)];
    for (&f, &n) in &t.factors {
        let p = dag.pow(f, n);
        items.push(p);
    }
    dag.mul(&items)
}

fn factor_sum(dag: &mut Dag, terms: Vec<Term>, strategy: Strategy) -> NodeId {
    if terms.len() < 2 {
        return match terms.first() {
            Some(t) => build_term(dag, t),
            None => dag.constant(0.0),
        };
    }
    // The factor that occurs in the most terms.
    let mut count: BTreeMap<NodeId, usize> = BTreeMap::new();
    for t in &terms {
        for &f in t.factors.keys() {
            *count.entry(f).or_insert(0) += 1;
        }
    }
    let best = count.iter().filter(|&(_, &n)| n >= 2).max_by(|a, b| {
        let (pa, pb) = (strategy.priority(dag, *a.0), strategy.priority(dag, *b.0));
        pa.cmp(&pb).then(a.1.cmp(b.1)).then(b.0.cmp(a.0))
    });
    let Some((&f, _)) = best else {
        let built: Vec<NodeId> = terms.iter().map(|t| build_term(dag, t)).collect();
        return dag.add(&built);
    };
    let (mut with, without): (Vec<Term>, Vec<Term>) =
        terms.into_iter().partition(|t| t.factors.contains_key(&f));
    for t in &mut with {
        if let Some(n) = t.factors.get_mut(&f) {
            *n -= 1;
            if *n == 0 {
                t.factors.remove(&f);
            }
        }
    }
    let inner = factor_sum(dag, with, strategy);
    let taken = dag.mul(&[f, inner]);
    let rest = factor_sum(dag, without, strategy);
    dag.add(&[taken, rest])
}
