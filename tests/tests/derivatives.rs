//! The derivatives of inverse and forward dynamics against central finite differences of
//! the functions they differentiate (generated, and the physics reference's RNEA), and the
//! identities they must satisfy: ∂τ/∂q̇ = 2C, ∂q̈/∂τ · M = I, and the errors of forward
//! dynamics for bad input.
//!
//! A finite difference has a truncation error that grows with the step and a rounding
//! error that shrinks with it, so each column is compared at a sweep of steps and the best
//! step counts: the derivative is wrong only if no step gets close.

use dynamics_gen::nalgebra::{Matrix6, Vector6};
use dynamics_gen::{
    DynamicParams, DynamicsError, Geometry, InertialParams, JointInput, coriolis_matrix,
    forward_dynamics, forward_dynamics_derivatives, forward_dynamics_derivatives_physical,
    inverse_dynamics, inverse_dynamics_derivatives, inverse_dynamics_derivatives_physical,
    inverse_dynamics_physical, mass_matrix,
};
use dynamics_tests::compare::relative_difference;
use dynamics_tests::reference::{self, random_geometry, random_inertials};
use dynamics_tests::rng::Rng;

/// Steps of the sweep, in the variable's own units (rad, rad/s, N·m).
const STEPS: [f64; 8] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6];

/// The bound on the best finite difference, relative to the largest entry of the
/// derivative matrix (a column of zeros, such as ∂/∂q1, is judged against the matrix).
const FD_TOL: f64 = 1e-6;

const STATES: usize = 300;

/// One random robot and state: geometry, inertial parameters, their base parameters under
/// a random gravity, and q, q̇, q̈ (or τ).
struct Case {
    g: Geometry,
    ip: InertialParams,
    params: DynamicParams,
    q: Vector6<f64>,
    qd: Vector6<f64>,
    x: Vector6<f64>,
}

fn case(rng: &mut Rng) -> Case {
    let (g, ip) = (random_geometry(rng), random_inertials(rng));
    let g0 = rng.uniform(0.0, 12.0);
    let (q, qd, x) = dynamics_tests::stacked::random_state(rng);
    Case {
        params: DynamicParams::from_physical(&g, &ip).with_gravity(g0),
        g,
        ip,
        q,
        qd,
        x,
    }
}

/// The worst, over columns, of the best (over [`STEPS`]) central difference of `f` at `x`
/// against column i of `jac`, relative to the largest entry of `jac`.
fn fd_error(
    jac: &Matrix6<f64>,
    x: &Vector6<f64>,
    f: impl Fn(&Vector6<f64>) -> Vector6<f64>,
) -> f64 {
    let scale = jac.amax().max(1e-300);
    let mut worst: f64 = 0.0;
    for i in 0..6 {
        let best = STEPS
            .iter()
            .map(|&h| {
                let (mut up, mut down) = (*x, *x);
                up[i] += h;
                down[i] -= h;
                let fd = (f(&up) - f(&down)) / (2.0 * h);
                (fd - jac.column(i)).amax()
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(best / scale);
    }
    worst
}

fn check(what: &str, seed: usize, err: f64) {
    assert!(
        err <= FD_TOL,
        "{what}, state {seed}: best finite difference differs by {err:e} (relative)"
    );
}

#[test]
fn torque_derivatives_match_finite_differences_of_inverse_dynamics() {
    let mut rng = Rng::new(901);
    let mut worst: f64 = 0.0;
    for k in 0..STATES {
        let c = case(&mut rng);
        let d = inverse_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params);
        let by_q = fd_error(&d.dtau_dq, &c.q, |q| {
            inverse_dynamics(q, &c.qd, &c.x, &c.params)
        });
        let by_qd = fd_error(&d.dtau_dqd, &c.qd, |qd| {
            inverse_dynamics(&c.q, qd, &c.x, &c.params)
        });
        check("∂τ/∂q", k, by_q);
        check("∂τ/∂q̇", k, by_qd);
        worst = worst.max(by_q).max(by_qd);
    }
    eprintln!("∂τ against finite differences of inverse_dynamics: worst {worst:.1e}");
}

#[test]
fn torque_derivatives_match_finite_differences_of_the_reference_rnea() {
    let mut rng = Rng::new(902);
    let mut worst: f64 = 0.0;
    for k in 0..STATES {
        let c = case(&mut rng);
        let g0 = c.params.g0;
        let d = inverse_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params);
        let (qd, qdd) = (c.qd.into(), c.x.into());
        let by_q = fd_error(&d.dtau_dq, &c.q, |q| {
            reference::rnea(&(*q).into(), &qd, &qdd, &c.g, &c.ip, g0)
        });
        let q = c.q.into();
        let by_qd = fd_error(&d.dtau_dqd, &c.qd, |qd| {
            reference::rnea(&q, &(*qd).into(), &qdd, &c.g, &c.ip, g0)
        });
        check("∂τ/∂q against the reference", k, by_q);
        check("∂τ/∂q̇ against the reference", k, by_qd);
        worst = worst.max(by_q).max(by_qd);
    }
    eprintln!("∂τ against finite differences of the reference RNEA: worst {worst:.1e}");
}

