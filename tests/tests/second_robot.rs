//! A second robot from its table alone: a planar two-link arm written as a model section,
//! derived by the same `codegen::derive` code as the appendix's arm, against the textbook
//! closed form of its dynamics (nothing of the derivation knows either robot).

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
