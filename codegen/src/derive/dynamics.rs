//! Inverse dynamics from the model: the Newton–Euler backward recursion over the bodies of
//! the forward recursion, τ in the model's joint coordinates and physical parameters.

use super::kinematics::{self, Kinematics};
use super::{DeriveError, Vec3};
use crate::dag::{Dag, NodeId};
use crate::lower::Lowerer;
use dynamics_spec::{InputId, InputKind, Joint, Model};
use std::collections::{BTreeMap, HashMap};

/// A v for a 3 × 3 matrix of nodes (an inertia tensor, or any matrix of the tangent
/// recursion).
pub(super) fn inertia_times(dag: &mut Dag, inertia: &[[NodeId; 3]; 3], v: Vec3) -> Vec3 {
    Vec3(std::array::from_fn(|r| {
        let terms: Vec<NodeId> = (0..3).map(|k| dag.mul(&[inertia[r][k], v.0[k]])).collect();
        dag.add(&terms)
    }))
}

/// The generalised forces: (joint index j, τ_j) for every joint position q_j that a joint
/// angle of the model uses, ascending in j.
#[derive(Clone, Debug)]
pub struct Torques {
    /// The forces conjugate to q_j.
    pub tau: Vec<(u8, NodeId)>,
}

/// The Newton–Euler recursion of the model, every quantity a node: the forward recursion,
/// the bodies' inertial parameters and the loads each body receives from its parent.
#[derive(Clone, Debug)]
pub struct Recursion {
    /// ω, ε and the accelerations of every body, with gravity as a base acceleration.
    pub kinematics: Kinematics,
    /// Per body: its mass.
    pub masses: Vec<NodeId>,
    /// Per body: its centre of mass in its own frame.
    pub coms: Vec<Vec3>,
    /// Per body: its inertia tensor about the centre of mass (symmetric).
    pub tensors: Vec<[[NodeId; 3]; 3]>,
    /// Per body: the force its parent exerts on it, in its own frame.
    pub force: Vec<Vec3>,
    /// Per body: the moment its parent exerts on it, about its own origin, in its own frame.
    pub moment: Vec<Vec3>,
}

/// The recursion for the motion (q, q̇, q̈) under the model's gravity.
///
/// Forward recursion with the base accelerated against gravity, then force and moment
/// balance of each body from the leaves in: f = m a_S + Σ children, n (about the frame's
/// origin) = I ε + ω × I ω + c × m a_S + Σ children (moved to this origin).
pub fn newton_euler(lowerer: &mut Lowerer<'_>, model: &Model) -> Result<Recursion, DeriveError> {
    let gravity: Vec<NodeId> = model.gravity.iter().map(|e| lowerer.expr(e, &[])).collect();
    let dag = &mut lowerer.dag;
    let base_acceleration = Vec3([
        dag.neg(gravity[0]),
        dag.neg(gravity[1]),
        dag.neg(gravity[2]),
    ]);
    let k: Kinematics = kinematics::derive(lowerer, model, base_acceleration)?;
    let n = model.bodies.len();
    let mut masses = Vec::with_capacity(n);
    let mut coms = Vec::with_capacity(n);
    let mut tensors = Vec::with_capacity(n);
    for body in &model.bodies {
        masses.push(lowerer.expr(&body.mass, &[]));
        coms.push(Vec3(std::array::from_fn(|i| {
            lowerer.expr(&body.com[i], &[])
        })));
        let m = body.inertia.matrix();
        let t: [[NodeId; 3]; 3] =
            std::array::from_fn(|r| std::array::from_fn(|c| lowerer.expr(m[r][c], &[])));
        tensors.push(t);
    }
    let dag = &mut lowerer.dag;
    let zero = Vec3::zero(dag);
    // Loads each body receives from its parent, about its own origin, in its own frame.
    let mut force = vec![zero; n];
    let mut moment = vec![zero; n];
    for i in (0..n).rev() {
        let b = &k.bodies[i];
        let f_in = b.a_com.scale(dag, masses[i]);
        let iw = inertia_times(dag, &tensors[i], b.omega);
        let ie = inertia_times(dag, &tensors[i], b.epsilon);
        let gyro = b.omega.cross(dag, iw);
        let lever = coms[i].cross(dag, f_in);
        force[i] = force[i].add(dag, f_in);
        moment[i] = Vec3::sum(dag, &[moment[i], ie, gyro, lever]);
        if let Some(p) = model.bodies[i].parent {
            let link = k.frames[i];
            let f = link.to_parent(dag, force[i]);
            let m = link.to_parent(dag, moment[i]);
            let r_f = link.origin.cross(dag, f);
            force[p] = force[p].add(dag, f);
            moment[p] = Vec3::sum(dag, &[moment[p], m, r_f]);
        }
    }
    Ok(Recursion {
        kinematics: k,
        masses,
        coms,
        tensors,
        force,
        moment,
    })
}

