//! Least-squares estimates with uncertainty: ordinary and weighted least squares with a
//! standard deviation per parameter from the residual noise and (YᵀY)⁻¹, by Householder
//! transformations with the rank checked by the singular values (never by the normal
//! equations).
//!
//! One implementation serves a stacked regressor in memory
//! ([`ordinary_least_squares`](crate::estimate::ordinary_least_squares),
//! [`weighted_least_squares`](crate::estimate::weighted_least_squares)) and samples streamed
//! one at a time ([`Accumulator`](crate::estimate::Accumulator), for
//! 10^5 samples and more): each joint's rows [Y_j τ_j] are reduced as they arrive to an
//! upper-triangular factor R_j with R_jᵀR_j = [Y_j τ_j]ᵀ[Y_j τ_j] by Householder
//! reflections (orthogonal, so no condition number is squared), and every estimate is
//! solved from the six stacked factors, which have the residual of the full data for every
//! θ.

use nalgebra::{DMatrix, DVector, Dim, Matrix, RawStorage, Vector6};

/// A parameter whose relative standard deviation σ/|θ| is below this (5 %) is trustworthy:
/// its estimate is determined by the data, not by the noise.
pub const TRUSTWORTHY_RELATIVE_STD: f64 = 0.05;

/// Singular values of the column-scaled regressor below this fraction of the largest are
/// rank deficiency: the estimate would be noise amplified by more than 1e10.
const RANK_TOLERANCE: f64 = 1e-10;

/// Samples gathered before they are folded into the factors: enough for the inner loops to
/// run long, few enough to stay in cache.
const BLOCK: usize = 128;

/// A least-squares estimate θ̂ of τ = Y θ + noise.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// θ̂.
    pub values: DVector<f64>,
    /// The standard deviation of each θ̂_i: √(σ² · [(Yᵀ W Y)⁻¹]_ii), σ² the variance of the
    /// (weighted) residual with N − n degrees of freedom.
    pub std_dev: DVector<f64>,
    /// The root-mean-square residual τ − Y θ̂ of each joint (rows 6s + j are joint j + 1),
    /// in the units of τ, unweighted.
    pub residual_rms: Vector6<f64>,
    /// The per-joint noise standard deviations the rows were weighted by (all 1 for
    /// ordinary least squares).
    pub joint_noise: Vector6<f64>,
    /// The condition number of the (weighted) regressor with its columns scaled to unit
    /// norm (so that units do not enter it).
    pub condition: f64,
}

impl Estimate {
    /// σ_i / |θ̂_i| (infinite for an estimate of exactly 0).
    #[must_use]
    pub fn relative_std(&self) -> DVector<f64> {
        self.std_dev.zip_map(&self.values, |s, v| s / v.abs())
    }

    /// Whether θ̂_i is trustworthy: relative standard deviation below
    /// [`TRUSTWORTHY_RELATIVE_STD`].
    #[must_use]
    pub fn trustworthy(&self, i: usize) -> bool {
        self.std_dev[i] / self.values[i].abs() < TRUSTWORTHY_RELATIVE_STD
    }
}

/// Why there is no estimate.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum EstimateError {
    /// The number of rows of Y is not that of τ, or not a multiple of 6 (or a sample's
    /// regressor is not 6 × n).
    Shape {
        /// Rows of Y.
        rows: usize,
        /// Entries of τ.
        tau: usize,
    },
    /// Fewer rows than parameters plus one: no residual is left to estimate the noise from.
    TooFewSamples {
        /// Rows of Y.
        rows: usize,
        /// Parameters (columns of Y).
        params: usize,
    },
    /// A value of Y or τ is NaN or infinite.
    NonFinite {
        /// The row (0-based) of the first such value.
        row: usize,
    },
    /// A column of Y is zero, or the columns are (nearly) linearly dependent: the data does
    /// not excite every parameter.
    RankDeficient {
        /// A zero column, if one is the cause.
        zero_column: Option<usize>,
        /// The condition number of the column-scaled regressor.
        condition: f64,
        /// The columns taking part in the weakest direction (the right singular vector of
        /// the smallest singular value, entries above 0.1 in magnitude, largest first).
        weakest: Vec<usize>,
    },
}

