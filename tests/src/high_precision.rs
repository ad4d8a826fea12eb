//! The high-precision truth of every generated function, and the magnitude of its terms:
//! the spec evaluated in double-double arithmetic by the interpreter, with exact
//! derivatives (forward-mode dual numbers) for the functions that are derived from M.
//!
//! Why the spec and not the physics reference: the accuracy question is how far the
//! generated f64 code is from the exact value of the function it computes, and that
//! function is the spec's (the generated code equals it symbolically; that it is also the
//! physics is checked elsewhere, to 1e-10). The interpreter is generic over its number
//! type, so the truth sees the same corrected forms as the generator, through code that
//! shares nothing with the generator's optimiser; the reference would have to be rewritten
//! over a scalar trait (its nalgebra matrices need a full `RealField`).
//!
//! The derived functions are not transcribed; they follow from the spec's M and G by their
//! definitions, evaluated here independently of `codegen/src/derived.rs`:
//! Ṁ = Σₖ ∂M/∂qₖ q̇ₖ; C by the Christoffel symbols Cᵢⱼ = Σₖ ½(∂ₖMᵢⱼ + ∂ⱼMᵢₖ − ∂ᵢMⱼₖ) q̇ₖ;
//! bias = C q̇ + G; τ = M q̈ + bias; the regressor column of a parameter π_j is τ with
//! π = e_j (τ is linear in π). The partial derivatives come from dual numbers over
//! double-doubles, exact to the double-double rounding: there is no step size, unlike
//! finite differences, whose truncation and cancellation errors (1e-8…1e-11) would swamp
//! the 1e-16 errors to be measured.
//!
//! The magnitude of an output is the value of the same formula with every term made
//! non-negative (|a| + |b| for a ± b, |a|·|b| for a·b, 1 for sin and cos, |a|/|b| for a/b):
//! for a transcribed output that is `Evaluator::scale_def`; for a derived one it is carried
//! through the derivatives ([`Magnitude`]: the product rule with absolute values) and the
//! formulas above. Rounding errors are a few ulps of this magnitude even where terms cancel.

use dynamics_gen::raw::{self, BaseParams, GravityParams};
use dynamics_gen::{Geometry, InertialParams};
use dynamics_spec::{Evaluator, Expr, Group, InputId, InputKind, Number, Spec};
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::double_double::DoubleDouble as Dd;
use crate::oracle::{geometry_by_name, inertials_by_name};

/// A value with its six partial derivatives with respect to q1…q6, in double-double.
#[derive(Clone, Copy, Debug, Default)]
pub struct Dual {
    /// The value.
    pub v: Dd,
    /// ∂/∂q1 … ∂/∂q6.
    pub d: [Dd; 6],
}

impl Number for Dual {
    fn from_f64(x: f64) -> Self {
        Dual {
            v: Dd::from_f64(x),
            d: [Dd::default(); 6],
        }
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual {
            v: s,
            d: self.d.map(|x| x * c),
        }
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual {
            v: c,
            d: self.d.map(|x| -(x * s)),
        }
    }
}

impl Add for Dual {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|k| self.d[k] + o.d[k]),
        }
    }
}
impl Sub for Dual {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}
impl Neg for Dual {
    type Output = Self;
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: self.d.map(|x| -x),
        }
    }
}
// The product and quotient rules mix the operations on purpose.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Mul for Dual {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|k| self.v * o.d[k] + self.d[k] * o.v),
        }
    }
}
// The product and quotient rules mix the operations on purpose.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Div for Dual {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let v = self.v / o.v;
        Dual {
            v,
            d: std::array::from_fn(|k| (self.d[k] - v * o.d[k]) / o.v),
        }
    }
}

/// The magnitude of a value's terms and of its six partial derivatives' terms, with the
/// value itself in f64 (divisions divide by its absolute value, as `scale_def` does).
#[derive(Clone, Copy, Debug, Default)]
pub struct Magnitude {
    /// The value, in f64.
    pub v: f64,
    /// The magnitude of the value.
    pub m: f64,
    /// The magnitudes of ∂/∂q1 … ∂/∂q6.
    pub d: [f64; 6],
}

impl Number for Magnitude {
    fn from_f64(x: f64) -> Self {
        Magnitude {
            v: x,
            m: x.abs(),
            d: [0.0; 6],
        }
    }
    fn sin(self) -> Self {
        // |sin| ≤ 1 and |d sin x| = |cos x| |dx| ≤ |dx|.
        Magnitude {
            v: self.v.sin(),
            m: 1.0,
            d: self.d,
        }
    }
    fn cos(self) -> Self {
        Magnitude {
            v: self.v.cos(),
            m: 1.0,
            d: self.d,
        }
    }
}