/// C q̇ = Σ Γ_kij q̇_i q̇_j with Γ symmetric in i, j, so ∂τ/∂q̇ = 2C exactly: an identity
/// between two generated functions derived along different routes.
#[test]
fn torque_derivative_by_velocity_is_twice_the_coriolis_matrix() {
    let mut rng = Rng::new(903);
    for k in 0..STATES {
        let c = case(&mut rng);
        let d = inverse_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params);
        let two_c = 2.0 * coriolis_matrix(&c.q, &c.qd, &c.params);
        let err = (d.dtau_dqd - two_c).amax() / two_c.amax().max(1e-300);
        assert!(err <= 1e-12, "state {k}: ∂τ/∂q̇ − 2C = {err:e} (relative)");
    }
}

#[test]
fn forward_dynamics_derivatives_match_finite_differences_of_forward_dynamics() {
    let mut rng = Rng::new(904);
    let mut worst: f64 = 0.0;
    for k in 0..STATES {
        let c = case(&mut rng);
        let fd = |q: &Vector6<f64>, qd: &Vector6<f64>, tau: &Vector6<f64>| {
            forward_dynamics(q, qd, tau, &c.params).unwrap_or_else(|e| panic!("state {k}: {e}"))
        };
        let d = forward_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        assert_eq!(d.qdd, fd(&c.q, &c.qd, &c.x), "state {k}: q̈");
        let by_q = fd_error(&d.dqdd_dq, &c.q, |q| fd(q, &c.qd, &c.x));
        let by_qd = fd_error(&d.dqdd_dqd, &c.qd, |qd| fd(&c.q, qd, &c.x));
        let by_tau = fd_error(&d.dqdd_dtau, &c.x, |tau| fd(&c.q, &c.qd, tau));
        check("∂q̈/∂q", k, by_q);
        check("∂q̈/∂q̇", k, by_qd);
        check("∂q̈/∂τ", k, by_tau);
        worst = worst.max(by_q).max(by_qd).max(by_tau);
    }
    eprintln!("∂q̈ against finite differences of forward_dynamics: worst {worst:.1e}");
}

/// Forward dynamics of the reference alone: q̈ = M⁻¹ (τ − RNEA(q, q̇, 0)), with M from
/// the reference's Jacobians.
fn reference_forward(
    c: &Case,
    q: &Vector6<f64>,
    qd: &Vector6<f64>,
    tau: &Vector6<f64>,
) -> Vector6<f64> {
    let (q, qd) = ((*q).into(), (*qd).into());
    let m = reference::mass_matrix(&q, &c.g, &c.ip);
    let bias = reference::rnea(&q, &qd, &[0.0; 6], &c.g, &c.ip, c.params.g0);
    m.cholesky()
        .unwrap_or_else(|| panic!("the reference M is not positive definite"))
        .solve(&(tau - bias))
}

