//! Deterministic hashes of DAG nodes: a structural hash that names temporaries after what
//! they compute, and a value fingerprint that changes exactly when an output's value does.
//!
//! Both are our own code (FNV-1a, SplitMix64, arithmetic modulo a prime) rather than std's
//! `DefaultHasher`, whose algorithm is not specified and may change between releases: the
//! hashes reach the generated files, which must be byte-identical on every machine.

use crate::dag::{Dag, Node, NodeId};

/// FNV-1a, 64 bits, fed with bytes and little-endian words.
#[derive(Clone, Copy)]
pub struct Fnv(u64);

impl Fnv {
    /// The FNV-1a offset basis.
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds bytes.
    pub fn bytes(mut self, bytes: &[u8]) -> Self {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }

    /// Feeds a word.
    pub fn word(self, w: u64) -> Self {
        self.bytes(&w.to_le_bytes())
    }

    /// The hash.
    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

/// The structural hash of every node of `dag`, indexed by id: node kind, the children's
/// hashes in order, inputs by name, constants by their bits, sin/cos q_i by joint. It
/// depends on the subexpression alone, never on node ids, so a temporary keeps its name
/// when an edit elsewhere renumbers the DAG.
pub fn structural(dag: &Dag) -> Vec<u64> {
    structural_with(dag, &Leaves::default())
}

/// What a hoisted value ([`dynamics_spec::InputKind::Hoisted`]) stands for in the hashes:
/// the structural hash and the value residues of the node it replaced, indexed by k. A
/// function whose parameter-only nodes became hoisted inputs so keeps the temporaries'
/// names and the outputs' fingerprints of the function it came from.
///
/// Inputs in `exact` are valued by the exact dyadic value of their f64 at every point: a
/// function specialised to a parameter file so gets, output by output, the exact value of
/// the run-time function at those parameters, whatever order its folded (rounded)
/// constants were combined in.
#[derive(Clone, Debug, Default)]
pub struct Leaves {
    /// `(structural hash, residue at each point)` of the k-th hoisted value.
    pub hoisted: Vec<(u64, [u64; POINTS as usize])>,
    /// Inputs with a known value (a specialisation's parameters), in the value
    /// fingerprints only; the structural hashes keep their names.
    pub exact: std::collections::BTreeMap<dynamics_spec::InputId, f64>,
}

impl Leaves {
    fn get(&self, id: dynamics_spec::InputId) -> Option<&(u64, [u64; POINTS as usize])> {
        match id.kind() {
            dynamics_spec::InputKind::Hoisted(k) => self.hoisted.get(usize::from(k)),
            _ => None,
        }
    }
}

/// [`structural`], with hoisted inputs hashed as the nodes they replaced.
pub fn structural_with(dag: &Dag, leaves: &Leaves) -> Vec<u64> {
    let mut h: Vec<u64> = Vec::with_capacity(dag.len());
    // Children have smaller ids than their parents, so one pass in id order suffices.
    for i in 0..dag.len() {
        let node = dag.node(NodeId(i as u32));
        let kids = |f: Fnv, v: &[NodeId], h: &[u64]| {
            v.iter()
                .fold(f.word(v.len() as u64), |f, c| f.word(h[c.0 as usize]))
        };
        let f = Fnv::new();
        let v = match node {
            Node::Const(b) => f.bytes(b"const").word(*b),
            Node::Input(id) => match leaves.get(*id) {
                Some(&(hash, _)) => {
                    h.push(hash);
                    continue;
                }
                None => f.bytes(b"input").bytes(id.name().as_bytes()),
            },
            Node::SinQ(q) => f.bytes(b"sinq").word(u64::from(*q)),
            Node::CosQ(q) => f.bytes(b"cosq").word(u64::from(*q)),
            Node::Sin(a) => f.bytes(b"sin").word(h[a.0 as usize]),
            Node::Cos(a) => f.bytes(b"cos").word(h[a.0 as usize]),
            Node::Add(ts) => kids(f.bytes(b"add"), ts, &h),
            Node::Mul(c, fs) => kids(f.bytes(b"mul").word(*c), fs, &h),
            Node::Pow(b, n) => f.bytes(b"pow").word(h[b.0 as usize]).word(u64::from(*n)),
            Node::Div(a, b) => f.bytes(b"div").word(h[a.0 as usize]).word(h[b.0 as usize]),
            Node::LaneOf(a, k) => f.bytes(b"lane").word(h[a.0 as usize]).word(u64::from(*k)),
        };
        h.push(v.finish());
    }
    h
}

/// The Mersenne prime 2⁶¹ − 1: the field of the value fingerprints.
const P: u64 = (1 << 61) - 1;

fn add(a: u64, b: u64) -> u64 {
    let s = a + b;
    if s >= P { s - P } else { s }
}

fn sub(a: u64, b: u64) -> u64 {
    if a >= b { a - b } else { a + P - b }
}

fn mul(a: u64, b: u64) -> u64 {
    let x = u128::from(a) * u128::from(b);
    let lo = (x as u64) & P;
    let hi = (x >> 61) as u64;
    add(lo, hi)
}

fn pow(mut a: u64, mut n: u64) -> u64 {
    let mut r = 1;
    while n > 0 {
        if n & 1 == 1 {
            r = mul(r, a);
        }
        a = mul(a, a);
        n >>= 1;
    }
    r
}

/// The inverse modulo P (Fermat); zero has none and maps to zero, see [`fingerprints`].
fn inv(a: u64) -> u64 {
    pow(a, P - 2)
}

/// A finite f64 is the dyadic rational m·2^e exactly; this is its residue.
fn residue_of_f64(x: f64) -> u64 {
    if x == 0.0 || !x.is_finite() {
        // Constants in the DAG are finite (a NaN stands for a missing input and then
        // gets a residue of its own, the same in every run).
        return if x == 0.0 { 0 } else { P - 1 };
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1 << 52) - 1);
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), exp - 1075)
    };
    let m = m % P;
    let two_e = if e >= 0 {
        pow(2, e as u64)
    } else {
        inv(pow(2, (-e) as u64))
    };
    let r = mul(m, two_e);
    if x < 0.0 { sub(0, r) } else { r }
}

