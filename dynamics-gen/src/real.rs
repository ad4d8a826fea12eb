//! The scalar types the generated functions run on: `f64` for one state, [`F64x4`] for
//! four states at once in SIMD lanes, and `f32` for controllers whose FPU is single
//! precision.
//!
//! The joint-state functions are generic over [`Real`]; with `f64` they compile to the same
//! code as if written for `f64`. With `F64x4` every operation works on four lanes, which
//! the compiler maps onto vector instructions (two SSE2 registers by default, one AVX
//! register with `-C target-cpu=native`), so four states cost little more than one.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// What the generated code needs of a scalar.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The value `x` (in every lane).
    fn splat(x: f64) -> Self;
    /// `a·b + c`, fused where the target has FMA.
    fn fma(a: Self, b: Self, c: Self) -> Self;
    /// sin and cos of the six joint angles.
    fn sin_cos6(q: &[Self; 6]) -> ([Self; 6], [Self; 6]);
    /// sin x.
    fn sin(x: Self) -> Self;
    /// cos x.
    fn cos(x: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn fma(a: Self, b: Self, c: Self) -> Self {
        crate::fma(a, b, c)
    }
    #[inline(always)]
    fn sin_cos6(q: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
        crate::sin_cos6(q)
    }
    #[inline(always)]
    fn sin(x: Self) -> Self {
        crate::trig::sin(x)
    }
    #[inline(always)]
    fn cos(x: Self) -> Self {
        crate::trig::cos(x)
    }
}

/// Single precision, for embedded controllers: the arithmetic is `f32`; the parameters
/// (stored as `f64`) are rounded to `f32` once, and sin and cos of the joint angles are
/// computed in `f64` by the same kernels and rounded once, so that the trigonometry adds
/// no error beyond that rounding (README.md states the accuracy of the whole path).
impl Real for f32 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn fma(a: Self, b: Self, c: Self) -> Self {
        #[cfg(all(feature = "std", target_feature = "fma"))]
        {
            a.mul_add(b, c)
        }
        #[cfg(not(all(feature = "std", target_feature = "fma")))]
        {
            a * b + c
        }
    }
    #[inline(always)]
    fn sin_cos6(q: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
        let (s, c) = crate::sin_cos6(&q.map(f64::from));
        (s.map(|x| x as f32), c.map(|x| x as f32))
    }
    #[inline(always)]
    fn sin(x: Self) -> Self {
        crate::trig::sin(f64::from(x)) as f32
    }
    #[inline(always)]
    fn cos(x: Self) -> Self {
        crate::trig::cos(f64::from(x)) as f32
    }
}

/// Four `f64` lanes: four robot states evaluated together (a `wide::f64x4`: one AVX
/// register with `-C target-cpu=native`, two SSE2 registers otherwise).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F64x4(pub wide::f64x4);

impl F64x4 {
    /// The four lanes.
    #[must_use]
    pub fn to_array(self) -> [f64; 4] {
        self.0.to_array()
    }

    /// The vector of four lanes.
    #[must_use]
    #[inline(always)]
    pub fn from_array(lanes: [f64; 4]) -> Self {
        F64x4(wide::f64x4::from(lanes))
    }

    /// Lane `k` (0…3); the generated vectorised functions read their outputs so.
    ///
    /// # Panics
    /// If `k` is not a lane (the generated code asks for lanes 0…3 only).
    #[must_use]
    #[inline(always)]
    pub fn lane(self, k: usize) -> f64 {
        self.0.to_array()[k]
    }

    /// Lane `k` (0…3) in every lane: the generated vectorised functions mix lanes so (a
    /// product with M⁻¹ of values held one row per lane).
    ///
    /// # Panics
    /// If `k` is not a lane (the generated code asks for lanes 0…3 only).
    #[must_use]
    #[inline(always)]
    pub fn broadcast(self, k: usize) -> Self {
        F64x4(wide::f64x4::splat(self.lane(k)))
    }

    /// Six lane-vectors from four states of six values each.
    #[must_use]
    pub fn from_states(states: &[[f64; 6]; 4]) -> [Self; 6] {
        core::array::from_fn(|j| {
            F64x4(wide::f64x4::from([
                states[0][j],
                states[1][j],
                states[2][j],
                states[3][j],
            ]))
        })
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F64x4(self.0 $op o.0)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl Neg for F64x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F64x4(-self.0)
    }
}

impl Real for F64x4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x4(wide::f64x4::splat(x))
    }
    #[inline(always)]
    fn fma(a: Self, b: Self, c: Self) -> Self {
        #[cfg(target_feature = "fma")]
        {
            F64x4(a.0.mul_add(b.0, c.0))
        }
        #[cfg(not(target_feature = "fma"))]
        {
            F64x4(a.0 * b.0 + c.0)
        }
    }
    #[inline(always)]
    fn sin_cos6(q: &[Self; 6]) -> ([Self; 6], [Self; 6]) {
        let (s, c) = crate::trig::sin_cos6_x4(&q.map(|x| x.0));
        (s.map(F64x4), c.map(F64x4))
    }
    #[inline(always)]
    fn sin(x: Self) -> Self {
        F64x4(wide::f64x4::from(x.0.to_array().map(crate::trig::sin)))
    }
    #[inline(always)]
    fn cos(x: Self) -> Self {
        F64x4(wide::f64x4::from(x.0.to_array().map(crate::trig::cos)))
    }
}
