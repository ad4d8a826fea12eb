//! Joint friction, torque offsets and motor rotor inertia (armature): model options on top
//! of the rigid-body dynamics, off unless asked for (MODEL.md, "Drives: friction and rotor
//! inertia").
//!
//! With drives, the joint torques are
//!
//! τ = M(q) q̈ + C(q, q̇) q̇ + G(q) + A q̈ + F_v q̇ + F_c σ(q̇) + τ_off,
//!
//! per joint j: A = diag(I_a,j r_j²) the rotor inertia reflected through the gear ratio (in
//! the motor's coordinate q_j; motor 3 turns with the paper's q3, the absolute forearm angle
//! the parallelogram drive sets), F_v,j viscous and F_c,j Coulomb friction, τ_off,j a
//! constant torque offset, and σ(x) = x / √(x² + v₀²) a smooth, branch-free sign (v₀ the
//! Coulomb smoothing velocity). The plain functions of the crate ([`crate::inverse_dynamics`],
//! [`crate::mass_matrix`], [`crate::forward_dynamics`]) are unchanged; the `_with_drives`
//! functions here add the terms.

use crate::dynamics::check_forward_state;
use crate::{DynamicParams, DynamicsError};
use nalgebra::{Cholesky, Matrix6, SMatrix, SVector, Vector6};

/// The number of drive parameters: viscous, Coulomb, offset and armature of six joints.
pub const DRIVE_LEN: usize = 24;

/// The names of the drive parameters, in the order of [`drive_regressor`]'s columns and
/// [`Drives::to_vector`]: viscous `fv1`…`fv6`, Coulomb `fc1`…`fc6`, offsets
/// `off1`…`off6`, armatures `ia1`…`ia6` (I_a r²).
pub const DRIVE_PARAMS: [&str; DRIVE_LEN] = [
    "fv1", "fv2", "fv3", "fv4", "fv5", "fv6", "fc1", "fc2", "fc3", "fc4", "fc5", "fc6", "off1",
    "off2", "off3", "off4", "off5", "off6", "ia1", "ia2", "ia3", "ia4", "ia5", "ia6",
];

/// The default Coulomb smoothing velocity v₀, 0.01 rad/s: at 0.1 rad/s σ is 0.995, at
/// 1 rad/s 0.99995.
pub const DEFAULT_COULOMB_VELOCITY: f64 = 0.01;

/// Friction, offsets and motor rotor inertia of the six joints.
///
/// [`Drives::none`] is the rigid-body model (every term zero). Units: N·m·s/rad, N·m, N·m,
/// kg·m², motor turns per joint turn, rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drives {
    /// Viscous friction coefficients F_v,j ≥ 0: τ_j += F_v,j q̇_j.
    pub viscous: [f64; 6],
    /// Coulomb friction F_c,j ≥ 0: τ_j += F_c,j σ(q̇_j).
    pub coulomb: [f64; 6],
    /// Constant torque offsets τ_off,j (any sign): a sensor or current offset.
    pub offset: [f64; 6],
    /// Rotor inertia I_a,j ≥ 0 of motor j about its axis (kg·m²), with gear and coupling.
    pub rotor_inertia: [f64; 6],
    /// Gear ratio r_j: motor j turns r_j·q_j (its sign does not matter).
    pub gear_ratio: [f64; 6],
    /// Smoothing velocity v₀ > 0 of the Coulomb term (rad/s).
    pub coulomb_velocity: f64,
}

/// A drive parameter that is not finite, or that no physical drive has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveError {
    /// The field: `viscous`, `coulomb`, `offset`, `rotor_inertia`, `gear_ratio` or
    /// `coulomb_velocity`.
    pub field: &'static str,
    /// The joint, 1…6 (0 for `coulomb_velocity`, which is one number).
    pub joint: usize,
    /// The offending value.
    pub value: f64,
    /// Why it is refused.
    pub reason: &'static str,
}

impl core::fmt::Display for DriveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        // Written piecewise, without `format!`, so that it needs no allocator (no_std).
        write!(f, "`drives.{}`", self.field)?;
        if self.joint != 0 {
            write!(f, " of joint {}", self.joint)?;
        }
        write!(f, " = {}: {}", self.value, self.reason)
    }
}

impl core::error::Error for DriveError {}

impl Drives {
    /// No friction, no offset, no rotor inertia (gear ratios 1, v₀ the default): the
    /// rigid-body model.
    #[must_use]
    pub const fn none() -> Self {
        Drives {
            viscous: [0.0; 6],
            coulomb: [0.0; 6],
            offset: [0.0; 6],
            rotor_inertia: [0.0; 6],
            gear_ratio: [1.0; 6],
            coulomb_velocity: DEFAULT_COULOMB_VELOCITY,
        }
    }

