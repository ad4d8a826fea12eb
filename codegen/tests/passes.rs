//! Property tests of the optimiser passes: for random expressions over joint sines and
//! cosines, velocities, parameters and constants (sums, products, powers, differences and
//! small divisions, with shared subterms), each pass gives an expression with the value of
//! its input. Two checks per case: f64 evaluation at random points where the sin/cos leaves
//! are consistent (s = sin θ, c = cos θ), within a relative tolerance on the magnitude of
//! the terms; and the exact value fingerprints of `hash.rs` (integers modulo 2⁶¹ − 1, with
//! s² + c² = 1 exactly), which must be equal. The constants are dyadic so that both checks
//! are exact up to rounding.

use codegen::dag::{Dag, Node, NodeId};
use codegen::{factor, hash, lower::joint_of, poly, products};
use dynamics_spec::{InputId, InputKind, input_by_name};
use proptest::prelude::*;
use std::collections::HashMap;

/// A random expression as a tree; building it into a [`Dag`] is the canonicalisation.
#[derive(Clone, Debug)]
enum E {
    Const(f64),
    Input(&'static str),
    /// sin or cos of Σ k·q_i.
    Trig(bool, Vec<(u8, i32)>),
    Add(Vec<E>),
    Mul(Vec<E>),
    Neg(Box<E>),
    Sub(Box<E>, Box<E>),
    Pow(Box<E>, u32),
    /// a / (2 + b² + s1²): a division whose denominator stays away from zero and is never
    /// a constant (a folded 1/11 would be rounded, which the exact check cannot follow).
    Div(Box<E>, Box<E>),
    /// e·(a·s_i² + b·c_i² + d): the shapes the s² + c² merge of poly.rs rewrites.
    Pythagoras(Box<E>, u8, f64, f64, f64),
}

const NAMES: [&str; 10] = [
    "qd1", "qd3", "qd5", "qdd2", "p1", "p13", "p40", "a2", "d4", "m3",
];

fn dyadic() -> impl Strategy<Value = f64> {
    (-8i32..=8, 0u32..=2).prop_map(|(k, e)| f64::from(k) / f64::from(1 << e))
}

fn leaf() -> impl Strategy<Value = E> {
    prop_oneof![
        dyadic().prop_map(E::Const),
        prop::sample::select(&NAMES[..]).prop_map(E::Input),
        (any::<bool>(), 1u8..=6).prop_map(|(s, q)| E::Trig(s, vec![(q, 1)])),
        (any::<bool>(), 1u8..=6).prop_map(|(s, q)| E::Trig(s, vec![(q, 1)])),
        (
            any::<bool>(),
            prop::collection::vec((1u8..=6, -2i32..=2), 1..3)
        )
            .prop_map(|(s, v)| E::Trig(s, v)),
    ]
}

fn expr() -> impl Strategy<Value = E> {
    leaf().prop_recursive(4, 48, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 2..5).prop_map(E::Add),
            prop::collection::vec(inner.clone(), 2..4).prop_map(E::Mul),
            inner.clone().prop_map(|e| E::Neg(Box::new(e))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), 2u32..=3).prop_map(|(a, n)| E::Pow(Box::new(a), n)),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Div(Box::new(a), Box::new(b))),
            (inner, 1u8..=6, dyadic(), dyadic(), dyadic())
                .prop_map(|(e, q, a, b, d)| E::Pythagoras(Box::new(e), q, a, b, d)),
        ]
    })
}

/// Several roots, so that passes over a whole function (shared subterms across outputs,
/// pairwise product sharing) are exercised.
fn roots() -> impl Strategy<Value = Vec<E>> {
    prop::collection::vec(expr(), 1..4)
}

fn id(name: &str) -> InputId {
    input_by_name(name).unwrap_or(InputId(0))
}

fn q(i: u8) -> InputId {
    id(&format!("q{i}"))
}

