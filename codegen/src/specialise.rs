//! Parameters as constants: the generated functions specialised to one parameter set.
//!
//! The canonical DAG of each function that takes base parameters, gravity parameters or
//! g0 is rebuilt with those inputs replaced by constants, through the canonical
//! constructors, so that constants fold before optimisation (a term whose parameter is
//! zero vanishes, a product of parameters becomes one coefficient, like terms whose
//! coefficients now agree are collected). The result is optimised and emitted by the same
//! passes as the run-time functions, with the same names and signatures minus the
//! parameter arguments.
//!
//! Folded constants are rounded (0.1·0.3 is not an f64), and the optimiser's forms fold
//! them in other orders than the canonical DAG, so the exact value fingerprints of the two
//! forms differ by rounding; the check that optimisation kept every value is therefore
//! numeric here (`check_numerically`), not by fingerprint. The fingerprints the files
//! carry are those of the run-time function valued exactly at the parameters
//! (`exact_fingerprints`), so that regeneration reports a changed value only where one
//! changed, not where a new form rounds its folded constants differently.

use crate::GeneratedFile;
use crate::dag::{Dag, Node, NodeId};
use crate::emit::{FunctionPlan, Param};
use crate::hash::Fnv;
use crate::stats::OpCount;
use dynamics_spec::{InputId, InputKind};
use std::collections::BTreeMap;

/// A parameter set to specialise to, and where its module goes.
#[derive(Clone, Debug)]
pub struct Specialisation {
    /// The folder of the module, relative to the workspace root (or any path, for
    /// `cargo xtask specialise`), with `/` separators.
    pub dir: String,
    /// The value of each base parameter, gravity parameter and of g0.
    pub values: BTreeMap<InputId, f64>,
    /// The parameter file's name as the header shows it (no folder outside the
    /// repository).
    pub source: String,
    /// The parameter file's contents, whose hash the header shows.
    pub source_text: String,
    /// The path of the crate that defines `Real` (`crate` inside `dynamics-gen`,
    /// `dynamics_gen` for a module in a crate of its own).
    pub real_crate: &'static str,
    /// The command that writes the module, for the header (`cargo xtask regen`).
    pub command: &'static str,
}

/// A canonical function before optimisation, kept for specialisation.
#[derive(Clone)]
pub(crate) struct Canonical {
    pub dag: Dag,
    pub plan: FunctionPlan,
    pub uses: String,
    pub summary: String,
    /// Whether the optimiser may expand it to the polynomial normal form (a closed form),
    /// or must keep its sharing (a recursion unrolled into the DAG; see [`crate::optimise()`]).
    pub expand: bool,
    /// For a recursion, the optimised form of the run-time function (its DAG and the
    /// outputs' nodes), which the specialisation folds the parameters into (see
    /// [`folded_after_optimisation`]).
    pub optimised: Option<Box<(Dag, Vec<NodeId>)>>,
}

impl Canonical {
    /// A copy of a function's canonical DAG and plan, kept for specialisation.
    pub(crate) fn boxed(
        dag: &Dag,
        plan: &FunctionPlan,
        uses: &str,
        summary: &str,
        expand: bool,
    ) -> Box<Self> {
        Box::new(Canonical {
            dag: dag.clone(),
            plan: plan.clone(),
            uses: uses.to_string(),
            summary: summary.to_string(),
            expand,
            optimised: None,
        })
    }

    /// The canonical form with the optimised form of the run-time function (`Emitted::form`).
    pub(crate) fn with_optimised(
        mut self: Box<Self>,
        optimised: Option<Box<(Dag, Vec<NodeId>)>>,
    ) -> Box<Self> {
        self.optimised = optimised;
        self
    }
}

/// Whether a function of the joint state takes parameters that a [`Specialisation`]
/// replaces: base or gravity parameters, or the masses and inertia tensors (with the
/// geometry). The functions that take only g0 or the geometry, such as the regressor and
/// the kinematics, are left at run time, and so are the parameter maps themselves, which
/// would become constants.
pub(crate) fn takes_parameters(plan: &FunctionPlan) -> bool {
    plan.params.contains(&Param::Q)
        && plan.params.iter().any(|p| {
            matches!(
                p,
                Param::BaseParams | Param::GravityParams | Param::Inertials
            )
        })
}

