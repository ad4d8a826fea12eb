//! Functions derived from the spec rather than transcribed: C(q, q̇) by Christoffel
//! symbols of M, Ṁ, the bias vector, inverse dynamics and the identification regressor.
//! All of them differentiate the DAG of the corrected M (and G) symbolically.

use crate::emit::{FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{GeneratedFunction, dag, finish, finish_with, ldlt, lower};
use dynamics_spec::{Definition, Group, InputId, InputKind, Spec};
use std::collections::HashMap;

/// Every derived function the spec allows (C and Ṁ need M; the rest also need G).
pub(crate) fn all(spec: &Spec) -> Result<Vec<GeneratedFunction>, String> {
    // M and its derivatives are computed once; each function works on its own copy.
    let Some(md) = mass_derivatives(spec) else {
        return Ok(Vec::new());
    };
    // The functions are independent: generate them on all cores, collect them in order.
    let (coriolis, mdot, inverse, bias, derivatives, regressor, minv, fwd) =
        std::thread::scope(|s| {
            let c = crate::spawn(s, || generate_coriolis(md.clone()));
            let d = crate::spawn(s, || generate_mass_matrix_dot(md.clone()));
            let i = crate::spawn(s, || generate_torques(spec, md.clone(), Torques::Inverse));
            let b = crate::spawn(s, || generate_torques(spec, md.clone(), Torques::Bias));
            let j = crate::spawn(s, || generate_torque_derivatives(spec, md.clone()));
            let n = crate::spawn(s, || generate_mass_matrix_inverse(spec));
            let f = crate::spawn(s, || generate_forward_dynamics(spec, md.clone()));
            let r = generate_regressor(spec, md.clone());
            // A generator thread only panics on a bug in codegen; surface it as an error.
            let join = |h: std::thread::ScopedJoinHandle<'_, Generated>| {
                h.join()
                    .map_err(|_| "a code generation thread panicked".to_string())?
                    .transpose()
            };
            Ok::<_, String>((
                join(c)?,
                join(d)?,
                join(i)?,
                join(b)?,
                join(j)?,
                r,
                join(n)?,
                join(f)?,
            ))
        })?;
    let regressor = regressor.transpose()?;
    Ok([
        coriolis,
        mdot,
        inverse,
        bias,
        derivatives,
        regressor,
        minv,
        fwd,
    ]
    .into_iter()
    .flatten()
    .collect())
}

/// A derived function, `None` when the spec lacks what it needs, or the error that stopped it.
type Generated = Option<Result<GeneratedFunction, String>>;

/// The first parameter input (p_k or pg_k) that `id` depends on, if any.
fn parameter_in(dag: &dag::Dag, id: dag::NodeId) -> Option<InputId> {
    dag.reachable(&[id])
        .into_iter()
        .find_map(|n| match dag.node(n) {
            dag::Node::Input(i)
                if matches!(
                    i.kind(),
                    InputKind::BaseParam(_) | InputKind::GravityParam(_)
                ) =>
            {
                Some(*i)
            }
            _ => None,
        })
}

/// Which torque function to emit.
#[derive(Clone, Copy, PartialEq)]
enum Torques {
    /// τ = M q̈ + C q̇ + G
    Inverse,
    /// C q̇ + G
    Bias,
}

/// The nodes of τ (or of C q̇ + G, without the M q̈ term) in the DAG of `md`, which must
/// also hold G. C q̇ is written as Ṁ q̇ − ½ q̇ᵀ (∂M/∂q_k) q̇, which equals C q̇ for the
/// Christoffel C, with the directional derivatives ∂(M q̇)/∂q_i shared by both terms.
fn torque_nodes(
    md: &mut MassDerivatives,
    g: &[dag::NodeId; 6],
    with_inertia: bool,
) -> [dag::NodeId; 6] {
    let dag = &mut md.dag;
    let d = &md.d;
    let qd: Vec<dag::NodeId> = (0..6).map(|i| qd_node(dag, i)).collect();
    let qdd: Vec<dag::NodeId> = (0..6).map(|i| qdd_node(dag, i)).collect();
    // g[i][k] = ∂(M q̇)_k/∂q_i = Σ_l ∂_i M_kl q̇_l, shared by both terms below:
    // c_k = Σ_i q̇_i g[i][k] − ½ Σ_j q̇_j g[k][j]   (Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q_k).
    let gd: Vec<Vec<dag::NodeId>> = (0..6)
        .map(|i| {
            (0..6)
                .map(|k| {
                    let terms: Vec<dag::NodeId> =
                        (0..6).map(|l| dag.mul(&[d[i][k][l], qd[l]])).collect();
                    dag.add(&terms)
                })
                .collect()
        })
        .collect();
    let half = dag.constant(-0.5);
    std::array::from_fn(|k| {
        let mut terms = vec![g[k]];
        for j in 0..6 {
            if with_inertia {
                terms.push(dag.mul(&[md.m[k][j], qdd[j]]));
            }
            terms.push(dag.mul(&[gd[j][k], qd[j]]));
            terms.push(dag.mul(&[half, gd[k][j], qd[j]]));
        }
        dag.add(&terms)
    })
}

/// The gravity torques G1…G6 lowered into the DAG of `md` (zeros if the spec has no G).
fn gravity_nodes(spec: &Spec, md: &mut MassDerivatives) -> Option<[dag::NodeId; 6]> {
    let defs: Vec<(usize, &Definition)> = spec.group(Group::Gravity).collect();
    if defs.len() != 6 {
        return None;
    }
    let mut lowerer = lower::Lowerer::with_dag(spec, std::mem::take(&mut md.dag));
    let nodes: Vec<dag::NodeId> = defs
        .iter()
        .map(|(i, _)| lowerer.definition(*i)[0])
        .collect();
    md.dag = lowerer.dag;
    Some(std::array::from_fn(|k| nodes[k]))
}