    /// Illustrative drives for the example robot (not any real robot's values): geared
    /// motors with rotor inertias of 1–10 kg·cm² and ratios of 50–120, viscous friction
    /// of 1–8 N·m·s/rad and Coulomb friction of 1–10 N·m.
    #[must_use]
    pub const fn example() -> Self {
        Drives {
            viscous: [8.0, 7.5, 5.0, 1.5, 1.2, 1.0],
            coulomb: [10.0, 9.0, 7.0, 2.0, 1.5, 1.0],
            offset: [0.3, -0.5, 0.2, 0.05, -0.04, 0.02],
            rotor_inertia: [1.0e-3, 1.0e-3, 6.0e-4, 2.0e-4, 1.5e-4, 1.0e-4],
            gear_ratio: [120.0, 120.0, 100.0, 80.0, 70.0, 50.0],
            coulomb_velocity: DEFAULT_COULOMB_VELOCITY,
        }
    }

    /// The armatures I_a,j r_j² (kg·m²), added to the diagonal of M.
    #[must_use]
    pub fn armature(&self) -> Vector6<f64> {
        Vector6::from_fn(|j, _| self.rotor_inertia[j] * self.gear_ratio[j] * self.gear_ratio[j])
    }

    /// The smooth sign σ(x) = x / √(x² + v₀²) of the Coulomb term: odd, |σ| < 1, σ′(0) =
    /// 1/v₀, branch-free, and correctly rounded on every machine (IEEE square root, no libm).
    #[must_use]
    pub fn coulomb_sign(&self, qd: f64) -> f64 {
        let v0 = self.coulomb_velocity;
        // Without std, libm's fma and sqrt: both correctly rounded, so the same bits.
        #[cfg(feature = "std")]
        let r = qd.mul_add(qd, v0 * v0).sqrt();
        #[cfg(not(feature = "std"))]
        let r = libm::sqrt(libm::fma(qd, qd, v0 * v0));
        qd / r
    }

    /// The friction and offset torques F_v q̇ + F_c σ(q̇) + τ_off.
    #[must_use]
    pub fn friction_torques(&self, qd: &Vector6<f64>) -> Vector6<f64> {
        Vector6::from_fn(|j, _| {
            self.viscous[j] * qd[j] + self.coulomb[j] * self.coulomb_sign(qd[j]) + self.offset[j]
        })
    }

    /// The drive torques A q̈ + F_v q̇ + F_c σ(q̇) + τ_off, = [`drive_regressor`] ×
    /// [`Drives::to_vector`].
    #[must_use]
    pub fn torques(&self, qd: &Vector6<f64>, qdd: &Vector6<f64>) -> Vector6<f64> {
        self.armature().component_mul(qdd) + self.friction_torques(qd)
    }

    /// (F_v, F_c, τ_off, I_a r²), the parameters of [`drive_regressor`].
    #[must_use]
    pub fn to_vector(&self) -> SVector<f64, DRIVE_LEN> {
        let a = self.armature();
        SVector::from_fn(|i, _| match i / 6 {
            0 => self.viscous[i % 6],
            1 => self.coulomb[i % 6],
            2 => self.offset[i % 6],
            _ => a[i % 6],
        })
    }

    /// Drives from the parameters of [`drive_regressor`] and v₀: the armatures become rotor
    /// inertias with gear ratio 1 (only I_a r² acts, so the split is a choice).
    #[must_use]
    pub fn from_vector(v: &SVector<f64, DRIVE_LEN>, coulomb_velocity: f64) -> Self {
        Drives {
            viscous: core::array::from_fn(|j| v[j]),
            coulomb: core::array::from_fn(|j| v[6 + j]),
            offset: core::array::from_fn(|j| v[12 + j]),
            rotor_inertia: core::array::from_fn(|j| v[18 + j]),
            gear_ratio: [1.0; 6],
            coulomb_velocity,
        }
    }

    /// The first parameter that is not finite, or a v₀ that is not positive (σ needs one).
    ///
    /// # Errors
    /// [`DriveError`] naming the field and joint.
    pub fn check_finite(&self) -> Result<(), DriveError> {
        for (field, values) in self.fields() {
            if let Some(j) = values.iter().position(|x| !x.is_finite()) {
                return Err(DriveError {
                    field,
                    joint: j + 1,
                    value: values[j],
                    reason: "drive parameters must be finite",
                });
            }
        }
        let v0 = self.coulomb_velocity;
        if !(v0.is_finite() && v0 > 0.0) {
            return Err(DriveError {
                field: "coulomb_velocity",
                joint: 0,
                value: v0,
                reason: "the Coulomb smoothing velocity must be a positive finite number",
            });
        }
        Ok(())
    }

