//! Self-checks of the physics reference (`dynamics_tests::reference`).
//!
//! The reference is the yardstick for the generated code, so it must be checked by means
//! that do not share its derivation: finite differences of world-frame poses, energy
//! identities and Lagrange's equations from the kinetic energy alone. Every check runs over
//! a few hundred seeded random states and parameter sets, with tolerances relative to the
//! magnitude of the quantities compared.

use dynamics_gen::{Geometry, InertialParams};
use dynamics_tests::reference::{
    bias, kinematics, kinetic_energy, mass_matrix, poses, potential_energy, random_geometry,
    random_inertials, rnea,
};
use dynamics_tests::rng::Rng;
use nalgebra::{Matrix3, SymmetricEigen, Vector3, Vector6};

/// Number of random cases per check.
const CASES: u64 = 300;
/// Standard gravity used by the gravity checks (m/s²).
const G0: f64 = 9.81;

/// One random robot and state.
struct Case {
    seed: u64,
    g: Geometry,
    ip: InertialParams,
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
}

fn cases(salt: u64) -> impl Iterator<Item = Case> {
    (0..CASES).map(move |i| {
        let seed = salt.wrapping_mul(1_000_003).wrapping_add(i);
        let mut rng = Rng::new(seed);
        Case {
            seed,
            g: random_geometry(&mut rng),
            ip: random_inertials(&mut rng),
            q: rng.angles(),
            qd: rng.vec6(-2.0, 2.0),
            qdd: rng.vec6(-5.0, 5.0),
        }
    })
}

/// State on the trajectory q(t) = q + q̇ t + ½ q̈ t², at time t.
fn along(c: &Case, t: f64) -> ([f64; 6], [f64; 6]) {
    let q = std::array::from_fn(|i| c.q[i] + c.qd[i] * t + 0.5 * c.qdd[i] * t * t);
    let qd = std::array::from_fn(|i| c.qd[i] + c.qdd[i] * t);
    (q, qd)
}

/// Asserts `|got − want|∞ ≤ tol · (1 + scale)`.
fn assert_close<const N: usize>(
    got: &nalgebra::SVector<f64, N>,
    want: &nalgebra::SVector<f64, N>,
    tol: f64,
    scale: f64,
    what: &str,
    seed: u64,
) {
    let err = (got - want).amax();
    assert!(
        err <= tol * (1.0 + scale),
        "{what} (seed {seed}): error {err:e} > {tol:e}·(1 + {scale:.3})\n got  {got:?}\n want {want:?}"
    );
}

/// The vector of a skew-symmetric matrix W = [w]×.
fn unskew(w: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        w[(2, 1)] - w[(1, 2)],
        w[(0, 2)] - w[(2, 0)],
        w[(1, 0)] - w[(0, 1)],
    )
}

/// Velocities agree with central differences of the world-frame poses:
/// [ω_i]× = R_iᵀ Ṙ_i and v_i = R_iᵀ ṗ_i (body-frame vectors), tolerance 1e-7 relative.
#[test]
fn velocities_are_derivatives_of_poses() {
    let h = 1e-6;
    for c in cases(1) {
        let k = kinematics(&c.q, &c.qd, &c.qdd, &c.g);
        let p0 = poses(&c.q, &c.g);
        let pp = poses(&along(&c, h).0, &c.g);
        let pm = poses(&along(&c, -h).0, &c.g);
        for i in 0..6 {
            let rt = p0.rot[i].transpose();
            let w_skew = rt * (pp.rot[i] - pm.rot[i]) / (2.0 * h);
            // Rᵀ Ṙ must be skew-symmetric at all, or the poses are not rotations.
            let asym = (w_skew + w_skew.transpose()).amax();
            assert!(
                asym < 1e-7,
                "R_{}ᵀ Ṙ not skew (seed {}): {asym:e}",
                i + 1,
                c.seed
            );
            let w = unskew(&w_skew);
            let v = rt * (pp.com[i] - pm.com[i]) / (2.0 * h);
            let what = format!("omega_{}", i + 1);
            assert_close(&k.omega[i], &w, 1e-7, w.amax(), &what, c.seed);
            let what = format!("v_com_{}", i + 1);
            assert_close(&k.v_com[i], &v, 1e-7, v.amax(), &what, c.seed);
        }
        let v_tool = p0.rot[5].transpose() * (pp.tool_com - pm.tool_com) / (2.0 * h);
        assert_close(&k.v_tool, &v_tool, 1e-7, v_tool.amax(), "v_tool", c.seed);
    }
}

