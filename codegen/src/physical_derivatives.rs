//! The derivatives of the dynamics with the physical parameters at run time (geometry,
//! masses, inertia tensors, g0), from the model's Newton–Euler recursion unrolled into one
//! DAG (with the composite-body M, against which the adjoint's M is checked):
//!
//! - `inverse_dynamics_derivatives_physical`: ∂τ/∂q and ∂τ/∂q̇;
//! - `forward_dynamics_derivatives_physical`: q̈ = M⁻¹(τ − bias) by the unrolled LDLᵀ of M,
//!   M being ∂τ/∂q̈ from the same adjoint sweeps that give ∂τ/∂q and ∂τ/∂q̇ (M does not
//!   depend on q̈, so it is there before q̈ is), then ∂τ at that q̈, ∂q̈/∂q = −M⁻¹ ∂τ/∂q and ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇ by the same
//!   factorisation's solves, and ∂q̈/∂τ = M⁻¹ from it, in one function.
//!
//! ∂τ has three forms, costed and chosen by [`crate::candidates::cheapest`] like the other
//! derived functions: ∂ of the Newton–Euler τ node by node (`Dag::diff`, 4924 operations),
//! the tangents of the recursion itself ([`crate::derive::derivatives`]: forward mode
//! along each q_j and q̇_j, the joint rotations differentiated as cross products with their
//! axes, which cost no multiplication; 4283), and its adjoint (reverse mode, one sweep per
//! joint force, the transposed rules; 3584, the one emitted). The forward-dynamics
//! derivatives are solved from the adjoint (5082 operations, M being the adjoint's
//! ∂τ/∂q̈; with the composite-body M 5439, from the tangents 6182, from ∂ of τ 6717, never
//! chosen and no longer offered, for the regeneration time).
//! A fourth form, ∂(M q̈)/∂q from the composite-body M plus ∂ of the bias, was always the
//! most expensive and is no longer built. q̈ is an input of the forms; forward dynamics
//! then substitutes its own q̈ nodes for that input, so that ∂τ/∂q holds q̈ fixed.
//!
//! Both also come vectorised (`…_vectorised`), with the recursion computed once in every
//! lane of an `F64x4` register: ∂τ by the adjoint for two groups of four joint forces
//! ([`OUTPUT_GROUPS`]), one row of ∂τ per lane; the forward-dynamics derivatives from the
//! same rows at the computed q̈, times −M⁻¹ in the same lanes ([`adjoint_product`]: the
//! product mixes rows, so each row's entry is read from its lane into every lane,
//! [`crate::dag::Node::LaneOf`]). The lanes' seeds are lane constants ([`dynamics_spec::InputKind::Lane`]);
//! the emitter writes the body in `F64x4` and reads each output entry from its lane, and
//! the value fingerprints value each lane constant in the entry's lane, so an entry has the
//! fingerprint of the same derivative taken one direction or one joint force at a time.
//! The facades call them where the target has AVX.