impl Add for Magnitude {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Magnitude {
            v: self.v + o.v,
            m: self.m + o.m,
            d: std::array::from_fn(|k| self.d[k] + o.d[k]),
        }
    }
}
impl Sub for Magnitude {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}
impl Neg for Magnitude {
    type Output = Self;
    fn neg(self) -> Self {
        Magnitude { v: -self.v, ..self }
    }
}
// The product and quotient rules mix the operations on purpose.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Mul for Magnitude {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Magnitude {
            v: self.v * o.v,
            m: self.m * o.m,
            d: std::array::from_fn(|k| self.m * o.d[k] + self.d[k] * o.m),
        }
    }
}
// The product and quotient rules mix the operations on purpose.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Div for Magnitude {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let b = o.v.abs();
        Magnitude {
            v: self.v / o.v,
            m: self.m / b,
            d: std::array::from_fn(|k| self.d[k] / b + self.m * o.d[k] / (b * b)),
        }
    }
}

/// The exact value of one output (to double-double precision) and the magnitude of its terms.
#[derive(Clone, Copy, Debug, Default)]
pub struct Exact {
    /// The value.
    pub value: Dd,
    /// The magnitude of its terms.
    pub magnitude: f64,
}

impl Exact {
    /// `|got − value| / magnitude` (0 when both are exactly zero; a NaN never compares
    /// as small).
    pub fn relative_error(&self, got: f64) -> f64 {
        let err = (Dd::from_f64(got) - self.value).abs().to_f64();
        if err == 0.0 {
            0.0
        } else {
            err / self.magnitude.max(f64::MIN_POSITIVE)
        }
    }
}

/// The derived functions at one state, exactly: each matrix row-major, Ṁ and M upper only.
#[derive(Clone, Debug)]
pub struct Derived {
    /// M, upper triangle row by row (M11, M12, …, M66).
    pub m: Vec<Exact>,
    /// Ṁ, upper triangle row by row.
    pub m_dot: Vec<Exact>,
    /// C, 36 entries row by row.
    pub c: Vec<Exact>,
    /// G1…G6.
    pub g: Vec<Exact>,
    /// C q̇ + G.
    pub bias: Vec<Exact>,
    /// M q̈ + C q̇ + G.
    pub tau: Vec<Exact>,
}

fn input(name: &str) -> InputId {
    dynamics_spec::input_by_name(name).unwrap_or_else(|| panic!("the spec has no input {name}"))
}

/// The spec, evaluated exactly (double-double, duals in q) and as magnitudes.
pub struct HighPrecision<'a> {
    spec: &'a Spec,
    exact: Evaluator<'a, Dual>,
    plain: Evaluator<'a, Dd>,
    magnitude: Evaluator<'a, Magnitude>,
    f64: Evaluator<'a>,
    /// The M entries (spec indices, upper triangle row by row) and the base parameters
    /// each one mentions.
    m_entries: Vec<(usize, Vec<InputId>)>,
    g_entries: Vec<usize>,
}

impl<'a> HighPrecision<'a> {
    /// Evaluators over `spec`, every input NaN.
    pub fn new(spec: &'a Spec) -> Self {
        let m_entries = (0..6)
            .flat_map(|i| (i..6).map(move |j| format!("M{}{}", i + 1, j + 1)))
            .map(|name| {
                let index = spec.index_of(&name).expect("an M entry");
                let mut mentioned = Vec::new();
                mentions(spec, index, &mut mentioned);
                (index, mentioned)
            })
            .collect();
        let g_entries = spec.group(Group::Gravity).map(|(i, _)| i).collect();
        HighPrecision {
            spec,
            exact: Evaluator::with_number(spec),
            plain: Evaluator::with_number(spec),
            magnitude: Evaluator::with_number(spec),
            f64: Evaluator::new(spec),
            m_entries,
            g_entries,
        }
    }

    /// Sets an input in all evaluators; a joint position qₖ is the k-th dual variable.
    fn set(&mut self, id: InputId, x: f64) {
        let mut exact = Dual::from_f64(x);
        let mut magnitude = Magnitude::from_f64(x);
        if let InputKind::Q(k) = id.kind() {
            exact.d[usize::from(k - 1)] = Dd::from_f64(1.0);
            magnitude.d[usize::from(k - 1)] = 1.0;
        }
        self.exact.set(id, exact);
        self.plain.set(id, Dd::from_f64(x));
        self.magnitude.set(id, magnitude);
        self.f64.set(id, x);
    }

