//! Evaluates the spec directly, in f64 (the oracle against which generated code is tested)
//! or in any other [`Number`] type (higher precision, dual numbers for derivatives).

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::check::{Erratum, Expr, Spec};

/// What the interpreter needs of a number: the four operations, negation, sin, cos and
/// constants. `f64` is the default; the test crate evaluates the spec in double-double
/// arithmetic and in dual numbers through the same interpreter, so that every number type
/// sees the same choice of printed or corrected forms and the same memoisation.
pub trait Number:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The constant `x`.
    fn from_f64(x: f64) -> Self;
    /// sin x.
    fn sin(self) -> Self;
    /// cos x.
    fn cos(self) -> Self;
}

impl Number for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// Which printed forms an evaluation uses in place of the corrected ones.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Printed {
    /// The spec in force: corrected forms everywhere.
    #[default]
    None,
    /// The appendix as printed: every printed form.
    All,
    /// Only the printed form of local `.1` of definition `.0`.
    Local(usize, usize),
    /// Only the printed form of output `.1` of definition `.0`.
    Output(usize, usize),
}

impl Printed {
    fn pick<'e>(
        self,
        def: usize,
        local: Option<usize>,
        output: Option<usize>,
        expr: &'e Expr,
        erratum: Option<&'e Erratum>,
    ) -> &'e Expr {
        let printed = match self {
            Printed::None => false,
            Printed::All => true,
            Printed::Local(d, l) => d == def && local == Some(l),
            Printed::Output(d, o) => d == def && output == Some(o),
        };
        match erratum {
            Some(e) if printed => &e.printed,
            _ => expr,
        }
    }
}
use crate::inputs::{INPUTS, InputId};

/// Evaluates definitions of a [`Spec`] for one set of input values.
///
/// Values of other definitions (a base parameter used by another) are computed once and
/// remembered for the lifetime of the evaluator. The number type `T` is `f64` unless
/// chosen with [`Evaluator::with_number`]; the magnitude scale ([`Evaluator::scale_def`])
/// is an f64 notion and exists for `f64` only.
pub struct Evaluator<'a, T = f64> {
    spec: &'a Spec,
    inputs: Vec<T>,
    memo: Vec<Option<Vec<T>>>,
    memo_scale: Vec<Option<Vec<f64>>>,
    printed: Printed,
}

impl<'a> Evaluator<'a> {
    /// An f64 evaluator with every input set to NaN, so that a forgotten input shows.
    pub fn new(spec: &'a Spec) -> Self {
        Self::with_number(spec)
    }
}

impl<'a, T: Number> Evaluator<'a, T> {
    /// An evaluator in the number type `T`, every input set to NaN.
    pub fn with_number(spec: &'a Spec) -> Self {
        Evaluator {
            spec,
            inputs: vec![T::from_f64(f64::NAN); INPUTS.len()],
            memo: vec![None; spec.defs.len()],
            memo_scale: vec![None; spec.defs.len()],
            printed: Printed::None,
        }
    }

    /// Chooses which printed forms to evaluate instead of the corrected ones.
    pub fn use_printed(&mut self, printed: Printed) {
        self.printed = printed;
        self.memo.iter_mut().for_each(|m| *m = None);
        self.memo_scale.iter_mut().for_each(|m| *m = None);
    }

    /// Sets an input and forgets remembered values.
    pub fn set(&mut self, input: InputId, value: T) {
        self.inputs[usize::from(input.0)] = value;
        self.memo.iter_mut().for_each(|m| *m = None);
        self.memo_scale.iter_mut().for_each(|m| *m = None);
    }

    /// Sets an input by its spec name; returns false if there is no such input.
    pub fn set_named(&mut self, name: &str, value: T) -> bool {
        match crate::inputs::input_by_name(name) {
            Some(id) => {
                self.set(id, value);
                true
            }
            None => false,
        }
    }

