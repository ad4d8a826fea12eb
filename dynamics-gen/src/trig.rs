//! sin and cos of all six joint angles at once, for the generated code.
//!
//! The generated functions are dominated by their trigonometry: five or six `sin_cos`
//! calls into libm cost as much as the whole mass matrix. Here the angles go four at a
//! time through one branch-free SIMD path (`wide::f64x4`): Cody–Waite reduction by π/2 and
//! the fdlibm kernels (the polynomials of `__kernel_sin` / `__kernel_cos`, error below
//! 1 ulp on [−π/4, π/4]), in Estrin's scheme and with fused multiply-adds where the
//! target has FMA. Its latency is that of every generated function's first use of an
//! angle: six angles took 36 ns with Horner's scheme, unfused products and a rounding
//! instruction, 24 ns so (2-vCPU EPYC, one call after another).
//! Angles beyond ±1e5 rad, NaN and infinities take libm's `sin_cos` instead, so every
//! input gets an accurate result (NaN for NaN and ±∞): the platform's through `std`, or
//! the `libm` crate's without the `std` feature.

// The constants are fdlibm's, digit for digit; their decimal forms round to the intended
// doubles.
#![allow(clippy::excessive_precision)]

/// |x| up to which the fast reduction is accurate (n = round(2x/π) < 2^17).
const FAST_LIMIT: f64 = 1e5;

// π/2 split into parts with trailing zeros, so that n·PIO2_1 and n·PIO2_2 are exact.
#[cfg(not(all(target_feature = "avx", target_feature = "fma")))]
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
#[cfg(not(all(target_feature = "avx", target_feature = "fma")))]
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
#[cfg(not(all(target_feature = "avx", target_feature = "fma")))]
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
// π/2 as the nearest double and the double nearest the rest, for the fused reduction.
#[cfg(all(target_feature = "avx", target_feature = "fma"))]
const PIO2_HI: f64 = core::f64::consts::FRAC_PI_2;
#[cfg(all(target_feature = "avx", target_feature = "fma"))]
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// 1.5·2⁵²: adding it to |y| < 2⁵¹ rounds y to an integer (to nearest) held in the low
/// bits of the sum's mantissa, two's complement modulo 2⁵¹; subtracting it again gives
/// that integer as an f64.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `(sin x, cos x)` on four lanes for |x| ≤ FAST_LIMIT, branch-free: n = round(2x/π) by
/// [`ROUNDER`], the reduction r = x − n·π/2 (two parts with FMA, three without) and
/// fdlibm's polynomials in Estrin's scheme, through `wide`'s `mul_add`. The quadrant
/// n mod 4 comes from the rounder's bits: bit 0 swaps sin and cos (a bit select), bit 1 of
/// n (for sin) and of n + 1 (for cos) flips the sign (an xor). The sign of a zero result
/// is not kept (sin −0 is +0).
#[inline(always)]
pub(crate) fn fast_x4(x: wide::f64x4) -> (wide::f64x4, wide::f64x4) {
    use wide::bytemuck::cast;
    use wide::{f64x4, u64x4};
    let k = f64x4::splat;
    let t = x.mul_add(k(TWO_OVER_PI), k(ROUNDER));
    let n = t - k(ROUNDER);
    let minus_n = -n;
    // With fused multiply-adds, n·π/2 in two parts: n·PIO2_HI is exact inside the first,
    // so r keeps about 106 bits of π/2, an absolute error far below ε for n < 2¹⁷. The
    // condition is `wide`'s for a fused `mul_add` on x86 (`mul_add_is_fused` tests it);
    // elsewhere (no FMA, or another architecture, where `wide` may fuse too) fdlibm's three
    // parts with trailing zeros make each product exact whether fused or not.
    #[cfg(all(target_feature = "avx", target_feature = "fma"))]
    let r = minus_n.mul_add(k(PIO2_LO), minus_n.mul_add(k(PIO2_HI), x));
    #[cfg(not(all(target_feature = "avx", target_feature = "fma")))]
    let r = minus_n.mul_add(
        k(PIO2_2T),
        minus_n.mul_add(k(PIO2_2), minus_n.mul_add(k(PIO2_1), x)),
    );
    let z = r * r;
    // Estrin's scheme: three independent pairs, then two steps in z², so that each
    // polynomial is three multiply-adds deep instead of Horner's five.
    let z2 = z * z;
    let estrin = |c: [f64; 6]| {
        let p01 = z.mul_add(k(c[1]), k(c[0]));
        let p23 = z.mul_add(k(c[3]), k(c[2]));
        let p45 = z.mul_add(k(c[5]), k(c[4]));
        z2.mul_add(z2.mul_add(p45, p23), p01)
    };
    let sin_poly = estrin([S1, S2, S3, S4, S5, S6]);
    let sin_r = (r * z).mul_add(sin_poly, r);
    let hz = k(0.5) * z;
    let w = k(1.0) - hz;
    let cos_poly = estrin([C1, C2, C3, C4, C5, C6]);
    let cos_r = w + (((k(1.0) - w) - hz) + z2 * cos_poly);
    let bits: u64x4 = cast(t);
    let (one, two) = (u64x4::splat(1), u64x4::splat(2));
    let sign = u64x4::splat(1 << 63);
    let odd: f64x4 = cast((bits & one).simd_eq(one));
    let flip_s: f64x4 = cast((bits & two).simd_eq(two) & sign);
    let flip_c: f64x4 = cast(((bits + one) & two).simd_eq(two) & sign);
    let s = odd.bitselect(cos_r, sin_r) ^ flip_s;
    let c = odd.bitselect(sin_r, cos_r) ^ flip_c;
    (s, c)
}

