//! The canonical normal form of the proofs: polynomials in the sines and cosines of the
//! joint positions and in every other input symbol (velocities, accelerations, geometry,
//! physical parameters), with exact rational coefficients, and s_i² + c_i² = 1 applied
//! canonically by rewriting c_i² → 1 − s_i², so that every monomial has degree ≤ 1 in
//! each c_i. Two expressions are equal as functions exactly when their normal forms are
//! equal (the monomials s_iᵏ and s_iᵏ c_i are a basis of the polynomials on the circle).

use super::ProofError;
use super::rational::Rational;
use crate::dag::{Dag, Node, NodeId};
use dynamics_spec::{Expr, InputId, InputKind};
use std::collections::{BTreeMap, HashMap};
use std::fmt;

/// What input symbols and referenced definitions stand for, where an expression is to be
/// expanded in terms of others (a base parameter p_k by its definition in physical
/// parameters). Symbols without an entry stay variables.
#[derive(Clone, Debug, Default)]
pub struct Substitution {
    /// The normal form an input symbol stands for.
    pub inputs: BTreeMap<InputId, Poly>,
    /// The normal form of a definition referenced by index (`Expr::Def`).
    pub defs: BTreeMap<usize, Poly>,
}

/// A variable of the normal form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Var {
    /// An input symbol other than a joint position.
    Input(InputId),
    /// cos q_i.
    Cos(u8),
    /// sin q_i.
    Sin(u8),
}

/// A product of variables with positive exponents, sorted by variable.
pub type Monomial = Vec<(Var, u32)>;

/// A polynomial in normal form: no zero coefficient, no monomial with c_i².
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Poly {
    terms: BTreeMap<Monomial, Rational>,
}

fn overflow() -> ProofError {
    ProofError("a coefficient of the normal form overflows i128".into())
}

/// m · c_i² … rewritten with c_i² = 1 − s_i² until every c-degree is at most one.
fn reduce(
    m: Monomial,
    coef: Rational,
    out: &mut Vec<(Monomial, Rational)>,
) -> Result<(), ProofError> {
    let Some(k) = m
        .iter()
        .position(|&(v, e)| matches!(v, Var::Cos(_)) && e >= 2)
    else {
        out.push((m, coef));
        return Ok(());
    };
    let (Var::Cos(i), e) = m[k] else {
        return Ok(());
    };
    let mut lower = m.clone();
    if e == 2 {
        lower.remove(k);
    } else {
        lower[k].1 = e - 2;
    }
    let with_sine = mul_monomials(&lower, &[(Var::Sin(i), 2)]);
    reduce(lower, coef, out)?;
    reduce(with_sine, coef.checked_neg().ok_or_else(overflow)?, out)
}

fn mul_monomials(a: &[(Var, u32)], b: &[(Var, u32)]) -> Monomial {
    let mut out: BTreeMap<Var, u32> = a.iter().copied().collect();
    for &(v, e) in b {
        *out.entry(v).or_default() += e;
    }
    out.into_iter().collect()
}

impl Poly {
    /// A constant.
    pub fn constant(c: Rational) -> Poly {
        let mut p = Poly::default();
        if !c.is_zero() {
            p.terms.insert(Vec::new(), c);
        }
        p
    }

    /// One variable.
    pub fn var(v: Var) -> Poly {
        let mut p = Poly::default();
        p.terms.insert(vec![(v, 1)], Rational::ONE);
        p
    }

