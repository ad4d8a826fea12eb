//! Candidate forms of a generated function and the choice between them: the transcribed
//! closed form, or a form derived from the model (a Newton–Euler recursion unrolled into
//! the DAG). Each is optimised and costed by its operation count as emitted (after CSE),
//! and the cheapest is emitted; the stats table lists them all.

use crate::dag::{Dag, NodeId};
use crate::emit::{Emitted, FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{FunctionStats, GeneratedFunction, derive, finish_emitted, ldlt, lower};
use dynamics_spec::{Group, InputKind, Key, Spec};

/// One candidate form of a generated function and its cost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Candidate {
    /// What the form is (`closed form`, `Newton–Euler`, …).
    pub form: String,
    /// Its operations as emitted, after CSE.
    pub ops: OpCount,
    /// Whether this form was emitted.
    pub emitted: bool,
}

/// A form to choose from: a plan over a shared DAG, and whether the optimiser may expand
/// it to the polynomial normal form (never for a recursion: expansion destroys its
/// sharing).
pub(crate) struct Form {
    /// Name shown in the stats table.
    pub name: &'static str,
    /// The plan, with its outputs' nodes in the shared DAG.
    pub plan: FunctionPlan,
    /// Whether the polynomial expansion is among the forms tried.
    pub expand: bool,
}

/// The cheapest form's plan and emitted code, and every form as a candidate of the stats
/// table.
pub(crate) type Best = (FunctionPlan, Emitted, Vec<Candidate>);

/// Optimises every form and returns the cheapest one's plan and emission (the first on a
/// tie, so that the order of `forms` is the order of preference) with the list of
/// candidates. `None` when `forms` is empty. `declared` names the parameters of a model
/// that declares its own (see [`crate::finish_with`]), empty for the appendix.
pub(crate) fn cheapest(dag: &Dag, forms: Vec<Form>, declared: &[String]) -> Option<Best> {
    // Forms of one DAG that expand to the same polynomials share their expanded runs.
    let mut cache = Vec::new();
    let mut emitted: Vec<(Form, Emitted)> = forms
        .into_iter()
        .map(|f| {
            let e = crate::optimise_cached(dag, &f.plan, f.expand, declared, &mut cache);
            (f, e)
        })
        .collect();
    let best = (0..emitted.len()).min_by_key(|&i| (emitted[i].1.ops.total(), i))?;
    let candidates = emitted
        .iter()
        .enumerate()
        .map(|(i, (f, e))| Candidate {
            form: f.name.to_string(),
            ops: e.ops,
            emitted: i == best,
        })
        .collect();
    let (form, e) = emitted.swap_remove(best);
    Some((form.plan, e, candidates))
}

/// The derived link kinematics as a second form of the transcribed plan: the same outputs
/// (ω, ε and a_S of each link by the names of the kinematics group, a_ST of the tool) from
/// the forward recursion over the model, lowered into the same DAG. `None` if the spec has
/// no model or an output has no derived counterpart.
pub(crate) fn derived_kinematics(
    spec: &Spec,
    lowerer: &mut lower::Lowerer<'_>,
    transcribed: &FunctionPlan,
) -> Result<Option<FunctionPlan>, String> {
    let Some(model) = spec.model.as_ref() else {
        return Ok(None);
    };
    let k = derive::kinematics::link_kinematics(lowerer, model).map_err(|e| e.to_string())?;
    let mut plan = transcribed.clone();
    // The transcribed plan has one output per definition of the group, in its order.
    let keys: Vec<Key> = spec.group(Group::Kinematics).map(|(_, d)| d.key).collect();
    if keys.len() != plan.outputs.len() {
        return Ok(None);
    }
    for (out, key) in plan.outputs.iter_mut().zip(keys) {
        // The tool is the last body of the recursion.
        let body = key.link().or_else(|| k.bodies.len().checked_sub(1));
        let Some(motion) = body.and_then(|b| k.bodies.get(b)) else {
            return Ok(None);
        };
        let v = match key {
            Key::Omega(_) => motion.omega,
            Key::Epsilon(_) => motion.epsilon,
            Key::ComAcceleration(_) | Key::ToolAcceleration => motion.a_com,
            _ => return Ok(None),
        };
        if out.nodes.len() != 3 {
            return Ok(None);
        }
        out.nodes = v.0.to_vec();
        out.doc = format!(
            "{}; emitted from the model's recursion.",
            out.doc.trim_end_matches('.')
        );
        for c in &mut out.comments {
            *c = format!("{c}, emitted from the model's recursion");
        }
    }
    plan.doc[2] = format!(
        " Derived from the model's frame table (`dynamics-spec/spec/model.eqs`) by the Newton–Euler forward recursion, proven equal to the corrected equations{}",
        plan.doc[2].trim_start().trim_start_matches("Equations")
    );
    Ok(Some(plan))
}

