//! Gravity, inverse and forward dynamics and the identification regressor, on nalgebra
//! types. Gravity (G = ∂V/∂q, base −z) is derived here, not in the paper.

use crate::generated::gravity_parameters::GravityParams;
use crate::generated::regressor::REGRESSOR_LEN;
use crate::{BaseParams, Geometry, InertialParams, raw};
use nalgebra::{Matrix6, SMatrix, SVector, Vector6};

/// The parameters of the dynamics: base parameters (B.23–B.72), gravity parameters and
/// the magnitude of gravity. Every dynamics function takes them as `&DynamicParams`.
///
/// There is no `Default` (a robot without mass has M = 0): build them with
/// [`DynamicParams::from_physical`], from an identified vector with
/// [`DynamicParams::from_vector`], or take [`DynamicParams::example`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicParams {
    /// Base parameters p1…p51 of M and C.
    pub base: BaseParams,
    /// Gravity parameters pg1, … of G.
    pub gravity: GravityParams,
    /// Magnitude of gravity along base −z, in m/s².
    pub g0: f64,
}

impl DynamicParams {
    /// Standard gravity, 9.80665 m/s².
    pub const STANDARD_GRAVITY: f64 = 9.80665;

    /// The parameters of a robot with the given geometry and inertial parameters, under
    /// standard gravity.
    #[must_use]
    pub fn from_physical(g: &Geometry, ip: &InertialParams) -> Self {
        DynamicParams {
            base: raw::base_parameters(g, ip),
            gravity: raw::gravity_parameters(g, ip),
            g0: Self::STANDARD_GRAVITY,
        }
    }

    /// The parameters of the illustrative example robot ([`Geometry::example`],
    /// [`InertialParams::example`]) under standard gravity; not any real robot's values.
    #[must_use]
    pub fn example() -> Self {
        Self::from_physical(&Geometry::example(), &InertialParams::example())
    }

    /// The same parameters under gravity `g0` (0 turns gravity off).
    #[must_use]
    pub fn with_gravity(mut self, g0: f64) -> Self {
        self.g0 = g0;
        self
    }

    /// π = (p1…p51, pg1, …), the parameter vector of [`regressor`]: τ = Y π.
    #[must_use]
    pub fn to_vector(&self) -> SVector<f64, REGRESSOR_LEN> {
        SVector::from_iterator(
            self.base
                .to_array()
                .into_iter()
                .chain(self.gravity.to_array()),
        )
    }

    /// The parameters from a vector π in the order of [`regressor`]'s columns.
    #[must_use]
    pub fn from_vector(pi: &SVector<f64, REGRESSOR_LEN>, g0: f64) -> Self {
        let base = BaseParams::from_array(core::array::from_fn(|i| pi[i]));
        let gravity = GravityParams::from_array(core::array::from_fn(|i| pi[BaseParams::LEN + i]));
        DynamicParams { base, gravity, g0 }
    }
}

/// A joint-space input of [`forward_dynamics`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointInput {
    /// The joint positions `q`.
    Q,
    /// The joint velocities `qd` (q̇).
    Qd,
    /// The joint torques `tau` (τ).
    Tau,
}

impl JointInput {
    /// The argument's name, as in the function signatures and the JSON interface.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            JointInput::Q => "q",
            JointInput::Qd => "qd",
            JointInput::Tau => "tau",
        }
    }
}

/// Why forward dynamics (or M⁻¹) has no answer.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DynamicsError {
    /// An input is NaN or infinite.
    NonFiniteInput {
        /// Which input.
        input: JointInput,
        /// The joint, 1…6 (as in q1…q6).
        joint: usize,
        /// The offending value.
        value: f64,
    },
    /// A parameter is NaN or infinite.
    NonFiniteParameter {
        /// Its name: `p1`…`p51` ([`BaseParams::NAMES`]), `pg1`…`pg7`
        /// ([`GravityParams::NAMES`]) or `g0`; for the functions of the physical
        /// parameters a field of [`Geometry`] (`a2`) or [`InertialParams`] (`m3`, `i5.xy`).
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// M(q) is not positive definite: the parameters are not physically valid (a
    /// negative mass, an inertia tensor violating the triangle inequality, …).
    MassMatrixNotPositiveDefinite,
    /// The inputs and parameters are finite, but M(q), the torques or the acceleration
    /// overflow `f64` (inputs or parameters of absurd magnitude).
    Overflow,
    /// A drive parameter (friction, offset, rotor inertia, gear ratio, v₀) of
    /// [`crate::forward_dynamics_with_drives`] is not finite, or v₀ is not positive.
    Drive(crate::DriveError),
}