    fn set_named(&mut self, name: &str, x: f64) {
        self.set(input(name), x);
    }

    fn set_joints(&mut self, q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) {
        for i in 0..6 {
            self.set_named(&format!("q{}", i + 1), q[i]);
            self.set_named(&format!("qd{}", i + 1), qd[i]);
            self.set_named(&format!("qdd{}", i + 1), qdd[i]);
        }
    }

    fn set_physical(&mut self, g: &Geometry, ip: &InertialParams) {
        for (name, v) in geometry_by_name(g) {
            self.set_named(name, v);
        }
        for (name, v) in inertials_by_name(ip) {
            self.set_named(&name, v);
        }
    }

    /// The exact values of a transcribed definition with its `scale_def` magnitudes.
    fn transcribed(&mut self, name: &str) -> Vec<Exact> {
        let index = self.spec.index_of(name).expect("a definition");
        let values = self.plain.eval_def(index);
        let scales = self.f64.scale_def(index);
        values
            .iter()
            .zip(scales)
            .map(|(v, s)| Exact {
                value: *v,
                magnitude: s,
            })
            .collect()
    }

    /// The exact p1…p51 (no p8), in the order of `BaseParams::NAMES`.
    pub fn base_parameters(&mut self, g: &Geometry, ip: &InertialParams) -> Vec<Exact> {
        self.set_physical(g, ip);
        BaseParams::NAMES
            .iter()
            .flat_map(|n| self.transcribed(n))
            .collect()
    }

    /// The exact pg1…pg7.
    pub fn gravity_parameters(&mut self, g: &Geometry, ip: &InertialParams) -> Vec<Exact> {
        self.set_physical(g, ip);
        GravityParams::NAMES
            .iter()
            .flat_map(|n| self.transcribed(n))
            .collect()
    }

    /// The exact ω, ε, a_S of links 1–6 and a_ST, three components each, in that order.
    pub fn link_kinematics(
        &mut self,
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        g: &Geometry,
    ) -> Vec<Exact> {
        for (name, v) in geometry_by_name(g) {
            self.set_named(name, v);
        }
        self.set_joints(q, qd, qdd);
        KINEMATICS
            .iter()
            .flat_map(|n| self.transcribed(n))
            .collect()
    }

    fn set_params(&mut self, p: &[f64; 50], pg: &[f64; 7], g0: f64) {
        for (name, v) in BaseParams::NAMES.iter().zip(p) {
            self.set_named(name, *v);
        }
        for (name, v) in GravityParams::NAMES.iter().zip(pg) {
            self.set_named(name, *v);
        }
        self.set_named("g0", g0);
    }

    /// M, Ṁ, C, G, the bias forces and τ at one state, for base parameters `p`, gravity
    /// parameters `pg` and gravity `g0` (taken as exact inputs).
    pub fn derived(
        &mut self,
        (q, qd, qdd): (&[f64; 6], &[f64; 6], &[f64; 6]),
        p: &BaseParams,
        pg: &GravityParams,
        g0: f64,
    ) -> Derived {
        self.set_joints(q, qd, qdd);
        self.set_params(&p.to_array(), &pg.to_array(), g0);
        let entries: Vec<usize> = self.m_entries.iter().map(|e| e.0).collect();
        let m = entries.iter().map(|&i| self.entry(i)).collect::<Vec<_>>();
        let g = self
            .g_entries
            .clone()
            .iter()
            .map(|&i| self.entry(i))
            .collect();
        from_m_and_g(&m, g, qd, qdd)
    }