/// The sum of the emitted operations of the named functions, if all were generated: the
/// cost of a composition of them.
pub(crate) fn composition_cost(others: &[FunctionStats], names: &[&str]) -> Option<OpCount> {
    names
        .iter()
        .map(|name| others.iter().find(|s| s.name == *name).map(|s| s.emitted))
        .try_fold(OpCount::default(), |mut acc, c| {
            acc += c?;
            Some(acc)
        })
}

/// A function of the physical parameters: its derived form, and the composition of the
/// closed form with the parameter maps to choose it against.
pub(crate) struct PhysicalForm<'a> {
    pub module: &'static str,
    pub summary: &'static str,
    pub uses: &'static str,
    /// Name of the composition in the stats table.
    pub composed_form: &'static str,
    /// The functions the composition calls, whose emitted counts add up to its cost.
    pub composed_of: &'a [&'a str],
    /// Doc lines of the composition.
    pub composed_doc: &'a [&'a str],
    /// The composition's signature and body, for when it is cheaper.
    pub composed: proc_macro2::TokenStream,
}

/// The composition of a function of the physical parameters, for when it is cheaper than
/// the derived form: `name(state…, g, ip[, g0])` computes the base parameters (and with
/// `gravity` the gravity parameters) from the geometry and the inertial parameters and
/// calls the base-parameter function `module::callee` with them.
pub(crate) fn composed_call(
    name: &str,
    state: &[&str],
    output: &str,
    module: &str,
    callee: &str,
    gravity: bool,
) -> proc_macro2::TokenStream {
    let ident = |s: &str| quote::format_ident!("{}", s);
    let (name, output, module, callee) = (ident(name), ident(output), ident(module), ident(callee));
    let state: Vec<proc_macro2::Ident> = state.iter().map(|s| ident(s)).collect();
    let (g0_param, pg, g0_args) = if gravity {
        (
            quote::quote! { g0: f64, },
            quote::quote! { let pg = super::gravity_parameters::gravity_parameters(g, ip); },
            quote::quote! { , &pg, g0 },
        )
    } else {
        Default::default()
    };
    quote::quote! {
        pub fn #name<T: crate::Real>(
            #(#state: &[T; 6],)*
            g: &Geometry,
            ip: &InertialParams,
            #g0_param
        ) -> #output<T> {
            let p = super::base_parameters::base_parameters(g, ip);
            #pg
            super::#module::#callee(#(#state,)* &p #g0_args)
        }
    }
}

/// Emits the cheaper of the derived `plan` (a recursion, optimised without expansion,
/// named `derived` in the stats table) and the composition of `form`, with both listed as
/// candidates; a derived form emitted keeps its canonical DAG for specialisation. `None`
/// when a function of the composition was not generated (nothing to compare with).
fn cheaper_of_derived_and_composed(
    form: PhysicalForm<'_>,
    derived: &'static str,
    dag: &Dag,
    plan: &FunctionPlan,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    if composition_cost(others, form.composed_of).is_none() {
        return Ok(None);
    }
    let forms = vec![Form {
        name: derived,
        plan: plan.clone(),
        expand: false,
    }];
    let best = cheapest(dag, forms, &[]);
    let derived = finish_derived(form.module, form.summary, form.uses, dag, best)?;
    derived_or_composed(form, derived, others)
}

/// A derived form, finished as a function, before it is compared with a composition
/// (possibly in another thread than the functions of the composition).
pub(crate) struct DerivedForm {
    function: GeneratedFunction,
    ops: OpCount,
    outputs: usize,
    candidates: Vec<Candidate>,
}

