//! A hash-consed expression DAG in canonical form: building a node that exists returns
//! the existing id, so equal terms meet and common subexpressions are shared for free.
//!
//! Canonical forms: sums and products are flattened and their operands sorted by id;
//! constants are folded into one coefficient per product and one constant per sum; like
//! terms of a sum are collected (`2x + 3x → 5x`, `x − x → 0`); equal factors of a product
//! become powers (`x·x → x²`); sin and cos of integer combinations of joint angles are
//! expanded into products of sin q_i and cos q_i.

use dynamics_spec::InputId;
use std::collections::{BTreeMap, HashMap};

/// The index of a node in its [`Dag`]. Children always have smaller ids than parents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// One node. Floats are stored by their bits so that nodes can be hashed.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A finite constant (never −0.0).
    Const(u64),
    /// An input symbol.
    Input(InputId),
    /// sin q_i.
    SinQ(u8),
    /// cos q_i.
    CosQ(u8),
    /// sin of an argument that is not an integer combination of joint angles.
    Sin(NodeId),
    /// cos of such an argument.
    Cos(NodeId),
    /// A sum of two or more terms, sorted, none of them a sum, at most one constant.
    Add(Vec<NodeId>),
    /// coefficient · Π factors: factors sorted, none a product or constant; the
    /// coefficient is not zero, and if it is one there are at least two factors.
    Mul(u64, Vec<NodeId>),
    /// base^n with n ≥ 2.
    Pow(NodeId, u32),
    /// a / b with b not a constant.
    Div(NodeId, NodeId),
    /// Lane k (0…3) of a vectorised function's value `a`, in every lane: the one operation
    /// that mixes lanes, meant for an `a` that differs between lanes (one made of lane
    /// constants, [`dynamics_spec::InputKind::Lane`]); of any other `a` it is `a`'s value.
    /// Opaque to the algebra: a product or sum is never distributed through it.
    LaneOf(NodeId, u8),
}

impl Node {
    /// The operands of the node, in order (a power's base once).
    pub fn children(&self) -> impl DoubleEndedIterator<Item = NodeId> + '_ {
        let (first, second, rest): (Option<NodeId>, Option<NodeId>, &[NodeId]) = match self {
            Node::Const(_) | Node::Input(_) | Node::SinQ(_) | Node::CosQ(_) => (None, None, &[]),
            Node::Sin(a) | Node::Cos(a) | Node::Pow(a, _) | Node::LaneOf(a, _) => {
                (Some(*a), None, &[])
            }
            Node::Div(a, b) => (Some(*a), Some(*b), &[]),
            Node::Add(v) | Node::Mul(_, v) => (None, None, v),
        };
        first.into_iter().chain(second).chain(rest.iter().copied())
    }

    /// The node with its operands mapped by `m`, nothing else changed (not canonicalised).
    pub fn remapped(&self, m: impl Fn(&NodeId) -> NodeId) -> Node {
        match self {
            Node::Sin(a) => Node::Sin(m(a)),
            Node::Cos(a) => Node::Cos(m(a)),
            Node::LaneOf(a, k) => Node::LaneOf(m(a), *k),
            Node::Add(ts) => Node::Add(ts.iter().map(&m).collect()),
            Node::Mul(c, fs) => Node::Mul(*c, fs.iter().map(&m).collect()),
            Node::Pow(b, n) => Node::Pow(m(b), *n),
            Node::Div(a, b) => Node::Div(m(a), m(b)),
            leaf => leaf.clone(),
        }
    }
}

/// The hasher of codegen's own maps keyed by nodes and ids: FxHash (rustc's: per word, a
/// rotate, an xor and a multiply), several times faster than std's SipHash on these short
/// keys, which are ours and need no protection against collision attacks. Maps with it are
/// only looked up, or iterated into something sorted: their order never reaches the output.
#[derive(Clone, Copy, Default)]
pub struct FxHasher(u64);