/// Accelerations are time derivatives of the velocities: with x_i a body-frame vector,
/// ẋ_world = d/dt(R_i x_i), rotated back by R_iᵀ. Checks ε_i, a_com_i and a_tool against
/// central differences along q(t) = q + q̇t + ½q̈t², tolerance 1e-6 relative.
#[test]
fn accelerations_are_derivatives_of_velocities() {
    let h = 1e-5;
    for c in cases(2) {
        let k = kinematics(&c.q, &c.qd, &c.qdd, &c.g);
        let rt: [Matrix3<f64>; 6] = poses(&c.q, &c.g).rot.map(|r| r.transpose());
        // World-frame velocities at t = ±h.
        let world = |t: f64| {
            let (q, qd) = along(&c, t);
            let kt = kinematics(&q, &qd, &c.qdd, &c.g);
            let r = poses(&q, &c.g).rot;
            let omega: [Vector3<f64>; 6] = std::array::from_fn(|i| r[i] * kt.omega[i]);
            let v: [Vector3<f64>; 6] = std::array::from_fn(|i| r[i] * kt.v_com[i]);
            (omega, v, r[5] * kt.v_tool)
        };
        let (wp, vp, tp) = world(h);
        let (wm, vm, tm) = world(-h);
        for i in 0..6 {
            let eps = rt[i] * (wp[i] - wm[i]) / (2.0 * h);
            let acc = rt[i] * (vp[i] - vm[i]) / (2.0 * h);
            let what = format!("epsilon_{}", i + 1);
            assert_close(&k.epsilon[i], &eps, 1e-6, eps.amax(), &what, c.seed);
            let what = format!("a_com_{}", i + 1);
            assert_close(&k.a_com[i], &acc, 1e-6, acc.amax(), &what, c.seed);
        }
        let a_tool = rt[5] * (tp - tm) / (2.0 * h);
        assert_close(&k.a_tool, &a_tool, 1e-6, a_tool.amax(), "a_tool", c.seed);
    }
}

/// ½ q̇ᵀ M q̇ equals the kinetic energy summed over bodies, tolerance 1e-10 relative.
#[test]
fn mass_matrix_reproduces_kinetic_energy() {
    for c in cases(3) {
        let m = mass_matrix(&c.q, &c.g, &c.ip);
        let qd = Vector6::from_row_slice(&c.qd);
        let from_m = 0.5 * qd.dot(&(m * qd));
        let t = kinetic_energy(&c.q, &c.qd, &c.g, &c.ip);
        let err = (from_m - t).abs();
        assert!(
            err <= 1e-10 * (1.0 + t),
            "seed {}: ½q̇ᵀMq̇ = {from_m}, T = {t}",
            c.seed
        );
    }
}

/// M is symmetric (1e-12 relative) and positive definite: Cholesky succeeds and the
/// smallest eigenvalue is positive.
#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for c in cases(4) {
        let m = mass_matrix(&c.q, &c.g, &c.ip);
        let asym = (m - m.transpose()).amax();
        assert!(
            asym <= 1e-12 * (1.0 + m.amax()),
            "seed {}: M asymmetric by {asym:e}",
            c.seed
        );
        assert!(
            m.cholesky().is_some(),
            "seed {}: Cholesky of M failed\n{m}",
            c.seed
        );
        let min_eig = SymmetricEigen::new(m).eigenvalues.min();
        assert!(min_eig > 0.0, "seed {}: min eigenvalue {min_eig:e}", c.seed);
    }
}

/// Newton–Euler and the Jacobian mass matrix agree: rnea(q, q̇, q̈, 0) = M q̈ + bias,
/// tolerance 1e-9 relative to |M q̈| + |bias|.
#[test]
fn rnea_equals_mass_matrix_times_acceleration_plus_bias() {
    for c in cases(5) {
        let m = mass_matrix(&c.q, &c.g, &c.ip);
        let qdd = Vector6::from_row_slice(&c.qdd);
        let b = bias(&c.q, &c.qd, &c.g, &c.ip);
        let tau = rnea(&c.q, &c.qd, &c.qdd, &c.g, &c.ip, 0.0);
        let want = m * qdd + b;
        let scale = (m * qdd).amax() + b.amax();
        assert_close(&tau, &want, 1e-9, scale, "rnea vs M q̈ + b", c.seed);
    }
}