#[test]
fn forward_dynamics_derivatives_match_finite_differences_of_the_reference() {
    let mut rng = Rng::new(905);
    let mut worst: f64 = 0.0;
    for k in 0..STATES / 3 {
        let c = case(&mut rng);
        let d = forward_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let by_q = fd_error(&d.dqdd_dq, &c.q, |q| reference_forward(&c, q, &c.qd, &c.x));
        let by_qd = fd_error(&d.dqdd_dqd, &c.qd, |qd| {
            reference_forward(&c, &c.q, qd, &c.x)
        });
        let by_tau = fd_error(&d.dqdd_dtau, &c.x, |t| {
            reference_forward(&c, &c.q, &c.qd, t)
        });
        check("∂q̈/∂q against the reference", k, by_q);
        check("∂q̈/∂q̇ against the reference", k, by_qd);
        check("∂q̈/∂τ against the reference", k, by_tau);
        worst = worst.max(by_q).max(by_qd).max(by_tau);
    }
    eprintln!("∂q̈ against finite differences of the reference: worst {worst:.1e}");
}

#[test]
fn derivative_by_torque_times_the_mass_matrix_is_the_identity() {
    let mut rng = Rng::new(906);
    let mut worst: f64 = 0.0;
    for k in 0..STATES * 10 {
        let c = case(&mut rng);
        let d = forward_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let m = mass_matrix(&c.q, &c.params);
        let eig = m.symmetric_eigenvalues();
        let cond = eig.amax() / eig.amin();
        for (name, product) in [("M⁻¹ M", d.dqdd_dtau * m), ("M M⁻¹", m * d.dqdd_dtau)] {
            let err = (product - Matrix6::identity()).amax();
            assert!(
                err <= 1e-12 * cond,
                "state {k}: {name} − I = {err:e} with cond(M) = {cond:e}"
            );
            worst = worst.max(err / cond);
        }
    }
    eprintln!("∂q̈/∂τ · M − I: worst {worst:.1e} · cond(M)");
}

/// Bad input gets the named errors of forward dynamics, for the same input, never a
/// non-finite derivative.
#[test]
fn bad_input_gets_the_errors_of_forward_dynamics() {
    let params = DynamicParams::example();
    let (q, qd, tau) = (
        Vector6::new(0.1, -0.4, 0.3, 0.2, 0.8, -0.1),
        Vector6::repeat(0.3),
        Vector6::repeat(2.0),
    );
    let nan = f64::NAN;
    let mut bad_qd = qd;
    bad_qd[3] = nan;
    let mut bad_tau = tau;
    bad_tau[5] = f64::INFINITY;
    let mut bad_q = q;
    bad_q[0] = f64::NEG_INFINITY;
    let mut bad_p = params;
    bad_p.base.p17 = nan;
    let mut not_pd = params;
    not_pd.base = dynamics_gen::BaseParams::from_array(params.base.to_array().map(|p| -p));
    let cases = [
        (q, bad_qd, tau, params, "q̇4 = NaN"),
        (q, qd, bad_tau, params, "τ6 = ∞"),
        (bad_q, qd, tau, params, "q1 = −∞"),
        (q, qd, tau, bad_p, "p17 = NaN"),
        (q, qd, tau, not_pd, "−p"),
    ];
    let want = [
        "NonFiniteInput { input: Qd, joint: 4",
        "NonFiniteInput { input: Tau, joint: 6",
        "NonFiniteInput { input: Q, joint: 1",
        "NonFiniteParameter { name: \"p17\"",
        "MassMatrixNotPositiveDefinite",
    ];
    for ((q, qd, tau, p, what), want) in cases.iter().zip(want) {
        let got = forward_dynamics_derivatives(q, qd, tau, p);
        let Err(e) = got else {
            panic!("{what}: got derivatives {got:?}");
        };
        // By the debug form: a NaN in the error's value is not equal to itself.
        let fd = forward_dynamics(q, qd, tau, p).err();
        assert_eq!(format!("{:?}", Some(e)), format!("{fd:?}"), "{what}");
        assert!(format!("{e:?}").starts_with(want), "{what}: {e:?}");
    }
    // The variants themselves, not only their debug form.
    assert!(matches!(
        forward_dynamics_derivatives(&q, &bad_qd, &tau, &params),
        Err(DynamicsError::NonFiniteInput {
            input: JointInput::Qd,
            joint: 4,
            ..
        })
    ));
    // Finite input of absurd size overflows by name rather than returning ∞.
    let huge = Vector6::repeat(1e300);
    assert_eq!(
        forward_dynamics_derivatives(&q, &huge, &tau, &params).err(),
        Some(DynamicsError::Overflow)
    );
}

