//! The functions specialised to the example robot's parameters (`dynamics_gen::example_robot`,
//! generated from `dynamics-spec/params/example_robot.json` by `cargo xtask regen`): the
//! parameter file is `DynamicParams::example()` exactly, each specialised function equals
//! the run-time one with those parameters to 1e-12 of its largest output (of each output
//! array, for the derivatives) over 10,000 seeded states, a changed parameter file makes `cargo xtask check` fail, and the specialised files carry the exact values of the run-time functions at the parameters as fingerprints.

use dynamics_gen::{DynamicParams, Geometry, InertialParams, example_robot as ex, raw};
use dynamics_tests::rng::Rng;

const STATES: usize = 10_000;
const TOL: f64 = 1e-12;

fn params_text() -> String {
    xtask::example_params().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_parameter_file_is_the_example_robot() {
    let spec = dynamics_spec::load_appendix().expect("the appendix loads");
    let values = xtask::params::parse(&spec, "example_robot.json", &params_text())
        .expect("the checked-in file parses");
    let by_name = |n: &str| values[&dynamics_spec::input_by_name(n).expect("an input")];
    // The physical parameters exactly.
    let (g, ip) = (Geometry::example(), InertialParams::example());
    let geometry = [
        g.a1, g.a2, g.a3, g.d4, g.d7, g.x_s2, g.y_s2, g.x_s3, g.y_s3, g.z_s4, g.z_s6, g.x_ct,
        g.y_ct, g.z_ct,
    ];
    for (name, x) in dynamics_spec::GEOMETRY.iter().zip(geometry) {
        assert_eq!(by_name(name).to_bits(), x.to_bits(), "{name}");
    }
    let masses = [ip.m1, ip.m2, ip.m3, ip.m4, ip.m5, ip.m6, ip.m_t];
    let tensors = [ip.i1, ip.i2, ip.i3, ip.i4, ip.i5, ip.i6, ip.i_t];
    for ((body, m), t) in ["1", "2", "3", "4", "5", "6", "T"]
        .iter()
        .zip(masses)
        .zip(tensors)
    {
        assert_eq!(
            by_name(&format!("m{body}")).to_bits(),
            m.to_bits(),
            "m{body}"
        );
        let entries = [t.xx, t.yy, t.zz, t.xy, t.xz, t.yz];
        for (e, x) in dynamics_spec::TENSOR_ENTRIES.iter().zip(entries) {
            assert_eq!(
                by_name(&format!("I{body}{e}")).to_bits(),
                x.to_bits(),
                "I{body}{e}"
            );
        }
    }
    // The base and gravity parameters the file's parser computes by the spec's
    // definitions, against the generated maps of `DynamicParams::example()`.
    let p = DynamicParams::example();
    let close = |name: &str, got: f64, want: f64| {
        assert!(
            (got - want).abs() <= 1e-14 * want.abs().max(1e-3),
            "{name}: {got} against {want}"
        );
    };
    for (name, x) in dynamics_gen::BaseParams::NAMES
        .iter()
        .zip(p.base.to_array())
    {
        close(name, by_name(name), x);
    }
    for (name, x) in dynamics_gen::GravityParams::NAMES
        .iter()
        .zip(p.gravity.to_array())
    {
        close(name, by_name(name), x);
    }
    assert_eq!(by_name("g0").to_bits(), p.g0.to_bits());
}

/// The largest |specialised − run-time| over the entries, relative to the largest
/// |run-time| entry.
fn rel(got: &[f64], want: &[f64]) -> f64 {
    dynamics_tests::compare::relative_difference(got, want).0
}

fn upper(m: &raw::MassMatrixUpper) -> Vec<f64> {
    vec![
        m.m11, m.m12, m.m13, m.m14, m.m15, m.m16, m.m22, m.m23, m.m24, m.m25, m.m26, m.m33, m.m34,
        m.m35, m.m36, m.m44, m.m45, m.m46, m.m55, m.m56, m.m66,
    ]
}

fn upper_ex(m: &ex::mass_matrix::MassMatrixUpper) -> Vec<f64> {
    vec![
        m.m11, m.m12, m.m13, m.m14, m.m15, m.m16, m.m22, m.m23, m.m24, m.m25, m.m26, m.m33, m.m34,
        m.m35, m.m36, m.m44, m.m45, m.m46, m.m55, m.m56, m.m66,
    ]
}

fn coriolis(c: &raw::CoriolisMatrix) -> Vec<f64> {
    vec![
        c.c11, c.c12, c.c13, c.c14, c.c15, c.c16, c.c21, c.c22, c.c23, c.c24, c.c25, c.c26, c.c31,
        c.c32, c.c33, c.c34, c.c35, c.c36, c.c41, c.c42, c.c43, c.c44, c.c45, c.c46, c.c51, c.c52,
        c.c53, c.c54, c.c55, c.c56, c.c61, c.c62, c.c63, c.c64, c.c65, c.c66,
    ]
}

fn coriolis_ex(c: &ex::coriolis::CoriolisMatrix) -> Vec<f64> {
    vec![
        c.c11, c.c12, c.c13, c.c14, c.c15, c.c16, c.c21, c.c22, c.c23, c.c24, c.c25, c.c26, c.c31,
        c.c32, c.c33, c.c34, c.c35, c.c36, c.c41, c.c42, c.c43, c.c44, c.c45, c.c46, c.c51, c.c52,
        c.c53, c.c54, c.c55, c.c56, c.c61, c.c62, c.c63, c.c64, c.c65, c.c66,
    ]
}

fn gravity(t: &raw::GravityTorques) -> Vec<f64> {
    vec![t.g1, t.g2, t.g3, t.g4, t.g5, t.g6]
}

fn gravity_ex(t: &ex::gravity::GravityTorques) -> Vec<f64> {
    vec![t.g1, t.g2, t.g3, t.g4, t.g5, t.g6]
}

/// The upper triangle of M⁻¹ of either `MassMatrixInverse` (the run-time one or the
/// specialised one, two types with the same fields).
macro_rules! minv {
    ($m:expr) => {{
        let m = $m;
        vec![
            m.minv11, m.minv12, m.minv13, m.minv14, m.minv15, m.minv16, m.minv22, m.minv23,
            m.minv24, m.minv25, m.minv26, m.minv33, m.minv34, m.minv35, m.minv36, m.minv44,
            m.minv45, m.minv46, m.minv55, m.minv56, m.minv66,
        ]
    }};
}

#[test]
fn specialised_functions_equal_the_run_time_ones_with_the_same_parameters() {
    let p = DynamicParams::example();
    let (b, g, g0) = (&p.base, &p.gravity, p.g0);
    let (geo, ip) = (Geometry::example(), InertialParams::example());
    let mut rng = Rng::new(0x5eed_0009);
    let mut worst = [0.0f64; 25];
    for _ in 0..STATES {
        let q = rng.angles();
        let qd = rng.vec6(-3.0, 3.0);
        let qdd = rng.vec6(-10.0, 10.0);
        let errs = [
            rel(
                &upper_ex(&ex::mass_matrix::mass_matrix_upper(&q)),
                &upper(&raw::mass_matrix_upper(&q, b)),
            ),
            rel(
                &coriolis_ex(&ex::coriolis::coriolis_matrix(&q, &qd)),
                &coriolis(&raw::coriolis_matrix(&q, &qd, b)),
            ),
            rel(
                &upper_ex(&ex::mass_matrix_dot::mass_matrix_dot(&q, &qd)),
                &upper(&raw::mass_matrix_dot(&q, &qd, b)),
            ),
            rel(
                &gravity_ex(&ex::gravity::gravity_torques(&q)),
                &gravity(&raw::gravity_torques(&q, g, g0)),
            ),
            rel(
                &ex::inverse_dynamics::inverse_dynamics(&q, &qd, &qdd).tau,
                &raw::inverse_dynamics(&q, &qd, &qdd, b, g, g0).tau,
            ),
            rel(
                &ex::bias_forces::bias_forces(&q, &qd).bias,
                &raw::bias_forces(&q, &qd, b, g, g0).bias,
            ),
            rel(
                &ex::inverse_dynamics_physical::inverse_dynamics_physical(&q, &qd, &qdd).tau,
                &raw::inverse_dynamics_physical(&q, &qd, &qdd, &geo, &ip, g0).tau,
            ),
            rel(
                &upper_ex(&ex::mass_matrix_physical::mass_matrix_physical(&q)),
                &upper(&raw::mass_matrix_physical(&q, &geo, &ip)),
            ),
            rel(
                &ex::forward_dynamics_physical::forward_dynamics_physical(&q, &qd, &qdd).qdd,
                &raw::forward_dynamics_physical(&q, &qd, &qdd, &geo, &ip, g0).qdd,
            ),
        ];
        let (minv_ex, minv_rt) = (
            ex::mass_matrix_inverse::mass_matrix_inverse(&q),
            raw::mass_matrix_inverse(&q, b),
        );
        let (dtau_ex, dtau_rt) = (
            ex::inverse_dynamics_derivatives_physical::inverse_dynamics_derivatives_physical(
                &q, &qd, &qdd,
            ),
            raw::inverse_dynamics_derivatives_physical(&q, &qd, &qdd, &geo, &ip, g0),
        );
        let (dvec_ex, dvec_rt) = (
            ex::inverse_dynamics_derivatives_physical_vectorised::inverse_dynamics_derivatives_physical_vectorised(
                &q, &qd, &qdd,
            ),
            raw::inverse_dynamics_derivatives_physical_vectorised(&q, &qd, &qdd, &geo, &ip, g0),
        );
        // The state's q̈ as torques, as for forward_dynamics_physical.
        let (fdd_ex, fdd_rt) = (
            ex::forward_dynamics_derivatives_physical::forward_dynamics_derivatives_physical(
                &q, &qd, &qdd,
            ),
            raw::forward_dynamics_derivatives_physical(&q, &qd, &qdd, &geo, &ip, g0),
        );
        let (fvec_ex, fvec_rt) = (
            ex::forward_dynamics_derivatives_physical_vectorised::forward_dynamics_derivatives_physical_vectorised(
                &q, &qd, &qdd,
            ),
            raw::forward_dynamics_derivatives_physical_vectorised(&q, &qd, &qdd, &geo, &ip, g0),
        );
        let errs = errs.into_iter().chain([
            rel(&minv!(&minv_ex), &minv!(&minv_rt)),
            rel(&minv_ex.d, &minv_rt.d),
            rel(&dtau_ex.dtau_dq, &dtau_rt.dtau_dq),
            rel(&dtau_ex.dtau_dqd, &dtau_rt.dtau_dqd),
            rel(&dvec_ex.dtau_dq, &dvec_rt.dtau_dq),
            rel(&dvec_ex.dtau_dqd, &dvec_rt.dtau_dqd),
            rel(&fdd_ex.qdd, &fdd_rt.qdd),
            rel(&fdd_ex.dqdd_dq, &fdd_rt.dqdd_dq),
            rel(&fdd_ex.dqdd_dqd, &fdd_rt.dqdd_dqd),
            rel(&fdd_ex.minv, &fdd_rt.minv),
            rel(&fdd_ex.d, &fdd_rt.d),
            rel(&fvec_ex.qdd, &fvec_rt.qdd),
            rel(&fvec_ex.dqdd_dq, &fvec_rt.dqdd_dq),
            rel(&fvec_ex.dqdd_dqd, &fvec_rt.dqdd_dqd),
            rel(&fvec_ex.minv, &fvec_rt.minv),
            rel(&fvec_ex.d, &fvec_rt.d),
        ]);
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
    }
    let names = [
        "M",
        "C",
        "Ṁ",
        "G",
        "τ",
        "bias",
        "τ physical",
        "M physical",
        "q̈ physical (τ = the state's q̈ as torques)",
        "M⁻¹",
        "M⁻¹'s pivots",
        "∂τ/∂q physical",
        "∂τ/∂q̇ physical",
        "∂τ/∂q physical vectorised",
        "∂τ/∂q̇ physical vectorised",
        "∂q̈ physical: q̈",
        "∂q̈ physical: ∂q̈/∂q",
        "∂q̈ physical: ∂q̈/∂q̇",
        "∂q̈ physical: M⁻¹",
        "∂q̈ physical: pivots",
        "∂q̈ physical vectorised: q̈",
        "∂q̈ physical vectorised: ∂q̈/∂q",
        "∂q̈ physical vectorised: ∂q̈/∂q̇",
        "∂q̈ physical vectorised: M⁻¹",
        "∂q̈ physical vectorised: pivots",
    ];
    println!(
        "worst relative difference ({}): {worst:?}",
        names.join(", ")
    );
    for (name, w) in names.iter().zip(worst) {
        assert!(w <= TOL, "{name}: {w:e} > {TOL:e}");
    }
}

/// The fingerprints of one specialised file, by output.
fn specialised_values(files: &[codegen::GeneratedFile], module: &str) -> Vec<(String, String)> {
    let path = format!("example_robot/{module}.rs");
    files
        .iter()
        .find(|f| f.path.ends_with(&path))
        .unwrap_or_else(|| panic!("{path} generated"))
        .values
        .clone()
}

/// A changed parameter file makes `cargo xtask check` fail on every specialised file, and
/// moves the value fingerprints of exactly the outputs that use the changed parameter:
/// the specialised files carry the exact values of the run-time functions at the
/// parameters, so that two forms of one function carry the same fingerprints.
#[test]
fn a_changed_parameter_file_makes_the_check_fail() {
    let text = params_text();
    let changed = text.replacen("\"m3\": ", "\"m3\": 1e-3 + ", 1);
    // Not JSON: an error, and nothing is generated.
    assert!(xtask::generated_files(&changed).is_err());
    let at = text.find("\"m3\": ").expect("m3 in the file") + "\"m3\": ".len();
    let end = at + text[at..].find(',').expect("a comma after m3");
    let changed = format!("{}25.5{}", &text[..at], &text[end..]);
    let edited = xtask::generated_files(&changed).expect("a valid parameter file");
    let err = xtask::sync(&edited, true).expect_err("stale files after a parameter change");
    assert!(err.contains("generated files are stale"), "{err}");
    assert!(err.contains("example_robot/mass_matrix.rs"), "{err}");
    for file in [
        "mass_matrix_physical",
        "mass_matrix_inverse",
        "inverse_dynamics_derivatives_physical",
        "inverse_dynamics_derivatives_physical_vectorised",
        "forward_dynamics_derivatives_physical",
        "forward_dynamics_derivatives_physical_vectorised",
    ] {
        assert!(err.contains(&format!("example_robot/{file}.rs")), "{err}");
    }
    // The run-time functions do not depend on the parameter file.
    assert!(!err.contains("src/generated/"), "{err}");
    // The unchanged file is up to date.
    let checked_in = xtask::generated_files(&text).expect("the checked-in file");
    xtask::sync(&checked_in, true).unwrap_or_else(|e| panic!("{e}"));

    // Two forms of the same derivatives fold their constants in different orders; valued
    // exactly at the parameters, they carry the same fingerprints entry by entry.
    for (one, vectorised) in [
        (
            "inverse_dynamics_derivatives_physical",
            "inverse_dynamics_derivatives_physical_vectorised",
        ),
        (
            "forward_dynamics_derivatives_physical",
            "forward_dynamics_derivatives_physical_vectorised",
        ),
    ] {
        let (a, b) = (
            specialised_values(&checked_in, one),
            specialised_values(&checked_in, vectorised),
        );
        assert!(!a.is_empty());
        assert_eq!(a, b, "{one} against {vectorised}");
    }
    // Link 3's mass weighs on joints 2 and 3 only (joints 4–6 carry links 4–6 and the
    // tool), and gravity never loads joint 1, whose axis is vertical: of the gravity
    // torques, only g2 and g3 change fingerprint.
    let before = specialised_values(&checked_in, "gravity");
    let after = specialised_values(&edited, "gravity");
    let moved: Vec<&str> = before
        .iter()
        .zip(&after)
        .filter(|(x, y)| x != y)
        .map(|(x, _)| x.0.as_str())
        .collect();
    assert_eq!(moved, ["g2", "g3"]);
}