/// Lagrange's equations from the kinetic energy alone: τ = d/dt(∂T/∂q̇) − ∂T/∂q, with
/// ∂T/∂q̇ exact (T is quadratic in q̇), d/dt and ∂/∂q by central differences. This checks
/// the Coriolis terms and the parallelogram mapping τ_q = Tᵀ τ_θ independently of the
/// Newton–Euler recursion. Tolerance 1e-6 relative.
///
/// It also shows the check is sharp: dropping the parallelogram mapping (returning the
/// relative-joint torques τ_θ) must violate it.
#[test]
fn rnea_satisfies_lagrange_equations() {
    let h = 1e-5;
    let mut wrong_model_caught = 0;
    for c in cases(6) {
        let t = |q: &[f64; 6], qd: &[f64; 6]| kinetic_energy(q, qd, &c.g, &c.ip);
        // ∂T/∂q̇_j: central difference with unit step is exact for a quadratic.
        let momentum = |q: &[f64; 6], qd: &[f64; 6]| {
            Vector6::from_fn(|j, _| {
                let (mut up, mut dn) = (*qd, *qd);
                up[j] += 1.0;
                dn[j] -= 1.0;
                0.5 * (t(q, &up) - t(q, &dn))
            })
        };
        let (qp, qdp) = along(&c, h);
        let (qm, qdm) = along(&c, -h);
        let dp_dt = (momentum(&qp, &qdp) - momentum(&qm, &qdm)) / (2.0 * h);
        let dt_dq = Vector6::from_fn(|j, _| {
            let (mut up, mut dn) = (c.q, c.q);
            up[j] += h;
            dn[j] -= h;
            (t(&up, &c.qd) - t(&dn, &c.qd)) / (2.0 * h)
        });
        let want = dp_dt - dt_dq;
        let tau = rnea(&c.q, &c.qd, &c.qdd, &c.g, &c.ip, 0.0);
        assert_close(&tau, &want, 1e-6, want.amax(), "rnea vs Lagrange", c.seed);

        // τ_θ = T⁻ᵀ τ_q: τ_θ2 = τ_q2 + τ_q3, the other rows unchanged.
        let mut tau_theta = tau;
        tau_theta[1] += tau[2];
        if (tau_theta - want).amax() > 1e-3 * (1.0 + want.amax()) {
            wrong_model_caught += 1;
        }
    }
    assert!(
        wrong_model_caught as f64 >= 0.95 * CASES as f64,
        "unmapped joint torques passed Lagrange in {} of {CASES} cases",
        CASES - wrong_model_caught
    );
}

/// Gravity: rnea(q, 0, 0, g0) = ∂V/∂q with V = Σ m g0 z_com from the world poses (central
/// differences, tolerance 1e-7 relative), and gravity enters additively:
/// rnea(q, q̇, q̈, g0) = rnea(q, q̇, q̈, 0) + rnea(q, 0, 0, g0) (1e-10 relative).
#[test]
fn gravity_torque_is_gradient_of_potential() {
    // V is O(10³) J, so a smaller step would let rounding dominate the difference.
    let h = 1e-5;
    let zero = [0.0; 6];
    for c in cases(7) {
        let tau_g = rnea(&c.q, &zero, &zero, &c.g, &c.ip, G0);
        let grad = Vector6::from_fn(|j, _| {
            let (mut up, mut dn) = (c.q, c.q);
            up[j] += h;
            dn[j] -= h;
            (potential_energy(&up, &c.g, &c.ip, G0) - potential_energy(&dn, &c.g, &c.ip, G0))
                / (2.0 * h)
        });
        assert_close(&tau_g, &grad, 1e-7, grad.amax(), "gravity vs ∇V", c.seed);

        let full = rnea(&c.q, &c.qd, &c.qdd, &c.g, &c.ip, G0);
        let sum = rnea(&c.q, &c.qd, &c.qdd, &c.g, &c.ip, 0.0) + tau_g;
        assert_close(&full, &sum, 1e-10, sum.amax(), "gravity additivity", c.seed);
    }
}

/// Structure of the chain: ω1 = (0, 0, q̇1) exactly; ω3 has no q̇2 term (∂ω3/∂q̇2 = 0, while
/// ω2 does depend on q̇2, so the check is not vacuous); and the forearm's world orientation
/// does not depend on q2 (parallelogram). Tolerances 1e-12 absolute.
#[test]
fn angular_velocity_structure() {
    for c in cases(8) {
        let k = kinematics(&c.q, &c.qd, &c.qdd, &c.g);
        let w1 = Vector3::new(0.0, 0.0, c.qd[0]);
        assert_close(&k.omega[0], &w1, 1e-12, 0.0, "omega_1", c.seed);

        let mut qd2 = c.qd;
        qd2[1] += 1.0;
        let k2 = kinematics(&c.q, &qd2, &c.qdd, &c.g);
        assert_close(&k2.omega[2], &k.omega[2], 1e-12, 0.0, "dω3/dq̇2", c.seed);
        let dw2 = (k2.omega[1] - k.omega[1]).norm();
        assert!(
            (dw2 - 1.0).abs() < 1e-12,
            "seed {}: |dω2/dq̇2| = {dw2}",
            c.seed
        );

        let mut q2 = c.q;
        q2[1] += 0.7;
        let r3 = poses(&c.q, &c.g).rot[2];
        let r3_moved = poses(&q2, &c.g).rot[2];
        assert!(
            (r3 - r3_moved).amax() < 1e-12,
            "seed {}: R3 depends on q2",
            c.seed
        );
    }
}

/// The generator is reproducible and `angles` stays inside (−π, π].
#[test]
fn rng_is_seeded_and_in_range() {
    let (mut a, mut b) = (Rng::new(42), Rng::new(42));
    for _ in 0..1000 {
        assert_eq!(a.next_u64(), b.next_u64());
        for x in a.angles() {
            assert!(
                x > -std::f64::consts::PI && x <= std::f64::consts::PI,
                "{x}"
            );
        }
        for x in a.vec6(-2.0, 3.0) {
            assert!((-2.0..3.0).contains(&x), "{x}");
        }
        b.angles();
        b.vec6(-2.0, 3.0);
    }
}
