//! Dynamics of a 6-DOF industrial arm with a parallelogram-driven joint 3, generated from
//! the equations of a published appendix and verified against a physics reference.

mod types;

pub use types::{Geometry, InertiaTensor, InertialParams};