/// sin x by libm: the platform's with `std`, the `libm` crate's without it.
#[inline]
pub(crate) fn sin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sin()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sin(x)
    }
}

/// cos x by libm, as [`sin`].
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.cos()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::cos(x)
    }
}

/// Whether the fast path is accurate for `x` (false for NaN and ±∞).
fn fast_ok(x: f64) -> bool {
    x.abs() <= FAST_LIMIT
}

/// sin and cos of six joint angles on four lanes (four robot states).
#[inline]
pub(crate) fn sin_cos6_x4(q: &[wide::f64x4; 6]) -> ([wide::f64x4; 6], [wide::f64x4; 6]) {
    let mut s = [wide::f64x4::ZERO; 6];
    let mut c = [wide::f64x4::ZERO; 6];
    for j in 0..6 {
        (s[j], c[j]) = fast_x4(q[j]);
    }
    // Rare: a lane beyond the fast range, NaN or infinite: redo its state on the scalar
    // path, which takes libm for exactly those angles. The test is on the vectors (an
    // ordered ≤, false for NaN, as `fast_ok`), one branch for all 24 angles.
    let limit = wide::f64x4::splat(FAST_LIMIT);
    let fast = q.iter().fold(q[0].abs().simd_le(limit), |ok, x| {
        ok & x.abs().simd_le(limit)
    });
    if !fast.all() {
        let arrays: [[f64; 4]; 6] = core::array::from_fn(|j| q[j].to_array());
        let lanes: [([f64; 6], [f64; 6]); 4] =
            core::array::from_fn(|i| sin_cos6(&core::array::from_fn(|j| arrays[j][i])));
        s = core::array::from_fn(|j| wide::f64x4::from(core::array::from_fn(|i| lanes[i].0[j])));
        c = core::array::from_fn(|j| wide::f64x4::from(core::array::from_fn(|i| lanes[i].1[j])));
    }
    (s, c)
}

