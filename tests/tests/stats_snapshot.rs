//! Pins the operation counts of every generated function (at run time, prepared, and
//! specialised to the example robot), so that a change of the spec or of the optimiser
//! shows its effect on cost in review.

#[test]
fn operation_counts() {
    let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let text = xtask::example_params().unwrap_or_else(|e| panic!("{e}"));
    let (_, stats) = xtask::appendix_with_example(&spec, &text).unwrap_or_else(|e| panic!("{e}"));
    insta::assert_snapshot!(codegen::stats_table(&stats));
}