// The derivatives with the physical parameters at run time (`*_physical`): the
// differentiated Newton–Euler recursion and the forward-dynamics derivatives in one
// generated function.

#[test]
fn physical_torque_derivatives_match_finite_differences_of_tau_and_the_reference() {
    let mut rng = Rng::new(911);
    let (mut worst, mut worst_ref): (f64, f64) = (0.0, 0.0);
    for k in 0..STATES {
        let c = case(&mut rng);
        let g0 = c.params.g0;
        let d = inverse_dynamics_derivatives_physical(&c.q, &c.qd, &c.x, &c.g, &c.ip, g0);
        let tau = |q: &Vector6<f64>, qd: &Vector6<f64>| {
            inverse_dynamics_physical(q, qd, &c.x, &c.g, &c.ip, g0)
        };
        let by_q = fd_error(&d.dtau_dq, &c.q, |q| tau(q, &c.qd));
        let by_qd = fd_error(&d.dtau_dqd, &c.qd, |qd| tau(&c.q, qd));
        check("physical ∂τ/∂q", k, by_q);
        check("physical ∂τ/∂q̇", k, by_qd);
        let (qd, qdd) = (c.qd.into(), c.x.into());
        let ref_q = fd_error(&d.dtau_dq, &c.q, |q| {
            reference::rnea(&(*q).into(), &qd, &qdd, &c.g, &c.ip, g0)
        });
        let q = c.q.into();
        let ref_qd = fd_error(&d.dtau_dqd, &c.qd, |qd| {
            reference::rnea(&q, &(*qd).into(), &qdd, &c.g, &c.ip, g0)
        });
        check("physical ∂τ/∂q against the reference", k, ref_q);
        check("physical ∂τ/∂q̇ against the reference", k, ref_qd);
        worst = worst.max(by_q).max(by_qd);
        worst_ref = worst_ref.max(ref_q).max(ref_qd);
    }
    eprintln!(
        "physical ∂τ against finite differences: of inverse_dynamics_physical worst {worst:.1e}, of the reference RNEA {worst_ref:.1e}"
    );
}

/// The same robot through the base parameters: the two generated ∂τ come from different
/// derivations (the Newton–Euler recursion, the closed form in p's) and must agree.
#[test]
fn physical_torque_derivatives_equal_the_base_parameter_ones() {
    let mut rng = Rng::new(912);
    let mut worst: f64 = 0.0;
    for k in 0..STATES * 10 {
        let c = case(&mut rng);
        let d = inverse_dynamics_derivatives_physical(&c.q, &c.qd, &c.x, &c.g, &c.ip, c.params.g0);
        let b = inverse_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params);
        for (what, got, want) in [
            ("∂τ/∂q", d.dtau_dq, b.dtau_dq),
            ("∂τ/∂q̇", d.dtau_dqd, b.dtau_dqd),
        ] {
            let err = (got - want).amax() / want.amax().max(1e-300);
            assert!(
                err <= 1e-10,
                "state {k}: {what} differs by {err:e} (relative)"
            );
            worst = worst.max(err);
        }
    }
    eprintln!("physical ∂τ against the base-parameter ∂τ: worst {worst:.1e}");
}

