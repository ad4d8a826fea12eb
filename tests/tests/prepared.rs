//! M, τ and forward dynamics with the physical parameters prepared once
//! (`raw::prepare_physical`, the `*_physical_prepared` functions, `PreparedModel`): the same values as the run-time
//! functions over seeded random robots and states, and the checks `PreparedModel::new`
//! makes once instead of at every call.
//!
//! Codegen checks each prepared function equal to its run-time one as an expression (their
//! value fingerprints agree, or regeneration fails). As numbers they agree up to rounding:
//! the run-time function fuses some hoisted products into multiply-adds and sums them in
//! another order. So the tolerance is 1e-13 of each output array's largest entry, far
//! below what a hoisted value computed from a wrong parameter changes. That lanes equal
//! scalar calls bit for bit is `simd_lanes.rs`.

use dynamics_gen::{
    DynamicsError, Geometry, InertialParams, PreparedModel, nalgebra::Vector6, raw,
};
use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;

const TOL: f64 = 1e-13;

/// The largest difference of an entry of `a` from the same entry of `b`, in units of the
/// largest entry of that array of `b`.
fn worst(a: &[&[f64]], b: &[&[f64]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| dynamics_tests::compare::relative_difference(x, y).0)
        .fold(0.0, |w, d| if d > w || d.is_nan() { d } else { w })
}

/// Each array of `a` within [`TOL`] of its largest entry of the same array of `b`.
fn close(what: &str, a: &[&[f64]], b: &[&[f64]]) {
    let w = worst(a, b);
    assert!(
        w <= TOL,
        "{what}: prepared and run time differ by {w:e} of the scale"
    );
}

fn upper(m: &raw::MassMatrixUpper) -> [f64; 21] {
    [
        m.m11, m.m12, m.m13, m.m14, m.m15, m.m16, m.m22, m.m23, m.m24, m.m25, m.m26, m.m33, m.m34,
        m.m35, m.m36, m.m44, m.m45, m.m46, m.m55, m.m56, m.m66,
    ]
}

/// Every prepared function against its run-time function at one state.
fn compare(
    q: &[f64; 6],
    qd: &[f64; 6],
    qdd: &[f64; 6],
    g: &Geometry,
    ip: &InertialParams,
    g0: f64,
    pp: &raw::PreparedPhysical,
) {
    let (a, b) = (
        upper(&raw::mass_matrix_physical_prepared(q, pp)),
        upper(&raw::mass_matrix_physical(q, g, ip)),
    );
    close("M", &[&a], &[&b]);
    let (a, b) = (
        raw::inverse_dynamics_physical_prepared(q, qd, qdd, pp, g0),
        raw::inverse_dynamics_physical(q, qd, qdd, g, ip, g0),
    );
    close("τ", &[&a.tau], &[&b.tau]);
    // q̈'s values serve as the torques.
    let (a, b) = (
        raw::forward_dynamics_physical_prepared(q, qd, qdd, pp, g0),
        raw::forward_dynamics_physical(q, qd, qdd, g, ip, g0),
    );
    close("forward dynamics", &[&a.qdd, &a.d], &[&b.qdd, &b.d]);
}

#[test]
fn prepared_functions_equal_the_run_time_ones() {
    let mut rng = Rng::new(2026);
    for robot in 0..500 {
        let (g, ip) = if robot == 0 {
            (Geometry::example(), InertialParams::example())
        } else {
            (random_geometry(&mut rng), random_inertials(&mut rng))
        };
        let g0 = rng.uniform(0.0, 12.0);
        let pp = raw::prepare_physical(&g, &ip);
        for _ in 0..20 {
            let (q, qd, qdd) = (rng.angles(), rng.vec6(-2.0, 2.0), rng.vec6(-5.0, 5.0));
            compare(&q, &qd, &qdd, &g, &ip, g0, &pp);
        }
    }
}

