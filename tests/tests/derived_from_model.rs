//! What `codegen::derive` builds from the model section (`spec/model.eqs`) by the
//! Newton–Euler recursions, evaluated from its DAG: the kinematics against the independent
//! physics reference and against the spec's corrected Part A through the interpreter (and
//! the printed forms the spec corrects must disagree with them); τ and M against the
//! reference's RNEA and Jacobian mass matrix, in physical parameters; and exactly, in the
//! normal form of `codegen::prove`: every corrected Part A component proven equal to the
//! derived one, every printed erratum proven wrong with its exact difference.

use codegen::dag::{Dag, NodeId};
use codegen::derive::dynamics::{gravity_from_potential, inverse_dynamics, mass_matrix};
use codegen::derive::kinematics::{Kinematics, link_kinematics};
use codegen::lower::Lowerer;
use codegen::prove::normal_form::{Poly, Substitution, Var};
use codegen::prove::{
    Verdict, christoffel, compare, definition_forms, node_forms, parameter_substitution,
};
use dynamics_gen::{Geometry, InertialParams};
use dynamics_spec::{
    Evaluator, GEOMETRY, Group, InputId, InputKind, Printed, Spec, TENSOR_ENTRIES, load_appendix,
};
use dynamics_tests::oracle::{bodies, close, geometry_by_name, set_geometry, set_joints};
use dynamics_tests::reference::{self, random_geometry, random_inertials};
use dynamics_tests::rng::Rng;
use nalgebra::Vector3;

const STATES: usize = 1000;
const TOL: f64 = 1e-12;

struct State {
    q: [f64; 6],
    qd: [f64; 6],
    qdd: [f64; 6],
    g: Geometry,
    ip: InertialParams,
    g0: f64,
}

fn states(seed: u64) -> Vec<State> {
    let mut rng = Rng::new(seed);
    (0..STATES)
        .map(|_| State {
            q: rng.angles(),
            qd: rng.vec6(-2.0, 2.0),
            qdd: rng.vec6(-5.0, 5.0),
            g: random_geometry(&mut rng),
            ip: random_inertials(&mut rng),
            g0: rng.uniform(0.0, 20.0),
        })
        .collect()
}

/// The value of an input symbol in a state (by the spec's names, not the generator's).
fn value(s: &State, id: InputId) -> f64 {
    let geometry = geometry_by_name(&s.g);
    match id.kind() {
        InputKind::Q(i) => s.q[usize::from(i) - 1],
        InputKind::Qd(i) => s.qd[usize::from(i) - 1],
        InputKind::Qdd(i) => s.qdd[usize::from(i) - 1],
        InputKind::Geometry(k) => {
            let name = GEOMETRY[usize::from(k)];
            geometry
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(f64::NAN, |(_, v)| *v)
        }
        InputKind::Mass(b) => bodies(&s.ip)[usize::from(b) - 1].1,
        InputKind::Inertia(b, e) => {
            let t = bodies(&s.ip)[usize::from(b) - 1].2;
            match TENSOR_ENTRIES[usize::from(e)] {
                "xx" => t.xx,
                "yy" => t.yy,
                "zz" => t.zz,
                "xy" => t.xy,
                "xz" => t.xz,
                _ => t.yz,
            }
        }
        InputKind::GravityMagnitude => s.g0,
        _ => f64::NAN,
    }
}

/// The derived DAG and, per body of the model, the nodes of ω, ε and a_S (9 roots).
fn derived(spec: &Spec) -> (Dag, Vec<NodeId>) {
    let model = spec.model.as_ref().expect("the appendix has a model");
    let mut lowerer = Lowerer::new(spec);
    let k: Kinematics = link_kinematics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let roots = k
        .bodies
        .iter()
        .flat_map(|b| [b.omega, b.epsilon, b.a_com])
        .flat_map(|v| v.0)
        .collect();
    (lowerer.dag, roots)
}

fn vec3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

