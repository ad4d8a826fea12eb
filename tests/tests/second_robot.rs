//! Other robots from their tables alone, derived by the same `codegen::derive` code as the
//! appendix's arm (nothing of the derivation knows any of them): a planar two-link arm
//! against the textbook closed form of its dynamics, and a branching tree with joints about
//! x, y and z against its own kinetic energy (power balance, M = ∂²T/∂q̇²).

use codegen::dag::NodeId;
use codegen::derive::dynamics::{inverse_dynamics, mass_matrix};
use codegen::lower::Lowerer;
use dynamics_spec::{InputId, InputKind, SourceFile, input_by_name, load_sources};
use dynamics_tests::rng::Rng;

/// Two links turning about parallel z axes, gravity along base −y. Link 1 has length a1
/// and its centre of mass at xS2 on its x axis; link 2 its centre of mass at xS3.
const PLANAR_ARM: &str = "
body ground { parent = none; gravity = (0, -g0, 0); }
body upper {
    parent = ground; rotation = identity; origin = (0, 0, 0); axis = z; joint = q1;
    mass = m1; com = (xS2, 0, 0); inertia = (I1xx, I1yy, I1zz, I1xy, I1xz, I1yz);
}
body fore {
    parent = upper; rotation = identity; origin = (a1, 0, 0); axis = z; joint = q2;
    mass = m2; com = (xS3, 0, 0); inertia = (I2xx, I2yy, I2zz, I2xy, I2xz, I2yz);
}
";

#[test]
fn a_planar_two_link_arm_matches_its_closed_form() {
    let spec = load_sources(&[SourceFile {
        name: "planar.eqs".into(),
        text: PLANAR_ARM.into(),
    }])
    .unwrap_or_else(|d| panic!("{d}"));
    let model = spec.model.as_ref().expect("a model");
    let mut lowerer = Lowerer::new(&spec);
    let torques = inverse_dynamics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let joints: Vec<u8> = torques.tau.iter().map(|&(j, _)| j).collect();
    assert_eq!(joints, [1, 2]);
    let mut dag = lowerer.dag;
    let m = mass_matrix(&mut dag, &torques).unwrap_or_else(|e| panic!("{e}"));
    let mut roots: Vec<NodeId> = torques.tau.iter().map(|&(_, t)| t).collect();
    roots.extend(m.iter().flatten());
    let mut rng = Rng::new(21);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let mut value = std::collections::BTreeMap::new();
        for name in [
            "a1", "xS2", "xS3", "m1", "m2", "g0", "I1zz", "I2zz", "I1xx", "I1yy", "I1xy", "I1xz",
            "I1yz", "I2xx", "I2yy", "I2xy", "I2xz", "I2yz",
        ] {
            value.insert(input_by_name(name).expect("symbol"), rng.uniform(0.1, 2.0));
        }
        let (q, qd, qdd) = (
            rng.vec6(-3.0, 3.0),
            rng.vec6(-2.0, 2.0),
            rng.vec6(-5.0, 5.0),
        );
        for i in 0..2u8 {
            let k = usize::from(i);
            let id = |kind| InputId::of(kind).expect("joint input");
            value.insert(id(InputKind::Q(i + 1)), q[k]);
            value.insert(id(InputKind::Qd(i + 1)), qd[k]);
            value.insert(id(InputKind::Qdd(i + 1)), qdd[k]);
        }
        let got = dag.eval(&roots, &|id| value.get(&id).copied().unwrap_or(f64::NAN));
        let v = |n: &str| value[&input_by_name(n).expect("symbol")];
        let (l1, lc1, lc2, m1, m2, g, i1, i2) = (
            v("a1"),
            v("xS2"),
            v("xS3"),
            v("m1"),
            v("m2"),
            v("g0"),
            v("I1zz"),
            v("I2zz"),
        );
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let h = m2 * l1 * lc2 * s2;
        let g1 = g * (m1 * lc1 * q[0].cos() + m2 * (l1 * q[0].cos() + lc2 * (q[0] + q[1]).cos()));
        let g2 = g * m2 * lc2 * (q[0] + q[1]).cos();
        let tau1 = m11 * qdd[0] + m12 * qdd[1] - h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) + g1;
        let tau2 = m12 * qdd[0] + m22 * qdd[1] + h * qd[0] * qd[0] + g2;
        let want = [tau1, tau2, m11, m12, m12, m22];
        let scale = want.iter().fold(1e-300f64, |a, w| a.max(w.abs()));
        for (k, (x, w)) in got.iter().zip(want).enumerate() {
            let e = (x - w).abs() / scale;
            worst = worst.max(e);
            assert!(
                e <= 1e-12,
                "output {k} (τ1, τ2, M11, M12, M21, M22): {x} vs {w}"
            );
        }
    }
    eprintln!("planar arm: worst relative error {worst:e}");
}

/// A branching tree with joints about x, y and z, offsets, a coupled joint angle and a
/// fixed body: no textbook formula, so the derivation is checked against its own energy.
const TREE: &str = "
body ground { parent = none; gravity = (0, 0, -g0); }
body a {
    parent = ground; rotation = Rx(90); origin = (a1, 0, 0); axis = y; joint = q1 + 90deg;
    mass = m1; com = (xS2, yS2, a2); inertia = (I1xx, I1yy, I1zz, I1xy, I1xz, I1yz);
}
body b {
    parent = a; rotation = Rz(90) * Rx(-90); origin = (a2, d4, a3); axis = x; joint = 2*q2 - q1;
    mass = m2; com = (xS3, yS3, zS4); inertia = (I2xx, I2yy, I2zz, I2xy, I2xz, I2yz);
}
body c {
    parent = a; rotation = Ry(180); origin = (0, a3, d7); axis = z; joint = q3 - 180deg;
    mass = m3; com = (zS6, xcT, ycT); inertia = (I3xx, I3yy, I3zz, I3xy, I3xz, I3yz);
}
body d {
    parent = c; rotation = Ry(90); origin = (d7, 0, a1); joint = fixed;
    mass = m4; com = (zcT, 0, xS2); inertia = (I4xx, I4yy, I4zz, I4xy, I4xz, I4yz);
}
body e {
    parent = b; rotation = identity; origin = (0, 0, a1); axis = z; joint = q4;
    mass = m5; com = (a2, 0, 0); inertia = (I5xx, I5yy, I5zz, I5xy, I5xz, I5yz);
}
";

