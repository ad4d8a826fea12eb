//! ∂τ/∂q and ∂τ/∂q̇ of the Newton–Euler recursion, differentiated at the level of the
//! recursion: forward mode, one direction (a q_j or a q̇_j) at a time, a tangent beside
//! every vector of [`super::dynamics::newton_euler`], by the product rule.
//!
//! What makes this cheaper than differentiating the unrolled DAG node by node is the rule
//! for the joint rotations. A vector carried into a child frame, u = R_axis(θ)ᵀ w, has
//! ∂u/∂θ = u × e (e the joint's unit axis), and one carried into the parent,
//! rotation · R_axis(θ) · v, has rotation · (e × R_axis(θ) v): a cross product with a unit
//! axis of a vector the recursion has already computed, so a permutation and a sign, no
//! multiplication. Node-wise differentiation sees only c·x + s·y and makes −s·x + c·y of it,
//! new products that common-subexpression elimination cannot recognise as a component it
//! already has. The joint angle's coefficients (θ = Σ k q_j) give ∂θ/∂q_j = k, so the
//! parallelogram's θ3 = q3 − q2 needs nothing of its own.
//!
//! Tangents that are zero are `None` and cost nothing: a direction q_j moves only the
//! bodies whose joint angles use q_j and those after them, and its forces reach the base.
//!
//! Reverse mode ([`torque_adjoint_lanes`]) runs the transposed steps: the adjoint of one
//! joint force τ_j (or of four, one per SIMD lane) starts at its joint's axis, goes out
//! through the force balance of the bodies after it and back in through every body's
//! motion, and yields its whole row of ∂τ/∂q and ∂τ/∂q̇ at once: six sweeps for the twelve
//! columns of forward mode, and the force balance of an outer joint's sweep is short.

use super::dynamics::{Recursion, inertia_times};
use super::kinematics::{FrameLink, combination};
use super::{DeriveError, Vec3, axis_index};
use crate::dag::{Dag, NodeId};
use dynamics_spec::{Axis, InputKind, Joint, Model};

/// A tangent: `None` is zero.
type Tangent = Option<Vec3>;

/// The variable a tangent is taken along.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// q_j.
    Position(u8),
    /// q̇_j.
    Velocity(u8),
}

fn sum(dag: &mut Dag, ts: &[Tangent]) -> Tangent {
    let present: Vec<Vec3> = ts.iter().flatten().copied().collect();
    match present.len() {
        0 => None,
        1 => Some(present[0]),
        _ => Some(Vec3::sum(dag, &present)),
    }
}

/// The tangent of a × b.
fn cross(dag: &mut Dag, a: Vec3, da: Tangent, b: Vec3, db: Tangent) -> Tangent {
    let left = da.map(|da| da.cross(dag, b));
    let right = db.map(|db| a.cross(dag, db));
    sum(dag, &[left, right])
}

/// e × u for the unit vector e along `axis`, scaled by `kk` (a whole number, no
/// multiplication for ±1, or a lane seed).
fn axis_cross(dag: &mut Dag, axis: Axis, u: Vec3, kk: NodeId) -> Vec3 {
    let a = axis_index(axis);
    let (i, j) = ((a + 1) % 3, (a + 2) % 3);
    let zero = dag.constant(0.0);
    let mut out = [zero; 3];
    let ni = dag.neg(u.0[j]);
    out[i] = dag.mul(&[kk, ni]);
    out[j] = dag.mul(&[kk, u.0[i]]);
    Vec3(out)
}

/// The tangent of u = `link.to_child(w)` (`u` the recursion's node), with `dtheta` =
/// ∂θ/∂(direction) (`None`: zero): to_child(∂w) + u × e ∂θ.
fn to_child(
    dag: &mut Dag,
    link: &FrameLink,
    u: Vec3,
    dw: Tangent,
    dtheta: Option<NodeId>,
) -> Tangent {
    let carried = dw.map(|dw| link.to_child(dag, dw));
    let turned = match (link.joint, dtheta) {
        // u × e = −(e × u).
        (Some((axis, _, _)), Some(k)) => {
            let minus = dag.neg(k);
            Some(axis_cross(dag, axis, u, minus))
        }
        _ => None,
    };
    sum(dag, &[carried, turned])
}