#[test]
fn derived_kinematics_match_the_reference() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let (dag, roots) = derived(&spec);
    assert_eq!(roots.len(), 7 * 9, "six links and the tool");
    let mut worst = 0.0f64;
    for s in states(11) {
        let got = dag.eval(&roots, &|id| value(&s, id));
        let r = reference::kinematics(&s.q, &s.qd, &s.qdd, &s.g);
        for (kind, want) in [
            (0usize, {
                let mut w = r.omega.to_vec();
                w.push(r.omega[5]);
                w
            }),
            (1, {
                let mut e = r.epsilon.to_vec();
                e.push(r.epsilon[5]);
                e
            }),
            (2, {
                let mut a = r.a_com.to_vec();
                a.push(r.a_tool);
                a
            }),
        ] {
            // The magnitude of this quantity over all bodies, so that a component that
            // cancels to nearly zero is compared at the scale of its terms.
            let scale = want.iter().map(|v| v.amax()).fold(1e-300, f64::max);
            for (b, w) in want.iter().enumerate() {
                let at = b * 9 + kind * 3;
                let g = vec3(&got[at..at + 3]);
                let err = (g - w).amax() / scale;
                worst = worst.max(err);
                assert!(
                    err <= TOL,
                    "body {b}, quantity {kind} (ω, ε, a_S): derived {g:?}, reference {w:?}, \
                     relative error {err:e} at q = {:?}",
                    s.q
                );
            }
        }
    }
    eprintln!(
        "derived kinematics vs reference: worst relative error {worst:e} over {STATES} states"
    );
}

/// The Part A definitions in the model's body order: ω, ε, a_S of links 1–6, then a_ST.
fn part_a(spec: &Spec) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for b in 1..=7 {
        for (kind, prefix) in ["omega", "eps", "aS"].iter().enumerate() {
            let name = match (b, kind) {
                (7, 2) => "aST".to_string(),
                (7, _) => format!("{prefix}6"),
                _ => format!("{prefix}{b}"),
            };
            let index = spec
                .index_of(&name)
                .unwrap_or_else(|| panic!("{name} in the spec"));
            v.push((index, (b - 1) * 9 + kind * 3));
        }
    }
    v
}

#[test]
fn derived_kinematics_match_the_corrected_part_a() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let (dag, roots) = derived(&spec);
    let defs = part_a(&spec);
    let mut ev = Evaluator::new(&spec);
    let mut worst = 0.0f64;
    for s in states(12) {
        let got = dag.eval(&roots, &|id| value(&s, id));
        set_joints(&mut ev, &s.q, &s.qd, &s.qdd);
        set_geometry(&mut ev, &s.g);
        for &(def, at) in &defs {
            let want = ev.eval_def(def);
            let scale = ev.scale_def(def);
            for c in 0..3 {
                let err = (got[at + c] - want[c]).abs() / scale[c].max(1e-300);
                worst = worst.max(err);
                assert!(
                    close(got[at + c], want[c], scale[c], TOL),
                    "{}[{c}]: derived {}, interpreter {} at q = {:?}",
                    spec.defs[def].name,
                    got[at + c],
                    want[c],
                    s.q
                );
            }
        }
    }
    eprintln!("derived kinematics vs corrected Part A: worst relative error {worst:e}");
}

#[test]
fn printed_part_a_errata_disagree_with_the_derivation() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let (dag, roots) = derived(&spec);
    let defs = part_a(&spec);
    let states = states(13);
    let mut errata = 0;
    for &(def, at) in &defs {
        let d = &spec.defs[def];
        // Each printed form the spec corrects, alone: an output's or a local's (σ).
        let printed = d
            .outputs
            .iter()
            .enumerate()
            .filter(|(_, o)| o.erratum.is_some())
            .map(|(o, _)| (Printed::Output(def, o), format!("{}[{o}]", d.name)))
            .chain(
                d.locals
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| l.erratum.is_some())
                    .map(|(l, local)| {
                        (Printed::Local(def, l), format!("{} {}", d.name, local.name))
                    }),
            );
        for (which, what) in printed {
            errata += 1;
            let mut ev = Evaluator::new(&spec);
            ev.use_printed(which);
            let differs = states.iter().take(20).any(|s| {
                let got = dag.eval(&roots, &|id| value(s, id));
                set_joints(&mut ev, &s.q, &s.qd, &s.qdd);
                set_geometry(&mut ev, &s.g);
                let want = ev.eval_def(def);
                let scale = ev.scale_def(def);
                (0..3).any(|c| !close(got[at + c], want[c], scale[c], 1e-6))
            });
            assert!(
                differs,
                "the printed {what} is corrected in the spec but agrees with the derivation"
            );
        }
    }
    eprintln!("{errata} printed forms of Part A disagree with the derivation");
    assert!(
        errata >= 3,
        "Part A has errata of ω2, ω5, a_S6 …; found {errata}"
    );
}