fn generate_torques(spec: &Spec, mut md: MassDerivatives, which: Torques) -> Generated {
    let g = gravity_nodes(spec, &mut md)?;
    let tau = torque_nodes(&mut md, &g, which == Torques::Inverse);
    let (first, last, file) = md.source.clone();
    let (name, field, summary, what) = match which {
        Torques::Inverse => (
            "inverse_dynamics",
            "tau",
            "Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q), in one function with shared subexpressions",
            "τ",
        ),
        Torques::Bias => (
            "bias_forces",
            "bias",
            "The bias forces C(q, q̇) q̇ + G(q): the torques at zero joint acceleration",
            "C q̇ + G",
        ),
    };
    let plan = FunctionPlan {
        lanes: None,
        name: name.into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            format!(" M from ({first})–({last}) (`{file}`); C q̇ from the Christoffel symbols of M, computed as"),
            " Ṁ q̇ − ½ q̇ᵀ (∂M/∂q_k) q̇; G from the gravity section derived here (not in the paper).".to_string(),
            " Branch-free and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".to_string(),
        ],
        params: if which == Torques::Inverse {
            vec![Param::Q, Param::Qd, Param::Qdd, Param::BaseParams, Param::GravityParams, Param::GravityMagnitude]
        } else {
            vec![Param::Q, Param::Qd, Param::BaseParams, Param::GravityParams, Param::GravityMagnitude]
        },
        output_struct: if which == Torques::Inverse { "InverseDynamics".into() } else { "BiasForces".into() },
        struct_doc: vec![format!(" Outputs of [`{name}`].")],
        define_struct: true,
        outputs: vec![OutputValue {
            field: field.into(),
            nodes: tau.to_vec(),
            doc: format!(" {what} for joints 1–6."),
            comments: (1..=6).map(|k| format!("{what}, joint {k}")).collect(),
        }],
    };
    Some(finish(
        name,
        summary,
        "use super::base_parameters::BaseParams; use super::gravity_parameters::GravityParams;",
        &md.dag,
        &plan,
        OpCount::default(),
        proc_macro2::TokenStream::new(),
    ))
}

/// ∂τ/∂q and ∂τ/∂q̇ of the torques `tau`, row-major (entry 6k + i is ∂τ_{k+1}/∂x_{i+1}),
/// by symbolic differentiation of their DAG, one memo per variable so that shared
/// subterms differentiate once.
pub(crate) fn torque_jacobians(dag: &mut dag::Dag, tau: &[dag::NodeId]) -> [Vec<dag::NodeId>; 2] {
    [jacobian(dag, tau, false), jacobian(dag, tau, true)]
}

/// ∂τ/∂q (or with `velocity` ∂τ/∂q̇) of the torques `tau`, row-major, as
/// [`torque_jacobians`].
fn jacobian(dag: &mut dag::Dag, tau: &[dag::NodeId], velocity: bool) -> Vec<dag::NodeId> {
    let mut by = vec![dag::NodeId(0); 36];
    for i in 0..6u8 {
        let joint = i + 1;
        let mut memo = HashMap::new();
        for (k, &t) in tau.iter().enumerate() {
            by[6 * k + usize::from(i)] = if velocity {
                // Joint 0 names no sine or cosine: q̇ is the only variable.
                let is_qd = move |id: InputId| id.kind() == InputKind::Qd(joint);
                dag.diff(t, 0, &is_qd, &mut memo)
            } else {
                let is_q = move |id: InputId| lower::joint_of(id) == Some(joint);
                dag.diff(t, joint, &is_q, &mut memo)
            };
        }
    }
    by
}

/// The two outputs of a function of ∂τ/∂q and ∂τ/∂q̇ (36 entries each, row-major), with
/// `how` saying where they come from in each entry's traceability comment.
pub(crate) fn jacobian_outputs(jacobians: [Vec<dag::NodeId>; 2], how: &str) -> Vec<OutputValue> {
    let [by_q, by_qd] = jacobians;
    [("dtau_dq", "q", by_q), ("dtau_dqd", "q̇", by_qd)]
        .into_iter()
        .map(|(field, x, nodes)| OutputValue {
            field: field.into(),
            nodes,
            doc: format!(" ∂τ/∂{x}, row-major: entry 6k + i is ∂τ_(k+1)/∂{x}_(i+1)."),
            comments: (0..36)
                .map(|e| format!("∂τ{}/∂{x}{}: {how}", e / 6 + 1, e % 6 + 1))
                .collect(),
        })
        .collect()
}

/// ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics in base parameters, from two forms in one DAG:
/// the derived τ differentiated as a whole, and the assembly ∂τ/∂q_i = ∂M/∂q_i q̈ +
/// ∂(C q̇ + G)/∂q_i with ∂τ/∂q̇ = 2C (for the Christoffel C, C q̇ = Σ Γ_kij q̇_i q̇_j with
/// Γ symmetric in i, j). The cheaper, as emitted, is generated.
fn generate_torque_derivatives(spec: &Spec, mut md: MassDerivatives) -> Generated {
    let g = gravity_nodes(spec, &mut md)?;
    let tau = torque_nodes(&mut md, &g, true);
    let bias = torque_nodes(&mut md, &g, false);
    let whole = torque_jacobians(&mut md.dag, &tau);
    let assembled = {
        let dag = &mut md.dag;
        let qdd: Vec<dag::NodeId> = (0..6).map(|i| qdd_node(dag, i)).collect();
        let dbias = jacobian(dag, &bias, false);
        let by_q: Vec<dag::NodeId> = (0..36)
            .map(|e| {
                let (k, i) = (e / 6, e % 6);
                let mut terms: Vec<dag::NodeId> =
                    (0..6).map(|j| dag.mul(&[md.d[i][k][j], qdd[j]])).collect();
                terms.push(dbias[e]);
                dag.add(&terms)
            })
            .collect();
        let c = coriolis_nodes(dag, &md.d);
        let two = dag.constant(2.0);
        let by_qd: Vec<dag::NodeId> = (0..36).map(|e| dag.mul(&[two, c[e / 6][e % 6]])).collect();
        [by_q, by_qd]
    };
    let (first, last, file) = md.source.clone();
    let name = "inverse_dynamics_derivatives";
    let summary = "The derivatives ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics (∂τ/∂q̈ is M)";
    let plan = |outputs| {
        FunctionPlan {
            lanes: None,
        name: name.into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            format!(" τ = M q̈ + C q̇ + G with M from ({first})–({last}) (`{file}`), C by Christoffel symbols of M and"),
            " G from the gravity section derived here, differentiated symbolically by codegen. Branch-free".to_string(),
            " and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".to_string(),
        ],
        params: vec![Param::Q, Param::Qd, Param::Qdd, Param::BaseParams, Param::GravityParams, Param::GravityMagnitude],
        output_struct: "InverseDynamicsDerivatives".into(),
        struct_doc: vec![format!(" Outputs of [`{name}`]: two 6 × 6 matrices, row-major.")],
        define_struct: true,
        outputs,
    }
    };
    let forms = vec![
        crate::candidates::Form {
            name: "∂ of τ",
            plan: plan(jacobian_outputs(whole, "∂ of τ")),
            expand: true,
        },
        crate::candidates::Form {
            name: "∂M q̈ + ∂(C q̇ + G), 2C",
            plan: plan(jacobian_outputs(assembled, "∂M q̈ + ∂(C q̇ + G), ∂τ/∂q̇ = 2C")),
            expand: true,
        },
    ];
    let (plan, emitted, candidates) = crate::candidates::cheapest(&md.dag, forms, &[])?;
    let f = crate::finish_emitted(
        name,
        summary,
        "use super::base_parameters::BaseParams; use super::gravity_parameters::GravityParams;",
        &md.dag,
        &plan,
        OpCount::default(),
        emitted,
        proc_macro2::TokenStream::new(),
    );
    Some(f.map(|mut f| {
        f.stats.candidates = candidates;
        f
    }))
}

