//! Expansion into a polynomial normal form, Pythagorean collection and refactorisation.
//!
//! The printed equations are partly factored, partly expanded, and after differentiation
//! (C, Ṁ, τ) they hold many terms that cancel only once everything is expanded. This pass
//! expands a node into Σ coef · Π atom^k (atoms: inputs, sin q_i, cos q_i, and any other
//! node it does not expand, such as a division), collects like monomials, and merges pairs
//! `X·s_i² + X·c_i² → X` with equal coefficients, and `a·X·s² + b·X·c² + d·X →
//! (a − b)·X·s² + (b + d)·X` where all three terms are present. Both only remove terms and
//! never trade a small term for two large ones (rewriting every s² as 1 − c² would lose
//! relative accuracy near q_i = 0). The result is rebuilt by the greedy factorisation of [`crate::factor`].
//!
//! Expansion can grow a term list; a node whose expansion passes [`MAX_TERMS`] is kept as
//! it is (an atom), so the pass never blows up.

use crate::dag::{Dag, Node, NodeId};
use std::collections::{BTreeMap, HashMap};

/// A polynomial may not have more monomials than this; larger ones stay unexpanded.
pub const MAX_TERMS: usize = 4000;

/// A monomial: atoms with their (positive) exponents, sorted by atom.
type Mono = Vec<(NodeId, u32)>;
/// A polynomial: monomials with non-zero coefficients.
pub type Poly = BTreeMap<Mono, f64>;

fn mono_mul(a: &Mono, b: &Mono) -> Mono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.0 == y.0 => {
                out.push((x.0, x.1 + y.1));
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x.0 < y.0 => {
                out.push(*x);
                i += 1;
            }
            (Some(_), Some(y)) | (None, Some(y)) => {
                out.push(*y);
                j += 1;
            }
            (Some(x), None) => {
                out.push(*x);
                i += 1;
            }
            (None, None) => break,
        }
    }
    out
}

fn poly_mul(a: &Poly, b: &Poly) -> Option<Poly> {
    if a.len().saturating_mul(b.len()) > MAX_TERMS * 8 {
        return None;
    }
    let mut out = Poly::new();
    for (ma, ca) in a {
        for (mb, cb) in b {
            *out.entry(mono_mul(ma, mb)).or_insert(0.0) += ca * cb;
        }
    }
    out.retain(|_, c| *c != 0.0);
    (out.len() <= MAX_TERMS).then_some(out)
}

fn atom(id: NodeId) -> Poly {
    let mut p = Poly::new();
    p.insert(vec![(id, 1)], 1.0);
    p
}

/// Expands nodes into polynomials, remembering results.
pub struct Expander {
    memo: HashMap<NodeId, Poly>,
}

impl Expander {
    /// An expander with an empty memo.
    pub fn new() -> Self {
        Expander {
            memo: HashMap::new(),
        }
    }

    /// The polynomial of `id` (an atom if it does not expand within the limits).
    pub fn expand(&mut self, dag: &Dag, id: NodeId) -> Poly {
        if let Some(p) = self.memo.get(&id) {
            return p.clone();
        }
        let p = match dag.node(id) {
            Node::Const(b) => {
                let mut p = Poly::new();
                let c = f64::from_bits(*b);
                if c != 0.0 {
                    p.insert(Vec::new(), c);
                }
                p
            }
            Node::Add(ts) => {
                let mut p = Poly::new();
                for &t in ts {
                    for (m, c) in self.expand(dag, t) {
                        *p.entry(m).or_insert(0.0) += c;
                    }
                }
                p.retain(|_, c| *c != 0.0);
                if p.len() > MAX_TERMS { atom(id) } else { p }
            }
            Node::Mul(c, fs) => {
                let mut p = Poly::new();
                p.insert(Vec::new(), f64::from_bits(*c));
                let mut ok = true;
                for &f in fs {
                    let pf = self.expand(dag, f);
                    match poly_mul(&p, &pf) {
                        Some(q) => p = q,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if ok { p } else { atom(id) }
            }
            Node::Pow(b, n) => {
                let pb = self.expand(dag, *b);
                let mut p = Poly::new();
                p.insert(Vec::new(), 1.0);
                let mut ok = true;
                for _ in 0..*n {
                    match poly_mul(&p, &pb) {
                        Some(q) => p = q,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if ok { p } else { atom(id) }
            }
            Node::Input(_)
            | Node::SinQ(_)
            | Node::CosQ(_)
            | Node::Sin(_)
            | Node::Cos(_)
            | Node::LaneOf(..)
            | Node::Div(..) => atom(id),
        };
        let p = pythagoras(dag, p);
        self.memo.insert(id, p.clone());
        p
    }
}

impl Default for Expander {
    fn default() -> Self {
        Self::new()
    }
}

/// Merges `k·X·s_i² + k·X·c_i²` into `k·X`, repeatedly.
fn pythagoras(dag: &Dag, mut p: Poly) -> Poly {
    // sin q_i and cos q_i atoms, by joint.
    let mut trig: BTreeMap<u8, (Option<NodeId>, Option<NodeId>)> = BTreeMap::new();
    for m in p.keys() {
        for &(a, _) in m {
            match dag.node(a) {
                Node::SinQ(q) => trig.entry(*q).or_default().0 = Some(a),
                Node::CosQ(q) => trig.entry(*q).or_default().1 = Some(a),
                _ => {}
            }
        }
    }
    loop {
        let mut changed = false;
        for (s, c) in trig.values().filter_map(|&(s, c)| s.zip(c)) {
            let keys: Vec<Mono> = p
                .keys()
                .filter(|m| m.iter().any(|&(a, e)| a == s && e >= 2))
                .cloned()
                .collect();
            for m in keys {
                let Some(&k) = p.get(&m) else { continue };
                // The partner: s^e → s^(e−2), c^f → c^(f+2).
                let mut rest: Vec<(NodeId, u32)> = m
                    .iter()
                    .map(|&(a, e)| if a == s { (a, e - 2) } else { (a, e) })
                    .filter(|&(_, e)| e > 0)
                    .collect();
                let partner = {
                    let cm: Mono = vec![(c, 2)];
                    mono_mul(&rest, &cm)
                };
                rest.sort();
                if p.get(&partner) == Some(&k) {
                    p.remove(&m);
                    p.remove(&partner);
                    let e = p.entry(rest).or_insert(0.0);
                    *e += k;
                    changed = true;
                } else if let (Some(&b), true) = (p.get(&partner), p.contains_key(&rest)) {
                    // a·X·s² + b·X·c² + d·X with all three present: X·c² = X − X·s², so
                    // (a − b)·X·s² + (b + d)·X, one term fewer. All three terms are of the
                    // same size as X, so no cancellation is introduced that was not there.
                    p.remove(&partner);
                    *p.entry(m.clone()).or_insert(0.0) -= b;
                    *p.entry(rest).or_insert(0.0) += b;
                    changed = true;
                }
            }
        }
        p.retain(|_, c| *c != 0.0);
        if !changed {
            return p;
        }
    }
}

/// Rebuilds a polynomial as a DAG node, factorised.
pub fn rebuild(dag: &mut Dag, p: &Poly, strategy: crate::factor::Strategy) -> NodeId {
    let terms: Vec<(f64, BTreeMap<NodeId, u32>)> = p
        .iter()
        .map(|(m, &c)| (c, m.iter().copied().collect::<BTreeMap<_, _>>()))
        .collect();
    crate::factor::factor_terms(dag, terms, strategy)
}