/// max |a − b| / max(‖b‖∞, floor).
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn derived_inverse_dynamics_and_mass_matrix_match_the_reference() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let model = spec.model.as_ref().expect("the appendix has a model");
    let mut lowerer = Lowerer::new(&spec);
    let torques = inverse_dynamics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let joints: Vec<u8> = torques.tau.iter().map(|&(j, _)| j).collect();
    assert_eq!(joints, [1, 2, 3, 4, 5, 6], "one force per joint coordinate");
    let mut dag = lowerer.dag;
    let m = mass_matrix(&mut dag, &torques).unwrap_or_else(|e| panic!("{e}"));
    let tau_roots: Vec<NodeId> = torques.tau.iter().map(|&(_, t)| t).collect();
    let m_roots: Vec<NodeId> = m.iter().flatten().copied().collect();
    let (mut worst_tau, mut worst_m) = (0.0f64, 0.0f64);
    for s in states(14) {
        let tau = dag.eval(&tau_roots, &|id| value(&s, id));
        let want = reference::rnea(&s.q, &s.qd, &s.qdd, &s.g, &s.ip, s.g0);
        let e = rel_err(&tau, want.as_slice());
        worst_tau = worst_tau.max(e);
        assert!(
            e <= TOL,
            "τ derived {tau:?}, reference {want:?}: relative error {e:e} at q = {:?}",
            s.q
        );
        let mm = dag.eval(&m_roots, &|id| value(&s, id));
        let want = reference::mass_matrix(&s.q, &s.g, &s.ip);
        let want: Vec<f64> = (0..36).map(|k| want[(k / 6, k % 6)]).collect();
        let e = rel_err(&mm, &want);
        worst_m = worst_m.max(e);
        assert!(
            e <= TOL,
            "M derived vs reference: relative error {e:e} at q = {:?}",
            s.q
        );
    }
    eprintln!(
        "derived τ vs reference RNEA: worst {worst_tau:e}; derived M vs reference: worst {worst_m:e} ({STATES} states)"
    );
}

/// Normal forms of every derived Part A quantity, in the order of `derived`'s roots.
fn derived_forms(spec: &Spec) -> Vec<Poly> {
    let (dag, roots) = derived(spec);
    node_forms(&dag, &roots).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn corrected_part_a_is_proven_equal_to_the_derivation() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let derived = derived_forms(&spec);
    let mut proven = 0;
    for (def, at) in part_a(&spec) {
        let d = &spec.defs[def];
        let forms =
            definition_forms(d, false, &Substitution::default()).unwrap_or_else(|e| panic!("{e}"));
        for (c, form) in forms.iter().enumerate() {
            match compare(form, &derived[at + c]).unwrap_or_else(|e| panic!("{e}")) {
                Verdict::Equal => proven += 1,
                Verdict::Different(diff) => panic!(
                    "{}[{c}] ({}) as corrected is not the derived one: corrected − derived = {diff}",
                    d.name, d.outputs[c].label
                ),
            }
        }
    }
    // Six links and the tool, ω, ε and a_S each (the tool's ω and ε are ω6 and ε6 again).
    assert_eq!(
        proven,
        7 * 3 * 3,
        "every component of ω, ε, a_S of six links and a_ST"
    );
}