/// SplitMix64: a seeded stream of residues.
fn splitmix(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn random_residue(point: u64, what: &[u8]) -> u64 {
    let key = Fnv::new().word(point).bytes(what).finish();
    splitmix(key) % P
}

/// (sin q_i, cos q_i) at a point: (2t/(1+t²), (1−t²)/(1+t²)) for a residue t seeded by the
/// joint, a point of the unit circle modulo P. 1 + t² is zero for no t when −1 is not a
/// square, which holds for P ≡ 3 (mod 4).
fn circle_point(point: u64, q: u8) -> (u64, u64) {
    let t = random_residue(point, &[b'q', q]);
    let t2 = mul(t, t);
    let d = inv(add(1, t2));
    (mul(mul(2, t), d), mul(sub(1, t2), d))
}

/// The seed of sin or cos of an argument with residue `v`.
fn seed_of(tag: &[u8; 3], v: u64) -> [u8; 11] {
    let mut k = [0u8; 11];
    k[..3].copy_from_slice(tag);
    k[3..].copy_from_slice(&v.to_le_bytes());
    k
}

/// Number of evaluation points; each one alone separates two different values except with
/// probability about (degree)/2⁶¹.
pub const POINTS: u64 = 2;

/// The value fingerprint of each root: the roots' values at [`POINTS`] fixed pseudo-random
/// points, computed exactly in the integers modulo P = 2⁶¹ − 1, hashed, as 8 hex digits.
///
/// Every input gets a residue seeded by its name; sin q_i and cos q_i get a point of the
/// unit circle modulo P, (2t/(1+t²), (1−t²)/(1+t²)) for a residue t seeded by the joint, so
/// that s² + c² = 1 holds exactly (the one identity beyond field arithmetic the optimiser
/// uses); constants are the residues of their exact dyadic values; a division multiplies
/// by the inverse; sin and cos of other arguments are seeded by the argument's residue (a
/// function of its value). Arithmetic is exact, so two forms of one value get one
/// fingerprint on every machine, without rounding or libm; two different values (rational
/// functions of the inputs and the circle points) differ at a random point except with
/// probability about degree/P (Schwartz–Zippel). A zero denominator (probability about
/// 1/P) yields zero rather than a panic.
pub fn fingerprints(dag: &Dag, roots: &[NodeId]) -> Vec<String> {
    fingerprints_with(dag, roots, &Leaves::default())
}

/// [`fingerprints`], with hoisted inputs valued as the nodes they replaced.
pub fn fingerprints_with(dag: &Dag, roots: &[NodeId], leaves: &Leaves) -> Vec<String> {
    let residues = residues_with(dag, roots, leaves);
    let mut per_root = vec![Fnv::new(); roots.len()];
    for point in residues {
        for (f, v) in per_root.iter_mut().zip(point) {
            *f = f.word(v);
        }
    }
    per_root
        .into_iter()
        .map(|f| format!("{:08x}", f.finish() >> 32))
        .collect()
}

/// The fingerprints of a vectorised function's output entries: root r valued in lane
/// `lanes.of_roots[r]`, each lane constant ([`dynamics_spec::InputKind::Lane`]) being its
/// whole number in that lane. An entry so gets the fingerprint of the same derivative
/// computed one direction, or one joint force, at a time.
pub fn lane_fingerprints(
    dag: &Dag,
    roots: &[NodeId],
    leaves: &Leaves,
    lanes: &crate::emit::Lanes,
) -> Vec<String> {
    let per_lane = residues_in_lanes(dag, roots, leaves, &lanes.constants);
    (0..roots.len())
        .map(|r| {
            let f = per_lane[lanes.of_root(r)]
                .iter()
                .fold(Fnv::new(), |f, point| f.word(point[r]));
            format!("{:08x}", f.finish() >> 32)
        })
        .collect()
}

/// [`fingerprints_with`], or [`lane_fingerprints`] for a vectorised function.
pub fn plan_fingerprints(
    dag: &Dag,
    roots: &[NodeId],
    leaves: &Leaves,
    lanes: Option<&crate::emit::Lanes>,
) -> Vec<String> {
    match lanes {
        Some(l) => lane_fingerprints(dag, roots, leaves, l),
        None => fingerprints_with(dag, roots, leaves),
    }
}

/// The residue of each root at each of the [`POINTS`] points of [`fingerprints`]
/// (`[point][root]`), hoisted inputs valued by `leaves`.
pub fn residues_with(dag: &Dag, roots: &[NodeId], leaves: &Leaves) -> Vec<Vec<u64>> {
    residues_in_lane(dag, roots, leaves)
}

/// The residue of a node from its operands' (`val`), at `point`, shared by the one-lane and
/// the four-lane evaluation. `input` values an input; `lane_of` a read of another lane.
#[inline(always)]
fn residue_of_node(
    dag: &Dag,
    id: NodeId,
    point: u64,
    val: impl Fn(NodeId) -> u64,
    input: impl Fn(dynamics_spec::InputId) -> u64,
    lane_of: impl Fn(NodeId, u8) -> u64,
) -> u64 {
    match dag.node(id) {
        Node::Const(b) => residue_of_f64(f64::from_bits(*b)),
        Node::Input(i) => input(*i),
        Node::SinQ(q) => circle_point(point, *q).0,
        Node::CosQ(q) => circle_point(point, *q).1,
        Node::Sin(a) => random_residue(point, &seed_of(b"sin", val(*a))),
        Node::Cos(a) => random_residue(point, &seed_of(b"cos", val(*a))),
        Node::Add(ts) => ts.iter().fold(0, |s, t| add(s, val(*t))),
        Node::Mul(c, fs) => fs
            .iter()
            .fold(residue_of_f64(f64::from_bits(*c)), |s, f| mul(s, val(*f))),
        Node::Pow(b, n) => pow(val(*b), u64::from(*n)),
        Node::Div(a, b) => mul(val(*a), inv(val(*b))),
        Node::LaneOf(a, k) => lane_of(*a, *k),
    }
}

/// The residue of an input that is not a lane constant: exact, given by `leaves`, or
/// seeded by its name.
fn input_residue(leaves: &Leaves, point: u64, i: dynamics_spec::InputId) -> u64 {
    match (leaves.exact.get(&i), leaves.get(i)) {
        (Some(&x), _) => residue_of_f64(x),
        (None, Some((_, r))) => r[point as usize],
        (None, None) => random_residue(point, i.name().as_bytes()),
    }
}

/// [`residues_with`]: lane constants valued as inputs, and a read of lane k of a value as
/// the value (one lane's view with every lane alike, as [`Dag::lane_of`] makes the read of
/// a constant; [`residues_in_lanes`] values the lanes).
fn residues_in_lane(dag: &Dag, roots: &[NodeId], leaves: &Leaves) -> Vec<Vec<u64>> {
    let reachable = dag.reachable(roots);
    let mut val = vec![0u64; dag.len()];
    let mut out = Vec::with_capacity(POINTS as usize);
    for point in 0..POINTS {
        for &id in &reachable {
            let v = {
                let get = |n: NodeId| val[n.0 as usize];
                let lane_of = |a: NodeId, _: u8| get(a);
                residue_of_node(
                    dag,
                    id,
                    point,
                    get,
                    |i| input_residue(leaves, point, i),
                    lane_of,
                )
            };
            val[id.0 as usize] = v;
        }
        out.push(roots.iter().map(|r| val[r.0 as usize]).collect());
    }
    out
}

/// The residues of `roots` in each of the four lanes (`[lane][point][root]`), each lane
/// constant ([`dynamics_spec::InputKind::Lane`]) its whole number in that lane and a read of
/// lane k ([`Node::LaneOf`]) the operand's residue in lane k, in every lane.
fn residues_in_lanes(
    dag: &Dag,
    roots: &[NodeId],
    leaves: &Leaves,
    constants: &[[i8; 4]],
) -> Vec<Vec<Vec<u64>>> {
    let reachable = dag.reachable(roots);
    let mut val = vec![[0u64; 4]; dag.len()];
    let mut out: Vec<Vec<Vec<u64>>> = (0..4)
        .map(|_| Vec::with_capacity(POINTS as usize))
        .collect();
    for point in 0..POINTS {
        for &id in &reachable {
            let mut v = [0u64; 4];
            for (l, slot) in v.iter_mut().enumerate() {
                let get = |n: NodeId| val[n.0 as usize][l];
                let input = |i: dynamics_spec::InputId| match i.kind() {
                    // Every lane constant has values (`finish_emitted` checks it first); a
                    // missing one would be valued as an input.
                    dynamics_spec::InputKind::Lane(k)
                        if !leaves.exact.contains_key(&i) && leaves.get(i).is_none() =>
                    {
                        match constants.get(usize::from(k)) {
                            Some(c) => residue_of_f64(f64::from(c[l])),
                            None => random_residue(point, i.name().as_bytes()),
                        }
                    }
                    _ => input_residue(leaves, point, i),
                };
                let lane_of = |a: NodeId, k: u8| val[a.0 as usize][usize::from(k.min(3))];
                *slot = residue_of_node(dag, id, point, get, input, lane_of);
            }
            val[id.0 as usize] = v;
        }
        for (l, lane) in out.iter_mut().enumerate() {
            lane.push(roots.iter().map(|r| val[r.0 as usize][l]).collect());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use dynamics_spec::InputId;

    #[test]
    fn exact_inputs_are_valued_as_their_f64_and_the_product_is_not_rounded() {
        let mut d = Dag::default();
        let (p, q, x) = (
            d.input(InputId(40)),
            d.input(InputId(41)),
            d.input(InputId(42)),
        );
        let pqx = d.mul(&[p, q, x]);
        // 0.1 · 0.3 is not an f64: the folded constant is rounded, the exact product not.
        let tenth = d.constant(0.1);
        let three_tenths = d.constant(0.3);
        let unrounded = d.intern_raw(Node::Mul(1.0f64.to_bits(), vec![tenth, three_tenths, x]));
        let rounded = d.intern_raw(Node::Mul((0.1f64 * 0.3).to_bits(), vec![x]));
        let leaves = Leaves {
            exact: [(InputId(40), 0.1), (InputId(41), 0.3)]
                .into_iter()
                .collect(),
            ..Leaves::default()
        };
        let f = fingerprints_with(&d, &[pqx, unrounded, rounded, p], &leaves);
        assert_eq!(f[0], f[1]);
        assert_ne!(f[0], f[2]);
        // Without a value the input keeps its seeded residue.
        assert_ne!(f[3], fingerprints_with(&d, &[p], &Leaves::default())[0]);
    }

    #[test]
    fn fingerprints_follow_values_not_forms() {
        let mut d = Dag::default();
        let (a, b) = (d.input(InputId(40)), d.input(InputId(41)));
        let (s3, c3) = (d.trig_q(3, true), d.trig_q(3, false));
        // (a + b)² against a² + 2ab + b², built without the canonicaliser's help.
        let sum = d.add(&[a, b]);
        let square = d.intern_raw(Node::Pow(sum, 2));
        let a2 = d.pow(a, 2);
        let b2 = d.pow(b, 2);
        let two = d.constant(2.0);
        let ab2 = d.mul(&[two, a, b]);
        let expanded = d.add(&[a2, ab2, b2]);
        // a·s3² + a·c3² against a.
        let s2 = d.pow(s3, 2);
        let c2 = d.pow(c3, 2);
        let as2 = d.mul(&[a, s2]);
        let ac2 = d.mul(&[a, c2]);
        let pythagoras = d.add(&[as2, ac2]);
        // a / 4 against 0.25·a, and a − b, a·b·s3 against the equal forms' neighbours.
        let four = d.intern_raw(Node::Const(4.0f64.to_bits()));
        let quarter_div = d.intern_raw(Node::Div(a, four));
        let quarter = d.constant(0.25);
        let quarter_mul = d.mul(&[quarter, a]);
        let diff = d.sub(a, b);
        let roots = [
            square,
            expanded,
            pythagoras,
            a,
            quarter_div,
            quarter_mul,
            diff,
            s3,
            c3,
        ];
        let f = fingerprints(&d, &roots);
        assert_eq!(f[0], f[1], "(a + b)² and its expansion");
        assert_eq!(f[2], f[3], "a·s² + a·c² and a");
        assert_eq!(f[4], f[5], "a / 4 and 0.25·a");
        assert_ne!(f[0], f[3]);
        assert_ne!(sum_fp(&mut d, a, b), f[6], "a + b and a − b");
        assert_ne!(f[7], f[8], "sin and cos of one joint");
    }

    /// A read of lane k has, in every lane, the fingerprint of its operand in lane k: here
    /// of (k + 1)·a for the lane constant (1, 2, 3, 4) times a; the lane it reads, and the
    /// lane an entry is taken from, are told apart.
    #[test]
    fn a_lane_read_has_the_fingerprint_of_its_lane() {
        let mut d = Dag::default();
        let a = d.input(InputId(40));
        let ramp = d.input(InputId::lane(0).expect("lane constant 0"));
        let x = d.mul(&[ramp, a]);
        let multiples: Vec<NodeId> = (1..=4)
            .map(|k| {
                let c = d.constant(f64::from(k));
                d.mul(&[c, a])
            })
            .collect();
        let reads: Vec<NodeId> = (0..4).map(|k| d.lane_of(x, k)).collect();
        let lanes = |of_roots: Vec<u8>| crate::emit::Lanes {
            constants: vec![[1, 2, 3, 4]],
            of_roots,
        };
        let leaves = Leaves::default();
        let want = fingerprints(&d, &multiples);
        for lane in 0..4u8 {
            // Every lane of a read holds the same value.
            let got = lane_fingerprints(&d, &reads, &leaves, &lanes(vec![lane; 4]));
            assert_eq!(got, want, "read into lane {lane}");
        }
        // The operand itself differs from lane to lane.
        let x_in = lane_fingerprints(&d, &[x, x], &leaves, &lanes(vec![0, 2]));
        assert_eq!(x_in, [want[0].clone(), want[2].clone()]);
        // Without lanes, one lane's view with every lane alike: a read is its operand.
        let plain = fingerprints(&d, &[reads[0], reads[1], x]);
        assert_eq!(plain[0], plain[2]);
        assert_eq!(plain[1], plain[2]);
    }

    fn sum_fp(d: &mut Dag, a: NodeId, b: NodeId) -> String {
        let s = d.add(&[a, b]);
        fingerprints(d, &[s]).remove(0)
    }

    #[test]
    fn dyadic_constants_are_exact_residues() {
        assert_eq!(residue_of_f64(3.0), 3);
        assert_eq!(mul(residue_of_f64(0.5), 2), 1);
        assert_eq!(add(residue_of_f64(-0.75), residue_of_f64(0.75)), 0);
        assert_eq!(mul(residue_of_f64(1.5), residue_of_f64(4.0)), 6);
    }

    #[test]
    fn circle_points_satisfy_the_pythagorean_identity() {
        for point in 0..POINTS {
            for q in 1..=6 {
                let (s, c) = circle_point(point, q);
                assert_eq!(add(mul(s, s), mul(c, c)), 1);
                // Not a trivial point (s = 0 or c = 0) that would hide terms.
                assert!(s != 0 && c != 0 && s != c);
            }
        }
    }
}