/// [`relative_difference`] of the vectorised function's array from the one-at-a-time
/// one's, asserted to be at most `tol` (state `k`, array `what`).
fn entrywise(k: usize, what: &str, got: &[f64], want: &[f64], tol: f64) -> f64 {
    let (err, e) = relative_difference(got, want);
    assert!(
        err <= tol,
        "state {k}: {what} entry {e}: vectorised {} against {} ({err:e} of the largest entry)",
        got[e],
        want[e]
    );
    err
}

/// The vectorised ∂τ (four joint forces per `F64x4`) and the one that takes one joint force
/// at a time are two emissions of two derivations (the recursion's adjoint for groups of
/// joint forces with lane constants as seeds, and for each force alone, with the
/// gyroscopic term's adjoint in two forms): raw, so that both are checked whichever one
/// the facade calls on this target.
#[test]
fn vectorised_torque_derivatives_equal_the_one_direction_ones() {
    use dynamics_gen::raw;
    let mut rng = Rng::new(914);
    let mut worst: f64 = 0.0;
    for k in 0..STATES * 10 {
        let c = case(&mut rng);
        let (q, qd, qdd) = (c.q.into(), c.qd.into(), c.x.into());
        let g0 = c.params.g0;
        let v =
            raw::inverse_dynamics_derivatives_physical_vectorised(&q, &qd, &qdd, &c.g, &c.ip, g0);
        let s = raw::inverse_dynamics_derivatives_physical(&q, &qd, &qdd, &c.g, &c.ip, g0);
        for (what, got, want) in [
            ("∂τ/∂q", &v.dtau_dq, &s.dtau_dq),
            ("∂τ/∂q̇", &v.dtau_dqd, &s.dtau_dqd),
        ] {
            worst = worst.max(entrywise(k, what, got, want, 1e-12));
        }
    }
    eprintln!("vectorised ∂τ against one force at a time: worst {worst:.1e}");
}

/// The vectorised forward-dynamics derivatives (four joint forces' rows of ∂τ per
/// `F64x4`, times −M⁻¹ by lane reads) against the ones that take one joint force at a time
/// (each column of ∂τ solved with M), every output array, raw (as for ∂τ above).
#[test]
fn vectorised_forward_dynamics_derivatives_equal_the_one_direction_ones() {
    use dynamics_gen::raw;
    let mut rng = Rng::new(915);
    let mut worst: f64 = 0.0;
    for k in 0..STATES * 10 {
        let c = case(&mut rng);
        let (q, qd, tau) = (c.q.into(), c.qd.into(), c.x.into());
        let g0 = c.params.g0;
        let v =
            raw::forward_dynamics_derivatives_physical_vectorised(&q, &qd, &tau, &c.g, &c.ip, g0);
        let s = raw::forward_dynamics_derivatives_physical(&q, &qd, &tau, &c.g, &c.ip, g0);
        for (what, got, want) in [
            ("q̈", &v.qdd[..], &s.qdd[..]),
            ("∂q̈/∂q", &v.dqdd_dq[..], &s.dqdd_dq[..]),
            ("∂q̈/∂q̇", &v.dqdd_dqd[..], &s.dqdd_dqd[..]),
            ("M⁻¹", &v.minv[..], &s.minv[..]),
            ("pivots", &v.d[..], &s.d[..]),
        ] {
            worst = worst.max(entrywise(k, what, got, want, 1e-11));
        }
    }
    eprintln!("vectorised ∂q̈ against one force at a time: worst {worst:.1e}");
}

/// The largest of |a − b| over the entries, relative to the largest |b|.
fn rel(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
    relative_difference(a.as_slice(), b.as_slice()).0
}