impl FxHasher {
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl std::hash::Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
    }
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    fn finish(&self) -> u64 {
        // The last multiplication leaves the low bits weak, and hashbrown picks the bucket
        // from them: rotate the strong high bits down (as rustc-hash 2 does).
        self.0.rotate_left(26)
    }
}

/// A hash map with [`FxHasher`].
pub type FastMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<FxHasher>>;

/// The arena.
#[derive(Clone, Default)]
pub struct Dag {
    nodes: Vec<Node>,
    /// The id of every node with its hash ([`hash_node`]), found by the hash and compared
    /// with the arena's node: each node is stored once, in `nodes`. The hash is kept so that
    /// growing the table never hashes a node again.
    index: hashbrown::HashTable<(u64, NodeId)>,
}

fn hash_node(node: &Node) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = FxHasher::default();
    node.hash(&mut h);
    h.finish()
}

fn bits(x: f64) -> u64 {
    // −0.0 and 0.0 are one constant.
    if x == 0.0 { 0 } else { x.to_bits() }
}

impl Dag {
    /// The node behind an id.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// The nodes reachable from `roots`, ascending (children before parents).
    pub fn reachable(&self, roots: &[NodeId]) -> Vec<NodeId> {
        let mut seen = vec![false; self.len()];
        let mut stack = roots.to_vec();
        let mut found = Vec::new();
        while let Some(id) = stack.pop() {
            if !std::mem::replace(&mut seen[id.0 as usize], true) {
                found.push(id);
                stack.extend(self.node(id).children());
            }
        }
        found.sort_unstable();
        found
    }

    /// The first constant or coefficient below `roots` that is not finite (an overflow or
    /// a division by zero of constant folding), if any: no literal can express it.
    pub fn non_finite_constant(&self, roots: &[NodeId]) -> Option<f64> {
        self.reachable(roots)
            .into_iter()
            .filter_map(|id| match self.node(id) {
                Node::Const(c) | Node::Mul(c, _) => Some(f64::from_bits(*c)),
                _ => None,
            })
            .find(|c| !c.is_finite())
    }

    /// Whether the two arenas hold the same nodes under the same ids (then every pass
    /// gives both the same result).
    pub fn same_nodes(&self, other: &Dag) -> bool {
        self.nodes == other.nodes
    }

    /// Number of nodes ever created.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Interns a node as it is, without canonicalisation (for passes that build forms the
    /// canonical constructors would flatten, such as a product inside a product).
    pub fn intern_raw(&mut self, node: Node) -> NodeId {
        self.intern(node)
    }

    fn intern(&mut self, node: Node) -> NodeId {
        let hash = hash_node(&node);
        let nodes = &self.nodes;
        if let Some(&(_, id)) = self
            .index
            .find(hash, |&(h, id)| h == hash && nodes[id.0 as usize] == node)
        {
            return id;
        }
        let id = NodeId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.index.insert_unique(hash, (hash, id), |&(h, _)| h);
        id
    }