    /// Whether the polynomial is zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Number of monomials.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no monomials (the zero polynomial).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    fn add_term(&mut self, m: Monomial, c: Rational) -> Result<(), ProofError> {
        let sum = match self.terms.get(&m) {
            Some(old) => old.checked_add(c).ok_or_else(overflow)?,
            None => c,
        };
        if sum.is_zero() {
            self.terms.remove(&m);
        } else {
            self.terms.insert(m, sum);
        }
        Ok(())
    }

    /// self + o.
    pub fn add(&self, o: &Poly) -> Result<Poly, ProofError> {
        let mut p = self.clone();
        for (m, c) in &o.terms {
            p.add_term(m.clone(), *c)?;
        }
        Ok(p)
    }

    /// k · self.
    pub fn scale(&self, k: Rational) -> Result<Poly, ProofError> {
        let mut p = Poly::default();
        for (m, c) in &self.terms {
            p.add_term(m.clone(), c.checked_mul(k).ok_or_else(overflow)?)?;
        }
        Ok(p)
    }

    /// self − o.
    pub fn sub(&self, o: &Poly) -> Result<Poly, ProofError> {
        self.add(&o.scale(Rational::int(-1))?)
    }

    /// self · o, reduced.
    pub fn mul(&self, o: &Poly) -> Result<Poly, ProofError> {
        let mut p = Poly::default();
        let mut reduced = Vec::new();
        for (ma, ca) in &self.terms {
            for (mb, cb) in &o.terms {
                reduced.clear();
                reduce(
                    mul_monomials(ma, mb),
                    ca.checked_mul(*cb).ok_or_else(overflow)?,
                    &mut reduced,
                )?;
                for (m, c) in reduced.drain(..) {
                    p.add_term(m, c)?;
                }
            }
        }
        Ok(p)
    }

    /// selfⁿ.
    pub fn pow(&self, n: u32) -> Result<Poly, ProofError> {
        let mut p = Poly::constant(Rational::ONE);
        for _ in 0..n {
            p = p.mul(self)?;
        }
        Ok(p)
    }

    /// The polynomial with every variable for which `zero` holds set to zero (the
    /// monomials that contain one dropped): τ at rest is G.
    pub fn with_zero(&self, zero: impl Fn(Var) -> bool) -> Poly {
        Poly {
            terms: self
                .terms
                .iter()
                .filter(|(m, _)| !m.iter().any(|&(v, _)| zero(v)))
                .map(|(m, c)| (m.clone(), *c))
                .collect(),
        }
    }

    /// ∂/∂q_j, reduced again (d s_j = c_j, d c_j = −s_j).
    pub fn diff_q(&self, j: u8) -> Result<Poly, ProofError> {
        let mut p = Poly::default();
        let mut reduced = Vec::new();
        for (m, c) in &self.terms {
            for (k, &(v, e)) in m.iter().enumerate() {
                let (dv, sign) = match v {
                    Var::Sin(i) if i == j => (Some(Var::Cos(j)), 1),
                    Var::Cos(i) if i == j => (Some(Var::Sin(j)), -1),
                    Var::Input(id) if id.kind() == InputKind::Q(j) => (None, 1),
                    _ => continue,
                };
                let mut rest = m.clone();
                if e == 1 {
                    rest.remove(k);
                } else {
                    rest[k].1 = e - 1;
                }
                let rest = match dv {
                    Some(dv) => mul_monomials(&rest, &[(dv, 1)]),
                    None => rest,
                };
                let k = Rational::int(sign * i128::from(e));
                reduced.clear();
                reduce(rest, c.checked_mul(k).ok_or_else(overflow)?, &mut reduced)?;
                for (m, c) in reduced.drain(..) {
                    p.add_term(m, c)?;
                }
            }
        }
        Ok(p)
    }

    /// The value of a constant polynomial.
    fn as_constant(&self) -> Option<Rational> {
        match self.terms.len() {
            0 => Some(Rational::ZERO),
            1 => self.terms.get(&Vec::new()).copied(),
            _ => None,
        }
    }

    /// (sin, cos) of a polynomial that is an integer combination of joint positions.
    fn sin_cos(&self) -> Result<(Poly, Poly), ProofError> {
        let mut angles: Vec<(u8, i128)> = Vec::new();
        for (m, c) in &self.terms {
            let joint = match m.as_slice() {
                [(Var::Input(id), 1)] => match id.kind() {
                    InputKind::Q(i) => Some(i),
                    _ => None,
                },
                _ => None,
            };
            match (joint, c.as_integer()) {
                (Some(i), Some(k)) if k.abs() <= 16 => angles.push((i, k)),
                _ => {
                    return Err(ProofError(format!(
                        "sin or cos of `{self}`, which is not an integer combination of joint positions"
                    )));
                }
            }
        }
        let (mut s, mut c) = (Poly::default(), Poly::constant(Rational::ONE));
        for (i, k) in angles {
            for _ in 0..k.unsigned_abs() {
                let si = Poly::var(Var::Sin(i)).scale(Rational::int(k.signum()))?;
                let ci = Poly::var(Var::Cos(i));
                // sin(a + b) = sin a cos b + cos a sin b; cos(a + b) = cos a cos b − sin a sin b.
                let s_new = s.mul(&ci)?.add(&c.mul(&si)?)?;
                let c_new = c.mul(&ci)?.sub(&s.mul(&si)?)?;
                (s, c) = (s_new, c_new);
            }
        }
        Ok((s, c))
    }

    /// The normal form of a checked spec expression; `locals` are the normal forms of the
    /// definition's locals, `subst` expands inputs and referenced definitions.
    pub fn from_expr(e: &Expr, locals: &[Poly], subst: &Substitution) -> Result<Poly, ProofError> {
        let rec = |x: &Expr| Poly::from_expr(x, locals, subst);
        Ok(match e {
            Expr::Num(n) => Poly::constant(Rational::from_f64(*n).ok_or_else(|| {
                ProofError(format!("the constant {n} has no exact rational form here"))
            })?),
            Expr::Input(id) => match subst.inputs.get(id) {
                Some(p) => p.clone(),
                None => Poly::var(Var::Input(*id)),
            },
            Expr::Local(i) => locals
                .get(*i)
                .cloned()
                .ok_or_else(|| ProofError(format!("local {i} is not defined")))?,
            Expr::Def(i) => {
                subst.defs.get(i).cloned().ok_or_else(|| {
                    ProofError(format!("definition {i} is referenced but not given"))
                })?
            }
            Expr::Neg(a) => rec(a)?.scale(Rational::int(-1))?,
            Expr::Add(a, b) => rec(a)?.add(&rec(b)?)?,
            Expr::Sub(a, b) => rec(a)?.sub(&rec(b)?)?,
            Expr::Mul(a, b) => rec(a)?.mul(&rec(b)?)?,
            Expr::Div(a, b) => {
                let d = rec(b)?;
                let k = d.as_constant().and_then(Rational::recip).ok_or_else(|| {
                    ProofError("a division by a non-constant is not a polynomial".into())
                })?;
                rec(a)?.scale(k)?
            }
            Expr::Pow(a, n) => rec(a)?.pow(*n)?,
            Expr::Sin(a) => rec(a)?.sin_cos()?.0,
            Expr::Cos(a) => rec(a)?.sin_cos()?.1,
        })
    }

    /// The normal form of a DAG node; `memo` keeps the forms of shared subterms.
    pub fn from_node(
        dag: &Dag,
        id: NodeId,
        memo: &mut HashMap<NodeId, Poly>,
    ) -> Result<Poly, ProofError> {
        if let Some(p) = memo.get(&id) {
            return Ok(p.clone());
        }
        let p = match dag.node(id) {
            Node::Const(b) => {
                let x = f64::from_bits(*b);
                Poly::constant(Rational::from_f64(x).ok_or_else(|| {
                    ProofError(format!("the constant {x} has no exact rational form here"))
                })?)
            }
            Node::Input(i) => Poly::var(Var::Input(*i)),
            Node::LaneOf(..) => {
                return Err(ProofError(
                    "a read of one SIMD lane has no polynomial normal form".into(),
                ));
            }
            Node::SinQ(i) => Poly::var(Var::Sin(*i)),
            Node::CosQ(i) => Poly::var(Var::Cos(*i)),
            Node::Sin(a) | Node::Cos(a) => {
                let (s, c) = Poly::from_node(dag, *a, memo)?.sin_cos()?;
                if matches!(dag.node(id), Node::Sin(_)) {
                    s
                } else {
                    c
                }
            }
            Node::Add(ts) => {
                let mut p = Poly::default();
                for &t in ts {
                    p = p.add(&Poly::from_node(dag, t, memo)?)?;
                }
                p
            }
            Node::Mul(c, fs) => {
                let k = Rational::from_f64(f64::from_bits(*c)).ok_or_else(|| {
                    ProofError("a coefficient has no exact rational form here".into())
                })?;
                let mut p = Poly::constant(k);
                for &f in fs {
                    p = p.mul(&Poly::from_node(dag, f, memo)?)?;
                }
                p
            }
            Node::Pow(b, n) => Poly::from_node(dag, *b, memo)?.pow(*n)?,
            Node::Div(..) => {
                return Err(ProofError(
                    "a division by a non-constant is not a polynomial".into(),
                ));
            }
        };
        memo.insert(id, p.clone());
        Ok(p)
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Var::Input(id) => f.write_str(id.name()),
            Var::Cos(i) => write!(f, "c{i}"),
            Var::Sin(i) => write!(f, "s{i}"),
        }
    }
}