#[test]
fn printed_part_a_errata_are_proven_wrong_with_their_exact_difference() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let derived = derived_forms(&spec);
    let mut wrong = Vec::new();
    let mut seen = Vec::new();
    for (def, at) in part_a(&spec) {
        // The tool's ω and ε are link 6's definitions again.
        if seen.contains(&def) {
            continue;
        }
        seen.push(def);
        let d = &spec.defs[def];
        let has_erratum = d.outputs.iter().any(|o| o.erratum.is_some())
            || d.locals.iter().any(|l| l.erratum.is_some());
        let forms =
            definition_forms(d, true, &Substitution::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut differs = false;
        for (c, form) in forms.iter().enumerate() {
            if let Verdict::Different(diff) =
                compare(form, &derived[at + c]).unwrap_or_else(|e| panic!("{e}"))
            {
                differs = true;
                wrong.push(format!("{}[{c}]: printed − derived = {diff}", d.name));
            }
        }
        assert_eq!(
            differs, has_erratum,
            "{}: the spec corrects it exactly when its printed form is proven wrong",
            d.name
        );
    }
    eprintln!("{}", wrong.join("\n"));
    // The known case: ω2 x is printed with c3 instead of c2.
    let omega2 = spec.get("omega2").expect("omega2");
    let printed =
        definition_forms(omega2, true, &Substitution::default()).unwrap_or_else(|e| panic!("{e}"));
    let Verdict::Different(diff) =
        compare(&printed[0], &derived[9]).unwrap_or_else(|e| panic!("{e}"))
    else {
        panic!("the printed ω2 x must be proven wrong")
    };
    let qd1 = Poly::var(Var::Input(InputId::of(InputKind::Qd(1)).expect("qd1")));
    let c3_minus_c2 = Poly::var(Var::Cos(3))
        .sub(&Poly::var(Var::Cos(2)))
        .expect("c3 − c2");
    assert_eq!(diff, qd1.mul(&c3_minus_c2).expect("product"), "got {diff}");
}

/// Every entry M_ij of the spec (upper triangle), with its place in the derived M.
fn mass_matrix_entries(spec: &Spec) -> Vec<(usize, usize, usize)> {
    let mut v = Vec::new();
    for i in 1..=6 {
        for j in i..=6 {
            let name = format!("M{i}{j}");
            let def = spec
                .index_of(&name)
                .unwrap_or_else(|| panic!("{name} in the spec"));
            v.push((def, i - 1, j - 1));
        }
    }
    v
}

