#![cfg_attr(not(feature = "std"), no_std)]
#![cfg_attr(docsrs, feature(doc_cfg))]
#![doc = include_str!("../README.md")]
//!
//! ## Where things are
//!
//! - Parameters: [`Geometry`] and [`InertialParams`] (with [`InertiaTensor`]) describe a
//!   robot; [`DynamicParams::from_physical`] turns them into the [`DynamicParams`] every
//!   dynamics function takes (base parameters [`BaseParams`] from [`base_parameters`],
//!   gravity parameters [`GravityParams`] from [`gravity_parameters`], gravity `g0`).
//! - Dynamics: [`mass_matrix`], [`mass_matrix_dot`], [`coriolis_matrix`],
//!   [`gravity_torques`], [`inverse_dynamics`], [`bias_forces`], [`forward_dynamics`] and
//!   [`mass_matrix_inverse`] (errors: [`DynamicsError`]), and [`regressor`] for
//!   identification.
//! - Drives (off unless asked for): [`Drives`] (viscous and Coulomb friction, torque
//!   offsets, rotor inertia with gear ratio), [`inverse_dynamics_with_drives`],
//!   [`mass_matrix_with_drives`], [`forward_dynamics_with_drives`], [`drive_regressor`].
//! - Identification: [`minimal`] (the 33 minimal parameters [`MinimalParams`],
//!   [`minimal_regressor`], the regrouping), [`estimate`] (ordinary and weighted least
//!   squares with σ per parameter).
//! - Derivatives for optimal control: [`inverse_dynamics_derivatives`] (∂τ/∂q, ∂τ/∂q̇) and
//!   [`forward_dynamics_derivatives`] (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ).
//! - Physical parameters prepared once: [`PreparedModel`], and
//!   [`mass_matrix_physical_prepared`], [`inverse_dynamics_physical_prepared`],
//!   [`forward_dynamics_physical_prepared`].
//! - Kinematics: [`link_kinematics`] (takes the [`Geometry`]).
//! - [`raw`]: the generated functions on plain arrays, generic over the scalar [`Real`]
//!   (`f64`, `f32` for embedded controllers, or [`F64x4`] for four states at once);
//!   `example_robot` (feature `example-robot`): those with parameters, specialised to
//!   the example robot's.
//! - Features: `std` (default); without it the crate is `no_std` (sin and cos through
//!   the `libm` crate). `example-robot` (off by default) adds the module `example_robot`.
//! - [`nalgebra`]: the version this crate is built against, re-exported.

mod drives;
mod dynamics;
/// The functions that take parameters (M, C, Ṁ, G, τ, the bias forces, M⁻¹, and those of
/// the physical parameters: τ, M, forward dynamics, ∂τ and ∂q̈), specialised to
/// the example robot's (`DynamicParams::example()`, from
/// `dynamics-spec/params/example_robot.json`): the parameters are constants folded into
/// the code. Same names and signatures as in [`raw`], without the parameter arguments.
/// `cargo xtask specialise` writes such a module for any parameter file. With the
/// feature `example-robot` only (about 40 % of the crate's code).
#[cfg(feature = "example-robot")]
#[cfg_attr(docsrs, doc(cfg(feature = "example-robot")))]
#[rustfmt::skip]
pub mod example_robot;
#[rustfmt::skip]
mod generated;
/// Least-squares estimates with a standard deviation per parameter (with the `std` feature:
/// it works on matrices of any size, which allocate).
#[cfg(feature = "std")]
pub mod estimate;
/// The minimal identifiable parameter set (33 parameters), its regressor and the conversions.
pub mod minimal;
/// The PUMA 560, generated from its model table alone (`dynamics-spec/robots/puma560.eqs`):
/// [`puma560::inverse_dynamics::inverse_dynamics`], [`puma560::mass_matrix::mass_matrix`]
/// and [`puma560::gravity::gravity_torques`], on its own [`puma560::Parameters`].
#[rustfmt::skip]
pub mod puma560;
mod real;
mod trig;
mod types;

pub use real::{F64x4, Real};
pub(crate) use trig::sin_cos6;