    /// [`Drives::check_finite`], and friction coefficients and rotor inertias that a drive
    /// can have: viscous and Coulomb friction dissipate energy (≥ 0), an inertia is ≥ 0.
    /// Offsets and gear ratios may have either sign.
    ///
    /// # Errors
    /// [`DriveError`] naming the field, the joint and the value.
    pub fn check_physical(&self) -> Result<(), DriveError> {
        self.check_finite()?;
        let signed = [
            (
                "viscous",
                &self.viscous,
                "viscous friction dissipates energy: its coefficient must be ≥ 0",
            ),
            (
                "coulomb",
                &self.coulomb,
                "Coulomb friction dissipates energy: its coefficient must be ≥ 0",
            ),
            (
                "rotor_inertia",
                &self.rotor_inertia,
                "a rotor inertia must be ≥ 0",
            ),
        ];
        for (field, values, reason) in signed {
            if let Some(j) = values.iter().position(|&x| x < 0.0) {
                return Err(DriveError {
                    field,
                    joint: j + 1,
                    value: values[j],
                    reason,
                });
            }
        }
        Ok(())
    }

    fn fields(&self) -> [(&'static str, &[f64; 6]); 5] {
        [
            ("viscous", &self.viscous),
            ("coulomb", &self.coulomb),
            ("offset", &self.offset),
            ("rotor_inertia", &self.rotor_inertia),
            ("gear_ratio", &self.gear_ratio),
        ]
    }
}

/// The regressor of the drive terms: A q̈ + F_v q̇ + F_c σ(q̇) + τ_off = Y_d φ_d with φ_d =
/// [`Drives::to_vector`] (columns [`DRIVE_PARAMS`]). Each column acts on its own joint only.
#[must_use]
pub fn drive_regressor(
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    coulomb_velocity: f64,
) -> SMatrix<f64, 6, DRIVE_LEN> {
    let sign = Drives {
        coulomb_velocity,
        ..Drives::none()
    };
    let mut y = SMatrix::<f64, 6, DRIVE_LEN>::zeros();
    for j in 0..6 {
        y[(j, j)] = qd[j];
        y[(j, 6 + j)] = sign.coulomb_sign(qd[j]);
        y[(j, 12 + j)] = 1.0;
        y[(j, 18 + j)] = qdd[j];
    }
    y
}

/// M(q) + A: the mass matrix with the armatures on its diagonal.
#[must_use]
pub fn mass_matrix_with_drives(
    q: &Vector6<f64>,
    params: &impl AsRef<crate::BaseParams>,
    drives: &Drives,
) -> Matrix6<f64> {
    crate::mass_matrix(q, params) + Matrix6::from_diagonal(&drives.armature())
}

/// Inverse dynamics with drives: [`crate::inverse_dynamics`] + A q̈ + F_v q̇ + F_c σ(q̇) +
/// τ_off.
#[must_use]
pub fn inverse_dynamics_with_drives(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    qdd: &Vector6<f64>,
    params: &DynamicParams,
    drives: &Drives,
) -> Vector6<f64> {
    crate::inverse_dynamics(q, qd, qdd, params) + drives.torques(qd, qdd)
}

/// Forward dynamics with drives: q̈ = (M + A)⁻¹ (τ − C q̇ − G − F_v q̇ − F_c σ(q̇) − τ_off).
///
/// Without armature (every I_a r² zero) this is [`crate::forward_dynamics`] of the torque
/// less friction, so it is whatever that function is; with armature, M + A is factorised
/// here by Cholesky.
///
/// # Errors
/// In this order: [`DynamicsError::NonFiniteInput`] (`q`, `qd`, `tau`),
/// [`DynamicsError::NonFiniteParameter`], [`DynamicsError::Drive`] for a drive parameter
/// that is not finite (or v₀ ≤ 0), then those of [`crate::forward_dynamics`]:
/// [`DynamicsError::MassMatrixNotPositiveDefinite`] (of M + A), [`DynamicsError::Overflow`].
pub fn forward_dynamics_with_drives(
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
    params: &DynamicParams,
    drives: &Drives,
) -> Result<Vector6<f64>, DynamicsError> {
    check_forward_state(q, qd, tau)?;
    params.check_finite()?;
    drives.check_finite().map_err(DynamicsError::Drive)?;
    let rhs = tau - drives.friction_torques(qd);
    if !rhs.iter().all(|x| x.is_finite()) {
        return Err(DynamicsError::Overflow);
    }
    let a = drives.armature();
    if a.iter().all(|&x| x == 0.0) {
        return crate::forward_dynamics(q, qd, &rhs, params);
    }
    // M + A, whose diagonal only differs from M's: a Cholesky of its own.
    let m = mass_matrix_with_drives(q, params, drives);
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(m.as_slice()) {
        return Err(DynamicsError::Overflow);
    }
    let qdd = Cholesky::new(m)
        .ok_or(DynamicsError::MassMatrixNotPositiveDefinite)?
        .solve(&(rhs - crate::bias_forces(q, qd, params)));
    if finite(qdd.as_slice()) {
        Ok(qdd)
    } else {
        Err(DynamicsError::Overflow)
    }
}
