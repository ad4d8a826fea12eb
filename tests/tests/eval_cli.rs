//! The JSON interface of `cargo xtask eval` (the `eval` binary): its numbers are the
//! library's, and bad input gets a message naming the place and exit code 2.

use dynamics_tests::reference::{random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use serde_json::{Value, json};
use std::io::Write;
use std::process::{Command, Stdio};

fn run(input: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_eval"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("eval binary runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("eval finishes");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn state_json(
    rng: &mut Rng,
) -> (
    Value,
    [f64; 6],
    dynamics_gen::Geometry,
    dynamics_gen::InertialParams,
) {
    let g = random_geometry(rng);
    let ip = random_inertials(rng);
    let q = rng.angles();
    let t = |t: dynamics_gen::InertiaTensor| json!({"xx": t.xx, "yy": t.yy, "zz": t.zz, "xy": t.xy, "xz": t.xz, "yz": t.yz});
    let v = json!({
        "q": q, "qd": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], "qdd": [1.0, -1.0, 0.5, 0.0, 2.0, -0.5],
        "geometry": {"a1": g.a1, "a2": g.a2, "a3": g.a3, "d4": g.d4, "d7": g.d7, "xS2": g.x_s2, "yS2": g.y_s2,
            "xS3": g.x_s3, "yS3": g.y_s3, "zS4": g.z_s4, "zS6": g.z_s6, "xcT": g.x_ct, "ycT": g.y_ct, "zcT": g.z_ct},
        "masses": {"m1": ip.m1, "m2": ip.m2, "m3": ip.m3, "m4": ip.m4, "m5": ip.m5, "m6": ip.m6, "mT": ip.m_t},
        "inertia": {"I1": t(ip.i1), "I2": t(ip.i2), "I3": t(ip.i3), "I4": t(ip.i4), "I5": t(ip.i5), "I6": t(ip.i6), "IT": t(ip.i_t)},
    });
    (v, q, g, ip)
}

#[test]
fn eval_prints_the_library_values() {
    let mut rng = Rng::new(11);
    let (input, q, g, ip) = state_json(&mut rng);
    let (code, out, err) = run(&input.to_string());
    assert_eq!(code, 0, "stderr: {err}");
    let v: Value = serde_json::from_str(&out).expect("output is JSON");
    let p = dynamics_gen::base_parameters(&g, &ip);
    let m = dynamics_gen::mass_matrix(&q.into(), &p);
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(v["M"][i][j].as_f64(), Some(m[(i, j)]), "M[{i}][{j}]");
        }
    }
    assert_eq!(v["p"]["p51"].as_f64(), Some(p.p51));
    let params = dynamics_gen::DynamicParams::from_physical(&g, &ip);
    let qdd = nalgebra::Vector6::new(1.0, -1.0, 0.5, 0.0, 2.0, -0.5);
    let tau = dynamics_gen::inverse_dynamics(
        &q.into(),
        &nalgebra::Vector6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6),
        &qdd,
        &params,
    );
    for i in 0..6 {
        assert_eq!(v["tau"][i].as_f64(), Some(tau[i]), "tau[{i}]");
    }
    assert_eq!(
        v["Y"][0].as_array().map(Vec::len),
        Some(dynamics_gen::REGRESSOR_LEN)
    );
    assert!(v.get("qdd").is_none(), "qdd only when tau is given");
    let qd = nalgebra::Vector6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6);
    let c = dynamics_gen::coriolis_matrix(&q.into(), &qd, &p);
    let bias = c * qd;
    for i in 0..6 {
        assert_eq!(v["c"][i].as_f64(), Some(bias[i]), "c[{i}]");
        for j in 0..6 {
            assert_eq!(v["C"][i][j].as_f64(), Some(c[(i, j)]), "C[{i}][{j}]");
        }
    }
    assert_eq!(v["omega"].as_array().map(Vec::len), Some(6));
    assert_eq!(v["a_tool"].as_array().map(Vec::len), Some(3));

    // Giving p instead of masses and inertia gives the same M.
    let mut with_p = input.clone();
    let obj = with_p.as_object_mut().expect("object");
    obj.remove("masses");
    obj.remove("inertia");
    obj.insert("p".into(), v["p"].clone());
    let (code, out2, err) = run(&with_p.to_string());
    // Forward dynamics when τ is given: feeding back τ returns q̈.
    let mut with_tau = input.clone();
    with_tau["tau"] = v["tau"].clone();
    let (code3, out3, err3) = run(&with_tau.to_string());
    assert_eq!(code3, 0, "stderr: {err3}");
    let v3: Value = serde_json::from_str(&out3).expect("output is JSON");
    for (i, want) in [1.0, -1.0, 0.5, 0.0, 2.0, -0.5].iter().enumerate() {
        let got = v3["qdd"][i].as_f64().expect("qdd");
        assert!((got - want).abs() < 1e-9, "qdd[{i}] = {got}, want {want}");
    }
    assert_eq!(code, 0, "stderr: {err}");
    let v2: Value = serde_json::from_str(&out2).expect("output is JSON");
    assert_eq!(v2["M"], v["M"]);
}

/// The example of the README runs and gives a full answer.
#[test]
fn the_readme_example_runs() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/state.json"))
        .expect("example");
    let (code, out, err) = run(&text);
    assert_eq!(code, 0, "stderr: {err}");
    let v: Value = serde_json::from_str(&out).expect("output is JSON");
    for key in [
        "p", "pg", "M", "C", "c", "G", "tau", "qdd", "Y", "omega", "epsilon", "a_com", "a_tool",
    ] {
        assert!(v.get(key).is_some(), "output lacks {key}");
    }
    // With zero torque the arm falls: forward dynamics gives a non-zero, finite q̈.
    let qdd: Vec<f64> = v["qdd"]
        .as_array()
        .expect("qdd")
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    assert!(
        qdd.len() == 6 && qdd.iter().all(|x| x.is_finite()) && qdd.iter().any(|x| x.abs() > 1e-3)
    );
}

#[test]
fn bad_input_names_the_place_and_exits_2() {
    let (code, _, err) = run("{\"q\": [1, 2,\n 3,, 4]}");
    assert_eq!(code, 2);
    assert!(err.contains("invalid JSON at line 2 column"), "{err}");

    let mut rng = Rng::new(12);
    let (mut input, ..) = state_json(&mut rng);
    input["geometry"]
        .as_object_mut()
        .expect("geometry")
        .remove("zS6");
    let (code, _, err) = run(&input.to_string());
    assert_eq!(code, 2);
    assert!(err.contains("missing key `geometry.zS6`"), "{err}");

    let (mut input, ..) = state_json(&mut rng);
    input["q"] = json!([1, 2, 3]);
    let (code, _, err) = run(&input.to_string());
    assert_eq!(code, 2);
    assert!(err.contains("`q` must be an array of 6 numbers"), "{err}");

    let (mut input, ..) = state_json(&mut rng);
    input["inertia"]["IT"]
        .as_object_mut()
        .expect("IT")
        .remove("yz");
    let (code, _, err) = run(&input.to_string());
    assert_eq!(code, 2);
    assert!(err.contains("missing key `inertia.IT.yz`"), "{err}");
}