/// The cheapest derived form `best` (as [`cheapest`] returns it) as the function `module`,
/// keeping its canonical DAG and optimised form for specialisation. It is finished (emitted
/// and formatted) before the comparison with a composition, so that the comparison can
/// come after the other functions; a bug that stops its emission stops the generation even
/// if the composition would have been emitted.
pub(crate) fn finish_derived(
    module: &'static str,
    summary: &str,
    uses: &str,
    dag: &Dag,
    best: Option<Best>,
) -> Result<Option<DerivedForm>, String> {
    let Some((plan, mut derived, candidates)) = best else {
        return Ok(None);
    };
    let optimised = derived.form.take();
    let ops = derived.ops;
    let mut function = finish_emitted(
        module,
        summary,
        uses,
        dag,
        &plan,
        OpCount::default(),
        derived,
        proc_macro2::TokenStream::new(),
    )?;
    function.canonical = Some(
        crate::specialise::Canonical::boxed(dag, &plan, uses, summary, false)
            .with_optimised(optimised),
    );
    Ok(Some(DerivedForm {
        function,
        ops,
        outputs: plan.outputs.iter().map(|o| o.nodes.len()).sum(),
        candidates,
    }))
}

/// The derived form against the composition of `form`: the cheaper is emitted (the derived
/// one on a tie), both listed as candidates. `None` when a function of the composition was
/// not generated or there is no derived form.
pub(crate) fn derived_or_composed(
    form: PhysicalForm<'_>,
    derived: Option<DerivedForm>,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    let Some(closed) = composition_cost(others, form.composed_of) else {
        return Ok(None);
    };
    let Some(DerivedForm {
        function,
        ops,
        outputs,
        mut candidates,
    }) = derived
    else {
        return Ok(None);
    };
    let derived_wins = ops.total() <= closed.total();
    if !derived_wins {
        candidates.iter_mut().for_each(|c| c.emitted = false);
    }
    candidates.push(Candidate {
        form: form.composed_form.into(),
        ops: closed,
        emitted: !derived_wins,
    });
    let mut f = if derived_wins {
        function
    } else {
        composed(&form, outputs, closed)?
    };
    f.stats.candidates = candidates;
    Ok(Some(f))
}

/// Inverse dynamics with the physical parameters at run time (geometry, masses, inertia
/// tensors, g0): the Newton–Euler recursion of the model unrolled into the DAG, against
/// the closed form in base parameters after the maps from physical to base and gravity
/// parameters (the sum of those three functions' emitted operations). The cheaper is
/// emitted: the recursion itself, or a call of the three.
pub(crate) fn inverse_dynamics_physical(
    spec: &Spec,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    let Some(model) = spec.model.as_ref() else {
        return Ok(None);
    };
    let composed_of = ["inverse_dynamics", "base_parameters", "gravity_parameters"];
    if composition_cost(others, &composed_of).is_none() {
        return Ok(None);
    }
    let mut lowerer = lower::Lowerer::new(spec);
    let torques =
        derive::dynamics::inverse_dynamics(&mut lowerer, model).map_err(|e| e.to_string())?;
    let joints: Vec<u8> = torques.tau.iter().map(|&(j, _)| j).collect();
    if joints != [1, 2, 3, 4, 5, 6] {
        return Err(format!(
            "the model's inverse dynamics has torques for joints {joints:?}, not for joints 1–6"
        ));
    }
    let tau: Vec<NodeId> = torques.tau.iter().map(|&(_, t)| t).collect();
    let dag = lowerer.dag;
    let plan = FunctionPlan {
        lanes: None,
        name: "inverse_dynamics_physical".into(),
        doc: vec![
            " Inverse dynamics τ(q, q̇, q̈) from the geometry, the masses and the inertia tensors about the".into(),
            " centres of mass, for gravity g0 along base −z.".into(),
            String::new(),
            " The Newton–Euler recursion over the model's frame table (`dynamics-spec/spec/model.eqs`),".into(),
            " unrolled: ω, ε and the accelerations outwards, forces and moments inwards, shared by CSE.".into(),
            " Equal to [`inverse_dynamics`](super::inverse_dynamics::inverse_dynamics) with the base and".into(),
            " gravity parameters of the same physical parameters. Branch-free and allocation-free.".into(),
        ],
        params: vec![
            Param::Q,
            Param::Qd,
            Param::Qdd,
            Param::Geometry,
            Param::Inertials,
            Param::GravityMagnitude,
        ],
        output_struct: "InverseDynamics".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs: vec![OutputValue {
            field: "tau".into(),
            nodes: tau,
            doc: String::new(),
            comments: (1..=6)
                .map(|k| format!("τ, joint {k}: Newton–Euler recursion of the model"))
                .collect(),
        }],
    };
    let form = PhysicalForm {
        module: "inverse_dynamics_physical",
        summary: "Inverse dynamics τ with the physical parameters (geometry, masses, inertia tensors) at run time",
        uses: "use crate::{Geometry, InertialParams}; use super::inverse_dynamics::InverseDynamics;",
        composed_form: "closed form + p, pg",
        composed_of: &composed_of,
        composed_doc: &[
            " Inverse dynamics τ(q, q̇, q̈) from the geometry, the masses and the inertia tensors about the",
            " centres of mass, for gravity g0 along base −z: the closed form in base parameters after the",
            " maps to the base and gravity parameters, which emit fewer operations than the Newton–Euler",
            " recursion of the model.",
        ],
        composed: composed_call(
            "inverse_dynamics_physical",
            &["q", "qd", "qdd"],
            "InverseDynamics",
            "inverse_dynamics",
            "inverse_dynamics",
            true,
        ),
    };
    cheaper_of_derived_and_composed(form, "Newton–Euler", &dag, &plan, others)
}

