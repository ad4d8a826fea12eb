//! The derivatives of the dynamics with the physical parameters at run time (geometry,
//! masses, inertia tensors, g0), from the model's Newton–Euler recursion and composite-body
//! M unrolled into one DAG:
//!
//! - `inverse_dynamics_derivatives_physical`: ∂τ/∂q and ∂τ/∂q̇;
//! - `forward_dynamics_derivatives_physical`: q̈ = M⁻¹(τ − bias) by the unrolled LDLᵀ of M,
//!   then ∂τ at that q̈, ∂q̈/∂q = −M⁻¹ ∂τ/∂q and ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇ by the same
//!   factorisation's solves, and ∂q̈/∂τ = M⁻¹ from it, in one function.
//!
//! Each has two forms, costed and chosen by [`crate::candidates::cheapest`] like the other
//! derived functions: ∂ of the Newton–Euler τ node by node (`Dag::diff`), and the tangents
//! of the recursion itself ([`crate::derive::derivatives`]: forward mode along each q_j and
//! q̇_j, the joint rotations differentiated as cross products with their axes, which cost
//! no multiplication). A third form, ∂(M q̈)/∂q from the composite-body M plus ∂ of the
//! bias, was always the most expensive (6261 and 7394 operations against 4924 and 6717
//! for ∂ of τ) and is no longer built. q̈ is an input of both forms; forward dynamics then
//! substitutes its own q̈ nodes for that input, so that ∂τ/∂q holds q̈ fixed.

use crate::candidates::{self, Form};
use crate::dag::{Dag, NodeId};
use crate::emit::{FunctionPlan, OutputValue, Param};
use crate::stats::OpCount;
use crate::{FunctionStats, GeneratedFunction, derived, finish_emitted, ldlt};
use dynamics_spec::{InputKind, Spec};