fn build(dag: &mut Dag, e: &E) -> NodeId {
    match e {
        E::Const(c) => dag.constant(*c),
        E::Input(n) => dag.input(id(n)),
        E::Trig(sine, angle) => {
            let terms: Vec<NodeId> = angle
                .iter()
                .map(|&(i, k)| {
                    let (k, qi) = (dag.constant(f64::from(k)), dag.input(q(i)));
                    dag.mul(&[k, qi])
                })
                .collect();
            let arg = dag.add(&terms);
            dag.trig(arg, *sine, &joint_of)
        }
        E::Add(v) => {
            let v: Vec<NodeId> = v.iter().map(|x| build(dag, x)).collect();
            dag.add(&v)
        }
        E::Mul(v) => {
            let v: Vec<NodeId> = v.iter().map(|x| build(dag, x)).collect();
            dag.mul(&v)
        }
        E::Neg(a) => {
            let a = build(dag, a);
            dag.neg(a)
        }
        E::Sub(a, b) => {
            let (a, b) = (build(dag, a), build(dag, b));
            dag.sub(a, b)
        }
        E::Pow(a, n) => {
            let a = build(dag, a);
            dag.pow(a, *n)
        }
        E::Div(a, b) => {
            let (a, b) = (build(dag, a), build(dag, b));
            let (two, b2, s1) = (dag.constant(2.0), dag.pow(b, 2), dag.trig_q(1, true));
            let s1 = dag.pow(s1, 2);
            let den = dag.add(&[two, b2, s1]);
            dag.div(a, den)
        }
        E::Pythagoras(e, i, a, b, d) => {
            let x = build(dag, e);
            let (s, c) = (dag.trig_q(*i, true), dag.trig_q(*i, false));
            let (s2, c2) = (dag.pow(s, 2), dag.pow(c, 2));
            let (a, b, d) = (dag.constant(*a), dag.constant(*b), dag.constant(*d));
            let (t1, t2) = (dag.mul(&[a, s2]), dag.mul(&[b, c2]));
            let inner = dag.add(&[t1, t2, d]);
            dag.mul(&[x, inner])
        }
    }
}

/// A point: joint angles and a value for every other input.
#[derive(Clone, Debug)]
struct Point {
    theta: [f64; 6],
    salt: u64,
}

fn point() -> impl Strategy<Value = Point> {
    (prop::array::uniform6(-3.2f64..3.2), any::<u64>())
        .prop_map(|(theta, salt)| Point { theta, salt })
}

impl Point {
    fn input(&self, i: InputId) -> f64 {
        if let InputKind::Q(j) = i.kind() {
            return self.theta[usize::from(j) - 1];
        }
        // A value in [−2, 2) from the salt and the input (SplitMix64's mixing step).
        let mut z = self.salt ^ u64::from(i.0).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        4.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 2.0
    }
    fn angle(&self, terms: &[(u8, i32)]) -> f64 {
        terms
            .iter()
            .map(|&(i, k)| f64::from(k) * self.theta[usize::from(i) - 1])
            .sum()
    }
}

/// The tree's value and magnitude (the same expression with every term made positive).
fn eval_tree(e: &E, p: &Point) -> (f64, f64) {
    match e {
        E::Const(c) => (*c, c.abs()),
        E::Input(n) => {
            let v = p.input(id(n));
            (v, v.abs())
        }
        E::Trig(sine, a) => {
            let x = p.angle(a);
            (if *sine { x.sin() } else { x.cos() }, 1.0)
        }
        E::Add(v) => v
            .iter()
            .map(|x| eval_tree(x, p))
            .fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d)),
        E::Mul(v) => v
            .iter()
            .map(|x| eval_tree(x, p))
            .fold((1.0, 1.0), |(a, b), (c, d)| (a * c, b * d)),
        E::Neg(a) => {
            let (v, m) = eval_tree(a, p);
            (-v, m)
        }
        E::Sub(a, b) => {
            let ((x, m), (y, n)) = (eval_tree(a, p), eval_tree(b, p));
            (x - y, m + n)
        }
        E::Pow(a, n) => {
            let (v, m) = eval_tree(a, p);
            (v.powi(*n as i32), m.powi(*n as i32))
        }
        E::Div(a, b) => {
            let ((x, m), (y, n)) = (eval_tree(a, p), eval_tree(b, p));
            let den = 2.0 + y * y + p.theta[0].sin().powi(2);
            (x / den, m / den * (1.0 + (n * n + 1.0) / den))
        }
        E::Pythagoras(e, i, a, b, d) => {
            let (x, m) = eval_tree(e, p);
            let t = p.theta[usize::from(*i) - 1];
            let (s, c) = t.sin_cos();
            (
                x * (a * s * s + b * c * c + d),
                m * (a.abs() + b.abs() + d.abs()),
            )
        }
    }
}

/// Value and magnitude of every node reachable from `roots`, and with `joint` the
/// derivative by q_joint and its magnitude (forward mode), in f64.
struct Values {
    v: Vec<f64>,
    m: Vec<f64>,
    dv: Vec<f64>,
    dm: Vec<f64>,
}

