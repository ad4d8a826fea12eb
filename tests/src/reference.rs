//! Independent physics reference for the 6-DOF parallelogram arm.
//!
//! The generated dynamics in `dynamics-gen` are transcribed from a printed appendix. To
//! check them we need numbers that do not come from that appendix, so this module computes
//! the same quantities from first principles, using only the kinematic model of the
//! repository's `MODEL.md` (frame table, parallelogram joint 3, centres of mass, inertia
//! conventions):
//!
//! - [`kinematics`]: link velocities and accelerations by the outward Newton–Euler recursion;
//! - [`mass_matrix`]: `M(q) = Σ m Jvᵀ Jv + Jωᵀ I Jω` from body Jacobians;
//! - [`rnea`] / [`bias`]: inverse dynamics by the recursive Newton–Euler algorithm;
//! - [`kinetic_energy`], [`potential_energy`], [`poses`]: energies and world-frame poses,
//!   used by the self-checks to test the recursion against finite differences.
//!
//! Conventions (from MODEL.md): every joint turns about the z axis of its own frame;
//! the frame table gives `R = Rx(α)·Rz(θ)` whose columns are the child's axes in parent
//! coordinates (so a child vector `v` is `R v` in the parent), and the child's origin in
//! parent coordinates. The generalised coordinates are the absolute q1…q6; the joint angles
//! of the chain are θ = (q1, q2 − 90°, q3 − q2, q4, q5 + 180°, q6). All plain-Rust, no
//! symbolic code shared with the generator.

use std::f64::consts::{FRAC_PI_2, PI};

use dynamics_gen::{Geometry, InertiaTensor, InertialParams};
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};

use crate::rng::Rng;

/// Velocities and accelerations of the links and the tool (gravity not included).
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    /// Angular velocity of links 1–6, each in the link's own frame.
    pub omega: [Vector3<f64>; 6],
    /// Angular acceleration of links 1–6, each in the link's own frame.
    pub epsilon: [Vector3<f64>; 6],
    /// Absolute linear acceleration of each link's COM, in the link's own frame.
    pub a_com: [Vector3<f64>; 6],
    /// Absolute linear acceleration of the tool COM, in frame T (orientation of frame 6).
    pub a_tool: Vector3<f64>,
    /// Absolute linear velocity of each link's COM, in the link's own frame.
    pub v_com: [Vector3<f64>; 6],
    /// Absolute linear velocity of the tool COM, in frame T.
    pub v_tool: Vector3<f64>,
}

/// World-frame (base 0) poses of the links, from plain forward kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct Poses {
    /// Orientation of frames 1–6: columns are the frame's axes in base coordinates.
    pub rot: [Matrix3<f64>; 6],
    /// Origins of frames 1–6 in base coordinates.
    pub origin: [Vector3<f64>; 6],
    /// COM of links 1–6 in base coordinates.
    pub com: [Vector3<f64>; 6],
    /// Tool COM in base coordinates.
    pub tool_com: Vector3<f64>,
}

fn rx(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner()
}

fn rz(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner()
}

/// Fixed twist Rx(α) of each frame relative to its parent (frame table, column 3).
const ALPHA: [f64; 6] = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2];

/// Origin of frames 1–6 in their parent frame (frame table, column 4).
fn origins(g: &Geometry) -> [Vector3<f64>; 6] {
    [
        Vector3::zeros(),
        Vector3::new(g.a1, 0.0, 0.0),
        Vector3::new(g.a2, 0.0, 0.0),
        Vector3::new(g.a3, g.d4, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    ]
}

/// COM of links 1–6 in their own frames. S1 sits on axis 1 (the model gives no offset).
fn coms(g: &Geometry) -> [Vector3<f64>; 6] {
    [
        Vector3::zeros(),
        Vector3::new(g.x_s2, g.y_s2, 0.0),
        Vector3::new(g.x_s3, g.y_s3, 0.0),
        Vector3::new(0.0, 0.0, g.z_s4),
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, g.z_s6),
    ]
}

/// Origin of frame T in frame 6 (frame T has the orientation of frame 6).
fn tool_origin(g: &Geometry) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, g.d7)
}

/// Tool COM in frame T.
fn tool_com(g: &Geometry) -> Vector3<f64> {
    Vector3::new(g.x_ct, g.y_ct, g.z_ct)
}

/// Joint angles θ of the serial chain from the generalised coordinates q.
fn joint_angles(q: &[f64; 6]) -> [f64; 6] {
    [q[0], q[1] - FRAC_PI_2, q[2] - q[1], q[3], q[4] + PI, q[5]]
}

