//! The physics test: every generated output against the independent reference evaluator
//! (built from the kinematic model, not from the appendix) at 10,000 seeded random states
//! and physical parameter sets; relative error ≤ 1e-10 of the quantity's magnitude.

use dynamics_gen::{
    base_parameters, coriolis_matrix, link_kinematics, mass_matrix, mass_matrix_dot,
};
use dynamics_tests::reference::{self, random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use nalgebra::{Matrix6, Vector6};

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
