//! M(q) by the composite-rigid-body recursion over the model's table, in DAG nodes and
//! physical parameters: each body's spatial inertia about its own origin, the composite
//! inertias of the subtrees from the leaves in, and each joint's column as the force its
//! unit motion needs, carried to the joints nearer the base.
//!
//! Every quantity stays in the frame where it is simplest: a body's inertia in its own
//! frame (where it is constant), a subtree's in the frame of its root, so that a rotation
//! about the joint axis and the table's exact 90° rotations (signed permutations, no
//! arithmetic) are the only rotations, and the zero entries of the table's offsets and
//! centres of mass vanish in the DAG.

use super::kinematics::{FrameLink, sin_cos};
use super::{DeriveError, Vec3, axis_index};
use crate::dag::{Dag, NodeId};
use crate::lower::Lowerer;
use dynamics_spec::{Joint, Model, Rotation};
use std::collections::BTreeMap;

/// A rigid body's (or a subtree's) inertia about a frame's origin, in that frame.
#[derive(Clone, Copy, Debug)]
struct SpatialInertia {
    /// Mass m.
    mass: NodeId,
    /// First moment of mass h = m·c about the origin.
    first_moment: Vec3,
    /// Inertia tensor about the origin (symmetric; `[r][c]` and `[c][r]` are one node).
    tensor: [[NodeId; 3]; 3],
}

impl SpatialInertia {
    fn add(&self, dag: &mut Dag, o: &SpatialInertia) -> SpatialInertia {
        let mass = dag.add(&[self.mass, o.mass]);
        let first_moment = self.first_moment.add(dag, o.first_moment);
        let tensor = symmetric(|r, c| dag.add(&[self.tensor[r][c], o.tensor[r][c]]));
        SpatialInertia {
            mass,
            first_moment,
            tensor,
        }
    }
}

/// A symmetric 3×3 matrix from its upper triangle (`f(r, c)` with r ≤ c, each once).
fn symmetric(mut f: impl FnMut(usize, usize) -> NodeId) -> [[NodeId; 3]; 3] {
    let mut upper = BTreeMap::new();
    for r in 0..3 {
        for c in r..3 {
            upper.insert((r, c), f(r, c));
        }
    }
    std::array::from_fn(|r| std::array::from_fn(|c| upper[&(r.min(c), r.max(c))]))
}

/// The body's spatial inertia about its frame's origin from its mass, centre of mass c
/// and tensor about the centre of mass: h = m c, I_O = I_C + m (|c|² 1 − c cᵀ).
fn body_inertia(lowerer: &mut Lowerer<'_>, body: &dynamics_spec::Body) -> SpatialInertia {
    let mass = lowerer.expr(&body.mass, &[]);
    let com: [NodeId; 3] = std::array::from_fn(|i| lowerer.expr(&body.com[i], &[]));
    let m = body.inertia.matrix();
    let about_com: [[NodeId; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|c| lowerer.expr(m[r][c], &[])));
    let dag = &mut lowerer.dag;
    let first_moment = Vec3(com).scale(dag, mass);
    let tensor = symmetric(|r, c| {
        let shift = if r == c {
            let (a, b) = ((r + 1) % 3, (r + 2) % 3);
            let a2 = dag.mul(&[com[a], com[a]]);
            let b2 = dag.mul(&[com[b], com[b]]);
            dag.add(&[a2, b2])
        } else {
            let p = dag.mul(&[com[r], com[c]]);
            dag.neg(p)
        };
        let shift = dag.mul(&[mass, shift]);
        dag.add(&[about_com[r][c], shift])
    });
    SpatialInertia {
        mass,
        first_moment,
        tensor,
    }
}