impl core::fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DynamicsError::NonFiniteInput {
                input,
                joint,
                value,
            } => write!(
                f,
                "input `{}` of joint {joint} is {value}: forward dynamics and M⁻¹ need finite inputs",
                input.name()
            ),
            DynamicsError::NonFiniteParameter { name, value } => write!(
                f,
                "parameter `{name}` is {value}: forward dynamics and M⁻¹ need finite parameters"
            ),
            DynamicsError::MassMatrixNotPositiveDefinite => f.write_str(
                "the mass matrix is not positive definite: the dynamic parameters are not physically valid",
            ),
            DynamicsError::Overflow => f.write_str(
                "the mass matrix, the torques or the acceleration overflow f64 although inputs and parameters are finite",
            ),
            DynamicsError::Drive(e) => write!(f, "{e}: forward dynamics needs finite drives"),
        }
    }
}

impl core::error::Error for DynamicsError {}

impl DynamicParams {
    /// The first parameter that is NaN or infinite, as [`DynamicsError::NonFiniteParameter`].
    ///
    /// # Errors
    /// The first of p1…p51, pg1…pg7, g0 (in that order) that is not finite.
    pub fn check_finite(&self) -> Result<(), DynamicsError> {
        if all_finite(&self.base.to_array())
            && all_finite(&self.gravity.to_array())
            && self.g0.is_finite()
        {
            return Ok(());
        }
        self.base.check_finite()?;
        first_non_finite(
            GravityParams::NAMES
                .iter()
                .zip(self.gravity.to_array())
                .chain(core::iter::once((&"g0", self.g0))),
        )
    }
}

impl BaseParams {
    /// The first of p1…p51 that is NaN or infinite, as [`DynamicsError::NonFiniteParameter`].
    ///
    /// # Errors
    /// The first base parameter, in their order, that is not finite.
    pub fn check_finite(&self) -> Result<(), DynamicsError> {
        let values = self.to_array();
        if all_finite(&values) {
            return Ok(());
        }
        first_non_finite(BaseParams::NAMES.iter().zip(values))
    }
}

impl Geometry {
    /// The first field that is NaN or infinite, as [`DynamicsError::NonFiniteParameter`]
    /// with the field's name (`a1`, `x_s2`, …).
    ///
    /// # Errors
    /// The first of the fields, in their order, that is not finite.
    pub fn check_finite(&self) -> Result<(), DynamicsError> {
        let g = self;
        let values = [
            g.a1, g.a2, g.a3, g.d4, g.d7, g.x_s2, g.y_s2, g.x_s3, g.y_s3, g.z_s4, g.z_s6, g.x_ct,
            g.y_ct, g.z_ct,
        ];
        if all_finite(&values) {
            return Ok(());
        }
        let named = [
            ("a1", g.a1),
            ("a2", g.a2),
            ("a3", g.a3),
            ("d4", g.d4),
            ("d7", g.d7),
            ("x_s2", g.x_s2),
            ("y_s2", g.y_s2),
            ("x_s3", g.x_s3),
            ("y_s3", g.y_s3),
            ("z_s4", g.z_s4),
            ("z_s6", g.z_s6),
            ("x_ct", g.x_ct),
            ("y_ct", g.y_ct),
            ("z_ct", g.z_ct),
        ];
        first_non_finite(named.iter().map(|(n, v)| (n, *v)))
    }
}

impl InertialParams {
    /// The first mass or tensor entry that is NaN or infinite, as
    /// [`DynamicsError::NonFiniteParameter`] named like the field (`m3`, `i5.xy`, `i_t.zz`).
    ///
    /// # Errors
    /// The first of the masses (m1…m6, m_t), then the tensors' entries (i1…i6, i_t, each
    /// xx, yy, zz, xy, xz, yz), that is not finite.
    pub fn check_finite(&self) -> Result<(), DynamicsError> {
        let ip = self;
        let tensor = |t: &crate::InertiaTensor| [t.xx, t.yy, t.zz, t.xy, t.xz, t.yz];
        let masses = [ip.m1, ip.m2, ip.m3, ip.m4, ip.m5, ip.m6, ip.m_t];
        let tensors = [ip.i1, ip.i2, ip.i3, ip.i4, ip.i5, ip.i6, ip.i_t];
        if all_finite(&masses) && tensors.iter().all(|t| all_finite(&tensor(t))) {
            return Ok(());
        }
        let masses = [
            ("m1", ip.m1),
            ("m2", ip.m2),
            ("m3", ip.m3),
            ("m4", ip.m4),
            ("m5", ip.m5),
            ("m6", ip.m6),
            ("m_t", ip.m_t),
        ];
        first_non_finite(masses.iter().map(|(n, v)| (n, *v)))?;
        macro_rules! entries {
            ($($t:ident),*) => {
                [$(
                    (concat!(stringify!($t), ".xx"), ip.$t.xx),
                    (concat!(stringify!($t), ".yy"), ip.$t.yy),
                    (concat!(stringify!($t), ".zz"), ip.$t.zz),
                    (concat!(stringify!($t), ".xy"), ip.$t.xy),
                    (concat!(stringify!($t), ".xz"), ip.$t.xz),
                    (concat!(stringify!($t), ".yz"), ip.$t.yz),
                )*]
            };
        }
        let tensors = entries!(i1, i2, i3, i4, i5, i6, i_t);
        first_non_finite(tensors.iter().map(|(n, v)| (n, *v)))
    }
}