/// The tangent of `link.to_parent(v)`.
fn to_parent(
    dag: &mut Dag,
    link: &FrameLink,
    v: Vec3,
    dv: Tangent,
    dtheta: Option<NodeId>,
) -> Tangent {
    let carried = dv.map(|dv| link.to_parent(dag, dv));
    let turned = match (link.joint, dtheta) {
        (Some((axis, _, _)), Some(dtheta)) => {
            let u = link.turned(dag, v);
            let e_u = axis_cross(dag, axis, u, dtheta);
            Some(e_u.rotate(dag, link.rotation))
        }
        _ => None,
    };
    sum(dag, &[carried, turned])
}

/// `[a]×`, the matrix of a × ·.
fn skew(dag: &mut Dag, a: Vec3) -> [[NodeId; 3]; 3] {
    let a = a.0;
    let zero = dag.constant(0.0);
    [
        [zero, dag.neg(a[2]), a[1]],
        [a[2], zero, dag.neg(a[0])],
        [dag.neg(a[1]), a[0], zero],
    ]
}

/// `B = −([ω × c]× + [ω]× [c]×)`, whose product with ∂ω is the tangent of ω × (ω × c) for a
/// constant c: ∂ω × (ω × c) + ω × (∂ω × c).
fn centripetal(dag: &mut Dag, omega: Vec3, c: Vec3) -> [[NodeId; 3]; 3] {
    let w_c = omega.cross(dag, c);
    let a = skew(dag, w_c);
    // Column k of [ω]× [c]× is ω × (c × e_k).
    let c_skew = skew(dag, c);
    let columns: [Vec3; 3] = std::array::from_fn(|k| {
        let col = Vec3(std::array::from_fn(|r| c_skew[r][k]));
        omega.cross(dag, col)
    });
    std::array::from_fn(|r| {
        std::array::from_fn(|k| {
            let s = dag.add(&[a[r][k], columns[k].0[r]]);
            dag.neg(s)
        })
    })
}

/// `[ω]× I − [Iω]×`, whose product with ∂ω is the tangent of ω × Iω.
fn gyroscopic(dag: &mut Dag, omega: Vec3, inertia: &[[NodeId; 3]; 3]) -> [[NodeId; 3]; 3] {
    let iw = inertia_times(dag, inertia, omega);
    // Column c of [ω]× I is ω × (column c of I).
    let columns: [Vec3; 3] = std::array::from_fn(|c| {
        let col = Vec3(std::array::from_fn(|r| inertia[r][c]));
        omega.cross(dag, col)
    });
    let iw_skew = skew(dag, iw);
    std::array::from_fn(|r| std::array::from_fn(|c| dag.sub(columns[c].0[r], iw_skew[r][c])))
}

/// ∂θ_i/∂q_j (for `Position(j)`) and ∂θ̇_i/∂q̇_j (for `Velocity(j)`) of body i's joint.
fn coefficients(model: &Model, i: usize, d: Direction) -> (i64, i64) {
    let Joint::Revolute { angle, .. } = &model.bodies[i].joint else {
        return (0, 0);
    };
    let of = |j: u8| {
        angle
            .terms
            .iter()
            .find(|&&(t, _)| t == j)
            .map_or(0, |&(_, k)| k)
    };
    match d {
        Direction::Position(j) => (of(j), 0),
        Direction::Velocity(j) => (0, of(j)),
    }
}

/// Makes the node of a seed from its whole-number value in each lane: a constant for one
/// direction, a lane constant of the emitted code for several.
type SeedNode<'a> = dyn FnMut(&mut Dag, &[i64]) -> NodeId + 'a;