/// R I Rᵀ for R the rotation by θ about axis k (i, j, k cyclic), from s = sin θ and
/// c = cos θ: I'_ii = c² I_ii − 2 s c I_ij + s² I_jj, I'_jj = s² I_ii + 2 s c I_ij + c² I_jj,
/// I'_ij = s c (I_ii − I_jj) + (c² − s²) I_ij, I'_ik = c I_ik − s I_jk,
/// I'_jk = s I_ik + c I_jk, I'_kk = I_kk. No 1 − c² appears. (Writing I'_jj as the trace
/// minus I'_ii, or I'_ii with D = I_ii − I_jj, emits more: the canonical sums flatten them
/// into their users and lose the sharing; 634 and 551 operations against 517.)
fn rotate_tensor_about(
    dag: &mut Dag,
    k: usize,
    s: NodeId,
    c: NodeId,
    t: &[[NodeId; 3]; 3],
) -> [[NodeId; 3]; 3] {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let s2 = dag.mul(&[s, s]);
    let sc = dag.mul(&[s, c]);
    let c2 = dag.mul(&[c, c]);
    let two = dag.constant(2.0);
    let m2 = dag.constant(-2.0);
    let ii = {
        let a = dag.mul(&[c2, t[i][i]]);
        let b = dag.mul(&[m2, sc, t[i][j]]);
        let d = dag.mul(&[s2, t[j][j]]);
        dag.add(&[a, b, d])
    };
    let jj = {
        let a = dag.mul(&[s2, t[i][i]]);
        let b = dag.mul(&[two, sc, t[i][j]]);
        let d = dag.mul(&[c2, t[j][j]]);
        dag.add(&[a, b, d])
    };
    let ij = {
        let d = dag.sub(t[i][i], t[j][j]);
        let cos2 = dag.sub(c2, s2);
        let a = dag.mul(&[sc, d]);
        let b = dag.mul(&[cos2, t[i][j]]);
        dag.add(&[a, b])
    };
    let ik = {
        let a = dag.mul(&[c, t[i][k]]);
        let b = dag.mul(&[s, t[j][k]]);
        dag.sub(a, b)
    };
    let jk = {
        let a = dag.mul(&[s, t[i][k]]);
        let b = dag.mul(&[c, t[j][k]]);
        dag.add(&[a, b])
    };
    let mut out = *t;
    for (r, col, v) in [(i, i, ii), (j, j, jj), (i, j, ij), (i, k, ik), (j, k, jk)] {
        out[r][col] = v;
        out[col][r] = v;
    }
    out[k][k] = t[k][k];
    out
}

/// R I Rᵀ for an exact rotation R (entries −1, 0, 1): a signed permutation of entries.
fn rotate_tensor_exact(dag: &mut Dag, r: Rotation, t: &[[NodeId; 3]; 3]) -> [[NodeId; 3]; 3] {
    let r = r.0;
    symmetric(|a, b| {
        let mut terms = Vec::new();
        for (k, row) in t.iter().enumerate() {
            for (l, &x) in row.iter().enumerate() {
                let w = r[a][k] * r[b][l];
                if w != 0 {
                    let w = dag.constant(f64::from(w));
                    terms.push(dag.mul(&[w, x]));
                }
            }
        }
        dag.add(&terms)
    })
}

/// A spatial inertia of a child frame in its parent's frame and about the parent's
/// origin: rotated (joint, then the table's rotation) and shifted by the child's origin r,
/// h' = E h + m r and I' = E I Eᵀ + (r·(u + h')) 1 − r h'ᵀ − u rᵀ with u = E h (the
/// parallel-axis rule for a tensor about a point that is not the centre of mass).
fn to_parent(dag: &mut Dag, link: &FrameLink, x: &SpatialInertia) -> SpatialInertia {
    let mut tensor = x.tensor;
    if let Some((axis, s, c)) = link.joint {
        tensor = rotate_tensor_about(dag, axis_index(axis), s, c, &tensor);
    }
    let tensor = rotate_tensor_exact(dag, link.rotation, &tensor);
    let u = link.to_parent(dag, x.first_moment);
    let r = link.origin;
    let m_r = r.scale(dag, x.mass);
    let h = u.add(dag, m_r);
    let u_plus_h = u.add(dag, h);
    let trace_shift = r.dot(dag, u_plus_h);
    let tensor = symmetric(|a, b| {
        let mut terms = vec![tensor[a][b]];
        if a == b {
            terms.push(trace_shift);
        }
        let p = dag.mul(&[r.0[a], h.0[b]]);
        let q = dag.mul(&[u.0[a], r.0[b]]);
        terms.push(dag.neg(p));
        terms.push(dag.neg(q));
        dag.add(&terms)
    });
    SpatialInertia {
        mass: x.mass,
        first_moment: h,
        tensor,
    }
}

