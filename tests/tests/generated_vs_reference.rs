//! The physics test: every generated output against the independent reference evaluator
//! (built from the kinematic model, not from the appendix) at 10,000 seeded random states
//! and physical parameter sets; relative error ≤ 1e-10 of the quantity's magnitude.

use dynamics_gen::{
    base_parameters, coriolis_matrix, link_kinematics, mass_matrix, mass_matrix_dot,
};
use dynamics_tests::base_fit::BaseFit;
use dynamics_tests::reference::{self, random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use nalgebra::{Matrix6, Vector6};
use std::f64::consts::{FRAC_PI_2, PI};

const STATES: usize = 10_000;
const TOL: f64 = 1e-10;

struct State {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    g: dynamics_gen::Geometry,
    ip: dynamics_gen::InertialParams,
}

fn states(seed: u64) -> impl Iterator<Item = State> {
    let mut rng = Rng::new(seed);
    (0..STATES).map(move |_| State {
        q: rng.angles(),
        qd: rng.vec6(-2.0, 2.0),
        qdd: rng.vec6(-5.0, 5.0),
        g: random_geometry(&mut rng),
        ip: random_inertials(&mut rng),
    })
}

/// max |a − b| / max(‖b‖∞, floor)
fn rel_err<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn mat(m: &Matrix6<f64>) -> [f64; 36] {
    std::array::from_fn(|k| m[(k / 6, k % 6)])
}

#[test]
fn mass_matrix_matches_the_reference() {
    let mut worst = 0.0f64;
    for s in states(1) {
        let p = base_parameters(&s.g, &s.ip);
        let m = mass_matrix(&s.q.into(), &p);
        let m_ref = reference::mass_matrix(&s.q, &s.g, &s.ip);
        let e = rel_err(&mat(&m), &mat(&m_ref));
        worst = worst.max(e);
        assert!(
            e <= TOL,
            "M differs from the reference by {e:e} at q = {:?}\n{m}\n{m_ref}",
            s.q
        );
    }
    eprintln!("M: worst relative error {worst:e}");
}

#[test]
fn link_kinematics_match_the_reference() {
    for s in states(2) {
        let k = link_kinematics(&s.q.into(), &s.qd.into(), &s.qdd.into(), &s.g);
        let r = reference::kinematics(&s.q, &s.qd, &s.qdd, &s.g);
        let check =
            |what: &str, i: usize, a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>| {
                let e = rel_err(&[a.x, a.y, a.z], &[b.x, b.y, b.z]);
                assert!(
                    e <= TOL,
                    "{what}{i} differs by {e:e} at q = {:?}, qd = {:?}: {a} vs {b}",
                    s.q,
                    s.qd
                );
            };
        for i in 0..6 {
            check("omega", i + 1, &k.omega[i], &r.omega[i]);
            check("eps", i + 1, &k.epsilon[i], &r.epsilon[i]);
            check("aS", i + 1, &k.a_com[i], &r.a_com[i]);
        }
        check("aST", 0, &k.a_tool, &r.a_tool);
    }
}

#[test]
fn coriolis_times_qd_is_the_reference_bias() {
    for s in states(3) {
        let p = base_parameters(&s.g, &s.ip);
        let qd = Vector6::from(s.qd);
        let c = coriolis_matrix(&s.q.into(), &qd, &p) * qd;
        let c_ref = reference::bias(&s.q, &s.qd, &s.g, &s.ip);
        let e = rel_err(&c.into(), &c_ref.into());
        assert!(
            e <= TOL,
            "C q̇ differs from the reference bias by {e:e} at q = {:?}",
            s.q
        );
    }
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    for s in states(4).take(STATES) {
        let p = base_parameters(&s.g, &s.ip);
        let (q, qd) = (Vector6::from(s.q), Vector6::from(s.qd));
        let n = mass_matrix_dot(&q, &qd, &p) - 2.0 * coriolis_matrix(&q, &qd, &p);
        let scale = mass_matrix_dot(&q, &qd, &p).amax().max(1e-300);
        let asym = (n + n.transpose()).amax() / scale;
        assert!(asym <= TOL, "Ṁ − 2C is not skew: ‖N + Nᵀ‖ / ‖Ṁ‖ = {asym:e}");
    }
}

/// Ṁ from symbolic differentiation equals the finite difference of M along q̇.
#[test]
fn symbolic_mdot_matches_finite_differences_of_m() {
    for s in states(5).take(2000) {
        let p = base_parameters(&s.g, &s.ip);
        let (q, qd) = (Vector6::from(s.q), Vector6::from(s.qd));
        let h = 1e-5;
        let fd = (mass_matrix(&(q + qd * h), &p) - mass_matrix(&(q - qd * h), &p)) / (2.0 * h);
        let sym = mass_matrix_dot(&q, &qd, &p);
        let e = rel_err(&mat(&fd), &mat(&sym));
        assert!(
            e <= 1e-7,
            "Ṁ differs from the finite difference of M by {e:e}"
        );
    }
}

/// Every base parameter of the generated `base_parameters` against the physics (its
/// agreement with the spec's corrected definitions is `generated_vs_interpreter`'s
/// `base_parameters_match_the_interpreter`).
///
/// - The 45 that some entry of M isolates: every value that an entry of the reference's M
///   implies ([`BaseFit`]: a least-squares fit of each entry over the functions of q that
///   multiply each p_k in the corrected M) equals the generated one.
/// - p2, p9, p26 act only inside p4, and p10, p39 nowhere in M, so M cannot isolate them;
///   each is a moment of inertia of the model, computed here from the reference's poses
///   and velocities and the inertia tensors, never from a definition in the spec:
///   p26 = a1² Σ_{2…T} m, p2 = a2² Σ_{3…T} m are the masses beyond joint 2 (or 3) at the
///   distance of frame 2's origin from frame 1's (frame 3's from frame 2's); p9 = a3² Σ_{4…T} m
///   and p39 = d4² Σ_{4…T} m are those beyond joint 4 at the wrist centre's offset along
///   x3 and along y3 from frame 3's origin; p10 = I5xx + I4zz + I6yy + ITyy is the COM
///   moment of inertia of links 4–6 and the tool about axis 4, Σ ωᵀ I ω for q̇ = e4, at a
///   configuration where axis 4 is x5 and y6 (found here from the reference's angular
///   velocities). There p35 = p10 + (the parallel-axis terms of link 6 and the tool), so
///   p10 is the rotational part of M44's constant.
#[test]
fn base_parameters_match_the_physics() {
    let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let fit = BaseFit::new(&spec);
    let index = |name: &str| {
        dynamics_gen::BaseParams::NAMES
            .iter()
            .position(|n| *n == name)
            .expect("a base parameter")
    };
    let inside = ["p2", "p9", "p26", "p10", "p39"].map(index);
    for k in 0..dynamics_gen::BaseParams::LEN {
        assert_eq!(
            fit.isolated(k),
            !inside.contains(&k),
            "{} isolated by M",
            dynamics_gen::BaseParams::NAMES[k]
        );
    }
    let axis4 = axis4_configuration();
    for s in states(8).take(200) {
        let p = dynamics_gen::raw::base_parameters(&s.g, &s.ip).to_array();
        let (estimates, scale) = fit.estimates(&s.g, &s.ip);
        for (k, values) in estimates.iter().enumerate() {
            for e in values {
                let err = (p[k] - e.value).abs() / scale;
                assert!(
                    err <= TOL,
                    "{} = {:e}, the reference's M{}{} implies {:e} (relative to ‖M‖ {err:e})",
                    dynamics_gen::BaseParams::NAMES[k],
                    p[k],
                    e.entry.0 + 1,
                    e.entry.1 + 1,
                    e.value
                );
            }
        }
        for (name, want) in unisolated_by_physics(&s, &axis4) {
            let got = p[index(name)];
            let err = (got - want).abs() / scale;
            assert!(
                err <= TOL,
                "{name} = {got:e}, the physics gives {want:e} (relative to ‖M‖ {err:e})"
            );
        }
    }
}

/// A configuration where the direction of axis 4 is ±x5 in frame 5 and ±y6 in frame 6,
/// searched among quarter turns of q5 and q6 with the reference's angular velocities.
fn axis4_configuration() -> [f64; 6] {
    let g = random_geometry(&mut dynamics_tests::rng::Rng::new(9));
    let quarter = [0.0, FRAC_PI_2, PI, -FRAC_PI_2];
    let mut e4 = [0.0; 6];
    e4[3] = 1.0;
    for q5 in quarter {
        for q6 in quarter {
            let q = [0.3, -0.4, 0.7, 1.1, q5, q6];
            let k = reference::kinematics(&q, &e4, &[0.0; 6], &g);
            let along =
                |w: &nalgebra::Vector3<f64>, axis: usize| (w[axis].abs() - 1.0).abs() < 1e-12;
            if along(&k.omega[4], 0) && along(&k.omega[5], 1) {
                return q;
            }
        }
    }
    panic!("no quarter-turn configuration has axis 4 along x5 and y6");
}

/// p2, p9, p26, p39 and p10 from the reference's poses, velocities and the inertia tensors.
fn unisolated_by_physics(s: &State, axis4: &[f64; 6]) -> [(&'static str, f64); 5] {
    let ip = &s.ip;
    let poses = reference::poses(&s.q, &s.g);
    let (o, rot) = (poses.origin, poses.rot);
    let beyond = |from: usize| -> f64 {
        [ip.m1, ip.m2, ip.m3, ip.m4, ip.m5, ip.m6, ip.m_t][from - 1..]
            .iter()
            .sum()
    };
    // The wrist centre (frame 4's origin) in frame 3, relative to frame 3's origin.
    let wrist = rot[2].transpose() * (o[3] - o[2]);
    let mut e4 = [0.0; 6];
    e4[3] = 1.0;
    let k = reference::kinematics(axis4, &e4, &[0.0; 6], &s.g);
    let tensors = [ip.i4, ip.i5, ip.i6, ip.i_t];
    let omegas = [k.omega[3], k.omega[4], k.omega[5], k.omega[5]];
    let rotational: f64 = tensors
        .iter()
        .zip(omegas)
        .map(|(t, w)| w.dot(&(t.to_matrix() * w)))
        .sum();
    [
        ("p26", beyond(2) * (o[1] - o[0]).norm_squared()),
        ("p2", beyond(3) * (o[2] - o[1]).norm_squared()),
        ("p9", beyond(4) * wrist.x * wrist.x),
        ("p39", beyond(4) * wrist.y * wrist.y),
        ("p10", rotational),
    ]
}

/// Step of the finite differences of the reference's M, in radians.
///
/// Chosen by a sweep over 300 seeded states (worst relative error of the entries of C
/// against the generated C): the central difference (M(q + h) − M(q − h)) / 2h is best at
/// h = 1e-5 with 2.3e-10 (truncation ~h², rounding ~ε/h balance there), too coarse a
/// check; the fourth-order difference (M(q − 2h) − M(q + 2h) + 8 (M(q + h) − M(q − h))) / 12h
/// gives 2.5e-12 at h = 1e-3, 2.1e-11 at 3e-4, 4.0e-11 at 1e-4, 3.3e-10 at 1e-5 (rounding
/// dominates below 1e-3), so it is used with h = 1e-3.
const FD_STEP: f64 = 1e-3;
/// The tolerance of the entries of C relative to ‖C‖∞: eight times the worst error over
/// this test's 1000 states (1.2e-11), and far below any error of a term of C.
const FD_TOL: f64 = 1e-10;

/// ∂M/∂q_k of the reference's M (from the kinematic model) by fourth-order central
/// differences, k = 1…6.
fn reference_dm(s: &State) -> [Matrix6<f64>; 6] {
    std::array::from_fn(|k| {
        let at = |d: f64| {
            let mut q = s.q;
            q[k] += d;
            reference::mass_matrix(&q, &s.g, &s.ip)
        };
        let h = FD_STEP;
        (at(-2.0 * h) - at(2.0 * h) + (at(h) - at(-h)) * 8.0) / (12.0 * h)
    })
}

/// C entry by entry: each of the 36 entries of the generated C (from the generated base
/// parameters) equals the Christoffel C of the reference's M,
/// C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k, with ∂M/∂q from finite
/// differences of the reference (see [`FD_STEP`]). C q̇ and the skew symmetry of Ṁ − 2C
/// leave room for a wrong C: adding any skew N with N q̇ = 0 (for example the cross-product
/// matrix of (q̇1, q̇2, q̇3) in the top left corner) changes neither; this test sees it.
#[test]
fn coriolis_entries_are_the_christoffel_symbols_of_the_reference_m() {
    let mut worst = 0.0f64;
    for s in states(7).take(1000) {
        let p = dynamics_gen::raw::base_parameters(&s.g, &s.ip);
        let c = dynamics_gen::raw::coriolis_matrix(&s.q, &s.qd, &p);
        let got = [
            [c.c11, c.c12, c.c13, c.c14, c.c15, c.c16],
            [c.c21, c.c22, c.c23, c.c24, c.c25, c.c26],
            [c.c31, c.c32, c.c33, c.c34, c.c35, c.c36],
            [c.c41, c.c42, c.c43, c.c44, c.c45, c.c46],
            [c.c51, c.c52, c.c53, c.c54, c.c55, c.c56],
            [c.c61, c.c62, c.c63, c.c64, c.c65, c.c66],
        ];
        let dm = reference_dm(&s);
        let want = Matrix6::from_fn(|i, j| {
            (0..6)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * s.qd[k])
                .sum::<f64>()
        });
        let scale = want.amax().max(1e-300);
        for (i, row) in got.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let e = (v - want[(i, j)]).abs() / scale;
                worst = worst.max(e);
                assert!(
                    e <= FD_TOL,
                    "C{}{} = {v:e}, the Christoffel symbol of the reference's M gives {:e} \
                     (relative error {e:e}) at q = {:?}, qd = {:?}",
                    i + 1,
                    j + 1,
                    want[(i, j)],
                    s.q,
                    s.qd
                );
            }
        }
    }
    eprintln!("C entry by entry: worst relative error {worst:e}");
}

/// The tolerance is tight enough to see an error: a perturbed inertia changes M by more.
#[test]
fn the_comparison_can_fail() {
    let s = states(6).next().expect("one state");
    let p = base_parameters(&s.g, &s.ip);
    let mut ip = s.ip;
    ip.i_t.yz += 1e-6;
    let m = mass_matrix(&s.q.into(), &p);
    let m_ref = reference::mass_matrix(&s.q, &s.g, &ip);
    assert!(rel_err(&mat(&m), &mat(&m_ref)) > TOL);
}
