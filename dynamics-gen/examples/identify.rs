//! Parameter identification with the regressor: simulate an exciting trajectory with known
//! parameters, add noise to the torques, recover π by least squares, and print the error
//! per parameter.
//!
//! Run: `cargo run --release -p dynamics-gen --example identify`

use dynamics_gen::nalgebra::{DMatrix, DVector, Vector6};
use dynamics_gen::{DynamicParams, REGRESSOR_LEN, REGRESSOR_PARAMS, inverse_dynamics, regressor};

/// A small deterministic generator for the noise (xorshift64*, Box–Muller).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn main() {
    // The crate's illustrative arm of about 1.5 m reach with a 5 kg tool.
    let truth = DynamicParams::example();
    let pi_true = truth.to_vector();

    // Exciting trajectory: a 3-harmonic Fourier series per joint, 0.1 Hz base frequency.
    let wf = std::f64::consts::TAU * 0.1;
    let amp = [
        [0.8, 0.3, 0.1],
        [0.5, 0.2, 0.1],
        [0.6, 0.25, 0.1],
        [1.0, 0.4, 0.2],
        [0.9, 0.3, 0.2],
        [1.2, 0.5, 0.3],
    ];
    let traj = |t: f64| {
        let (mut q, mut qd, mut qdd) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
        for j in 0..6 {
            for (l, a) in amp[j].iter().enumerate() {
                let w = wf * (l + 1) as f64;
                let phase = 0.7 * j as f64 + 0.3 * l as f64;
                q[j] += a / w * (w * t + phase).sin();
                qd[j] += a * (w * t + phase).cos();
                qdd[j] -= a * w * (w * t + phase).sin();
            }
        }
        (q, qd, qdd)
    };

    let samples = 2000;
    let mut y = DMatrix::zeros(6 * samples, REGRESSOR_LEN);
    let mut tau = DVector::zeros(6 * samples);
    let mut noise = Noise(0x9E37_79B9_7F4A_7C15);
    let mut rms = Vector6::zeros();
    let mut taus = Vec::with_capacity(samples);
    for s in 0..samples {
        let (q, qd, qdd) = traj(10.0 * s as f64 / samples as f64);
        let t = inverse_dynamics(&q, &qd, &qdd, &truth);
        rms += t.component_mul(&t);
        taus.push(t);
        y.view_mut((6 * s, 0), (6, REGRESSOR_LEN))
            .copy_from(&regressor(&q, &qd, &qdd, truth.g0));
    }
    rms = (rms / samples as f64).map(f64::sqrt);
    // Measurement noise: 1 % of each joint's RMS torque.
    for (s, t) in taus.iter().enumerate() {
        for j in 0..6 {
            tau[6 * s + j] = t[j] + 0.01 * rms[j] * noise.gaussian();
        }
    }

    // Columns that are identically zero do not act on τ: those parameters cannot be
    // identified (they only enter through other parameters, e.g. p2 inside p4).
    let active: Vec<usize> = (0..REGRESSOR_LEN)
        .filter(|&c| y.column(c).amax() > 0.0)
        .collect();
    let ya = y.select_columns(&active);
    // Scale columns to unit norm before the SVD so that units do not decide the rank.
    let norms: Vec<f64> = (0..ya.ncols()).map(|c| ya.column(c).norm()).collect();
    let mut ys = ya.clone();
    for (c, n) in norms.iter().enumerate() {
        ys.column_mut(c).scale_mut(1.0 / n);
    }
    let svd = ys.svd(true, true);
    let cond = svd.singular_values.max() / svd.singular_values.min();
    let est_scaled = svd.solve(&tau, 1e-12).expect("SVD solve");
    println!(
        "regressor: {} rows × {} columns, {} act on τ; condition number {cond:.1e}\n",
        y.nrows(),
        REGRESSOR_LEN,
        active.len()
    );
    println!(
        "{:<6} {:>14} {:>14} {:>10}",
        "param", "true", "estimated", "rel. err"
    );
    for c in 0..REGRESSOR_LEN {
        match active.iter().position(|&a| a == c) {
            Some(k) => {
                let est = est_scaled[k] / norms[k];
                let err = (est - pi_true[c]).abs() / pi_true[c].abs().max(1e-12);
                println!(
                    "{:<6} {:>14.6e} {:>14.6e} {:>10.2e}",
                    REGRESSOR_PARAMS[c], pi_true[c], est, err
                );
            }
            None => println!(
                "{:<6} {:>14.6e} {:>14} {:>10}",
                REGRESSOR_PARAMS[c], pi_true[c], "—", "not identifiable"
            ),
        }
    }
    let residual =
        (&ya * DVector::from_iterator(
            active.len(),
            (0..active.len()).map(|k| est_scaled[k] / norms[k]),
        ) - &tau)
            .norm()
            / tau.norm();
    println!("\nrelative torque residual {residual:.2e} (noise level 1e-2)");
}
