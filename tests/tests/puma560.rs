//! The PUMA 560 generated from its model table alone (`dynamics-spec/robots/puma560.eqs`)
//! against an independent numeric Newton–Euler over its standard DH table
//! (`dynamics_tests::dh_reference`), with the published parameters and with random ones;
//! and M symmetric positive definite, τ at rest equal to G (two separate derivations).

use dynamics_gen::puma560::Parameters;
use dynamics_gen::puma560::gravity::gravity_torques;
use dynamics_gen::puma560::inverse_dynamics::inverse_dynamics;
use dynamics_gen::puma560::mass_matrix::{MassMatrix, mass_matrix};
use dynamics_tests::dh_reference::{self, DhLink, PUMA560_GRAVITY};
use dynamics_tests::rng::Rng;

const STATES: usize = 1000;
const TOLERANCE: f64 = 1e-10;

/// The generated code's parameters for a DH table: each declared name (`a2`, `d4`, `m3`,
/// `rx2`, `ixy5`, …) is a quantity of link i, i its last digit.
fn parameters(links: &[DhLink; 6]) -> Parameters {
    let values = Parameters::NAMES.map(|name| {
        let (quantity, index) = name.split_at(name.len() - 1);
        let i: usize = index.parse().expect("a link number");
        let l = &links[i - 1];
        let axis = |c: char| "xyz".find(c).expect("an axis");
        match quantity {
            "a" => l.a,
            "d" => l.d,
            "m" => l.mass,
            _ if quantity.len() == 2 && quantity.starts_with('r') => {
                l.com[axis(quantity.chars().nth(1).expect("axis"))]
            }
            _ if quantity.len() == 3 && quantity.starts_with('i') => {
                let mut c = quantity.chars().skip(1).map(axis);
                let (r, s) = (c.next().expect("row"), c.next().expect("column"));
                l.inertia[r][s]
            }
            _ => panic!("no DH quantity for the parameter `{name}`"),
        }
    });
    Parameters::from_array(values)
}

fn rows(m: &MassMatrix) -> [[f64; 6]; 6] {
    [m.m1, m.m2, m.m3, m.m4, m.m5, m.m6]
}

/// The largest error of `got` against `want`, relative to the largest entry of `want`.
fn relative_error(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(1e-300f64, |a, w| a.max(w.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / scale)
        .fold(0.0, f64::max)
}

/// Compares τ, M and G of the generated code with the reference over seeded states;
/// returns the worst relative error.
fn compare(links: &[DhLink; 6], rng: &mut Rng, what: &str) -> f64 {
    let prm = parameters(links);
    let gravity = [0.0, 0.0, -PUMA560_GRAVITY];
    let mut worst = 0.0f64;
    let (q, qd, qdd) = (
        rng.vec6(-3.2, 3.2),
        rng.vec6(-2.0, 2.0),
        rng.vec6(-5.0, 5.0),
    );
    let tau = inverse_dynamics(&q, &qd, &qdd, &prm, PUMA560_GRAVITY).tau;
    let tau_ref = dh_reference::inverse_dynamics(links, &q, &qd, &qdd, gravity);
    let m: Vec<f64> = rows(&mass_matrix(&q, &prm)).concat();
    let m_ref: Vec<f64> = dh_reference::mass_matrix(links, &q).concat();
    let g = gravity_torques(&q, &prm, PUMA560_GRAVITY).g;
    let g_ref = dh_reference::gravity_torques(links, &q, gravity);
    for (name, got, want) in [
        ("τ", &tau[..], &tau_ref[..]),
        ("M", &m, &m_ref),
        ("G", &g, &g_ref),
    ] {
        let e = relative_error(got, want);
        assert!(
            e <= TOLERANCE,
            "{what}: {name} at q = {q:?}, q̇ = {qd:?}, q̈ = {qdd:?}: generated {got:?}, reference {want:?} (relative error {e:e})"
        );
        worst = worst.max(e);
    }
    worst
}

#[test]
fn the_generated_puma_560_matches_the_dh_newton_euler_with_the_published_parameters() {
    let links = dh_reference::puma560();
    let mut rng = Rng::new(560);
    let worst = (0..STATES)
        .map(|_| compare(&links, &mut rng, "published parameters"))
        .fold(0.0, f64::max);
    eprintln!(
        "PUMA 560, published parameters: worst relative error {worst:e} over {STATES} states"
    );
}

/// Every parameter the model declares, random (the published table has many zeros, which
/// would hide a wrong product of inertia or a wrong centre-of-mass component).
#[test]
fn the_generated_puma_560_matches_the_dh_newton_euler_with_random_parameters() {
    let published = dh_reference::puma560();
    let mut rng = Rng::new(561);
    let mut worst = 0.0f64;
    for _ in 0..STATES {
        let mut links = published;
        for (i, l) in links.iter_mut().enumerate() {
            // Only the lengths the model names are free; the others are zero in its table.
            match i {
                1 => l.a = rng.uniform(0.1, 1.0),
                2 => {
                    l.a = rng.uniform(-0.2, 0.2);
                    l.d = rng.uniform(-0.3, 0.3);
                }
                3 => l.d = rng.uniform(0.1, 1.0),
                _ => {}
            }
            l.mass = rng.uniform(0.1, 20.0);
            l.com = [(); 3].map(|()| rng.uniform(-0.4, 0.4));
            for r in 0..3 {
                for c in r..3 {
                    let x = rng.uniform(-0.5, 0.5);
                    l.inertia[r][c] = x;
                    l.inertia[c][r] = x;
                }
            }
        }
        worst = worst.max(compare(&links, &mut rng, "random parameters"));
    }
    eprintln!("PUMA 560, random parameters: worst relative error {worst:e} over {STATES} states");
}

#[test]
fn the_puma_560_mass_matrix_is_symmetric_positive_definite_and_tau_at_rest_is_g() {
    let prm = parameters(&dh_reference::puma560());
    let mut rng = Rng::new(562);
    let mut smallest = f64::INFINITY;
    for _ in 0..STATES {
        let q = rng.vec6(-3.2, 3.2);
        let m = rows(&mass_matrix(&q, &prm));
        let scale = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        for (r, c) in (0..6).flat_map(|r| (0..r).map(move |c| (r, c))) {
            assert!(
                (m[r][c] - m[c][r]).abs() <= 1e-12 * scale,
                "M{}{} = {} but M{}{} = {} at q = {q:?}",
                r + 1,
                c + 1,
                m[r][c],
                c + 1,
                r + 1,
                m[c][r]
            );
        }
        let matrix = nalgebra::Matrix6::from_fn(|r, c| m[r][c]);
        let eigen = matrix.symmetric_eigen();
        let min = eigen.eigenvalues.min();
        assert!(
            min > 0.0,
            "M is not positive definite at q = {q:?}: eigenvalues {:?}",
            eigen.eigenvalues
        );
        smallest = smallest.min(min);
        let zero = [0.0; 6];
        let at_rest = inverse_dynamics(&q, &zero, &zero, &prm, PUMA560_GRAVITY).tau;
        let g = gravity_torques(&q, &prm, PUMA560_GRAVITY).g;
        let e = relative_error(&at_rest, &g);
        assert!(
            e <= 1e-12,
            "τ(q, 0, 0) = {at_rest:?} but G(q) = {g:?} at q = {q:?}"
        );
    }
    eprintln!("PUMA 560: smallest eigenvalue of M over {STATES} states {smallest:e}");
}