/// M(q) of the model by the composite-rigid-body recursion: rows and columns are the
/// joint positions the joint angles use, ascending (as [`super::dynamics::Torques`]).
///
/// For a revolute joint of body i about axis k (through its origin, in its own frame) and
/// the composite inertia of the subtree of i, a unit rate of the joint needs the momentum
/// L = I_O e_k (about the origin), p = e_k × h; carried to every ancestor j (p' = E p,
/// L' = E L + r × p'), its component about j's axis is `M_θ[j][i]`. The joint angles θ are
/// integer combinations θ = T q, so M_q = Tᵀ M_θ T (virtual work: the parallelogram's
/// q3 − q2).
pub fn mass_matrix(
    lowerer: &mut Lowerer<'_>,
    model: &Model,
) -> Result<Vec<Vec<NodeId>>, DeriveError> {
    let n = model.bodies.len();
    let mut links = Vec::with_capacity(n);
    let mut composite = Vec::with_capacity(n);
    for (index, body) in model.bodies.iter().enumerate() {
        if body.parent.is_some_and(|p| p >= index) {
            return Err(DeriveError(format!(
                "body `{}` comes before its parent: the model is not in parent-before-child order",
                body.name
            )));
        }
        let origin = Vec3(std::array::from_fn(|i| lowerer.expr(&body.origin[i], &[])));
        let joint = match &body.joint {
            Joint::Fixed => None,
            Joint::Revolute { axis, angle } => {
                let (s, c) = sin_cos(&mut lowerer.dag, angle)?;
                Some((*axis, s, c))
            }
        };
        links.push(FrameLink {
            rotation: body.rotation,
            joint,
            origin,
        });
        composite.push(body_inertia(lowerer, body));
    }
    let dag = &mut lowerer.dag;
    // Children have larger indices: from the last body in, each subtree is complete when
    // it is added to its parent's.
    for i in (0..n).rev() {
        if let Some(p) = model.bodies[i].parent {
            let moved = to_parent(dag, &links[i], &composite[i]);
            composite[p] = composite[p].add(dag, &moved);
        }
    }
    // M_θ[(j, i)] for j = i or an ancestor of i, by body index.
    let mut m_theta: BTreeMap<(usize, usize), NodeId> = BTreeMap::new();
    for (i, x) in composite.iter().enumerate() {
        let Joint::Revolute { axis, .. } = &model.bodies[i].joint else {
            continue;
        };
        let k = axis_index(*axis);
        let mut momentum = Vec3(std::array::from_fn(|r| x.tensor[r][k]));
        let one = dag.constant(1.0);
        let e_k = Vec3::along(dag, *axis, one);
        let mut linear = e_k.cross(dag, x.first_moment);
        let mut body = i;
        loop {
            if let Joint::Revolute { axis, .. } = &model.bodies[body].joint {
                m_theta.insert((body, i), momentum.0[axis_index(*axis)]);
            }
            let Some(parent) = model.bodies[body].parent else {
                break;
            };
            let link = &links[body];
            let p = link.to_parent(dag, linear);
            let l = link.to_parent(dag, momentum);
            let r_p = link.origin.cross(dag, p);
            momentum = l.add(dag, r_p);
            linear = p;
            body = parent;
        }
    }
    // θ_i = Σ_a T[i][a] q_a; M_q[a][b] = Σ_{i,j} T[i][a] T[j][b] M_θ[i][j].
    let mut joints: Vec<u8> = Vec::new();
    let mut coefficients: Vec<Vec<(u8, i64)>> = vec![Vec::new(); n];
    for (i, body) in model.bodies.iter().enumerate() {
        if let Joint::Revolute { angle, .. } = &body.joint {
            coefficients[i] = angle.terms.clone();
            joints.extend(angle.terms.iter().map(|&(j, _)| j));
        }
    }
    joints.sort_unstable();
    joints.dedup();
    let position = |j: u8| joints.iter().position(|&x| x == j).unwrap_or(0);
    let mut terms: Vec<Vec<Vec<NodeId>>> = vec![vec![Vec::new(); joints.len()]; joints.len()];
    for (&(j, i), &value) in &m_theta {
        // Both (j, i) and (i, j): M_θ is symmetric and only the ancestor pair was built.
        let pairs: &[(usize, usize)] = if i == j { &[(i, i)] } else { &[(j, i), (i, j)] };
        for &(r, s) in pairs {
            for &(qa, ka) in &coefficients[r] {
                for &(qb, kb) in &coefficients[s] {
                    // Coefficients are whole numbers of at most 16 (checked with the model).
                    let w = dag.constant((ka * kb) as f64);
                    let t = dag.mul(&[w, value]);
                    terms[position(qa)][position(qb)].push(t);
                }
            }
        }
    }
    Ok(terms
        .into_iter()
        .map(|row| row.into_iter().map(|t| dag.add(&t)).collect())
        .collect())
}