#[test]
fn a_branching_tree_satisfies_the_power_balance_and_m_is_the_hessian_of_the_kinetic_energy() {
    use codegen::derive::Vec3;
    use codegen::derive::kinematics::derive;
    use std::collections::HashMap;
    let spec = load_sources(&[SourceFile {
        name: "tree.eqs".into(),
        text: TREE.into(),
    }])
    .unwrap_or_else(|d| panic!("{d}"));
    let model = spec.model.as_ref().expect("a model");
    let mut lowerer = Lowerer::new(&spec);
    // Without gravity the joints' power τ·q̇ is the rate of the kinetic energy T.
    let torques = inverse_dynamics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let zero = Vec3::zero(&mut lowerer.dag);
    let k = derive(&mut lowerer, model, zero).unwrap_or_else(|e| panic!("{e}"));
    let mut halves = Vec::new();
    for (b, body) in k.bodies.iter().zip(&model.bodies) {
        let m = lowerer.expr(&body.mass, &[]);
        let rows = body.inertia.matrix();
        let tensor: Vec<Vec<NodeId>> = rows
            .iter()
            .map(|r| r.iter().map(|e| lowerer.expr(e, &[])).collect())
            .collect();
        let dag = &mut lowerer.dag;
        let iw = Vec3(std::array::from_fn(|r| {
            let t: Vec<NodeId> = (0..3)
                .map(|c| dag.mul(&[tensor[r][c], b.omega.0[c]]))
                .collect();
            dag.add(&t)
        }));
        let v2 = b.v_com.dot(dag, b.v_com);
        let mv2 = dag.mul(&[m, v2]);
        let wiw = b.omega.dot(dag, iw);
        halves.push(dag.add(&[mv2, wiw]));
    }
    let mut dag = lowerer.dag;
    let twice_t = dag.add(&halves);
    let half = dag.constant(0.5);
    let t = dag.mul(&[half, twice_t]);
    let joints: Vec<u8> = torques.tau.iter().map(|&(j, _)| j).collect();
    assert_eq!(joints, [1, 2, 3, 4]);
    let input = |kind| InputId::of(kind).expect("joint input");
    // dT/dt = Σ ∂T/∂q_j q̇_j + ∂T/∂q̇_j q̈_j, and M_rs = ∂²T/∂q̇_r ∂q̇_s.
    let mut rate = Vec::new();
    let mut dt_dqd = Vec::new();
    for &j in &joints {
        let (q, qd, qdd) = (
            input(InputKind::Q(j)),
            input(InputKind::Qd(j)),
            input(InputKind::Qdd(j)),
        );
        let dq = dag.diff(t, j, &|id| id == q, &mut HashMap::new());
        let dqd = dag.diff(t, 0, &|id| id == qd, &mut HashMap::new());
        let (qd_n, qdd_n) = (dag.input(qd), dag.input(qdd));
        rate.push(dag.mul(&[dq, qd_n]));
        rate.push(dag.mul(&[dqd, qdd_n]));
        dt_dqd.push(dqd);
    }
    let power_from_energy = dag.add(&rate);
    let power_terms: Vec<NodeId> = torques
        .tau
        .iter()
        .map(|&(j, tau)| {
            let qd = dag.input(input(InputKind::Qd(j)));
            dag.mul(&[tau, qd])
        })
        .collect();
    let power = dag.add(&power_terms);
    let m = mass_matrix(&mut dag, &torques).unwrap_or_else(|e| panic!("{e}"));
    let mut hessian = Vec::new();
    for &d in &dt_dqd {
        for &s in &joints {
            let qd = input(InputKind::Qd(s));
            hessian.push(dag.diff(d, 0, &|id| id == qd, &mut HashMap::new()));
        }
    }
    let mut roots = vec![power, power_from_energy];
    roots.extend(m.iter().flatten());
    roots.extend(&hessian);
    let mut rng = Rng::new(22);
    for _ in 0..1000 {
        let mut value = std::collections::BTreeMap::new();
        for (k, def) in dynamics_spec::INPUTS.iter().enumerate() {
            let id = dynamics_spec::InputId(k as u16);
            let v = match def.kind {
                InputKind::GravityMagnitude => 0.0,
                InputKind::Q(_) => rng.uniform(-3.0, 3.0),
                _ => rng.uniform(-1.0, 1.0),
            };
            value.insert(id, v);
        }
        let got = dag.eval(&roots, &|id| value.get(&id).copied().unwrap_or(f64::NAN));
        let n = joints.len() * joints.len();
        let scale = got.iter().fold(1e-300f64, |a, x| a.max(x.abs()));
        assert!(
            (got[0] - got[1]).abs() <= 1e-12 * scale,
            "τ·q̇ = {} but dT/dt = {}",
            got[0],
            got[1]
        );
        for k in 0..n {
            let (a, b) = (got[2 + k], got[2 + n + k]);
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "M entry {k}: ∂τ/∂q̈ = {a}, ∂²T/∂q̇² = {b}"
            );
        }
    }
}
