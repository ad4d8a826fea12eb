//! The accuracy of the `f32` path (`Real for f32`, for embedded controllers): the largest
//! relative error of each generated function in `f32` against the same function in `f64`,
//! over 10,000 seeded states with the example robot's parameters, asserted against the
//! bounds stated in README.md ("Single precision and no_std"): every generic generated
//! function of one state (the vectorised derivatives run on `F64x4` only).
//!
//! The error of one call is normwise: the largest |f32 − f64| over the outputs of the
//! function, divided by the largest |f64| output of that call (single entries near zero
//! have no useful relative error). The f32 call gets the state rounded to f32, as a
//! controller holding its state in f32 would; the f64 call the state itself.

use dynamics_gen::{DynamicParams, Geometry, InertialParams, raw};
use dynamics_tests::rng::Rng;

const STATES: usize = 10_000;

/// The bounds README.md states, per function: about three times the largest error
/// measured (M 3.4e-7, C 4.7e-6, Ṁ 7.3e-6, G 2.2e-6, τ 2.2e-6, bias 2.5e-6, τ from physical
/// parameters 3.9e-6, Y 6.5e-7, kinematics 4.2e-7, M physical 3.1e-7, M⁻¹ 3.5e-7, q̈ 4.8e-6
/// and physical 4.7e-6, ∂τ 2.5e-6 and physical 2.0e-6, ∂q̈ physical 1.5e-6; forward
/// dynamics at τ of the sampled motion), so that another seed does not fail them. f32's ε is 1.2e-7; most of the error is that of the state rounded to f32 (an
/// angle near π moves by 1.2e-7 rad), amplified by the function's condition.
const BOUNDS: [(&str, f64); 16] = [
    ("mass_matrix", 1e-6),
    ("coriolis_matrix", 2e-5),
    ("mass_matrix_dot", 2e-5),
    ("gravity_torques", 1e-5),
    ("inverse_dynamics", 1e-5),
    ("bias_forces", 1e-5),
    ("inverse_dynamics_physical", 1e-5),
    ("regressor", 2e-6),
    ("link_kinematics", 2e-6),
    ("mass_matrix_physical", 1e-6),
    ("mass_matrix_inverse", 2e-6),
    ("forward_dynamics", 2e-5),
    ("forward_dynamics_physical", 2e-5),
    ("inverse_dynamics_derivatives", 1e-5),
    ("inverse_dynamics_derivatives_physical", 1e-5),
    ("forward_dynamics_derivatives_physical", 5e-6),
];