impl core::fmt::Display for EstimateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EstimateError::Shape { rows, tau } => write!(
                f,
                "the regressor has {rows} rows and τ {tau} entries: both must be 6 per sample"
            ),
            EstimateError::TooFewSamples { rows, params } => write!(
                f,
                "{rows} rows for {params} parameters: least squares with a noise estimate needs more rows than parameters"
            ),
            EstimateError::NonFinite { row } => {
                write!(f, "row {row} of the regressor or τ is not finite")
            }
            EstimateError::RankDeficient {
                zero_column: Some(c),
                ..
            } => write!(
                f,
                "column {c} of the regressor is zero: the data does not excite that parameter"
            ),
            EstimateError::RankDeficient { condition, .. } => write!(
                f,
                "the regressor's columns are (nearly) dependent (condition number {condition:.1e}): the data does not excite every parameter"
            ),
        }
    }
}

impl core::error::Error for EstimateError {}

/// Ordinary least squares: θ̂ = argmin ‖Y θ − τ‖, σ² = ‖τ − Y θ̂‖² / (N − n).
///
/// Rows are stacked per sample: rows 6s…6s+5 are joints 1…6 of sample s. The σ's assume
/// the same noise on every row; when the joints' noise differs (it usually does: a torque
/// noise of 1 % is 100 N·m on a shoulder and 0.2 N·m on a wrist), they are wrong in both
/// directions and [`weighted_least_squares`] is the estimate to use.
///
/// # Errors
/// [`EstimateError`]: mismatched shapes, too few rows, non-finite values, or a regressor
/// that does not have full column rank.
pub fn ordinary_least_squares(
    y: &DMatrix<f64>,
    tau: &DVector<f64>,
) -> Result<Estimate, EstimateError> {
    Accumulator::of_stacked(y, tau)?.ordinary()
}

/// Weighted least squares with one weight per joint: each joint's rows are divided by its
/// noise standard deviation, estimated from the residual of the ordinary fit, and then once
/// more from the residual of the weighted fit (one iteration), so that a noisy joint does
/// not dominate the others and the σ's account for unequal noise.
///
/// # Errors
/// As [`ordinary_least_squares`].
pub fn weighted_least_squares(
    y: &DMatrix<f64>,
    tau: &DVector<f64>,
) -> Result<Estimate, EstimateError> {
    Accumulator::of_stacked(y, tau)?.weighted()
}

/// The least-squares data of many samples, reduced as they arrive to one upper-triangular
/// (n + 1) × (n + 1) factor per joint, so that memory does not grow with the samples.
///
/// ```
/// use dynamics_gen::estimate::Accumulator;
/// use dynamics_gen::nalgebra::{SMatrix, Vector6};
/// let mut acc = Accumulator::new(2);
/// for k in 0..10 {
///     let x = k as f64;
///     // Joint j's row: (1, x·(j + 1)); τ_j = 3 + 2·x·(j + 1).
///     let y = SMatrix::<f64, 6, 2>::from_fn(|j, c| if c == 0 { 1.0 } else { x * (j + 1) as f64 });
///     let tau = Vector6::from_fn(|j, _| 3.0 + 2.0 * x * (j + 1) as f64);
///     acc.push(&y, &tau).unwrap();
/// }
/// let e = acc.ordinary().unwrap();
/// assert!((e.values[0] - 3.0).abs() < 1e-12 && (e.values[1] - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct Accumulator {
    params: usize,
    /// Per joint: R_j, upper triangular, R_jᵀR_j = [Y_j τ_j]ᵀ[Y_j τ_j] of the folded rows.
    factors: Vec<DMatrix<f64>>,
    /// Per joint: rows not folded yet (`BLOCK` × (n + 1), the first `pending` used).
    buffer: Vec<DMatrix<f64>>,
    pending: usize,
    samples: usize,
}