/// The upper triangle of M with the physical parameters at run time: the composite-body
/// recursion of the model ([`derive::crba`]) unrolled into the DAG, against the closed
/// form after the map to base parameters. The cheaper is emitted.
pub(crate) fn mass_matrix_physical(
    spec: &Spec,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    let Some(model) = spec.model.as_ref() else {
        return Ok(None);
    };
    let composed_of = ["mass_matrix_upper", "base_parameters"];
    if composition_cost(others, &composed_of).is_none() {
        return Ok(None);
    }
    let mut lowerer = lower::Lowerer::new(spec);
    let m = derive::crba::mass_matrix(&mut lowerer, model).map_err(|e| e.to_string())?;
    if m.len() != 6 {
        return Err(format!(
            "the model's mass matrix has {} rows, not one per joint 1–6",
            m.len()
        ));
    }
    let dag = lowerer.dag;
    let mut outputs = Vec::new();
    for (r, row) in m.iter().enumerate() {
        for (c, &entry) in row.iter().enumerate().skip(r) {
            outputs.push(OutputValue {
                field: format!("m{}{}", r + 1, c + 1),
                nodes: vec![entry],
                doc: String::new(),
                comments: vec![format!(
                    "M{}{}: composite-body recursion of the model",
                    r + 1,
                    c + 1
                )],
            });
        }
    }
    let plan = FunctionPlan {
        lanes: None,
        name: "mass_matrix_physical".into(),
        doc: vec![
            " The upper triangle of M(q) from the geometry, the masses and the inertia tensors about the".into(),
            " centres of mass.".into(),
            String::new(),
            " The composite-rigid-body recursion over the model's frame table (`dynamics-spec/spec/model.eqs`),".into(),
            " unrolled: the subtrees' inertias from the leaves in, each in its root's frame, then each joint's".into(),
            " column carried to the joints nearer the base. Equal to".into(),
            " [`mass_matrix_upper`](super::mass_matrix::mass_matrix_upper) with the base parameters of the".into(),
            " same physical parameters. Branch-free and allocation-free.".into(),
        ],
        params: vec![Param::Q, Param::Geometry, Param::Inertials],
        output_struct: "MassMatrixUpper".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs,
    };
    let form = PhysicalForm {
        module: "mass_matrix_physical",
        summary: "The upper triangle of M(q) with the physical parameters (geometry, masses, inertia tensors) at run time",
        uses: "use crate::{Geometry, InertialParams}; use super::mass_matrix::MassMatrixUpper;",
        composed_form: "closed form + p",
        composed_of: &composed_of,
        composed_doc: &[
            " The upper triangle of M(q) from the geometry, the masses and the inertia tensors about the",
            " centres of mass: the closed form in base parameters after the map to the base parameters,",
            " which emit fewer operations than the composite-body recursion of the model.",
        ],
        composed: composed_call(
            "mass_matrix_physical",
            &["q"],
            "MassMatrixUpper",
            "mass_matrix",
            "mass_matrix_upper",
            false,
        ),
    };
    cheaper_of_derived_and_composed(form, "composite-body recursion", &dag, &plan, others)
}