/// The generalised forces of the moments `moment` (per body, about its own origin, in its
/// own frame) that the joints transmit: the moment about a joint's axis is the force
/// conjugate to its joint angle θ; as θ = Σ k q_j, virtual work gives τ_q_j = Σ k · τ_θ.
pub fn joint_forces(dag: &mut Dag, model: &Model, moment: &[Vec3]) -> Torques {
    let mut tau: BTreeMap<u8, Vec<NodeId>> = BTreeMap::new();
    for (i, body) in model.bodies.iter().enumerate() {
        if let Joint::Revolute { axis, angle } = &body.joint {
            let t = moment[i].0[super::axis_index(*axis)];
            for &(j, coef) in &angle.terms {
                // Coefficients are whole numbers of at most 16 (checked with the model).
                let c = dag.constant(coef as f64);
                let term = dag.mul(&[c, t]);
                tau.entry(j).or_default().push(term);
            }
        }
    }
    let tau = tau
        .into_iter()
        .map(|(j, terms)| (j, dag.add(&terms)))
        .collect();
    Torques { tau }
}

/// τ = the forces the joints exert for the motion (q, q̇, q̈) under the model's gravity:
/// the joint forces of [`newton_euler`]'s moments.
pub fn inverse_dynamics(lowerer: &mut Lowerer<'_>, model: &Model) -> Result<Torques, DeriveError> {
    let r = newton_euler(lowerer, model)?;
    Ok(joint_forces(&mut lowerer.dag, model, &r.moment))
}

/// The j of every joint position q_j that a joint angle of the model uses, ascending.
pub fn joint_positions(model: &Model) -> Vec<u8> {
    let mut joints: Vec<u8> = model
        .bodies
        .iter()
        .filter_map(|b| match &b.joint {
            Joint::Revolute { angle, .. } => Some(angle.terms.iter().map(|&(j, _)| j)),
            Joint::Fixed => None,
        })
        .flatten()
        .collect();
    joints.sort_unstable();
    joints.dedup();
    joints
}

/// G = ∂V/∂q from the potential V = −Σ m g·p_S of the model's gravity, with the centres
/// of mass p_S from the forward kinematics (independent of the Newton–Euler recursions).
pub fn gravity_from_potential(
    lowerer: &mut Lowerer<'_>,
    model: &Model,
) -> Result<Torques, DeriveError> {
    let gravity: Vec<NodeId> = model.gravity.iter().map(|e| lowerer.expr(e, &[])).collect();
    let gravity = Vec3([gravity[0], gravity[1], gravity[2]]);
    let poses = kinematics::poses(lowerer, model)?;
    let mut terms = Vec::new();
    for (body, com) in model.bodies.iter().zip(&poses.com) {
        let m = lowerer.expr(&body.mass, &[]);
        let dag = &mut lowerer.dag;
        let g_p = gravity.dot(dag, *com);
        terms.push(dag.mul(&[m, g_p]));
    }
    let dag = &mut lowerer.dag;
    let minus_v = dag.add(&terms);
    let v = dag.neg(minus_v);
    let joints = joint_positions(model);
    let mut tau = Vec::with_capacity(joints.len());
    for j in joints {
        let q = InputId::of(InputKind::Q(j))
            .ok_or_else(|| DeriveError(format!("no position input for joint {j}")))?;
        let is_var = move |id: InputId| id == q;
        tau.push((j, dag.diff(v, j, &is_var, &mut HashMap::new())));
    }
    Ok(Torques { tau })
}

/// M(q): entry (r, s) is ∂τ_r/∂q̈_s, as τ is linear in q̈. Rows and columns follow
/// `torques.tau`.
pub fn mass_matrix(dag: &mut Dag, torques: &Torques) -> Result<Vec<Vec<NodeId>>, DeriveError> {
    let mut columns = Vec::new();
    for &(s, _) in &torques.tau {
        let qdd = InputId::of(InputKind::Qdd(s))
            .ok_or_else(|| DeriveError(format!("no acceleration input for joint {s}")))?;
        let is_var = move |id: InputId| id == qdd;
        let mut memo = HashMap::new();
        // The joint argument of `diff` is for sin/cos of q; no q̈ is inside a sine.
        let col: Vec<NodeId> = torques
            .tau
            .iter()
            .map(|&(_, t)| dag.diff(t, 0, &is_var, &mut memo))
            .collect();
        columns.push(col);
    }
    Ok((0..columns.len())
        .map(|r| columns.iter().map(|col| col[r]).collect())
        .collect())
}