impl Accumulator {
    /// No samples yet, for a regressor of `params` columns.
    #[must_use]
    pub fn new(params: usize) -> Self {
        Accumulator {
            params,
            factors: vec![DMatrix::zeros(params + 1, params + 1); 6],
            buffer: vec![DMatrix::zeros(BLOCK, params + 1); 6],
            pending: 0,
            samples: 0,
        }
    }

    /// The accumulator of a stacked regressor (rows 6s…6s+5 are sample s's joints 1…6).
    ///
    /// # Errors
    /// [`EstimateError::Shape`] and [`EstimateError::NonFinite`] (with the stacked row).
    pub fn of_stacked(y: &DMatrix<f64>, tau: &DVector<f64>) -> Result<Self, EstimateError> {
        if y.nrows() != tau.len() || !y.nrows().is_multiple_of(6) {
            return Err(EstimateError::Shape {
                rows: y.nrows(),
                tau: tau.len(),
            });
        }
        let mut acc = Accumulator::new(y.ncols());
        for s in 0..y.nrows() / 6 {
            let t = Vector6::from_fn(|j, _| tau[6 * s + j]);
            acc.push(&y.rows(6 * s, 6), &t)?;
        }
        Ok(acc)
    }

    /// The number of parameters (columns of the regressor).
    #[must_use]
    pub fn params(&self) -> usize {
        self.params
    }

