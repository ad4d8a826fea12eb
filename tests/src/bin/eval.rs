//! `cargo xtask eval`: reads one state as JSON on stdin and prints the model's values as
//! JSON on stdout, so that the model can be checked from any language.
//!
//! Input: `{"q":[6], "qd":[6], "qdd":[6], "geometry":{"a1",…}, "masses":{"m1",…,"mT"},
//! "inertia":{"I1":{"xx",…},…,"IT"}}`, or `"p":{"p1",…}` instead of masses and inertia.
//! Output: `{"p":{…}, "M":[[6]×6], "C":[[6]×6], "c":[6] (= C q̇), "omega":[[3]×6], "epsilon":[[3]×6], "a_com":[[3]×6],
//! "a_tool":[3], "Y":[[57]×6], "pg":{…}, "G":[6], "tau":[6]}`, and `"qdd":[6]` (forward
//! dynamics) when the input has `"tau":[6]`. `"g0"` (default 9.80665) sets gravity. With
//! `p` instead of masses, G, τ and q̈ need `"pg":{"pg1",…}` too and are left out without it.
//! Bad JSON or a missing key: a message naming it on stderr, exit code 2.

use dynamics_gen::{
    BaseParams, DynamicParams, Geometry, GravityParams, InertiaTensor, InertialParams,
};
use serde_json::{Map, Value, json};
use std::io::Read;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut text = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut text) {
        eprintln!("error: cannot read stdin: {e}");
        return ExitCode::from(2);
    }
    match run(&text) {
        Ok(out) => {
            // A closed pipe (`| head`) is not worth a panic.
            use std::io::Write as _;
            match writeln!(std::io::stdout(), "{out}") {
                Ok(()) => ExitCode::SUCCESS,
                Err(_) => ExitCode::FAILURE,
            }
        }
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run(text: &str) -> Result<Value, String> {
    let input: Value = serde_json::from_str(text).map_err(|e| {
        let place = format!(" at line {} column {}", e.line(), e.column());
        let msg = e.to_string();
        format!(
            "invalid JSON{place}: {}",
            msg.strip_suffix(&place).unwrap_or(&msg)
        )
    })?;
    let root = input.as_object().ok_or("the input must be a JSON object")?;
    let q = vec6(root, "q")?;
    let qd = vec6(root, "qd")?;
    let qdd = vec6(root, "qdd")?;
    let g = geometry(object(root, "geometry", "")?)?;
    let g0 = match root.get("g0") {
        Some(v) => v.as_f64().ok_or("`g0` must be a number")?,
        None => DynamicParams::STANDARD_GRAVITY,
    };
    // With masses and inertia everything is known; with `p` the gravity parameters come
    // from `pg` if given, and without them the outputs that need G are left out.
    let (p, pg) = match root.get("p") {
        Some(v) => {
            let p = base_params(v.as_object().ok_or("`p` must be an object {\"p1\": …}")?)?;
            let pg = match root.get("pg") {
                Some(v) => Some(gravity_params(
                    v.as_object().ok_or("`pg` must be an object {\"pg1\": …}")?,
                )?),
                None => None,
            };
            (p, pg)
        }
        None => {
            let ip = inertials(root)?;
            (
                dynamics_gen::base_parameters(&g, &ip),
                Some(dynamics_gen::gravity_parameters(&g, &ip)),
            )
        }
    };
    let tau_in = match root.get("tau") {
        Some(_) => Some(vec6(root, "tau")?),
        None => None,
    };
    let m = dynamics_gen::mass_matrix(&q.into(), &p);
    let qd_v = nalgebra::Vector6::from(qd);
    let c = dynamics_gen::coriolis_matrix(&q.into(), &qd_v, &p);
    let bias = c * qd_v;
    let k = dynamics_gen::link_kinematics(&q.into(), &qd.into(), &qdd.into(), &g);
    let rows = |v: &[nalgebra::Vector3<f64>]| {
        v.iter()
            .map(|x| json!([x[0], x[1], x[2]]))
            .collect::<Vec<_>>()
    };
    let mut p_out = Map::new();
    for (n, v) in BaseParams::NAMES.iter().zip(p.to_array()) {
        p_out.insert((*n).to_string(), json!(v));
    }
    let mut out = json!({
        "p": p_out,
        "M": (0..6).map(|i| (0..6).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "C": (0..6).map(|i| (0..6).map(|j| c[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "c": bias.iter().copied().collect::<Vec<_>>(),
        "omega": rows(&k.omega),
        "epsilon": rows(&k.epsilon),
        "a_com": rows(&k.a_com),
        "a_tool": [k.a_tool[0], k.a_tool[1], k.a_tool[2]],
    });
    let y = dynamics_gen::regressor(&q.into(), &qd.into(), &qdd.into(), g0);
    out["Y"] = json!(
        (0..6)
            .map(|i| (0..y.ncols()).map(|j| y[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    );
    if let Some(pg) = pg {
        let params = DynamicParams {
            base: p,
            gravity: pg,
            g0,
        };
        let mut pg_out = Map::new();
        for (n, v) in GravityParams::NAMES.iter().zip(pg.to_array()) {
            pg_out.insert((*n).to_string(), json!(v));
        }
        out["pg"] = Value::Object(pg_out);
        out["G"] = json!(
            dynamics_gen::gravity_torques(&q.into(), &params)
                .iter()
                .copied()
                .collect::<Vec<_>>()
        );
        out["tau"] = json!(
            dynamics_gen::inverse_dynamics(&q.into(), &qd.into(), &qdd.into(), &params)
                .iter()
                .copied()
                .collect::<Vec<_>>()
        );
        if let Some(tau) = tau_in {
            let qdd = dynamics_gen::forward_dynamics(&q.into(), &qd.into(), &tau.into(), &params)
                .map_err(|e| e.to_string())?;
            out["qdd"] = json!(qdd.iter().copied().collect::<Vec<_>>());
        }
    }
    Ok(out)
}

fn gravity_params(o: &Map<String, Value>) -> Result<GravityParams, String> {
    let mut a = [0.0; GravityParams::LEN];
    for (slot, name) in a.iter_mut().zip(GravityParams::NAMES) {
        *slot = number(o, name, "pg.")?;
    }
    Ok(GravityParams::from_array(a))
}

fn object<'a>(
    parent: &'a Map<String, Value>,
    key: &str,
    path: &str,
) -> Result<&'a Map<String, Value>, String> {
    match parent.get(key) {
        Some(Value::Object(o)) => Ok(o),
        Some(_) => Err(format!("`{path}{key}` must be an object")),
        None => Err(format!("missing key `{path}{key}`")),
    }
}

fn number(parent: &Map<String, Value>, key: &str, path: &str) -> Result<f64, String> {
    match parent.get(key) {
        Some(v) => v.as_f64().ok_or(format!("`{path}{key}` must be a number")),
        None => Err(format!("missing key `{path}{key}`")),
    }
}

fn vec6(root: &Map<String, Value>, key: &str) -> Result<[f64; 6], String> {
    let err = || format!("`{key}` must be an array of 6 numbers");
    let a = root
        .get(key)
        .ok_or(format!("missing key `{key}`"))?
        .as_array()
        .ok_or_else(err)?;
    if a.len() != 6 {
        return Err(err());
    }
    let mut out = [0.0; 6];
    for (o, v) in out.iter_mut().zip(a) {
        *o = v.as_f64().ok_or_else(err)?;
    }
    Ok(out)
}

fn geometry(o: &Map<String, Value>) -> Result<Geometry, String> {
    let n = |k: &str| number(o, k, "geometry.");
    Ok(Geometry {
        a1: n("a1")?,
        a2: n("a2")?,
        a3: n("a3")?,
        d4: n("d4")?,
        d7: n("d7")?,
        x_s2: n("xS2")?,
        y_s2: n("yS2")?,
        x_s3: n("xS3")?,
        y_s3: n("yS3")?,
        z_s4: n("zS4")?,
        z_s6: n("zS6")?,
        x_ct: n("xcT")?,
        y_ct: n("ycT")?,
        z_ct: n("zcT")?,
    })
}

fn inertials(root: &Map<String, Value>) -> Result<InertialParams, String> {
    let masses = object(root, "masses", "")
        .map_err(|e| format!("{e} (or give `p` instead of `masses` and `inertia`)"))?;
    let inertia = object(root, "inertia", "")?;
    let m = |k: &str| number(masses, k, "masses.");
    let t = |k: &str| -> Result<InertiaTensor, String> {
        let o = object(inertia, k, "inertia.")?;
        let path = format!("inertia.{k}.");
        let e = |e: &str| number(o, e, &path);
        Ok(InertiaTensor {
            xx: e("xx")?,
            yy: e("yy")?,
            zz: e("zz")?,
            xy: e("xy")?,
            xz: e("xz")?,
            yz: e("yz")?,
        })
    };
    Ok(InertialParams {
        m1: m("m1")?,
        m2: m("m2")?,
        m3: m("m3")?,
        m4: m("m4")?,
        m5: m("m5")?,
        m6: m("m6")?,
        m_t: m("mT")?,
        i1: t("I1")?,
        i2: t("I2")?,
        i3: t("I3")?,
        i4: t("I4")?,
        i5: t("I5")?,
        i6: t("I6")?,
        i_t: t("IT")?,
    })
}

fn base_params(o: &Map<String, Value>) -> Result<BaseParams, String> {
    let mut a = [0.0; BaseParams::LEN];
    for (slot, name) in a.iter_mut().zip(BaseParams::NAMES) {
        *slot = number(o, name, "p.")?;
    }
    Ok(BaseParams::from_array(a))
}