/// The identification regressor Y(q, q̇, q̈) with τ = Y π, π = (p1…p51, pg1…): column k is
/// ∂τ/∂π_k, taken symbolically from the DAG of τ (τ is linear in π).
fn generate_regressor(spec: &Spec, mut md: MassDerivatives) -> Generated {
    let g = gravity_nodes(spec, &mut md)?;
    let tau = torque_nodes(&mut md, &g, true);
    let mut params: Vec<(String, InputId)> = Vec::new();
    for k in (1..=51u8).filter(|&k| k != 8) {
        if let Some(id) = InputId::of(InputKind::BaseParam(k)) {
            params.push((format!("p{k}"), id));
        }
    }
    for (_, def) in spec.group(Group::GravityParams) {
        if let Some(id) = dynamics_spec::input_by_name(&def.name) {
            params.push((def.name.clone(), id));
        }
    }
    let dag = &mut md.dag;
    let mut rows = Vec::new();
    for (k, &t) in tau.iter().enumerate() {
        let mut row = Vec::with_capacity(params.len());
        for (name, id) in &params {
            let target = *id;
            let is_var = move |i: InputId| i == target;
            let column = dag.diff(t, 0, &is_var, &mut std::collections::HashMap::new());
            // τ must be linear in the parameters, or there is no regressor: a product of
            // two parameters in the spec (a transcription slip) is reported, not emitted.
            if let Some(other) = parameter_in(dag, column) {
                return Some(Err(format!(
                    "τ{} is not linear in the parameters: ∂τ{}/∂{name} still depends on {}; look for a product of parameters in M or G",
                    k + 1,
                    k + 1,
                    other.name()
                )));
            }
            row.push(column);
        }
        rows.push(OutputValue {
            field: format!("y{}", k + 1),
            nodes: row,
            doc: format!(
                " Row {} of Y: ∂τ{}/∂π for π in the order of [`REGRESSOR_PARAMS`].",
                k + 1,
                k + 1
            ),
            comments: params
                .iter()
                .map(|(name, _)| format!("∂τ{}/∂{name}", k + 1))
                .collect(),
        });
    }
    let n = proc_macro2::Literal::usize_unsuffixed(params.len());
    let names: Vec<&str> = params.iter().map(|(n, _)| n.as_str()).collect();
    let extra = quote::quote! {
        /// Number of columns of the regressor: the base parameters, then the gravity parameters.
        pub const REGRESSOR_LEN: usize = #n;
        /// The parameter of each column of the regressor.
        pub const REGRESSOR_PARAMS: [&str; #n] = [#(#names),*];
    };
    let summary = "The identification regressor Y(q, q̇, q̈, g0) with τ = Y π, π = (p1…p51, pg1…)";
    let plan = FunctionPlan {
        lanes: None,
        name: "regressor".into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            " Column k is ∂τ/∂π_k of inverse dynamics, differentiated symbolically by codegen; no column is".to_string(),
            " written by hand. Branch-free and allocation-free.".to_string(),
        ],
        params: vec![Param::Q, Param::Qd, Param::Qdd, Param::GravityMagnitude],
        output_struct: "Regressor".into(),
        struct_doc: vec![" Outputs of [`regressor`]: the six rows of Y.".into()],
        define_struct: true,
        outputs: rows,
    };
    Some(finish(
        "regressor",
        summary,
        "",
        &md.dag,
        &plan,
        OpCount::default(),
        extra,
    ))
}

/// The partial derivatives ∂M_ab/∂q_i of the spec's M, and M itself, in one DAG.
#[derive(Clone)]
struct MassDerivatives {
    dag: dag::Dag,
    /// M itself, symmetric.
    m: [[dag::NodeId; 6]; 6],
    /// `d[i][a][b]` = ∂M_ab/∂q_{i+1}, symmetric in a, b.
    d: [[[dag::NodeId; 6]; 6]; 6],
    /// `(first label, last label, file)` of the M entries, for docs.
    source: (String, String, String),
}

/// `(first label, last label, file)` of M's entries, for docs.
type MassSource = (String, String, String);

/// The spec's M lowered into a DAG of its own as it is written (the DAG `mass_matrix`
/// is optimised from), symmetric, and where its entries come from.
fn lowered_mass_matrix(spec: &Spec) -> Option<(dag::Dag, [[dag::NodeId; 6]; 6], MassSource)> {
    let defs: Vec<(usize, &Definition)> = spec.group(Group::MassMatrix).collect();
    if defs.len() != 21 {
        return None;
    }
    let mut lowerer = lower::Lowerer::new(spec);
    let zero = lowerer.dag.constant(0.0);
    let mut m = [[zero; 6]; 6];
    for (index, def) in &defs {
        let (i, j) = def.key.entry()?;
        let node = lowerer.definition(*index)[0];
        m[i][j] = node;
        m[j][i] = node;
    }
    let file = defs[0]
        .1
        .location
        .rsplit_once(':')
        .map_or(String::new(), |(f, _)| f.to_string());
    let source = (defs[0].1.label.clone(), defs[20].1.label.clone(), file);
    Some((lowerer.dag, m, source))
}

