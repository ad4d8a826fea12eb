//! Snapshots of the emitted code for focused cases: each shows one optimisation at work.
//! Review a change with `cargo insta review`; CI runs with `INSTA_UPDATE=no`.

use dynamics_spec::{Group, SourceFile, load_sources};

fn module(group: Group, src: &str) -> String {
    let spec = load_sources(&[SourceFile {
        name: "case.eqs".into(),
        text: src.into(),
    }])
    .unwrap_or_else(|d| panic!("{d}"));
    codegen::generate_module(&spec, group)
        .unwrap_or_else(|e| panic!("{e}"))
        .expect("the group has definitions")
        .0
}

/// `c4*c5*c6 - s4*s6` appears in two entries, written in different orders, and is
/// computed once; `x - x` cancels and `2*x + x` folds to `3*x`.
#[test]
fn common_subexpressions_are_shared_across_outputs() {
    insta::assert_snapshot!(module(
        Group::MassMatrix,
        "M11 (B.2) = p4 + p5*(c4*c5*c6 - s4*s6);\nM12 (B.3) = p6*(-s6*s4 + c6*c5*c4) - p9 + p9;\nM22 (B.8) = 2*p51*c2 + p51*c2;\n"
    ));
}

/// sin 2q, cos(q2 − q3) and c3 all come from one `sin_cos` per joint.
#[test]
fn trigonometry_of_joint_angles_is_computed_once_per_joint() {
    insta::assert_snapshot!(module(
        Group::MassMatrix,
        "M11 (B.2) = p1*sin(2*q3) + p2*c3;\nM12 (B.3) = p17*cos(q2 - q3) + p18*sin(q2 - q3);\n"
    ));
}

/// Constants fold: `1/2*2`, `3 - 3`, `x^2*x`, powers become products.
#[test]
fn constants_fold_and_powers_become_products() {
    insta::assert_snapshot!(module(
        Group::BaseParams,
        "p2 (B.24) = (1/2)*2*a2^2*m3 + (3 - 3)*m4;\np3 (B.25) = a2^2*a2*m2 - m2*a2^3 + xS2^2*m2;\np4 (B.26) = p2 + p3 + I1zz;\n"
    ));
}
