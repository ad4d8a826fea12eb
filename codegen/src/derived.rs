//! Functions derived from the spec rather than transcribed: C(q, q̇) by Christoffel
//! symbols of M, Ṁ, the bias vector, inverse dynamics and the identification regressor.
//! All of them differentiate the DAG of the corrected M (and G) symbolically.

use crate::emit::{FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{GeneratedFunction, dag, finish, lower};
use dynamics_spec::{Definition, Group, InputId, InputKind, Spec};

/// Every derived function the spec allows (C and Ṁ need M; the rest also need G).
pub(crate) fn all(spec: &Spec) -> Result<Vec<GeneratedFunction>, String> {
    // M and its derivatives are computed once; each function works on its own copy.
    let Some(md) = mass_derivatives(spec) else {
        return Ok(Vec::new());
    };
    // The functions are independent: generate them on all cores, collect them in order.
    let (coriolis, mdot, inverse, bias, regressor) = std::thread::scope(|s| {
        let c = s.spawn(|| generate_coriolis(md.clone()));
        let d = s.spawn(|| generate_mass_matrix_dot(md.clone()));
        let i = s.spawn(|| generate_torques(spec, md.clone(), Torques::Inverse));
        let b = s.spawn(|| generate_torques(spec, md.clone(), Torques::Bias));
        let r = generate_regressor(spec, md.clone());
        // A generator thread only panics on a bug in codegen; surface it as an error.
        let join = |h: std::thread::ScopedJoinHandle<'_, Option<GeneratedFunction>>| {
            h.join()
                .map_err(|_| "a code generation thread panicked".to_string())
        };
        Ok::<_, String>((join(c)?, join(d)?, join(i)?, join(b)?, r))
    })?;
    let regressor = regressor.transpose()?;
    Ok([coriolis, mdot, inverse, bias, regressor]
        .into_iter()
        .flatten()
        .collect())
}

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
    let qdd: Vec<dag::NodeId> = (0..6)
        .map(|i| match InputId::of(InputKind::Qdd(i as u8 + 1)) {
            Some(id) => dag.input(id),
            None => dag.constant(f64::NAN),
        })
        .collect();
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

fn generate_torques(
    spec: &Spec,
    mut md: MassDerivatives,
    which: Torques,
) -> Option<GeneratedFunction> {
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

/// The identification regressor Y(q, q̇, q̈) with τ = Y π, π = (p1…p51, pg1…): column k is
/// ∂τ/∂π_k, taken symbolically from the DAG of τ (τ is linear in π).
fn generate_regressor(
    spec: &Spec,
    mut md: MassDerivatives,
) -> Option<Result<GeneratedFunction, String>> {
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
    Some(Ok(finish(
        "regressor",
        summary,
        "",
        &md.dag,
        &plan,
        OpCount::default(),
        extra,
    )))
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

fn mass_derivatives(spec: &Spec) -> Option<MassDerivatives> {
    let defs: Vec<(usize, &Definition)> = spec.group(Group::MassMatrix).collect();
    if defs.len() != 21 {
        return None;
    }
    let mut lowerer = lower::Lowerer::new(spec);
    let zero = lowerer.dag.constant(0.0);
    let mut m = [[zero; 6]; 6];
    for (index, def) in &defs {
        let b = def.name.as_bytes();
        let (i, j) = (usize::from(b[1] - b'1'), usize::from(b[2] - b'1'));
        let node = lowerer.definition(*index)[0];
        m[i][j] = node;
        m[j][i] = node;
    }
    let mut dag = lowerer.dag;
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
    let file = defs[0]
        .1
        .location
        .rsplit_once(':')
        .map_or(String::new(), |(f, _)| f.to_string());
    let source = (defs[0].1.label.clone(), defs[20].1.label.clone(), file);
    Some(MassDerivatives { dag, m, d, source })
}

fn qd_node(dag: &mut dag::Dag, i: usize) -> dag::NodeId {
    let id = dynamics_spec::InputId::of(dynamics_spec::InputKind::Qd(i as u8 + 1));
    match id {
        Some(id) => dag.input(id),
        None => dag.constant(f64::NAN),
    }
}

/// C(q, q̇) by the Christoffel symbols of the spec's M:
/// C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i.
fn generate_coriolis(md: MassDerivatives) -> Option<GeneratedFunction> {
    let MassDerivatives {
        mut dag,
        d,
        source: (first, last, file),
        ..
    } = md;
    let half = dag.constant(0.5);
    let mut outputs = Vec::new();
    for k in 0..6 {
        for j in 0..6 {
            let mut terms = Vec::new();
            for (i, di) in d.iter().enumerate() {
                let inner = dag.add(&[di[k][j], d[j][k][i]]);
                let c = dag.sub(inner, d[k][i][j]);
                let qd = qd_node(&mut dag, i);
                terms.push(dag.mul(&[half, c, qd]));
            }
            let node = dag.add(&terms);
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
fn generate_mass_matrix_dot(md: MassDerivatives) -> Option<GeneratedFunction> {
    let MassDerivatives {
        mut dag,
        d,
        source: (first, last, file),
        ..
    } = md;
    let mut outputs = Vec::new();
    for a in 0..6 {
        for b in a..6 {
            let mut terms = Vec::new();
            for (i, di) in d.iter().enumerate() {
                let qd = qd_node(&mut dag, i);
                terms.push(dag.mul(&[di[a][b], qd]));
            }
            let node = dag.add(&terms);
            let name = format!("M{}{}", a + 1, b + 1);
            outputs.push(OutputValue {
                field: name.to_ascii_lowercase(),
                nodes: vec![node],
                doc: String::new(),
                comments: vec![format!("d/dt {name}: from M ({first})–({last}) {file}")],
            });
        }
    }
    let summary = "The time derivative Ṁ(q, q̇) of the mass matrix, upper triangle";
    let plan = FunctionPlan {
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