fn eval_dag(dag: &Dag, roots: &[NodeId], p: &Point, joint: u8) -> Values {
    let n = dag.len();
    let mut r = Values {
        v: vec![0.0; n],
        m: vec![0.0; n],
        dv: vec![0.0; n],
        dm: vec![0.0; n],
    };
    for id in dag.reachable(roots) {
        let k = id.0 as usize;
        let at = |x: &NodeId| x.0 as usize;
        let (v, m, dv, dm) = match dag.node(id) {
            Node::Const(b) => {
                let c = f64::from_bits(*b);
                (c, c.abs(), 0.0, 0.0)
            }
            Node::Input(i) => {
                let x = p.input(*i);
                let d = if i.kind() == InputKind::Q(joint) {
                    1.0
                } else {
                    0.0
                };
                (x, x.abs(), d, d)
            }
            Node::SinQ(j) | Node::CosQ(j) => {
                let (s, c) = p.theta[usize::from(*j) - 1].sin_cos();
                let d = if *j == joint { 1.0 } else { 0.0 };
                match dag.node(id) {
                    Node::SinQ(_) => (s, 1.0, d * c, d),
                    _ => (c, 1.0, -d * s, d),
                }
            }
            Node::LaneOf(..) => panic!("no lanes in these tests"),
            Node::Sin(a) | Node::Cos(a) => {
                let (x, dx, dmx) = (r.v[at(a)], r.dv[at(a)], r.dm[at(a)]);
                match dag.node(id) {
                    Node::Sin(_) => (x.sin(), 1.0, x.cos() * dx, dmx),
                    _ => (x.cos(), 1.0, -x.sin() * dx, dmx),
                }
            }
            Node::Add(ts) => ts.iter().fold((0.0, 0.0, 0.0, 0.0), |(a, b, c, d), t| {
                let t = at(t);
                (a + r.v[t], b + r.m[t], c + r.dv[t], d + r.dm[t])
            }),
            Node::Mul(cb, fs) => {
                let c = f64::from_bits(*cb);
                fs.iter().fold((c, c.abs(), 0.0, 0.0), |(a, b, da, db), f| {
                    let f = at(f);
                    (
                        a * r.v[f],
                        b * r.m[f],
                        da * r.v[f] + a * r.dv[f],
                        db * r.m[f] + b * r.dm[f],
                    )
                })
            }
            Node::Pow(b, e) => {
                let (x, mx, dx, dmx) = (r.v[at(b)], r.m[at(b)], r.dv[at(b)], r.dm[at(b)]);
                let e = *e as i32;
                (
                    x.powi(e),
                    mx.powi(e),
                    f64::from(e) * x.powi(e - 1) * dx,
                    f64::from(e) * mx.powi(e - 1) * dmx,
                )
            }
            Node::Div(a, b) => {
                let (x, mx, dx, dmx) = (r.v[at(a)], r.m[at(a)], r.dv[at(a)], r.dm[at(a)]);
                let (y, my, dy, dmy) = (r.v[at(b)], r.m[at(b)], r.dv[at(b)], r.dm[at(b)]);
                // The magnitude of a quotient: the numerator's over the denominator's value,
                // times the denominator's own spread of terms.
                let spread = my / y.abs();
                (
                    x / y,
                    mx / y.abs() * spread,
                    (dx * y - x * dy) / (y * y),
                    (dmx * y.abs() + mx * dmy) / (y * y) * spread,
                )
            }
        };
        (r.v[k], r.m[k], r.dv[k], r.dm[k]) = (v, m, dv, dm);
    }
    r
}

/// Relative tolerance on the magnitude of the terms.
const TOL: f64 = 1e-9;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL * scale + 1e-300
}

/// Checks that `after[k]` has the value of `before[k]` for every root: exact fingerprints
/// and f64 values at the points.
fn same_values(
    dag: &Dag,
    before: &[NodeId],
    after: &[NodeId],
    points: &[Point],
) -> Result<(), TestCaseError> {
    let fb = hash::fingerprints(dag, before);
    let fa = hash::fingerprints(dag, after);
    prop_assert_eq!(&fb, &fa, "exact fingerprints differ");
    let all: Vec<NodeId> = before.iter().chain(after).copied().collect();
    for p in points {
        let r = eval_dag(dag, &all, p, 0);
        for (&b, &a) in before.iter().zip(after) {
            let (x, y) = (r.v[b.0 as usize], r.v[a.0 as usize]);
            let scale = r.m[b.0 as usize].max(r.m[a.0 as usize]);
            prop_assert!(
                close(x, y, scale),
                "{x} before, {y} after (terms of magnitude {scale}) at {p:?}"
            );
        }
    }
    Ok(())
}

fn built(es: &[E]) -> (Dag, Vec<NodeId>) {
    let mut dag = Dag::default();
    let roots = es.iter().map(|e| build(&mut dag, e)).collect();
    (dag, roots)
}