fn mass_derivatives(spec: &Spec) -> Option<MassDerivatives> {
    let (mut dag, mut m, source) = lowered_mass_matrix(spec)?;
    let zero = dag.constant(0.0);
    // Differentiate M in its polynomial normal form, refactorised (X·s² + X·c² collected
    // first, then the shared factors taken out): its derivatives are much smaller than
    // those of the printed forms, and a nested product differentiates into terms that
    // share M's own factors. τ: 2948 → 2112 operations.
    let pairs: Vec<(usize, usize)> = (0..6).flat_map(|i| (i..6).map(move |j| (i, j))).collect();
    let flat: Vec<dag::NodeId> = pairs.iter().map(|&(i, j)| m[i][j]).collect();
    let mut expander = crate::poly::Expander::new();
    let factored: Vec<dag::NodeId> = flat
        .iter()
        .map(|&r| {
            let p = expander.expand(&dag, r);
            crate::poly::rebuild(&mut dag, &p, crate::factor::Strategy::Frequent)
        })
        .collect();
    for (&(i, j), n) in pairs.iter().zip(factored) {
        m[i][j] = n;
        m[j][i] = n;
    }
    let mut d = [[[zero; 6]; 6]; 6];
    for (i, di) in d.iter_mut().enumerate() {
        let joint = i as u8 + 1;
        let is_var = move |id: dynamics_spec::InputId| lower::joint_of(id) == Some(joint);
        let mut memo = std::collections::HashMap::new();
        for a in 0..6 {
            for b in a..6 {
                let v = dag.diff(m[a][b], joint, &is_var, &mut memo);
                di[a][b] = v;
                di[b][a] = v;
            }
        }
    }
    Some(MassDerivatives { dag, m, d, source })
}

fn qd_node(dag: &mut dag::Dag, i: usize) -> dag::NodeId {
    input_node(dag, InputKind::Qd(i as u8 + 1))
}

fn qdd_node(dag: &mut dag::Dag, i: usize) -> dag::NodeId {
    input_node(dag, InputKind::Qdd(i as u8 + 1))
}

/// The input's node; NaN for an input the spec's table lacks (never for the joint state).
fn input_node(dag: &mut dag::Dag, kind: InputKind) -> dag::NodeId {
    match InputId::of(kind) {
        Some(id) => dag.input(id),
        None => dag.constant(f64::NAN),
    }
}

/// The nodes of C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i, from
/// `d[i][a][b]` = ∂M_ab/∂q_{i+1}.
fn coriolis_nodes(dag: &mut dag::Dag, d: &[[[dag::NodeId; 6]; 6]; 6]) -> [[dag::NodeId; 6]; 6] {
    let half = dag.constant(0.5);
    std::array::from_fn(|k| {
        std::array::from_fn(|j| {
            let mut terms = Vec::new();
            for (i, di) in d.iter().enumerate() {
                let inner = dag.add(&[di[k][j], d[j][k][i]]);
                let c = dag.sub(inner, d[k][i][j]);
                let qd = qd_node(dag, i);
                terms.push(dag.mul(&[half, c, qd]));
            }
            dag.add(&terms)
        })
    })
}

/// The nodes of Ṁ_ab = Σ_i ∂M_ab/∂q_i q̇_i for a ≤ b, row by row.
fn mass_matrix_dot_nodes(dag: &mut dag::Dag, d: &[[[dag::NodeId; 6]; 6]; 6]) -> Vec<dag::NodeId> {
    let mut nodes = Vec::new();
    for a in 0..6 {
        for b in a..6 {
            let mut terms = Vec::new();
            for (i, di) in d.iter().enumerate() {
                let qd = qd_node(dag, i);
                terms.push(dag.mul(&[di[a][b], qd]));
            }
            nodes.push(dag.add(&terms));
        }
    }
    nodes
}

/// C(q, q̇) by the Christoffel symbols of the spec's M:
/// C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i.
fn generate_coriolis(md: MassDerivatives) -> Generated {
    let MassDerivatives {
        mut dag,
        d,
        source: (first, last, file),
        ..
    } = md;
    let c = coriolis_nodes(&mut dag, &d);
    let mut outputs = Vec::new();
    for (k, row) in c.iter().enumerate() {
        for (j, &node) in row.iter().enumerate() {
            let name = format!("C{}{}", k + 1, j + 1);
            let printed = 74 + 6 * k + j;
            outputs.push(OutputValue {
                field: name.to_ascii_lowercase(),
                nodes: vec![node],
                doc: format!(
                    " {name} of the Coriolis matrix, derived from M ({first})–({last}) by Christoffel symbols; printed as (B.{printed}), compared in ERRATA.md."
                ),
                comments: vec![format!("{name}: Christoffel symbols of M ({first})–({last}) {file}; printed (B.{printed})")],
            });
        }
    }
    let summary =
        "The Coriolis matrix C(q, q̇), derived from the mass matrix by Christoffel symbols";
    let plan = FunctionPlan {
        lanes: None,
        name: "coriolis_matrix".into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            " C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i, with M from".to_string(),
            format!(" ({first})–({last}) of the appendix (`{file}`), differentiated symbolically by codegen."),
            " With this C, Ṁ − 2C is skew-symmetric and C q̇ is the vector of Coriolis and centrifugal forces.".to_string(),
            " Branch-free and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".to_string(),
        ],
        params: vec![Param::Q, Param::Qd, Param::BaseParams],
        output_struct: "CoriolisMatrix".into(),
        struct_doc: vec![" Outputs of [`coriolis_matrix`]: the entries of C, row-major.".into()],
        define_struct: true,
        outputs,
    };
    Some(finish(
        "coriolis",
        summary,
        "use super::base_parameters::BaseParams;",
        &dag,
        &plan,
        OpCount::default(),
        proc_macro2::TokenStream::new(),
    ))
}

