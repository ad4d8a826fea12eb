//! Every output of every generic generated function, evaluated on four states at once
//! (`F64x4`), is bit-identical lane by lane to the same function on each state alone.
//!
//! Bit-identical, not merely close: the lanes run the same operations in the same order as
//! the scalar path. `Real::fma` is fused on both paths where the target has FMA (`f64`
//! through `mul_add`, `F64x4` through `wide`'s `_mm256_fmadd_pd`, both behind the same
//! `cfg(target_feature = "fma")`) and unfused on both where it has none, and the scalar
//! sin/cos go through the same four-lane kernel as the vector ones. So there is no FMA
//! difference to allow for, with or without `-C target-cpu=native`; a tolerance here would
//! hide a lane mix-up whose error is below it.
//!
//! Each output struct is destructured without `..`, so an output added to a generated
//! function that this test does not compare is a compile error here.

use dynamics_gen::{DynamicParams, F64x4, raw};
use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;

/// The scalars of an output field, in order: one for a scalar, all for an array.
trait Flat {
    type S;
    fn flat(&self, out: &mut Vec<Self::S>);
}

impl Flat for f64 {
    type S = f64;
    fn flat(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
}

impl Flat for F64x4 {
    type S = F64x4;
    fn flat(&self, out: &mut Vec<F64x4>) {
        out.push(*self);
    }
}

impl<X: Flat, const N: usize> Flat for [X; N] {
    type S = X::S;
    fn flat(&self, out: &mut Vec<X::S>) {
        for x in self {
            x.flat(out);
        }
    }
}

/// All outputs of a generated struct, by an exhaustive destructuring pattern.
macro_rules! outputs {
    ($v:expr, $S:ident { $($f:ident),* $(,)? }) => {{
        let raw::$S { $($f),* } = $v;
        let mut out = Vec::new();
        $( $f.flat(&mut out); )*
        out
    }};
}

/// The 21 entries of an upper triangle (M and Ṁ).
fn upper<T: Flat<S = T>>(m: raw::MassMatrixUpper<T>) -> Vec<T> {
    outputs!(
        m,
        MassMatrixUpper {
            m11,
            m12,
            m13,
            m14,
            m15,
            m16,
            m22,
            m23,
            m24,
            m25,
            m26,
            m33,
            m34,
            m35,
            m36,
            m44,
            m45,
            m46,
            m55,
            m56,
            m66
        }
    )
}

/// Every output of every generic generated function at one state (of either scalar type).
fn all_outputs<T: dynamics_gen::Real + Flat<S = T>>(
    q: &[T; 6],
    qd: &[T; 6],
    qdd: &[T; 6],
    params: &DynamicParams,
    g: &dynamics_gen::Geometry,
    ip: &dynamics_gen::InertialParams,
) -> Vec<(&'static str, Vec<T>)> {
    let (p, pg, g0) = (&params.base, &params.gravity, params.g0);
    let pp = &raw::prepare_physical(g, ip);
    vec![
        (
            "mass_matrix_physical_prepared",
            upper(raw::mass_matrix_physical_prepared(q, pp)),
        ),
        (
            "inverse_dynamics_physical_prepared",
            outputs!(
                raw::inverse_dynamics_physical_prepared(q, qd, qdd, pp, g0),
                InverseDynamics { tau }
            ),
        ),
        (
            "forward_dynamics_physical_prepared",
            outputs!(
                raw::forward_dynamics_physical_prepared(q, qd, qdd, pp, g0),
                ForwardDynamics { qdd, d }
            ),
        ),
        ("mass_matrix_upper", upper(raw::mass_matrix_upper(q, p))),
        ("mass_matrix_dot", upper(raw::mass_matrix_dot(q, qd, p))),
        (
            "coriolis_matrix",
            outputs!(
                raw::coriolis_matrix(q, qd, p),
                CoriolisMatrix {
                    c11,
                    c12,
                    c13,
                    c14,
                    c15,
                    c16,
                    c21,
                    c22,
                    c23,
                    c24,
                    c25,
                    c26,
                    c31,
                    c32,
                    c33,
                    c34,
                    c35,
                    c36,
                    c41,
                    c42,
                    c43,
                    c44,
                    c45,
                    c46,
                    c51,
                    c52,
                    c53,
                    c54,
                    c55,
                    c56,
                    c61,
                    c62,
                    c63,
                    c64,
                    c65,
                    c66
                }
            ),
        ),
        (
            "gravity_torques",
            outputs!(
                raw::gravity_torques(q, pg, g0),
                GravityTorques {
                    g1,
                    g2,
                    g3,
                    g4,
                    g5,
                    g6
                }
            ),
        ),
        (
            "bias_forces",
            outputs!(raw::bias_forces(q, qd, p, pg, g0), BiasForces { bias }),
        ),
        (
            "inverse_dynamics",
            outputs!(
                raw::inverse_dynamics(q, qd, qdd, p, pg, g0),
                InverseDynamics { tau }
            ),
        ),
        (
            "inverse_dynamics_derivatives",
            outputs!(
                raw::inverse_dynamics_derivatives(q, qd, qdd, p, pg, g0),
                InverseDynamicsDerivatives { dtau_dq, dtau_dqd }
            ),
        ),
        (
            "inverse_dynamics_derivatives_physical",
            outputs!(
                raw::inverse_dynamics_derivatives_physical(q, qd, qdd, g, ip, g0),
                InverseDynamicsDerivatives { dtau_dq, dtau_dqd }
            ),
        ),
        (
            // q̈'s values serve as the torques.
            "forward_dynamics_derivatives_physical",
            outputs!(
                raw::forward_dynamics_derivatives_physical(q, qd, qdd, g, ip, g0),
                ForwardDynamicsDerivativesPhysical {
                    qdd,
                    dqdd_dq,
                    dqdd_dqd,
                    minv,
                    d
                }
            ),
        ),
        (
            "link_kinematics",
            outputs!(
                raw::link_kinematics(q, qd, qdd, g),
                KinematicsValues {
                    omega1,
                    omega2,
                    omega3,
                    omega4,
                    omega5,
                    omega6,
                    eps1,
                    eps2,
                    eps3,
                    eps4,
                    eps5,
                    eps6,
                    a_s1,
                    a_s2,
                    a_s3,
                    a_s4,
                    a_s5,
                    a_s6,
                    a_st
                }
            ),
        ),
        (
            // q̈'s values serve as the torques.
            "forward_dynamics",
            outputs!(
                raw::forward_dynamics(q, qd, qdd, p, pg, g0),
                ForwardDynamics { qdd, d }
            ),
        ),
        (
            "forward_dynamics_physical",
            outputs!(
                raw::forward_dynamics_physical(q, qd, qdd, g, ip, g0),
                ForwardDynamics { qdd, d }
            ),
        ),
        (
            "mass_matrix_inverse",
            outputs!(
                raw::mass_matrix_inverse(q, p),
                MassMatrixInverse {
                    minv11,
                    minv12,
                    minv13,
                    minv14,
                    minv15,
                    minv16,
                    minv22,
                    minv23,
                    minv24,
                    minv25,
                    minv26,
                    minv33,
                    minv34,
                    minv35,
                    minv36,
                    minv44,
                    minv45,
                    minv46,
                    minv55,
                    minv56,
                    minv66,
                    d
                }
            ),
        ),
        (
            "regressor",
            outputs!(
                raw::regressor(q, qd, qdd, g0),
                Regressor {
                    y1,
                    y2,
                    y3,
                    y4,
                    y5,
                    y6
                }
            ),
        ),
    ]
}

#[test]
fn every_output_of_four_lanes_is_bit_identical_to_four_scalar_calls() {
    let mut rng = Rng::new(77);
    let mut compared = 0usize;
    for batch in 0..300 {
        let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
        let params = DynamicParams::from_physical(&g, &ip).with_gravity(rng.uniform(0.0, 12.0));
        let mut states: [([f64; 6], [f64; 6], [f64; 6]); 4] =
            std::array::from_fn(|_| (rng.angles(), rng.vec6(-2.0, 2.0), rng.vec6(-5.0, 5.0)));
        // Now and then one lane beyond the fast trigonometry's range: the four-lane path
        // then takes the scalar one for the sines and cosines, which must not disturb the
        // other lanes.
        if batch % 25 == 0 {
            states[batch / 25 % 4].0[batch / 100 % 6] = 2.5e5;
        }
        let q = F64x4::from_states(&states.map(|s| s.0));
        let qd = F64x4::from_states(&states.map(|s| s.1));
        let qdd = F64x4::from_states(&states.map(|s| s.2));
        let four = all_outputs(&q, &qd, &qdd, &params, &g, &ip);
        for (lane, (sq, sqd, sqdd)) in states.iter().enumerate() {
            let one = all_outputs(sq, sqd, sqdd, &params, &g, &ip);
            assert_eq!(one.len(), four.len());
            for ((name, v4), (_, v1)) in four.iter().zip(&one) {
                assert_eq!(v4.len(), v1.len(), "{name}: number of outputs");
                for (i, (a, b)) in v4.iter().zip(v1).enumerate() {
                    let a = a.to_array()[lane];
                    assert!(
                        a.to_bits() == b.to_bits(),
                        "{name} output {i}, lane {lane}: four lanes give {a:e}, one state {b:e}"
                    );
                    compared += 1;
                }
            }
        }
    }
    // Outputs per state, in the order above: the prepared M, τ, q̈ (with its pivots), then
    // M, Ṁ, C, G, bias, τ, ∂τ, ∂τ physical, ∂q̈ physical (q̈, ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹, pivots),
    // link kinematics, forward dynamics and q̈ physical (q̈ and pivots each), M⁻¹ with its
    // pivots, and the regressor's six rows; four states per batch.
    #[rustfmt::skip]
    let outputs: [usize; 17] = [
        21, 6, 12, 21, 21, 36, 6, 6, 6, 72, 72, 6 + 72 + 21 + 6, 57, 12, 12, 27, 6 * 57,
    ];
    assert_eq!(compared, 300 * 4 * outputs.iter().sum::<usize>());
}