/// θ̇ = T q̇ (and θ̈ = T q̈): the constant offsets drop out, only the parallelogram row
/// θ3 = q3 − q2 mixes coordinates.
fn joint_rates(qd: &[f64; 6]) -> [f64; 6] {
    [qd[0], qd[1], qd[2] - qd[1], qd[3], qd[4], qd[5]]
}

/// Rotation parent → frame (columns: child axes in parent coordinates) for frames 1–6.
fn joint_rotations(q: &[f64; 6]) -> [Matrix3<f64>; 6] {
    let th = joint_angles(q);
    std::array::from_fn(|i| rx(ALPHA[i]) * rz(th[i]))
}

/// Everything the outward recursion produces, including the joint rotations needed by the
/// inward (force) recursion.
struct Outward {
    rot: [Matrix3<f64>; 6],
    omega: [Vector3<f64>; 6],
    epsilon: [Vector3<f64>; 6],
    v_com: [Vector3<f64>; 6],
    a_com: [Vector3<f64>; 6],
    v_tool: Vector3<f64>,
    a_tool: Vector3<f64>,
}

/// Outward Newton–Euler recursion in body frames.
///
/// `a_base` is the linear acceleration of the base origin in base coordinates; inverse
/// dynamics passes `+g ẑ` so that gravity enters as a fictitious upward base acceleration.
fn outward(
    q: &[f64; 6],
    qd: &[f64; 6],
    qdd: &[f64; 6],
    g: &Geometry,
    a_base: Vector3<f64>,
) -> Outward {
    let rot = joint_rotations(q);
    let th_d = joint_rates(qd);
    let th_dd = joint_rates(qdd);
    let p = origins(g);
    let c = coms(g);
    let z = Vector3::z();

    // State of the parent frame's origin, expressed in the parent frame.
    let mut w = Vector3::zeros();
    let mut e = Vector3::zeros();
    let mut v = Vector3::zeros();
    let mut a = a_base;

    let mut out = Outward {
        rot,
        omega: [Vector3::zeros(); 6],
        epsilon: [Vector3::zeros(); 6],
        v_com: [Vector3::zeros(); 6],
        a_com: [Vector3::zeros(); 6],
        v_tool: Vector3::zeros(),
        a_tool: Vector3::zeros(),
    };
    for i in 0..6 {
        let rt = rot[i].transpose(); // parent coordinates -> frame i coordinates
        // The child origin is fixed in the parent link: rigid-body transport within the parent.
        let v_o = rt * (v + w.cross(&p[i]));
        let a_o = rt * (a + e.cross(&p[i]) + w.cross(&w.cross(&p[i])));
        // Joint i adds a spin θ̇ about its own z; the ω_parent × θ̇ z term is the
        // derivative of the rotating joint axis.
        let w_par = rt * w;
        let w_i = w_par + z * th_d[i];
        let e_i = rt * e + w_par.cross(&(z * th_d[i])) + z * th_dd[i];

        out.omega[i] = w_i;
        out.epsilon[i] = e_i;
        out.v_com[i] = v_o + w_i.cross(&c[i]);
        out.a_com[i] = a_o + e_i.cross(&c[i]) + w_i.cross(&w_i.cross(&c[i]));

        w = w_i;
        e = e_i;
        v = v_o;
        a = a_o;
    }
    // Tool: rigid on link 6, frame T has frame 6's orientation, COM at (0,0,d7) + c_T.
    let r_t = tool_origin(g) + tool_com(g);
    out.v_tool = v + w.cross(&r_t);
    out.a_tool = a + e.cross(&r_t) + w.cross(&w.cross(&r_t));
    out
}

/// Link and tool kinematics by the outward Newton–Euler recursion (no gravity).
///
/// `q`, `qd`, `qdd` are the generalised coordinates q1…q6 (q3 absolute forearm angle)
/// and their first and second time derivatives.
pub fn kinematics(q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6], g: &Geometry) -> Kinematics {
    let o = outward(q, qd, qdd, g, Vector3::zeros());
    Kinematics {
        omega: o.omega,
        epsilon: o.epsilon,
        a_com: o.a_com,
        a_tool: o.a_tool,
        v_com: o.v_com,
        v_tool: o.v_tool,
    }
}

