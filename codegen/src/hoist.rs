//! Prepared parameters: the part of each function with physical parameters that depends
//! on the parameters alone, computed once per parameter set.
//!
//! A function of the joint state and the physical parameters (geometry, masses, inertia
//! tensors) recomputes on every call what the parameters alone determine: a body's
//! inertia about its joint, m·c, the sums of the tool's and the last link's tensors. In
//! the optimised form of each such function, every node that depends on those parameters
//! only, and that a node depending on the state uses (or that is an output), becomes an
//! input: a field of one struct, `PreparedPhysical`, which `prepare_physical` computes
//! from the parameters. The function `<name>_prepared` takes that struct instead of the
//! parameters and computes the rest. Its outputs are those of `<name>` exactly as
//! expressions (their value fingerprints agree, which is checked here) and up to rounding
//! as numbers: the run-time function writes a hoisted product into a multiply-add, and a
//! sum adds its products after its other terms, so the hoisted values round and sum in
//! another order there.
//!
//! The fields are the parameters such a node uses directly (named as the parameters'
//! locals, `a1`, `m_t`, `i2_xx`) and the hoisted values, named `h_` and a prefix of the
//! structural hash of what they compute, as temporaries are (`t_`). The hoisted inputs
//! are hashed and fingerprinted as the nodes they replaced ([`crate::hash::Leaves`]), so a
//! prepared function keeps the names of its run-time function's temporaries except where
//! a split or a field changed what they compute (about 80–90 % are kept), and the
//! outputs' value fingerprints; that the fingerprints agree is checked here.

use crate::dag::{Dag, Node, NodeId};
use crate::emit::{FunctionPlan, InputNames, OutputValue, Param};
use crate::hash::{self, Leaves};
use crate::specialise::Canonical;
use crate::stats::OpCount;
use crate::{FunctionStats, GeneratedFile};
use dynamics_spec::{InputId, InputKind};
use std::collections::BTreeMap;

/// The module of the prepared parameter set.
pub(crate) const MODULE: &str = "prepared_physical";

/// The name of a function's prepared variant and of its module.
pub(crate) fn prepared_name(name: &str) -> String {
    format!("{name}_prepared")
}

/// The prepared variants' files and operation counts, and the prepared set's file.
pub(crate) struct Prepared {
    /// One file per prepared function, then the prepared set's, as `(module, file)`.
    pub files: Vec<(String, GeneratedFile)>,
    /// `(run-time function, emitted operations of its prepared variant)`.
    pub counts: Vec<(String, OpCount)>,
    /// The counts of `prepare_physical`.
    pub set: FunctionStats,
}

/// The functions that get a prepared variant: those a controller calls at every tick,
/// where hoisting paid in the bench (M 517 → 384 operations and 90 → 72 ns, q̈ 1350 → 1206
/// and 205 → 173 ns, τ 751 → 738 and 122 → 116 ns). Not the derivatives: hoisting saved
/// 2 % of ∂τ's operations and 3.5 % of ∂q̈'s, the prepared ∂τ was slower than the
/// run-time one in three runs of four, and the two files would repeat 300 KB of
/// generated code.
const PREPARED: [&str; 3] = [
    "inverse_dynamics_physical",
    "mass_matrix_physical",
    "forward_dynamics_physical",
];

/// Whether a function is prepared: it is one of [`PREPARED`] and takes the joint state,
/// the geometry and the masses and inertia tensors (the two arguments `pp` replaces).
fn is_prepared(plan: &FunctionPlan) -> bool {
    PREPARED.contains(&plan.name.as_str())
        && [Param::Q, Param::Geometry, Param::Inertials]
            .iter()
            .all(|p| plan.params.contains(p))
}

/// What a field of the prepared set is, in the fields' order: a parameter (by its input's
/// index) before a value of the parameters alone (by its structural hash).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Parameter(u16),
    Value(u64),
}

