//! A tiny seeded random number generator (SplitMix64) for reproducible test states.
//!
//! The tests only need reproducible, reasonably spread samples, not cryptographic quality,
//! so a dependency-free generator keeps every failing case replayable from its seed.

use std::f64::consts::{PI, TAU};

/// SplitMix64 generator: a 64-bit counter passed through a bijective mixing function.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A generator whose whole output sequence is determined by `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform sample from `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        // The top 53 bits give an exactly representable fraction in [0, 1).
        let unit = (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        lo + (hi - lo) * unit
    }

    /// Six joint angles, each uniform in (−π, π].
    pub fn angles(&mut self) -> [f64; 6] {
        std::array::from_fn(|_| {
            let x = PI - TAU * self.uniform(0.0, 1.0);
            // Guard the open end against rounding.
            if x <= -PI { PI } else { x }
        })
    }

    /// Six values, each uniform in `[lo, hi)`.
    pub fn vec6(&mut self, lo: f64, hi: f64) -> [f64; 6] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}