#[test]
fn physical_forward_dynamics_derivatives_match_finite_differences_and_the_base_parameter_ones() {
    let mut rng = Rng::new(913);
    let (mut worst, mut worst_ref, mut worst_base): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..STATES / 3 {
        let c = case(&mut rng);
        let g0 = c.params.g0;
        let d = forward_dynamics_derivatives_physical(&c.q, &c.qd, &c.x, &c.g, &c.ip, g0)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let fd = |q: &Vector6<f64>, qd: &Vector6<f64>, tau: &Vector6<f64>| {
            forward_dynamics(q, qd, tau, &c.params).unwrap_or_else(|e| panic!("state {k}: {e}"))
        };
        let by_q = fd_error(&d.dqdd_dq, &c.q, |q| fd(q, &c.qd, &c.x));
        let by_qd = fd_error(&d.dqdd_dqd, &c.qd, |qd| fd(&c.q, qd, &c.x));
        let by_tau = fd_error(&d.dqdd_dtau, &c.x, |tau| fd(&c.q, &c.qd, tau));
        check("physical ∂q̈/∂q", k, by_q);
        check("physical ∂q̈/∂q̇", k, by_qd);
        check("physical ∂q̈/∂τ", k, by_tau);
        let ref_q = fd_error(&d.dqdd_dq, &c.q, |q| reference_forward(&c, q, &c.qd, &c.x));
        let ref_qd = fd_error(&d.dqdd_dqd, &c.qd, |qd| {
            reference_forward(&c, &c.q, qd, &c.x)
        });
        check("physical ∂q̈/∂q against the reference", k, ref_q);
        check("physical ∂q̈/∂q̇ against the reference", k, ref_qd);
        worst = worst.max(by_q).max(by_qd).max(by_tau);
        worst_ref = worst_ref.max(ref_q).max(ref_qd);
        // Against the facade of the base parameters, relative to cond(M) (the one solves with
        // M; this one, with AVX, multiplies by the M⁻¹ of the same factorisation).
        let b = forward_dynamics_derivatives(&c.q, &c.qd, &c.x, &c.params)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let eig = mass_matrix(&c.q, &c.params).symmetric_eigenvalues();
        let cond = eig.amax() / eig.amin();
        let qdd_err = (d.qdd - b.qdd).amax() / b.qdd.amax().max(1.0);
        for (what, err) in [
            ("q̈", qdd_err),
            ("∂q̈/∂q", rel(&d.dqdd_dq, &b.dqdd_dq)),
            ("∂q̈/∂q̇", rel(&d.dqdd_dqd, &b.dqdd_dqd)),
            ("∂q̈/∂τ", rel(&d.dqdd_dtau, &b.dqdd_dtau)),
        ] {
            assert!(
                err <= 1e-10 * cond,
                "state {k}: {what} differs from the base-parameter one by {err:e} with cond(M) = {cond:e}"
            );
            worst_base = worst_base.max(err / cond);
        }
    }
    eprintln!(
        "physical ∂q̈: against finite differences of forward_dynamics worst {worst:.1e}, of the reference {worst_ref:.1e}; against the base-parameter facade {worst_base:.1e} · cond(M)"
    );
}

#[test]
fn physical_derivative_by_torque_times_the_mass_matrix_is_the_identity() {
    let mut rng = Rng::new(914);
    let mut worst: f64 = 0.0;
    for k in 0..STATES * 10 {
        let c = case(&mut rng);
        let d = forward_dynamics_derivatives_physical(&c.q, &c.qd, &c.x, &c.g, &c.ip, c.params.g0)
            .unwrap_or_else(|e| panic!("state {k}: {e}"));
        let m = dynamics_gen::mass_matrix_physical(&c.q, &c.g, &c.ip);
        let eig = m.symmetric_eigenvalues();
        let cond = eig.amax() / eig.amin();
        let err = (d.dqdd_dtau * m - Matrix6::identity()).amax();
        assert!(
            err <= 1e-12 * cond,
            "state {k}: M⁻¹ M − I = {err:e} with cond(M) = {cond:e}"
        );
        // Forward dynamics after inverse dynamics gives q̈ back.
        let tau = inverse_dynamics_physical(&c.q, &c.qd, &d.qdd, &c.g, &c.ip, c.params.g0);
        let back = (tau - c.x).amax() / c.x.amax().max(1.0);
        assert!(back <= 1e-12 * cond, "state {k}: τ(q̈) − τ = {back:e}");
        worst = worst.max(err / cond);
    }
    eprintln!("physical ∂q̈/∂τ · M − I: worst {worst:.1e} · cond(M)");
}