    /// The exact regressor: row i, column j is τᵢ with π = e_j (π in the order of
    /// `REGRESSOR_PARAMS`), 6 × 57 row by row.
    pub fn regressor(
        &mut self,
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        g0: f64,
    ) -> Vec<Exact> {
        self.set_joints(q, qd, qdd);
        self.set_params(&[0.0; 50], &[0.0; 7], g0);
        // With every parameter zero, M and G are evaluated once; a column of π_j then
        // re-evaluates only the entries that mention π_j (an entry that does not mention it
        // has the value it has at π = 0).
        let m0: Vec<(Dual, Magnitude)> = self
            .m_entries
            .clone()
            .iter()
            .map(|e| self.entry(e.0))
            .collect();
        let g0s: Vec<(Dual, Magnitude)> = self
            .g_entries
            .clone()
            .iter()
            .map(|&i| self.entry(i))
            .collect();
        let mut columns = Vec::with_capacity(raw::REGRESSOR_LEN);
        for name in raw::REGRESSOR_PARAMS {
            let id = input(name);
            self.set(id, 1.0);
            let m: Vec<(Dual, Magnitude)> = self
                .m_entries
                .clone()
                .iter()
                .zip(&m0)
                .map(|((index, mentioned), zero)| {
                    if mentioned.contains(&id) {
                        self.entry(*index)
                    } else {
                        *zero
                    }
                })
                .collect();
            let g = if matches!(id.kind(), InputKind::GravityParam(_)) {
                self.g_entries
                    .clone()
                    .iter()
                    .map(|&i| self.entry(i))
                    .collect()
            } else {
                g0s.clone()
            };
            columns.push(from_m_and_g(&m, g, qd, qdd).tau);
            self.set(id, 0.0);
        }
        (0..6)
            .flat_map(|i| columns.iter().map(move |c| c[i]))
            .collect()
    }

    fn entry(&mut self, index: usize) -> (Dual, Magnitude) {
        (
            self.exact.eval_def(index)[0],
            self.magnitude.eval_def(index)[0],
        )
    }
}

/// The kinematics definitions in the order of [`HighPrecision::link_kinematics`].
pub const KINEMATICS: [&str; 19] = [
    "omega1", "omega2", "omega3", "omega4", "omega5", "omega6", "eps1", "eps2", "eps3", "eps4",
    "eps5", "eps6", "aS1", "aS2", "aS3", "aS4", "aS5", "aS6", "aST",
];

/// The inputs a definition's corrected form mentions, through the definitions it uses.
fn mentions(spec: &Spec, index: usize, out: &mut Vec<InputId>) {
    fn walk(spec: &Spec, e: &Expr, out: &mut Vec<InputId>) {
        match e {
            Expr::Num(_) | Expr::Local(_) => {}
            Expr::Input(id) => {
                if !out.contains(id) {
                    out.push(*id);
                }
            }
            Expr::Def(i) => mentions(spec, *i, out),
            Expr::Neg(a) | Expr::Pow(a, _) | Expr::Sin(a) | Expr::Cos(a) => walk(spec, a, out),
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                walk(spec, a, out);
                walk(spec, b, out);
            }
        }
    }
    let def = &spec.defs[index];
    for l in &def.locals {
        walk(spec, &l.expr, out);
    }
    for o in &def.outputs {
        walk(spec, &o.expr, out);
    }
}

/// An exact quantity with its magnitude, for the sums of the derived functions.
#[derive(Clone, Copy)]
struct Term {
    v: Dd,
    m: f64,
}

impl Term {
    const ZERO: Term = Term {
        v: Dd::from_f64(0.0),
        m: 0.0,
    };
    fn add(self, o: Term) -> Term {
        Term {
            v: self.v + o.v,
            m: self.m + o.m,
        }
    }
    fn sub(self, o: Term) -> Term {
        Term {
            v: self.v - o.v,
            m: self.m + o.m,
        }
    }
    fn times(self, x: f64) -> Term {
        Term {
            v: self.v * Dd::from_f64(x),
            m: self.m * x.abs(),
        }
    }
    fn exact(self) -> Exact {
        Exact {
            value: self.v,
            magnitude: self.m,
        }
    }
}