proptest! {
    // No regression files in the source tree: a failure prints its minimal input.
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    /// dag.rs: the canonical constructors (flattening, sorting, folding constants,
    /// collecting like terms, powers, angle-sum expansion) keep the tree's value.
    #[test]
    fn canonicalisation_keeps_the_value(es in roots(), points in prop::collection::vec(point(), 3)) {
        let (dag, roots) = built(&es);
        for p in &points {
            let r = eval_dag(&dag, &roots, p, 0);
            for (e, root) in es.iter().zip(&roots) {
                let (want, scale) = eval_tree(e, p);
                let got = r.v[root.0 as usize];
                prop_assert!(close(want, got, scale.max(r.m[root.0 as usize])),
                    "tree {want}, DAG {got} (terms of magnitude {scale}) at {p:?}");
            }
        }
    }

    /// poly.rs: expansion to the polynomial normal form with the s² + c² merge, then
    /// refactorisation by each strategy, keeps every value.
    #[test]
    fn polynomial_form_keeps_the_value(es in roots(), points in prop::collection::vec(point(), 3)) {
        let (mut dag, roots) = built(&es);
        let mut expander = poly::Expander::new();
        let polys: Vec<poly::Poly> = roots.iter().map(|&r| expander.expand(&dag, r)).collect();
        for strategy in factor::STRATEGIES {
            let after: Vec<NodeId> = polys.iter().map(|p| poly::rebuild(&mut dag, p, strategy)).collect();
            same_values(&dag, &roots, &after, &points)?;
        }
    }

    /// factor.rs: each factorisation strategy keeps every value.
    #[test]
    fn factorisation_keeps_the_value(es in roots(), points in prop::collection::vec(point(), 3)) {
        let (mut dag, roots) = built(&es);
        for strategy in factor::STRATEGIES {
            let after = factor::factorise(&mut dag, &roots, strategy);
            same_values(&dag, &roots, &after, &points)?;
        }
    }

    /// products.rs: pairwise product sharing keeps every value, also after factorisation
    /// and expansion (the order `generate` runs the passes in).
    #[test]
    fn product_sharing_keeps_the_value(es in roots(), points in prop::collection::vec(point(), 3)) {
        let (mut dag, roots) = built(&es);
        let after = products::share_pairs(&mut dag, &roots);
        same_values(&dag, &roots, &after, &points)?;
        let factored = factor::factorise(&mut dag, &roots, factor::Strategy::Frequent);
        let after = products::share_pairs(&mut dag, &factored);
        same_values(&dag, &roots, &after, &points)?;
    }

    /// dag.rs `diff`, which derived.rs uses for C, Ṁ, τ and the regressor: ∂/∂q_j agrees
    /// with forward-mode differentiation of the value, for every joint.
    #[test]
    fn derivative_agrees_with_forward_mode(es in roots(), points in prop::collection::vec(point(), 2)) {
        let (mut dag, roots) = built(&es);
        for joint in 1..=6u8 {
            let var = q(joint);
            let mut memo = HashMap::new();
            let derivs: Vec<NodeId> = roots.iter().map(|&r| dag.diff(r, joint, &|i| i == var, &mut memo)).collect();
            let all: Vec<NodeId> = roots.iter().chain(&derivs).copied().collect();
            for p in &points {
                let r = eval_dag(&dag, &all, p, joint);
                for (&root, &d) in roots.iter().zip(&derivs) {
                    let (want, got) = (r.dv[root.0 as usize], r.v[d.0 as usize]);
                    let scale = r.dm[root.0 as usize].max(r.m[d.0 as usize]);
                    prop_assert!(close(want, got, scale),
                        "∂/∂q{joint}: forward mode {want}, diff {got} (magnitude {scale}) at {p:?}");
                }
            }
        }
    }
}

/// The generator reaches what the passes act on: factorisation takes factors out and
/// pairs are shared in many cases (a property over expressions that never trigger a pass
/// would pass vacuously; that the s² + c² merge is reached shows in its mutation, see
/// ARCHITECTURE.md).
#[test]
fn the_random_expressions_exercise_factorisation_and_sharing() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut factored, mut shared) = (0, 0);
    for _ in 0..200 {
        let es = roots().new_tree(&mut runner).expect("a case").current();
        let (mut dag, roots) = built(&es);
        let before = dag.len();
        let f = factor::factorise(&mut dag, &roots, factor::Strategy::Frequent);
        if f != roots && dag.len() > before {
            factored += 1;
        }
        let before = dag.len();
        let _ = products::share_pairs(&mut dag, &roots);
        if dag.len() > before {
            shared += 1;
        }
    }
    assert!(
        factored > 10 && shared > 10,
        "factored {factored}, shared {shared} of 200"
    );
}
