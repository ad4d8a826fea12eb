//! The code generator: spec → expression DAG → optimised DAG → Rust tokens → formatted file.
//!
//! One readable pipeline, [`generate`]: for each generated function, lower its
//! definitions into one hash-consed DAG (canonical forms make equal terms meet, which is
//! common-subexpression elimination across all outputs of the function), emit tokens with
//! `quote`, format with `prettyplease`, and put a header and traceability comments on it.
//! The output depends only on the spec: no hash-map order, clock or path reaches it.

pub mod candidates;
pub mod dag;
mod dag_eval;
pub mod derive;
mod derived;
pub mod emit;
mod hoist;
mod ldlt;
pub mod lower;
pub mod optimise;
mod physical_derivatives;
pub mod prove;
pub mod robot;
pub mod specialise;
pub mod stats;

use dynamics_spec::{Definition, Group, Key, Spec};
use emit::{FunctionPlan, OutputValue, Param};
use stats::OpCount;

/// The stack of a generator thread: the recursive passes (factorisation, expansion,
/// differentiation) go as deep as the DAG, and std's default of 2 MiB for spawned threads
/// is a quarter of the main thread's. Only the pages touched are used.
const STACK: usize = 64 << 20;

/// Spawns a scoped generator thread with [`STACK`]; like `Scope::spawn`, it panics only if
/// the operating system cannot create a thread.
pub(crate) fn spawn<'scope, 'env, T: Send + 'scope>(
    scope: &'scope std::thread::Scope<'scope, 'env>,
    f: impl FnOnce() -> T + Send + 'scope,
) -> std::thread::ScopedJoinHandle<'scope, T> {
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn_scoped(scope, f)
        .unwrap_or_else(|e| panic!("cannot create a code generation thread: {e}"))
}

/// The result of a generator thread ([`spawn`]). A thread only panics on a bug in codegen;
/// that is surfaced as an error.
pub(crate) fn joined<T>(
    h: std::thread::ScopedJoinHandle<'_, Result<T, String>>,
) -> Result<T, String> {
    h.join()
        .unwrap_or_else(|_| Err("a code generation thread panicked".to_string()))
}

/// `f` of every item, each on a generator thread of its own ([`spawn`]), the results in
/// the items' order (so nothing depends on the threads). A thread only panics on a bug in
/// codegen; that is surfaced as an error.
pub(crate) fn on_threads<I: Sync, T: Send>(
    items: &[I],
    f: impl Fn(&I) -> Result<T, String> + Sync,
) -> Vec<Result<T, String>> {
    std::thread::scope(|scope| {
        let f = &f;
        let handles: Vec<_> = items
            .iter()
            .map(|item| spawn(scope, move || f(item)))
            .collect();
        handles.into_iter().map(joined).collect()
    })
}

// The passes and the naming keep their paths from before the folders.
pub use emit::hash;
pub use optimise::{factor, poly, products};

/// A file the generator writes, relative to the workspace root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GeneratedFile {
    /// Path relative to the workspace root, with `/` separators.
    pub path: String,
    /// The whole contents.
    pub contents: String,
    /// `(variable, value fingerprint)` of each output of the file's function, in order
    /// (empty for `mod.rs`); the same fingerprints are in the file, after [`VALUE_MARK`].
    pub values: Vec<(String, String)>,
}

pub use emit::VALUE_MARK;

/// Operation counts of one generated function.
#[derive(Clone, Debug)]
pub struct FunctionStats {
    /// The function's name.
    pub name: String,
    /// Number of output values.
    pub outputs: usize,
    /// As written in the spec.
    pub written: OpCount,
    /// As a tree after canonicalisation, before sharing (before CSE).
    pub tree: OpCount,
    /// As emitted, with common subexpressions shared (after CSE).
    pub emitted: OpCount,
    /// The candidate forms the function was chosen from, when there was a choice.
    pub candidates: Vec<candidates::Candidate>,
    /// As emitted with the parameters prepared once (`<name>_prepared`, see `hoist`), for
    /// a function with physical parameters.
    pub prepared: Option<OpCount>,
    /// As emitted specialised to each parameter set it was specialised to: `(the
    /// parameter file's name, operations)`.
    pub specialised: Vec<(String, OpCount)>,
}

/// A generated function: its source (one module file) and its counts.
pub(crate) struct GeneratedFunction {
    /// Module name (the file is `dynamics-gen/src/generated/<module>.rs`).
    pub module: &'static str,
    /// Formatted source of the module.
    pub source: String,
    /// Operation counts.
    pub stats: FunctionStats,
    /// `(variable, value fingerprint)` of each output.
    pub values: Vec<(String, String)>,
    /// Outputs whose value the optimisation changed (a bug of codegen; empty).
    pub value_changed: Vec<String>,
    /// The canonical DAG and plan, kept for functions that take parameters, which
    /// [`specialise`] rebuilds with the parameters as constants.
    pub canonical: Option<Box<specialise::Canonical>>,
    /// The emitted count and the DAG cost the optimiser chose by, if they differ (a bug of
    /// codegen; `None`).
    pub miscounted: Option<(stats::OpCount, stats::OpCount)>,
}

pub(crate) const HEADER: &str = "// @generated by `cargo xtask regen` from dynamics-spec/spec/*.eqs. Do not edit:\n\
// change the spec and run `cargo xtask regen`; `cargo xtask check` fails if this is stale.\n";

/// Where the generated modules live, relative to the workspace root.
pub const GENERATED_DIR: &str = "dynamics-gen/src/generated";

struct GroupInfo {
    group: Group,
    module: &'static str,
    function: &'static str,
    output_struct: &'static str,
    params: &'static [Param],
    uses: &'static str,
    summary: &'static str,
}

