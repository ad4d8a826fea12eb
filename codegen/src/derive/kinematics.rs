//! The Newton–Euler forward recursion over the model's frame table, in DAG nodes: ω, ε,
//! the velocity and acceleration of every frame's origin and of every body's centre of
//! mass, each in the body's own frame; and the poses of the frames in base coordinates.

use super::{DeriveError, Vec3, axis_index};
use crate::dag::{Dag, NodeId};
use crate::lower::{Lowerer, joint_of};
use dynamics_spec::{Axis, Expr, InputId, InputKind, Joint, JointAngle, Model, Rotation};

/// The motion of one body, every vector in the body's own frame.
#[derive(Clone, Copy, Debug)]
pub struct BodyMotion {
    /// Angular velocity ω.
    pub omega: Vec3,
    /// Angular acceleration ε = ω̇.
    pub epsilon: Vec3,
    /// Linear velocity of the frame's origin.
    pub v_origin: Vec3,
    /// Linear acceleration of the frame's origin.
    pub a_origin: Vec3,
    /// Linear velocity of the centre of mass.
    pub v_com: Vec3,
    /// Linear acceleration of the centre of mass.
    pub a_com: Vec3,
}

/// How a body's frame sits in its parent's at the current q: `rotation · R_axis(θ)`.
#[derive(Clone, Copy, Debug)]
pub struct FrameLink {
    /// The constant rotation of the table.
    pub rotation: Rotation,
    /// The joint's axis and (sin θ, cos θ); `None` for a fixed body.
    pub joint: Option<(Axis, NodeId, NodeId)>,
    /// The frame's origin in parent coordinates.
    pub origin: Vec3,
}

impl FrameLink {
    /// A parent vector in this frame's coordinates: R_axis(θ)ᵀ · rotationᵀ · v.
    pub fn to_child(&self, dag: &mut Dag, v: Vec3) -> Vec3 {
        let u = v.rotate_back(dag, self.rotation);
        match self.joint {
            None => u,
            Some((axis, s, c)) => rotate_about_back(dag, axis, s, c, u),
        }
    }

    /// A vector of this frame in parent coordinates: rotation · R_axis(θ) · v.
    pub fn to_parent(&self, dag: &mut Dag, v: Vec3) -> Vec3 {
        let u = self.turned(dag, v);
        u.rotate(dag, self.rotation)
    }

    /// R_axis(θ) · v, the first step of [`FrameLink::to_parent`] (v itself for a fixed body).
    pub fn turned(&self, dag: &mut Dag, v: Vec3) -> Vec3 {
        match self.joint {
            None => v,
            Some((axis, s, c)) => {
                let ns = dag.neg(s);
                rotate_about_back(dag, axis, ns, c, v)
            }
        }
    }
}

/// R_axis(θ)ᵀ v from sin θ and cos θ (R_axis(−θ) v when called with −sin θ).
fn rotate_about_back(dag: &mut Dag, axis: Axis, s: NodeId, c: NodeId, v: Vec3) -> Vec3 {
    let k = axis_index(axis);
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let mut out = v.0;
    let ci = dag.mul(&[c, v.0[i]]);
    let sj = dag.mul(&[s, v.0[j]]);
    out[i] = dag.add(&[ci, sj]);
    let cj = dag.mul(&[c, v.0[j]]);
    let si = dag.mul(&[s, v.0[i]]);
    out[j] = dag.sub(cj, si);
    Vec3(out)
}

/// The result of the recursion: per body (in the model's order) its frame and motion.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Where each frame sits in its parent.
    pub frames: Vec<FrameLink>,
    /// The motion of each body.
    pub bodies: Vec<BodyMotion>,
}

fn input(dag: &mut Dag, kind: InputKind) -> Result<NodeId, DeriveError> {
    InputId::of(kind)
        .map(|id| dag.input(id))
        .ok_or_else(|| DeriveError(format!("no input symbol for {kind:?}")))
}