impl Poly {
    /// The variables the polynomial contains.
    pub fn vars(&self) -> std::collections::BTreeSet<Var> {
        self.terms.keys().flatten().map(|&(v, _)| v).collect()
    }

    /// The polynomial in the spec's syntax, with at most `max_terms` monomials written out
    /// and the rest counted (`… and 12 more terms`): a difference of hundreds of terms
    /// stays a line that can be read.
    pub fn text(&self, max_terms: usize) -> String {
        let mut s = String::new();
        if self.terms.is_empty() {
            return "0".into();
        }
        for (n, (m, c)) in self.terms.iter().enumerate() {
            if n == max_terms {
                let rest = self.terms.len() - n;
                s.push_str(&format!(
                    " … and {rest} more term{}",
                    if rest == 1 { "" } else { "s" }
                ));
                break;
            }
            let negative = c.is_negative();
            let magnitude = if negative {
                c.checked_neg().unwrap_or(*c)
            } else {
                *c
            };
            s.push_str(match (n, negative) {
                (0, true) => "-",
                (0, false) => "",
                (_, true) => " - ",
                (_, false) => " + ",
            });
            let mut factors: Vec<String> = Vec::new();
            if magnitude != Rational::ONE || m.is_empty() {
                factors.push(magnitude.to_string());
            }
            for (v, e) in m {
                factors.push(if *e == 1 {
                    v.to_string()
                } else {
                    format!("{v}^{e}")
                });
            }
            s.push_str(&factors.join("*"));
        }
        s
    }
}