    /// The number of samples pushed.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Adds one sample: its 6 × n regressor and its six torques.
    ///
    /// # Errors
    /// [`EstimateError::Shape`] for a regressor that is not 6 × n, and
    /// [`EstimateError::NonFinite`] naming the stacked row (6 · sample + joint) of a NaN or
    /// infinite value; the sample is not added then.
    pub fn push<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        y: &Matrix<f64, R, C, S>,
        tau: &Vector6<f64>,
    ) -> Result<(), EstimateError> {
        let n = self.params;
        if y.shape() != (6, n) {
            return Err(EstimateError::Shape {
                rows: y.nrows(),
                tau: 6,
            });
        }
        for j in 0..6 {
            if !tau[j].is_finite() || (0..n).any(|c| !y[(j, c)].is_finite()) {
                return Err(EstimateError::NonFinite {
                    row: 6 * self.samples + j,
                });
            }
        }
        for j in 0..6 {
            let b = &mut self.buffer[j];
            for c in 0..n {
                b[(self.pending, c)] = y[(j, c)];
            }
            b[(self.pending, n)] = tau[j];
        }
        self.pending += 1;
        self.samples += 1;
        if self.pending == BLOCK {
            self.flush();
        }
        Ok(())
    }

    /// Folds the pending rows into the factors.
    fn flush(&mut self) {
        for (r, b) in self.factors.iter_mut().zip(&mut self.buffer) {
            fold(r, b, self.pending);
        }
        self.pending = 0;
    }

    /// Every joint's factor with the pending rows folded in.
    fn folded(&self) -> Vec<DMatrix<f64>> {
        let mut f = self.clone();
        f.flush();
        f.factors
    }

    /// ‖τ_j − Y_j θ‖² of each joint, exactly (from the factors: ‖R_j (θ, −1)‖²).
    #[must_use]
    pub fn residuals(&self, theta: &DVector<f64>) -> Vector6<f64> {
        let x = DVector::from_fn(self.params + 1, |i, _| {
            if i < self.params { theta[i] } else { -1.0 }
        });
        let f = self.folded();
        Vector6::from_fn(|j, _| (&f[j] * &x).norm_squared())
    }

    /// [YᵀWY, YᵀWτ; τᵀWY, τᵀWτ] with joint j's rows divided by `noise[j]` (W = diag of
    /// 1/noise²): the (n + 1) × (n + 1) Gram matrix of the weighted data, for a solver that
    /// takes a quadratic objective (the physically consistent estimate).
    #[must_use]
    pub fn gram(&self, noise: &Vector6<f64>) -> DMatrix<f64> {
        let m = self.params + 1;
        let mut g = DMatrix::zeros(m, m);
        for (j, r) in self.folded().iter().enumerate() {
            g.gemm_tr(1.0 / (noise[j] * noise[j]), r, r, 1.0);
        }
        g
    }

    /// Ordinary least squares of the samples (see [`ordinary_least_squares`]).
    ///
    /// # Errors
    /// [`EstimateError::TooFewSamples`] and [`EstimateError::RankDeficient`].
    pub fn ordinary(&self) -> Result<Estimate, EstimateError> {
        self.solve(&Vector6::repeat(1.0))
    }

    /// Weighted least squares of the samples (see [`weighted_least_squares`]).
    ///
    /// # Errors
    /// As [`Accumulator::ordinary`].
    pub fn weighted(&self) -> Result<Estimate, EstimateError> {
        let ols = self.ordinary()?;
        let first = self.solve(&self.joint_noise(&ols))?;
        self.solve(&self.joint_noise(&first))
    }

    /// Each joint's noise standard deviation from an estimate's residual, with the N − n
    /// degrees of freedom shared among the joints in proportion to their rows.
    fn joint_noise(&self, e: &Estimate) -> Vector6<f64> {
        let rows = 6 * self.samples;
        let dof = (rows - self.params) as f64 / rows as f64;
        e.residual_rms
            .map(|r| (r / dof.sqrt()).max(f64::MIN_POSITIVE))
    }

    /// The estimate with rows of joint j divided by `noise[j]`.
    ///
    /// The six weighted factors are stacked (6(n + 1) rows with the residual of the full
    /// data for every θ), the columns of Y scaled to unit norm (D), so that units do not
    /// decide the rank; then Y_s = Q R by Householder QR, the rank checked by the singular
    /// values of R (those of Y_s), θ_s = R⁻¹ Qᵀ τ and (Y_sᵀ Y_s)⁻¹ = R⁻¹ R⁻ᵀ, without forming
    /// YᵀY (whose condition number is the square of Y's).
    pub fn solve(&self, noise: &Vector6<f64>) -> Result<Estimate, EstimateError> {
        let n = self.params;
        let rows = 6 * self.samples;
        if rows <= n {
            return Err(EstimateError::TooFewSamples { rows, params: n });
        }
        let f = self.folded();
        let m = n + 1;
        let mut ys = DMatrix::zeros(6 * m, n);
        let mut ts = DVector::zeros(6 * m);
        for (j, r) in f.iter().enumerate() {
            let w = 1.0 / noise[j];
            ys.view_mut((j * m, 0), (m, n))
                .copy_from(&(r.columns(0, n) * w));
            ts.rows_mut(j * m, m).copy_from(&(r.column(n) * w));
        }
        let mut scale = DVector::zeros(n);
        for c in 0..n {
            let norm = ys.column(c).norm();
            if norm == 0.0 {
                return Err(EstimateError::RankDeficient {
                    zero_column: Some(c),
                    condition: f64::INFINITY,
                    weakest: vec![c],
                });
            }
            scale[c] = norm;
            ys.column_mut(c).scale_mut(1.0 / norm);
        }
        let qr = ys.clone().qr();
        let mut qt_tau = ts.clone();
        qr.q_tr_mul(&mut qt_tau);
        let r = qr.r();
        // The singular values of R are those of Y_s: they decide the rank before R is
        // inverted.
        let s = r.singular_values();
        let (smax, smin) = (s.max(), s.min());
        let condition = smax / smin;
        // Written so that a NaN singular value counts as deficient too.
        let full_rank = smin > RANK_TOLERANCE * smax;
        let deficient = || EstimateError::RankDeficient {
            zero_column: None,
            condition,
            weakest: weakest_direction(&r),
        };
        if !full_rank {
            return Err(deficient());
        }
        // R⁻¹ by back substitution: θ_s = R⁻¹ Qᵀ τ and (Y_sᵀ Y_s)⁻¹ = R⁻¹ R⁻ᵀ.
        let r_inv = r
            .solve_upper_triangular(&DMatrix::identity(n, n))
            .ok_or_else(deficient)?;
        let theta_s = &r_inv * qt_tau.rows(0, n);
        let residual = &ts - &ys * &theta_s;
        let sigma2 = residual.norm_squared() / (rows - n) as f64;
        // diag(R⁻¹ R⁻ᵀ)_i is the squared norm of row i of R⁻¹.
        let diag = DVector::from_fn(n, |i, _| r_inv.row(i).norm_squared());
        let values = theta_s.component_div(&scale);
        let std_dev = DVector::from_fn(n, |i, _| (sigma2 * diag[i]).sqrt() / scale[i]);
        // The residual in τ's units: each joint's block of the weighted residual times its
        // noise.
        let residual_rms = Vector6::from_fn(|j, _| {
            (residual.rows(j * m, m).norm_squared() * noise[j] * noise[j] / self.samples as f64)
                .sqrt()
        });
        Ok(Estimate {
            values,
            std_dev,
            residual_rms,
            joint_noise: *noise,
            condition,
        })
    }
}