pub use drives::{
    DEFAULT_COULOMB_VELOCITY, DRIVE_LEN, DRIVE_PARAMS, DriveError, Drives, drive_regressor,
    forward_dynamics_with_drives, inverse_dynamics_with_drives, mass_matrix_with_drives,
};
pub use dynamics::derivatives::{
    ForwardDynamicsDerivatives, TorqueDerivatives, forward_dynamics_derivatives,
    forward_dynamics_derivatives_physical, inverse_dynamics_derivatives,
    inverse_dynamics_derivatives_physical,
};
pub use dynamics::prepared::{
    PreparedModel, forward_dynamics_physical_prepared, inverse_dynamics_physical_prepared,
    mass_matrix_physical_prepared,
};
pub use dynamics::{
    DynamicParams, DynamicsError, JointInput, bias_forces, forward_dynamics,
    forward_dynamics_physical, gravity_torques, inverse_dynamics, inverse_dynamics_physical,
    mass_matrix_inverse, regressor,
};
pub use generated::base_parameters::{BaseParams, base_parameters};
pub use generated::gravity_parameters::{GravityParams, gravity_parameters};
pub use generated::regressor::{REGRESSOR_LEN, REGRESSOR_PARAMS};
pub use minimal::{
    ArmLengths, MINIMAL_DRIVES_LEN, MINIMAL_DRIVES_PARAMS, MINIMAL_LEN, MINIMAL_PARAMS,
    MinimalParams, RegroupingError, minimal_drive_regressor, minimal_regressor,
};
pub use types::{Geometry, InertiaTensor, InertialParams};

/// The nalgebra this crate's types come from, so that a user needs no separate (and
/// possibly mismatched) dependency on it.
pub use nalgebra;

use nalgebra::{Matrix6, Vector3, Vector6};

/// `a·b + c` for the generated code: one fused multiply-add (one rounding, and faster) where
/// the target has FMA (`-C target-cpu=native` on any recent x86-64 or ARM), a multiplication
/// and an addition elsewhere. Never a call into a software `fma`.
#[inline(always)]
pub(crate) fn fma(a: f64, b: f64, c: f64) -> f64 {
    // `mul_add` is in std only; without it the multiply-adds are not fused.
    #[cfg(all(feature = "std", target_feature = "fma"))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(all(feature = "std", target_feature = "fma")))]
    {
        a * b + c
    }
}

/// The generated functions on plain arrays, as emitted by `cargo xtask regen`.
pub mod raw {
    pub use crate::generated::base_parameters::{BaseParams, base_parameters};
    pub use crate::generated::bias_forces::{BiasForces, bias_forces};
    pub use crate::generated::coriolis::{CoriolisMatrix, coriolis_matrix};
    pub use crate::generated::forward_dynamics::{ForwardDynamics, forward_dynamics};
    pub use crate::generated::forward_dynamics_derivatives_physical::{
        ForwardDynamicsDerivativesPhysical, forward_dynamics_derivatives_physical,
    };
    pub use crate::generated::forward_dynamics_derivatives_physical_vectorised::forward_dynamics_derivatives_physical_vectorised;
    pub use crate::generated::forward_dynamics_physical::forward_dynamics_physical;
    pub use crate::generated::forward_dynamics_physical_prepared::forward_dynamics_physical_prepared;
    pub use crate::generated::gravity::{GravityTorques, gravity_torques};
    pub use crate::generated::gravity_parameters::{GravityParams, gravity_parameters};
    pub use crate::generated::inverse_dynamics::{InverseDynamics, inverse_dynamics};
    pub use crate::generated::inverse_dynamics_derivatives::{
        InverseDynamicsDerivatives, inverse_dynamics_derivatives,
    };
    pub use crate::generated::inverse_dynamics_derivatives_physical::inverse_dynamics_derivatives_physical;
    pub use crate::generated::inverse_dynamics_derivatives_physical_vectorised::inverse_dynamics_derivatives_physical_vectorised;
    pub use crate::generated::inverse_dynamics_physical::inverse_dynamics_physical;
    pub use crate::generated::inverse_dynamics_physical_prepared::inverse_dynamics_physical_prepared;
    pub use crate::generated::kinematics::{KinematicsValues, link_kinematics};
    pub use crate::generated::mass_matrix::{MassMatrixUpper, mass_matrix_upper};
    pub use crate::generated::mass_matrix_dot::mass_matrix_dot;
    pub use crate::generated::mass_matrix_inverse::{MassMatrixInverse, mass_matrix_inverse};
    pub use crate::generated::mass_matrix_physical::mass_matrix_physical;
    pub use crate::generated::mass_matrix_physical_prepared::mass_matrix_physical_prepared;
    pub use crate::generated::prepared_physical::{PreparedPhysical, prepare_physical};
    pub use crate::generated::regressor::{REGRESSOR_LEN, REGRESSOR_PARAMS, Regressor, regressor};
}