const GROUPS: [GroupInfo; 5] = [
    GroupInfo {
        group: Group::BaseParams,
        module: "base_parameters",
        function: "base_parameters",
        output_struct: "BaseParams",
        params: &[Param::Geometry, Param::Inertials],
        uses: "use crate::{Geometry, InertialParams};",
        summary: "The base parameters p1…p51 (no p8) from geometry, masses and inertia tensors",
    },
    GroupInfo {
        group: Group::MassMatrix,
        module: "mass_matrix",
        function: "mass_matrix_upper",
        output_struct: "MassMatrixUpper",
        params: &[Param::Q, Param::BaseParams],
        uses: "use super::base_parameters::BaseParams;",
        summary: "The upper triangle of the joint-space inertia matrix M(q)",
    },
    GroupInfo {
        group: Group::Kinematics,
        module: "kinematics",
        function: "link_kinematics",
        output_struct: "KinematicsValues",
        params: &[Param::Q, Param::Qd, Param::Qdd, Param::Geometry],
        uses: "use crate::Geometry;",
        summary: "Body-frame angular velocity and acceleration of links 1–6 and the linear accelerations of their centres of mass and of the tool's",
    },
    GroupInfo {
        group: Group::GravityParams,
        module: "gravity_parameters",
        function: "gravity_parameters",
        output_struct: "GravityParams",
        params: &[Param::Geometry, Param::Inertials],
        uses: "use crate::{Geometry, InertialParams};",
        summary: "The gravity parameters pg1, pg2, … (first moments of mass; derived here, not in the paper)",
    },
    GroupInfo {
        group: Group::Gravity,
        module: "gravity",
        function: "gravity_torques",
        output_struct: "GravityTorques",
        params: &[Param::Q, Param::GravityParams, Param::GravityMagnitude],
        uses: "use super::gravity_parameters::GravityParams;",
        summary: "The gravity torques G(q) = ∂V/∂q for gravity g0 along base −z (derived here, not in the paper)",
    },
];

/// The Rust field name of a definition (`aS3` → `a_s3`, `M13` → `m13`).
pub fn field_name(def_name: &str) -> String {
    if let Some(rest) = def_name.strip_prefix("aS") {
        return format!("a_s{}", rest.to_ascii_lowercase());
    }
    def_name.to_ascii_lowercase()
}

fn describe(def: &Definition) -> String {
    let what = match def.key {
        Key::Omega(i) => format!("Angular velocity ω{i} of link {i}, in frame {i}"),
        Key::Epsilon(i) => format!("Angular acceleration ε{i} of link {i}, in frame {i}"),
        Key::ToolAcceleration => {
            "Linear acceleration a_ST of the tool's centre of mass, in frame T".to_string()
        }
        Key::ComAcceleration(i) => {
            format!("Linear acceleration a_S{i} of the centre of mass of link {i}, in frame {i}")
        }
        Key::Mass(i, j) if i != j => format!("M{i}{j} = M{j}{i} of the inertia matrix"),
        Key::Mass(i, j) => format!("M{i}{j} of the inertia matrix"),
        Key::Coriolis(i, j) => format!("C{i}{j} of the Coriolis matrix"),
        Key::GravityParam(k) => format!("Gravity parameter pg{k} (derived here, not in the paper)"),
        Key::Gravity(i) => {
            format!("Gravity torque G{i} = ∂V/∂q{i} (derived here, not in the paper)")
        }
        Key::BaseParam(k) => format!("Base parameter p{k}"),
    };
    let source = if def.label.starts_with('D') {
        "derivation"
    } else {
        "appendix"
    };
    format!(" {what}: {source} ({}), `{}`.", def.label, def.location)
}

/// Lowers, optimises and emits the function of one group, if the spec has definitions of it.
fn generate_group(spec: &Spec, info: &GroupInfo) -> Result<Option<GeneratedFunction>, String> {
    let defs: Vec<(usize, &Definition)> = spec.group(info.group).collect();
    if defs.is_empty() {
        return Ok(None);
    }
    let mut lowerer = lower::Lowerer::new(spec);
    let mut outputs = Vec::new();
    let mut written = OpCount::default();
    for (index, def) in &defs {
        written += stats::written(def);
        let nodes = lowerer.definition(*index);
        if let Some(c) = lowerer.dag.non_finite_constant(&nodes) {
            return Err(format!(
                "{} ({}) at {}: its value folds to the constant {c}, which no generated code can hold (an overflow or a division by zero)",
                def.name, def.label, def.location
            ));
        }
        let comments = def
            .outputs
            .iter()
            .map(|o| match o.component {
                Some(axis) => format!("{}.{axis}: ({}) {}", def.name, o.label, def.location),
                None => format!("{}: ({}) {}", def.name, o.label, def.location),
            })
            .collect();
        outputs.push(OutputValue {
            field: field_name(&def.name),
            nodes,
            doc: describe(def),
            comments,
        });
    }
    let first = defs
        .first()
        .map(|(_, d)| d.label.clone())
        .unwrap_or_default();
    let last = defs
        .last()
        .map(|(_, d)| d.label.clone())
        .unwrap_or_default();
    let files: std::collections::BTreeSet<&str> = defs
        .iter()
        .map(|(_, d)| {
            d.location
                .rsplit_once(':')
                .map_or(d.location.as_str(), |(f, _)| f)
        })
        .collect();
    let plan = FunctionPlan {
        lanes: None,
        name: info.function.to_string(),
        doc: vec![
            format!(" {}.", info.summary),
            String::new(),
            format!(" Equations ({first})–({last}) of the appendix, from {}.", files.into_iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(", ")),
            " Branch-free and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".to_string(),
        ],
        params: info.params.to_vec(),
        output_struct: info.output_struct.to_string(),
        struct_doc: vec![format!(" Outputs of [`{}`], named after the appendix.", info.function)],
        define_struct: true,
        outputs,
    };
    let extra = if matches!(info.group, Group::BaseParams | Group::GravityParams) {
        base_params_arrays(&plan)
    } else {
        proc_macro2::TokenStream::new()
    };
    // Link kinematics has a second form: the forward recursion over the model, in the
    // same DAG; the cheaper of the two is emitted.
    let derived = if info.group == Group::Kinematics {
        candidates::derived_kinematics(spec, &mut lowerer, &plan)?
    } else {
        None
    };
    let dag = lowerer.dag;
    let Some(derived) = derived else {
        return finish(
            info.module,
            info.summary,
            info.uses,
            &dag,
            &plan,
            written,
            extra,
        )
        .map(Some);
    };
    let forms = vec![
        candidates::Form {
            name: "transcribed",
            plan,
            expand: true,
        },
        candidates::Form {
            name: "Newton–Euler",
            plan: derived,
            expand: false,
        },
    ];
    let Some((plan, emitted, candidates)) = candidates::cheapest(&dag, forms, &[]) else {
        return Ok(None);
    };
    let mut f = finish_emitted(
        info.module,
        info.summary,
        info.uses,
        &dag,
        &plan,
        written,
        emitted,
        extra,
    )?;
    f.stats.candidates = candidates;
    Ok(Some(f))
}