/// Whether every value is finite, without a branch per value: a value is NaN or infinite
/// exactly when its exponent bits are all ones, and an integer or-reduction of that test
/// vectorises. The checks of the parameters take this first and look for the first bad
/// one's name only when it fails (the 63 physical parameters: about 100 ns named one by
/// one, far less so).
pub(crate) fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    !values
        .iter()
        .fold(false, |bad, v| bad | (v.to_bits() & EXPONENT == EXPONENT))
}

/// The first named value that is NaN or infinite, as [`DynamicsError::NonFiniteParameter`].
pub(crate) fn first_non_finite<'a>(
    named: impl Iterator<Item = (&'a &'static str, f64)>,
) -> Result<(), DynamicsError> {
    for (name, value) in named {
        if !value.is_finite() {
            return Err(DynamicsError::NonFiniteParameter { name, value });
        }
    }
    Ok(())
}

/// Whether M is positive definite, from the pivots D_1…D_6 of its LDLᵀ factorisation (the
/// generated code is branch-free and returns them; the decision is made here). The first
/// pivot that is not a positive finite number decides: one ≤ 0 means M is not positive
/// definite; a NaN or infinite one, with finite inputs and parameters and every earlier
/// pivot positive, means that M or its factorisation overflowed.
pub(crate) fn check_pivots(d: &[f64; 6]) -> Result<(), DynamicsError> {
    for &p in d {
        if p <= 0.0 {
            return Err(DynamicsError::MassMatrixNotPositiveDefinite);
        }
        if !p.is_finite() {
            return Err(DynamicsError::Overflow);
        }
    }
    Ok(())
}

/// The first non-finite entry of q, then q̇, then τ, as [`DynamicsError::NonFiniteInput`]:
/// the state of forward dynamics.
pub(crate) fn check_forward_state(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
) -> Result<(), DynamicsError> {
    if all_finite(q.as_slice()) && all_finite(qd.as_slice()) && all_finite(tau.as_slice()) {
        return Ok(());
    }
    check_input(JointInput::Q, q)?;
    check_input(JointInput::Qd, qd)?;
    check_input(JointInput::Tau, tau)
}

/// The first non-finite entry of `v`, as [`DynamicsError::NonFiniteInput`].
pub(crate) fn check_input(input: JointInput, v: &Vector6<f64>) -> Result<(), DynamicsError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(DynamicsError::NonFiniteInput {
            input,
            joint: i + 1,
            value: v[i],
        }),
        None => Ok(()),
    }
}

/// Gravity torques G(q) = ∂V/∂q for gravity `params.g0` along base −z.
#[must_use]
pub fn gravity_torques(q: &Vector6<f64>, params: &DynamicParams) -> Vector6<f64> {
    let g = raw::gravity_torques(&(*q).into(), &params.gravity, params.g0);
    Vector6::new(g.g1, g.g2, g.g3, g.g4, g.g5, g.g6)
}

/// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q).
#[must_use]
pub fn inverse_dynamics(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    params: &DynamicParams,
) -> Vector6<f64> {
    let t = raw::inverse_dynamics(
        &(*q).into(),
        &(*qd).into(),
        &(*qdd).into(),
        &params.base,
        &params.gravity,
        params.g0,
    );
    Vector6::from(t.tau)
}

/// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) from the physical parameters, for
/// gravity `g0` along base −z: the Newton–Euler recursion of the model, unrolled (about
/// a third of the operations of [`inverse_dynamics`], which takes base parameters).
///
/// The same τ as [`inverse_dynamics`] with `DynamicParams::from_physical(g, ip)` (and
/// `g0`); identified parameters (`DynamicParams::from_vector`) have no physical
/// counterpart to give here and use [`inverse_dynamics`].
#[must_use]
pub fn inverse_dynamics_physical(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
) -> Vector6<f64> {
    let t = raw::inverse_dynamics_physical(&(*q).into(), &(*qd).into(), &(*qdd).into(), g, ip, g0);
    Vector6::from(t.tau)
}

/// The bias forces C(q, q̇) q̇ + G(q): the torques that hold the arm at zero acceleration.
#[must_use]
pub fn bias_forces(q: &Vector6<f64>, qd: &Vector6<f64>, params: &DynamicParams) -> Vector6<f64> {
    let b = raw::bias_forces(
        &(*q).into(),
        &(*qd).into(),
        &params.base,
        &params.gravity,
        params.g0,
    );
    Vector6::from(b.bias)
}

/// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − G), in one generated function: the bias forces,
/// an unrolled LDLᵀ factorisation of M (no pivoting) and its two triangular solves.
///
/// # Errors
/// In this order: [`DynamicsError::NonFiniteInput`] naming the first NaN or infinite
/// entry of `q`, `qd`, `tau`; [`DynamicsError::NonFiniteParameter`] naming the first
/// non-finite parameter; [`DynamicsError::MassMatrixNotPositiveDefinite`] when M(q) is
/// not positive definite (a pivot of its factorisation is ≤ 0: physically invalid
/// parameters); [`DynamicsError::Overflow`] when everything is finite but a pivot or the
/// result is not. A non-finite acceleration is never returned.
pub fn forward_dynamics(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    params: &DynamicParams,
) -> Result<Vector6<f64>, DynamicsError> {
    check_forward_state(q, qd, tau)?;
    params.check_finite()?;
    let f = raw::forward_dynamics(
        &(*q).into(),
        &(*qd).into(),
        &(*tau).into(),
        &params.base,
        &params.gravity,
        params.g0,
    );
    accelerations(&f)
}

/// q̈ of a generated forward dynamics, or the error its pivots or an overflow give (see
/// [`check_pivots`]); the inputs and parameters were checked before.
pub(crate) fn accelerations(f: &raw::ForwardDynamics) -> Result<Vector6<f64>, DynamicsError> {
    check_pivots(&f.d)?;
    let qdd = Vector6::from(f.qdd);
    if qdd.iter().all(|x| x.is_finite()) {
        Ok(qdd)
    } else {
        Err(DynamicsError::Overflow)
    }
}

/// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − G) from the physical parameters, for gravity
/// `g0` along base −z, in one generated function: M by the composite-body recursion and
/// the bias by the Newton–Euler recursion of the model (one DAG, shared
/// subexpressions), then an unrolled LDLᵀ factorisation of M and its two triangular
/// solves. The same q̈ as [`forward_dynamics`] with `DynamicParams::from_physical(g, ip)`
/// (and `g0`), in fewer operations.
///
/// # Errors
/// In this order: [`DynamicsError::NonFiniteInput`] naming the first NaN or infinite
/// entry of `q`, `qd`, `tau`; [`DynamicsError::NonFiniteParameter`] naming the first
/// non-finite field of `g` ([`Geometry::check_finite`]), of `ip`
/// ([`InertialParams::check_finite`]) or `g0`;
/// [`DynamicsError::MassMatrixNotPositiveDefinite`] when M(q) is not positive definite
/// (a pivot ≤ 0: physically invalid parameters, such as a negative mass);
/// [`DynamicsError::Overflow`] when everything is finite but a pivot or the result is
/// not. A non-finite acceleration is never returned.
pub fn forward_dynamics_physical(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
) -> Result<Vector6<f64>, DynamicsError> {
    check_forward_state(q, qd, tau)?;
    check_physical_finite(g, ip, g0)?;
    let f = raw::forward_dynamics_physical(&(*q).into(), &(*qd).into(), &(*tau).into(), g, ip, g0);
    accelerations(&f)
}

/// The inverse M(q)⁻¹ of the mass matrix, symmetric, from one generated function (an
/// unrolled LDLᵀ factorisation of M, inverted as L⁻ᵀ D⁻¹ L⁻¹). `params` as for
/// [`mass_matrix`](crate::mass_matrix).
///
/// # Errors
/// As [`forward_dynamics`], for `q` and the base parameters p1…p51:
/// [`DynamicsError::NonFiniteInput`], [`DynamicsError::NonFiniteParameter`],
/// [`DynamicsError::MassMatrixNotPositiveDefinite`], [`DynamicsError::Overflow`].
pub fn mass_matrix_inverse(
    q: &Vector6<f64>,
    params: &impl AsRef<BaseParams>,
) -> Result<Matrix6<f64>, DynamicsError> {
    check_input(JointInput::Q, q)?;
    let p = params.as_ref();
    p.check_finite()?;
    let n = raw::mass_matrix_inverse(&(*q).into(), p);
    check_pivots(&n.d)?;
    let m = upper_inverse(&n);
    if m.iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(DynamicsError::Overflow)
    }
}