/// sin and cos of the six joint angles.
#[inline]
pub(crate) fn sin_cos6(q: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
    // Two vectors of four lanes (the last two lanes of the second are padding; eight-lane
    // vectors measured slower here).
    let (sa, ca) = fast_x4(wide::f64x4::from([q[0], q[1], q[2], q[3]]));
    let (sb, cb) = fast_x4(wide::f64x4::from([q[4], q[5], 0.0, 0.0]));
    let (sa, ca, sb, cb) = (sa.to_array(), ca.to_array(), sb.to_array(), cb.to_array());
    let mut s = [sa[0], sa[1], sa[2], sa[3], sb[0], sb[1]];
    let mut c = [ca[0], ca[1], ca[2], ca[3], cb[0], cb[1]];
    // Rare: huge angles, NaN or infinity. One predictable test for all six.
    if !q.iter().all(|&x| fast_ok(x)) {
        for i in 0..6 {
            if !fast_ok(q[i]) {
                (s[i], c[i]) = (sin(q[i]), cos(q[i]));
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / f64::EPSILON.max(f64::EPSILON * b.abs())
    }

    #[test]
    fn agrees_with_libm_to_a_few_ulps() {
        let mut x = -2.0e5;
        let mut worst: f64 = 0.0;
        let mut state = 0x1234_5678_9abc_def0_u64;
        for k in 0..400_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Dense near the joint range, sparse out to ±2e5 (beyond the fast limit).
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            x = if k % 4 == 0 {
                (u - 0.5) * 4.0e5
            } else {
                (u - 0.5) * 20.0
            };
            let (s, c) = sin_cos6(&[x; 6]);
            let (s0, c0) = x.sin_cos();
            // Absolute error in units of ε: near zeros of sin or cos relative error is not
            // the right measure (the reduction's absolute error is what remains).
            worst = worst.max(ulps(s[0], s0)).max(ulps(c[0], c0));
        }
        // 0.5 ε with and without FMA.
        assert!(worst <= 1.0, "worst error {worst} ε at {x}");
    }

    #[test]
    fn four_lanes_agree_with_libm() {
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            let x = [
                k as f64 * 1e-3 - 50.0,
                -(k as f64) * 7.3e-4,
                k as f64 * 0.9 - 4.5e4,
                (k % 17) as f64 * std::f64::consts::FRAC_PI_4,
            ];
            let (s, c) = fast_x4(wide::f64x4::from(x));
            for (i, xi) in x.iter().enumerate() {
                let (s0, c0) = xi.sin_cos();
                worst = worst
                    .max(ulps(s.to_array()[i], s0))
                    .max(ulps(c.to_array()[i], c0));
            }
        }
        assert!(worst <= 1.0, "worst error {worst} ε");
    }

    /// The two-part reduction needs `mul_add` fused where it is compiled: with one
    /// rounding (1 + 2⁻³⁰)(1 − 2⁻³⁰) − 1 is −2⁻⁶⁰, with two it is 0.
    #[cfg(all(target_feature = "avx", target_feature = "fma"))]
    #[test]
    fn mul_add_is_fused() {
        let e = 2f64.powi(-30);
        let a = wide::f64x4::splat(1.0 + e);
        let got = a.mul_add(wide::f64x4::splat(1.0 - e), wide::f64x4::splat(-1.0));
        assert_eq!(got.to_array(), [-2f64.powi(-60); 4]);
    }

    #[test]
    fn four_states_with_huge_and_non_finite_angles_take_libm() {
        let q: [wide::f64x4; 6] = std::array::from_fn(|j| {
            wide::f64x4::from([0.3 * j as f64, 1e300, f64::NAN, 2e5 + j as f64])
        });
        let (s, c) = sin_cos6_x4(&q);
        for j in 0..6 {
            let (s, c) = (s[j].to_array(), c[j].to_array());
            assert!((s[0] - (0.3 * j as f64).sin()).abs() < 1e-15);
            assert_eq!((s[1], c[1]), 1e300f64.sin_cos());
            assert!(s[2].is_nan() && c[2].is_nan());
            assert_eq!((s[3], c[3]), (2e5 + j as f64).sin_cos());
        }
    }

    #[test]
    fn special_values() {
        let (s, c) = sin_cos6(&[0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300]);
        assert_eq!((s[0], c[0]), (0.0, 1.0));
        assert!(s[1] == 0.0 && c[1] == 1.0);
        assert!(s[2].is_nan() && c[2].is_nan());
        assert!(s[3].is_nan() && c[3].is_nan() && s[4].is_nan() && c[4].is_nan());
        assert_eq!((s[5], c[5]), 1e300f64.sin_cos());
        // Exact quadrant points.
        let (s, c) = sin_cos6(&[
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            -std::f64::consts::FRAC_PI_2,
            0.0,
            0.0,
            0.0,
        ]);
        assert!((s[0] - 1.0).abs() < 1e-16 && c[0].abs() < 1e-16);
        assert!(s[1].abs() < 1e-15 && (c[1] + 1.0).abs() < 1e-16);
        assert!((s[2] + 1.0).abs() < 1e-16);
    }
}