/// Whether a function takes the physical parameters (masses and inertia tensors), which
/// only a parameter file in the physical form gives.
fn takes_physical(plan: &FunctionPlan) -> bool {
    plan.params.contains(&Param::Inertials)
}

/// Whether the parameter set gives the physical parameters (see [`takes_physical`]).
fn gives_physical(s: &Specialisation) -> bool {
    s.values
        .keys()
        .any(|i| matches!(i.kind(), InputKind::Mass(_)))
}

fn is_parameter(kind: InputKind) -> bool {
    matches!(
        kind,
        InputKind::BaseParam(_)
            | InputKind::GravityParam(_)
            | InputKind::GravityMagnitude
            | InputKind::Geometry(_)
            | InputKind::Mass(_)
            | InputKind::Inertia(..)
    )
}

/// A specialised function's file and `(function, emitted operations)`.
type Specialised = (GeneratedFile, (String, OpCount));

/// A specialised module's files and its functions' `(name, emitted operations)`.
type Module = (Vec<GeneratedFile>, Vec<(String, OpCount)>);

/// FNV-1a 64 of the parameter file, as 16 hex digits.
pub fn file_hash(text: &str) -> String {
    format!("{:016x}", Fnv::new().bytes(text.as_bytes()).finish())
}

/// `roots` of `src` rebuilt into a new DAG with each input of `values` replaced by its
/// constant. Nodes are rebuilt in id order, so the new DAG depends on the old one and the
/// values alone.
///
/// A closed form is rebuilt through the canonical constructors, so that constants fold
/// everywhere. A recursion (`keep_structure`) keeps its sums and products as they are,
/// with only their constant parts folded: the canonical sum distributes a constant over a
/// sum (k·(a + b) = k·a + k·b, see [`Dag::add`]), which for a recursion, where each body's
/// quantities are sums that the next body multiplies by a parameter, would expand what the
/// recursion shares.
///
/// # Errors
/// A parameter the function uses that `values` lacks.
pub(crate) fn substitute(
    src: &Dag,
    roots: &[NodeId],
    values: &BTreeMap<InputId, f64>,
    keep_structure: bool,
) -> Result<(Dag, Vec<NodeId>), String> {
    for id in src.reachable(roots) {
        if let Node::Input(i) = src.node(id)
            && is_parameter(i.kind())
            && !values.contains_key(i)
        {
            return Err(format!("no value for the parameter `{}`", i.name()));
        }
    }
    Ok(substitute_inputs(src, roots, values, keep_structure))
}

/// [`substitute`] without the check: the inputs of `values` become constants, every other
/// input stays an input.
fn substitute_inputs(
    src: &Dag,
    roots: &[NodeId],
    values: &BTreeMap<InputId, f64>,
    keep_structure: bool,
) -> (Dag, Vec<NodeId>) {
    let mut d = Dag::default();
    let mut input = |d: &mut Dag, i: InputId| -> Result<NodeId, String> {
        Ok(match values.get(&i) {
            Some(&x) => d.constant(x),
            None => d.input(i),
        })
    };
    // `input` never fails, so neither does the rebuild.
    let new_roots = rebuild(src, &mut d, roots, keep_structure, &mut input).unwrap_or_default();
    (d, new_roots)
}

