//! Verification support: the independent physics reference, the bridge to the spec
//! interpreter, and a small seeded random generator. The tests themselves are in `tests/`.

pub mod base_fit;
pub mod compare;
pub mod dh_reference;
pub mod double_double;
pub mod high_precision;
pub mod oracle;
pub mod peers;
pub mod proofs;
pub mod reference;
pub mod rng;
pub mod stacked;
pub mod urdf;
pub mod verify;