/// The derived M (from τ = RNEA, M = ∂τ/∂q̈) in normal form, 6 × 6.
fn derived_mass_matrix(spec: &Spec) -> Vec<Vec<Poly>> {
    let model = spec.model.as_ref().expect("the appendix has a model");
    let mut lowerer = Lowerer::new(spec);
    let torques = inverse_dynamics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let mut dag = lowerer.dag;
    let m = mass_matrix(&mut dag, &torques).unwrap_or_else(|e| panic!("{e}"));
    m.iter()
        .map(|row| node_forms(&dag, row).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

#[test]
fn mass_matrix_is_proven_equal_as_corrected_and_wrong_as_printed() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let m = derived_mass_matrix(&spec);
    let entries = mass_matrix_entries(&spec);
    let derived: Vec<Poly> = entries.iter().map(|&(_, i, j)| m[i][j].clone()).collect();
    // M in physical parameters: the corrected base parameters substituted.
    let params =
        parameter_substitution(&spec, Group::BaseParams, false).unwrap_or_else(|e| panic!("{e}"));
    let mut proven = 0;
    let mut wrong = Vec::new();
    for (&(def, _, _), derived) in entries.iter().zip(&derived) {
        let d = &spec.defs[def];
        let corrected = definition_forms(d, false, &params).unwrap_or_else(|e| panic!("{e}"));
        match compare(&corrected[0], derived).unwrap_or_else(|e| panic!("{e}")) {
            Verdict::Equal => proven += 1,
            Verdict::Different(diff) => {
                panic!(
                    "{} as corrected is not the derived one: corrected − derived = {diff}",
                    d.name
                )
            }
        }
        let printed = definition_forms(d, true, &params).unwrap_or_else(|e| panic!("{e}"));
        let verdict = compare(&printed[0], derived).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            matches!(verdict, Verdict::Different(_)),
            d.outputs[0].erratum.is_some(),
            "{}: the spec corrects it exactly when its printed form is proven wrong",
            d.name
        );
        if let Verdict::Different(diff) = verdict {
            wrong.push(format!("{}: {} terms wrong", d.name, diff.len()));
        }
    }
    assert_eq!(proven, 21, "the upper triangle of M");
    eprintln!(
        "M: 21 entries proven equal as corrected; printed wrong: {}",
        wrong.join(", ")
    );
    // The printed p4 alone (with the corrected M11) is proven wrong in M11 by exactly −p32,
    // that is −a1·(d7·mT + m6·zS6 + mT·zcT).
    let printed_p =
        parameter_substitution(&spec, Group::BaseParams, true).unwrap_or_else(|e| panic!("{e}"));
    let m11 = spec.get("M11").expect("M11");
    let with_printed_p4 =
        definition_forms(m11, false, &printed_p).unwrap_or_else(|e| panic!("{e}"));
    let Verdict::Different(diff) =
        compare(&with_printed_p4[0], &derived[0]).unwrap_or_else(|e| panic!("{e}"))
    else {
        panic!("M11 with the printed p4 must be proven wrong")
    };
    let sym = |n: &str| {
        Poly::var(Var::Input(
            dynamics_spec::input_by_name(n).unwrap_or_else(|| panic!("{n}")),
        ))
    };
    let p32 = sym("d7")
        .mul(&sym("mT"))
        .and_then(|a| a.add(&sym("m6").mul(&sym("zS6"))?))
        .and_then(|a| a.add(&sym("mT").mul(&sym("zcT"))?))
        .and_then(|a| a.mul(&sym("a1")))
        .expect("p32");
    assert_eq!(diff, Poly::default().sub(&p32).expect("−p32"), "got {diff}");
}

/// M of the spec (upper triangle mirrored) in normal form, in physical parameters.
fn spec_mass_matrix(spec: &Spec, printed: bool, params: &Substitution) -> Vec<Vec<Poly>> {
    let mut m = vec![vec![Poly::default(); 6]; 6];
    for (def, i, j) in mass_matrix_entries(spec) {
        let form = definition_forms(&spec.defs[def], printed, params)
            .unwrap_or_else(|e| panic!("{e}"))
            .remove(0);
        m[j][i] = form.clone();
        m[i][j] = form;
    }
    m
}