/// Σ k · x_j over the joint angle's terms, with x_j the input of `kind(j)`.
pub fn combination(
    dag: &mut Dag,
    angle: &JointAngle,
    kind: fn(u8) -> InputKind,
) -> Result<NodeId, DeriveError> {
    let mut terms = Vec::new();
    for &(j, k) in &angle.terms {
        let x = input(dag, kind(j))?;
        // Coefficients are whole numbers of at most 16 (checked with the model).
        let k = dag.constant(k as f64);
        terms.push(dag.mul(&[k, x]));
    }
    Ok(dag.add(&terms))
}

/// (sin θ, cos θ) of θ = Σ k q_j + offset: the q part expands into sin q_j, cos q_j leaves,
/// and the offset, a multiple of 90° (the model checks it), is applied exactly: a quarter
/// turn swaps sine and cosine.
pub fn sin_cos(dag: &mut Dag, angle: &JointAngle) -> Result<(NodeId, NodeId), DeriveError> {
    let arg = combination(dag, angle, InputKind::Q)?;
    let s = dag.trig(arg, true, &joint_of);
    let c = dag.trig(arg, false, &joint_of);
    let off = angle.offset_deg;
    if !(off.is_finite() && off % 90.0 == 0.0) {
        return Err(DeriveError(format!(
            "joint offset {off}° is not a multiple of 90°: its sine and cosine would not be exact"
        )));
    }
    let (ns, nc) = (dag.neg(s), dag.neg(c));
    // The check above makes the quarter-turn count exact.
    Ok(match (off / 90.0).rem_euclid(4.0) as u8 {
        0 => (s, c),
        1 => (c, ns),
        2 => (ns, nc),
        _ => (nc, s),
    })
}

fn vector(lowerer: &mut Lowerer<'_>, e: &[Expr; 3]) -> Vec3 {
    Vec3(std::array::from_fn(|i| lowerer.expr(&e[i], &[])))
}

/// The forward recursion from the base outwards. `base_acceleration` is the linear
/// acceleration of the base origin in base coordinates: zero for kinematics, minus
/// gravity for inverse dynamics (gravity as a fictitious upward acceleration).
pub fn derive(
    lowerer: &mut Lowerer<'_>,
    model: &Model,
    base_acceleration: Vec3,
) -> Result<Kinematics, DeriveError> {
    let zero = Vec3::zero(&mut lowerer.dag);
    let base = BodyMotion {
        omega: zero,
        epsilon: zero,
        v_origin: zero,
        a_origin: base_acceleration,
        v_com: zero,
        a_com: base_acceleration,
    };
    let mut frames = Vec::with_capacity(model.bodies.len());
    let mut bodies: Vec<BodyMotion> = Vec::with_capacity(model.bodies.len());
    for (index, body) in model.bodies.iter().enumerate() {
        let parent = match body.parent {
            None => base,
            Some(p) if p < index => bodies[p],
            Some(p) => {
                return Err(DeriveError(format!(
                    "body `{}` comes before its parent (index {p}): the model is not in parent-before-child order",
                    body.name
                )));
            }
        };
        let origin = vector(lowerer, &body.origin);
        let com = vector(lowerer, &body.com);
        let dag = &mut lowerer.dag;
        let (joint, spin, spin_rate) = match &body.joint {
            Joint::Fixed => (None, zero, zero),
            Joint::Revolute { axis, angle } => {
                let (s, c) = sin_cos(dag, angle)?;
                let rate = combination(dag, angle, InputKind::Qd)?;
                let accel = combination(dag, angle, InputKind::Qdd)?;
                let spin = Vec3::along(dag, *axis, rate);
                let spin_rate = Vec3::along(dag, *axis, accel);
                (Some((*axis, s, c)), spin, spin_rate)
            }
        };
        let link = FrameLink {
            rotation: body.rotation,
            joint,
            origin,
        };
        // The origin is fixed in the parent: rigid transport there, then into this frame.
        let w = parent.omega;
        let w_r = w.cross(dag, origin);
        let v_o = parent.v_origin.add(dag, w_r);
        let v_o = link.to_child(dag, v_o);
        let e_r = parent.epsilon.cross(dag, origin);
        let w_w_r = w.cross(dag, w_r);
        let a_o = Vec3::sum(dag, &[parent.a_origin, e_r, w_w_r]);
        let a_o = link.to_child(dag, a_o);
        // The joint adds a spin about its axis; ω_parent × spin is the turning axis's rate.
        let w_par = link.to_child(dag, w);
        let omega = w_par.add(dag, spin);
        let e_par = link.to_child(dag, parent.epsilon);
        let coriolis = w_par.cross(dag, spin);
        let epsilon = Vec3::sum(dag, &[e_par, coriolis, spin_rate]);
        let w_c = omega.cross(dag, com);
        let v_com = v_o.add(dag, w_c);
        let e_c = epsilon.cross(dag, com);
        let w_w_c = omega.cross(dag, w_c);
        let a_com = Vec3::sum(dag, &[a_o, e_c, w_w_c]);
        frames.push(link);
        bodies.push(BodyMotion {
            omega,
            epsilon,
            v_origin: v_o,
            a_origin: a_o,
            v_com,
            a_com,
        });
    }
    Ok(Kinematics { frames, bodies })
}