fn err(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

fn upper<T: Copy + Into<f64>>(m: &raw::MassMatrixUpper<T>) -> Vec<f64> {
    [
        m.m11, m.m12, m.m13, m.m14, m.m15, m.m16, m.m22, m.m23, m.m24, m.m25, m.m26, m.m33, m.m34,
        m.m35, m.m36, m.m44, m.m45, m.m46, m.m55, m.m56, m.m66,
    ]
    .map(Into::into)
    .to_vec()
}

fn inverse<T: Copy + Into<f64>>(m: &raw::MassMatrixInverse<T>) -> Vec<f64> {
    [
        m.minv11, m.minv12, m.minv13, m.minv14, m.minv15, m.minv16, m.minv22, m.minv23, m.minv24,
        m.minv25, m.minv26, m.minv33, m.minv34, m.minv35, m.minv36, m.minv44, m.minv45, m.minv46,
        m.minv55, m.minv56, m.minv66,
    ]
    .map(Into::into)
    .to_vec()
}

/// Two 6 × 6 Jacobians (by q, then by q̇) as one array.
fn by_q_and_qd<T: Copy + Into<f64>>(by_q: &[T; 36], by_qd: &[T; 36]) -> Vec<f64> {
    by_q.iter().chain(by_qd).map(|&x| x.into()).collect()
}

/// ∂τ/∂q and ∂τ/∂q̇ as one array.
fn torque_derivatives<T: Copy + Into<f64>>(d: &raw::InverseDynamicsDerivatives<T>) -> Vec<f64> {
    by_q_and_qd(&d.dtau_dq, &d.dtau_dqd)
}

/// ∂q̈/∂q and ∂q̈/∂q̇ as one array (q̈ and M⁻¹ are compared as the functions above do).
fn acceleration_derivatives<T: Copy + Into<f64>>(
    d: &raw::ForwardDynamicsDerivativesPhysical<T>,
) -> Vec<f64> {
    by_q_and_qd(&d.dqdd_dq, &d.dqdd_dqd)
}

fn coriolis<T: Copy + Into<f64>>(c: &raw::CoriolisMatrix<T>) -> Vec<f64> {
    [
        c.c11, c.c12, c.c13, c.c14, c.c15, c.c16, c.c21, c.c22, c.c23, c.c24, c.c25, c.c26, c.c31,
        c.c32, c.c33, c.c34, c.c35, c.c36, c.c41, c.c42, c.c43, c.c44, c.c45, c.c46, c.c51, c.c52,
        c.c53, c.c54, c.c55, c.c56, c.c61, c.c62, c.c63, c.c64, c.c65, c.c66,
    ]
    .map(Into::into)
    .to_vec()
}

fn six<T: Copy + Into<f64>>(v: &[T; 6]) -> Vec<f64> {
    v.map(Into::into).to_vec()
}

fn gravity<T: Copy + Into<f64>>(g: &raw::GravityTorques<T>) -> Vec<f64> {
    six(&[g.g1, g.g2, g.g3, g.g4, g.g5, g.g6])
}

fn regressor<T: Copy + Into<f64>>(y: &raw::Regressor<T>) -> Vec<f64> {
    [y.y1, y.y2, y.y3, y.y4, y.y5, y.y6]
        .iter()
        .flatten()
        .map(|&x| x.into())
        .collect()
}

fn kinematics<T: Copy + Into<f64>>(k: &raw::KinematicsValues<T>) -> Vec<f64> {
    [
        k.omega1, k.omega2, k.omega3, k.omega4, k.omega5, k.omega6, k.eps1, k.eps2, k.eps3, k.eps4,
        k.eps5, k.eps6, k.a_s1, k.a_s2, k.a_s3, k.a_s4, k.a_s5, k.a_s6, k.a_st,
    ]
    .iter()
    .flatten()
    .map(|&x| x.into())
    .collect()
}

/// The largest error of each function of [`BOUNDS`] over the states, in that order.
fn worst_errors() -> Vec<f64> {
    let p = DynamicParams::example();
    let (b, g, g0) = (&p.base, &p.gravity, p.g0);
    let (geo, ip) = (Geometry::example(), InertialParams::example());
    let mut rng = Rng::new(0xf32_0009);
    let mut worst = vec![0.0f64; BOUNDS.len()];
    for _ in 0..STATES {
        let q = rng.angles();
        let qd = rng.vec6(-3.0, 3.0);
        let qdd = rng.vec6(-10.0, 10.0);
        let f = |x: [f64; 6]| x.map(|v| v as f32);
        let (q32, qd32, qdd32) = (f(q), f(qd), f(qdd));
        // Forward dynamics at the torques of that motion, so that its q̈ is the sampled one.
        let tau = raw::inverse_dynamics_physical(&q, &qd, &qdd, &geo, &ip, g0).tau;
        let tau32 = f(tau);
        let errs = [
            err(
                &upper(&raw::mass_matrix_upper(&q32, b)),
                &upper(&raw::mass_matrix_upper(&q, b)),
            ),
            err(
                &coriolis(&raw::coriolis_matrix(&q32, &qd32, b)),
                &coriolis(&raw::coriolis_matrix(&q, &qd, b)),
            ),
            err(
                &upper(&raw::mass_matrix_dot(&q32, &qd32, b)),
                &upper(&raw::mass_matrix_dot(&q, &qd, b)),
            ),
            err(
                &gravity(&raw::gravity_torques(&q32, g, g0)),
                &gravity(&raw::gravity_torques(&q, g, g0)),
            ),
            err(
                &six(&raw::inverse_dynamics(&q32, &qd32, &qdd32, b, g, g0).tau),
                &six(&raw::inverse_dynamics(&q, &qd, &qdd, b, g, g0).tau),
            ),
            err(
                &six(&raw::bias_forces(&q32, &qd32, b, g, g0).bias),
                &six(&raw::bias_forces(&q, &qd, b, g, g0).bias),
            ),
            err(
                &six(&raw::inverse_dynamics_physical(&q32, &qd32, &qdd32, &geo, &ip, g0).tau),
                &six(&raw::inverse_dynamics_physical(&q, &qd, &qdd, &geo, &ip, g0).tau),
            ),
            err(
                &regressor(&raw::regressor(&q32, &qd32, &qdd32, g0)),
                &regressor(&raw::regressor(&q, &qd, &qdd, g0)),
            ),
            err(
                &kinematics(&raw::link_kinematics(&q32, &qd32, &qdd32, &geo)),
                &kinematics(&raw::link_kinematics(&q, &qd, &qdd, &geo)),
            ),
            err(
                &upper(&raw::mass_matrix_physical(&q32, &geo, &ip)),
                &upper(&raw::mass_matrix_physical(&q, &geo, &ip)),
            ),
            err(
                &inverse(&raw::mass_matrix_inverse(&q32, b)),
                &inverse(&raw::mass_matrix_inverse(&q, b)),
            ),
            err(
                &six(&raw::forward_dynamics(&q32, &qd32, &tau32, b, g, g0).qdd),
                &six(&raw::forward_dynamics(&q, &qd, &tau, b, g, g0).qdd),
            ),
            err(
                &six(&raw::forward_dynamics_physical(&q32, &qd32, &tau32, &geo, &ip, g0).qdd),
                &six(&raw::forward_dynamics_physical(&q, &qd, &tau, &geo, &ip, g0).qdd),
            ),
            err(
                &torque_derivatives(&raw::inverse_dynamics_derivatives(
                    &q32, &qd32, &qdd32, b, g, g0,
                )),
                &torque_derivatives(&raw::inverse_dynamics_derivatives(&q, &qd, &qdd, b, g, g0)),
            ),
            err(
                &torque_derivatives(&raw::inverse_dynamics_derivatives_physical(
                    &q32, &qd32, &qdd32, &geo, &ip, g0,
                )),
                &torque_derivatives(&raw::inverse_dynamics_derivatives_physical(
                    &q, &qd, &qdd, &geo, &ip, g0,
                )),
            ),
            err(
                &acceleration_derivatives(&raw::forward_dynamics_derivatives_physical(
                    &q32, &qd32, &tau32, &geo, &ip, g0,
                )),
                &acceleration_derivatives(&raw::forward_dynamics_derivatives_physical(
                    &q, &qd, &tau, &geo, &ip, g0,
                )),
            ),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
    }
    worst
}

#[test]
fn f32_is_within_the_stated_bounds_of_f64() {
    let worst = worst_errors();
    println!("| function | max relative error of f32 | bound |");
    for ((name, bound), w) in BOUNDS.iter().zip(&worst) {
        println!("| {name} | {w:.1e} | {bound:.0e} |");
    }
    for ((name, bound), w) in BOUNDS.iter().zip(&worst) {
        assert!(w <= bound, "{name}: {w:e} > {bound:e}");
        // The f32 path really runs in f32: an error far below f32's ε would mean f64.
        assert!(*w > 1e-8, "{name}: {w:e} is not an f32 error");
    }
}
