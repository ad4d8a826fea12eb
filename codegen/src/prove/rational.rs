//! Exact rational numbers on i128 with overflow checks: the coefficients of the normal
//! form. The coefficients of the kinematics are small (integers and halves), so a crate of
//! arbitrary precision would buy nothing here; every operation is checked, and an overflow
//! is an error of the proof, never a wrong coefficient.

use std::fmt;

/// num / den in lowest terms, den > 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a.abs()
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    /// One.
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// num / den in lowest terms; `None` for a zero denominator or on overflow.
    pub fn new(num: i128, den: i128) -> Option<Rational> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (mut num, mut den) = (num / g, den / g);
        if den < 0 {
            num = num.checked_neg()?;
            den = den.checked_neg()?;
        }
        Some(Rational { num, den })
    }

    /// An integer.
    pub fn int(n: i128) -> Rational {
        Rational { num: n, den: 1 }
    }

    /// The exact value of a finite f64 (every finite double is a dyadic rational), if it
    /// fits: integers up to 2¹⁰⁰, fractions with denominators up to 2¹²⁰.
    pub fn from_f64(x: f64) -> Option<Rational> {
        if !x.is_finite() {
            return None;
        }
        if x == 0.0 {
            return Some(Rational::ZERO);
        }
        let bits = x.to_bits();
        let sign: i128 = if bits >> 63 == 1 { -1 } else { 1 };
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = (bits & ((1u64 << 52) - 1)) as i128;
        let (mantissa, e) = if exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1i128 << 52), exp - 1075)
        };
        // x = sign · mantissa · 2^e
        if e >= 0 {
            if e > 70 {
                return None;
            }
            Rational::new(sign * (mantissa << e), 1)
        } else {
            // Strip factors of two first, so that halves and quarters stay small.
            let tz = mantissa.trailing_zeros() as i32;
            let shift = (-e).min(tz);
            let (m, e) = (mantissa >> shift, e + shift);
            if e == 0 {
                return Rational::new(sign * m, 1);
            }
            if -e > 120 {
                return None;
            }
            Rational::new(sign * m, 1i128 << (-e))
        }
    }

    /// Whether this is below zero.
    pub fn is_negative(self) -> bool {
        self.num < 0
    }

    /// Whether this is zero.
    pub fn is_zero(self) -> bool {
        self.num == 0
    }

    /// The integer value, if this is an integer.
    pub fn as_integer(self) -> Option<i128> {
        (self.den == 1).then_some(self.num)
    }

    /// self + o, `None` on overflow.
    pub fn checked_add(self, o: Rational) -> Option<Rational> {
        let g = gcd(self.den, o.den);
        let l = self.den / g;
        let num = self
            .num
            .checked_mul(o.den / g)?
            .checked_add(o.num.checked_mul(l)?)?;
        Rational::new(num, self.den.checked_mul(o.den / g)?)
    }

    /// self · o, `None` on overflow.
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        Rational::new(
            (self.num / g1).checked_mul(o.num / g2)?,
            (self.den / g2).checked_mul(o.den / g1)?,
        )
    }

    /// −self.
    pub fn checked_neg(self) -> Option<Rational> {
        Some(Rational {
            num: self.num.checked_neg()?,
            den: self.den,
        })
    }

    /// 1 / self, `None` for zero.
    pub fn recip(self) -> Option<Rational> {
        Rational::new(self.den, self.num)
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_is_exact_and_reduced() {
        let r = |n, d| Rational::new(n, d).expect("valid");
        assert_eq!(r(1, 2).checked_add(r(1, 3)), Some(r(5, 6)));
        assert_eq!(r(2, 4), r(1, 2));
        assert_eq!(r(3, -6), r(-1, 2));
        assert_eq!(r(2, 3).checked_mul(r(3, 4)), Some(r(1, 2)));
        assert_eq!(Rational::from_f64(0.5), Some(r(1, 2)));
        assert_eq!(Rational::from_f64(-3.0), Some(Rational::int(-3)));
        assert_eq!(Rational::from_f64(0.375), Some(r(3, 8)));
        assert_eq!(Rational::int(i128::MAX).checked_add(Rational::ONE), None);
    }
}