/// ∂θ_i and ∂θ̇_i of body i's joint along `lanes` (one direction per lane), each `None` if
/// zero in every lane.
fn seeds(
    dag: &mut Dag,
    model: &Model,
    i: usize,
    lanes: &[Direction],
    seed: &mut SeedNode<'_>,
) -> (Option<NodeId>, Option<NodeId>) {
    let (by_q, by_qd): (Vec<i64>, Vec<i64>) =
        lanes.iter().map(|&d| coefficients(model, i, d)).unzip();
    let mut node = |ks: &[i64]| ks.iter().any(|&k| k != 0).then(|| seed(dag, ks));
    (node(&by_q), node(&by_qd))
}

/// The tangent of every joint force along `lanes` (one direction, or one per SIMD lane),
/// joints ascending as in [`super::dynamics::joint_forces`].
fn joint_force_tangents(
    dag: &mut Dag,
    model: &Model,
    r: &Recursion,
    lanes: &[Direction],
    seed: &mut SeedNode<'_>,
) -> Result<Vec<(u8, NodeId)>, DeriveError> {
    let n = model.bodies.len();
    let k = &r.kinematics;
    // Forward: the tangents of ω, ε and the origin's acceleration of every body.
    let mut d_omega: Vec<Tangent> = vec![None; n];
    let mut d_epsilon: Vec<Tangent> = vec![None; n];
    let mut d_a_origin: Vec<Tangent> = vec![None; n];
    let mut d_a_com: Vec<Tangent> = vec![None; n];
    for (i, body) in model.bodies.iter().enumerate() {
        let (dtheta, dtheta_rate) = seeds(dag, model, i, lanes, seed);
        let link = k.frames[i];
        let origin = link.origin;
        let com = r.coms[i];
        // The parent's motion and its tangents (the base's are constant: no rotation, and
        // the acceleration against gravity).
        let (w, e, dw, de, da) = match body.parent {
            None => {
                let zero = Vec3::zero(dag);
                (zero, zero, None, None, None)
            }
            Some(p) => (
                k.bodies[p].omega,
                k.bodies[p].epsilon,
                d_omega[p],
                d_epsilon[p],
                d_a_origin[p],
            ),
        };
        // a_o = to_child(a + ε × r + ω × (ω × r)).
        let w_r = w.cross(dag, origin);
        let dw_r = dw.map(|dw| dw.cross(dag, origin));
        let de_r = de.map(|de| de.cross(dag, origin));
        let dw_w_r = cross(dag, w, dw, w_r, dw_r);
        let d_sum = sum(dag, &[da, de_r, dw_w_r]);
        let d_a_o = to_child(dag, &link, k.bodies[i].a_origin, d_sum, dtheta);
        // ω = to_child(ω_p) + e θ̇, ε = to_child(ε_p) + to_child(ω_p) × e θ̇ + e θ̈.
        let w_par = link.to_child(dag, w);
        let dw_par = to_child(dag, &link, w_par, dw, dtheta);
        let (spin, dspin) = match &body.joint {
            Joint::Fixed => (Vec3::zero(dag), None),
            Joint::Revolute { axis, angle } => {
                let rate = combination(dag, angle, InputKind::Qd)?;
                let spin = Vec3::along(dag, *axis, rate);
                let dspin = dtheta_rate.map(|kk| Vec3::along(dag, *axis, kk));
                (spin, dspin)
            }
        };
        let e_par = link.to_child(dag, e);
        let de_par = to_child(dag, &link, e_par, de, dtheta);
        d_omega[i] = sum(dag, &[dw_par, dspin]);
        let d_coriolis = cross(dag, w_par, dw_par, spin, dspin);
        d_epsilon[i] = sum(dag, &[de_par, d_coriolis]);
        d_a_origin[i] = d_a_o;
        // a_S = a_o + ε × c + ω × (ω × c).
        let omega = k.bodies[i].omega;
        let de_c = d_epsilon[i].map(|de| de.cross(dag, com));
        // ∂(ω × (ω × c)) = B ∂ω with one matrix B per body (see `centripetal`).
        let dw_w_c = d_omega[i].map(|dw| {
            let b = centripetal(dag, omega, com);
            inertia_times(dag, &b, dw)
        });
        d_a_com[i] = sum(dag, &[d_a_o, de_c, dw_w_c]);
    }
    // Backward: the tangents of the loads, from the leaves in.
    let mut d_force: Vec<Tangent> = vec![None; n];
    let mut d_moment: Vec<Tangent> = vec![None; n];
    for i in (0..n).rev() {
        let b = &k.bodies[i];
        let df_in = d_a_com[i].map(|da| da.scale(dag, r.masses[i]));
        let die = d_epsilon[i].map(|de| inertia_times(dag, &r.tensors[i], de));
        // ∂(ω × Iω) = ∂ω × Iω + ω × I ∂ω = ([ω]× I − [Iω]×) ∂ω: one matrix per body (the
        // same nodes in every direction), then 9 products per direction instead of 21.
        let dgyro = d_omega[i].map(|dw| {
            let g = gyroscopic(dag, b.omega, &r.tensors[i]);
            inertia_times(dag, &g, dw)
        });
        let dlever = df_in.map(|df| r.coms[i].cross(dag, df));
        d_force[i] = sum(dag, &[d_force[i], df_in]);
        d_moment[i] = sum(dag, &[d_moment[i], die, dgyro, dlever]);
        if let Some(p) = model.bodies[i].parent {
            let (dtheta, _) = seeds(dag, model, i, lanes, seed);
            let link = k.frames[i];
            let df = to_parent(dag, &link, r.force[i], d_force[i], dtheta);
            let dm = to_parent(dag, &link, r.moment[i], d_moment[i], dtheta);
            let dr_f = df.map(|df| link.origin.cross(dag, df));
            d_force[p] = sum(dag, &[d_force[p], df]);
            d_moment[p] = sum(dag, &[d_moment[p], dm, dr_f]);
        }
    }
    let zero = Vec3::zero(dag);
    let moments: Vec<Vec3> = d_moment.iter().map(|t| t.unwrap_or(zero)).collect();
    Ok(super::dynamics::joint_forces(dag, model, &moments).tau)
}