/// World-frame orientations, origins and COM positions at configuration `q`.
///
/// Computed by chaining homogeneous transforms, independently of the velocity recursion,
/// so finite differences of these poses can check [`kinematics`].
pub fn poses(q: &[f64; 6], g: &Geometry) -> Poses {
    let rot_rel = joint_rotations(q);
    let p = origins(g);
    let c = coms(g);
    let mut r = Matrix3::identity();
    let mut o = Vector3::zeros();
    let mut out = Poses {
        rot: [Matrix3::zeros(); 6],
        origin: [Vector3::zeros(); 6],
        com: [Vector3::zeros(); 6],
        tool_com: Vector3::zeros(),
    };
    for i in 0..6 {
        o += r * p[i];
        r *= rot_rel[i];
        out.rot[i] = r;
        out.origin[i] = o;
        out.com[i] = o + r * c[i];
    }
    out.tool_com = o + r * (tool_origin(g) + tool_com(g));
    out
}

/// The seven rigid bodies (links 1–6, tool) as (mass, inertia about COM in body frame).
fn bodies(ip: &InertialParams) -> [(f64, Matrix3<f64>); 7] {
    [
        (ip.m1, ip.i1.to_matrix()),
        (ip.m2, ip.i2.to_matrix()),
        (ip.m3, ip.i3.to_matrix()),
        (ip.m4, ip.i4.to_matrix()),
        (ip.m5, ip.i5.to_matrix()),
        (ip.m6, ip.i6.to_matrix()),
        (ip.m_t, ip.i_t.to_matrix()),
    ]
}

/// Angular and linear COM velocities of the seven bodies, each in its own frame.
fn body_velocities(k: &Kinematics) -> [(Vector3<f64>, Vector3<f64>); 7] {
    std::array::from_fn(|b| {
        if b < 6 {
            (k.omega[b], k.v_com[b])
        } else {
            (k.omega[5], k.v_tool)
        }
    })
}

/// Joint-space mass matrix M(q) in the coordinates q1…q6.
///
/// Built as `Σ m Jvᵀ Jv + Jωᵀ I Jω` over links 1–6 and the tool. Velocities are linear in
/// q̇, so column j of each body Jacobian is the body velocity for q̇ = e_j. This route shares
/// only the velocity recursion with [`rnea`], so `rnea = M q̈ + bias` is a real check.
pub fn mass_matrix(q: &[f64; 6], g: &Geometry, ip: &InertialParams) -> Matrix6<f64> {
    let zero = [0.0; 6];
    // cols[j][b] = (ω_b, v_b) for q̇ = e_j.
    let cols: [[(Vector3<f64>, Vector3<f64>); 7]; 6] = std::array::from_fn(|j| {
        let mut e = [0.0; 6];
        e[j] = 1.0;
        body_velocities(&kinematics(q, &e, &zero, g))
    });
    let bodies = bodies(ip);
    Matrix6::from_fn(|r, s| {
        bodies
            .iter()
            .enumerate()
            .map(|(b, (m, inertia))| {
                let (wr, vr) = cols[r][b];
                let (ws, vs) = cols[s][b];
                m * vr.dot(&vs) + wr.dot(&(inertia * ws))
            })
            .sum()
    })
}

/// Inverse dynamics: generalised forces τ conjugate to q1…q6.
///
/// Recursive Newton–Euler: outward kinematics with the base accelerated upwards by
/// `gravity` (gravity along base −z; 0.0 switches it off), inward force/moment balance,
/// then the torque about each joint axis gives τ_θ for the relative joint angles θ. Since
/// θ̇ = T q̇, virtual work gives τ_q = Tᵀ τ_θ; only the parallelogram row differs from the
/// identity, so τ_q2 = τ_θ2 − τ_θ3.
pub fn rnea(
    q: &[f64; 6],
    qd: &[f64; 6],
    qdd: &[f64; 6],
    g: &Geometry,
    ip: &InertialParams,
    gravity: f64,
) -> Vector6<f64> {
    let o = outward(q, qd, qdd, g, Vector3::new(0.0, 0.0, gravity));
    let p = origins(g);
    let c = coms(g);
    let bodies = bodies(ip);

    // Tool: Newton–Euler about its COM, then moment moved to frame 6's origin (R = I).
    let (m_t, i_t) = bodies[6];
    let w6 = o.omega[5];
    let f_tool = o.a_tool * m_t;
    let n_tool = i_t * o.epsilon[5] + w6.cross(&(i_t * w6));
    let r_t = tool_origin(g) + tool_com(g);
    // Force and moment (about the current frame origin) that link i receives from its parent.
    let mut f = f_tool;
    let mut n = n_tool + r_t.cross(&f_tool);
    let mut tau_theta = [0.0; 6];
    for i in (0..6).rev() {
        let (m, inertia) = bodies[i];
        let (w, e) = (o.omega[i], o.epsilon[i]);
        let f_in = o.a_com[i] * m;
        let n_in = inertia * e + w.cross(&(inertia * w));
        // Load transmitted from the child (i + 1), re-expressed in frame i.
        let (f_child, n_child) = if i < 5 {
            let r = o.rot[i + 1];
            let fc = r * f;
            (fc, r * n + p[i + 1].cross(&fc))
        } else {
            (f, n) // the tool load is already in frame 6 about its origin
        };
        f = f_in + f_child;
        n = n_in + c[i].cross(&f_in) + n_child;
        tau_theta[i] = n.z;
    }
    Vector6::new(
        tau_theta[0],
        tau_theta[1] - tau_theta[2],
        tau_theta[2],
        tau_theta[3],
        tau_theta[4],
        tau_theta[5],
    )
}