/// Counts, emits and formats one function, from the cheapest of the optimised forms of
/// its DAG (see [`optimise()`]).
pub(crate) fn finish(
    module: &'static str,
    summary: &str,
    uses: &str,
    dag: &dag::Dag,
    plan: &FunctionPlan,
    written: OpCount,
    extra: proc_macro2::TokenStream,
) -> Result<GeneratedFunction, String> {
    let emitted = optimise(dag, plan, true, &[]);
    let mut f = finish_emitted(module, summary, uses, dag, plan, written, emitted, extra)?;
    if specialise::takes_parameters(plan) {
        f.canonical = Some(specialise::Canonical::boxed(dag, plan, uses, summary, true));
    }
    Ok(f)
}

/// [`finish`] for a recursion or factorisation unrolled into the DAG, optimised without
/// the polynomial expansion (see [`optimise()`]); `declared` names the parameters of a
/// model that declares its own (`prm.NAME` in the emitted code), empty for the appendix.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_with(
    module: &'static str,
    summary: &str,
    uses: &str,
    dag: &dag::Dag,
    plan: &FunctionPlan,
    written: OpCount,
    extra: proc_macro2::TokenStream,
    declared: &[String],
) -> Result<GeneratedFunction, String> {
    let emitted = optimise(dag, plan, false, declared);
    finish_emitted(module, summary, uses, dag, plan, written, emitted, extra)
}

/// The optimised emission of `plan` with the fewest operations. Six factorisation
/// strategies are tried on the sums as they are and, with `expand`, also on everything
/// expanded to the polynomial normal form and refactorised. Expansion suits closed forms;
/// it destroys the sharing of a recursion unrolled into the DAG, whose candidates are
/// optimised without it. Each form is costed on its DAG ([`stats::emitted`]) and only the
/// cheapest is emitted.
pub(crate) fn optimise(
    dag: &dag::Dag,
    plan: &FunctionPlan,
    expand: bool,
    declared: &[String],
) -> emit::Emitted {
    optimise_cached(dag, plan, expand, declared, &mut Vec::new())
}

/// [`optimise()`] with the expanded runs of earlier forms of the same DAG (see
/// [`ExpandedRuns`]): a form that expands to the same polynomials as one of them takes its
/// runs instead of repeating them.
pub(crate) fn optimise_cached(
    dag: &dag::Dag,
    plan: &FunctionPlan,
    expand: bool,
    declared: &[String],
    cache: &mut Vec<ExpandedRuns>,
) -> emit::Emitted {
    let (mut emitted, d, roots) = optimised_form_cached(dag, plan, expand, declared, cache);
    // A recursion's optimised form is what its specialisation folds the parameters into.
    if !expand {
        emitted.form = Some(Box::new((d, roots)));
    }
    emitted
}

/// [`optimise()`], with the DAG and the roots (the outputs' nodes in order) of the form
/// emitted, so that another function can be built on top of an optimised one (the LDLᵀ
/// on M).
pub(crate) fn optimised_form(
    dag: &dag::Dag,
    plan: &FunctionPlan,
    expand: bool,
    declared: &[String],
) -> (emit::Emitted, dag::Dag, Vec<dag::NodeId>) {
    optimised_form_cached(dag, plan, expand, declared, &mut Vec::new())
}

fn optimised_form_cached(
    dag: &dag::Dag,
    plan: &FunctionPlan,
    expand: bool,
    declared: &[String],
    cache: &mut Vec<ExpandedRuns>,
) -> (emit::Emitted, dag::Dag, Vec<dag::NodeId>) {
    let (d, roots) = best_form_cached(dag, &plan.roots(), expand, cache);
    (emit_at(&d, plan, &roots, declared), d, roots)
}

/// `plan` emitted from `dag` with its outputs' nodes replaced, in order, by `roots`.
pub(crate) fn emit_at(
    dag: &dag::Dag,
    plan: &FunctionPlan,
    roots: &[dag::NodeId],
    declared: &[String],
) -> emit::Emitted {
    let mut plan = plan.clone();
    plan.set_roots(roots);
    emit::emit_with(dag, &plan, declared)
}

/// The optimised form of [`optimised_form`] before emission: its DAG and the roots in it
/// (a copy; `dag` stays as it is).
pub(crate) fn best_form(
    dag: &dag::Dag,
    roots: &[dag::NodeId],
    expand: bool,
) -> (dag::Dag, Vec<dag::NodeId>) {
    best_form_cached(dag, roots, expand, &mut Vec::new())
}