/// `roots` of `src` rebuilt into `dst`, each input replaced by what `input` makes of it
/// (itself, a constant, another node of `dst`). Nodes are rebuilt in id order, so the
/// result depends on the DAGs and `input` alone. With `keep_structure` sums and products
/// keep their shape and only their constant parts fold (see [`substitute`]); otherwise
/// every node goes through the canonical constructors.
///
/// # Errors
/// Those of `input`.
pub(crate) fn rebuild(
    src: &Dag,
    dst: &mut Dag,
    roots: &[NodeId],
    keep_structure: bool,
    input: &mut dyn FnMut(&mut Dag, InputId) -> Result<NodeId, String>,
) -> Result<Vec<NodeId>, String> {
    let d = dst;
    let mut map: Vec<Option<NodeId>> = vec![None; src.len()];
    for id in src.reachable(roots) {
        let m = |n: &NodeId| map[n.0 as usize].unwrap_or(NodeId(0));
        let new = match src.node(id) {
            Node::Const(b) => d.constant(f64::from_bits(*b)),
            Node::Input(i) => input(d, *i)?,
            Node::SinQ(q) => d.trig_q(*q, true),
            Node::CosQ(q) => d.trig_q(*q, false),
            // Never folded, even of a constant: that would take the platform's libm.
            Node::Sin(a) => d.sin_of(m(a)),
            Node::Cos(a) => d.cos_of(m(a)),
            Node::LaneOf(a, k) => d.lane_of(m(a), *k),
            Node::Add(ts) if keep_structure => {
                let ts: Vec<NodeId> = ts.iter().map(m).collect();
                let constant: f64 = ts.iter().filter_map(|&t| d.const_value(t)).sum();
                let mut rest: Vec<NodeId> = ts
                    .into_iter()
                    .filter(|&t| d.const_value(t).is_none())
                    .collect();
                if constant != 0.0 {
                    rest.push(d.constant(constant));
                }
                match rest.len() {
                    0 => d.constant(0.0),
                    1 => rest[0],
                    _ => d.intern_raw(Node::Add(rest)),
                }
            }
            Node::Add(ts) => {
                let ts: Vec<NodeId> = ts.iter().map(m).collect();
                d.add(&ts)
            }
            Node::Mul(c, fs) if keep_structure => {
                let fs: Vec<NodeId> = fs.iter().map(m).collect();
                let coef = fs
                    .iter()
                    .filter_map(|&f| d.const_value(f))
                    .fold(f64::from_bits(*c), |k, x| k * x);
                let rest: Vec<NodeId> = fs
                    .into_iter()
                    .filter(|&f| d.const_value(f).is_none())
                    .collect();
                if rest.is_empty() || coef == 0.0 {
                    d.constant(if rest.is_empty() { coef } else { 0.0 })
                } else if rest.len() == 1 && coef == 1.0 {
                    rest[0]
                } else {
                    d.intern_raw(Node::Mul(coef.to_bits(), rest))
                }
            }
            Node::Mul(c, fs) => {
                let mut items: Vec<NodeId> = fs.iter().map(m).collect();
                items.push(d.constant(f64::from_bits(*c)));
                d.mul(&items)
            }
            Node::Pow(b, n) => d.pow(m(b), *n),
            Node::Div(a, b) => d.div(m(a), m(b)),
        };
        map[id.0 as usize] = Some(new);
    }
    Ok(roots
        .iter()
        .map(|r| map[r.0 as usize].unwrap_or(NodeId(0)))
        .collect())
}

/// A recursion (or a factorisation) specialised the other way round: optimised with its
/// parameters as inputs, as at run time, and every parameter folded in after, keeping the
/// optimised form's sums and products (`keep_structure`). Folding first would make each
/// parameter a coefficient of its term, which the factorisation cannot take out of a sum
/// as it takes out a parameter, and the optimiser's canonical sums would then distribute
/// a folded coefficient over an inner sum, k·(a + b) = k·a + k·b ([`Dag::add`]): ∂τ with
/// the physical parameters had 6187 operations so, against 4924 at run time then. Folded last,
/// the result costs at most what the run-time function does, less what folds.
///
/// The run-time function's optimised form is reused when it was kept
/// ([`Canonical::optimised`]) and no parameter it uses is zero; otherwise the canonical
/// DAG, with its zero parameters replaced (their terms vanish), is optimised again.
///
/// # Errors
/// A parameter the function uses that `values` lacks.
fn folded_after_optimisation(
    c: &Canonical,
    roots: &[NodeId],
    values: &BTreeMap<InputId, f64>,
) -> Result<(Dag, Vec<NodeId>), String> {
    let zeros: BTreeMap<InputId, f64> = c
        .dag
        .reachable(roots)
        .into_iter()
        .filter_map(|id| match c.dag.node(id) {
            Node::Input(i) if is_parameter(i.kind()) => match values.get(i) {
                Some(&x) => (x == 0.0).then_some(Ok((*i, x))),
                None => Some(Err(format!("no value for the parameter `{}`", i.name()))),
            },
            _ => None,
        })
        .collect::<Result<_, _>>()?;
    let (best, best_roots) = match &c.optimised {
        Some(form) if zeros.is_empty() => (form.0.clone(), form.1.clone()),
        _ => {
            let (dag, roots) = substitute_inputs(&c.dag, roots, &zeros, true);
            crate::best_form(&dag, &roots, false)
        }
    };
    Ok(substitute_inputs(&best, &best_roots, values, true))
}

