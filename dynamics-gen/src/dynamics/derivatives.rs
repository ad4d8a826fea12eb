//! Derivatives of inverse and forward dynamics for model-predictive control and trajectory
//! optimisation, on nalgebra types: ∂τ/∂q and ∂τ/∂q̇ from one generated function, and the
//! derivatives of forward dynamics from them and M⁻¹.

use super::{DynamicParams, DynamicsError, all_finite, check_pivots, forward_dynamics};
use crate::{Geometry, InertialParams, raw};
use nalgebra::{Matrix6, Vector6};

/// ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) at one state.
///
/// Entry (k, i) of each matrix is the derivative of τ_(k+1) by q_(i+1) (or q̇_(i+1)), so
/// `dtau_dq * dq` is the first-order change of τ for a change `dq` of the joint positions.
/// The third derivative, ∂τ/∂q̈, is M(q) ([`crate::mass_matrix`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueDerivatives {
    /// ∂τ/∂q, N·m/rad.
    pub dtau_dq: Matrix6<f64>,
    /// ∂τ/∂q̇, N·m·s/rad; equal to 2 C(q, q̇) for the Christoffel C of
    /// [`crate::coriolis_matrix`].
    pub dtau_dqd: Matrix6<f64>,
}

/// The derivatives of forward dynamics q̈ = M⁻¹ (τ − C q̇ − G) at one state, with the q̈
/// they are taken at.
///
/// Entry (k, i) of each matrix is the derivative of q̈_(k+1) by the i+1-th entry of q, q̇
/// or τ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardDynamicsDerivatives {
    /// The joint accelerations q̈ of [`forward_dynamics`], rad/s².
    pub qdd: Vector6<f64>,
    /// ∂q̈/∂q = −M⁻¹ ∂τ/∂q at that q̈.
    pub dqdd_dq: Matrix6<f64>,
    /// ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇ at that q̈.
    pub dqdd_dqd: Matrix6<f64>,
    /// ∂q̈/∂τ = M⁻¹, symmetric positive definite.
    pub dqdd_dtau: Matrix6<f64>,
}

/// ∂τ/∂q and ∂τ/∂q̇ of [`crate::inverse_dynamics`], in one generated function (symbolic
/// derivatives of the derived τ, optimised together; `cargo xtask stats` lists the forms
/// it was chosen from).
///
/// Like the other dynamics functions it never panics: a NaN or infinite input gives NaN in
/// the entries that depend on it.
#[must_use]
pub fn inverse_dynamics_derivatives(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    params: &DynamicParams,
) -> TorqueDerivatives {
    let d = raw::inverse_dynamics_derivatives(
        &(*q).into(),
        &(*qd).into(),
        &(*qdd).into(),
        &params.base,
        &params.gravity,
        params.g0,
    );
    torque_derivatives(&d)
}

