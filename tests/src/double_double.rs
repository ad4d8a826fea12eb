//! Double-double arithmetic: a number as the unevaluated sum `hi + lo` of two f64, about
//! 106 significant bits (≈ 1e-32 relative), for the high-precision truth of the accuracy
//! test.
//!
//! Why our own type and not a multi-precision crate: the accuracy test needs only + − × ÷,
//! sin and cos, to well beyond the ~1e-16 errors it measures; double-double gives 16 more
//! digits than that, runs at a few f64 operations per operation (a software multi-precision
//! float is 10–100× slower, and the test evaluates the spec some 10^6 times), and is a
//! hundred lines whose every step is a textbook error-free transformation (Knuth's
//! two-sum, a two-product by fused multiply-add), tested below against known digits.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `hi + lo` with `|lo| ≤ ulp(hi)/2`: a double-double number.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DoubleDouble {
    /// The leading part: the f64 nearest to the value.
    pub hi: f64,
    /// The trailing part.
    pub lo: f64,
}

/// `a + b = s + e` exactly (Knuth), for any a, b.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a + b = s + e` exactly when `|a| ≥ |b|` (Dekker).
fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a · b = p + e` exactly: the fused multiply-add computes the rounding error of `a · b`
/// with one rounding of an exact quantity.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// π/2 as the sum of three f64 (the first 160 bits), for the argument reduction of sin and cos.
const PI_2: [f64; 3] = [
    std::f64::consts::FRAC_PI_2,
    6.123_233_995_736_766e-17,
    -1.497_384_904_859_169_8e-33,
];

impl DoubleDouble {
    /// The f64 `x`, exactly.
    pub const fn from_f64(x: f64) -> Self {
        DoubleDouble { hi: x, lo: 0.0 }
    }

    /// The value rounded to the nearest f64.
    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }

    /// `|x|`.
    pub fn abs(self) -> Self {
        if self.hi < 0.0 { -self } else { self }
    }

    fn renormalised(hi: f64, lo: f64) -> Self {
        let (hi, lo) = quick_two_sum(hi, lo);
        DoubleDouble { hi, lo }
    }

    /// sin x and cos x to about 1e-31 absolute for |x| up to ~1e6: x is reduced by the
    /// nearest multiple k of π/2 (π/2 to 160 bits, so the reduction loses nothing for
    /// these k), and the Taylor series of the remainder, |r| ≤ π/4, is summed until its
    /// terms drop below 1e-34.
    pub fn sin_cos(self) -> (Self, Self) {
        if !self.hi.is_finite() {
            let nan = Self::from_f64(f64::NAN);
            return (nan, nan);
        }
        // The interpreter asks for sin and cos of the same few angles (q_i, 2q_i, q2 ± q3)
        // hundreds of times per evaluation, and a series costs some sixty double-double
        // operations; a small per-thread cache of this pure function makes the truth of
        // 10,000 states affordable. A hit returns exactly what a miss computes.
        let key = (self.hi.to_bits(), self.lo.to_bits());
        let slot = ((key.0 ^ key.0 >> 29 ^ key.1.rotate_left(17)) % SIN_COS_CACHE as u64) as usize;
        if let Some(hit) = SIN_COS.with(|c| c.get()[slot]).filter(|e| e.0 == key) {
            return hit.1;
        }
        let result = self.sin_cos_uncached();
        SIN_COS.with(|c| {
            let mut entries = c.get();
            entries[slot] = Some((key, result));
            c.set(entries);
        });
        result
    }

    fn sin_cos_uncached(self) -> (Self, Self) {
        let k = (self.hi / PI_2[0]).round();
        let kd = Self::from_f64(k);
        let mut r = self;
        for part in PI_2 {
            r = r - kd * Self::from_f64(part);
        }
        let (s, c) = taylor_sin_cos(r);
        // k mod 4 picks the quadrant: sin(r + kπ/2) is sin r, cos r, −sin r, −cos r.
        match k.rem_euclid(4.0) as u8 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }
}

const SIN_COS_CACHE: usize = 64;

type SinCosEntry = Option<((u64, u64), (DoubleDouble, DoubleDouble))>;

thread_local! {
    static SIN_COS: std::cell::Cell<[SinCosEntry; SIN_COS_CACHE]> =
        const { std::cell::Cell::new([None; SIN_COS_CACHE]) };
}

/// sin r and cos r by their Taylor series, for |r| ≤ π/4 (about 30 terms in all).
fn taylor_sin_cos(r: DoubleDouble) -> (DoubleDouble, DoubleDouble) {
    let r2 = r * r;
    let one = DoubleDouble::from_f64(1.0);
    let (mut sin, mut cos) = (r, one);
    let (mut ts, mut tc) = (r, one);
    let mut n = 1.0;
    while ts.hi.abs() > 1e-34 || tc.hi.abs() > 1e-34 {
        // Term n of cos is (−r²)ⁿ/(2n)!, of sin (−r²)ⁿ r/(2n+1)!: each from the previous
        // by −r² over two exact small integers.
        tc = -(tc * r2) / DoubleDouble::from_f64((2.0 * n - 1.0) * (2.0 * n));
        ts = -(ts * r2) / DoubleDouble::from_f64((2.0 * n) * (2.0 * n + 1.0));
        cos = cos + tc;
        sin = sin + ts;
        n += 1.0;
    }
    (sin, cos)
}

impl Add for DoubleDouble {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        // The accurate ("IEEE") addition: the low parts are summed with their own error
        // term, so cancellation of the high parts keeps full relative accuracy.
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let (s, e) = quick_two_sum(s, e + t);
        Self::renormalised(s, e + f)
    }
}

impl Neg for DoubleDouble {
    type Output = Self;
    fn neg(self) -> Self {
        DoubleDouble {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for DoubleDouble {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}

impl Mul for DoubleDouble {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let (p, e) = two_prod(self.hi, o.hi);
        Self::renormalised(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
}

impl Div for DoubleDouble {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        // Long division: three f64 quotient digits, each from the exact remainder.
        let q1 = self.hi / o.hi;
        let r = self - o * Self::from_f64(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Self::from_f64(q2);
        let q3 = r.hi / o.hi;
        Self::renormalised(q1, q2) + Self::from_f64(q3)
    }
}

impl dynamics_spec::Number for DoubleDouble {
    fn from_f64(x: f64) -> Self {
        DoubleDouble::from_f64(x)
    }
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    fn cos(self) -> Self {
        self.sin_cos().1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Dd = DoubleDouble;

    /// A decimal literal `0.ddd…` or `d.ddd…` to double-double precision, read in chunks of
    /// 15 digits (each an exact f64) scaled by exact powers 10^15 as double-doubles.
    fn decimal(s: &str) -> Dd {
        let negative = s.starts_with('-');
        let s = s.trim_start_matches('-');
        let (int, frac) = s.split_once('.').expect("a decimal point");
        let mut v = Dd::from_f64(int.parse::<f64>().expect("integer part"));
        let e15 = Dd::from_f64(1e15);
        let mut scale = Dd::from_f64(1.0);
        for chunk in frac.as_bytes().chunks(15) {
            let text = std::str::from_utf8(chunk).expect("ascii");
            let digits = text.parse::<f64>().expect("digits");
            scale = scale * e15;
            let pad = Dd::from_f64(10f64.powi(15 - chunk.len() as i32));
            v = v + Dd::from_f64(digits) * pad / scale;
        }
        if negative { -v } else { v }
    }

    fn err(a: Dd, b: Dd) -> f64 {
        (a - b).abs().to_f64()
    }

    // Digits of sin 1, cos 1 and π from the standard tables (35 significant digits).
    const SIN1: &str = "0.84147098480789650665250232163029899962";
    const COS1: &str = "0.54030230586813971740093660744297660373";
    const PI: &str = "3.14159265358979323846264338327950288419";

    #[test]
    fn two_sum_and_two_prod_are_exact() {
        let (s, e) = two_sum(1.0, 1e-20);
        assert_eq!((s, e), (1.0, 1e-20));
        let a = 1.0 + f64::EPSILON;
        // (1 + ε)² = 1 + 2ε + ε², the last term below one ulp of 1.
        let (p, e) = two_prod(a, a);
        assert_eq!(
            (p, e),
            (1.0 + 2.0 * f64::EPSILON, f64::EPSILON * f64::EPSILON)
        );
    }

    #[test]
    fn arithmetic_keeps_the_low_part() {
        let third = Dd::from_f64(1.0) / Dd::from_f64(3.0);
        assert!(err(third * Dd::from_f64(3.0), Dd::from_f64(1.0)) < 1e-32);
        assert!(third.lo != 0.0, "1/3 needs a low part");
        // (1 + 2⁻⁶⁰) − 1 is lost in f64 but kept here.
        let tiny = 2f64.powi(-60);
        let x = Dd::from_f64(1.0) + Dd::from_f64(tiny) - Dd::from_f64(1.0);
        assert_eq!(x.to_f64(), tiny);
        let pi = decimal(PI);
        let pi_2 = Dd::from_f64(PI_2[0]) + Dd::from_f64(PI_2[1]) + Dd::from_f64(PI_2[2]);
        assert!(err(pi_2 * Dd::from_f64(2.0), pi) < 1e-31, "π/2 constant");
    }

    #[test]
    fn sin_and_cos_agree_with_known_digits() {
        let (s, c) = Dd::from_f64(1.0).sin_cos();
        assert!(err(s, decimal(SIN1)) < 1e-31, "sin 1: {s:?}");
        assert!(err(c, decimal(COS1)) < 1e-31, "cos 1: {c:?}");
        // sin π = 0 to the precision of π as a double-double (the reduction path, k = 2).
        let (s, c) = decimal(PI).sin_cos();
        assert!(s.abs().to_f64() < 1e-31 && err(c, Dd::from_f64(-1.0)) < 1e-31);
    }

    #[test]
    fn reduced_arguments_obey_the_angle_formulas() {
        // Every quadrant and large multiples of π/2, checked against the known sin 1, cos 1
        // through exact identities: sin 3 = 3 sin 1 − 4 sin³ 1, cos 3 = 4 cos³ 1 − 3 cos 1,
        // and the double-angle formulas from there up to 3·2⁸ = 768.
        let (s1, c1) = (decimal(SIN1), decimal(COS1));
        let k = Dd::from_f64;
        let mut s = k(3.0) * s1 - k(4.0) * s1 * s1 * s1;
        let mut c = k(4.0) * c1 * c1 * c1 - k(3.0) * c1;
        let mut x = 3.0;
        for _ in 0..9 {
            for sign in [1.0, -1.0] {
                let (gs, gc) = k(sign * x).sin_cos();
                assert!(
                    err(gs, k(sign) * s) < 1e-29 && err(gc, c) < 1e-29,
                    "x = {x}"
                );
            }
            (s, c) = (k(2.0) * s * c, c * c - s * s);
            x *= 2.0;
        }
    }

    #[test]
    fn sin_squared_plus_cos_squared_is_one() {
        let mut x = -7.0;
        while x < 7.0 {
            let (s, c) = Dd::from_f64(x).sin_cos();
            assert!(err(s * s + c * c, Dd::from_f64(1.0)) < 1e-31, "x = {x}");
            assert!((s.to_f64() - x.sin()).abs() < 1e-15, "x = {x}");
            x += 0.0137;
        }
    }
}