/// Forward dynamics with the physical parameters at run time: M by the composite-body
/// recursion and the bias τ(q, q̇, 0) by the Newton–Euler recursion, built in one DAG (so
/// that the joints' sines and cosines, the masses' products and every other common
/// subexpression are shared), then the unrolled LDLᵀ of M and its two triangular solves
/// ([`crate::ldlt`]). Chosen against the closed-form `forward_dynamics` after the maps to
/// the base and gravity parameters.
pub(crate) fn forward_dynamics_physical(
    spec: &Spec,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    let Some(model) = spec.model.as_ref() else {
        return Ok(None);
    };
    let composed_of = ["forward_dynamics", "base_parameters", "gravity_parameters"];
    if composition_cost(others, &composed_of).is_none() {
        return Ok(None);
    }
    let ModelDynamics {
        mut dag, m, bias, ..
    } = model_dynamics(spec, model)?;
    let (f, qdd) = ldlt::forward_dynamics(&mut dag, &m, &bias)?;
    let plan = FunctionPlan {
        lanes: None,
        name: "forward_dynamics_physical".into(),
        doc: vec![
            " Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)) from the geometry, the masses and the".into(),
            " inertia tensors about the centres of mass, for gravity g0 along base −z.".into(),
            String::new(),
            " M by the composite-body recursion and the bias τ(q, q̇, 0) by the Newton–Euler recursion over".into(),
            " the model's frame table (`dynamics-spec/spec/model.eqs`), in one DAG so that they share their".into(),
            " subexpressions; M = L D Lᵀ without pivoting, one division per pivot, then L y = τ − bias,".into(),
            " Lᵀ q̈ = D⁻¹ y. Equal to [`forward_dynamics`](super::forward_dynamics::forward_dynamics) with the".into(),
            " base and gravity parameters of the same physical parameters. The result is q̈ only if every".into(),
            " pivot `d` is positive; the caller checks that. Branch-free and allocation-free.".into(),
        ],
        params: vec![
            Param::Q,
            Param::Qd,
            Param::Tau,
            Param::Geometry,
            Param::Inertials,
            Param::GravityMagnitude,
        ],
        output_struct: "ForwardDynamics".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs: vec![
            OutputValue {
                field: "qdd".into(),
                nodes: qdd.to_vec(),
                doc: String::new(),
                comments: (1..=6)
                    .map(|k| format!("q̈, joint {k}: LDLᵀ solve with the recursions' M and bias"))
                    .collect(),
            },
            OutputValue {
                field: "d".into(),
                nodes: f.d.to_vec(),
                doc: String::new(),
                comments: (1..=6)
                    .map(|j| format!("pivot D_{j} of the LDLᵀ of the composite-body M"))
                    .collect(),
            },
        ],
    };
    let form = PhysicalForm {
        module: "forward_dynamics_physical",
        summary: "Forward dynamics q̈ with the physical parameters (geometry, masses, inertia tensors) at run time, by an unrolled LDLᵀ factorisation of M",
        uses: "use crate::{Geometry, InertialParams}; use super::forward_dynamics::ForwardDynamics;",
        composed_form: "closed form + p, pg",
        composed_of: &composed_of,
        composed_doc: &[
            " Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)) from the geometry, the masses and the",
            " inertia tensors about the centres of mass, for gravity g0 along base −z: the closed form in",
            " base parameters after the maps to the base and gravity parameters, which emit fewer",
            " operations than the recursions of the model.",
        ],
        composed: composed_call(
            "forward_dynamics_physical",
            &["q", "qd", "tau"],
            "ForwardDynamics",
            "forward_dynamics",
            "forward_dynamics",
            true,
        ),
    };
    cheaper_of_derived_and_composed(
        form,
        "composite-body M + Newton–Euler bias + LDLᵀ",
        &dag,
        &plan,
        others,
    )
}

/// The model's dynamics in one DAG: τ(q, q̇, q̈) by the Newton–Euler recursion, M (all 36
/// entries) by the composite-body recursion, and the bias τ(q, q̇, 0).
pub(crate) struct ModelDynamics {
    pub dag: Dag,
    pub tau: [NodeId; 6],
    pub m: [[NodeId; 6]; 6],
    pub bias: [NodeId; 6],
    /// The Newton–Euler recursion behind τ, its nodes in `dag`.
    pub recursion: derive::dynamics::Recursion,
}