#[test]
fn printed_coriolis_entries_are_compared_with_the_christoffel_symbols_of_both_ms() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let joints = [1, 2, 3, 4, 5, 6];
    let params =
        parameter_substitution(&spec, Group::BaseParams, false).unwrap_or_else(|e| panic!("{e}"));
    let true_c =
        christoffel(&derived_mass_matrix(&spec), &joints).unwrap_or_else(|e| panic!("{e}"));
    let printed_m = spec_mass_matrix(&spec, true, &params);
    let inherited_c = christoffel(&printed_m, &joints).unwrap_or_else(|e| panic!("{e}"));
    let (mut equal, mut inherited, mut own) = (Vec::new(), Vec::new(), Vec::new());
    // A Coriolis matrix is not unique: a printed row that differs from Christoffel's may
    // still give the true C q̇. Rows whose C q̇ is proven right:
    let mut right_rows = Vec::new();
    for i in 0..6 {
        let (mut cqd, mut true_cqd) = (Poly::default(), Poly::default());
        for j in 0..6 {
            let name = format!("C{}{}", i + 1, j + 1);
            let d = spec
                .get(&name)
                .unwrap_or_else(|| panic!("{name} in the spec"));
            let c = definition_forms(d, false, &params)
                .unwrap_or_else(|e| panic!("{e}"))
                .remove(0);
            let qd = Poly::var(Var::Input(
                InputId::of(InputKind::Qd(j as u8 + 1)).expect("qd"),
            ));
            cqd = cqd.add(&c.mul(&qd).expect("C q̇")).expect("C q̇");
            true_cqd = true_cqd
                .add(&true_c[i][j].mul(&qd).expect("C q̇"))
                .expect("C q̇");
            match compare(&c, &true_c[i][j]).unwrap_or_else(|e| panic!("{e}")) {
                Verdict::Equal => equal.push(name),
                Verdict::Different(diff) => {
                    match compare(&c, &inherited_c[i][j]).unwrap_or_else(|e| panic!("{e}")) {
                        Verdict::Equal => inherited.push(name),
                        Verdict::Different(own_diff) => own.push(format!(
                            "{name} ({} terms from the true C, {} from the printed M's)",
                            diff.len(),
                            own_diff.len()
                        )),
                    }
                }
            }
        }
        if compare(&cqd, &true_cqd).unwrap_or_else(|e| panic!("{e}")) == Verdict::Equal {
            right_rows.push(i + 1);
        }
    }
    eprintln!("rows of the printed C whose C q̇ is proven right: {right_rows:?}");
    eprintln!(
        "printed C: proven equal to Christoffel(true M): {equal:?}; equal to Christoffel(printed M), errors inherited from M: {inherited:?}; the paper's own errors: {own:?}"
    );
    // The sampled verification (ERRATA.md) finds exactly these three agreeing.
    assert_eq!(equal, ["C22", "C55", "C66"]);
    assert_eq!(equal.len() + inherited.len() + own.len(), 36);
}

#[test]
fn derived_gravity_section_is_proven_equal_to_the_torques_at_rest_and_to_the_potential() {
    let spec = load_appendix().unwrap_or_else(|d| panic!("{d}"));
    let model = spec.model.as_ref().expect("the appendix has a model");
    let mut lowerer = Lowerer::new(&spec);
    let torques = inverse_dynamics(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let potential = gravity_from_potential(&mut lowerer, model).unwrap_or_else(|e| panic!("{e}"));
    let roots: Vec<NodeId> = torques.tau.iter().map(|&(_, t)| t).collect();
    let tau = node_forms(&lowerer.dag, &roots).unwrap_or_else(|e| panic!("{e}"));
    let roots: Vec<NodeId> = potential.tau.iter().map(|&(_, t)| t).collect();
    let from_potential = node_forms(&lowerer.dag, &roots).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(from_potential.len(), 6);
    // G = τ(q, 0, 0): the model's gravity is in τ; velocities and accelerations set to zero.
    let moving = |v: Var| matches!(v, Var::Input(id) if matches!(id.kind(), InputKind::Qd(_) | InputKind::Qdd(_)));
    let pg = parameter_substitution(&spec, Group::GravityParams, false)
        .unwrap_or_else(|e| panic!("{e}"));
    for (i, tau_i) in tau.iter().enumerate() {
        let name = format!("G{}", i + 1);
        let d = spec
            .get(&name)
            .unwrap_or_else(|| panic!("{name} in the spec"));
        let g = definition_forms(d, false, &pg)
            .unwrap_or_else(|e| panic!("{e}"))
            .remove(0);
        let at_rest = tau_i.with_zero(moving);
        assert!(
            !at_rest.is_zero() || i == 0,
            "gravity acts on joint {}",
            i + 1
        );
        match compare(&g, &at_rest).unwrap_or_else(|e| panic!("{e}")) {
            Verdict::Equal => {}
            Verdict::Different(diff) => panic!("{name}: spec − τ at rest = {diff}"),
        }
        match compare(&g, &from_potential[i]).unwrap_or_else(|e| panic!("{e}")) {
            Verdict::Equal => {}
            Verdict::Different(diff) => panic!("{name}: spec − ∂V/∂q = {diff}"),
        }
    }
}