/// The model's bias and M in one DAG, with both forms of ∂τ.
#[derive(Clone)]
struct Physical {
    dag: Dag,
    /// τ at q̈ = 0.
    bias: [NodeId; 6],
    /// M of the composite-body recursion, symmetric.
    m: [[NodeId; 6]; 6],
    /// The two forms of (∂τ/∂q, ∂τ/∂q̇), row-major, with their names.
    forms: Vec<(&'static str, [Vec<NodeId>; 2])>,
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
    let whole = derived::torque_jacobians(&mut dag, &tau);
    let forms = vec![
        ("∂ of the Newton–Euler τ", whole),
        ("tangents of the Newton–Euler recursion", tangents),
    ];
    Ok(Some(Physical {
        dag,
        bias,
        m,
        forms,
    }))
}

/// The work of [`finish`] that does not depend on the other functions, so that it can run
/// beside them: both forms of ∂τ optimised, and the forward-dynamics derivatives generated.
pub(crate) struct Prepared {
    /// ∂τ in its cheapest derived form.
    inverse: Result<Option<candidates::DerivedForm>, String>,
    forward: Result<Option<GeneratedFunction>, String>,
}

/// Both functions' derivation and optimisation, in two threads; `None` when the spec has no
/// model.
pub(crate) fn prepare(spec: &Spec) -> Result<Option<Prepared>, String> {
    let Some(p) = physical(spec)? else {
        return Ok(None);
    };
    let (inverse, forward) = std::thread::scope(|s| {
        let copy = p.clone();
        let f = crate::spawn(s, move || forward_dynamics_derivatives(copy));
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
        // A generator thread only panics on a bug in codegen; surface it as an error.
        let f = f
            .join()
            .unwrap_or_else(|_| Err("a code generation thread panicked".to_string()));
        (i, f)
    });
    Ok(Some(Prepared { inverse, forward }))
}

/// Both functions: ∂τ (chosen against the composition of the base-parameter
/// `inverse_dynamics_derivatives` and the parameter maps of `others`) and the
/// forward-dynamics derivatives.
pub(crate) fn finish(
    prepared: Prepared,
    others: &[FunctionStats],
) -> Result<Vec<GeneratedFunction>, String> {
    let inverse = inverse_dynamics_derivatives(prepared.inverse?, others)?;
    Ok([inverse, prepared.forward?].into_iter().flatten().collect())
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

/// q̈ and its derivatives, and M⁻¹, with the physical parameters at run time, in one DAG:
/// the bias and M of [`Physical`], the unrolled LDLᵀ of M and its solve for q̈, the two
/// forms of ∂τ with that q̈ substituted for the input, each column solved with the same
/// factorisation, and M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹. The cheaper form is emitted.
fn forward_dynamics_derivatives(p: Physical) -> Result<Option<GeneratedFunction>, String> {
    let Physical {
        mut dag,
        bias,
        m,
        forms,
        ..
    } = p;
    let (f, qdd) = ldlt::forward_dynamics(&mut dag, &m, &bias)?;
    let minv = ldlt::inverse(&mut dag, &f);
    let mut plans = Vec::new();
    for (form, [by_q, by_qd]) in forms {
        // ∂τ at the computed q̈: the input q̈ replaced by its nodes.
        let roots: Vec<NodeId> = by_q.iter().chain(&by_qd).copied().collect();
        let src = dag.clone();
        let at_qdd = crate::specialise::rebuild(&src, &mut dag, &roots, false, &mut |d, i| {
            Ok(match i.kind() {
                InputKind::Qdd(k) => qdd[usize::from(k) - 1],
                _ => d.input(i),
            })
        })?;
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
    let name = "forward_dynamics_derivatives_physical";
    let summary = "Forward dynamics q̈ and its derivatives ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹ with the physical parameters (geometry, masses, inertia tensors) at run time, by one unrolled LDLᵀ of M";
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
        FunctionPlan {
            name: name.into(),
            doc: vec![
                " q̈ = M⁻¹(τ − C q̇ − G) and its derivatives from the geometry, the masses and the inertia".into(),
                " tensors about the centres of mass, for gravity g0 along base −z.".into(),
                String::new(),
                " The bias from the model's Newton–Euler recursion at q̈ = 0, M from its composite-body".into(),
                " recursion, M = L D Lᵀ unrolled (no pivoting, one division per pivot); ∂τ/∂q and ∂τ/∂q̇".into(),
                " differentiated symbolically at that q̈, each column solved with the same factorisation,".into(),
                " and M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹. The results are valid only if every pivot `d` is positive; the caller".into(),
                " checks that. Branch-free and allocation-free; NaN or infinite inputs propagate.".into(),
            ],
            params: [vec![Param::Q, Param::Qd, Param::Tau], PHYSICAL_PARAMS.to_vec()].concat(),
            output_struct: "ForwardDynamicsDerivativesPhysical".into(),
            struct_doc: vec![
                " Outputs of [`forward_dynamics_derivatives_physical`]: q̈, ∂q̈/∂q and ∂q̈/∂q̇ (row-major),"
                    .into(),
                " the upper triangle of M⁻¹ = ∂q̈/∂τ and the pivots of M.".into(),
            ],
            define_struct: true,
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
        USES,
        &dag,
        &plan,
        OpCount::default(),
        emitted,
        proc_macro2::TokenStream::new(),
    )?;
    f.stats.candidates = listed;
    f.canonical = Some(
        crate::specialise::Canonical::boxed(&dag, &plan, USES, summary, false)
            .with_optimised(optimised),
    );
    Ok(Some(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_spec::InputId;

    /// The two forms of ∂τ are one function: at seeded points of the appendix's model they
    /// agree, and the bias is τ at q̈ = 0 (τ − bias = M q̈ with the composite-body M).
    #[test]
    fn the_two_forms_and_the_bias_agree() {
        let spec = dynamics_spec::load_appendix().unwrap_or_else(|d| panic!("{d}"));
        let p = physical(&spec)
            .unwrap_or_else(|e| panic!("{e}"))
            .expect("the appendix has a model");
        assert_eq!(p.forms.len(), 2, "two forms");
        let model = spec.model.as_ref().expect("the appendix has a model");
        let md = candidates::model_dynamics(&spec, model).unwrap_or_else(|e| panic!("{e}"));
        let (a, b) = (&p.forms[0].1, &p.forms[1].1);
        for seed in 0..20u64 {
            let value = |id: InputId| {
                let h = (u64::from(id.0) + 1)
                    .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    .wrapping_add(seed.wrapping_mul(0xBF58_476D_1CE4_E5B9));
                let h = (h ^ (h >> 29)).wrapping_mul(0x94D0_49BB_1331_11EB);
                0.2 + 1.3 * ((h >> 11) as f64 / (1u64 << 53) as f64)
            };
            let roots: Vec<NodeId> = a[0]
                .iter()
                .chain(&a[1])
                .chain(&b[0])
                .chain(&b[1])
                .copied()
                .collect();
            let v = p.dag.eval(&roots, &value);
            let scale = v.iter().fold(0.0f64, |s, x| s.max(x.abs()));
            for e in 0..72 {
                assert!(
                    (v[e] - v[72 + e]).abs() <= 1e-12 * scale,
                    "entry {e}: {} vs {}",
                    v[e],
                    v[72 + e]
                );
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