/// Whether an input is a prepared parameter (the geometry, a mass, an inertia entry).
fn is_prepared_input(kind: InputKind) -> bool {
    matches!(
        kind,
        InputKind::Geometry(_) | InputKind::Mass(_) | InputKind::Inertia(..)
    )
}

/// For each node of `dag`, whether it depends on the prepared parameters alone
/// (constants included).
fn parameter_only(dag: &Dag) -> Vec<bool> {
    let mut only = Vec::with_capacity(dag.len());
    // Children have smaller ids than their parents.
    for i in 0..dag.len() {
        let node = dag.node(NodeId(i as u32));
        let own = match node {
            Node::Const(_) => true,
            Node::Input(id) => is_prepared_input(id.kind()),
            Node::SinQ(_) | Node::CosQ(_) => false,
            _ => node.children().all(|c| only[c.0 as usize]),
        };
        only.push(own);
    }
    only
}

/// `roots` of `src` rebuilt with the parameter-only part of every sum and product that
/// also depends on the state taken out as a node of its own, so that it becomes a field:
/// a + b + x (a, b of the parameters alone, x of the state) is (a + b) + x, and 2·a·b·x is
/// (2·a·b)·x (a negative coefficient keeps its sign outside, where it is free). Equal
/// values, so equal fingerprints; each such sum or product saves all but one of its
/// parameter-only operations.
fn split_mixed(src: &Dag, roots: &[NodeId]) -> (Dag, Vec<NodeId>) {
    let only = parameter_only(src);
    let mut d = Dag::default();
    let mut map: Vec<NodeId> = vec![NodeId(0); src.len()];
    // Whether a mapped node is of the parameters alone: that of its source node.
    let mut new_only: BTreeMap<NodeId, bool> = BTreeMap::new();
    for id in src.reachable(roots) {
        let m = |n: &NodeId| map[n.0 as usize];
        let parameter = |n: NodeId, d: &Dag, new_only: &BTreeMap<NodeId, bool>| {
            new_only.get(&n).copied().unwrap_or(false) && d.const_value(n).is_none()
        };
        let node = match src.node(id) {
            Node::Add(ts) if !only[id.0 as usize] => {
                let ts: Vec<NodeId> = ts.iter().map(m).collect();
                let (p, rest): (Vec<NodeId>, Vec<NodeId>) =
                    ts.iter().partition(|&&t| parameter(t, &d, &new_only));
                if p.len() >= 2 {
                    let inner = d.intern_raw(Node::Add(p));
                    new_only.insert(inner, true);
                    Node::Add([inner].into_iter().chain(rest).collect())
                } else {
                    Node::Add(ts)
                }
            }
            Node::Mul(c, fs) if !only[id.0 as usize] => {
                let fs: Vec<NodeId> = fs.iter().map(m).collect();
                let k = f64::from_bits(*c);
                let (p, rest): (Vec<NodeId>, Vec<NodeId>) =
                    fs.iter().partition(|&&f| parameter(f, &d, &new_only));
                if p.len() >= 2 || (p.len() == 1 && k.abs() != 1.0) {
                    let inner = d.intern_raw(Node::Mul(k.abs().to_bits(), p));
                    new_only.insert(inner, true);
                    Node::Mul(
                        1f64.copysign(k).to_bits(),
                        [inner].into_iter().chain(rest).collect(),
                    )
                } else {
                    Node::Mul(*c, fs)
                }
            }
            other => other.remapped(m),
        };
        let new = d.intern_raw(node);
        new_only.entry(new).or_insert(only[id.0 as usize]);
        map[id.0 as usize] = new;
    }
    let roots = roots.iter().map(|r| map[r.0 as usize]).collect();
    (d, roots)
}

/// The nodes of a function that become fields: those that depend on the parameters only,
/// are not constants or negations (free to write), and are reached from the outputs
/// without passing another such node. In id order.
fn frontier(dag: &Dag, roots: &[NodeId]) -> Vec<NodeId> {
    let only = parameter_only(dag);
    let mut seen = vec![false; dag.len()];
    let mut stack = roots.to_vec();
    let mut found = Vec::new();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.0 as usize], true) {
            continue;
        }
        let trivial = matches!(dag.node(id), Node::Const(_)) || crate::emit::is_negation(dag, id);
        if only[id.0 as usize] && !trivial {
            found.push(id);
        } else {
            stack.extend(dag.node(id).children());
        }
    }
    found.sort_unstable();
    found
}

