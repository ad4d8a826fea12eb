//! An independent numeric model of a serial revolute arm given by its standard DH table:
//! the recursive Newton–Euler algorithm of Luh, Walker and Paul (1980), in the form of the
//! textbooks (frame-i quantities, standard DH), written from the recursion itself and
//! sharing no code with codegen's symbolic derivation or with the spec.
//!
//! It checks the code generated from a robot's model file (the PUMA 560's), whose frame
//! table maps DH onto bodies differently (a massless joint body and a rigid link body per
//! link): agreement means the table, the derivation and the emitted code all describe the
//! same arm as the DH numbers do.

use nalgebra::{Matrix3, Vector3};

/// One link of a standard DH table with its mass properties.
#[derive(Clone, Copy, Debug)]
pub struct DhLink {
    /// Twist α_i about x_i, in radians.
    pub alpha: f64,
    /// Length a_i along x_i.
    pub a: f64,
    /// Offset d_i along z_{i-1}.
    pub d: f64,
    /// Mass m_i.
    pub mass: f64,
    /// The centre of mass in frame i.
    pub com: [f64; 3],
    /// The inertia tensor about the centre of mass, in frame i's axes.
    pub inertia: [[f64; 3]; 3],
}

/// ^{i-1}R_i = Rz(θ) Rx(α): the axes of frame i in frame i-1.
fn rotation(theta: f64, alpha: f64) -> Matrix3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca)
}

/// τ for the motion (q, q̇, q̈) of the arm under the gravitational acceleration `gravity`
/// (base coordinates), one entry per link.
#[must_use]
pub fn inverse_dynamics(
    links: &[DhLink],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: [f64; 3],
) -> Vec<f64> {
    let n = links.len();
    let z0 = Vector3::z();
    // Forward: ω_i, ω̇_i, the acceleration of frame i's origin, all in frame i.
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    // Gravity enters as an upward acceleration of the base.
    let mut vd = -Vector3::from(gravity);
    let mut rot = Vec::with_capacity(n);
    let mut pstar = Vec::with_capacity(n);
    let mut force = Vec::with_capacity(n);
    let mut moment = Vec::with_capacity(n);
    for (i, l) in links.iter().enumerate() {
        let r = rotation(q[i], l.alpha);
        let rt = r.transpose();
        // Frame i's origin from frame i-1's, in frame i: (a, d sin α, d cos α).
        let p = Vector3::new(l.a, l.d * l.alpha.sin(), l.d * l.alpha.cos());
        let w_new = rt * (w + z0 * qd[i]);
        let wd_new = rt * (wd + z0 * qdd[i] + w.cross(&(z0 * qd[i])));
        vd = wd_new.cross(&p) + w_new.cross(&w_new.cross(&p)) + rt * vd;
        w = w_new;
        wd = wd_new;
        let s = Vector3::from(l.com);
        let a_com = wd.cross(&s) + w.cross(&w.cross(&s)) + vd;
        let inertia = Matrix3::from_fn(|r, c| l.inertia[r][c]);
        force.push(a_com * l.mass);
        moment.push(inertia * wd + w.cross(&(inertia * w)));
        rot.push(r);
        pstar.push(p);
    }
    // Backward: the force f_i and the moment n_i (about the origin of frame i-1) that
    // link i-1 exerts on link i, in frame i.
    let mut f = Vector3::zeros();
    let mut nm = Vector3::zeros();
    let mut tau = vec![0.0; n];
    for i in (0..n).rev() {
        let s = Vector3::from(links[i].com);
        let (f_next, n_next) = if i + 1 < n {
            let r = rot[i + 1];
            // The child's loads in frame i; its force acts at frame i's origin, p*_i from
            // frame i-1's, and its moment is about frame i's origin.
            (r * f, r * nm + pstar[i].cross(&(r * f)))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        nm = n_next + (pstar[i] + s).cross(&force[i]) + moment[i];
        f = f_next + force[i];
        // Joint i turns about z_{i-1}, which in frame i is Rᵀ z0.
        tau[i] = nm.dot(&(rot[i].transpose() * z0));
    }
    tau
}

/// M(q), column by column: τ for q̈ = e_j without velocity or gravity.
#[must_use]
pub fn mass_matrix(links: &[DhLink], q: &[f64]) -> Vec<Vec<f64>> {
    let n = links.len();
    let zero = vec![0.0; n];
    let columns: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            inverse_dynamics(links, q, &zero, &e, [0.0; 3])
        })
        .collect();
    (0..n)
        .map(|r| (0..n).map(|c| columns[c][r]).collect())
        .collect()
}