/// Velocity-product (Coriolis and centrifugal) forces: `rnea(q, qd, 0, gravity 0)`.
pub fn bias(q: &[f64; 6], qd: &[f64; 6], g: &Geometry, ip: &InertialParams) -> Vector6<f64> {
    rnea(q, qd, &[0.0; 6], g, ip, 0.0)
}

/// Kinetic energy `Σ ½ m v_com² + ½ ωᵀ I ω` over links 1–6 and the tool.
pub fn kinetic_energy(q: &[f64; 6], qd: &[f64; 6], g: &Geometry, ip: &InertialParams) -> f64 {
    let k = kinematics(q, qd, &[0.0; 6], g);
    body_velocities(&k)
        .iter()
        .zip(bodies(ip).iter())
        .map(|((w, v), (m, inertia))| 0.5 * m * v.norm_squared() + 0.5 * w.dot(&(inertia * w)))
        .sum()
}

/// Potential energy `Σ m g z_com` (base z up) over links 1–6 and the tool.
pub fn potential_energy(q: &[f64; 6], g: &Geometry, ip: &InertialParams, gravity: f64) -> f64 {
    let ps = poses(q, g);
    let masses = [ip.m1, ip.m2, ip.m3, ip.m4, ip.m5, ip.m6];
    let links: f64 = ps.com.iter().zip(masses).map(|(c, m)| m * c.z).sum();
    gravity * (links + ip.m_t * ps.tool_com.z)
}

/// A random, physically plausible geometry: lengths in [0.05, 1) m, COM offsets in ±0.3 m.
pub fn random_geometry(rng: &mut Rng) -> Geometry {
    let mut len = || rng.uniform(0.05, 1.0);
    let (a1, a2, a3, d4, d7) = (len(), len(), len(), len(), len());
    let mut off = || rng.uniform(-0.3, 0.3);
    Geometry {
        a1,
        a2,
        a3,
        d4,
        d7,
        x_s2: off(),
        y_s2: off(),
        x_s3: off(),
        y_s3: off(),
        z_s4: off(),
        z_s6: off(),
        x_ct: off(),
        y_ct: off(),
        z_ct: off(),
    }
}

/// A random valid inertia tensor `R diag(a, b, c) Rᵀ`: positive principal moments obeying the
/// strict triangle inequality, random orientation.
fn random_tensor(rng: &mut Rng) -> InertiaTensor {
    let a = rng.uniform(0.01, 1.0);
    let b = rng.uniform(0.01, 1.0);
    // c strictly inside (|a − b|, a + b), so every moment is less than the sum of the others.
    let lo = (a - b).abs();
    let c = lo + (a + b - lo) * rng.uniform(0.05, 0.95);
    let r = Rotation3::from_euler_angles(
        rng.uniform(-PI, PI),
        rng.uniform(-PI, PI),
        rng.uniform(-PI, PI),
    )
    .into_inner();
    let m = r * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.transpose();
    InertiaTensor {
        xx: m[(0, 0)],
        yy: m[(1, 1)],
        zz: m[(2, 2)],
        xy: m[(0, 1)],
        xz: m[(0, 2)],
        yz: m[(1, 2)],
    }
}

/// Random physically valid inertial parameters: masses in [0.5, 20) kg, tensors
/// `R diag(a, b, c) Rᵀ` with principal moments obeying the strict triangle inequality.
pub fn random_inertials(rng: &mut Rng) -> InertialParams {
    let mut mass = || rng.uniform(0.5, 20.0);
    let (m1, m2, m3, m4, m5, m6, m_t) = (mass(), mass(), mass(), mass(), mass(), mass(), mass());
    InertialParams {
        m1,
        m2,
        m3,
        m4,
        m5,
        m6,
        m_t,
        i1: random_tensor(rng),
        i2: random_tensor(rng),
        i3: random_tensor(rng),
        i4: random_tensor(rng),
        i5: random_tensor(rng),
        i6: random_tensor(rng),
        i_t: random_tensor(rng),
    }
}