/// The columns with entries above 0.1 in the right singular vector of R's smallest singular
/// value, largest first.
fn weakest_direction(r: &DMatrix<f64>) -> Vec<usize> {
    let Some(v_t) = r.clone().svd(false, true).v_t else {
        return Vec::new();
    };
    let svd_values = r.singular_values();
    let lo = (0..svd_values.len())
        .min_by(|&a, &b| svd_values[a].total_cmp(&svd_values[b]))
        .unwrap_or(0);
    // nalgebra sorts the singular values in decreasing order: the last row of Vᵀ belongs
    // to the smallest one, as `lo` finds.
    let row = v_t.row(lo.min(v_t.nrows() - 1));
    let mut parts: Vec<(f64, usize)> = (0..row.len())
        .map(|k| (row[k].abs(), k))
        .filter(|(a, _)| *a > 0.1)
        .collect();
    parts.sort_by(|a, b| b.0.total_cmp(&a.0));
    parts.into_iter().map(|(_, k)| k).collect()
}

/// Folds the first `rows` rows of `block` into the upper-triangular `r` by Householder
/// reflections: afterwards rᵀr is the old rᵀr plus blockᵀblock (of those rows), exactly up
/// to rounding. Reflection k acts on row k of r and the block's rows only (r's rows below k
/// are zero in column k), so a block of B rows costs about 2·B·m² operations.
fn fold(r: &mut DMatrix<f64>, block: &mut DMatrix<f64>, rows: usize) {
    let m = r.ncols();
    let ld = block.nrows();
    let b = block.as_mut_slice();
    for k in 0..m {
        let (head, tail) = b.split_at_mut((k + 1) * ld);
        let vk = &head[k * ld..k * ld + rows];
        let alpha = r[(k, k)];
        let norm_b = dot(vk, vk).sqrt();
        if norm_b == 0.0 {
            continue;
        }
        let mu = alpha.hypot(norm_b);
        let beta = if alpha > 0.0 { -mu } else { mu };
        // v = (α − β, b_k), and H = 1 − v vᵀ / (β (β − α)) maps (α, b_k) onto (β, 0).
        let v0 = alpha - beta;
        let tau = 1.0 / (beta * (beta - alpha));
        for c in k + 1..m {
            let col = &mut tail[(c - k - 1) * ld..(c - k - 1) * ld + rows];
            let f = tau * (v0 * r[(k, c)] + dot(vk, col));
            r[(k, c)] -= f * v0;
            for (x, v) in col.iter_mut().zip(vk) {
                *x -= f * v;
            }
        }
        r[(k, k)] = beta;
    }
}

/// A dot product with four independent partial sums, which the compiler keeps in vector
/// registers.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}