/// `roots` of `src` rebuilt into a new DAG as they are, each node of `replace` made the
/// input given for it; nodes only below those are left out.
fn with_inputs(
    src: &Dag,
    roots: &[NodeId],
    replace: &BTreeMap<NodeId, InputId>,
) -> (Dag, Vec<NodeId>) {
    let mut seen = vec![false; src.len()];
    let mut stack = roots.to_vec();
    let mut order = Vec::new();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.0 as usize], true) {
            continue;
        }
        order.push(id);
        if !replace.contains_key(&id) {
            stack.extend(src.node(id).children());
        }
    }
    order.sort_unstable();
    let mut d = Dag::default();
    let mut map: Vec<NodeId> = vec![NodeId(0); src.len()];
    for id in order {
        let new = match replace.get(&id) {
            Some(&input) => d.input(input),
            None => {
                let node = src.node(id).remapped(|n| map[n.0 as usize]);
                d.intern_raw(node)
            }
        };
        map[id.0 as usize] = new;
    }
    let roots = roots.iter().map(|r| map[r.0 as usize]).collect();
    (d, roots)
}

/// One function to prepare: its optimised form and which of its nodes become which field.
struct Function<'a> {
    module: &'static str,
    canonical: &'a Canonical,
    dag: Dag,
    roots: Vec<NodeId>,
    /// `(node, what it is, its structural hash)` of the fields it reads.
    fields: Vec<(NodeId, Key, u64)>,
    /// The value fingerprints of the run-time function's outputs.
    fingerprints: Vec<String>,
}