/// G(q): τ at rest.
#[must_use]
pub fn gravity_torques(links: &[DhLink], q: &[f64], gravity: [f64; 3]) -> Vec<f64> {
    let zero = vec![0.0; links.len()];
    inverse_dynamics(links, q, &zero, &zero, gravity)
}

/// The PUMA 560 of the Robotics Toolbox's `mdl_puma560` (P. Corke; values of P. Corke and
/// B. Armstrong-Hélouvry, ICRA 1994, after Armstrong, Khatib and Burdick 1986), standard
/// DH, SI units, without motor inertia and friction; the table of
/// `dynamics-spec/robots/puma560.eqs`, whose comments cite it.
#[must_use]
pub fn puma560() -> [DhLink; 6] {
    use std::f64::consts::FRAC_PI_2;
    let diag = |x: f64, y: f64, z: f64| [[x, 0.0, 0.0], [0.0, y, 0.0], [0.0, 0.0, z]];
    let link = |alpha, a, d, mass, com, inertia| DhLink {
        alpha,
        a,
        d,
        mass,
        com,
        inertia,
    };
    [
        link(FRAC_PI_2, 0.0, 0.0, 0.0, [0.0; 3], diag(0.0, 0.35, 0.0)),
        link(
            0.0,
            0.4318,
            0.0,
            17.4,
            [-0.3638, 0.006, 0.2275],
            diag(0.13, 0.524, 0.539),
        ),
        link(
            -FRAC_PI_2,
            0.0203,
            0.15005,
            4.8,
            [-0.0203, -0.0141, 0.070],
            diag(0.066, 0.086, 0.0125),
        ),
        link(
            FRAC_PI_2,
            0.0,
            0.4318,
            0.82,
            [0.0, 0.019, 0.0],
            diag(1.8e-3, 1.3e-3, 1.8e-3),
        ),
        link(
            -FRAC_PI_2,
            0.0,
            0.0,
            0.34,
            [0.0; 3],
            diag(0.3e-3, 0.4e-3, 0.3e-3),
        ),
        link(
            0.0,
            0.0,
            0.0,
            0.09,
            [0.0, 0.0, 0.032],
            diag(0.15e-3, 0.15e-3, 0.04e-3),
        ),
    ]
}

/// Gravity of `mdl_puma560`: 9.81 along base −z.
pub const PUMA560_GRAVITY: f64 = 9.81;

#[cfg(test)]
mod tests {
    use super::*;

    /// A single link turning about a vertical axis, centre of mass on its x axis at
    /// distance l, without gravity: τ = (Izz + m l²) q̈, by hand.
    #[test]
    fn a_single_link_follows_the_parallel_axis_theorem() {
        let link = DhLink {
            alpha: 0.0,
            a: 0.0,
            d: 0.0,
            mass: 2.0,
            com: [0.5, 0.0, 0.0],
            inertia: [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]],
        };
        let tau = inverse_dynamics(&[link], &[0.7], &[1.3], &[2.0], [0.0, 0.0, -9.81]);
        let want = (0.3 + 2.0 * 0.25) * 2.0;
        assert!((tau[0] - want).abs() < 1e-14, "{} vs {want}", tau[0]);
    }
}
