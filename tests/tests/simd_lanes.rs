//! The generated functions on four states at once (`F64x4`) give, lane by lane, what they
//! give on each state alone.

use dynamics_gen::{DynamicParams, F64x4, raw};
use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-13 * scale.max(1e-300)
}

#[test]
fn four_lanes_equal_four_scalar_calls() {
    let mut rng = Rng::new(77);
    for _ in 0..500 {
        let (g, ip) = (random_geometry(&mut rng), random_inertials(&mut rng));
        let params = DynamicParams::from_physical(&g, &ip);
        let states: [([f64; 6], [f64; 6], [f64; 6]); 4] =
            std::array::from_fn(|_| (rng.angles(), rng.vec6(-2.0, 2.0), rng.vec6(-5.0, 5.0)));
        let q = F64x4::from_states(&states.map(|s| s.0));
        let qd = F64x4::from_states(&states.map(|s| s.1));
        let qdd = F64x4::from_states(&states.map(|s| s.2));
        let tau4 = raw::inverse_dynamics(&q, &qd, &qdd, &params.base, &params.gravity, params.g0);
        let m4 = raw::mass_matrix_upper(&q, &params.base);
        let c4 = raw::coriolis_matrix(&q, &qd, &params.base);
        let k4 = raw::link_kinematics(&q, &qd, &qdd, &g);
        for (lane, (sq, sqd, sqdd)) in states.iter().enumerate() {
            let tau =
                raw::inverse_dynamics(sq, sqd, sqdd, &params.base, &params.gravity, params.g0);
            let scale = tau.tau.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for k in 0..6 {
                assert!(
                    close(tau4.tau[k].to_array()[lane], tau.tau[k], scale),
                    "τ{k} lane {lane}"
                );
            }
            let m = raw::mass_matrix_upper(sq, &params.base);
            assert!(
                close(m4.m13.to_array()[lane], m.m13, m.m11.abs().max(m.m22.abs())),
                "M13 lane {lane}"
            );
            let c = raw::coriolis_matrix(sq, sqd, &params.base);
            assert!(
                close(
                    c4.c26.to_array()[lane],
                    c.c26,
                    c.c26.abs().max(c.c11.abs()).max(1.0)
                ),
                "C26 lane {lane}"
            );
            let k = raw::link_kinematics(sq, sqd, sqdd, &g);
            for a in 0..3 {
                let s = k.a_st.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(
                    close(k4.a_st[a].to_array()[lane], k.a_st[a], s),
                    "a_ST lane {lane}"
                );
            }
        }
    }
}
