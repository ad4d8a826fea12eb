//! Bridges between the public input types and the spec interpreter, and the comparison
//! with a scale that the tests use.

use dynamics_gen::{BaseParams, Geometry, InertiaTensor, InertialParams};
use dynamics_spec::Evaluator;

/// The geometry's values under their spec names. Written out by hand on purpose: it is
/// the independent path that checks the generator's own name mapping.
pub fn geometry_by_name(g: &Geometry) -> [(&'static str, f64); 14] {
    [
        ("a1", g.a1),
        ("a2", g.a2),
        ("a3", g.a3),
        ("d4", g.d4),
        ("d7", g.d7),
        ("xS2", g.x_s2),
        ("yS2", g.y_s2),
        ("xS3", g.x_s3),
        ("yS3", g.y_s3),
        ("zS4", g.z_s4),
        ("zS6", g.z_s6),
        ("xcT", g.x_ct),
        ("ycT", g.y_ct),
        ("zcT", g.z_ct),
    ]
}

/// The masses and tensors of links 1–6 and the tool, with their spec suffixes.
pub fn bodies(ip: &InertialParams) -> [(&'static str, f64, InertiaTensor); 7] {
    [
        ("1", ip.m1, ip.i1),
        ("2", ip.m2, ip.i2),
        ("3", ip.m3, ip.i3),
        ("4", ip.m4, ip.i4),
        ("5", ip.m5, ip.i5),
        ("6", ip.m6, ip.i6),
        ("T", ip.m_t, ip.i_t),
    ]
}

fn set(ev: &mut Evaluator<'_>, name: &str, v: f64) {
    assert!(ev.set_named(name, v), "the spec has no input named {name}");
}

/// Sets the geometry inputs.
pub fn set_geometry(ev: &mut Evaluator<'_>, g: &Geometry) {
    for (n, v) in geometry_by_name(g) {
        set(ev, n, v);
    }
}

/// The masses and inertia-tensor entries under their spec names (`m3`, `I3xy`).
pub fn inertials_by_name(ip: &InertialParams) -> Vec<(String, f64)> {
    let mut v = Vec::new();
    for (suffix, m, t) in bodies(ip) {
        v.push((format!("m{suffix}"), m));
        for (e, x) in [
            ("xx", t.xx),
            ("yy", t.yy),
            ("zz", t.zz),
            ("xy", t.xy),
            ("xz", t.xz),
            ("yz", t.yz),
        ] {
            v.push((format!("I{suffix}{e}"), x));
        }
    }
    v
}

/// Sets masses and inertia-tensor entries.
pub fn set_inertials(ev: &mut Evaluator<'_>, ip: &InertialParams) {
    for (name, v) in inertials_by_name(ip) {
        set(ev, &name, v);
    }
}

/// Sets q, q̇ and q̈.
pub fn set_joints(ev: &mut Evaluator<'_>, q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6]) {
    for i in 0..6 {
        set(ev, &format!("q{}", i + 1), q[i]);
        set(ev, &format!("qd{}", i + 1), qd[i]);
        set(ev, &format!("qdd{}", i + 1), qdd[i]);
    }
}

/// Sets the base parameters p1…p51 as inputs (for M).
pub fn set_base_params(ev: &mut Evaluator<'_>, p: &BaseParams) {
    for (name, v) in BaseParams::NAMES.iter().zip(p.to_array()) {
        set(ev, name, v);
    }
}

/// `|got − want| ≤ tol · scale`, with the scale floored at the smallest normal number so
/// that exact zeros compare equal and a NaN never passes.
pub fn close(got: f64, want: f64, scale: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * scale.max(f64::MIN_POSITIVE)
}
