//! The model section of the appendix's spec loads into the typed model the derivation uses.

use dynamics_spec::{Axis, Joint, Rotation, load_appendix};

#[test]
fn the_appendix_model_has_six_links_and_a_rigid_tool() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let model = spec.model.expect("the appendix has a model");
    assert_eq!(model.base, "base");
    let names: Vec<&str> = model.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        names,
        ["link1", "link2", "link3", "link4", "link5", "link6", "tool"]
    );
    let parents: Vec<Option<usize>> = model.bodies.iter().map(|b| b.parent).collect();
    assert_eq!(
        parents,
        [None, Some(0), Some(1), Some(2), Some(3), Some(4), Some(5)]
    );
    // The parallelogram: link 3 turns by q3 − q2; link 5 by q5 + 180°.
    let Joint::Revolute { axis, angle } = &model.bodies[2].joint else {
        panic!("link3 has a joint")
    };
    assert_eq!(*axis, Axis::Z);
    assert_eq!(angle.terms, [(2, -1), (3, 1)]);
    assert_eq!(angle.offset_deg, 0.0);
    let Joint::Revolute { angle, .. } = &model.bodies[4].joint else {
        panic!("link5 has a joint")
    };
    assert_eq!(
        (angle.terms.as_slice(), angle.offset_deg),
        (&[(5, 1)][..], 180.0)
    );
    assert_eq!(model.bodies[6].joint, Joint::Fixed);
    // Rx(−90): the child's z axis is the parent's +y.
    assert_eq!(
        model.bodies[1].rotation,
        Rotation([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    );
    assert_eq!(model.bodies[2].rotation, Rotation::IDENTITY);
}