/// Ṁ(q, q̇) = Σ_i ∂M/∂q_i q̇_i, upper triangle.
fn generate_mass_matrix_dot(md: MassDerivatives) -> Generated {
    let MassDerivatives {
        mut dag,
        d,
        source: (first, last, file),
        ..
    } = md;
    let nodes = mass_matrix_dot_nodes(&mut dag, &d);
    let upper = (0..6).flat_map(|a| (a..6).map(move |b| (a, b)));
    let mut outputs = Vec::new();
    for ((a, b), node) in upper.zip(nodes) {
        let name = format!("M{}{}", a + 1, b + 1);
        outputs.push(OutputValue {
            field: name.to_ascii_lowercase(),
            nodes: vec![node],
            doc: String::new(),
            comments: vec![format!("d/dt {name}: from M ({first})–({last}) {file}")],
        });
    }
    let summary = "The time derivative Ṁ(q, q̇) of the mass matrix, upper triangle";
    let plan = FunctionPlan {
        lanes: None,
        name: "mass_matrix_dot".into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            format!(" Ṁ = Σ_i ∂M/∂q_i q̇_i, with M from ({first})–({last}) (`{file}`), differentiated symbolically."),
            " Branch-free and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".to_string(),
        ],
        params: vec![Param::Q, Param::Qd, Param::BaseParams],
        output_struct: "MassMatrixUpper".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs,
    };
    Some(finish(
        "mass_matrix_dot",
        summary,
        "use super::base_parameters::BaseParams; use super::mass_matrix::MassMatrixUpper;",
        &dag,
        &plan,
        OpCount::default(),
        proc_macro2::TokenStream::new(),
    ))
}

/// The pivots D_1…D_6 of the LDLᵀ factorisation as an output of its own, so that the
/// hand-written caller can tell a positive definite M (every pivot positive) from one that
/// is not, which the branch-free generated code cannot.
fn pivots_output(f: &ldlt::Ldlt, first: &str, last: &str) -> OutputValue {
    OutputValue {
        field: "d".into(),
        nodes: f.d.to_vec(),
        doc: " The pivots D_1…D_6 of M = L D Lᵀ: all positive exactly when M is positive definite."
            .into(),
        comments: (1..=6)
            .map(|j| format!("pivot D_{j} of the LDLᵀ of M ({first})–({last})"))
            .collect(),
    }
}

/// M⁻¹(q) from the unrolled LDLᵀ factorisation of the spec's M, with the pivots. M is
/// first optimised exactly as `mass_matrix` is (the closed form gains most from the
/// polynomial expansion, which the factorisation on top of it must not get), and the
/// factorisation is built on that form's nodes.
fn generate_mass_matrix_inverse(spec: &Spec) -> Generated {
    let (dag, m, (first, last, file)) = lowered_mass_matrix(spec)?;
    let upper: Vec<(usize, usize)> = (0..6).flat_map(|a| (a..6).map(move |b| (a, b))).collect();
    let m_plan = FunctionPlan {
        lanes: None,
        name: "mass_matrix_upper".into(),
        doc: Vec::new(),
        params: vec![Param::Q, Param::BaseParams],
        output_struct: "MassMatrixUpper".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs: upper
            .iter()
            .map(|&(a, b)| OutputValue {
                field: format!("m{}{}", a + 1, b + 1),
                nodes: vec![m[a][b]],
                doc: String::new(),
                comments: Vec::new(),
            })
            .collect(),
    };
    let (_, mut opt, roots) = crate::optimised_form(&dag, &m_plan, true, &[]);
    // The optimised M must have the values of the lowered one; the emission of M⁻¹ below
    // (`finish_emitted`) checks the rest against this DAG.
    let m_changed =
        crate::hash::fingerprints(&dag, &m_plan.roots()) != crate::hash::fingerprints(&opt, &roots);
    let mut mo = m;
    for (&(a, b), &r) in upper.iter().zip(&roots) {
        mo[a][b] = r;
        mo[b][a] = r;
    }
    let f = ldlt::factor(&mut opt, &mo);
    let inv = ldlt::inverse(&mut opt, &f);
    let mut outputs: Vec<OutputValue> = upper
        .iter()
        .zip(inv)
        .map(|(&(a, b), node)| OutputValue {
            field: format!("minv{}{}", a + 1, b + 1),
            nodes: vec![node],
            doc: if a == b {
                format!(" (M⁻¹){}{}.", a + 1, b + 1)
            } else {
                format!(" (M⁻¹){}{} = (M⁻¹){}{}.", a + 1, b + 1, b + 1, a + 1)
            },
            comments: vec![format!(
                "(M⁻¹){}{}: L⁻ᵀ D⁻¹ L⁻¹ of M ({first})–({last}) {file}",
                a + 1,
                b + 1
            )],
        })
        .collect();
    outputs.push(pivots_output(&f, &first, &last));
    let summary =
        "The inverse M⁻¹(q) of the mass matrix, upper triangle, by an unrolled LDLᵀ factorisation";
    let plan = FunctionPlan {
        lanes: None,
        name: "mass_matrix_inverse".into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            format!(" M from ({first})–({last}) (`{file}`) is factorised as L D Lᵀ (no pivoting, one division"),
            " per pivot) and inverted as L⁻ᵀ D⁻¹ L⁻¹. The result is M⁻¹ only if every pivot `d` is positive;".to_string(),
            " the caller checks that. Branch-free and allocation-free; NaN or infinite inputs propagate.".to_string(),
        ],
        params: vec![Param::Q, Param::BaseParams],
        output_struct: "MassMatrixInverse".into(),
        struct_doc: vec![" Outputs of [`mass_matrix_inverse`]: the upper triangle of M⁻¹ and the pivots.".into()],
        define_struct: true,
        outputs,
    };
    // A factorisation unrolled into the DAG is optimised like a recursion, without the
    // polynomial expansion, which would destroy its sharing (`finish_with`, here with the
    // optimised form kept for the specialisation).
    let uses = "use super::base_parameters::BaseParams;";
    let mut emitted = crate::optimise(&opt, &plan, false, &[]);
    let optimised = emitted.form.take();
    let f = crate::finish_emitted(
        "mass_matrix_inverse",
        summary,
        uses,
        &opt,
        &plan,
        OpCount::default(),
        emitted,
        proc_macro2::TokenStream::new(),
    );
    Some(f.map(|mut f| {
        if m_changed {
            f.value_changed.push("M".into());
        }
        f.canonical = Some(
            crate::specialise::Canonical::boxed(&opt, &plan, uses, summary, false)
                .with_optimised(optimised),
        );
        f
    }))
}