/// Seeded joint states at which the specialised form is compared with the canonical one.
const CHECK_POINTS: u64 = 8;

/// Fails if the optimised specialised DAG differs from the canonical one with the
/// parameters as inputs by more than rounding: at [`CHECK_POINTS`] seeded states, every
/// output within 1e-9 of the largest entry of its output array (`arrays`: their lengths,
/// in the order of the roots) at that state. An optimisation bug changes a value by a
/// term, far beyond that. A vectorised function (`lanes`) is valued lane by lane
/// ([`Dag::eval_lanes`]), each output in its own lane.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_numerically(
    name: &str,
    canonical: &Dag,
    canonical_roots: &[NodeId],
    arrays: &[usize],
    values: &BTreeMap<InputId, f64>,
    optimised: &Dag,
    optimised_roots: &[NodeId],
    lanes: Option<&crate::emit::Lanes>,
) -> Result<(), String> {
    for point in 0..CHECK_POINTS {
        let state = |i: InputId| -> f64 {
            if let Some(&x) = values.get(&i) {
                return x;
            }
            // A value in [−2, 2) from the input's name and the point.
            let h = Fnv::new().word(point).bytes(i.name().as_bytes()).finish();
            (h >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let (want, got) = match lanes {
            None => (
                canonical.eval(canonical_roots, &state),
                optimised.eval(optimised_roots, &state),
            ),
            Some(l) => {
                let in_lane = |v: Vec<[f64; 4]>| -> Vec<f64> {
                    v.iter().enumerate().map(|(r, x)| x[l.of_root(r)]).collect()
                };
                (
                    in_lane(canonical.eval_lanes(canonical_roots, &state, &l.constants)),
                    in_lane(optimised.eval_lanes(optimised_roots, &state, &l.constants)),
                )
            }
        };
        // Each output array against its own largest entry: a function's arrays differ in
        // scale (q̈ and M⁻¹ beside ∂q̈/∂q), and a wrong term in a small one must not hide.
        let mut start = 0;
        for &len in arrays {
            let end = (start + len).min(want.len());
            let scale = want[start..end].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for k in start..end {
                let (w, g) = (want[k], got[k]);
                if (w - g).abs() > 1e-9 * scale || !g.is_finite() {
                    return Err(format!(
                        "codegen bug: specialising {name} changed output {k}: {g} instead of {w}"
                    ));
                }
            }
            start = end;
        }
    }
    Ok(())
}

/// The `use` lines of a specialised function: those of the run-time one without the
/// parameter types it no longer takes. A type from a sibling module that is not
/// specialised itself (`super::forward_dynamics::ForwardDynamics`, when only the physical
/// forward dynamics is) is taken from the run-time functions (`{real_crate}::raw`), where
/// every output type is exported.
fn specialised_uses(uses: &str, specialised: &[&str], real_crate: &str) -> String {
    uses.split(';')
        .map(str::trim)
        .filter(|u| {
            !u.is_empty()
                && !["BaseParams", "GravityParams", "Geometry", "InertialParams"]
                    .iter()
                    .any(|t| u.contains(t))
        })
        .map(|u| {
            let sibling = u
                .strip_prefix("use super::")
                .and_then(|rest| rest.split_once("::"));
            match sibling {
                Some((module, item)) if !specialised.contains(&module) => {
                    format!("use {real_crate}::raw::{item};")
                }
                _ => format!("{u};"),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The documentation's links to a sibling module that is not specialised
/// (`[…](super::inverse_dynamics_derivatives::inverse_dynamics_derivatives)`) made links to the
/// run-time function in `{real_crate}::raw`, where every function is exported.
fn sibling_links(source: &str, specialised: &[&str], real_crate: &str) -> String {
    const LINK: &str = "](super::";
    let mut out = String::with_capacity(source.len());
    let mut rest = source;
    while let Some(at) = rest.find(LINK) {
        let after = &rest[at + LINK.len()..];
        let module = after.split("::").next().unwrap_or("");
        match after
            .strip_prefix(module)
            .and_then(|a| a.strip_prefix("::"))
        {
            Some(item) if !specialised.contains(&module) => {
                out.push_str(&rest[..at]);
                out.push_str(&format!("]({real_crate}::raw::"));
                rest = item;
            }
            _ => {
                out.push_str(&rest[..at + LINK.len()]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The fingerprint of each output of a specialised function: that of the exact value of
/// its run-time sibling at the parameters (each parameter the exact dyadic value of its
/// f64). The folded constants are rounded, in an order that depends on the form, so the
/// emitted DAG's own fingerprints would change with any change of form; these change
/// exactly when a value does (an edit of the spec, or of a parameter the output uses).
///
/// # Errors
/// A number of fingerprints other than of roots (a codegen bug: the emitter would default
/// the missing ones).
fn exact_fingerprints(
    module: &str,
    c: &Canonical,
    roots: &[NodeId],
    values: &BTreeMap<InputId, f64>,
) -> Result<Vec<String>, String> {
    let leaves = crate::hash::Leaves {
        exact: values.clone(),
        ..crate::hash::Leaves::default()
    };
    let exact = crate::hash::plan_fingerprints(&c.dag, roots, &leaves, c.plan.lanes.as_ref());
    if exact.len() != roots.len() {
        return Err(format!(
            "{module}: codegen bug: {} fingerprints for {} outputs",
            exact.len(),
            roots.len()
        ));
    }
    Ok(exact)
}

/// The header of every file of a specialised module.
fn header(s: &Specialisation) -> String {
    format!(
        "// @generated by `{}` from dynamics-spec/spec/*.eqs and the parameter file\n// `{}` (FNV-1a 64 #{}). Do not edit: change the parameters and regenerate.\n",
        s.command,
        s.source,
        file_hash(&s.source_text)
    )
}

/// The files of one specialised module: one per function that takes parameters, and a
/// `mod.rs` naming the parameter file, in path order; and each function's operations.
pub(crate) fn module(
    canonical: &[(&'static str, &Canonical)],
    s: &Specialisation,
) -> Result<Module, String> {
    let header = header(s);
    // A file of base parameters cannot specialise the functions of the physical ones.
    let canonical: Vec<&(&'static str, &Canonical)> = canonical
        .iter()
        .filter(|(_, c)| gives_physical(s) || !takes_physical(&c.plan))
        .collect();
    let specialised: Vec<&str> = canonical.iter().map(|(m, _)| *m).collect();
    let work = |&&(module, c): &&(&'static str, &Canonical)| -> Result<Specialised, String> {
        let roots = c.plan.roots();
        let (best, best_roots) = if c.expand {
            let (dag, new_roots) = substitute(&c.dag, &roots, &s.values, false)?;
            crate::best_form(&dag, &new_roots, true)
        } else {
            folded_after_optimisation(c, &roots, &s.values)?
        };
        let mut plan = c.plan.clone();
        plan.params.retain(|p| {
            !matches!(
                p,
                Param::BaseParams
                    | Param::GravityParams
                    | Param::GravityMagnitude
                    | Param::Geometry
                    | Param::Inertials
            )
        });
        let fingerprints = exact_fingerprints(module, c, &roots, &s.values)?;
        plan.set_roots(&best_roots);
        let names = crate::emit::InputNames {
            fingerprints: Some(&fingerprints),
            ..crate::emit::InputNames::default()
        };
        let emitted = crate::emit::emit_named(&best, &plan, &names);
        let arrays: Vec<usize> = c.plan.outputs.iter().map(|o| o.nodes.len()).collect();
        check_numerically(
            module,
            &c.dag,
            &roots,
            &arrays,
            &s.values,
            &best,
            &best_roots,
            c.plan.lanes.as_ref(),
        )?;
        let uses = crate::use_tokens(
            module,
            &specialised_uses(&c.uses, &specialised, s.real_crate),
        )?;
        let body = emitted.tokens;
        let tokens = quote::quote! { #uses #body };
        // "with the physical parameters at run time" no longer holds.
        let doc = format!(
            "{}, specialised to the parameters of `{}`.",
            c.summary.replace(" at run time", ""),
            s.source
        );
        let source = crate::format_module_with(&header, module, tokens, &doc, &emitted.comments)?
            // `Real` through the module's re-export; a vectorised function's lane type
            // from the crate that defines it.
            .replace("crate::Real", "super::Real")
            .replace("crate::F64x4", &format!("{}::F64x4", s.real_crate));
        let source = sibling_links(&source, &specialised, s.real_crate);
        Ok((
            GeneratedFile {
                path: format!("{}/{module}.rs", s.dir),
                contents: source,
                values: emitted.values,
            },
            (c.plan.name.clone(), emitted.ops),
        ))
    };
    // The functions are independent: optimise them on all cores, collect them in order.
    let results: Vec<Result<Specialised, String>> = crate::on_threads(&canonical, work);
    let (mut files, counts): (Vec<GeneratedFile>, Vec<(String, OpCount)>) = results
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .unzip();
    let mut mod_rs = header.clone();
    mod_rs.push_str(&format!(
        "//! The generated functions specialised to the parameters of `{}`: the same names and\n//! signatures as in `raw`, without the parameter arguments.\n\n/// The scalar the functions are generic over.\npub use {}::Real;\n\n",
        s.source, s.real_crate
    ));
    let mut modules: Vec<&str> = canonical.iter().map(|(m, _)| *m).collect();
    modules.sort_unstable();
    for m in modules {
        mod_rs.push_str(&format!("#[rustfmt::skip]\npub mod {m};\n"));
    }
    files.push(GeneratedFile {
        path: format!("{}/mod.rs", s.dir),
        contents: mod_rs,
        values: Vec::new(),
    });
    files.sort_by(|a, b| a.path.cmp(&b.path));
    Ok((files, counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(name: &str) -> InputId {
        dynamics_spec::INPUTS
            .iter()
            .position(|d| d.name == name)
            .map(|k| InputId(k as u16))
            .expect("a known input")
    }

    #[test]
    fn zero_parameters_vanish_and_products_of_constants_fold() {
        let mut d = Dag::default();
        let (p1, p2, p3) = (d.input(id("p1")), d.input(id("p2")), d.input(id("p3")));
        let s2 = d.trig_q(2, true);
        let qd1 = d.input(id("qd1"));
        // p1·p2·s2 + p3·qd1 + 2·p1
        let a = d.mul(&[p1, p2, s2]);
        let b = d.mul(&[p3, qd1]);
        let two = d.constant(2.0);
        let c = d.mul(&[two, p1]);
        let root = d.add(&[a, b, c]);
        let values: BTreeMap<InputId, f64> =
            [(id("p1"), 0.5), (id("p2"), 0.1), (id("p3"), 0.0)].into();
        let (mut e, r) = substitute(&d, &[root], &values, false).expect("all parameters given");
        // 0.05·s2 + 1: the p3 term is gone, the coefficients folded.
        let s2e = e.trig_q(2, true);
        let one = e.constant(1.0);
        let folded = e.intern_raw(Node::Mul((0.5f64 * 0.1).to_bits(), vec![s2e]));
        assert_eq!(e.node(r[0]), &Node::Add(vec![one, folded]));
        assert!(matches!(
            substitute(&d, &[root], &BTreeMap::new(), false),
            Err(e) if e.contains("`p1`")
        ));
    }

    /// A recursion's shape: a parameter times a sum, in several terms, and a sum of
    /// parameters (as a body's inertia about a joint, I + m·a²).
    fn recursion() -> (Dag, NodeId) {
        let mut d = Dag::default();
        let (p1, p2, p3) = (d.input(id("p1")), d.input(id("p2")), d.input(id("p3")));
        let (s2, c2, s3) = (d.trig_q(2, true), d.trig_q(2, false), d.trig_q(3, true));
        let qd1 = d.input(id("qd1"));
        let inner = d.add(&[s2, c2]);
        let a = d.mul(&[p1, inner]);
        let b = d.mul(&[p2, inner, qd1]);
        let c = d.mul(&[p3, s3, inner]);
        let c3 = d.trig_q(3, false);
        let e = d.mul(&[p1, p2, s3]);
        let f = d.mul(&[p1, p2, c3, qd1]);
        let p12 = d.add(&[p1, p2]);
        let g = d.mul(&[p12, c2, c3]);
        let root = d.add(&[a, b, c, e, f, g]);
        (d, root)
    }

    #[test]
    fn a_recursion_folded_after_optimisation_costs_no_more_than_at_run_time() {
        let (d, root) = recursion();
        let (run_time, run_time_roots) = crate::best_form(&d, &[root], false);
        let run_time_cost = crate::stats::emitted(&run_time, &run_time_roots).total();
        let c = Canonical {
            dag: d.clone(),
            plan: FunctionPlan {
                lanes: None,
                name: "f".into(),
                doc: Vec::new(),
                params: vec![Param::Q, Param::BaseParams],
                output_struct: "F".into(),
                struct_doc: Vec::new(),
                define_struct: false,
                outputs: Vec::new(),
            },
            uses: String::new(),
            summary: String::new(),
            expand: false,
            optimised: None,
        };
        let values: BTreeMap<InputId, f64> =
            [(id("p1"), 0.3), (id("p2"), 1.7), (id("p3"), -0.25)].into();
        let (e, r) = folded_after_optimisation(&c, &[root], &values).expect("all given");
        // The parameters' sum p1 + p2 folds into one coefficient.
        assert!(crate::stats::emitted(&e, &r).total() < run_time_cost);
        assert!(check_numerically("f", &d, &[root], &[1], &values, &e, &r, None).is_ok());
        // The same from the run-time function's optimised form, kept.
        let kept = Canonical {
            optimised: Some(Box::new((run_time, run_time_roots))),
            ..c.clone()
        };
        let (k, kr) = folded_after_optimisation(&kept, &[root], &values).expect("all given");
        assert_eq!(
            crate::stats::emitted(&k, &kr).total(),
            crate::stats::emitted(&e, &r).total()
        );
        // A zero parameter's terms vanish, whether or not a form was kept.
        let zero: BTreeMap<InputId, f64> =
            [(id("p1"), 0.3), (id("p2"), 0.0), (id("p3"), -0.25)].into();
        for canonical in [&c, &kept] {
            let (z, zr) = folded_after_optimisation(canonical, &[root], &zero).expect("given");
            assert!(
                !z.reachable(&zr)
                    .iter()
                    .any(|&n| z.node(n) == &Node::Input(id("qd1")))
            );
            assert!(check_numerically("f", &d, &[root], &[1], &zero, &z, &zr, None).is_ok());
        }
        assert!(matches!(
            folded_after_optimisation(&c, &[root], &BTreeMap::new()),
            Err(e) if e.contains("`p1`")
        ));
    }

    #[test]
    fn the_numeric_check_catches_a_changed_value() {
        let mut d = Dag::default();
        let p1 = d.input(id("p1"));
        let s2 = d.trig_q(2, true);
        let root = d.mul(&[p1, s2]);
        let values: BTreeMap<InputId, f64> = [(id("p1"), 0.3)].into();
        let (e, r) = substitute(&d, &[root], &values, false).expect("p1 given");
        assert!(check_numerically("f", &d, &[root], &[1], &values, &e, &r, None).is_ok());
        let mut wrong = Dag::default();
        let s2w = wrong.trig_q(2, true);
        let k = wrong.constant(0.3000001);
        let w = wrong.mul(&[k, s2w]);
        assert!(check_numerically("f", &d, &[root], &[1], &values, &wrong, &[w], None).is_err());
    }

    /// A small output array is judged against its own scale, not the function's largest
    /// output: a relative change of 1e-6 in it fails beside an array 1e6 times larger
    /// (against the function's largest output it would pass).
    #[test]
    fn the_numeric_check_scales_each_output_array() {
        let mut d = Dag::default();
        let p1 = d.input(id("p1"));
        let s2 = d.trig_q(2, true);
        let big_k = d.constant(1e6);
        let big = d.mul(&[big_k, s2]);
        let small = d.mul(&[p1, s2]);
        let values: BTreeMap<InputId, f64> = [(id("p1"), 0.3)].into();
        let mut wrong = Dag::default();
        let s2w = wrong.trig_q(2, true);
        let bk = wrong.constant(1e6);
        let bw = wrong.mul(&[bk, s2w]);
        let k = wrong.constant(0.3000003);
        let sw = wrong.mul(&[k, s2w]);
        let (canonical, changed) = ([big, small], [bw, sw]);
        assert!(
            check_numerically(
                "f",
                &d,
                &canonical,
                &[1, 1],
                &values,
                &wrong,
                &changed,
                None
            )
            .is_err()
        );
        assert!(
            check_numerically("f", &d, &canonical, &[2], &values, &wrong, &changed, None).is_ok()
        );
    }
}