/// Ṁ, C, the bias forces and τ from M (with its partial derivatives) and G, by the formulas
/// of the module documentation.
fn from_m_and_g(
    upper: &[(Dual, Magnitude)],
    g: Vec<(Dual, Magnitude)>,
    qd: &[f64; 6],
    qdd: &[f64; 6],
) -> Derived {
    let upper_index = |i: usize, j: usize| {
        let (i, j) = (i.min(j), i.max(j));
        i * 6 - i * (i + 1) / 2 + j
    };
    let m = |i: usize, j: usize| -> Term {
        let (d, mg) = upper[upper_index(i, j)];
        Term { v: d.v, m: mg.m }
    };
    // ∂M_ij/∂q_k.
    let dm = |i: usize, j: usize, k: usize| -> Term {
        let (d, mg) = upper[upper_index(i, j)];
        Term {
            v: d.d[k],
            m: mg.d[k],
        }
    };
    let half = 0.5;
    let c: Vec<Term> = (0..36)
        .map(|n| {
            let (i, j) = (n / 6, n % 6);
            (0..6).fold(Term::ZERO, |acc, k| {
                let christoffel = dm(i, j, k).add(dm(i, k, j)).sub(dm(j, k, i));
                acc.add(christoffel.times(half * qd[k]))
            })
        })
        .collect();
    let m_dot: Vec<Term> = (0..6)
        .flat_map(|i| (i..6).map(move |j| (i, j)))
        .map(|(i, j)| (0..6).fold(Term::ZERO, |acc, k| acc.add(dm(i, j, k).times(qd[k]))))
        .collect();
    let g: Vec<Term> = g.iter().map(|(d, mg)| Term { v: d.v, m: mg.m }).collect();
    let bias: Vec<Term> = (0..6)
        .map(|i| (0..6).fold(g[i], |acc, j| acc.add(c[i * 6 + j].times(qd[j]))))
        .collect();
    let tau: Vec<Term> = (0..6)
        .map(|i| (0..6).fold(bias[i], |acc, j| acc.add(m(i, j).times(qdd[j]))))
        .collect();
    let ex = |v: &[Term]| v.iter().map(|t| t.exact()).collect();
    Derived {
        m: upper
            .iter()
            .map(|(d, mg)| Exact {
                value: d.v,
                magnitude: mg.m,
            })
            .collect(),
        m_dot: ex(&m_dot),
        c: ex(&c),
        g: ex(&g),
        bias: ex(&bias),
        tau: ex(&tau),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{random_geometry, random_inertials};
    use crate::rng::Rng;

    fn spec() -> Spec {
        dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"))
    }

    /// The magnitude carried by [`Magnitude`] is, for M itself, exactly `scale_def`.
    #[test]
    fn the_magnitude_of_m_is_the_interpreters_scale() {
        let spec = spec();
        let mut hp = HighPrecision::new(&spec);
        let mut rng = Rng::new(3);
        let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
        let (p, pg) = (
            raw::base_parameters(&g, &ip),
            raw::gravity_parameters(&g, &ip),
        );
        let (q, qd, qdd) = (rng.angles(), rng.vec6(-3.0, 3.0), rng.vec6(-3.0, 3.0));
        let d = hp.derived((&q, &qd, &qdd), &p, &pg, 9.81);
        for (k, (index, _)) in hp.m_entries.clone().iter().enumerate() {
            assert_eq!(d.m[k].magnitude, hp.f64.scale_def(*index)[0]);
        }
    }

    /// The exact derivatives against central differences in double-double (h = 1e-9: the
    /// truncation error h² M‴/6 ≈ 1e-19, the cancellation 1e-32/h ≈ 1e-23), and
    /// Ṁ − 2C skew-symmetric to double-double rounding.
    #[test]
    fn the_derivatives_are_exact() {
        let spec = spec();
        let mut hp = HighPrecision::new(&spec);
        let mut rng = Rng::new(4);
        let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
        let (p, pg) = (
            raw::base_parameters(&g, &ip),
            raw::gravity_parameters(&g, &ip),
        );
        let (q, qd, qdd) = (rng.angles(), rng.vec6(-3.0, 3.0), rng.vec6(-3.0, 3.0));
        hp.set_joints(&q, &qd, &qdd);
        hp.set_params(&p.to_array(), &pg.to_array(), 9.81);
        let (index, _) = hp.m_entries[3].clone();
        let at = hp.exact.eval_def(index)[0];
        let h = 1e-9;
        for (k, &qk) in q.iter().enumerate() {
            let id = input(&format!("q{}", k + 1));
            let mut value = |x: f64| {
                hp.plain.set(id, Dd::from_f64(qk) + Dd::from_f64(x));
                hp.plain.eval_def(index)[0]
            };
            let fd = (value(h) - value(-h)) / Dd::from_f64(2.0 * h);
            let err = (fd - at.d[k]).abs().to_f64();
            assert!(
                err < 1e-17 * (1.0 + at.d[k].abs().to_f64()),
                "∂M14/∂q{}: {err:e}",
                k + 1
            );
            hp.plain.set(id, Dd::from_f64(qk));
        }
        let d = hp.derived((&q, &qd, &qdd), &p, &pg, 9.81);
        let upper = |i: usize, j: usize| {
            let (i, j) = (i.min(j), i.max(j));
            d.m_dot[i * 6 - i * (i + 1) / 2 + j].value
        };
        for i in 0..6 {
            for j in 0..6 {
                let n = |i: usize, j: usize| upper(i, j) - Dd::from_f64(2.0) * d.c[i * 6 + j].value;
                let skew = (n(i, j) + n(j, i)).abs().to_f64();
                assert!(skew < 1e-26, "(Ṁ − 2C) not skew at {i}{j}: {skew:e}");
            }
        }
    }
}