/// [`ModelDynamics`] of the model, for joints 1–6.
pub(crate) fn model_dynamics(
    spec: &Spec,
    model: &dynamics_spec::Model,
) -> Result<ModelDynamics, String> {
    let mut lowerer = lower::Lowerer::new(spec);
    let recursion =
        derive::dynamics::newton_euler(&mut lowerer, model).map_err(|e| e.to_string())?;
    let torques = derive::dynamics::joint_forces(&mut lowerer.dag, model, &recursion.moment);
    let joints: Vec<u8> = torques.tau.iter().map(|&(j, _)| j).collect();
    if joints != [1, 2, 3, 4, 5, 6] {
        return Err(format!(
            "the model's inverse dynamics has torques for joints {joints:?}, not for joints 1–6"
        ));
    }
    let rows = derive::crba::mass_matrix(&mut lowerer, model).map_err(|e| e.to_string())?;
    if rows.len() != 6 || rows.iter().any(|r| r.len() != 6) {
        return Err("the model's mass matrix is not 6 × 6".into());
    }
    let mut dag = lowerer.dag;
    let tau: [NodeId; 6] = std::array::from_fn(|k| torques.tau[k].1);
    let m: [[NodeId; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| rows[r][c]));
    // τ is linear in q̈: with q̈ = 0, through the canonical constructors (every M q̈ term
    // vanishes), it is the bias C q̇ + G.
    let src = dag.clone();
    let bias = crate::specialise::rebuild(&src, &mut dag, &tau, false, &mut |d, i| {
        Ok(match i.kind() {
            InputKind::Qdd(_) => d.constant(0.0),
            _ => d.input(i),
        })
    })?;
    let bias = std::array::from_fn(|k| bias[k]);
    Ok(ModelDynamics {
        dag,
        tau,
        m,
        bias,
        recursion,
    })
}