/// ∂τ/∂q and ∂τ/∂q̇ of the recursion `r`, each 6 × 6 row-major (entry 6k + i is
/// ∂τ_(k+1)/∂x_(i+1)), for a model whose joint forces are those of q1…q6.
pub fn torque_derivatives(
    dag: &mut Dag,
    model: &Model,
    r: &Recursion,
) -> Result<[Vec<NodeId>; 2], DeriveError> {
    let mut out = [vec![NodeId(0); 36], vec![NodeId(0); 36]];
    for (which, make) in [
        Direction::Position as fn(u8) -> Direction,
        Direction::Velocity,
    ]
    .into_iter()
    .enumerate()
    {
        for i in 0..6u8 {
            // Coefficients are whole numbers of at most 16 (checked with the model).
            let mut constant = |dag: &mut Dag, ks: &[i64]| dag.constant(ks[0] as f64);
            let column = joint_force_tangents(dag, model, r, &[make(i + 1)], &mut constant)?;
            if column.iter().map(|&(j, _)| j).ne(1..=6) {
                return Err(DeriveError(
                    "the model's joint forces are not those of q1…q6".into(),
                ));
            }
            for (k, &(_, t)) in column.iter().enumerate() {
                out[which][6 * k + usize::from(i)] = t;
            }
        }
    }
    Ok(out)
}

/// An adjoint: `None` is zero.
type Adjoint = Option<Vec3>;

/// (a × b) along `axis`: e · (a × b) for the unit vector e, two products.
fn cross_along(dag: &mut Dag, axis: Axis, a: Vec3, b: Vec3) -> NodeId {
    let k = axis_index(axis);
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let p = dag.mul(&[a.0[i], b.0[j]]);
    let n = dag.mul(&[a.0[j], b.0[i]]);
    dag.sub(p, n)
}

/// Aᵀ v for a 3 × 3 matrix of nodes.
fn transpose_times(dag: &mut Dag, a: &[[NodeId; 3]; 3], v: Vec3) -> Vec3 {
    let t: [[NodeId; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| a[c][r]));
    inertia_times(dag, &t, v)
}

