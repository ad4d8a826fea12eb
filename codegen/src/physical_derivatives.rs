//! The derivatives of the dynamics with the physical parameters at run time (geometry,
//! masses, inertia tensors, g0), from the model's Newton–Euler recursion and composite-body
//! M unrolled into one DAG:
//!
//! - `inverse_dynamics_derivatives_physical`: ∂τ/∂q and ∂τ/∂q̇;
//! - `forward_dynamics_derivatives_physical`: q̈ = M⁻¹(τ − bias) by the unrolled LDLᵀ of M,
//!   then ∂τ at that q̈, ∂q̈/∂q = −M⁻¹ ∂τ/∂q and ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇ by the same
//!   factorisation's solves, and ∂q̈/∂τ = M⁻¹ from it, in one function.
//!
//! ∂τ has three forms, costed and chosen by [`crate::candidates::cheapest`] like the other
//! derived functions: ∂ of the Newton–Euler τ node by node (`Dag::diff`, 4924 operations),
//! the tangents of the recursion itself ([`crate::derive::derivatives`]: forward mode
//! along each q_j and q̇_j, the joint rotations differentiated as cross products with their
//! axes, which cost no multiplication; 4283), and its adjoint (reverse mode, one sweep per
//! joint force, the transposed rules; 3584, the one emitted). The forward-dynamics
//! derivatives are solved from the adjoint (5439 operations; from the tangents 6182, from
//! ∂ of τ 6717, never chosen and no longer offered, for the regeneration time).
//! A fourth form, ∂(M q̈)/∂q from the composite-body M plus ∂ of the bias, was always the
//! most expensive and is no longer built. q̈ is an input of the forms; forward dynamics
//! then substitutes its own q̈ nodes for that input, so that ∂τ/∂q holds q̈ fixed.
//!
//! Both also come vectorised (`…_vectorised`), with the recursion computed once in every
//! lane of an `F64x4` register: ∂τ by the adjoint for two groups of four joint forces
//! ([`OUTPUT_GROUPS`]), the forward-dynamics derivatives by the tangents along three groups
//! of four directions ([`LANE_GROUPS`]), whose lanes are columns, which the solve with M
//! keeps apart. The lanes' seeds are lane constants ([`dynamics_spec::InputKind::Lane`]);
//! the emitter writes the body in `F64x4` and reads each output entry from its lane, and
//! the value fingerprints value each lane constant in the entry's lane, so an entry has the
//! fingerprint of the same derivative taken one direction or one joint force at a time.
//! The facades call them where the target has AVX.

