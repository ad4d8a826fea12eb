//! M, τ and forward dynamics from the physical parameters, the parameters prepared once:
//! for a controller that calls them at every tick with one robot.

use super::{DynamicsError, accelerations, all_finite, check_forward_state, check_gravity};
use crate::{Geometry, InertialParams, raw};
use nalgebra::{Matrix6, Vector6};

/// A robot's geometry and inertial parameters, prepared once for the `*_physical_prepared`
/// functions: the parameters those functions read, and the values of the parameters alone
/// that the `*_physical` functions compute on every call (a body's inertia about its joint,
/// m·c, …; `raw::prepare_physical`).
///
/// The prepared functions compute the expressions of their `*_physical` counterparts
/// (equal up to rounding) in fewer operations (`cargo xtask stats`: M 517 → 384, forward
/// dynamics 1350 → 1206, τ 751 → 738). Every parameter is checked once, here, instead of at
/// every call. The derivatives have no prepared form: hoisting saved them 2–3.5 % of their
/// operations and no time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedModel {
    prepared: raw::PreparedPhysical,
}

impl PreparedModel {
    /// Prepares the parameters.
    ///
    /// # Errors
    /// [`DynamicsError::NonFiniteParameter`] naming the first NaN or infinite field of `g`
    /// ([`Geometry::check_finite`]) or `ip` ([`InertialParams::check_finite`]);
    /// [`DynamicsError::Overflow`] when they are finite but a prepared value is not.
    pub fn new(g: &Geometry, ip: &InertialParams) -> Result<Self, DynamicsError> {
        g.check_finite()?;
        ip.check_finite()?;
        let prepared = raw::prepare_physical(g, ip);
        if all_finite(&prepared.to_array()) {
            Ok(Self { prepared })
        } else {
            Err(DynamicsError::Overflow)
        }
    }

    /// The prepared values, for the generated functions of [`raw`] (and several states at
    /// once through [`crate::F64x4`]).
    #[must_use]
    pub fn as_raw(&self) -> &raw::PreparedPhysical {
        &self.prepared
    }
}

/// [`crate::mass_matrix_physical`] with the parameters prepared.
#[must_use]
pub fn mass_matrix_physical_prepared(q: &Vector6<f64>, model: &PreparedModel) -> Matrix6<f64> {
    crate::symmetric(&raw::mass_matrix_physical_prepared(
        &(*q).into(),
        &model.prepared,
    ))
}

/// [`crate::inverse_dynamics_physical`] with the parameters prepared, for gravity `g0`
/// along base −z.
#[must_use]
pub fn inverse_dynamics_physical_prepared(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    model: &PreparedModel,
    g0: f64,
) -> Vector6<f64> {
    let t = raw::inverse_dynamics_physical_prepared(
        &(*q).into(),
        &(*qd).into(),
        &(*qdd).into(),
        &model.prepared,
        g0,
    );
    Vector6::from(t.tau)
}

/// [`crate::forward_dynamics_physical`] with the parameters prepared, for gravity `g0`
/// along base −z.
///
/// # Errors
/// As [`crate::forward_dynamics_physical`], with the parameters checked by
/// [`PreparedModel::new`] and only `g0` here: [`DynamicsError::NonFiniteInput`],
/// [`DynamicsError::NonFiniteParameter`] for `g0`,
/// [`DynamicsError::MassMatrixNotPositiveDefinite`], [`DynamicsError::Overflow`].
pub fn forward_dynamics_physical_prepared(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    model: &PreparedModel,
    g0: f64,
) -> Result<Vector6<f64>, DynamicsError> {
    check_forward_state(q, qd, tau)?;
    check_gravity(g0)?;
    accelerations(&raw::forward_dynamics_physical_prepared(
        &(*q).into(),
        &(*qd).into(),
        &(*tau).into(),
        &model.prepared,
        g0,
    ))
}