/// One optimisation run: its cost on the DAG, the DAG and the roots in it.
type Run = (u64, dag::Dag, Vec<dag::NodeId>);

/// The runs on the expanded form of one set of roots, one per strategy in the order of
/// [`factor::STRATEGIES`], with the polynomials they were built from. Two forms of one
/// function that expand to the same polynomials (∂τ as a whole and assembled from ∂M, C
/// and G) have the same expanded runs: the second takes them from the first.
pub(crate) struct ExpandedRuns {
    polys: Vec<poly::Poly>,
    runs: Vec<Run>,
}

/// [`best_form`], taking the expanded runs from `cache` when an entry has the same
/// polynomials, and adding this call's runs to it otherwise.
fn best_form_cached(
    dag: &dag::Dag,
    roots: &[dag::NodeId],
    expand: bool,
    cache: &mut Vec<ExpandedRuns>,
) -> (dag::Dag, Vec<dag::NodeId>) {
    let roots = roots.to_vec();
    let expanded: Vec<poly::Poly> = if expand {
        let mut expander = poly::Expander::new();
        roots.iter().map(|&r| expander.expand(dag, r)).collect()
    } else {
        Vec::new()
    };
    let known = cache.iter().position(|c| expand && c.polys == expanded);
    let forms: &[bool] = if expand { &[false, true] } else { &[false] };
    // Without expansion, the DAG as it is (the recursion's own sharing) is a form too. The
    // forms are built on copies, so that the caller's DAG stays canonical.
    let best: Option<(u64, dag::Dag, Vec<dag::NodeId>)> = (!expand).then(|| {
        (
            stats::emitted(dag, &roots).total(),
            dag.clone(),
            roots.clone(),
        )
    });
    // Every strategy on every form, each on its own copy and thread; the first of the
    // cheapest wins, in this order, so the choice does not depend on the threads.
    let runs: Vec<(factor::Strategy, bool)> = factor::STRATEGIES
        .iter()
        .flat_map(|&strategy| forms.iter().map(move |&e| (strategy, e)))
        .filter(|&(_, e)| !(e && known.is_some()))
        .collect();
    // Two strategies often factorise a function to the very same DAG: the products are
    // then shared (the dearest step) once, and the copies take that run's result.
    let factorised: Vec<(dag::Dag, Vec<dag::NodeId>)> = std::thread::scope(|s| {
        let handles: Vec<_> = runs
            .iter()
            .map(|&(strategy, expanded_form)| {
                let (expanded, roots) = (&expanded, &roots);
                spawn(s, move || {
                    let mut d = dag.clone();
                    let new_roots: Vec<_> = if expanded_form {
                        expanded
                            .iter()
                            .map(|p| poly::rebuild(&mut d, p, strategy))
                            .collect()
                    } else {
                        factor::factorise(&mut d, roots, strategy)
                    };
                    (d, new_roots)
                })
            })
            .collect();
        // A run only panics on a bug in codegen; the panic goes on to the caller's thread.
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    let first_same: Vec<usize> = (0..factorised.len())
        .map(|k| {
            let (d, r) = &factorised[k];
            (0..k)
                .find(|&j| factorised[j].1 == *r && factorised[j].0.same_nodes(d))
                .unwrap_or(k)
        })
        .collect();
    let mut shared: Vec<Option<Run>> = std::thread::scope(|s| {
        let handles: Vec<_> = factorised
            .into_iter()
            .enumerate()
            .map(|(k, (mut d, new_roots))| {
                (first_same[k] == k).then(|| {
                    spawn(s, move || {
                        let new_roots = products::share_pairs(&mut d, &new_roots);
                        (stats::emitted(&d, &new_roots).total(), d, new_roots)
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))))
            .collect()
    });
    for k in 0..shared.len() {
        if shared[k].is_none() {
            shared[k] = shared[first_same[k]].clone();
        }
    }
    let results: Vec<Run> = shared.into_iter().flatten().collect();
    // The runs in the order of `STRATEGIES` × forms, the expanded ones kept in the cache:
    // (cost, where) with `where` the run's index in `results` or in the cache's entry.
    let mut computed = results.into_iter();
    let mut expanded_runs: Vec<Run> = Vec::new();
    let mut order: Vec<(u64, Option<usize>, usize)> = Vec::new();
    let mut plain: Vec<Run> = Vec::new();
    for k in 0..factor::STRATEGIES.len() {
        for &e in forms {
            if e {
                let cost = match known {
                    Some(c) => cache[c].runs[k].0,
                    None => {
                        let Some(run) = computed.next() else { continue };
                        let cost = run.0;
                        expanded_runs.push(run);
                        cost
                    }
                };
                order.push((cost, Some(k), 0));
            } else if let Some(run) = computed.next() {
                order.push((run.0, None, plain.len()));
                plain.push(run);
            }
        }
    }
    let entry = match known {
        Some(c) => c,
        None if expand => {
            cache.push(ExpandedRuns {
                polys: expanded,
                runs: expanded_runs,
            });
            cache.len() - 1
        }
        None => usize::MAX,
    };
    let mut chosen: Option<(u64, Option<usize>, usize)> = None;
    for &(cost, k, i) in &order {
        if best.as_ref().is_none_or(|(b, _, _)| cost < *b)
            && chosen.is_none_or(|(c, _, _)| cost < c)
        {
            chosen = Some((cost, k, i));
        }
    }
    match chosen {
        Some((_, Some(k), _)) => {
            let (_, d, r) = &cache[entry].runs[k];
            (d.clone(), r.clone())
        }
        Some((_, None, i)) => {
            let (_, d, r) = plain.swap_remove(i);
            (d, r)
        }
        // The DAG as it is (a recursion) is the cheapest, or there was no run at all.
        None => match best {
            Some((_, d, new_roots)) => (d, new_roots),
            None => (dag.clone(), roots),
        },
    }
}

/// Formats an emitted function as its module and counts it.
///
/// # Errors
/// An output that needs a non-finite constant, or tokens that do not parse (a bug of the
/// emitter); the message names the module and the output.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_emitted(
    module: &'static str,
    summary: &str,
    uses: &str,
    dag: &dag::Dag,
    plan: &FunctionPlan,
    written: OpCount,
    emitted: emit::Emitted,
    extra: proc_macro2::TokenStream,
) -> Result<GeneratedFunction, String> {
    if !emitted.non_finite.is_empty() {
        let comments: std::collections::BTreeMap<&str, &str> = emitted
            .comments
            .iter()
            .map(|(v, c)| (v.as_str(), c.as_str()))
            .collect();
        let which: Vec<String> = emitted
            .non_finite
            .iter()
            .map(|v| {
                let from = comments
                    .get(v.as_str())
                    .map_or("", |c| c.split_once(VALUE_MARK).map_or(*c, |(c, _)| c));
                format!("`{v}` ({from})")
            })
            .collect();
        return Err(format!(
            "{module}: the value of {} needs a constant that is not finite (an overflow or a division by zero of constant folding), which no generated code can hold",
            which.join(", ")
        ));
    }
    let roots = plan.roots();
    check_lanes(module, dag, &roots, plan.lanes.as_ref())?;
    let tree = stats::tree(dag, &roots);
    // The optimiser rewrites forms, never values: the fingerprints of the canonical DAG
    // must be those of the emitted one. A difference is a bug of an optimisation pass,
    // reported by `generate` rather than emitted as a wrong result.
    let canonical =
        hash::plan_fingerprints(dag, &roots, &hash::Leaves::default(), plan.lanes.as_ref());
    let value_changed: Vec<String> = emitted
        .values
        .iter()
        .zip(&canonical)
        .filter(|((_, emitted), canonical)| emitted != *canonical)
        .map(|((var, _), _)| var.clone())
        .collect();
    let uses = use_tokens(module, uses)?;
    let body = emitted.tokens;
    let tokens = quote::quote! {
        #uses
        #body
        #extra
    };
    let source = format_module(module, tokens, &format!("{summary}."), &emitted.comments)?;
    let n_out = plan.outputs.iter().map(|o| o.nodes.len()).sum();
    Ok(GeneratedFunction {
        module,
        source,
        stats: FunctionStats {
            name: plan.name.clone(),
            outputs: n_out,
            written,
            tree,
            emitted: emitted.ops,
            candidates: Vec::new(),
            prepared: None,
            specialised: Vec::new(),
        },
        values: emitted.values,
        value_changed,
        canonical: None,
        miscounted: (emitted.ops != emitted.dag_ops).then_some((emitted.ops, emitted.dag_ops)),
    })
}

/// A vectorised function's lanes are whole: one lane (0…3) per output entry, a value for
/// every lane constant its outputs reach, and every lane read of a lane 0…3; a function
/// without lanes (`None`) reads none. Anything else is a bug of codegen, reported rather
/// than emitted (the emitter and the fingerprints would otherwise default it alike, and the
/// fingerprint check could not tell).
fn check_lanes(
    module: &str,
    dag: &dag::Dag,
    roots: &[dag::NodeId],
    lanes: Option<&emit::Lanes>,
) -> Result<(), String> {
    let Some(lanes) = lanes else {
        return match dag
            .reachable(roots)
            .into_iter()
            .find(|&id| matches!(dag.node(id), dag::Node::LaneOf(..)))
        {
            Some(_) => Err(format!(
                "{module}: codegen bug: a read of one lane in a function without lanes"
            )),
            None => Ok(()),
        };
    };
    if lanes.of_roots.len() != roots.len() {
        return Err(format!(
            "{module}: codegen bug: {} output entries but {} lanes",
            roots.len(),
            lanes.of_roots.len()
        ));
    }
    if let Some(l) = lanes.of_roots.iter().find(|&&l| l > 3) {
        return Err(format!("{module}: codegen bug: lane {l} of four"));
    }
    for id in dag.reachable(roots) {
        if let dag::Node::LaneOf(_, k) = dag.node(id)
            && *k > 3
        {
            return Err(format!("{module}: codegen bug: a read of lane {k} of four"));
        }
        if let dag::Node::Input(i) = dag.node(id)
            && let dynamics_spec::InputKind::Lane(k) = i.kind()
            && usize::from(k) >= lanes.constants.len()
        {
            return Err(format!(
                "{module}: codegen bug: lane constant {k} has no values ({} known)",
                lanes.constants.len()
            ));
        }
    }
    Ok(())
}

/// The `use` items of a module, written as text by the generator's tables.
///
/// # Errors
/// Text that is not Rust tokens (a bug of a table), naming the module.
pub(crate) fn use_tokens(module: &str, uses: &str) -> Result<proc_macro2::TokenStream, String> {
    uses.parse()
        .map_err(|e| format!("{module}: codegen's `use` items `{uses}` are not Rust tokens: {e}"))
}

/// `BaseParams::NAMES`, `to_array` and `from_array`: the parameter vector of
/// identification, in the order of the paper.
fn base_params_arrays(plan: &FunctionPlan) -> proc_macro2::TokenStream {
    let n = proc_macro2::Literal::usize_unsuffixed(plan.outputs.len());
    let names: Vec<&str> = plan.outputs.iter().map(|o| o.field.as_str()).collect();
    let fields: Vec<proc_macro2::Ident> = names
        .iter()
        .map(|f| quote::format_ident!("{}", f))
        .collect();
    let sname = quote::format_ident!("{}", plan.output_struct);
    quote::quote! {
        impl #sname {
            /// Number of base parameters.
            pub const LEN: usize = #n;
            /// Names of the parameters, in the order of [`Self::to_array`].
            pub const NAMES: [&'static str; #n] = [#(#names),*];
            /// The parameters as a vector, in the paper's order (p1, p2, …; no p8).
            #[must_use]
            pub fn to_array(&self) -> [f64; #n] {
                [#(self.#fields),*]
            }
            /// The parameters from a vector in the order of [`Self::to_array`].
            #[must_use]
            pub fn from_array(a: [f64; #n]) -> Self {
                let [#(#fields),*] = a;
                Self { #(#fields),* }
            }
        }
    }
}

/// Formats tokens as a module file with the header, and puts each traceability comment
/// above the `let` it belongs to.
///
/// # Errors
/// Tokens that do not parse as a Rust file (a bug of the emitter): the generator fails,
/// naming the module, and writes nothing, rather than checking in a file that does not
/// compile.
pub(crate) fn format_module(
    module: &str,
    tokens: proc_macro2::TokenStream,
    module_doc: &str,
    comments: &[(String, String)],
) -> Result<String, String> {
    format_module_with(HEADER, module, tokens, module_doc, comments)
}

/// [`format_module`] with another header.
pub(crate) fn format_module_with(
    header: &str,
    module: &str,
    tokens: proc_macro2::TokenStream,
    module_doc: &str,
    comments: &[(String, String)],
) -> Result<String, String> {
    let file: syn::File = syn::parse2(tokens).map_err(|e| {
        format!("codegen bug: the emitted module `{module}` is not valid Rust: {e}")
    })?;
    let formatted = prettyplease::unparse(&file);
    let map: std::collections::HashMap<&str, &str> = comments
        .iter()
        .map(|(v, c)| (v.as_str(), c.as_str()))
        .collect();
    let mut out = String::with_capacity(formatted.len() * 11 / 10 + 256);
    out.push_str(header);
    out.push_str(&format!("//! {module_doc}\n"));
    out.push('\n');
    for line in formatted.lines() {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix("let ") {
            let name = rest.split([' ', ':']).next().unwrap_or("");
            if let Some(c) = map.get(name) {
                let indent = &line[..line.len() - trimmed.len()];
                out.push_str(&format!("{indent}// {c}\n"));
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// Every generated file, in a fixed order, and the operation counts of each function.
///
/// # Errors
/// A spec that cannot be generated although it checks, such as an M that is not linear
/// in the base parameters (then there is no regressor).
pub fn generate(spec: &Spec) -> Result<(Vec<GeneratedFile>, Vec<FunctionStats>), String> {
    generate_with(spec, &[])
}

/// [`generate`], and also one module per [`specialise::Specialisation`]: the functions
/// that take parameters, specialised to its values (their files follow the run-time ones).
///
/// # Errors
/// As [`generate`], and a parameter a specialisation lacks.
pub fn generate_with(
    spec: &Spec,
    specialisations: &[specialise::Specialisation],
) -> Result<(Vec<GeneratedFile>, Vec<FunctionStats>), String> {
    let mut canonical = Vec::new();
    let mut files = Vec::new();
    let mut all_stats = Vec::new();
    let mut modules = Vec::new();
    // The transcribed groups, the derived functions and the part of the derivatives with
    // physical parameters that needs no other function are independent: they run at once.
    let (groups, derived, prepared) = std::thread::scope(|s| {
        let derived = spawn(s, || derived::all(spec));
        let prepared = spawn(s, || physical_derivatives::prepare(spec));
        let groups: Result<Vec<GeneratedFunction>, String> = GROUPS
            .iter()
            .filter_map(|info| generate_group(spec, info).transpose())
            .collect();
        (groups, joined(derived), joined(prepared))
    });
    let mut functions = groups?;
    functions.extend(derived?);
    // τ in physical parameters is chosen against the closed form and the parameter maps,
    // so it comes after them.
    for f in functions {
        push_function(&mut files, &mut modules, &mut all_stats, &mut canonical, f)?;
    }
    for candidate in [
        candidates::inverse_dynamics_physical,
        candidates::mass_matrix_physical,
        candidates::forward_dynamics_physical,
    ] {
        if let Some(f) = candidate(spec, &all_stats)? {
            push_function(&mut files, &mut modules, &mut all_stats, &mut canonical, f)?;
        }
    }
    // The derivatives with physical parameters are chosen against the base-parameter ones.
    let physical = match prepared? {
        Some(p) => physical_derivatives::finish(p, &all_stats)?,
        None => Vec::new(),
    };
    for f in physical {
        push_function(&mut files, &mut modules, &mut all_stats, &mut canonical, f)?;
    }
    let canonical: Vec<(&'static str, &specialise::Canonical)> =
        canonical.iter().map(|(m, c)| (*m, c.as_ref())).collect();
    // The functions with physical parameters, with those prepared once.
    if let Some(hoisted) = hoist::module(&canonical)? {
        for (module, file) in hoisted.files {
            files.push(file);
            modules.push(module);
        }
        for (name, ops) in hoisted.counts {
            if let Some(st) = all_stats.iter_mut().find(|st| st.name == name) {
                st.prepared = Some(ops);
            }
        }
        all_stats.push(hoisted.set);
    }
    let mut mod_rs = String::from(HEADER);
    mod_rs.push_str("//! The generated modules; the crate root wraps them in nalgebra types.\n");
    mod_rs.push_str(
        "//! They are formatted by prettyplease when generated, so rustfmt leaves them alone.\n\n",
    );
    modules.sort_unstable();
    for m in modules {
        mod_rs.push_str(&format!("#[rustfmt::skip]\npub mod {m};\n"));
    }
    files.push(GeneratedFile {
        path: format!("{GENERATED_DIR}/mod.rs"),
        contents: mod_rs,
        values: Vec::new(),
    });
    files.sort_by(|a, b| a.path.cmp(&b.path));
    for s in specialisations {
        let (module, counts) = specialise::module(&canonical, s)?;
        files.extend(module);
        for (name, ops) in counts {
            if let Some(st) = all_stats.iter_mut().find(|st| st.name == name) {
                st.specialised.push((s.source.clone(), ops));
            }
        }
    }
    Ok((files, all_stats))
}

/// Adds one generated function's file, module, counts and (if it keeps one, for
/// specialisation) canonical form, or fails if optimising it changed the value of an
/// output.
fn push_function(
    files: &mut Vec<GeneratedFile>,
    modules: &mut Vec<String>,
    all_stats: &mut Vec<FunctionStats>,
    canonical: &mut Vec<(&'static str, Box<specialise::Canonical>)>,
    mut f: GeneratedFunction,
) -> Result<(), String> {
    if let Some(c) = f.canonical.take() {
        canonical.push((f.module, c));
    }
    if !f.value_changed.is_empty() {
        return Err(format!(
            "codegen bug: optimising {} changed the value of {} (or folded a constant that is not a short dyadic rational, such as 0.1, in another order; see ARCHITECTURE.md)",
            f.module,
            f.value_changed.join(" ")
        ));
    }
    check_count(&f)?;
    files.push(GeneratedFile {
        path: format!("{GENERATED_DIR}/{}.rs", f.module),
        contents: f.source,
        values: f.values,
    });
    modules.push(f.module.to_string());
    all_stats.push(f.stats);
    Ok(())
}

/// Fails if the operation count of a function as emitted differs from its cost on the
/// DAG, by which the optimiser chose its form.
pub(crate) fn check_count(f: &GeneratedFunction) -> Result<(), String> {
    match f.miscounted {
        None => Ok(()),
        Some((emitted, dag)) => Err(miscounted(f.module, emitted, dag)),
    }
}

/// [`check_count`] of an emission alone.
pub(crate) fn check_emitted_count(name: &str, e: &emit::Emitted) -> Result<(), String> {
    if e.ops == e.dag_ops {
        Ok(())
    } else {
        Err(miscounted(name, e.ops, e.dag_ops))
    }
}

fn miscounted(name: &str, emitted: OpCount, dag: OpCount) -> String {
    format!(
        "codegen bug: {name} emits {} operations, but its cost on the DAG is {}",
        emitted.total(),
        dag.total()
    )
}

/// The source of one group's module alone (for focused tests and snapshots).
///
/// # Errors
/// As [`generate`].
pub fn generate_module(
    spec: &Spec,
    group: Group,
) -> Result<Option<(String, FunctionStats)>, String> {
    let Some(info) = GROUPS.iter().find(|g| g.group == group) else {
        return Ok(None);
    };
    Ok(generate_group(spec, info)?.map(|f| (f.source, f.stats)))
}

/// The operation-count table printed by `cargo xtask stats`.
pub fn stats_table(stats: &[FunctionStats]) -> String {
    let mut out = String::new();
    out.push_str("Operations per call: as written in the spec / as a tree after canonicalisation (before CSE) / as emitted (after CSE).\n");
    out.push_str("trig = sin or cos evaluations (sin_cos counts 2).\n");
    out.push_str("total also counts lane broadcasts (one SIMD lane read into every lane).\n");
    out.push_str("prepared = as emitted with the parameters prepared once (`prepare_physical`).\n");
    out.push_str(
        "constant = as emitted specialised to the parameter file named (constants folded in).\n",
    );
    out.push_str(
        "form = a candidate form of the function, as emitted; the cheapest is emitted.\n\n",
    );
    out.push_str(&format!(
        "{:<26} {:>7}  {:<8} {:>7} {:>7} {:>5} {:>5} {:>8}\n",
        "function", "outputs", "stage", "add", "mul", "div", "trig", "total"
    ));
    for s in stats {
        for (stage, c) in [
            ("written", s.written),
            ("tree", s.tree),
            ("emitted", s.emitted),
        ] {
            let (name, outputs) = if stage == "written" {
                (s.name.as_str(), s.outputs.to_string())
            } else {
                ("", String::new())
            };
            out.push_str(&stats_row(name, &outputs, stage, &c, ""));
        }
        if let Some(c) = s.prepared {
            let name = crate::hoist::prepared_name(&s.name);
            out.push_str(&stats_row("", "", "prepared", &c, &name));
        }
        for (source, c) in &s.specialised {
            out.push_str(&stats_row("", "", "constant", c, source));
        }
        for c in &s.candidates {
            let mark = if c.emitted { " (emitted)" } else { "" };
            let note = format!("{}{mark}", c.form);
            out.push_str(&stats_row("", "", "form", &c.ops, &note));
        }
    }
    out
}

/// One line of [`stats_table`]: the function and its outputs (on its first line only),
/// the stage, the counts, and a note after them if there is one.
fn stats_row(name: &str, outputs: &str, stage: &str, c: &OpCount, note: &str) -> String {
    let counts = format!(
        "{name:<26} {outputs:>7}  {stage:<8} {:>7} {:>7} {:>5} {:>5} {:>8}",
        c.add,
        c.mul,
        c.div,
        c.trig,
        c.total()
    );
    if note.is_empty() {
        format!("{counts}\n")
    } else {
        format!("{counts}  {note}\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vectorised plan whose lanes are not whole is an error naming the function, not a
    /// default that the fingerprints would share.
    #[test]
    fn incomplete_lanes_are_codegen_errors() {
        let mut d = dag::Dag::default();
        let lane = dynamics_spec::InputId::lane(1).expect("a lane constant");
        let qd1 = dynamics_spec::InputId::of(dynamics_spec::InputKind::Qd(1)).expect("q̇1");
        let (l, v) = (d.input(lane), d.input(qd1));
        let root = d.mul(&[l, v]);
        let whole = emit::Lanes {
            constants: vec![[1, 0, 0, 0], [0, 1, 0, 0]],
            of_roots: vec![1],
        };
        assert_eq!(check_lanes("f", &d, &[root], Some(&whole)), Ok(()));
        let short = emit::Lanes {
            of_roots: vec![],
            ..whole.clone()
        };
        assert!(
            check_lanes("f", &d, &[root], Some(&short))
                .is_err_and(|e| e.contains("1 output entries but 0 lanes"))
        );
        let fifth = emit::Lanes {
            of_roots: vec![4],
            ..whole.clone()
        };
        assert!(check_lanes("f", &d, &[root], Some(&fifth)).is_err_and(|e| e.contains("lane 4")));
        let missing = emit::Lanes {
            constants: vec![[1, 0, 0, 0]],
            ..whole.clone()
        };
        assert!(
            check_lanes("f", &d, &[root], Some(&missing))
                .is_err_and(|e| e.starts_with("f: ") && e.contains("lane constant 1"))
        );
        // A read of a fifth lane, and a read of a lane where there are none.
        let beyond = d.lane_of(root, 4);
        let read = d.lane_of(root, 3);
        assert!(
            check_lanes("f", &d, &[beyond], Some(&whole))
                .is_err_and(|e| e.contains("a read of lane 4 of four"))
        );
        assert_eq!(check_lanes("f", &d, &[read], Some(&whole)), Ok(()));
        assert!(
            check_lanes("f", &d, &[read], None)
                .is_err_and(|e| e.contains("a read of one lane in a function without lanes"))
        );
        assert_eq!(check_lanes("f", &d, &[root], None), Ok(()));
    }
    use dynamics_spec::{InputId, InputKind};

    /// (s2 + c3)(p1 + p3) as a product of sums and as four products expand to the same
    /// polynomial: the second form takes the first's expanded runs (one cache entry, not
    /// two) and ends where it would have without the cache (same cost, same values).
    #[test]
    fn forms_with_the_same_expansion_share_their_expanded_runs() {
        let mut d = dag::Dag::default();
        let (s2, c3) = (d.trig_q(2, true), d.trig_q(3, false));
        let p = |d: &mut dag::Dag, k| {
            let id = InputId::of(InputKind::BaseParam(k)).expect("p1 and p3 are inputs");
            d.input(id)
        };
        let (p1, p3) = (p(&mut d, 1), p(&mut d, 3));
        let (a, b) = (d.add(&[s2, c3]), d.add(&[p1, p3]));
        let product = d.mul(&[a, b]);
        let terms: Vec<dag::NodeId> = [(s2, p1), (s2, p3), (c3, p1), (c3, p3)]
            .iter()
            .map(|&(x, y)| d.mul(&[x, y]))
            .collect();
        let sum = d.add(&terms);
        assert_ne!(product, sum, "two forms, not one node");
        let mut cache = Vec::new();
        let _ = best_form_cached(&d, &[product], true, &mut cache);
        let (shared, shared_roots) = best_form_cached(&d, &[sum], true, &mut cache);
        assert_eq!(cache.len(), 1, "the second form found the first's runs");
        let (fresh, fresh_roots) = best_form(&d, &[sum], true);
        assert_eq!(
            stats::emitted(&shared, &shared_roots).total(),
            stats::emitted(&fresh, &fresh_roots).total()
        );
        assert_eq!(
            hash::fingerprints(&shared, &shared_roots),
            hash::fingerprints(&fresh, &fresh_roots)
        );
    }

    #[test]
    fn tokens_that_do_not_parse_are_an_error_not_a_compile_error_file() {
        let bad = quote::quote!(pub fn broken -> {});
        let e = format_module("broken_module", bad, "Doc.", &[]).expect_err("must fail");
        assert!(
            e.starts_with("codegen bug: the emitted module `broken_module` is not valid Rust"),
            "{e}"
        );
        let good = quote::quote!(
            pub fn fine() {}
        );
        let out = format_module("fine_module", good, "Doc.", &[]).expect("valid tokens");
        assert!(
            out.starts_with(HEADER) && out.contains("pub fn fine()"),
            "{out}"
        );
    }

    #[test]
    fn an_infinite_constant_reaching_the_emitter_is_an_error_naming_the_output() {
        // Built directly in the DAG, as a derived function could: the spec's own values
        // are checked when they are lowered.
        let mut dag = dag::Dag::default();
        let p1 = InputId::of(InputKind::BaseParam(1)).expect("p1");
        let p1 = dag.input(p1);
        let inf = dag.constant(f64::INFINITY);
        let m11 = dag.mul(&[inf, p1]);
        let m22 = dag.input(InputId::of(InputKind::BaseParam(2)).expect("p2"));
        let output = |field: &str, node, comment: &str| OutputValue {
            field: field.into(),
            nodes: vec![node],
            doc: String::new(),
            comments: vec![comment.into()],
        };
        let plan = FunctionPlan {
            lanes: None,
            name: "f".into(),
            doc: Vec::new(),
            params: vec![Param::Q, Param::BaseParams],
            output_struct: "F".into(),
            struct_doc: Vec::new(),
            define_struct: true,
            outputs: vec![
                output("m22", m22, "M22: (B.8) case.eqs:3"),
                output("m11", m11, "M11: (B.2) case.eqs:2"),
            ],
        };
        let emitted = emit::emit(&dag, &plan);
        assert_eq!(emitted.non_finite, ["m11"]);
        let e = finish_emitted(
            "mass_matrix",
            "Summary",
            "",
            &dag,
            &plan,
            OpCount::default(),
            emitted,
            proc_macro2::TokenStream::new(),
        )
        .err()
        .expect("must fail");
        assert!(
            e.starts_with("mass_matrix: the value of `m11` (M11: (B.2) case.eqs:2) needs a constant that is not finite"),
            "{e}"
        );
    }
}