use crate::candidates::{self, Form};
use crate::dag::{Dag, NodeId};
use crate::derive::derivatives::Direction::{self, Position, Velocity};
use crate::emit::{FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{FunctionStats, GeneratedFunction, derived, finish_emitted, ldlt};
use dynamics_spec::{InputId, InputKind, Spec};

/// The model's bias and M in one DAG, with the three forms of ∂τ, its vectorised tangents
/// and its vectorised adjoint.
#[derive(Clone)]
struct Physical {
    dag: Dag,
    /// τ at q̈ = 0.
    bias: [NodeId; 6],
    /// M of the composite-body recursion, symmetric.
    m: [[NodeId; 6]; 6],
    /// The two forms of (∂τ/∂q, ∂τ/∂q̇), row-major, with their names.
    forms: Vec<(&'static str, [Vec<NodeId>; 2])>,
    /// The tangents of τ along each group of [`LANE_GROUPS`], one direction per lane.
    vectorised: Vec<[NodeId; 6]>,
    /// Per group of [`OUTPUT_GROUPS`], its rows of ∂τ/∂q and ∂τ/∂q̇ by the adjoint: entry i
    /// of each is the derivative by q_(i+1) (q̇_(i+1)), lane ℓ that of the ℓ-th joint force.
    adjoints: Vec<[Vec<NodeId>; 2]>,
    /// The lane constants the tangents and the adjoints use.
    lane_constants: Vec<[i8; 4]>,
}

/// The twelve directions of the vectorised forward-dynamics derivatives' ∂τ in three groups
/// of four, one group per `F64x4` register (the vectorised ∂τ itself is by reverse mode,
/// [`OUTPUT_GROUPS`], which does not suit a solve with M: see `forward_dynamics_derivatives`). A
/// group costs about what its most expensive direction costs (a vector operation is
/// needed wherever one lane is not zero), and a direction's tangents start at its joint:
/// so the first two groups hold two q_j of neighbouring joints with the q̇_j of the joints
/// before them, and the last q6 with q̇5, q̇6. ∂τ/∂q1 is structurally zero here (joint 1 turns about the base's vertical, the
/// direction of gravity, and the recursion is written in the links' own frames), so q1
/// takes the last group's spare lane at no cost; for a model where it is not zero the
/// grouping stays correct, only dearer. The grouping was chosen when the vectorised ∂τ
/// was by these tangents, as the one of those tried that emitted the fewest operations
/// for it: 2354 (q1, q2, q̇1, q̇2; q3, q4, q̇3, q̇4; q5, q6, q̇5, q̇6: 2489; four q_j in a
/// group and the q̇_j in another, 2509; q2, q3, q4, q̇1; q5, q6, q̇2, q̇3; the rest: 2415;
/// the outer joints first, 2636); it has not been measured again for the ∂q̈ alone.
pub(crate) const LANE_GROUPS: [[Direction; 4]; 3] = [
    [Position(2), Position(3), Velocity(1), Velocity(2)],
    [Position(4), Position(5), Velocity(3), Velocity(4)],
    [Position(6), Velocity(5), Velocity(6), Position(1)],
];

/// [`LANE_GROUPS`] as the generated docs name it: "q2, q3, q̇1, q̇2; q4, …".
fn lane_groups_text() -> String {
    let name = |d: &Direction| match d {
        Position(j) => format!("q{j}"),
        Velocity(j) => format!("q̇{j}"),
    };
    let groups: Vec<String> = LANE_GROUPS
        .iter()
        .map(|g| g.iter().map(name).collect::<Vec<_>>().join(", "))
        .collect();
    groups.join("; ")
}

/// Which of ∂τ/∂q (0) and ∂τ/∂q̇ (1) a direction's column is in, and its column (0…5).
const fn column(d: Direction) -> (usize, usize) {
    match d {
        Position(j) => (0, j as usize - 1),
        Velocity(j) => (1, j as usize - 1),
    }
}

/// The six joint forces' tangents of each lane group, the adjoint rows of each output
/// group, and the lane constants they use.
type Vectorised = (Vec<[NodeId; 6]>, Vec<[Vec<NodeId>; 2]>, Vec<[i8; 4]>);

/// The six joint forces of the vectorised ∂τ in two groups of four lanes (`None`: a lane
/// left unused), one group per `F64x4` register: the adjoint of the recursion seeded for
/// the group's τ_j, one per lane, gives the group's rows of ∂τ/∂q and ∂τ/∂q̇ at once. Two
/// sweeps instead of the three of [`LANE_GROUPS`]; and a group's adjoint starts at its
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

/// The tangents of τ along [`LANE_GROUPS`] and its adjoints for [`OUTPUT_GROUPS`], with
/// their lane constants.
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
        let k = constants.iter().position(|x| *x == c).unwrap_or_else(|| {
            constants.push(c);
            constants.len() - 1
        });
        match u8::try_from(k).ok().and_then(InputId::lane) {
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
    let out = crate::derive::derivatives::torque_tangent_lanes(
        dag,
        model,
        recursion,
        &LANE_GROUPS,
        &mut lane,
    )
    .map_err(|e| e.to_string())?;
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
        None => Ok((out, adj, constants)),
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ (row-major) by reverse mode one joint force at a time: row k is the
/// adjoint of the recursion seeded for τ_(k+1) alone.
fn one_output_adjoints(
    dag: &mut Dag,
    model: &dynamics_spec::Model,
    recursion: &crate::derive::dynamics::Recursion,
) -> Result<[Vec<NodeId>; 2], String> {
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
    for (k, row) in rows.iter().enumerate() {
        for (which, by) in out.iter_mut().enumerate() {
            by[6 * k..6 * k + 6].copy_from_slice(&row[which]);
        }
    }
    Ok(out)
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
    let (vectorised, adjoints, lane_constants) = vectorised_forms(&mut dag, model, &recursion)?;
    let whole = derived::torque_jacobians(&mut dag, &tau);
    let adjoint = one_output_adjoints(&mut dag, model, &recursion)?;
    let forms = vec![
        ("∂ of the Newton–Euler τ", whole),
        (TANGENTS_FORM, tangents),
        (ADJOINT_FORM, adjoint),
    ];
    Ok(Some(Physical {
        dag,
        bias,
        m,
        forms,
        vectorised,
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

/// The vector node and the lane of each entry of ∂τ/∂q and ∂τ/∂q̇ (row-major): entry
/// 6k + i is row k of the group holding q_(i+1) (or q̇_(i+1)), in that direction's lane.
fn vectorised_entries(groups: &[[NodeId; 6]]) -> ([Vec<NodeId>; 2], [Vec<u8>; 2]) {
    let mut nodes = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    let mut lanes = [vec![0u8; 36], vec![0u8; 36]];
    for (rows, group) in groups.iter().zip(&LANE_GROUPS) {
        for (l, &d) in (0u8..).zip(group) {
            let (which, i) = column(d);
            for (k, &row) in rows.iter().enumerate() {
                nodes[which][6 * k + i] = row;
                lanes[which][6 * k + i] = l;
            }
        }
    }
    (nodes, lanes)
}

/// The vector node and the lane of each entry of ∂τ/∂q and ∂τ/∂q̇ (row-major) from the
/// adjoint rows: entry 6k + i is derivative i of the group holding τ_(k+1), in its lane.
fn adjoint_entries(groups: &[[Vec<NodeId>; 2]]) -> ([Vec<NodeId>; 2], [Vec<u8>; 2]) {
    let mut nodes = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    let mut lanes = [vec![0u8; 36], vec![0u8; 36]];
    for (adj, group) in groups.iter().zip(&OUTPUT_GROUPS) {
        for (l, j) in (0u8..).zip(group) {
            let Some(j) = j else { continue };
            let k = usize::from(*j) - 1;
            for which in 0..2 {
                for i in 0..6 {
                    nodes[which][6 * k + i] = adj[which][i];
                    lanes[which][6 * k + i] = l;
                }
            }
        }
    }
    (nodes, lanes)
}

// Each of the twelve directions in exactly one lane of one group (checked when compiled).
const _: () = {
    let mut seen = [[false; 6]; 2];
    let mut g = 0;
    while g < LANE_GROUPS.len() {
        let mut l = 0;
        while l < 4 {
            let (which, i) = column(LANE_GROUPS[g][l]);
            assert!(!seen[which][i], "a direction in two lanes");
            seen[which][i] = true;
            l += 1;
        }
        g += 1;
    }
    let mut i = 0;
    while i < 6 {
        assert!(seen[0][i] && seen[1][i], "a direction in no lane");
        i += 1;
    }
};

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
const FORWARD_VECTORISED_FORM: &str =
    "tangents of the Newton–Euler recursion, four directions per SIMD register";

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

/// q̈ and its derivatives, and M⁻¹, with the physical parameters at run time, in one DAG:
/// the bias and M of [`Physical`], the unrolled LDLᵀ of M and its solve for q̈, the
/// tangents of ∂τ with that q̈ substituted for the input, each column solved with the same
/// factorisation, and M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹.
///
/// With `vectorised`, the one form is the vectorised tangents of ∂τ along [`LANE_GROUPS`],
/// each group's six rows solved at once in the four lanes. Not the adjoint of the
/// vectorised ∂τ: its lanes are rows, and a solve with M mixes rows. Seeding the adjoint
/// with the rows of −M⁻¹ instead (no solve; every body seeded in every lane) was measured:
/// 3880 operations against 3739 and slower (1077 against 1024 ns in a probe loop); one
/// direction at a time it costs 6754 against the 5439 of the solved adjoint.
fn forward_dynamics_derivatives(
    p: Physical,
    vectorised: bool,
) -> Result<Option<GeneratedFunction>, String> {
    let Physical {
        mut dag,
        bias,
        m,
        forms,
        vectorised: groups,
        adjoints: _,
        lane_constants,
    } = p;
    let (f, qdd) = ldlt::forward_dynamics(&mut dag, &m, &bias)?;
    let minv = ldlt::inverse(&mut dag, &f);
    let mut plans = Vec::new();
    let mut lanes = None;
    if vectorised {
        let roots: Vec<NodeId> = groups.iter().flatten().copied().collect();
        let at_qdd = at_computed_qdd(&mut dag, &roots, &qdd)?;
        // Each group's six rows −∂τ solved in one go: M x = −(∂τ along the four directions).
        let solved: Vec<[NodeId; 6]> = at_qdd
            .chunks(6)
            .map(|rows| {
                let b: [NodeId; 6] = std::array::from_fn(|k| dag.neg(rows[k]));
                ldlt::solve(&mut dag, &f, &b)
            })
            .collect();
        let (nodes, [by_q, by_qd]) = vectorised_entries(&solved);
        let scalar = |n: usize| vec![0u8; n];
        lanes = Some(crate::emit::Lanes {
            constants: lane_constants,
            of_roots: [scalar(6), by_q, by_qd, scalar(21), scalar(6)].concat(),
        });
        plans.push((FORWARD_VECTORISED_FORM, nodes));
    }
    // One force at a time: the recursion's adjoint, each column solved. The other forms of
    // ∂τ always cost more here (the tangents 6182 operations against 5439, ∂ of the
    // Newton–Euler τ node by node 6717) and are not solved, which keeps regeneration near
    // 3 s.
    let adjoint = forms
        .into_iter()
        .filter(|(f, _)| !vectorised && *f == ADJOINT_FORM);
    for (form, [by_q, by_qd]) in adjoint {
        // ∂τ at the computed q̈: the input q̈ replaced by its nodes.
        let roots: Vec<NodeId> = by_q.iter().chain(&by_qd).copied().collect();
        let at_qdd = at_computed_qdd(&mut dag, &roots, &qdd)?;
        // Column i of −M⁻¹ ∂τ/∂x solves M x = −(∂τ/∂x_i).
        let mut solved = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
        for (which, out) in solved.iter_mut().enumerate() {
            for i in 0..6 {
                let b: [NodeId; 6] =
                    std::array::from_fn(|k| dag.neg(at_qdd[36 * which + 6 * k + i]));
                let x = ldlt::solve(&mut dag, &f, &b);
                for k in 0..6 {
                    out[6 * k + i] = x[k];
                }
            }
        }
        plans.push((form, solved));
    }
    let (name, summary, uses) = if vectorised {
        (
            FORWARD_VECTORISED_NAME,
            "Forward dynamics q̈ and its derivatives ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹ with the physical parameters (geometry, masses, inertia tensors) at run time, by one unrolled LDLᵀ of M, four directions per SIMD register",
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
                " The bias from the model's Newton–Euler recursion at q̈ = 0, M from its composite-body".into(),
                " recursion, M = L D Lᵀ unrolled (no pivoting, one division per pivot); ∂τ/∂q and ∂τ/∂q̇".into(),
                " differentiated symbolically at that q̈, each column solved with the same factorisation,".into(),
                " and M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹. The results are valid only if every pivot `d` is positive; the caller".into(),
                " checks that. Branch-free and allocation-free; NaN or infinite inputs propagate.".into(),
            ];
        if vectorised {
            doc.extend([
                String::new(),
                " Vectorised: the tangents of ∂τ along the groups".into(),
                format!(" {} in the four lanes of [`crate::F64x4`],", lane_groups_text()),
                " and each group's columns solved at once; the rest is computed once, in every".into(),
                " lane. The same values as".into(),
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
                        .map(|(a, b)| format!("(M⁻¹){}{}: L⁻ᵀ D⁻¹ L⁻¹ of the composite-body M", a + 1, b + 1))
                        .collect(),
                },
                OutputValue {
                    field: "d".into(),
                    nodes: f.d.to_vec(),
                    doc: " The pivots D_1…D_6 of M = L D Lᵀ: all positive exactly when M is positive definite.".into(),
                    comments: (1..=6)
                        .map(|j| format!("pivot D_{j} of the LDLᵀ of the composite-body M"))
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
    /// [`vectorised_entries`] and [`adjoint_entries`] give them), each lane constant valued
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

    /// Each lane of the vectorised tangents is the tangent along that lane's direction, by
    /// exact value fingerprints (the integers modulo 2⁶¹ − 1, lane constants valued in the
    /// lane), entry by entry against the one-direction tangents; a wrong lane constant,
    /// lane or group fails.
    #[test]
    fn the_vectorised_tangents_are_the_one_direction_tangents_exactly() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let p = physical(&spec)
            .unwrap_or_else(|e| panic!("{e}"))
            .expect("the appendix has a model");
        let want = form_fingerprints(&p, 1, TANGENTS_FORM);
        let (got, of, lanes) = lane_fingerprints(&p, vectorised_entries(&p.vectorised));
        assert_eq!(got, want);
        // A lane read from its neighbour is told apart.
        let mut shifted = lanes.clone();
        shifted.of_roots[1] = (shifted.of_roots[1] + 1) % 4;
        assert_ne!(of(&shifted)[1], want[1]);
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

    /// The adjoint is the tangents exactly on models unlike the appendix's, where the
    /// structure of this robot hides terms: the root turned a quarter about x (so that
    /// gravity is no longer along joint 1's axis and ∂τ/∂q1 is not zero), and θ3 = q3 − 2 q2
    /// (a coefficient other than ±1).
    #[test]
    fn the_adjoints_are_the_tangents_exactly_on_other_models() {
        use dynamics_spec::{Axis, Joint, Rotation};
        let base = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        for variant in 0..2 {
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