/// The symmetric M⁻¹ of the generated upper triangle.
pub(crate) fn upper_inverse(n: &raw::MassMatrixInverse) -> Matrix6<f64> {
    symmetric_from_upper(&[
        n.minv11, n.minv12, n.minv13, n.minv14, n.minv15, n.minv16, n.minv22, n.minv23, n.minv24,
        n.minv25, n.minv26, n.minv33, n.minv34, n.minv35, n.minv36, n.minv44, n.minv45, n.minv46,
        n.minv55, n.minv56, n.minv66,
    ])
}

/// The symmetric matrix of an upper triangle stored row by row (11, 12, …, 16, 22, …, 66).
pub(crate) fn symmetric_from_upper(upper: &[f64; 21]) -> Matrix6<f64> {
    // Row a of the upper triangle starts after the 6 + 5 + … entries of the rows above it;
    // written out, so that every index is a constant (no bounds check, no loop).
    let u = upper;
    #[rustfmt::skip]
    let m = Matrix6::new(
        u[0], u[1],  u[2],  u[3],  u[4],  u[5],
        u[1], u[6],  u[7],  u[8],  u[9],  u[10],
        u[2], u[7],  u[11], u[12], u[13], u[14],
        u[3], u[8],  u[12], u[15], u[16], u[17],
        u[4], u[9],  u[13], u[16], u[18], u[19],
        u[5], u[10], u[14], u[17], u[19], u[20],
    );
    m
}

/// The first non-finite physical parameter by name (the geometry's fields, the masses and
/// tensor entries, then `g0`), as [`DynamicsError::NonFiniteParameter`].
pub(crate) fn check_physical_finite(
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
) -> Result<(), DynamicsError> {
    g.check_finite()?;
    ip.check_finite()?;
    check_gravity(g0)
}

/// `g0` as [`DynamicsError::NonFiniteParameter`] if it is NaN or infinite.
pub(crate) fn check_gravity(g0: f64) -> Result<(), DynamicsError> {
    first_non_finite(core::iter::once((&"g0", g0)))
}

/// The identification regressor: τ = Y(q, q̇, q̈) π with π = [`DynamicParams::to_vector`].
#[must_use]
pub fn regressor(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    g0: f64,
) -> SMatrix<f64, 6, REGRESSOR_LEN> {
    let y = raw::regressor(&(*q).into(), &(*qd).into(), &(*qdd).into(), g0);
    let rows = [y.y1, y.y2, y.y3, y.y4, y.y5, y.y6];
    SMatrix::from_fn(|r, c| rows[r][c])
}

/// M, C and Ṁ depend on the base parameters alone: they take a [`DynamicParams`] or, for
/// base parameters without gravity parameters (an identification of M alone), a
/// [`BaseParams`].
pub(crate) mod derivatives;
pub(crate) mod prepared;

impl AsRef<BaseParams> for DynamicParams {
    fn as_ref(&self) -> &BaseParams {
        &self.base
    }
}

impl AsRef<BaseParams> for BaseParams {
    fn as_ref(&self) -> &BaseParams {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::{all_finite, symmetric_from_upper};

    #[test]
    fn the_upper_triangle_fills_both_triangles_row_by_row() {
        let upper: [f64; 21] = core::array::from_fn(|k| k as f64);
        let m = symmetric_from_upper(&upper);
        let mut k = 0;
        for a in 0..6 {
            for b in a..6 {
                assert_eq!((m[(a, b)], m[(b, a)]), (k as f64, k as f64), "({a}, {b})");
                k += 1;
            }
        }
    }

    #[test]
    fn all_finite_is_false_exactly_for_nan_and_infinities() {
        let finite = [1.0, -0.0, f64::MAX, f64::MIN_POSITIVE / 4.0, -3.5e-300];
        assert!(all_finite(&finite));
        assert!(all_finite(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            for at in 0..finite.len() {
                let mut v = finite;
                v[at] = bad;
                assert!(!all_finite(&v), "{bad} at {at}");
            }
        }
    }
}