    /// The value of a constant node.
    pub fn const_value(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(*b)),
            _ => None,
        }
    }

    /// A constant.
    pub fn constant(&mut self, x: f64) -> NodeId {
        self.intern(Node::Const(bits(x)))
    }

    /// An input symbol.
    pub fn input(&mut self, id: InputId) -> NodeId {
        self.intern(Node::Input(id))
    }

    /// sin of an argument as it is (no angle-sum expansion).
    pub fn sin_of(&mut self, a: NodeId) -> NodeId {
        self.intern(Node::Sin(a))
    }

    /// cos of an argument as it is (no angle-sum expansion).
    pub fn cos_of(&mut self, a: NodeId) -> NodeId {
        self.intern(Node::Cos(a))
    }

    /// Lane `lane` of `a` in every lane ([`Node::LaneOf`]); a constant is its own lane.
    pub fn lane_of(&mut self, a: NodeId, lane: u8) -> NodeId {
        if self.const_value(a).is_some() {
            return a;
        }
        self.intern(Node::LaneOf(a, lane))
    }

    /// sin q_i or cos q_i as a leaf.
    pub fn trig_q(&mut self, i: u8, sine: bool) -> NodeId {
        self.intern(if sine { Node::SinQ(i) } else { Node::CosQ(i) })
    }

    /// Splits a node into (coefficient, the rest with coefficient one).
    fn split_coefficient(&mut self, id: NodeId) -> (f64, Option<NodeId>) {
        match self.node(id).clone() {
            Node::Const(b) => (f64::from_bits(b), None),
            Node::Mul(c, factors) => {
                let rest = if factors.len() == 1 {
                    factors[0]
                } else {
                    self.intern(Node::Mul(bits(1.0), factors))
                };
                (f64::from_bits(c), Some(rest))
            }
            _ => (1.0, Some(id)),
        }
    }

    /// Sort key of a factor within a product: parameters, then joint velocities and
    /// accelerations, then cos q_i and sin q_i by joint, then compound factors.
    fn factor_rank(&self, id: NodeId) -> (u8, u8, u8) {
        use dynamics_spec::InputKind;
        match self.node(id) {
            Node::Input(i) => match i.kind() {
                InputKind::Qd(_) | InputKind::Qdd(_) | InputKind::Q(_) => (1, 0, 0),
                _ => (0, 0, 0),
            },
            Node::CosQ(q) => (2, *q, 0),
            Node::SinQ(q) => (2, *q, 1),
            Node::Pow(b, _) => self.factor_rank(*b),
            _ => (3, 0, 0),
        }
    }

    /// The product of `items`, in canonical form.
    pub fn mul(&mut self, items: &[NodeId]) -> NodeId {
        let mut coef = 1.0;
        let mut powers: BTreeMap<NodeId, u32> = BTreeMap::new();
        let add_factor = |dag: &Dag, f: NodeId, times: u32, powers: &mut BTreeMap<NodeId, u32>| {
            match dag.node(f) {
                Node::Pow(b, n) => *powers.entry(*b).or_default() += n * times,
                _ => *powers.entry(f).or_default() += times,
            }
        };
        for &item in items {
            match self.node(item).clone() {
                Node::Const(b) => coef *= f64::from_bits(b),
                Node::Mul(c, factors) => {
                    coef *= f64::from_bits(c);
                    for f in factors {
                        add_factor(self, f, 1, &mut powers);
                    }
                }
                _ => add_factor(self, item, 1, &mut powers),
            }
        }
        if coef == 0.0 {
            return self.constant(0.0);
        }
        let mut factors: Vec<NodeId> = Vec::with_capacity(powers.len());
        for (base, n) in powers {
            factors.push(if n == 1 {
                base
            } else {
                self.intern(Node::Pow(base, n))
            });
        }
        // Any fixed order is canonical; this one reads like the paper: parameters first,
        // then velocities, then sines and cosines.
        factors.sort_by_key(|&f| (self.factor_rank(f), f));
        match (factors.len(), coef == 1.0) {
            (0, _) => self.constant(coef),
            (1, true) => factors[0],
            _ => self.intern(Node::Mul(bits(coef), factors)),
        }
    }

    /// The sum of `items`, in canonical form, with like terms collected.
    pub fn add(&mut self, items: &[NodeId]) -> NodeId {
        let mut constant = 0.0;
        let mut terms: BTreeMap<NodeId, f64> = BTreeMap::new();
        let mut stack: Vec<NodeId> = items.iter().rev().copied().collect();
        while let Some(item) = stack.pop() {
            if let Node::Add(ts) = self.node(item) {
                stack.extend(ts.iter().rev().copied());
                continue;
            }
            match self.split_coefficient(item) {
                (c, None) => constant += c,
                (c, Some(rest)) => {
                    if let Node::Add(ts) = self.node(rest).clone() {
                        // k·(a + b) inside a sum is k·a + k·b: distributing a constant is
                        // what lets `S − S` cancel when one S was flattened and one not.
                        let k = self.constant(c);
                        for t in ts.iter().rev() {
                            let scaled = self.mul(&[k, *t]);
                            stack.push(scaled);
                        }
                    } else {
                        *terms.entry(rest).or_default() += c;
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(terms.len() + 1);
        if constant != 0.0 {
            out.push(self.constant(constant));
        }
        for (rest, c) in terms {
            if c != 0.0 {
                let k = self.constant(c);
                out.push(self.mul(&[k, rest]));
            }
        }
        out.sort();
        match out.len() {
            0 => self.constant(0.0),
            1 => out[0],
            _ => self.intern(Node::Add(out)),
        }
    }

    /// −a.
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        let m = self.constant(-1.0);
        self.mul(&[m, a])
    }

    /// a − b.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// a / b. Division by a constant becomes multiplication by its reciprocal.
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match self.const_value(b) {
            Some(c) => {
                let r = self.constant(1.0 / c);
                self.mul(&[a, r])
            }
            None => self.intern(Node::Div(a, b)),
        }
    }

    /// aⁿ, expanded through products (`(2xy)² = 4x²y²`).
    pub fn pow(&mut self, a: NodeId, n: u32) -> NodeId {
        match n {
            0 => self.constant(1.0),
            1 => a,
            _ => {
                if let Some(c) = self.const_value(a) {
                    return self.constant(c.powi(n as i32));
                }
                if matches!(
                    self.node(a),
                    Node::Add(_) | Node::Div(..) | Node::Sin(_) | Node::Cos(_) | Node::LaneOf(..)
                ) {
                    return self.intern(Node::Pow(a, n));
                }
                let items = vec![a; n as usize];
                self.mul(&items)
            }
        }
    }

    /// ∂node/∂q_j, where `is_var` says which input is q_j and `joint` is j. Results are
    /// memoised in `memo` (one map per variable), so shared subterms differentiate once.
    pub fn diff(
        &mut self,
        id: NodeId,
        joint: u8,
        is_var: &dyn Fn(InputId) -> bool,
        memo: &mut HashMap<NodeId, NodeId>,
    ) -> NodeId {
        if let Some(&d) = memo.get(&id) {
            return d;
        }
        let zero = self.constant(0.0);
        let d = match self.node(id).clone() {
            Node::Const(_) => zero,
            Node::Input(i) => {
                if is_var(i) {
                    self.constant(1.0)
                } else {
                    zero
                }
            }
            Node::SinQ(q) => {
                if q == joint {
                    self.trig_q(q, false)
                } else {
                    zero
                }
            }
            Node::CosQ(q) => {
                if q == joint {
                    let s = self.trig_q(q, true);
                    self.neg(s)
                } else {
                    zero
                }
            }
            Node::Sin(a) | Node::Cos(a) => {
                let da = self.diff(a, joint, is_var, memo);
                let outer = if matches!(self.node(id), Node::Sin(_)) {
                    self.intern(Node::Cos(a))
                } else {
                    let s = self.intern(Node::Sin(a));
                    self.neg(s)
                };
                self.mul(&[outer, da])
            }
            Node::Add(ts) => {
                let ds: Vec<NodeId> = ts
                    .iter()
                    .map(|&t| self.diff(t, joint, is_var, memo))
                    .collect();
                self.add(&ds)
            }
            Node::Mul(c, fs) => {
                // Product rule: Σ_k c · f_k' · Π_{j≠k} f_j.
                let coef = self.constant(f64::from_bits(c));
                let mut terms = Vec::new();
                for k in 0..fs.len() {
                    let dk = self.diff(fs[k], joint, is_var, memo);
                    if self.const_value(dk) == Some(0.0) {
                        continue;
                    }
                    let mut factors = vec![coef, dk];
                    factors.extend(
                        fs.iter()
                            .enumerate()
                            .filter(|(j, _)| *j != k)
                            .map(|(_, f)| *f),
                    );
                    terms.push(self.mul(&factors));
                }
                self.add(&terms)
            }
            Node::Pow(b, n) => {
                let db = self.diff(b, joint, is_var, memo);
                let k = self.constant(f64::from(n));
                let p = self.pow(b, n - 1);
                self.mul(&[k, p, db])
            }
            Node::LaneOf(a, k) => {
                // A lane read is linear.
                let da = self.diff(a, joint, is_var, memo);
                self.lane_of(da, k)
            }
            Node::Div(a, b) => {
                // (a' b − a b') / b²
                let (da, db) = (
                    self.diff(a, joint, is_var, memo),
                    self.diff(b, joint, is_var, memo),
                );
                let t1 = self.mul(&[da, b]);
                let t2 = self.mul(&[a, db]);
                let num = self.sub(t1, t2);
                let den = self.pow(b, 2);
                self.div(num, den)
            }
        };
        memo.insert(id, d);
        d
    }

    /// The argument as Σ k_i q_i with integer k_i, if it is one.
    fn joint_combination(
        &self,
        id: NodeId,
        q_of: &dyn Fn(InputId) -> Option<u8>,
    ) -> Option<Vec<(u8, i64)>> {
        let single = |dag: &Dag, t: NodeId| -> Option<(u8, i64)> {
            match dag.node(t) {
                Node::Input(i) => q_of(*i).map(|q| (q, 1)),
                Node::Mul(c, fs) if fs.len() == 1 => {
                    let c = f64::from_bits(*c);
                    let Node::Input(i) = dag.node(fs[0]) else {
                        return None;
                    };
                    let q = q_of(*i)?;
                    (c.fract() == 0.0 && c.abs() <= 16.0).then_some((q, c as i64))
                }
                _ => None,
            }
        };
        match self.node(id) {
            Node::Add(ts) => ts.iter().map(|&t| single(self, t)).collect(),
            _ => single(self, id).map(|t| vec![t]),
        }
    }

    /// sin or cos of `arg`, expanded by the angle-sum formulas when `arg` is an integer
    /// combination of joint angles, so that only sin q_i and cos q_i are ever evaluated.
    pub fn trig(
        &mut self,
        arg: NodeId,
        sine: bool,
        q_of: &dyn Fn(InputId) -> Option<u8>,
    ) -> NodeId {
        if let Some(c) = self.const_value(arg) {
            return self.constant(if sine { c.sin() } else { c.cos() });
        }
        match self.joint_combination(arg, q_of) {
            Some(terms) => {
                // Unroll k·q into k copies of ±q, then fold the angle-sum formulas.
                let mut angles: Vec<(u8, bool)> = Vec::new();
                for (q, k) in terms {
                    for _ in 0..k.unsigned_abs() {
                        angles.push((q, k < 0));
                    }
                }
                let (s, c) = self.sin_cos_of_sum(&angles);
                if sine { s } else { c }
            }
            None => self.intern(if sine { Node::Sin(arg) } else { Node::Cos(arg) }),
        }
    }

    /// (sin Σ, cos Σ) of a sum of ±q_i.
    fn sin_cos_of_sum(&mut self, angles: &[(u8, bool)]) -> (NodeId, NodeId) {
        let Some((&(q, negative), rest)) = angles.split_first() else {
            return (self.constant(0.0), self.constant(1.0));
        };
        let s_q = self.trig_q(q, true);
        let s_a = if negative { self.neg(s_q) } else { s_q };
        let c_a = self.trig_q(q, false);
        if rest.is_empty() {
            return (s_a, c_a);
        }
        let (s_r, c_r) = self.sin_cos_of_sum(rest);
        // sin(a + r) = sin a cos r + cos a sin r; cos(a + r) = cos a cos r − sin a sin r.
        let t1 = self.mul(&[s_a, c_r]);
        let t2 = self.mul(&[c_a, s_r]);
        let sin = self.add(&[t1, t2]);
        let t3 = self.mul(&[c_a, c_r]);
        let t4 = self.mul(&[s_a, s_r]);
        let cos = self.sub(t3, t4);
        (sin, cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(dag: &mut Dag, k: u16) -> NodeId {
        dag.input(InputId(k))
    }
    fn no_q(_: InputId) -> Option<u8> {
        None
    }

    #[test]
    fn sums_are_order_independent() {
        let mut d = Dag::default();
        let (a, b, c) = (x(&mut d, 0), x(&mut d, 1), x(&mut d, 2));
        let ab = d.add(&[a, b]);
        let l = d.add(&[ab, c]);
        let cb = d.add(&[c, b]);
        let r = d.add(&[cb, a]);
        assert_eq!(l, r);
    }

    #[test]
    fn products_are_order_independent_and_fold_constants() {
        let mut d = Dag::default();
        let (a, b) = (x(&mut d, 0), x(&mut d, 1));
        let two = d.constant(2.0);
        let three = d.constant(3.0);
        let l = d.mul(&[two, a, b, three]);
        let six = d.constant(6.0);
        let r = d.mul(&[b, six, a]);
        assert_eq!(l, r);
    }

    #[test]
    fn like_terms_collect_and_cancel() {
        let mut d = Dag::default();
        let (a, b) = (x(&mut d, 0), x(&mut d, 1));
        let ab = d.mul(&[a, b]);
        let ba = d.mul(&[b, a]);
        let diff = d.sub(ab, ba);
        assert_eq!(d.const_value(diff), Some(0.0));
        let sum = d.add(&[ab, ba]);
        let two = d.constant(2.0);
        assert_eq!(sum, d.mul(&[two, ab]));
    }

    #[test]
    fn a_scaled_sum_cancels_against_its_flattened_terms() {
        let mut d = Dag::default();
        let (a, b, c) = (x(&mut d, 0), x(&mut d, 1), x(&mut d, 2));
        let ab = d.add(&[a, b]);
        let abc = d.add(&[ab, c]);
        // (a + b + c) − (a + b) = c, with the subtracted sum kept whole as −1·(a + b).
        let r = d.sub(abc, ab);
        assert_eq!(r, c);
    }

    #[test]
    fn equal_factors_become_powers() {
        let mut d = Dag::default();
        let a = x(&mut d, 0);
        let aa = d.mul(&[a, a]);
        assert_eq!(aa, d.pow(a, 2));
        let aaa = d.mul(&[aa, a]);
        assert_eq!(d.node(aaa), &Node::Pow(a, 3));
    }

    #[test]
    fn division_by_constant_is_a_product() {
        let mut d = Dag::default();
        let a = x(&mut d, 0);
        let two = d.constant(2.0);
        let half = d.constant(0.5);
        assert_eq!(d.div(a, two), d.mul(&[half, a]));
    }

    #[test]
    fn derivatives_follow_the_product_and_chain_rules() {
        let mut d = Dag::default();
        let none = |_: InputId| false;
        let (s3, c3) = (d.trig_q(3, true), d.trig_q(3, false));
        let p = x(&mut d, 40);
        // d/dq3 (p s3 c3²) = p c3³ − 2 p s3² c3
        let c3sq = d.pow(c3, 2);
        let f = d.mul(&[p, s3, c3sq]);
        let df = d.diff(f, 3, &none, &mut HashMap::new());
        let c3cu = d.pow(c3, 3);
        let a = d.mul(&[p, c3cu]);
        let two = d.constant(-2.0);
        let s3sq = d.pow(s3, 2);
        let b = d.mul(&[two, p, s3sq, c3]);
        assert_eq!(df, d.add(&[a, b]));
        // Other joints do not contribute.
        let d4 = d.diff(f, 4, &none, &mut HashMap::new());
        assert_eq!(d.const_value(d4), Some(0.0));
    }

    #[test]
    fn sin_of_double_angle_expands_to_products() {
        let mut d = Dag::default();
        let q3 = x(&mut d, 2);
        let q_of = |i: InputId| (i.0 == 2).then_some(3u8);
        let two = d.constant(2.0);
        let arg = d.mul(&[two, q3]);
        let s = d.trig(arg, true, &q_of);
        let (sq, cq) = (d.trig_q(3, true), d.trig_q(3, false));
        let prod = d.mul(&[sq, cq]);
        assert_eq!(s, d.mul(&[two, prod]));
        let _ = no_q;
    }
}