/// Forward dynamics q̈ = M⁻¹(τ − C q̇ − G) in one function: the bias C q̇ + G of
/// [`torque_nodes`] (τ(q, q̇, 0), the nodes of `bias_forces`), then the unrolled LDLᵀ of M
/// and its two triangular solves, all in one DAG, so M and the bias share their
/// subexpressions.
fn generate_forward_dynamics(spec: &Spec, mut md: MassDerivatives) -> Generated {
    let g = gravity_nodes(spec, &mut md)?;
    let bias = torque_nodes(&mut md, &g, false);
    let (first, last, file) = md.source.clone();
    let dag = &mut md.dag;
    let (f, qdd) = match ldlt::forward_dynamics(dag, &md.m, &bias) {
        Ok(v) => v,
        Err(e) => return Some(Err(e)),
    };
    let summary = "Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)), by an unrolled LDLᵀ factorisation of M";
    let plan = FunctionPlan {
        lanes: None,
        name: "forward_dynamics".into(),
        doc: vec![
            format!(" {summary}."),
            String::new(),
            format!(" M from ({first})–({last}) (`{file}`); the bias C q̇ + G as in `bias_forces` (C q̇ from the"),
            " Christoffel symbols of M, G derived here); M = L D Lᵀ without pivoting, one division per pivot,".to_string(),
            " then L y = τ − C q̇ − G, Lᵀ q̈ = D⁻¹ y. The result is q̈ only if every pivot `d` is positive;".to_string(),
            " the caller checks that. Branch-free and allocation-free; NaN or infinite inputs propagate.".to_string(),
        ],
        params: vec![
            Param::Q,
            Param::Qd,
            Param::Tau,
            Param::BaseParams,
            Param::GravityParams,
            Param::GravityMagnitude,
        ],
        output_struct: "ForwardDynamics".into(),
        struct_doc: vec![" Outputs of [`forward_dynamics`]: the joint accelerations and the pivots of M.".into()],
        define_struct: true,
        outputs: vec![
            OutputValue {
                field: "qdd".into(),
                nodes: qdd.to_vec(),
                doc: " q̈ for joints 1–6.".into(),
                comments: (1..=6).map(|k| format!("q̈, joint {k}")).collect(),
            },
            pivots_output(&f, &first, &last),
        ],
    };
    // Without the polynomial expansion, as for the inverse.
    Some(finish_with(
        "forward_dynamics",
        summary,
        "use super::base_parameters::BaseParams; use super::gravity_parameters::GravityParams;",
        &md.dag,
        &plan,
        OpCount::default(),
        proc_macro2::TokenStream::new(),
        &[],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_spec::{SourceFile, load_sources};

    /// Values of the inputs at one point: q, q̇, q̈, p_k, pg_k, g0.
    struct Point {
        q: [f64; 6],
        qd: [f64; 6],
        qdd: [f64; 6],
        p: [f64; 52],
        pg: [f64; 17],
        g0: f64,
    }

    impl Point {
        /// A seeded point (SplitMix64), every value in [−1.5, 1.5).
        fn new(seed: u64) -> Self {
            let mut state = seed;
            let mut next = move || {
                state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = state;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                3.0 * ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 1.5
            };
            Point {
                q: std::array::from_fn(|_| 2.0 * next()),
                qd: std::array::from_fn(|_| next()),
                qdd: std::array::from_fn(|_| next()),
                p: std::array::from_fn(|_| next()),
                pg: std::array::from_fn(|_| next()),
                g0: 6.0 + next(),
            }
        }

        fn input(&self, id: InputId) -> f64 {
            let i = |k: u8| usize::from(k);
            match id.kind() {
                InputKind::Q(k) => self.q[i(k) - 1],
                InputKind::Qd(k) => self.qd[i(k) - 1],
                InputKind::Qdd(k) => self.qdd[i(k) - 1],
                InputKind::BaseParam(k) => self.p[i(k)],
                InputKind::GravityParam(k) => self.pg[i(k)],
                InputKind::GravityMagnitude => self.g0,
                other => panic!("no value for {other:?} in these tests"),
            }
        }

        /// Every node of `dag` at this point, in id order (children come before parents).
        fn eval(&self, dag: &dag::Dag) -> Vec<f64> {
            let mut v: Vec<f64> = Vec::with_capacity(dag.len());
            for n in 0..dag.len() {
                let at = |c: &dag::NodeId| v[c.0 as usize];
                let x = match dag.node(dag::NodeId(n as u32)) {
                    dag::Node::Const(bits) => f64::from_bits(*bits),
                    dag::Node::Input(id) => self.input(*id),
                    dag::Node::SinQ(k) => self.q[usize::from(*k) - 1].sin(),
                    dag::Node::CosQ(k) => self.q[usize::from(*k) - 1].cos(),
                    dag::Node::Sin(a) => at(a).sin(),
                    dag::Node::Cos(a) => at(a).cos(),
                    dag::Node::Add(items) => items.iter().map(at).sum(),
                    dag::Node::Mul(c, items) => {
                        items.iter().map(at).product::<f64>() * f64::from_bits(*c)
                    }
                    dag::Node::Pow(a, e) => at(a).powi(*e as i32),
                    dag::Node::Div(a, b) => at(a) / at(b),
                    dag::Node::LaneOf(..) => panic!("no lanes in these tests"),
                };
                v.push(x);
            }
            v
        }
    }

    /// A small M with known derivatives (the other entries zero), a G, and one gravity
    /// parameter; `m11` replaces the right-hand side of M11.
    fn toy(m11: &str) -> Spec {
        let mut text = String::from("matrix M (T.1) symmetric;\n");
        let given = [
            ("M11", m11.to_string()),
            ("M12", "p5*c2*s3".into()),
            ("M13", "p6*s2".into()),
            ("M22", "p51 + p7*c3".into()),
            ("M23", "p9*s3*s4".into()),
            ("M33", "p12".into()),
            ("M44", "p13 + p14*c5^2".into()),
        ];
        let mut label = 2;
        for a in 1..=6 {
            for b in a..=6 {
                let name = format!("M{a}{b}");
                let rhs = given
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map_or("0".to_string(), |(_, r)| r.clone());
                text.push_str(&format!("{name} (T.{label}) = {rhs};\n"));
                label += 1;
            }
        }
        text.push_str("pg1 (T.30) = m2*xS2;\n");
        for (k, rhs) in ["0", "pg1*g0*c2", "pg1*g0*s3", "0", "pg1*g0*s5*c4", "0"]
            .iter()
            .enumerate()
        {
            text.push_str(&format!("G{} (T.{}) = {rhs};\n", k + 1, 31 + k));
        }
        load_sources(&[SourceFile {
            name: "toy.eqs".into(),
            text,
        }])
        .unwrap_or_else(|d| panic!("{d}"))
    }

    const TOY_M11: &str = "p4 + p3*c2 + p1*s2^2";

    /// ∂M_ab/∂q_i of the toy M, derived by hand: `hand_dm(x)[i][a][b]`.
    fn hand_dm(x: &Point) -> [[[f64; 6]; 6]; 6] {
        let (s, c) = (x.q.map(f64::sin), x.q.map(f64::cos));
        let p = &x.p;
        let mut d = [[[0.0; 6]; 6]; 6];
        let mut set = |i: usize, a: usize, b: usize, v: f64| {
            d[i - 1][a - 1][b - 1] = v;
            d[i - 1][b - 1][a - 1] = v;
        };
        // M11 = p4 + p3 c2 + p1 s2²
        set(2, 1, 1, -p[3] * s[1] + 2.0 * p[1] * s[1] * c[1]);
        // M12 = p5 c2 s3
        set(2, 1, 2, -p[5] * s[1] * s[2]);
        set(3, 1, 2, p[5] * c[1] * c[2]);
        // M13 = p6 s2
        set(2, 1, 3, p[6] * c[1]);
        // M22 = p51 + p7 c3
        set(3, 2, 2, -p[7] * s[2]);
        // M23 = p9 s3 s4
        set(3, 2, 3, p[9] * c[2] * s[3]);
        set(4, 2, 3, p[9] * s[2] * c[3]);
        // M44 = p13 + p14 c5²
        set(5, 4, 4, -2.0 * p[14] * c[4] * s[4]);
        d
    }

    /// The toy M itself, by hand.
    fn hand_m(x: &Point) -> [[f64; 6]; 6] {
        let (s, c) = (x.q.map(f64::sin), x.q.map(f64::cos));
        let p = &x.p;
        let mut m = [[0.0; 6]; 6];
        let mut set = |a: usize, b: usize, v: f64| {
            m[a - 1][b - 1] = v;
            m[b - 1][a - 1] = v;
        };
        set(1, 1, p[4] + p[3] * c[1] + p[1] * s[1] * s[1]);
        set(1, 2, p[5] * c[1] * s[2]);
        set(1, 3, p[6] * s[1]);
        set(2, 2, p[51] + p[7] * c[2]);
        set(2, 3, p[9] * s[2] * s[3]);
        set(3, 3, p[12]);
        set(4, 4, p[13] + p[14] * c[4] * c[4]);
        m
    }

    /// The Christoffel C of the hand-derived ∂M, written out independently of
    /// `coriolis_nodes`: C_kj = Σ_i ½ (∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i.
    fn hand_c(x: &Point) -> [[f64; 6]; 6] {
        let d = hand_dm(x);
        std::array::from_fn(|k| {
            std::array::from_fn(|j| {
                (0..6)
                    .map(|i| 0.5 * (d[i][k][j] + d[j][k][i] - d[k][i][j]) * x.qd[i])
                    .sum()
            })
        })
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-13 * (1.0 + b.abs())
    }

    const POINTS: u64 = 200;

    #[test]
    fn derivatives_of_m_are_the_hand_derived_ones() {
        let md = mass_derivatives(&toy(TOY_M11)).expect("21 entries");
        for seed in 0..POINTS {
            let x = Point::new(seed);
            let v = x.eval(&md.dag);
            let (m, dm) = (hand_m(&x), hand_dm(&x));
            for a in 0..6 {
                for b in 0..6 {
                    let got = v[md.m[a][b].0 as usize];
                    assert!(
                        close(got, m[a][b]),
                        "M{}{}: {got} vs {}",
                        a + 1,
                        b + 1,
                        m[a][b]
                    );
                    for i in 0..6 {
                        let got = v[md.d[i][a][b].0 as usize];
                        let want = dm[i][a][b];
                        assert!(
                            close(got, want),
                            "∂M{}{}/∂q{}: {got} vs {want}",
                            a + 1,
                            b + 1,
                            i + 1
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn coriolis_and_mass_matrix_dot_are_the_hand_derived_ones() {
        let mut md = mass_derivatives(&toy(TOY_M11)).expect("21 entries");
        let c = coriolis_nodes(&mut md.dag, &md.d);
        let mdot = mass_matrix_dot_nodes(&mut md.dag, &md.d);
        for seed in 0..POINTS {
            let x = Point::new(seed);
            let v = x.eval(&md.dag);
            let (want_c, dm) = (hand_c(&x), hand_dm(&x));
            let upper = (0..6).flat_map(|a| (a..6).map(move |b| (a, b)));
            for ((a, b), node) in upper.zip(&mdot) {
                let want: f64 = (0..6).map(|i| dm[i][a][b] * x.qd[i]).sum();
                let got = v[node.0 as usize];
                assert!(close(got, want), "Ṁ{}{}: {got} vs {want}", a + 1, b + 1);
            }
            for k in 0..6 {
                for j in 0..6 {
                    let got = v[c[k][j].0 as usize];
                    assert!(
                        close(got, want_c[k][j]),
                        "C{}{}: {got} vs {}",
                        k + 1,
                        j + 1,
                        want_c[k][j]
                    );
                }
            }
        }
    }

    #[test]
    fn torques_are_m_qdd_plus_c_qd_plus_g() {
        let spec = toy(TOY_M11);
        let mut md = mass_derivatives(&spec).expect("21 entries");
        let g = gravity_nodes(&spec, &mut md).expect("six G");
        let tau = torque_nodes(&mut md, &g, true);
        let bias = torque_nodes(&mut md, &g, false);
        for seed in 0..POINTS {
            let x = Point::new(seed);
            let v = x.eval(&md.dag);
            let (m, c) = (hand_m(&x), hand_c(&x));
            let (s, co) = (x.q.map(f64::sin), x.q.map(f64::cos));
            let pg1 = x.pg[1];
            let gr = [
                0.0,
                pg1 * x.g0 * co[1],
                pg1 * x.g0 * s[2],
                0.0,
                pg1 * x.g0 * s[4] * co[3],
                0.0,
            ];
            for k in 0..6 {
                let cqd: f64 = (0..6).map(|j| c[k][j] * x.qd[j]).sum();
                let mqdd: f64 = (0..6).map(|j| m[k][j] * x.qdd[j]).sum();
                let got = v[bias[k].0 as usize];
                assert!(
                    close(got, cqd + gr[k]),
                    "bias {}: {got} vs {}",
                    k + 1,
                    cqd + gr[k]
                );
                let got = v[tau[k].0 as usize];
                let want = mqdd + cqd + gr[k];
                assert!(close(got, want), "τ{}: {got} vs {want}", k + 1);
            }
        }
    }

    /// On the appendix's own M: each symbolic ∂M_ab/∂q_i equals the fourth-order central
    /// difference of the DAG's M (step 1e-3: its truncation error, ~h⁴, is below 1e-11
    /// for these trigonometric polynomials of degree ≤ 4 per joint).
    #[test]
    fn derivatives_of_the_appendix_m_match_finite_differences() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let md = mass_derivatives(&spec).expect("the appendix has M");
        let h = 1e-3;
        for seed in 0..20 {
            let x = Point::new(1000 + seed);
            let v = x.eval(&md.dag);
            let m_at = |i: usize, dq: f64| {
                let mut y = Point::new(1000 + seed);
                y.q[i] += dq;
                y.eval(&md.dag)
            };
            let scale = (0..6)
                .flat_map(|a| (0..6).map(move |b| (a, b)))
                .map(|(a, b)| v[md.m[a][b].0 as usize].abs())
                .fold(0.0, f64::max);
            for i in 0..6 {
                let (m2, m1, p1, p2) =
                    (m_at(i, -2.0 * h), m_at(i, -h), m_at(i, h), m_at(i, 2.0 * h));
                for a in 0..6 {
                    for b in a..6 {
                        let n = md.m[a][b].0 as usize;
                        let fd = (m2[n] - p2[n] + 8.0 * (p1[n] - m1[n])) / (12.0 * h);
                        let got = v[md.d[i][a][b].0 as usize];
                        assert!(
                            (got - fd).abs() <= 1e-9 * scale,
                            "∂M{}{}/∂q{}: symbolic {got:e}, finite difference {fd:e}",
                            a + 1,
                            b + 1,
                            i + 1
                        );
                    }
                }
            }
        }
    }

    /// ∂τ/∂q and ∂τ/∂q̇ of the toy's τ: each column against the central difference of the
    /// DAG's own τ (fourth order, step 1e-3: τ is a trigonometric polynomial of low degree
    /// and quadratic in q̇), and ∂τ/∂q̇ = 2C.
    #[test]
    fn torque_jacobians_match_finite_differences_and_twice_c() {
        let spec = toy(TOY_M11);
        let mut md = mass_derivatives(&spec).expect("21 entries");
        let g = gravity_nodes(&spec, &mut md).expect("six G");
        let tau = torque_nodes(&mut md, &g, true);
        let [by_q, by_qd] = torque_jacobians(&mut md.dag, &tau);
        let h = 1e-3;
        for seed in 0..POINTS {
            let x = Point::new(seed);
            let v = x.eval(&md.dag);
            let c = hand_c(&x);
            let tau_at = |i: usize, velocity: bool, dx: f64| {
                let mut y = Point::new(seed);
                if velocity {
                    y.qd[i] += dx;
                } else {
                    y.q[i] += dx;
                }
                let w = y.eval(&md.dag);
                tau.map(|t| w[t.0 as usize])
            };
            for (velocity, jac) in [(false, &by_q), (true, &by_qd)] {
                for i in 0..6 {
                    let f = |dx: f64| tau_at(i, velocity, dx);
                    let (m2, m1, p1, p2) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
                    for k in 0..6 {
                        let fd = (m2[k] - p2[k] + 8.0 * (p1[k] - m1[k])) / (12.0 * h);
                        let got = v[jac[6 * k + i].0 as usize];
                        let var = if velocity { "q̇" } else { "q" };
                        assert!(
                            (got - fd).abs() <= 1e-9 * (1.0 + fd.abs()),
                            "∂τ{}/∂{var}{}: symbolic {got:e}, finite difference {fd:e}",
                            k + 1,
                            i + 1
                        );
                        if velocity {
                            let want = 2.0 * c[k][i];
                            assert!(
                                close(got, want),
                                "∂τ{}/∂q̇{}: {got} vs 2C = {want}",
                                k + 1,
                                i + 1
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_product_of_parameters_in_m_is_reported_not_emitted() {
        let spec = toy("p4 + p3*p1*c2");
        let md = mass_derivatives(&spec).expect("21 entries");
        let Some(Err(e)) = generate_regressor(&spec, md) else {
            panic!("a τ with p3*p1 got a regressor");
        };
        assert!(e.contains("τ1 is not linear in the parameters"), "{e}");
        // The toy itself is linear, and gets one.
        let spec = toy(TOY_M11);
        let md = mass_derivatives(&spec).expect("21 entries");
        assert!(matches!(generate_regressor(&spec, md), Some(Ok(_))));
    }
}
