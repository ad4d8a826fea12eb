//! Verification support: the independent physics reference and test utilities.

pub mod reference;
pub mod rng;