/// The model's kinematics without gravity: the quantities of the appendix's Part A.
pub fn link_kinematics(
    lowerer: &mut Lowerer<'_>,
    model: &Model,
) -> Result<Kinematics, DeriveError> {
    let zero = Vec3::zero(&mut lowerer.dag);
    derive(lowerer, model, zero)
}

/// Where each body's frame and centre of mass are in base coordinates at q.
#[derive(Clone, Debug)]
pub struct Poses {
    /// Per body: the frame's axes in base coordinates (column k is axis k).
    pub rotation: Vec<[Vec3; 3]>,
    /// Per body: the frame's origin in base coordinates.
    pub origin: Vec<Vec3>,
    /// Per body: the centre of mass in base coordinates.
    pub com: Vec<Vec3>,
}

/// Forward kinematics over the frame table: the pose of every frame in base coordinates.
pub fn poses(lowerer: &mut Lowerer<'_>, model: &Model) -> Result<Poses, DeriveError> {
    let mut out = Poses {
        rotation: Vec::new(),
        origin: Vec::new(),
        com: Vec::new(),
    };
    for (index, body) in model.bodies.iter().enumerate() {
        let origin = vector(lowerer, &body.origin);
        let com = vector(lowerer, &body.com);
        let dag = &mut lowerer.dag;
        let joint = match &body.joint {
            Joint::Fixed => None,
            Joint::Revolute { axis, angle } => {
                let (s, c) = sin_cos(dag, angle)?;
                Some((*axis, s, c))
            }
        };
        let link = FrameLink {
            rotation: body.rotation,
            joint,
            origin,
        };
        let (parent_axes, parent_origin) = match body.parent {
            None => {
                let (zero, one) = (dag.constant(0.0), dag.constant(1.0));
                let e = |k: usize| {
                    let mut v = [zero; 3];
                    v[k] = one;
                    Vec3(v)
                };
                ([e(0), e(1), e(2)], Vec3([zero; 3]))
            }
            Some(p) if p < index => (out.rotation[p], out.origin[p]),
            Some(p) => {
                return Err(DeriveError(format!(
                    "body `{}` comes before its parent (index {p})",
                    body.name
                )));
            }
        };
        // A vector of the parent frame in base coordinates: Σ v_k · axis_k.
        let to_base = |dag: &mut Dag, v: Vec3| {
            let parts: Vec<Vec3> = (0..3).map(|k| parent_axes[k].scale(dag, v.0[k])).collect();
            Vec3::sum(dag, &parts)
        };
        let o = to_base(dag, origin);
        let o = parent_origin.add(dag, o);
        let axes: [Vec3; 3] = std::array::from_fn(|k| {
            let mut e = [dag.constant(0.0); 3];
            e[k] = dag.constant(1.0);
            let in_parent = link.to_parent(dag, Vec3(e));
            to_base(dag, in_parent)
        });
        let c = {
            let parts: Vec<Vec3> = (0..3).map(|k| axes[k].scale(dag, com.0[k])).collect();
            let r = Vec3::sum(dag, &parts);
            o.add(dag, r)
        };
        out.rotation.push(axes);
        out.origin.push(o);
        out.com.push(c);
    }
    Ok(out)
}