impl fmt::Display for Poly {
    /// In the spec's own syntax (`qd1*c3 - qd1*c2`), so that a difference can be read
    /// like an equation.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text(usize::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(i: u8) -> Poly {
        Poly::var(Var::Input(InputId::of(InputKind::Q(i)).expect("q")))
    }

    #[test]
    fn the_pythagorean_identity_reduces_to_one() {
        let (s, c) = q(2).sin_cos().expect("trig");
        let one = s
            .pow(2)
            .and_then(|s2| s2.add(&c.pow(2).expect("c²")))
            .expect("sum");
        assert_eq!(one, Poly::constant(Rational::ONE));
        // c² is written 1 − s²: no monomial of c-degree two remains.
        let c2 = c.pow(2).expect("c²");
        assert_eq!(c2.to_string(), "1 - s2^2");
    }

    #[test]
    fn derivatives_of_sines_and_cosines_are_reduced() {
        // d/dq2 (s2 c2) = c2² − s2² = 1 − 2 s2²
        let s2c2 = Poly::var(Var::Sin(2))
            .mul(&Poly::var(Var::Cos(2)))
            .expect("s2 c2");
        assert_eq!(s2c2.diff_q(2).expect("d").to_string(), "1 - 2*s2^2");
        assert!(s2c2.diff_q(3).expect("d").is_zero());
    }

    #[test]
    fn angle_sums_expand_and_cancel() {
        // cos(q2 − q3) − (c2 c3 + s2 s3) = 0
        let d = q(2).sub(&q(3)).expect("d");
        let (_, c) = d.sin_cos().expect("trig");
        let c2 = Poly::var(Var::Cos(2));
        let c3 = Poly::var(Var::Cos(3));
        let s2 = Poly::var(Var::Sin(2));
        let s3 = Poly::var(Var::Sin(3));
        let want = c2
            .mul(&c3)
            .and_then(|a| a.add(&s2.mul(&s3)?))
            .expect("want");
        assert!(c.sub(&want).expect("diff").is_zero());
    }
}