use crate::candidates::{self, Form};
use crate::dag::{Dag, NodeId};
use crate::emit::{FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{FunctionStats, GeneratedFunction, derived, finish_emitted, ldlt};
use dynamics_spec::{InputId, InputKind, Spec};

/// The model's bias and M in one DAG, with the three forms of ∂τ and its vectorised
/// adjoint.
#[derive(Clone)]
struct Physical {
    dag: Dag,
    /// τ at q̈ = 0.
    bias: [NodeId; 6],
    /// M of the composite-body recursion, symmetric: the forward-dynamics derivatives take
    /// M from the adjoints instead, checked against this one ([`check_mass_matrix`]).
    m: Matrix,
    /// M by the one-force adjoints: row k is ∂τ_(k+1)/∂q̈ of τ_(k+1)'s sweep.
    adjoint_m: Matrix,
    /// The two forms of (∂τ/∂q, ∂τ/∂q̇), row-major, with their names.
    forms: Vec<(&'static str, [Vec<NodeId>; 2])>,
    /// Per group of [`OUTPUT_GROUPS`], its rows of ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M by the
    /// adjoint: entry i of each is the derivative by q_(i+1) (q̇_(i+1), q̈_(i+1)), lane ℓ
    /// that of the ℓ-th joint force.
    adjoints: Vec<[Vec<NodeId>; 3]>,
    /// The lane constants the adjoints use.
    lane_constants: Vec<[i8; 4]>,
}

/// A 6 × 6 matrix of nodes, row by row.
type Matrix = [[NodeId; 6]; 6];

/// The adjoint rows of each output group, and the lane constants they use.
type Vectorised = (Vec<[Vec<NodeId>; 3]>, Vec<[i8; 4]>);

/// The six joint forces of the vectorised ∂τ in two groups of four lanes (`None`: a lane
/// left unused), one group per `F64x4` register: the adjoint of the recursion seeded for
/// the group's τ_j, one per lane, gives the group's rows of ∂τ/∂q and ∂τ/∂q̇ at once. Two
/// sweeps instead of the three of the tangents' four directions per lane (the vectorised
/// form before this one); and a group's adjoint starts at its
/// first joint in the force balance (τ5, τ6 at body 5), then runs inwards through every
/// body's motion.
pub(crate) const OUTPUT_GROUPS: [[Option<u8>; 4]; 2] = [
    [Some(1), Some(2), Some(3), Some(4)],
    [Some(5), Some(6), None, None],
];

// Each joint force τ1…τ6 in exactly one lane of one group (checked when compiled).
const _: () = {
    let mut seen = [false; 6];
    let mut g = 0;
    while g < OUTPUT_GROUPS.len() {
        let mut l = 0;
        while l < 4 {
            if let Some(j) = OUTPUT_GROUPS[g][l] {
                assert!(j >= 1 && j <= 6, "a joint force beyond τ1…τ6");
                assert!(!seen[j as usize - 1], "a joint force in two lanes");
                seen[j as usize - 1] = true;
            }
            l += 1;
        }
        g += 1;
    }
    let mut j = 0;
    while j < 6 {
        assert!(seen[j], "a joint force in no lane");
        j += 1;
    }
};

/// [`OUTPUT_GROUPS`] as the generated docs name it: "τ1, τ2, τ3, τ4; τ5, τ6".
fn output_groups_text() -> String {
    let groups: Vec<String> = OUTPUT_GROUPS
        .iter()
        .map(|g| {
            g.iter()
                .flatten()
                .map(|j| format!("τ{j}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    groups.join("; ")
}

/// The input of lane constant `c`, added to `constants` if it is new; `None` once there
/// are more than [`dynamics_spec::MAX_LANE_CONSTANTS`].
fn lane_constant(constants: &mut Vec<[i8; 4]>, c: [i8; 4]) -> Option<InputId> {
    let k = constants.iter().position(|x| *x == c).unwrap_or_else(|| {
        constants.push(c);
        constants.len() - 1
    });
    u8::try_from(k).ok().and_then(InputId::lane)
}

/// The adjoints of τ for [`OUTPUT_GROUPS`], with their lane constants.
fn vectorised_forms(
    dag: &mut Dag,
    model: &dynamics_spec::Model,
    recursion: &crate::derive::dynamics::Recursion,
) -> Result<Vectorised, String> {
    let mut constants: Vec<[i8; 4]> = Vec::new();
    let mut overflow = None;
    let mut lane = |dag: &mut Dag, ks: &[i64]| {
        let mut c = [0i8; 4];
        for (slot, &k) in c.iter_mut().zip(ks) {
            // Coefficients are whole numbers of at most 16 (checked with the model).
            *slot = i8::try_from(k).unwrap_or_else(|_| {
                overflow = Some(format!("a joint-angle coefficient {k} beyond ±127"));
                0
            });
        }
        match lane_constant(&mut constants, c) {
            Some(id) => dag.input(id),
            None => {
                overflow = Some(format!(
                    "more than {} lane constants",
                    dynamics_spec::MAX_LANE_CONSTANTS
                ));
                dag.constant(0.0)
            }
        }
    };
    let adj = crate::derive::derivatives::torque_adjoint_lanes(
        dag,
        model,
        recursion,
        &OUTPUT_GROUPS,
        &mut lane,
        // Two sweeps: the gyroscopic products without the matrix (1975 operations against
        // 2072).
        false,
    )
    .map_err(|e| e.to_string())?;
    match overflow {
        Some(e) => Err(format!("the vectorised ∂τ: {e}")),
        None => Ok((adj, constants)),
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ (row-major) by reverse mode one joint force at a time: row k is the
/// adjoint of the recursion seeded for τ_(k+1) alone; and M, row k that sweep's ∂τ/∂q̈.
fn one_output_adjoints(
    dag: &mut Dag,
    model: &dynamics_spec::Model,
    recursion: &crate::derive::dynamics::Recursion,
) -> Result<([Vec<NodeId>; 2], Matrix), String> {
    // Coefficients are whole numbers of at most 16 (checked with the model).
    let mut constant = |dag: &mut Dag, ks: &[i64]| dag.constant(ks[0] as f64);
    let singles: Vec<[Option<u8>; 4]> = (1..=6u8).map(|j| [Some(j), None, None, None]).collect();
    let rows = crate::derive::derivatives::torque_adjoint_lanes(
        dag,
        model,
        recursion,
        &singles,
        &mut constant,
        // Six sweeps: the matrix pays (3584 operations against 3653).
        true,
    )
    .map_err(|e| e.to_string())?;
    let mut out = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    let mut m = [[NodeId(0); 6]; 6];
    for (k, row) in rows.iter().enumerate() {
        for (which, by) in out.iter_mut().enumerate() {
            by[6 * k..6 * k + 6].copy_from_slice(&row[which]);
        }
        m[k].copy_from_slice(&row[2]);
    }
    Ok((out, m))
}

/// `None` when the spec has no model.
fn physical(spec: &Spec) -> Result<Option<Physical>, String> {
    let Some(model) = spec.model.as_ref() else {
        return Ok(None);
    };
    let candidates::ModelDynamics {
        mut dag,
        tau,
        m,
        bias,
        recursion,
    } = candidates::model_dynamics(spec, model)?;
    let tangents = crate::derive::derivatives::torque_derivatives(&mut dag, model, &recursion)
        .map_err(|e| e.to_string())?;
    let (adjoints, lane_constants) = vectorised_forms(&mut dag, model, &recursion)?;
    let whole = derived::torque_jacobians(&mut dag, &tau);
    let (adjoint, adjoint_m) = one_output_adjoints(&mut dag, model, &recursion)?;
    let forms = vec![
        ("∂ of the Newton–Euler τ", whole),
        (TANGENTS_FORM, tangents),
        (ADJOINT_FORM, adjoint),
    ];
    Ok(Some(Physical {
        dag,
        bias,
        m,
        adjoint_m,
        forms,
        adjoints,
        lane_constants,
    }))
}

/// The work of [`finish`] that does not depend on the other functions, so that it can run
/// beside them: the forms of ∂τ optimised, and the forward-dynamics derivatives generated.
pub(crate) struct Prepared {
    /// ∂τ in its cheapest derived form.
    inverse: Result<Option<candidates::DerivedForm>, String>,
    /// The forward-dynamics derivatives, one force at a time and vectorised.
    forward: Result<Vec<GeneratedFunction>, String>,
    /// ∂τ vectorised.
    vectorised: Result<GeneratedFunction, String>,
}

/// Both functions' derivation and optimisation, in two threads; `None` when the spec has no
/// model.
pub(crate) fn prepare(spec: &Spec) -> Result<Option<Prepared>, String> {
    let Some(p) = physical(spec)? else {
        return Ok(None);
    };
    let (inverse, forward, vectorised) = std::thread::scope(|s| {
        let copy = p.clone();
        let f = crate::spawn(s, move || forward_dynamics_derivatives(copy, false));
        let copy = p.clone();
        let fv = crate::spawn(s, move || forward_dynamics_derivatives(copy, true));
        let v = crate::spawn(s, || vectorised_derivatives(&p));
        let forms = p
            .forms
            .iter()
            .map(|(form, jac)| Form {
                name: form,
                plan: inverse_plan(derived::jacobian_outputs(jac.clone(), form)),
                expand: false,
            })
            .collect();
        let best = candidates::cheapest(&p.dag, forms, &[]);
        let i =
            candidates::finish_derived(INVERSE_NAME, INVERSE_SUMMARY, INVERSE_USES, &p.dag, best);
        let (f, fv) = (crate::joined(f), crate::joined(fv));
        let f = f.and_then(|f| fv.map(|fv| [f, fv].into_iter().flatten().collect()));
        (i, f, crate::joined(v))
    });
    Ok(Some(Prepared {
        inverse,
        forward,
        vectorised,
    }))
}

/// Both functions: ∂τ (chosen against the composition of the base-parameter
/// `inverse_dynamics_derivatives` and the parameter maps of `others`) and the
/// forward-dynamics derivatives.
pub(crate) fn finish(
    prepared: Prepared,
    others: &[FunctionStats],
) -> Result<Vec<GeneratedFunction>, String> {
    let inverse = inverse_dynamics_derivatives(prepared.inverse?, others)?;
    let mut out: Vec<GeneratedFunction> = [inverse, Some(prepared.vectorised?)]
        .into_iter()
        .flatten()
        .collect();
    out.extend(prepared.forward?);
    check_siblings(&out)?;
    Ok(out)
}

const PHYSICAL_PARAMS: [Param; 3] = [Param::Geometry, Param::Inertials, Param::GravityMagnitude];

const USES: &str = "use crate::{Geometry, InertialParams};";

const INVERSE_NAME: &str = "inverse_dynamics_derivatives_physical";
const INVERSE_USES: &str = "use crate::{Geometry, InertialParams}; use super::inverse_dynamics_derivatives::InverseDynamicsDerivatives;";
const INVERSE_SUMMARY: &str = "The derivatives ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics with the physical parameters (geometry, masses, inertia tensors) at run time";

/// The plan of ∂τ with the physical parameters, for either form's outputs.
fn inverse_plan(outputs: Vec<OutputValue>) -> FunctionPlan {
    let name = INVERSE_NAME;
    FunctionPlan {
        lanes: None,
        name: name.into(),
        doc: vec![
            " ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics τ(q, q̇, q̈) from the geometry, the masses and the".into(),
            " inertia tensors about the centres of mass, for gravity g0 along base −z (∂τ/∂q̈ is M).".into(),
            String::new(),
            " The Newton–Euler recursion of the model (`dynamics-spec/spec/model.eqs`) unrolled and".into(),
            " differentiated symbolically by codegen. Equal to".into(),
            " [`inverse_dynamics_derivatives`](super::inverse_dynamics_derivatives::inverse_dynamics_derivatives)".into(),
            " with the base and gravity parameters of the same physical parameters. Branch-free and".into(),
            " allocation-free.".into(),
        ],
        params: [vec![Param::Q, Param::Qd, Param::Qdd], PHYSICAL_PARAMS.to_vec()].concat(),
        output_struct: "InverseDynamicsDerivatives".into(),
        struct_doc: Vec::new(),
        define_struct: false,
        outputs,
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ with the physical parameters at run time: the cheaper of the two
/// forms of [`Physical`] (`best`, from [`prepare`]), listed beside the composition of the
/// base-parameter function with the parameter maps (emitted instead if that were cheaper).
fn inverse_dynamics_derivatives(
    derived: Option<candidates::DerivedForm>,
    others: &[FunctionStats],
) -> Result<Option<GeneratedFunction>, String> {
    let composed_of = [
        "inverse_dynamics_derivatives",
        "base_parameters",
        "gravity_parameters",
    ];
    let name = INVERSE_NAME;
    let summary = INVERSE_SUMMARY;
    let form = candidates::PhysicalForm {
        module: name,
        summary,
        uses: INVERSE_USES,
        composed_form: "closed form in p's + p, pg",
        composed_of: &composed_of,
        composed_doc: &[
            " ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics from the geometry, the masses and the inertia tensors",
            " about the centres of mass: the base-parameter derivatives after the maps to the base and",
            " gravity parameters, which emit fewer operations than the differentiated recursion.",
        ],
        composed: crate::candidates::composed_call(
            "inverse_dynamics_derivatives_physical",
            &["q", "qd", "qdd"],
            "InverseDynamicsDerivatives",
            "inverse_dynamics_derivatives",
            "inverse_dynamics_derivatives",
            true,
        ),
    };
    candidates::derived_or_composed(form, derived, others)
}

/// The vector node and the lane of each entry of ∂τ/∂q and ∂τ/∂q̇ (row-major) from the
/// adjoint rows: entry 6k + i is derivative i of the group holding τ_(k+1), in its lane.
fn adjoint_entries(groups: &[[Vec<NodeId>; 3]]) -> ([Vec<NodeId>; 2], [Vec<u8>; 2]) {
    let mut nodes = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    let mut lanes = [vec![0u8; 36], vec![0u8; 36]];
    for (k, &(g, l)) in row_homes().iter().enumerate() {
        for which in 0..2 {
            for i in 0..6 {
                nodes[which][6 * k + i] = groups[g][which][i];
                lanes[which][6 * k + i] = l;
            }
        }
    }
    (nodes, lanes)
}

/// Each vectorised function has, entry by entry, the value fingerprints of its
/// one-at-a-time sibling: the same derivatives (the fingerprints value each lane constant
/// in the entry's lane), checked after emission so that the lanes the emitter wrote are
/// the ones checked.
fn check_siblings(functions: &[GeneratedFunction]) -> Result<(), String> {
    for (one, vectorised) in [
        (INVERSE_NAME, VECTORISED_NAME),
        (FORWARD_NAME, FORWARD_VECTORISED_NAME),
    ] {
        let find = |m: &str| functions.iter().find(|f| f.module == m);
        let (Some(a), Some(b)) = (find(one), find(vectorised)) else {
            continue;
        };
        if let Some(((var, x), (_, y))) = a
            .values
            .iter()
            .zip(&b.values)
            .find(|((v, x), (w, y))| v != w || x != y)
        {
            return Err(format!(
                "{vectorised}: codegen bug: `{var}` has fingerprint #{y}, against #{x} in {one}"
            ));
        }
        if a.values.len() != b.values.len() {
            return Err(format!(
                "{vectorised}: codegen bug: {} outputs against {} in {one}",
                b.values.len(),
                a.values.len()
            ));
        }
    }
    Ok(())
}

/// The form of ∂τ by the recursion's tangents, one direction at a time.
const TANGENTS_FORM: &str = "tangents of the Newton–Euler recursion";

/// The form of ∂τ by the recursion's adjoint, one joint force at a time.
const ADJOINT_FORM: &str = "adjoint of the Newton–Euler recursion";

/// The form of the vectorised ∂τ, in its comments.
const VECTORISED_FORM: &str =
    "adjoint of the Newton–Euler recursion, four joint forces per SIMD register";

/// The form of the vectorised forward-dynamics derivatives, in their comments.
const FORWARD_VECTORISED_FORM: &str = "adjoint of the Newton–Euler recursion, four joint forces per SIMD register, the product in the lanes";

const FORWARD_NAME: &str = "forward_dynamics_derivatives_physical";
const FORWARD_VECTORISED_NAME: &str = "forward_dynamics_derivatives_physical_vectorised";

const VECTORISED_NAME: &str = "inverse_dynamics_derivatives_physical_vectorised";
const VECTORISED_SUMMARY: &str = "The derivatives ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics with the physical parameters (geometry, masses, inertia tensors) at run time, four joint forces per SIMD register";

/// ∂τ/∂q and ∂τ/∂q̇ with the physical parameters at run time, vectorised: the adjoint of
/// the recursion for the two groups of joint forces of [`OUTPUT_GROUPS`], each in the four
/// lanes of `crate::F64x4`, the primal recursion computed once in all lanes.
fn vectorised_derivatives(p: &Physical) -> Result<GeneratedFunction, String> {
    let form = VECTORISED_FORM;
    let (nodes, lanes) = adjoint_entries(&p.adjoints);
    let [by_q, by_qd] = nodes;
    let mut plan = inverse_plan(derived::jacobian_outputs([by_q, by_qd], form));
    plan.name = VECTORISED_NAME.into();
    plan.doc = vec![
        " ∂τ/∂q and ∂τ/∂q̇ of inverse dynamics, as".into(),
        " [`inverse_dynamics_derivatives_physical`](super::inverse_dynamics_derivatives_physical::inverse_dynamics_derivatives_physical)".into(),
        " gives them, computed four rows at a time in the lanes of [`crate::F64x4`]: the adjoint".into(),
        " (reverse mode) of the model's Newton–Euler recursion for the joint forces".into(),
        format!(" {} (one register each),", output_groups_text()),
        " with the recursion itself computed once (in every lane). Fewer instructions than one".into(),
        " joint force at a time where `F64x4` is one AVX register; without AVX it is two SSE2".into(),
        " registers, and the one-force function is the faster. Branch-free and".into(),
        " allocation-free; NaN or infinite inputs propagate.".into(),
    ];
    plan.lanes = Some(crate::emit::Lanes {
        constants: p.lane_constants.clone(),
        of_roots: lanes.concat(),
    });
    let emitted = crate::optimise(&p.dag, &plan, false, &[]);
    let optimised = emitted.form.as_ref().map(|b| (**b).clone());
    let mut f = finish_emitted(
        VECTORISED_NAME,
        VECTORISED_SUMMARY,
        INVERSE_USES,
        &p.dag,
        &plan,
        OpCount::default(),
        emitted,
        proc_macro2::TokenStream::new(),
    )?;
    f.canonical = Some(
        crate::specialise::Canonical::boxed(&p.dag, &plan, INVERSE_USES, VECTORISED_SUMMARY, false)
            .with_optimised(optimised.map(Box::new)),
    );
    Ok(f)
}

/// `roots` with the input q̈ replaced by the nodes `qdd` (forward dynamics' own q̈), so that
/// a derivative of τ holds q̈ fixed as the chain rule needs.
fn at_computed_qdd(
    dag: &mut Dag,
    roots: &[NodeId],
    qdd: &[NodeId; 6],
) -> Result<Vec<NodeId>, String> {
    let src = dag.clone();
    crate::specialise::rebuild(&src, dag, roots, false, &mut |d, i| {
        Ok(match i.kind() {
            InputKind::Qdd(k) => qdd[usize::from(k) - 1],
            _ => d.input(i),
        })
    })
}

/// −M⁻¹ ∂τ/∂q and −M⁻¹ ∂τ/∂q̇ (row-major) from ∂τ (`dtau`: ∂τ/∂q then ∂τ/∂q̇, row-major):
/// column i solves M x = −(∂τ/∂x_i) with the factorisation `f`.
fn solved_columns(dag: &mut Dag, f: &ldlt::Ldlt, dtau: &[NodeId]) -> [Vec<NodeId>; 2] {
    let mut solved = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    for (which, out) in solved.iter_mut().enumerate() {
        for i in 0..6 {
            let b: [NodeId; 6] = std::array::from_fn(|k| dag.neg(dtau[36 * which + 6 * k + i]));
            let x = ldlt::solve(dag, f, &b);
            for k in 0..6 {
                out[6 * k + i] = x[k];
            }
        }
    }
    solved
}

/// Where row k of ∂τ is in the vectorised adjoints: (group of [`OUTPUT_GROUPS`], lane).
fn row_homes() -> [(usize, u8); 6] {
    let mut home = [(0usize, 0u8); 6];
    for (g, group) in OUTPUT_GROUPS.iter().enumerate() {
        for (l, j) in (0u8..).zip(group) {
            if let Some(j) = j {
                home[usize::from(*j) - 1] = (g, l);
            }
        }
    }
    home
}

/// M from the vectorised adjoints' rows of ∂τ/∂q̈: entry (a, b) with a ≤ b read from the
/// lane of row a into every lane ([`crate::dag::Node::LaneOf`]), and mirrored.
fn lane_mass_matrix(dag: &mut Dag, adjoints: &[[Vec<NodeId>; 3]]) -> Matrix {
    let home = row_homes();
    let mut m = [[NodeId(0); 6]; 6];
    for (a, &(g, l)) in home.iter().enumerate() {
        for b in a..6 {
            let x = dag.lane_of(adjoints[g][2][b], l);
            m[a][b] = x;
            m[b][a] = x;
        }
    }
    m
}

/// M as the forward-dynamics derivatives take it from the adjoints (`m`, its entries read
/// from their lanes where vectorised, with the lane constants `constants`) has the exact
/// value fingerprints of the composite-body recursion's M (`composite`), entry by entry.
fn check_mass_matrix(
    dag: &Dag,
    m: &Matrix,
    composite: &Matrix,
    constants: &[[i8; 4]],
) -> Result<(), String> {
    let lanes = crate::emit::Lanes {
        constants: constants.to_vec(),
        of_roots: vec![0; 36],
    };
    let leaves = crate::emit::hash::Leaves::default();
    let got = crate::emit::hash::lane_fingerprints(dag, m.as_flattened(), &leaves, &lanes);
    let want = crate::emit::hash::fingerprints(dag, composite.as_flattened());
    match got.iter().zip(&want).position(|(a, b)| a != b) {
        None => Ok(()),
        Some(e) => Err(format!(
            "{FORWARD_NAME}: codegen bug: M{}{} of the adjoint has fingerprint #{}, against #{} \
             from the composite-body recursion",
            e / 6 + 1,
            e % 6 + 1,
            got[e],
            want[e]
        )),
    }
}

/// What [`adjoint_product`] gives: ∂q̈/∂q and ∂q̈/∂q̇ (row-major) and the upper triangle of
/// M⁻¹ (row by row), each entry's node with its lane, and the lane constants with the
/// units added.
struct LaneProduct {
    by: [Vec<NodeId>; 2],
    by_lanes: [Vec<u8>; 2],
    minv: Vec<NodeId>,
    minv_lanes: Vec<u8>,
    constants: Vec<[i8; 4]>,
}

/// The vectorised ∂q̈/∂q and ∂q̈/∂q̇ from the adjoint's rows of ∂τ at the computed q̈
/// (`adjoints`, one register per group of [`OUTPUT_GROUPS`], lane ℓ the group's ℓ-th
/// joint force) and the factorisation `f` of M: −M⁻¹ ∂τ with the same rows in the same
/// lanes. First M⁻¹'s columns in the lanes: for each group, M X = E solved with `f` in
/// every lane at once, E's lane ℓ the unit vector of the row that lane holds, so that
/// component k of X has (M⁻¹)_(row, k) in that row's lane (M⁻¹ is symmetric), and is
/// also where M⁻¹'s upper triangle is read from. Then column x of a group's rows is
/// −Σ_k X_k · (∂τ_k/∂x in every lane), the second factor read from the lane that holds
/// row k ([`crate::dag::Node::LaneOf`]).
fn adjoint_product(
    dag: &mut Dag,
    adjoints: &[[Vec<NodeId>; 3]],
    qdd: &[NodeId; 6],
    f: &ldlt::Ldlt,
    mut constants: Vec<[i8; 4]>,
) -> Result<LaneProduct, String> {
    let roots: Vec<NodeId> = adjoints
        .iter()
        .flat_map(|[by_q, by_qd, _]| by_q.iter().chain(by_qd))
        .copied()
        .collect();
    let at_qdd = at_computed_qdd(dag, &roots, qdd)?;
    // at_qdd[12 g + 6 which + i]: group g's ∂τ/∂q (which 0) or ∂τ/∂q̇ (1) by the i-th
    // coordinate, one joint force per lane.
    let mut unit = [NodeId(0); 4];
    for (l, u) in unit.iter_mut().enumerate() {
        let mut c = [0i8; 4];
        c[l] = 1;
        let id = lane_constant(&mut constants, c).ok_or_else(|| {
            format!(
                "the vectorised ∂q̈: more than {} lane constants",
                dynamics_spec::MAX_LANE_CONSTANTS
            )
        })?;
        *u = dag.input(id);
    }
    let home = row_homes();
    let zero = dag.constant(0.0);
    let mut by = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    let mut by_lanes = [vec![0u8; 36], vec![0u8; 36]];
    let mut columns = Vec::new();
    for group in &OUTPUT_GROUPS {
        // E: component k is the unit lane constant of the lane holding row k, if any.
        let mut e = [zero; 6];
        for (j, &u) in group.iter().zip(&unit) {
            if let Some(j) = j {
                e[usize::from(*j) - 1] = u;
            }
        }
        let x = ldlt::solve(dag, f, &e);
        let minus: Vec<NodeId> = x.iter().map(|&xk| dag.neg(xk)).collect();
        for which in 0..2 {
            for col in 0..6 {
                let terms: Vec<NodeId> = (0..6)
                    .map(|k| {
                        let (hg, hl) = home[k];
                        let read = dag.lane_of(at_qdd[12 * hg + 6 * which + col], hl);
                        dag.mul(&[minus[k], read])
                    })
                    .collect();
                let value = dag.add(&terms);
                for (l, j) in (0u8..).zip(group) {
                    if let Some(j) = j {
                        let row = usize::from(*j) - 1;
                        by[which][6 * row + col] = value;
                        by_lanes[which][6 * row + col] = l;
                    }
                }
            }
        }
        columns.push(x);
    }
    // (M⁻¹)_ab, a ≤ b: component b of row a's group's X, in row a's lane.
    let (mut minv, mut minv_lanes) = (Vec::new(), Vec::new());
    for (a, &(g, l)) in home.iter().enumerate() {
        for &x in &columns[g][a..] {
            minv.push(x);
            minv_lanes.push(l);
        }
    }
    Ok(LaneProduct {
        by,
        by_lanes,
        minv,
        minv_lanes,
        constants,
    })
}

/// q̈ and its derivatives, and M⁻¹, with the physical parameters at run time, in one DAG:
/// the bias of [`Physical`], M as the adjoint's ∂τ/∂q̈ (checked against the composite-body
/// M by [`check_mass_matrix`]), the unrolled LDLᵀ of M and its solve for q̈, the
/// adjoint's ∂τ with that q̈ substituted for the input, each column solved with the same
/// factorisation, and M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹ (vectorised: M X = I solved in the lanes).
///
/// With `vectorised`, the one form is the vectorised adjoint's rows times −M⁻¹ in the
/// lanes ([`adjoint_product`]): 3065 operations (3176 with M⁻¹'s columns gathered from a
/// scalar M⁻¹, 3576 with the composite-body M as well), against
/// 3739 for the tangents along three groups of four directions, each group's six rows
/// solved at once (the form before the adjoint).
/// Seeding the adjoint with the rows of −M⁻¹ instead (no product; every body seeded in
/// every lane) was measured: 3880 operations and slower than the tangents (1077 against
/// 1024 ns in a probe loop); one joint force at a time it cost 6754 against the 5439 of
/// the solved adjoint (both with the composite-body M).
fn forward_dynamics_derivatives(
    p: Physical,
    vectorised: bool,
) -> Result<Option<GeneratedFunction>, String> {
    let Physical {
        mut dag,
        bias,
        m: composite,
        adjoint_m,
        forms,
        adjoints,
        lane_constants,
    } = p;
    // M from the adjoints' ∂τ/∂q̈, which the sweeps compute anyway (for the one-force
    // function from its six sweeps, for the vectorised one read from the lanes), instead
    // of the composite-body recursion's: 5082 operations against 5439 one force at a time,
    // 3176 against 3576 vectorised (3065 since M⁻¹'s columns are solved in the lanes).
    let m = if vectorised {
        lane_mass_matrix(&mut dag, &adjoints)
    } else {
        adjoint_m
    };
    check_mass_matrix(&dag, &m, &composite, &lane_constants)?;
    let (f, qdd) = ldlt::forward_dynamics(&mut dag, &m, &bias)?;
    let mut plans = Vec::new();
    let mut lanes = None;
    let minv = if vectorised {
        let product = adjoint_product(&mut dag, &adjoints, &qdd, &f, lane_constants)?;
        let [by_q, by_qd] = product.by_lanes;
        let scalar = |n: usize| vec![0u8; n];
        lanes = Some(crate::emit::Lanes {
            constants: product.constants,
            of_roots: [scalar(6), by_q, by_qd, product.minv_lanes, scalar(6)].concat(),
        });
        plans.push((FORWARD_VECTORISED_FORM, product.by));
        product.minv
    } else {
        ldlt::inverse(&mut dag, &f)
    };
    // One force at a time: the recursion's adjoint, each column solved. The other forms of
    // ∂τ always cost more here (the tangents 6182 operations against 5439, ∂ of the
    // Newton–Euler τ node by node 6717, both with the composite-body M) and are not solved, which keeps regeneration near
    // 3 s.
    let adjoint = forms
        .into_iter()
        .filter(|(f, _)| !vectorised && *f == ADJOINT_FORM);
    for (form, [by_q, by_qd]) in adjoint {
        // ∂τ at the computed q̈: the input q̈ replaced by its nodes.
        let roots: Vec<NodeId> = by_q.iter().chain(&by_qd).copied().collect();
        let at_qdd = at_computed_qdd(&mut dag, &roots, &qdd)?;
        plans.push((form, solved_columns(&mut dag, &f, &at_qdd)));
    }
    let (name, summary, uses) = if vectorised {
        (
            FORWARD_VECTORISED_NAME,
            "Forward dynamics q̈ and its derivatives ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹ with the physical parameters (geometry, masses, inertia tensors) at run time, by one unrolled LDLᵀ of M, four joint forces' rows per SIMD register",
            "use crate::{Geometry, InertialParams}; use super::forward_dynamics_derivatives_physical::ForwardDynamicsDerivativesPhysical;",
        )
    } else {
        (
            FORWARD_NAME,
            "Forward dynamics q̈ and its derivatives ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹ with the physical parameters (geometry, masses, inertia tensors) at run time, by one unrolled LDLᵀ of M",
            USES,
        )
    };
    let upper: Vec<(usize, usize)> = (0..6).flat_map(|a| (a..6).map(move |b| (a, b))).collect();
    let plan = |form: &str, [by_q, by_qd]: [Vec<NodeId>; 2]| {
        let jac = |field: &str, x: &str, nodes: Vec<NodeId>| OutputValue {
            field: field.into(),
            nodes,
            doc: format!(
                " ∂q̈/∂{x} = −M⁻¹ ∂τ/∂{x}, row-major: entry 6k + i is ∂q̈_(k+1)/∂{x}_(i+1)."
            ),
            comments: (0..36)
                .map(|e| format!("∂q̈{}/∂{x}{}: −M⁻¹ ∂τ/∂{x}, {form}", e / 6 + 1, e % 6 + 1))
                .collect(),
        };
        let mut doc = vec![
                " q̈ = M⁻¹(τ − C q̇ − G) and its derivatives from the geometry, the masses and the inertia".into(),
                " tensors about the centres of mass, for gravity g0 along base −z.".into(),
                String::new(),
                " The bias from the model's Newton–Euler recursion at q̈ = 0; the adjoint (reverse mode)".into(),
                if vectorised {
                    " of the recursion, four joint forces at a time, gives M = ∂τ/∂q̈ (which does not".into()
                } else {
                    " of the recursion, one joint force at a time, gives M = ∂τ/∂q̈ (which does not".into()
                },
                " depend on q̈) and, at the computed q̈, ∂τ/∂q and ∂τ/∂q̇; M = L D Lᵀ unrolled (no".into(),
                if vectorised {
                    " pivoting, one division per pivot), M⁻¹ by M X = I in the lanes, and ∂q̈ = −M⁻¹ ∂τ".into()
                } else {
                    " pivoting, one division per pivot), M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹, and ∂q̈ = −M⁻¹ ∂τ".into()
                },
            ];
        if vectorised {
            doc.extend([
                " (below). The results are valid only if every pivot `d` is positive; the caller"
                    .into(),
                " checks that. Branch-free and allocation-free; NaN or infinite inputs propagate."
                    .into(),
            ]);
        } else {
            doc.extend([
                " column by column with the same factorisation. The results are valid only if every".into(),
                " pivot `d` is positive; the caller checks that. Branch-free and allocation-free; NaN or".into(),
                " infinite inputs propagate.".into(),
            ]);
        }
        if vectorised {
            doc.extend([
                String::new(),
                " Vectorised: the adjoint for the joint forces".into(),
                format!(" {} in the lanes of [`crate::F64x4`] (one row of ∂τ", output_groups_text()),
                " per lane), then −M⁻¹ ∂τ in the same lanes: column x of a register's rows is the sum".into(),
                " over k of −M⁻¹'s column k in those rows times ∂τ_k/∂x, read from its lane into every".into(),
                " lane. The rest is computed once, in every lane. The same values as".into(),
                " [`forward_dynamics_derivatives_physical`](super::forward_dynamics_derivatives_physical::forward_dynamics_derivatives_physical)".into(),
                " to rounding, in fewer instructions where `F64x4` is one AVX register.".into(),
            ]);
        }
        FunctionPlan {
            lanes: lanes.clone(),
            name: name.into(),
            doc,
            params: [vec![Param::Q, Param::Qd, Param::Tau], PHYSICAL_PARAMS.to_vec()].concat(),
            output_struct: "ForwardDynamicsDerivativesPhysical".into(),
            struct_doc: vec![
                " Outputs of [`forward_dynamics_derivatives_physical`]: q̈, ∂q̈/∂q and ∂q̈/∂q̇ (row-major),"
                    .into(),
                " the upper triangle of M⁻¹ = ∂q̈/∂τ and the pivots of M.".into(),
            ],
            define_struct: !vectorised,
            outputs: vec![
                OutputValue {
                    field: "qdd".into(),
                    nodes: qdd.to_vec(),
                    doc: " q̈ for joints 1–6.".into(),
                    comments: (1..=6).map(|k| format!("q̈, joint {k}")).collect(),
                },
                jac("dqdd_dq", "q", by_q),
                jac("dqdd_dqd", "q̇", by_qd),
                OutputValue {
                    field: "minv".into(),
                    nodes: minv.clone(),
                    doc: " The upper triangle of M⁻¹ = ∂q̈/∂τ, row by row: (1,1), (1,2), …, (1,6), (2,2), …, (6,6).".into(),
                    comments: upper
                        .iter()
                        .map(|(a, b)| {
                            let how = if vectorised { "M X = I in the lanes" } else { "L⁻ᵀ D⁻¹ L⁻¹" };
                            format!("(M⁻¹){}{}: {how}, M = ∂τ/∂q̈ by the adjoint", a + 1, b + 1)
                        })
                        .collect(),
                },
                OutputValue {
                    field: "d".into(),
                    nodes: f.d.to_vec(),
                    doc: " The pivots D_1…D_6 of M = L D Lᵀ: all positive exactly when M is positive definite.".into(),
                    comments: (1..=6)
                        .map(|j| format!("pivot D_{j} of the LDLᵀ of M = ∂τ/∂q̈ by the adjoint"))
                        .collect(),
                },
            ],
        }
    };
    let forms = plans
        .into_iter()
        .map(|(form, solved)| Form {
            name: form,
            plan: plan(form, solved),
            expand: false,
        })
        .collect();
    let Some((plan, mut emitted, listed)) = candidates::cheapest(&dag, forms, &[]) else {
        return Ok(None);
    };
    let optimised = emitted.form.take();
    let mut f = finish_emitted(
        name,
        summary,
        uses,
        &dag,
        &plan,
        OpCount::default(),
        emitted,
        proc_macro2::TokenStream::new(),
    )?;
    if !vectorised {
        f.stats.candidates = listed;
    }
    f.canonical = Some(
        crate::specialise::Canonical::boxed(&dag, &plan, uses, summary, false)
            .with_optimised(optimised),
    );
    Ok(Some(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_spec::InputId;

    /// The exact value fingerprints of form `form` of ∂τ (∂τ/∂q, then ∂τ/∂q̇), its name
    /// checked.
    fn form_fingerprints(p: &Physical, form: usize, name: &str) -> Vec<String> {
        let (found, [by_q, by_qd]) = &p.forms[form];
        assert_eq!(*found, name);
        let roots: Vec<NodeId> = by_q.iter().chain(by_qd).copied().collect();
        crate::emit::hash::fingerprints(&p.dag, &roots)
    }

    /// The exact value fingerprints of vectorised entries (nodes and lanes as
    /// [`adjoint_entries`] gives them), each lane constant valued
    /// in the entry's lane; with the lanes, for a shifted copy.
    fn lane_fingerprints(
        p: &Physical,
        (nodes, lanes): ([Vec<NodeId>; 2], [Vec<u8>; 2]),
    ) -> (
        Vec<String>,
        impl Fn(&crate::emit::Lanes) -> Vec<String> + '_,
        crate::emit::Lanes,
    ) {
        let lanes = crate::emit::Lanes {
            constants: p.lane_constants.clone(),
            of_roots: lanes.concat(),
        };
        let roots = nodes.concat();
        let leaves = crate::emit::hash::Leaves::default();
        let of = move |l: &crate::emit::Lanes| {
            crate::emit::hash::lane_fingerprints(&p.dag, &roots, &leaves, l)
        };
        (of(&lanes), of, lanes)
    }

    /// The reverse mode is the forward mode, exactly: the vectorised adjoint rows (each
    /// entry in its joint force's lane) and the one-force adjoint form have, entry by
    /// entry, the exact value fingerprints of the one-direction tangents; an entry read from
    /// the wrong lane is told apart.
    #[test]
    fn the_adjoints_are_the_tangents_exactly() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let p = physical(&spec)
            .unwrap_or_else(|e| panic!("{e}"))
            .expect("the appendix has a model");
        let want = form_fingerprints(&p, 1, TANGENTS_FORM);
        assert_eq!(form_fingerprints(&p, 2, ADJOINT_FORM), want);
        let (got, of, lanes) = lane_fingerprints(&p, adjoint_entries(&p.adjoints));
        assert_eq!(got, want);
        // ∂τ3/∂q̇1 (entry 36 + 12) read from τ4's lane instead of τ3's.
        let mut shifted = lanes.clone();
        shifted.of_roots[48] += 1;
        assert_ne!(of(&shifted)[48], want[48]);
    }

    /// The appendix's model changed where its structure hides terms: `variant` 0 turns the
    /// root a quarter about x (gravity no longer along joint 1's axis, so ∂τ/∂q1 ≠ 0),
    /// 1 makes θ3 = q3 − 2 q2 (a coefficient other than ±1).
    fn unlike_the_appendix(base: &dynamics_spec::Spec, variant: usize) -> dynamics_spec::Spec {
        use dynamics_spec::{Axis, Joint, Rotation};
        let mut spec = base.clone();
        let model = spec.model.as_mut().expect("the appendix has a model");
        match variant {
            0 => model.bodies[0].rotation = Rotation::about(Axis::X, 1),
            _ => {
                let Joint::Revolute { angle, .. } = &mut model.bodies[2].joint else {
                    panic!("body 3 has a revolute joint");
                };
                assert_eq!(angle.terms, vec![(2, -1), (3, 1)], "θ3 = q3 − q2");
                angle.terms = vec![(2, -2), (3, 1)];
            }
        }
        spec
    }

    /// The adjoint is the tangents exactly on models unlike the appendix's, where the
    /// structure of this robot hides terms: the root turned a quarter about x (so that
    /// gravity is no longer along joint 1's axis and ∂τ/∂q1 is not zero), and θ3 = q3 − 2 q2
    /// (a coefficient other than ±1).
    #[test]
    fn the_adjoints_are_the_tangents_exactly_on_other_models() {
        let base = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        for variant in 0..2 {
            let spec = unlike_the_appendix(&base, variant);
            let p = physical(&spec)
                .unwrap_or_else(|e| panic!("{e}"))
                .expect("the variant has a model");
            let want = form_fingerprints(&p, 1, TANGENTS_FORM);
            let one = form_fingerprints(&p, 2, ADJOINT_FORM);
            assert_eq!(one, want, "variant {variant}: one force at a time");
            let (got, _, _) = lane_fingerprints(&p, adjoint_entries(&p.adjoints));
            assert_eq!(got, want, "variant {variant}: in lanes");
            if variant == 0 {
                // The variant matters: ∂τ/∂q1 is not zero with the turned root.
                let column: Vec<NodeId> = (0..6).map(|k| p.forms[1].1[0][6 * k]).collect();
                let v = p
                    .dag
                    .eval(&column, &|id: InputId| 0.3 + 0.01 * f64::from(id.0 % 97));
                assert!(v.iter().any(|x| x.abs() > 1e-6), "∂τ/∂q1 = {v:?}");
            }
        }
    }

    /// [`Physical`] of the appendix's model, then of the two of [`unlike_the_appendix`].
    fn appendix_and_unlike() -> Vec<Physical> {
        let base = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let specs = [
            base.clone(),
            unlike_the_appendix(&base, 0),
            unlike_the_appendix(&base, 1),
        ];
        specs
            .iter()
            .map(|spec| {
                physical(spec)
                    .unwrap_or_else(|e| panic!("{e}"))
                    .expect("the variant has a model")
            })
            .collect()
    }

    /// The vectorised ∂q̈'s product in the lanes is the solve, exactly: on the appendix's
    /// model and on the two unlike it of the test above (the turned root makes ∂τ/∂q1 and so
    /// its column's lane reads non-zero), every entry of `adjoint_product`, valued in its
    /// lane, has the fingerprint of the one-force adjoint at the computed q̈, each column
    /// solved with M, and its M⁻¹ read from the lanes that of `ldlt::inverse`; a row read
    /// from the next lane is told apart, in ∂q̈ and in M⁻¹.
    #[test]
    fn the_lane_product_is_the_solve_exactly() {
        for (variant, mut p) in appendix_and_unlike().into_iter().enumerate() {
            let (f, qdd) =
                ldlt::forward_dynamics(&mut p.dag, &p.m, &p.bias).unwrap_or_else(|e| panic!("{e}"));
            let product =
                adjoint_product(&mut p.dag, &p.adjoints, &qdd, &f, p.lane_constants.clone())
                    .unwrap_or_else(|e| panic!("{e}"));
            let (found, [by_q, by_qd]) = p.forms[2].clone();
            assert_eq!(found, ADJOINT_FORM);
            let roots: Vec<NodeId> = by_q.iter().chain(&by_qd).copied().collect();
            let at_qdd =
                at_computed_qdd(&mut p.dag, &roots, &qdd).unwrap_or_else(|e| panic!("{e}"));
            let mut solved = solved_columns(&mut p.dag, &f, &at_qdd).concat();
            solved.extend(ldlt::inverse(&mut p.dag, &f));
            let want = crate::emit::hash::fingerprints(&p.dag, &solved);
            let mut lanes = crate::emit::Lanes {
                constants: product.constants,
                of_roots: [product.by_lanes.concat(), product.minv_lanes].concat(),
            };
            let roots = [product.by.concat(), product.minv].concat();
            let leaves = crate::emit::hash::Leaves::default();
            let got = crate::emit::hash::lane_fingerprints(&p.dag, &roots, &leaves, &lanes);
            assert_eq!(got, want, "variant {variant}");
            if variant == 1 {
                // The q1 column is not zero here: its reads are exercised.
                let k0 = p.dag.constant(0.0);
                let zero = crate::emit::hash::fingerprints(&p.dag, &[k0]);
                assert_ne!(want[6], zero[0], "∂q̈2/∂q1 is zero");
            }
            // ∂q̈2/∂q2 (entry 7) read from row 3's lane instead of row 2's, and (M⁻¹)_23
            // (entry 72 + 7) likewise.
            lanes.of_roots[7] += 1;
            lanes.of_roots[72 + 7] += 1;
            let shifted = crate::emit::hash::lane_fingerprints(&p.dag, &roots, &leaves, &lanes);
            for e in [7, 72 + 7] {
                assert_ne!(
                    shifted[e], want[e],
                    "variant {variant}, entry {e}: a neighbouring lane"
                );
            }
        }
    }

    /// The adjoints' ∂τ/∂q̈ is M exactly, one force at a time and read from the lanes, on
    /// the appendix's model and the two unlike it; the check tells apart an entry read from
    /// the next lane, and row 3's entries for q̈2 and q̈3 exchanged.
    #[test]
    fn the_adjoints_give_m_exactly() {
        for (variant, mut p) in appendix_and_unlike().into_iter().enumerate() {
            let lanes = lane_mass_matrix(&mut p.dag, &p.adjoints);
            for m in [&p.adjoint_m, &lanes] {
                check_mass_matrix(&p.dag, m, &p.m, &p.lane_constants)
                    .unwrap_or_else(|e| panic!("variant {variant}: {e}"));
            }
            // M23 read from row 3's lane (M33) instead of row 2's.
            let (g, l) = row_homes()[1];
            let mut wrong = lanes;
            wrong[1][2] = p.dag.lane_of(p.adjoints[g][2][2], l + 1);
            let e = check_mass_matrix(&p.dag, &wrong, &p.m, &p.lane_constants)
                .expect_err("a neighbouring lane");
            assert!(e.contains("M23 of the adjoint"), "{e}");
            // Row 3's q̈2 and q̈3 entries exchanged: a column of the coefficients of θ3.
            let mut swapped = p.adjoint_m;
            swapped[2].swap(1, 2);
            let e = check_mass_matrix(&p.dag, &swapped, &p.m, &p.lane_constants)
                .expect_err("exchanged columns");
            assert!(e.contains("M32 of the adjoint"), "{e}");
        }
    }

    /// The three forms of ∂τ are one function: at seeded points of the appendix's model they
    /// agree, and the bias is τ at q̈ = 0 (τ − bias = M q̈ with the composite-body M).
    #[test]
    fn the_forms_and_the_bias_agree() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let p = physical(&spec)
            .unwrap_or_else(|e| panic!("{e}"))
            .expect("the appendix has a model");
        assert_eq!(p.forms.len(), 3, "three forms");
        let model = spec.model.as_ref().expect("the appendix has a model");
        let md = candidates::model_dynamics(&spec, model).unwrap_or_else(|e| panic!("{e}"));
        let roots: Vec<NodeId> = p
            .forms
            .iter()
            .flat_map(|(_, [by_q, by_qd])| by_q.iter().chain(by_qd))
            .copied()
            .collect();
        for seed in 0..20u64 {
            let value = |id: InputId| {
                let h = (u64::from(id.0) + 1)
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .wrapping_add(seed.wrapping_mul(0xBF58_476D_1CE4_E5B9));
                let h = (h ^ (h >> 29)).wrapping_mul(0x94D0_49BB_1331_11EB);
                0.2 + 1.3 * ((h >> 11) as f64 / (1u64 << 53) as f64)
            };
            let v = p.dag.eval(&roots, &value);
            let scale = v.iter().fold(0.0f64, |s, x| s.max(x.abs()));
            for form in 1..p.forms.len() {
                for e in 0..72 {
                    let (x, y) = (v[e], v[72 * form + e]);
                    assert!(
                        (x - y).abs() <= 1e-12 * scale,
                        "{}, entry {e}: {y} vs {x}",
                        p.forms[form].0
                    );
                }
            }
            let mut roots: Vec<NodeId> = md.tau.iter().chain(&md.bias).copied().collect();
            roots.extend(md.m.iter().flatten());
            let v = md.dag.eval(&roots, &value);
            let qdd = |j: u8| InputId::of(InputKind::Qdd(j)).map_or(f64::NAN, value);
            for k in 0..6 {
                let m_qdd: f64 = (0..6).map(|j| v[12 + 6 * k + j] * qdd(j as u8 + 1)).sum();
                let diff = v[k] - v[6 + k];
                assert!(
                    (diff - m_qdd).abs() <= 1e-12 * (1.0 + v[k].abs()),
                    "τ{k}: {diff} vs {m_qdd}"
                );
            }
        }
    }
}