/// A function of the physical parameters as a call of the closed form on the parameter
/// maps' outputs, for when that is cheaper than the recursion.
fn composed(
    form: &PhysicalForm<'_>,
    outputs: usize,
    ops: OpCount,
) -> Result<GeneratedFunction, String> {
    let doc = form.composed_doc.iter().map(|d| quote::quote!(#[doc = #d]));
    let uses = crate::use_tokens(form.module, form.uses)?;
    let body = &form.composed;
    let tokens = quote::quote! {
        #uses
        #(#doc)*
        #[must_use]
        #body
    };
    Ok(GeneratedFunction {
        module: form.module,
        source: crate::format_module(form.module, tokens, &format!("{}.", form.summary), &[])?,
        stats: FunctionStats {
            name: form.module.to_string(),
            outputs,
            written: OpCount::default(),
            tree: OpCount::default(),
            emitted: ops,
            candidates: Vec::new(),
            prepared: None,
            specialised: Vec::new(),
        },
        // A call of other generated functions has no DAG of its own: their outputs carry
        // the fingerprints.
        values: Vec::new(),
        value_changed: Vec::new(),
        canonical: None,
        miscounted: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_spec::InputId;

    /// The composition is the call it should be, with and without gravity: the tokens of
    /// the hand-written functions it replaced.
    #[test]
    fn a_composition_calls_the_base_parameter_function_with_the_maps() {
        let with_gravity = quote::quote! {
            pub fn inverse_dynamics_physical<T: crate::Real>(
                q: &[T; 6],
                qd: &[T; 6],
                qdd: &[T; 6],
                g: &Geometry,
                ip: &InertialParams,
                g0: f64,
            ) -> InverseDynamics<T> {
                let p = super::base_parameters::base_parameters(g, ip);
                let pg = super::gravity_parameters::gravity_parameters(g, ip);
                super::inverse_dynamics::inverse_dynamics(q, qd, qdd, &p, &pg, g0)
            }
        };
        let got = composed_call(
            "inverse_dynamics_physical",
            &["q", "qd", "qdd"],
            "InverseDynamics",
            "inverse_dynamics",
            "inverse_dynamics",
            true,
        );
        assert_eq!(got.to_string(), with_gravity.to_string());
        let without = quote::quote! {
            pub fn mass_matrix_physical<T: crate::Real>(
                q: &[T; 6],
                g: &Geometry,
                ip: &InertialParams,
            ) -> MassMatrixUpper<T> {
                let p = super::base_parameters::base_parameters(g, ip);
                super::mass_matrix::mass_matrix_upper(q, &p)
            }
        };
        let got = composed_call(
            "mass_matrix_physical",
            &["q"],
            "MassMatrixUpper",
            "mass_matrix",
            "mass_matrix_upper",
            false,
        );
        assert_eq!(got.to_string(), without.to_string());
    }

    fn plan(node: NodeId) -> FunctionPlan {
        FunctionPlan {
            lanes: None,
            name: "f".into(),
            doc: Vec::new(),
            params: vec![Param::Q],
            output_struct: "F".into(),
            struct_doc: Vec::new(),
            define_struct: true,
            outputs: vec![OutputValue {
                field: "x".into(),
                nodes: vec![node],
                doc: String::new(),
                comments: Vec::new(),
            }],
        }
    }

    /// Of two forms the one with fewer emitted operations is emitted and marked, whatever
    /// the order; on a tie the first is kept.
    #[test]
    fn the_cheapest_form_is_emitted_and_a_tie_keeps_the_first() {
        let mut dag = Dag::default();
        let s2 = dag.trig_q(2, true);
        let c2 = dag.trig_q(2, false);
        let qd = InputId::of(InputKind::Qd(1)).map(|i| dag.input(i));
        let qd = qd.unwrap_or_else(|| dag.constant(1.0));
        // The choice is by cost alone: s2·(qd·c2 + 1) needs three operations more than qd·s2.
        let a = dag.mul(&[qd, s2, c2]);
        let long = dag.add(&[a, s2]);
        let short = dag.mul(&[qd, s2]);
        let forms = |first: NodeId, second: NodeId| {
            vec![
                Form {
                    name: "first",
                    plan: plan(first),
                    expand: false,
                },
                Form {
                    name: "second",
                    plan: plan(second),
                    expand: false,
                },
            ]
        };
        let (_, e, c) = cheapest(&dag, forms(long, short), &[]).expect("two forms");
        let (_, e2, c2) = cheapest(&dag, forms(short, long), &[]).expect("two forms");
        assert_eq!(e.ops, e2.ops);
        assert!(c[1].emitted && !c[0].emitted, "{c:?}");
        assert!(c2[0].emitted && !c2[1].emitted, "{c2:?}");
        assert!(c[1].ops.total() < c[0].ops.total(), "{c:?}");
        let (_, _, tie) = cheapest(&dag, forms(short, short), &[]).expect("two forms");
        assert!(tie[0].emitted && !tie[1].emitted, "{tie:?}");
    }

    fn stats(name: &str, total: u64) -> FunctionStats {
        FunctionStats {
            name: name.into(),
            outputs: 1,
            written: OpCount::default(),
            tree: OpCount::default(),
            emitted: OpCount {
                add: total,
                ..OpCount::default()
            },
            candidates: Vec::new(),
            prepared: None,
            specialised: Vec::new(),
        }
    }

    /// τ from physical parameters is the recursion when that is cheaper than the closed
    /// form after the parameter maps, and a call of those three functions otherwise.
    #[test]
    fn torques_from_physical_parameters_take_the_cheaper_of_recursion_and_closed_form() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let choose = |closed: u64| {
            let others = [
                stats("inverse_dynamics", closed),
                stats("base_parameters", 0),
                stats("gravity_parameters", 0),
            ];
            inverse_dynamics_physical(&spec, &others)
                .unwrap_or_else(|e| panic!("{e}"))
                .expect("the appendix has a model")
        };
        let expensive = choose(1_000_000);
        assert!(
            expensive.stats.candidates[0].emitted,
            "{:?}",
            expensive.stats.candidates
        );
        assert!(!expensive.source.contains("base_parameters(g, ip)"));
        let cheap = choose(1);
        assert!(
            cheap.stats.candidates[1].emitted,
            "{:?}",
            cheap.stats.candidates
        );
        assert_eq!(cheap.stats.emitted.total(), 1);
        assert!(
            cheap
                .source
                .contains("super::base_parameters::base_parameters(g, ip)")
        );
        assert!(syn::parse_file(&cheap.source).is_ok(), "{}", cheap.source);
        // Without the closed form's counts there is nothing to compare with.
        assert!(
            inverse_dynamics_physical(&spec, &[])
                .unwrap_or_else(|e| panic!("{e}"))
                .is_none()
        );
    }
}