    /// The values of a definition: one for a scalar, x, y, z for a vector.
    pub fn eval_def(&mut self, index: usize) -> Vec<T> {
        if let Some(v) = &self.memo[index] {
            return v.clone();
        }
        let spec = self.spec;
        let def = &spec.defs[index];
        let sel = self.printed;
        let mut locals = Vec::with_capacity(def.locals.len());
        for (i, l) in def.locals.iter().enumerate() {
            let e = sel.pick(index, Some(i), None, &l.expr, l.erratum.as_ref());
            let v = self.eval(e, &locals);
            locals.push(v);
        }
        let values: Vec<T> = def
            .outputs
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let e = sel.pick(index, None, Some(k), &o.expr, o.erratum.as_ref());
                self.eval(e, &locals)
            })
            .collect();
        self.memo[index] = Some(values.clone());
        values
    }

    /// Evaluates one expression with the given local values.
    pub fn eval(&mut self, e: &Expr, locals: &[T]) -> T {
        match e {
            Expr::Num(n) => T::from_f64(*n),
            Expr::Input(id) => self.inputs[usize::from(id.0)],
            Expr::Local(i) => locals[*i],
            Expr::Def(i) => {
                // A definition used as a value is a scalar (the checker allows only the
                // same group, and only base parameters refer to each other).
                self.eval_def(*i)
                    .first()
                    .copied()
                    .unwrap_or(T::from_f64(f64::NAN))
            }
            Expr::Neg(a) => -self.eval(a, locals),
            Expr::Add(a, b) => self.eval(a, locals) + self.eval(b, locals),
            Expr::Sub(a, b) => self.eval(a, locals) - self.eval(b, locals),
            Expr::Mul(a, b) => self.eval(a, locals) * self.eval(b, locals),
            Expr::Div(a, b) => self.eval(a, locals) / self.eval(b, locals),
            Expr::Pow(a, n) => {
                let x = self.eval(a, locals);
                (0..*n).fold(T::from_f64(1.0), |acc, _| acc * x)
            }
            Expr::Sin(a) => self.eval(a, locals).sin(),
            Expr::Cos(a) => self.eval(a, locals).cos(),
        }
    }
}

impl Evaluator<'_> {
    /// A magnitude that bounds the rounding error of a definition's values: each value
    /// evaluated with every term made non-negative (|a| + |b| for a ± b, |a|·|b| for a·b,
    /// 1 for sin and cos). A computed value is accurate to a few ulps of this scale even
    /// where its terms cancel, so comparisons divide by it rather than by the value.
    pub fn scale_def(&mut self, index: usize) -> Vec<f64> {
        if let Some(v) = &self.memo_scale[index] {
            return v.clone();
        }
        let spec = self.spec;
        let def = &spec.defs[index];
        let sel = self.printed;
        let mut locals = Vec::with_capacity(def.locals.len());
        let mut scales = Vec::with_capacity(def.locals.len());
        for (i, l) in def.locals.iter().enumerate() {
            let e = sel.pick(index, Some(i), None, &l.expr, l.erratum.as_ref());
            let s = self.scale(e, &locals, &scales);
            locals.push(self.eval(e, &locals));
            scales.push(s);
        }
        let values: Vec<f64> = def
            .outputs
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let e = sel.pick(index, None, Some(k), &o.expr, o.erratum.as_ref());
                self.scale(e, &locals, &scales)
            })
            .collect();
        self.memo_scale[index] = Some(values.clone());
        values
    }

    fn scale(&mut self, e: &Expr, locals: &[f64], scales: &[f64]) -> f64 {
        match e {
            Expr::Num(n) => n.abs(),
            Expr::Input(id) => self.inputs[usize::from(id.0)].abs(),
            Expr::Local(i) => scales[*i],
            Expr::Def(i) => self.scale_def(*i).first().copied().unwrap_or(f64::NAN),
            Expr::Neg(a) => self.scale(a, locals, scales),
            Expr::Add(a, b) | Expr::Sub(a, b) => {
                self.scale(a, locals, scales) + self.scale(b, locals, scales)
            }
            Expr::Mul(a, b) => self.scale(a, locals, scales) * self.scale(b, locals, scales),
            Expr::Div(a, b) => self.scale(a, locals, scales) / self.eval(b, locals).abs(),
            Expr::Pow(a, n) => {
                let x = self.scale(a, locals, scales);
                (0..*n).fold(1.0, |acc, _| acc * x)
            }
            Expr::Sin(_) | Expr::Cos(_) => 1.0,
        }
    }
}