/// q̈ of [`forward_dynamics`] and its derivatives ∂q̈/∂q = −M⁻¹ ∂τ/∂q, ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇
/// (∂τ of [`inverse_dynamics_derivatives`] at that q̈) and ∂q̈/∂τ = M⁻¹.
///
/// # Errors
/// Those of [`forward_dynamics`], in its order (the first non-finite input or parameter by
/// name, M not positive definite, overflow); [`DynamicsError::Overflow`] also when a
/// derivative overflows. A non-finite entry is never returned.
pub fn forward_dynamics_derivatives(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    params: &DynamicParams,
) -> Result<ForwardDynamicsDerivatives, DynamicsError> {
    let qdd = forward_dynamics(q, qd, tau, params)?;
    // The inputs, the parameters and M's pivots were checked by forward dynamics, and the
    // result is checked below.
    let m_inv = super::upper_inverse(&raw::mass_matrix_inverse(&(*q).into(), &params.base));
    let d = inverse_dynamics_derivatives(q, qd, &qdd, params);
    let out = ForwardDynamicsDerivatives {
        qdd,
        dqdd_dq: -(m_inv * d.dtau_dq),
        dqdd_dqd: -(m_inv * d.dtau_dqd),
        dqdd_dtau: m_inv,
    };
    let finite = [out.dqdd_dq, out.dqdd_dqd, out.dqdd_dtau]
        .iter()
        .all(|m| all_finite(m.as_slice()));
    if finite {
        Ok(out)
    } else {
        Err(DynamicsError::Overflow)
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ of [`crate::inverse_dynamics_physical`] (τ from the geometry, the
/// masses and the inertia tensors, for gravity `g0` along base −z), in one generated
/// function: the model's Newton–Euler recursion differentiated symbolically, in reverse
/// mode (one sweep gives a whole row of both matrices).
///
/// The same derivatives as [`inverse_dynamics_derivatives`] with
/// `DynamicParams::from_physical(g, ip)` (and `g0`), in fewer operations. Where the target
/// has AVX, it is the vectorised function (four joint forces' rows per register,
/// [`raw::inverse_dynamics_derivatives_physical_vectorised`]); elsewhere the one that
/// takes one joint force at a time, which is then the faster. The two agree to rounding.
/// Like the other dynamics functions it never panics: a NaN or infinite input gives NaN in
/// the entries that depend on it.
#[must_use]
pub fn inverse_dynamics_derivatives_physical(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
) -> TorqueDerivatives {
    let (q, qd, qdd) = (&(*q).into(), &(*qd).into(), &(*qdd).into());
    #[cfg(target_feature = "avx")]
    let d = raw::inverse_dynamics_derivatives_physical_vectorised(q, qd, qdd, g, ip, g0);
    #[cfg(not(target_feature = "avx"))]
    let d = raw::inverse_dynamics_derivatives_physical(q, qd, qdd, g, ip, g0);
    torque_derivatives(&d)
}

/// The generated ∂τ/∂q and ∂τ/∂q̇ (row-major arrays) as matrices.
pub(crate) fn torque_derivatives(d: &raw::InverseDynamicsDerivatives) -> TorqueDerivatives {
    TorqueDerivatives {
        dtau_dq: Matrix6::from_row_slice(&d.dtau_dq),
        dtau_dqd: Matrix6::from_row_slice(&d.dtau_dqd),
    }
}

/// q̈ of forward dynamics from the physical parameters and its derivatives ∂q̈/∂q =
/// −M⁻¹ ∂τ/∂q, ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇ (at that q̈) and ∂q̈/∂τ = M⁻¹, all from one generated
/// function (the Newton–Euler bias, the composite-body M and one unrolled LDLᵀ of it).
///
/// The same values as [`forward_dynamics_derivatives`] with
/// `DynamicParams::from_physical(g, ip)` (and `g0`). Where the target has AVX, the
/// vectorised function computes them (four joint forces' rows of ∂τ per register, then
/// −M⁻¹ ∂τ in the same lanes, [`raw::forward_dynamics_derivatives_physical_vectorised`]),
/// elsewhere the one that takes one joint force at a time (each column of ∂τ then solved
/// with M); both are reverse mode, and agree to rounding.
///
/// # Errors
/// In this order: [`DynamicsError::NonFiniteInput`] naming the first NaN or infinite
/// entry of `q`, `qd`, `tau`; [`DynamicsError::NonFiniteParameter`] naming the first
/// non-finite geometry field (`a1`…`z_ct`), mass (`m1`…`m_t`), tensor entry (`i3.xy`, …)
/// or `g0`; [`DynamicsError::MassMatrixNotPositiveDefinite`] when a pivot of M is ≤ 0;
/// [`DynamicsError::Overflow`] when everything is finite but a pivot or a result is not.
/// A non-finite entry is never returned.
pub fn forward_dynamics_derivatives_physical(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
) -> Result<ForwardDynamicsDerivatives, DynamicsError> {
    super::check_forward_state(q, qd, tau)?;
    super::check_physical_finite(g, ip, g0)?;
    let (q, qd, tau) = (&(*q).into(), &(*qd).into(), &(*tau).into());
    #[cfg(target_feature = "avx")]
    let f = raw::forward_dynamics_derivatives_physical_vectorised(q, qd, tau, g, ip, g0);
    #[cfg(not(target_feature = "avx"))]
    let f = raw::forward_dynamics_derivatives_physical(q, qd, tau, g, ip, g0);
    physical_derivatives(&f)
}

/// The derivatives of a generated forward dynamics with physical parameters, or the error
/// its pivots or an overflow give; the inputs and parameters were checked before.
fn physical_derivatives(
    f: &raw::ForwardDynamicsDerivativesPhysical,
) -> Result<ForwardDynamicsDerivatives, DynamicsError> {
    check_pivots(&f.d)?;
    // Every result finite, checked on the generated arrays before they become matrices.
    let finite =
        all_finite(&f.qdd) & all_finite(&f.dqdd_dq) & all_finite(&f.dqdd_dqd) & all_finite(&f.minv);
    if !finite {
        return Err(DynamicsError::Overflow);
    }
    Ok(ForwardDynamicsDerivatives {
        qdd: Vector6::from(f.qdd),
        dqdd_dq: Matrix6::from_row_slice(&f.dqdd_dq),
        dqdd_dqd: Matrix6::from_row_slice(&f.dqdd_dqd),
        dqdd_dtau: super::symmetric_from_upper(&f.minv),
    })
}