/// The joint-space inertia matrix M(q), symmetric (appendix B.1–B.22).
///
/// `q` are the joint positions q1…q6 in radians; `params` the [`DynamicParams`] (or,
/// since M depends on the base parameters alone, a [`BaseParams`], e.g. from an
/// identification).
#[must_use]
pub fn mass_matrix(q: &Vector6<f64>, params: &impl AsRef<BaseParams>) -> Matrix6<f64> {
    symmetric(&raw::mass_matrix_upper(&(*q).into(), params.as_ref()))
}

/// The joint-space inertia matrix M(q) from the physical parameters: the composite-body
/// recursion of the model, unrolled (the same M as [`mass_matrix`] with
/// `base_parameters(g, ip)`, without computing the base parameters).
#[must_use]
pub fn mass_matrix_physical(q: &Vector6<f64>, g: &Geometry, ip: &InertialParams) -> Matrix6<f64> {
    symmetric(&raw::mass_matrix_physical(&(*q).into(), g, ip))
}

/// The Coriolis matrix C(q, q̇), with C q̇ the Coriolis and centrifugal forces.
///
/// Derived from the (corrected) M by Christoffel symbols, so Ṁ − 2C is skew-symmetric;
/// the printed B.74–B.109 are compared with it in ERRATA.md. `params` as for
/// [`mass_matrix`].
#[must_use]
pub fn coriolis_matrix(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    params: &impl AsRef<BaseParams>,
) -> Matrix6<f64> {
    let c = raw::coriolis_matrix(&(*q).into(), &(*qd).into(), params.as_ref());
    Matrix6::new(
        c.c11, c.c12, c.c13, c.c14, c.c15, c.c16, //
        c.c21, c.c22, c.c23, c.c24, c.c25, c.c26, //
        c.c31, c.c32, c.c33, c.c34, c.c35, c.c36, //
        c.c41, c.c42, c.c43, c.c44, c.c45, c.c46, //
        c.c51, c.c52, c.c53, c.c54, c.c55, c.c56, //
        c.c61, c.c62, c.c63, c.c64, c.c65, c.c66,
    )
}

/// The time derivative Ṁ(q, q̇) = Σ_i ∂M/∂q_i q̇_i of the mass matrix, symmetric.
/// `params` as for [`mass_matrix`].
#[must_use]
pub fn mass_matrix_dot(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    params: &impl AsRef<BaseParams>,
) -> Matrix6<f64> {
    symmetric(&raw::mass_matrix_dot(
        &(*q).into(),
        &(*qd).into(),
        params.as_ref(),
    ))
}

/// The symmetric M of a generated upper triangle.
pub(crate) fn symmetric(u: &raw::MassMatrixUpper) -> Matrix6<f64> {
    dynamics::symmetric_from_upper(&[
        u.m11, u.m12, u.m13, u.m14, u.m15, u.m16, u.m22, u.m23, u.m24, u.m25, u.m26, u.m33, u.m34,
        u.m35, u.m36, u.m44, u.m45, u.m46, u.m55, u.m56, u.m66,
    ])
}

/// Velocities and accelerations of the links (appendix Part A, A.1–A.26).
///
/// Each vector of link i is expressed in the frame of link i; the tool's in frame T.
/// The accelerations are those of the motion alone: gravity is not included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkKinematics {
    /// Angular velocity ω_i of links 1–6 (rad/s).
    pub omega: [Vector3<f64>; 6],
    /// Angular acceleration ε_i of links 1–6 (rad/s²).
    pub epsilon: [Vector3<f64>; 6],
    /// Linear acceleration a_Si of the centre of mass of links 1–6 (m/s²).
    pub a_com: [Vector3<f64>; 6],
    /// Linear acceleration a_ST of the tool's centre of mass (m/s²).
    pub a_tool: Vector3<f64>,
}

/// Body-frame kinematics of all links for joint positions, velocities and accelerations.
///
/// Kinematics depends on the [`Geometry`] alone (`params` are not needed).
#[must_use]
pub fn link_kinematics(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    g: &Geometry,
) -> LinkKinematics {
    let k = raw::link_kinematics(&(*q).into(), &(*qd).into(), &(*qdd).into(), g);
    let v = Vector3::from;
    LinkKinematics {
        omega: [
            v(k.omega1),
            v(k.omega2),
            v(k.omega3),
            v(k.omega4),
            v(k.omega5),
            v(k.omega6),
        ],
        epsilon: [
            v(k.eps1),
            v(k.eps2),
            v(k.eps3),
            v(k.eps4),
            v(k.eps5),
            v(k.eps6),
        ],
        a_com: [
            v(k.a_s1),
            v(k.a_s2),
            v(k.a_s3),
            v(k.a_s4),
            v(k.a_s5),
            v(k.a_s6),
        ],
        a_tool: v(k.a_st),
    }
}