#[test]
fn the_facade_gives_the_physical_facades_results() {
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
        let g0 = rng.uniform(0.0, 12.0);
        let model = PreparedModel::new(&g, &ip).expect("finite parameters");
        let v = |r: &mut Rng, lo, hi| Vector6::from(r.vec6(lo, hi));
        let q = Vector6::from(rng.angles());
        let (qd, x) = (v(&mut rng, -2.0, 2.0), v(&mut rng, -5.0, 5.0));
        let m = dynamics_gen::mass_matrix_physical_prepared(&q, &model);
        let m0 = dynamics_gen::mass_matrix_physical(&q, &g, &ip);
        close("M", &[m.as_slice()], &[m0.as_slice()]);
        let t = dynamics_gen::inverse_dynamics_physical_prepared(&q, &qd, &x, &model, g0);
        let t0 = dynamics_gen::inverse_dynamics_physical(&q, &qd, &x, &g, &ip, g0);
        close("τ", &[t.as_slice()], &[t0.as_slice()]);
        let f = dynamics_gen::forward_dynamics_physical_prepared(&q, &qd, &x, &model, g0)
            .expect("a physical robot");
        let f0 = dynamics_gen::forward_dynamics_physical(&q, &qd, &x, &g, &ip, g0)
            .expect("a physical robot");
        close("forward dynamics", &[f.as_slice()], &[f0.as_slice()]);
    }
}

#[test]
fn preparing_names_the_first_bad_parameter_and_reports_overflow() {
    let (g, ip) = (Geometry::example(), InertialParams::example());
    let mut bad = g;
    bad.d4 = f64::NAN;
    assert!(matches!(
        PreparedModel::new(&bad, &ip),
        Err(DynamicsError::NonFiniteParameter { name: "d4", .. })
    ));
    let mut bad = ip;
    bad.i5.xy = f64::INFINITY;
    assert!(matches!(
        PreparedModel::new(&g, &bad),
        Err(DynamicsError::NonFiniteParameter { name: "i5.xy", .. })
    ));
    // Finite parameters whose products overflow: m·c² is a prepared value.
    let mut huge = g;
    huge.z_s4 = 1e200;
    assert!(matches!(
        PreparedModel::new(&huge, &ip),
        Err(DynamicsError::Overflow)
    ));
}

/// The comparison sees a prepared set that is not its robot's: m_t changed by 1e-6 alone,
/// its hoisted values left as they were, moves M and τ far beyond [`TOL`].
#[test]
fn a_prepared_set_of_another_robot_is_told_apart() {
    let (g, ip) = (Geometry::example(), InertialParams::example());
    let mut pp = raw::prepare_physical(&g, &ip);
    pp.m_t *= 1.0 + 1e-6;
    let (q, qd, qdd) = ([0.3, -0.7, 1.1, 0.4, -0.9, 0.2], [0.5; 6], [-1.0; 6]);
    let m = worst(
        &[&upper(&raw::mass_matrix_physical_prepared(&q, &pp))],
        &[&upper(&raw::mass_matrix_physical(&q, &g, &ip))],
    );
    let t = worst(
        &[&raw::inverse_dynamics_physical_prepared(&q, &qd, &qdd, &pp, 9.81).tau],
        &[&raw::inverse_dynamics_physical(&q, &qd, &qdd, &g, &ip, 9.81).tau],
    );
    assert!(m > 1e3 * TOL && t > 1e3 * TOL, "M {m:e}, τ {t:e}");
}

#[test]
fn prepared_forward_dynamics_checks_the_state_gravity_and_m() {
    let model =
        PreparedModel::new(&Geometry::example(), &InertialParams::example()).expect("finite");
    let q = Vector6::from([0.1, -0.4, 0.7, 0.2, -0.5, 0.3]);
    let zero = Vector6::zeros();
    let mut nan_qd = zero;
    nan_qd[3] = f64::NAN;
    assert!(matches!(
        dynamics_gen::forward_dynamics_physical_prepared(&q, &nan_qd, &zero, &model, 9.81),
        Err(DynamicsError::NonFiniteInput { joint: 4, .. })
    ));
    assert!(matches!(
        dynamics_gen::forward_dynamics_physical_prepared(&q, &zero, &zero, &model, f64::NAN),
        Err(DynamicsError::NonFiniteParameter { name: "g0", .. })
    ));
    // A negative mass is finite but not physical: M is not positive definite.
    let mut ip = InertialParams::example();
    ip.m_t = -50.0;
    ip.i_t.zz = -5.0;
    let negative = PreparedModel::new(&Geometry::example(), &ip).expect("finite");
    assert!(matches!(
        dynamics_gen::forward_dynamics_physical_prepared(&q, &zero, &zero, &negative, 9.81),
        Err(DynamicsError::MassMatrixNotPositiveDefinite)
    ));
}