/// The prepared variants of every function of `canonical` that takes the physical
/// parameters, and the prepared set they read; `None` when there is none.
///
/// # Errors
/// A prepared function whose value fingerprints differ from its run-time function's, or
/// whose emitted operations differ from its cost on the DAG, or two fields of one name
/// (bugs of codegen); more fields than [`dynamics_spec::MAX_HOISTED`].
pub(crate) fn module(canonical: &[(&'static str, &Canonical)]) -> Result<Option<Prepared>, String> {
    let mut functions: Vec<Function<'_>> = Vec::new();
    for &(module, c) in canonical {
        if !is_prepared(&c.plan) {
            continue;
        }
        let roots = c.plan.roots();
        let (optimised, optimised_roots) = match &c.optimised {
            Some(form) => (form.0.clone(), form.1.clone()),
            None => crate::best_form(&c.dag, &roots, c.expand),
        };
        let fingerprints = hash::fingerprints(&optimised, &optimised_roots);
        let (dag, roots) = split_mixed(&optimised, &optimised_roots);
        let hashes = hash::structural(&dag);
        let fields = frontier(&dag, &roots)
            .into_iter()
            .map(|n| {
                let h = hashes[n.0 as usize];
                let key = match dag.node(n) {
                    Node::Input(i) => Key::Parameter(i.0),
                    _ => Key::Value(h),
                };
                (n, key, h)
            })
            .collect();
        functions.push(Function {
            module,
            canonical: c,
            dag,
            roots,
            fields,
            fingerprints,
        });
    }
    if functions.is_empty() {
        return Ok(None);
    }

    // The prepared set: every field of every function, once, in one DAG. Parameters
    // first, in the order of the inputs, then the hoisted values by name.
    let mut set = Dag::default();
    let mut by_key: BTreeMap<Key, (NodeId, u64, Vec<&'static str>)> = BTreeMap::new();
    for f in &functions {
        let nodes: Vec<NodeId> = f.fields.iter().map(|(n, _, _)| *n).collect();
        let rebuilt =
            crate::specialise::rebuild(&f.dag, &mut set, &nodes, true, &mut |d, i| Ok(d.input(i)))?;
        for (&(_, key, h), new) in f.fields.iter().zip(rebuilt) {
            let entry = by_key.entry(key).or_insert_with(|| (new, h, Vec::new()));
            if !entry.2.contains(&f.module) {
                entry.2.push(f.module);
            }
        }
    }
    // Names: parameters as their locals, values `h_` and the shortest prefix of their hash
    // that no other value's shares (distinct hashes, distinct names).
    let value_hashes: Vec<u64> = by_key
        .keys()
        .filter_map(|k| match k {
            Key::Value(h) => Some(*h),
            Key::Parameter(_) => None,
        })
        .collect();
    let positions: Vec<NodeId> = (0..value_hashes.len() as u32).map(NodeId).collect();
    let value_names: BTreeMap<u64, String> =
        crate::emit::hash_names("h_", &value_hashes, &positions)
            .into_iter()
            .map(|(k, name)| (value_hashes[k.0 as usize], name.to_string()))
            .collect();
    let mut names: Vec<String> = Vec::new();
    let mut outputs: Vec<OutputValue> = Vec::new();
    let mut field_of_key: BTreeMap<Key, u16> = BTreeMap::new();
    for (key, (node, _, users)) in &by_key {
        let name = match key {
            Key::Value(h) => value_names[h].clone(),
            Key::Parameter(i) => {
                crate::emit::splat_name(InputId(*i), &InputNames::default()).to_string()
            }
        };
        if names.contains(&name) {
            return Err(format!(
                "codegen bug: two fields of the prepared parameter set are named `{name}`"
            ));
        }
        let k = u16::try_from(names.len())
            .ok()
            .filter(|&k| InputId::hoisted(k).is_some())
            .ok_or_else(|| {
                format!(
                    "the prepared parameter set needs more than {} values",
                    dynamics_spec::MAX_HOISTED
                )
            })?;
        field_of_key.insert(*key, k);
        let users = users
            .iter()
            .map(|m| format!("`{m}`"))
            .collect::<Vec<_>>()
            .join(", ");
        let doc = match key {
            Key::Value(_) => format!(" A value of the parameters alone, read by {users}."),
            Key::Parameter(_) => format!(" The parameter `{name}`."),
        };
        outputs.push(OutputValue {
            field: name.clone(),
            nodes: vec![*node],
            doc,
            comments: vec![String::new()],
        });
        names.push(name);
    }
    let set_roots: Vec<NodeId> = outputs.iter().map(|o| o.nodes[0]).collect();
    let residues = hash::residues_with(&set, &set_roots, &Leaves::default());
    let leaves = Leaves {
        hoisted: by_key
            .values()
            .enumerate()
            .map(|(k, (_, h, _))| {
                let mut r = [0u64; hash::POINTS as usize];
                for (p, point) in residues.iter().enumerate() {
                    r[p] = point[k];
                }
                (*h, r)
            })
            .collect(),
        ..Leaves::default()
    };

    // The functions are independent: emit and format them on all cores, in order.
    let results: Vec<Result<Emission, String>> = crate::on_threads(&functions, |f| {
        prepared_function(f, &field_of_key, &names, &leaves)
    });
    let mut files = Vec::new();
    let mut counts = Vec::new();
    for r in results {
        let (count, file) = r?;
        counts.push(count);
        files.push(file);
    }

    // The set itself: one function of the parameters, in f64.
    let plan = FunctionPlan {
        lanes: None,
        name: "prepare_physical".into(),
        doc: vec![
            " The physical parameters prepared for the `*_prepared` functions: the parameters they".into(),
            " read, and the values of the parameters alone that their run-time functions compute on".into(),
            " every call.".into(),
        ],
        params: vec![Param::Geometry, Param::Inertials],
        output_struct: "PreparedPhysical".into(),
        struct_doc: vec![
            " The geometry and inertial parameters prepared once for the `*_prepared` functions.".into(),
            String::new(),
            " Made by [`prepare_physical`]. A field is a parameter or a value of the parameters alone,".into(),
            " named `h_` and a prefix of the hash of what it computes, as the run-time functions name".into(),
            " that value's temporary `t_`. The fields are public and `Default` is all zeros (a robot".into(),
            " without mass); a set not made by [`prepare_physical`] gives the functions values of no".into(),
            " robot, which `dynamics_gen::PreparedModel` rules out.".into(),
        ],
        define_struct: true,
        outputs,
    };
    let emitted = crate::emit::emit(&set, &plan);
    crate::check_emitted_count(&plan.name, &emitted)?;
    let uses = crate::use_tokens(MODULE, "use crate::{Geometry, InertialParams};")?;
    let body = emitted.tokens;
    let arrays = arrays(&names);
    let tokens = quote::quote! { #uses #body #arrays };
    let source = crate::format_module(
        MODULE,
        tokens,
        "The physical parameters prepared once: the parameter-only part of the functions with physical parameters.",
        &emitted.comments,
    )?;
    let set_stats = FunctionStats {
        name: plan.name.clone(),
        outputs: plan.outputs.len(),
        written: OpCount::default(),
        tree: crate::stats::tree(&set, &set_roots),
        emitted: emitted.ops,
        candidates: Vec::new(),
        prepared: None,
        specialised: Vec::new(),
    };
    files.push((
        MODULE.to_string(),
        GeneratedFile {
            path: format!("{}/{MODULE}.rs", crate::GENERATED_DIR),
            contents: source,
            values: emitted.values,
        },
    ));
    Ok(Some(Prepared {
        files,
        counts,
        set: set_stats,
    }))
}

/// `PreparedPhysical::LEN`, `NAMES` and `to_array`, for checks over every field (there is
/// no `from_array`: a prepared set is meant to come from `prepare_physical`).
fn arrays(names: &[String]) -> proc_macro2::TokenStream {
    let n = proc_macro2::Literal::usize_unsuffixed(names.len());
    let fields: Vec<proc_macro2::Ident> = names
        .iter()
        .map(|f| quote::format_ident!("{}", f))
        .collect();
    quote::quote! {
        impl PreparedPhysical {
            /// Number of fields.
            pub const LEN: usize = #n;
            /// Names of the fields, in the order of [`Self::to_array`].
            pub const NAMES: [&'static str; #n] = [#(#names),*];
            /// The fields as a vector, in their order.
            #[must_use]
            pub fn to_array(&self) -> [f64; #n] {
                [#(self.#fields),*]
            }
        }
    }
}

/// A prepared function's counts and file: `((run-time function, operations), (module,
/// file))`.
type Emission = ((String, OpCount), (String, GeneratedFile));

/// One prepared function, emitted, checked and formatted.
fn prepared_function(
    f: &Function<'_>,
    field_of_key: &BTreeMap<Key, u16>,
    names: &[String],
    leaves: &Leaves,
) -> Result<Emission, String> {
    let missing = || {
        format!(
            "codegen bug: a field of {} is not in the prepared set",
            f.module
        )
    };
    let replace: BTreeMap<NodeId, InputId> = f
        .fields
        .iter()
        .map(|(node, key, _)| {
            let id = field_of_key.get(key).and_then(|&k| InputId::hoisted(k));
            id.map(|id| (*node, id)).ok_or_else(missing)
        })
        .collect::<Result<_, _>>()?;
    let (dag, roots) = with_inputs(&f.dag, &f.roots, &replace);
    let mut plan = f.canonical.plan.clone();
    let run_time = plan.name.clone();
    plan.name = prepared_name(&run_time);
    plan.define_struct = false;
    let mut params = Vec::new();
    for p in &plan.params {
        match p {
            Param::Geometry => params.push(Param::Prepared),
            Param::Inertials => {}
            other => params.push(*other),
        }
    }
    plan.params = params;
    plan.doc = vec![
        format!(
            " [`{run_time}`](super::{}::{run_time}) with the parameters prepared once by",
            f.module
        ),
        " [`prepare_physical`](super::prepared_physical::prepare_physical): the same expressions".into(),
        " without the operations of the parameters alone (equal up to rounding).".into(),
        String::new(),
        " Branch-free and allocation-free; NaN or infinite inputs propagate to the outputs that depend on them.".into(),
    ];
    if roots.len() != plan.roots().len() {
        return Err(format!(
            "codegen bug: {} lost outputs when prepared",
            f.module
        ));
    }
    plan.set_roots(&roots);
    let emitted = crate::emit::emit_named(
        &dag,
        &plan,
        &InputNames {
            declared: &[],
            hoisted: names,
            leaves: Some(leaves),
            ..InputNames::default()
        },
    );
    let got: Vec<String> = emitted.values.iter().map(|(_, v)| v.clone()).collect();
    if f.fingerprints != got {
        return Err(format!(
            "codegen bug: preparing the parameters of {} changed the value of an output",
            f.module
        ));
    }
    crate::check_emitted_count(&plan.name, &emitted)?;
    let module = prepared_name(f.module);
    let output_struct = &plan.output_struct;
    let uses = f
        .canonical
        .uses
        .split(';')
        .map(str::trim)
        .filter(|u| !u.is_empty() && !u.contains("Geometry") && !u.contains("InertialParams"))
        .map(|u| format!("{u};"))
        .chain([format!("use super::{MODULE}::PreparedPhysical;")])
        .chain(
            f.canonical
                .plan
                .define_struct
                .then(|| format!("use super::{}::{output_struct};", f.module)),
        )
        .collect::<Vec<_>>()
        .join(" ");
    let uses = crate::use_tokens(&module, &uses)?;
    let body = emitted.tokens;
    let tokens = quote::quote! { #uses #body };
    let doc = format!(
        "{}: the parameters prepared once, see `prepared_physical`.",
        f.canonical.summary.replace(" at run time", "")
    );
    let source = crate::format_module(&module, tokens, &doc, &emitted.comments)?;
    Ok((
        (run_time, emitted.ops),
        (
            module.clone(),
            GeneratedFile {
                path: format!("{}/{module}.rs", crate::GENERATED_DIR),
                contents: source,
                values: emitted.values,
            },
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(name: &str) -> InputId {
        dynamics_spec::input_by_name(name).expect("a known input")
    }

    /// Roots m2·xS2·s2 + (I3zz + I4zz)·c3 − m_t and 2·m2: the parameter-only product
    /// m2·xS2 and sum I3zz + I4zz become fields, and so do the parameter m_t that the sum
    /// reads through a (free) negation and the second root, 2·m2, which depends on the
    /// parameters alone; the state stays.
    #[test]
    fn the_frontier_is_the_largest_parameter_only_nodes_below_the_state() {
        let mut d = Dag::default();
        let (m2, xs2, mt) = (d.input(id("m2")), d.input(id("xS2")), d.input(id("mT")));
        let (i3, i4) = (d.input(id("I3zz")), d.input(id("I4zz")));
        let (s2, c3) = (d.trig_q(2, true), d.trig_q(3, false));
        let m_x = d.intern_raw(Node::Mul(1f64.to_bits(), vec![m2, xs2]));
        let a = d.intern_raw(Node::Mul(1f64.to_bits(), vec![m_x, s2]));
        let inertia = d.intern_raw(Node::Add(vec![i3, i4]));
        let b = d.intern_raw(Node::Mul(1f64.to_bits(), vec![inertia, c3]));
        let neg = d.intern_raw(Node::Mul((-1f64).to_bits(), vec![mt]));
        let two_m2 = d.intern_raw(Node::Mul(2f64.to_bits(), vec![m2]));
        let root = d.intern_raw(Node::Add(vec![a, b, neg]));
        let found = frontier(&d, &[root, two_m2]);
        let mut want = vec![m_x, inertia, mt, two_m2];
        want.sort_unstable();
        assert_eq!(found, want);

        // Replaced by inputs, the function keeps the rest of its shape.
        let replace: BTreeMap<NodeId, InputId> = found
            .iter()
            .enumerate()
            .map(|(k, &n)| (n, InputId::hoisted(k as u16).expect("in range")))
            .collect();
        let (e, roots) = with_inputs(&d, &[root, two_m2], &replace);
        assert!(
            matches!(e.node(roots[1]), Node::Input(i) if matches!(i.kind(), InputKind::Hoisted(_)))
        );
        assert!(matches!(e.node(roots[0]), Node::Add(ts) if ts.len() == 3));
        // m2, xS2, I3zz, I4zz are below the fields only: they are not in the new DAG.
        let inputs = (0..e.len())
            .filter(|&i| matches!(e.node(NodeId(i as u32)), Node::Input(i) if !matches!(i.kind(), InputKind::Hoisted(_))))
            .count();
        assert_eq!(inputs, 0);
    }

    /// a + b + x·s2 and −2·a·b·s2: the parameter-only part of each becomes one node, the
    /// sign stays outside, and the values (fingerprints) do not change.
    #[test]
    fn mixed_sums_and_products_split_off_their_parameter_part() {
        let mut d = Dag::default();
        let (a, b, x) = (d.input(id("m2")), d.input(id("a1")), d.input(id("qd1")));
        let s2 = d.trig_q(2, true);
        let xs = d.intern_raw(Node::Mul(1f64.to_bits(), vec![x, s2]));
        let sum = d.intern_raw(Node::Add(vec![a, xs, b]));
        let product = d.intern_raw(Node::Mul((-2f64).to_bits(), vec![a, s2, b]));
        let (e, roots) = split_mixed(&d, &[sum, product]);
        assert_eq!(
            hash::fingerprints(&e, &roots),
            hash::fingerprints(&d, &[sum, product])
        );
        let Node::Add(ts) = e.node(roots[0]) else {
            panic!("a sum")
        };
        assert_eq!(ts.len(), 2, "(a + b) + x·s2");
        assert!(matches!(e.node(ts[0]), Node::Add(p) if p.len() == 2));
        let Node::Mul(c, fs) = e.node(roots[1]) else {
            panic!("a product")
        };
        assert_eq!(f64::from_bits(*c), -1.0, "the sign stays outside");
        assert!(
            matches!(e.node(fs[0]), Node::Mul(k, p) if f64::from_bits(*k) == 2.0 && p.len() == 2)
        );
        // So the frontier takes the two parameter parts.
        let found = frontier(&e, &roots);
        assert_eq!(found.len(), 2);
    }

    /// With the leaves of the replaced nodes, the new DAG's roots have the value
    /// fingerprints of the old ones; with a wrong residue they do not.
    #[test]
    fn hoisted_inputs_keep_the_fingerprints_of_what_they_replace() {
        let mut d = Dag::default();
        let (m2, xs2) = (d.input(id("m2")), d.input(id("xS2")));
        let s2 = d.trig_q(2, true);
        let m_x = d.intern_raw(Node::Mul(1f64.to_bits(), vec![m2, xs2]));
        let root = d.intern_raw(Node::Mul(1f64.to_bits(), vec![m_x, s2]));
        let replace: BTreeMap<NodeId, InputId> =
            [(m_x, InputId::hoisted(0).expect("in range"))].into();
        let (e, roots) = with_inputs(&d, &[root], &replace);
        let r = hash::residues_with(&d, &[m_x], &Leaves::default());
        let hashes = hash::structural(&d);
        let leaf = |k: u64| Leaves {
            hoisted: vec![(hashes[m_x.0 as usize], [r[0][0] + k, r[1][0]])],
            ..Leaves::default()
        };
        assert_eq!(
            hash::fingerprints_with(&e, &roots, &leaf(0)),
            hash::fingerprints(&d, &[root])
        );
        assert_eq!(
            hash::structural_with(&e, &leaf(0))[roots[0].0 as usize],
            hashes[root.0 as usize]
        );
        assert_ne!(
            hash::fingerprints_with(&e, &roots, &leaf(1)),
            hash::fingerprints(&d, &[root])
        );
    }
}