/// The rows ∂τ_j/∂q, ∂τ_j/∂q̇ and ∂τ_j/∂q̈ of the joint forces in `lanes` (one τ_j per
/// SIMD lane, `None` for an unused lane), by reverse mode: the adjoint of the recursion
/// seeded with the axis of every joint whose angle uses q_j, carried out from the base
/// through the force balance and back in through the motion. Entry l of the result's
/// first (second, third) array is ∂τ/∂q_(l+1) (∂τ/∂q̇_(l+1), ∂τ/∂q̈_(l+1)), lane ℓ that of
/// the ℓ-th joint force.
///
/// The third array is row j of M, and costs almost nothing: θ̈ enters only as e θ̈ in the
/// body's ε, so its adjoint is the axis component of ε̄, which the sweep has. And ε̄
/// depends on q alone: it is fed by the force balance's adjoints (n̄, f̄) and those of the
/// accelerations (ā_S, ā_o, the children's ε̄), which are carried by the rotations, the
/// lever arms, the masses and the inertias, never by a velocity (ω̄ is, but ε̄ does not
/// receive from it).
///
/// Each step is the transpose of the recursion's: a vector carried into the child, u =
/// C(w) with C = to_child, sends its adjoint ū back as P(ū) (P = to_parent = Cᵀ); a cross
/// product a × b sends b × ū to a; the inertia products send I ū (I symmetric), and the
/// gyroscopic and centripetal terms the transposes of the tangents' matrices. The rule
/// for the joint rotations is the transpose of the tangents' too: where u = C(w), θ's
/// adjoint gains ū · (u × e) = e · (ū × u); where the parent receives P(u) of a child's
/// force or moment u, it gains C(ū_p) · (e × u) = e · (u × C(ū_p)): one component of a
/// cross product of vectors the recursion already has, two products.
///
/// `gyroscopic_matrix`: ω × Iω sends Gᵀ n̄ to ω̄ with the tangents' matrix G, built once
/// for every sweep, or I (n̄ × ω) + Iω × n̄ without it. The matrix pays from three sweeps
/// on (one joint force at a time: 3584 operations against 3653); for the two sweeps in
/// lanes the products without it are cheaper (1975 against 2072, and about 10 % faster).
fn joint_force_adjoints(
    dag: &mut Dag,
    model: &Model,
    r: &Recursion,
    lanes: &[Option<u8>],
    seed: &mut SeedNode<'_>,
    gyroscopic_matrix: bool,
) -> Result<[Vec<NodeId>; 3], DeriveError> {
    let n = model.bodies.len();
    let k = &r.kinematics;
    // The adjoints of each body's joint angle θ and rate θ̇, as terms.
    let mut theta: Vec<Vec<NodeId>> = vec![Vec::new(); n];
    let mut rate: Vec<Vec<NodeId>> = vec![Vec::new(); n];
    // And of θ̈: ε ∋ e θ̈ gives ε̄'s axis component, which depends on q alone.
    let mut accel: Vec<Vec<NodeId>> = vec![Vec::new(); n];
    // Outwards through the force balance: the adjoints of every body's total force and
    // moment, and from them those of its own motion.
    let mut n_bar: Vec<Adjoint> = vec![None; n];
    let mut f_bar: Vec<Adjoint> = vec![None; n];
    let mut omega_bar: Vec<Adjoint> = vec![None; n];
    let mut epsilon_bar: Vec<Adjoint> = vec![None; n];
    let mut a_com_bar: Vec<Adjoint> = vec![None; n];
    for (i, body) in model.bodies.iter().enumerate() {
        let link = k.frames[i];
        // τ_j = Σ_i k_ij (n_i)_axis: n̄_i's axis component is k_ij in τ_j's lane.
        let seeded = match &body.joint {
            Joint::Revolute { axis, .. } => {
                let ks: Vec<i64> = lanes
                    .iter()
                    .map(|l| l.map_or(0, |j| coefficients(model, i, Direction::Position(j)).0))
                    .collect();
                ks.iter().any(|&c| c != 0).then(|| {
                    let s = seed(dag, &ks);
                    Vec3::along(dag, *axis, s)
                })
            }
            Joint::Fixed => None,
        };
        // The parent's n_p ∋ P(n_i) + r × P(f_i) and f_p ∋ P(f_i), P = to_parent, so
        // n̄_i ∋ C(n̄_p) and f̄_i ∋ C(f̄_p + n̄_p × r) with C = Pᵀ = to_child.
        let (from_n, from_f) = match body.parent {
            None => (None, None),
            Some(p) => {
                let from_n = n_bar[p].map(|nb| link.to_child(dag, nb));
                let lever = n_bar[p].map(|nb| nb.cross(dag, link.origin));
                let from_f = sum(dag, &[f_bar[p], lever]).map(|x| link.to_child(dag, x));
                if let Some((axis, _, _)) = link.joint {
                    for (adj, primal) in [(from_n, r.moment[i]), (from_f, r.force[i])] {
                        if let Some(adj) = adj {
                            theta[i].push(cross_along(dag, axis, primal, adj));
                        }
                    }
                }
                (from_n, from_f)
            }
        };
        n_bar[i] = sum(dag, &[seeded, from_n]);
        f_bar[i] = from_f;
        // n_i ∋ I ε + ω × I ω + c × m a_S, f_i ∋ m a_S.
        if let Some(nb) = n_bar[i] {
            epsilon_bar[i] = Some(inertia_times(dag, &r.tensors[i], nb));
            let w = k.bodies[i].omega;
            omega_bar[i] = Some(if gyroscopic_matrix {
                let g = gyroscopic(dag, w, &r.tensors[i]);
                transpose_times(dag, &g, nb)
            } else {
                // Gᵀ n̄ = I (n̄ × ω) + I ω × n̄.
                let iw = inertia_times(dag, &r.tensors[i], w);
                let n_w = nb.cross(dag, w);
                let a = inertia_times(dag, &r.tensors[i], n_w);
                let b = iw.cross(dag, nb);
                a.add(dag, b)
            });
        }
        let lever = n_bar[i].map(|nb| nb.cross(dag, r.coms[i]));
        a_com_bar[i] = sum(dag, &[f_bar[i], lever]).map(|x| x.scale(dag, r.masses[i]));
    }
    // Inwards through the motion.
    let mut a_origin_bar: Vec<Adjoint> = vec![None; n];
    for i in (0..n).rev() {
        let body = &model.bodies[i];
        let link = k.frames[i];
        let m = k.bodies[i];
        let com = r.coms[i];
        // a_S = a_o + ε × c + ω × (ω × c).
        if let Some(ab) = a_com_bar[i] {
            let e_c = com.cross(dag, ab);
            let b = centripetal(dag, m.omega, com);
            let w_c = transpose_times(dag, &b, ab);
            a_origin_bar[i] = sum(dag, &[a_origin_bar[i], Some(ab)]);
            epsilon_bar[i] = sum(dag, &[epsilon_bar[i], Some(e_c)]);
            omega_bar[i] = sum(dag, &[omega_bar[i], Some(w_c)]);
        }
        // ε = C(ε_p) + C(ω_p) × e θ̇ + e θ̈, ω = C(ω_p) + e θ̇ (ω_p = 0 at the base).
        let w_par = match body.parent {
            Some(p) => link.to_child(dag, k.bodies[p].omega),
            None => Vec3::zero(dag),
        };
        let mut w_par_bar = omega_bar[i];
        if let Joint::Revolute { axis, angle } = &body.joint {
            if let Some(eb) = epsilon_bar[i] {
                let rate_node = combination(dag, angle, InputKind::Qd)?;
                let spin = Vec3::along(dag, *axis, rate_node);
                let s_e = spin.cross(dag, eb);
                w_par_bar = sum(dag, &[w_par_bar, Some(s_e)]);
                rate[i].push(cross_along(dag, *axis, eb, w_par));
                accel[i].push(eb.0[axis_index(*axis)]);
            }
            if let Some(wb) = omega_bar[i] {
                rate[i].push(wb.0[axis_index(*axis)]);
            }
        }
        let Some(p) = body.parent else {
            // At the base ω_p = ε_p = 0, but a_o = C(−g) still turns with θ.
            if let (Some(ab), Some((axis, _, _))) = (a_origin_bar[i], link.joint) {
                theta[i].push(cross_along(dag, axis, ab, m.a_origin));
            }
            continue;
        };
        // C(x) carried back: x̄ ∋ P(ū), and θ̄ ∋ e · (ū × u) for u = C(x).
        let e_par = link.to_child(dag, k.bodies[p].epsilon);
        let carried = [
            (epsilon_bar[i], e_par),
            (w_par_bar, w_par),
            (a_origin_bar[i], m.a_origin),
        ];
        let mut back: [Adjoint; 3] = [None; 3];
        for (slot, (adj, u)) in back.iter_mut().zip(carried) {
            if let Some(adj) = adj {
                if let Some((axis, _, _)) = link.joint {
                    theta[i].push(cross_along(dag, axis, adj, u));
                }
                *slot = Some(link.to_parent(dag, adj));
            }
        }
        let [e_back, w_back, a_back] = back;
        // The parent's x = a_p + ε_p × r + ω_p × (ω_p × r).
        let (e_r, w_r) = match a_back {
            Some(xb) => {
                let e_r = link.origin.cross(dag, xb);
                let b = centripetal(dag, k.bodies[p].omega, link.origin);
                (Some(e_r), Some(transpose_times(dag, &b, xb)))
            }
            None => (None, None),
        };
        a_origin_bar[p] = sum(dag, &[a_origin_bar[p], a_back]);
        epsilon_bar[p] = sum(dag, &[epsilon_bar[p], e_back, e_r]);
        omega_bar[p] = sum(dag, &[omega_bar[p], w_back, w_r]);
    }
    // ∂τ/∂q_l = Σ_i k_il θ̄_i, ∂τ/∂q̇_l = Σ_i k_il θ̇̄_i, ∂τ/∂q̈_l = Σ_i k_il θ̈̄_i.
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for l in 1..=6u8 {
        for (which, adj) in [(0, &theta), (1, &rate), (2, &accel)] {
            let mut terms = Vec::new();
            for (i, adj_i) in adj.iter().enumerate() {
                let (c, _) = coefficients(model, i, Direction::Position(l));
                if c != 0 {
                    // Coefficients are whole numbers of at most 16 (checked with the model).
                    let c = dag.constant(c as f64);
                    for &t in adj_i {
                        terms.push(dag.mul(&[c, t]));
                    }
                }
            }
            let node = if terms.is_empty() {
                dag.constant(0.0)
            } else {
                dag.add(&terms)
            };
            out[which].push(node);
        }
    }
    Ok(out)
}

/// ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M by reverse mode, for a model whose joint forces are those
/// of q1…q6, the joint forces in groups of SIMD lanes (one lane and constant seeds for one
/// force at a time): per group, the eighteen derivatives (q1…q6, q̇1…q̇6, then q̈1…q̈6), lane ℓ that of
/// joint force `groups[g][ℓ]` (`None`: an unused lane). `lane` makes the node of a seed
/// from its value in each lane (whole numbers: the joint angles' coefficients); `gyroscopic_matrix` as
/// for `joint_force_adjoints`, each sweep: the matrix for many sweeps, not for two.
pub fn torque_adjoint_lanes(
    dag: &mut Dag,
    model: &Model,
    r: &Recursion,
    groups: &[[Option<u8>; 4]],
    lane: &mut SeedNode<'_>,
    gyroscopic_matrix: bool,
) -> Result<Vec<[Vec<NodeId>; 3]>, DeriveError> {
    let joints = super::dynamics::joint_positions(model);
    if joints.iter().copied().ne(1..=6) {
        return Err(DeriveError(format!(
            "the model's joint forces are those of q{joints:?}, not of q1…q6"
        )));
    }
    groups
        .iter()
        .map(|g| joint_force_adjoints(dag, model, r, g, lane, gyroscopic_matrix))
        .collect()
}