/// Bad input gets the named errors of forward dynamics; a bad physical parameter is named
/// by its field.
#[test]
fn physical_forward_dynamics_derivatives_name_bad_input() {
    let (g, ip) = (Geometry::example(), InertialParams::example());
    let (q, qd, tau) = (
        Vector6::new(0.1, -0.4, 0.3, 0.2, 0.8, -0.1),
        Vector6::repeat(0.3),
        Vector6::repeat(2.0),
    );
    let run = |q: &Vector6<f64>,
               qd: &Vector6<f64>,
               tau: &Vector6<f64>,
               g: &Geometry,
               ip: &InertialParams,
               g0: f64| {
        forward_dynamics_derivatives_physical(q, qd, tau, g, ip, g0).map(|_| ())
    };
    let g0 = DynamicParams::STANDARD_GRAVITY;
    let mut bad_qd = qd;
    bad_qd[3] = f64::NAN;
    let mut bad_tau = tau;
    bad_tau[5] = f64::INFINITY;
    let mut bad_q = q;
    bad_q[0] = f64::NEG_INFINITY;
    let input = |input, joint| move |e: DynamicsError| matches!(e, DynamicsError::NonFiniteInput { input: i, joint: j, .. } if i == input && j == joint);
    assert!(run(&q, &bad_qd, &tau, &g, &ip, g0).is_err_and(input(JointInput::Qd, 4)));
    assert!(run(&q, &qd, &bad_tau, &g, &ip, g0).is_err_and(input(JointInput::Tau, 6)));
    assert!(run(&bad_q, &qd, &tau, &g, &ip, g0).is_err_and(input(JointInput::Q, 1)));
    let named = |name: &'static str| move |e: DynamicsError| matches!(e, DynamicsError::NonFiniteParameter { name: n, .. } if n == name);
    let bad_g = Geometry {
        d4: f64::INFINITY,
        ..g
    };
    assert!(run(&q, &qd, &tau, &bad_g, &ip, g0).is_err_and(named("d4")));
    let mut bad_ip = ip;
    bad_ip.i3.xy = f64::NAN;
    assert!(run(&q, &qd, &tau, &g, &bad_ip, g0).is_err_and(named("i3.xy")));
    let mut bad_m = ip;
    bad_m.m_t = f64::NAN;
    assert!(run(&q, &qd, &tau, &g, &bad_m, g0).is_err_and(named("m_t")));
    assert!(run(&q, &qd, &tau, &g, &ip, f64::NAN).is_err_and(named("g0")));
    // Every mass and tensor negated: M is −M, no pivot is positive.
    let neg = |t: dynamics_gen::InertiaTensor| dynamics_gen::InertiaTensor {
        xx: -t.xx,
        yy: -t.yy,
        zz: -t.zz,
        xy: -t.xy,
        xz: -t.xz,
        yz: -t.yz,
    };
    let not_pd = InertialParams {
        m1: -ip.m1,
        m2: -ip.m2,
        m3: -ip.m3,
        m4: -ip.m4,
        m5: -ip.m5,
        m6: -ip.m6,
        m_t: -ip.m_t,
        i1: neg(ip.i1),
        i2: neg(ip.i2),
        i3: neg(ip.i3),
        i4: neg(ip.i4),
        i5: neg(ip.i5),
        i6: neg(ip.i6),
        i_t: neg(ip.i_t),
    };
    assert_eq!(
        run(&q, &qd, &tau, &g, &not_pd, g0),
        Err(DynamicsError::MassMatrixNotPositiveDefinite)
    );
    // Finite input of absurd size overflows by name rather than returning ∞.
    let huge = Vector6::repeat(1e300);
    assert_eq!(
        run(&q, &huge, &tau, &g, &ip, g0),
        Err(DynamicsError::Overflow)
    );
    assert_eq!(run(&q, &qd, &tau, &g, &ip, g0), Ok(()));
}
