//! Linear-axis calibration of one measurement: the fit of `Φ` and of the offset-plus-residual
//! trend `B^or(t)` such that `B^c ≈ Φ (B^r − B^or(t))` (sections 2.2.1 and 9 of the report).

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};
use std::ops::Range;

use super::EngineError;
use super::decompose::{Decomposition, decompose};
use super::frame::CoilAxis;
use super::samples::{Moments, Samples, mean, settled};

pub use super::limits::MAX_TREND_ORDER;
use super::limits::linear_min_samples;

/// Parameters of the largest design: three raw columns and the trend's coefficients.
const MAX_PARAMS: usize = 3 + MAX_TREND_ORDER + 1;

/// A column-scaled design whose condition number exceeds this is not trusted. A LIN program
/// of the report gives about 2 to 20; two sensor outputs that carry the same signal give 10⁶
/// and more.
pub const MAX_CONDITION_NUMBER: f64 = 1e4;

/// The applied field must vary in every direction of coil space: the ratio of the largest to
/// the smallest rms excursion of `B^FLD` about its mean (the condition number of the centred
/// field design) may not exceed this. The LIN program gives 1; a program that leaves one axis
/// at zero gives infinity. A sensor axis that only sees cross-talk would otherwise be fitted
/// to noise.
pub const MAX_EXCITATION_CONDITION: f64 = 1e3;

/// Settings of a linear calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearOptions {
    /// Order `n` of the offset trend `B^or(t) = Σ b_k t^k`, 0 to 3 (the report uses 2).
    pub trend_order: usize,
    /// Seconds dropped at the start of every block of constant field (step transients).
    pub settle_s: f64,
    /// Two samples belong to the same block while every field component differs from the
    /// block's first sample by at most this \[nT\].
    pub step_tolerance_nt: f64,
}

impl Default for LinearOptions {
    fn default() -> Self {
        LinearOptions {
            trend_order: 2,
            settle_s: 2.0,
            step_tolerance_nt: 0.5,
        }
    }
}

/// Minimum, mean and maximum of a per-axis statistic over blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats3 {
    /// Smallest value per axis.
    pub min: Vector3<f64>,
    /// Mean value per axis.
    pub mean: Vector3<f64>,
    /// Largest value per axis.
    pub max: Vector3<f64>,
}

/// Residual `B^c − Φ B^m` of the fitted model per axis \[nT\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelError {
    /// Standard deviation per axis.
    pub std: Vector3<f64>,
    /// Largest residual per axis.
    pub max: Vector3<f64>,
    /// Smallest (most negative) residual per axis.
    pub min: Vector3<f64>,
}

/// The result of a linear calibration of one measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearCalibration {
    /// `Φ` and its parts `R_nom`, `ρ`, `ω`, `σ`.
    pub decomposition: Decomposition,
    /// Order of the fitted offset trend.
    pub trend_order: usize,
    /// Coefficients `b_k` of `B^or` in scaled time `τ = (t − t_centre) / half_span` \[enT\].
    pub b_or_scaled_coefficients: Vec<Vector3<f64>>,
    /// Centre of the fitted time span \[s\].
    pub time_centre_s: f64,
    /// Half the fitted time span \[s\].
    pub time_half_span_s: f64,
    /// Mean of `B^or(t)` over all samples of the file \[enT\].
    pub b_or_mean_ent: Vector3<f64>,
    /// Standard deviation of the raw data in every used block \[enT\], as min / mean / max.
    pub raw_std_ent: Stats3,
    /// Residuals of the model over the used samples \[nT\].
    pub model_error_nt: ModelError,
    /// Covariance of each row of `Φ` (one 3×3 matrix per coil-frame output axis), from the
    /// residual variance and the least-squares normal matrix. The report prints none.
    pub phi_row_covariance: [Matrix3<f64>; 3],
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// How long each field is applied to the fit \[s\]: the dwell less the settle time, which
    /// is what the report prints as "Fields applied for 24.0 s" (a 25 s dwell with 1 s
    /// settled); `None` without a block of non-zero field.
    pub field_duration_s: Option<f64>,
    /// Median duration of the blocks with a non-zero field \[s\]: the program's dwell as
    /// recorded; `None` without any.
    pub field_dwell_s: Option<f64>,
    /// Samples that entered the fit.
    pub samples_used: usize,
    /// Blocks of constant field that entered the fit.
    pub blocks_used: usize,
    /// Condition number of the column-scaled design matrix.
    pub condition_number: f64,
}

impl LinearCalibration {
    /// `B^or` at recorder time `t_s` \[enT\].
    pub fn b_or_at(&self, t_s: f64) -> Vector3<f64> {
        let time = TimeScale::new(self.time_centre_s, self.time_half_span_s);
        polynomial(&self.b_or_scaled_coefficients, time.scaled(t_s))
    }

    /// Standard deviation of every element of `Φ`, from [`Self::phi_row_covariance`].
    pub fn phi_std(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.phi_row_covariance[r][(c, c)].max(0.0).sqrt())
    }

    /// The model's residuals `B^c − Φ (B^r − B^or(t))` \[nT\], `B^c = R_nom B^FLD`, at every
    /// sample the fit used (settled samples of the field blocks), as (sample index, residual):
    /// what the report plots as model quality over time and against each field axis.
    /// `samples` and `options` must be those the calibration was fitted with.
    pub fn residuals_nt(
        &self,
        samples: &Samples,
        options: &LinearOptions,
    ) -> Vec<(usize, Vector3<f64>)> {
        let phi = &self.decomposition.phi;
        let r_nom = &self.decomposition.r_nom;
        scan_blocks(samples, options.step_tolerance_nt)
            .into_iter()
            .flat_map(|b| settled(&samples.t_s, b.range, options.settle_s))
            .map(|i| {
                let t = samples.t_s[i];
                let model = phi * (samples.raw_ent[i] - self.b_or_at(t));
                (i, r_nom * samples.field_nt[i] - model)
            })
            .collect()
    }
}

/// Blocks of constant applied field, as index ranges into the samples.
pub fn field_blocks(samples: &Samples, tolerance_nt: f64) -> Vec<Range<usize>> {
    scan_blocks(samples, tolerance_nt)
        .into_iter()
        .map(|b| b.range)
        .collect()
}

/// A block of constant field and whether every sample in it carries exactly the first
/// sample's field (the usual case: the facility records the set value of each step).
struct FieldBlock {
    range: Range<usize>,
    exact: bool,
}

fn scan_blocks(samples: &Samples, tolerance_nt: f64) -> Vec<FieldBlock> {
    let field = &samples.field_nt;
    let mut blocks = Vec::new();
    let mut start = 0;
    let mut exact = true;
    for i in 1..field.len() {
        if field[i] == field[start] {
            continue;
        }
        if (field[i] - field[start]).amax() <= tolerance_nt {
            exact = false;
            continue;
        }
        blocks.push(FieldBlock {
            range: start..i,
            exact,
        });
        start = i;
        exact = true;
    }
    if !field.is_empty() {
        blocks.push(FieldBlock {
            range: start..field.len(),
            exact,
        });
    }
    blocks
}

/// Fits `Φ` and `B^or(t)` to one measurement taken in a position with nominal rotation
/// `r_nom`, and decomposes `Φ`.
pub fn calibrate_linear(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, EngineError> {
    if options.trend_order > MAX_TREND_ORDER {
        return Err(EngineError::InvalidArgument(format!(
            "offset trend order {} is not supported: use 0 to {MAX_TREND_ORDER}",
            options.trend_order
        )));
    }
    if !(options.settle_s.is_finite() && options.settle_s >= 0.0) {
        return Err(EngineError::InvalidArgument(format!(
            "settle time {} s must be a non-negative number of seconds",
            options.settle_s
        )));
    }
    if !(options.step_tolerance_nt.is_finite() && options.step_tolerance_nt >= 0.0) {
        return Err(EngineError::InvalidArgument(
            "the step tolerance must be a non-negative number of nT".into(),
        ));
    }
    samples.validate()?;
    let n_poly = options.trend_order + 1;
    let n_params = 3 + n_poly;
    let needed = linear_min_samples(options.trend_order);
    if samples.len() < needed {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration",
            got: samples.len(),
            needed,
        });
    }

    let scanned = scan_blocks(samples, options.step_tolerance_nt);
    let used: Vec<UsedBlock> = scanned
        .iter()
        .map(|b| UsedBlock {
            range: settled(&samples.t_s, b.range.clone(), options.settle_s),
            constant_field: b.exact.then(|| samples.field_nt[b.range.start]),
        })
        .filter(|b| !b.range.is_empty())
        .collect();
    let blocks: Vec<Range<usize>> = scanned.into_iter().map(|b| b.range).collect();
    if used.is_empty() {
        let longest_s = blocks
            .iter()
            .map(|b| block_duration_s(samples, b))
            .fold(0.0, f64::max);
        return Err(EngineError::NoSettledBlock {
            settle_s: options.settle_s,
            longest_s,
        });
    }
    let n_used: usize = used.iter().map(|b| b.range.len()).sum();
    if n_used < needed {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration after dropping the settle time",
            got: n_used,
            needed,
        });
    }

    check_excitation(samples, &used)?;

    let t_first = samples.t_s[used[0].range.start];
    let t_last = samples.t_s[used[used.len() - 1].range.end - 1];
    let time_centre_s = 0.5 * (t_first + t_last);
    let time_half_span_s = 0.5 * (t_last - t_first);
    if time_half_span_s <= 0.0 {
        return Err(EngineError::TooFewSamples {
            analysis: "offset trend (the used samples span no time)",
            got: n_used,
            needed,
        });
    }
    let time = TimeScale::new(time_centre_s, time_half_span_s);
    let (r, block_std) = block_qr(samples, r_nom, &used, &time, n_poly);
    let r11 = r.view((0, 0), (n_params, n_params)).into_owned();
    let r12 = r.view((0, n_params), (n_params, 3)).into_owned();

    let condition_number = scaled_condition_number(&r11);
    if !(condition_number.is_finite() && condition_number <= MAX_CONDITION_NUMBER) {
        return Err(EngineError::IllConditioned {
            condition: condition_number,
        });
    }
    let ill_conditioned = EngineError::IllConditioned {
        condition: condition_number,
    };
    let solution = r11
        .solve_upper_triangular(&r12)
        .ok_or_else(|| ill_conditioned.clone())?;

    // Row i of Φ: the coefficients of the raw columns for output axis i.
    let phi = Matrix3::from_fn(|row, col| solution[(col, row)]);
    // B^c = Φ B^r + Σ d_k τ^k  ⇒  B^or(τ) = −Φ⁻¹ Σ d_k τ^k.
    let phi_inv = phi
        .try_inverse()
        .ok_or_else(|| EngineError::SingularTransfer("the fitted Φ cannot be inverted".into()))?;
    let trend_d: Vec<Vector3<f64>> = (0..n_poly)
        .map(|k| Vector3::from_fn(|axis, _| solution[(3 + k, axis)]))
        .collect();
    let b_or_scaled_coefficients: Vec<Vector3<f64>> =
        trend_d.iter().map(|d| -(phi_inv * d)).collect();

    let decomposition = decompose(&phi, r_nom)?;
    let dwell_s = field_dwell_s(samples, &blocks, options.step_tolerance_nt);

    // Residuals B^c − Φ (B^r − B^or(t)) over the used samples. Their mean is zero (the
    // design holds the constant column), so their standard deviation follows from the
    // residual sums of squares in R; the pass finds the extremes.
    let model_error_nt = model_error(
        samples, r_nom, &phi, &trend_d, &used, &time, &r, n_params, n_used,
    );
    let raw_std_ent = stats3(&block_std);

    // Parameter covariance: s_i² (R11ᵀ R11)⁻¹, restricted to the raw columns.
    let dof = (n_used - n_params) as f64;
    let r11_inv = r11.clone().try_inverse().ok_or(ill_conditioned)?;
    let normal_inv = &r11_inv * r11_inv.transpose();
    let rss = Vector3::from_fn(|axis, _| {
        r.view((n_params, n_params + axis), (r.nrows() - n_params, 1))
            .norm_squared()
    });
    let phi_row_covariance = [0, 1, 2].map(|axis| {
        let variance = rss[axis] / dof;
        Matrix3::from_fn(|a, b| variance * normal_inv[(a, b)])
    });

    let b_or_mean_ent = {
        // Mean of τ^k over every sample of the file, k = 0 … 3 (all four are cheap).
        let power_sums = samples
            .t_s
            .iter()
            .fold([0.0; MAX_TREND_ORDER + 1], |acc, &t| {
                let tau = time.scaled(t);
                let tau2 = tau * tau;
                [
                    acc[0] + 1.0,
                    acc[1] + tau,
                    acc[2] + tau2,
                    acc[3] + tau2 * tau,
                ]
            });
        let n = samples.len() as f64;
        b_or_scaled_coefficients
            .iter()
            .zip(&power_sums)
            .map(|(b, m)| b * (m / n))
            .sum()
    };

    Ok(LinearCalibration {
        decomposition,
        trend_order: options.trend_order,
        b_or_scaled_coefficients,
        time_centre_s,
        time_half_span_s,
        b_or_mean_ent,
        raw_std_ent,
        model_error_nt,
        phi_row_covariance,
        mean_sensor_temperature_c: mean(&samples.t_sensor_c),
        field_duration_s: dwell_s.map(|d| (d - options.settle_s).max(0.0)),
        field_dwell_s: dwell_s,
        samples_used: n_used,
        blocks_used: used.len(),
        condition_number,
    })
}

/// Condition number of `R` after scaling its columns to unit length (the columns of `R` have
/// the lengths of the design's columns).
fn scaled_condition_number(r: &DMatrix<f64>) -> f64 {
    let mut scaled = r.clone();
    for mut col in scaled.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col /= norm;
        } else {
            return f64::INFINITY;
        }
    }
    let sv = scaled.singular_values();
    let max = sv.max();
    let min = sv.min();
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// Checks that the applied field varied in every direction of coil space, naming the coil
/// axis (or direction) that was never excited.
fn check_excitation(samples: &Samples, used: &[UsedBlock]) -> Result<(), EngineError> {
    // Scatter of the field about the first used sample (shifted sums), a constant block at
    // once.
    let shift = samples.field_nt[used[0].range.start];
    let mut n = 0.0;
    let mut sum = Vector3::zeros();
    let mut sum_outer = Matrix3::zeros();
    for block in used {
        match block.constant_field {
            Some(f) => {
                let count = block.range.len() as f64;
                let d = f - shift;
                n += count;
                sum += d * count;
                sum_outer += d * d.transpose() * count;
            }
            None => {
                for f in &samples.field_nt[block.range.clone()] {
                    let d = f - shift;
                    n += 1.0;
                    sum += d;
                    sum_outer += d * d.transpose();
                }
            }
        }
    }
    let mean = sum / n;
    let scatter = sum_outer / n - mean * mean.transpose();
    let eigen = SymmetricEigen::new(scatter);
    let (weakest, weakest_variance) = eigen
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, v)| (i, v.max(0.0)))
        .unwrap_or((0, 0.0));
    let strongest_variance = eigen.eigenvalues.max().max(0.0);
    let condition = if weakest_variance > 0.0 {
        (strongest_variance / weakest_variance).sqrt()
    } else {
        f64::INFINITY
    };
    if condition <= MAX_EXCITATION_CONDITION {
        return Ok(());
    }
    let direction = eigen.eigenvectors.column(weakest).into_owned();
    let (axis_index, component) = direction
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(i, c)| (i, c.abs()))
        .unwrap_or((0, 0.0));
    if component > 0.99 {
        Err(EngineError::AxisNotExcited {
            axis: CoilAxis::ALL[axis_index],
            condition,
        })
    } else {
        Err(EngineError::DirectionNotExcited {
            direction: [direction.x, direction.y, direction.z],
            condition,
        })
    }
}

fn stats3(values: &[Vector3<f64>]) -> Stats3 {
    let n = values.len().max(1) as f64;
    Stats3 {
        min: values
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v)),
        mean: values.iter().sum::<Vector3<f64>>() / n,
        max: values
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v)),
    }
}

/// Residual extremes from one pass over the used samples, and the residual standard
/// deviation `√(RSS / (n − 1))` from the QR factor.
#[allow(clippy::too_many_arguments)]
fn model_error(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    phi: &Matrix3<f64>,
    trend_d: &[Vector3<f64>],
    used: &[UsedBlock],
    time: &TimeScale,
    r: &DMatrix<f64>,
    n_params: usize,
    n_used: usize,
) -> ModelError {
    // Trend coefficients padded to the highest order, so the loop has constant bounds.
    let mut trend = [[0.0; 3]; MAX_TREND_ORDER + 1];
    for (k, d) in trend_d.iter().enumerate() {
        trend[k] = [d.x, d.y, d.z];
    }
    let phi_rows = [0, 1, 2].map(|a| [phi[(a, 0)], phi[(a, 1)], phi[(a, 2)]]);
    let inverse_half_span = time.inverse_half_span;
    let mut max = [f64::NEG_INFINITY; 3];
    let mut min = [f64::INFINITY; 3];
    let mut extremes = |bc: Vector3<f64>, t_s: f64, raw: &Vector3<f64>| {
        let tau = (t_s - time.centre_s) * inverse_half_span;
        for a in 0..3 {
            let c = &trend;
            let d = c[0][a] + tau * (c[1][a] + tau * (c[2][a] + tau * c[3][a]));
            let p = phi_rows[a];
            let e = bc[a] - (p[0] * raw.x + p[1] * raw.y + p[2] * raw.z) - d;
            if e > max[a] {
                max[a] = e;
            }
            if e < min[a] {
                min[a] = e;
            }
        }
    };
    for block in used {
        let range = block.range.clone();
        let times = &samples.t_s[range.clone()];
        let raws = &samples.raw_ent[range.clone()];
        match block.constant_field {
            Some(field) => {
                let bc = r_nom * field;
                for (t, raw) in times.iter().zip(raws) {
                    extremes(bc, *t, raw);
                }
            }
            None => {
                let fields = &samples.field_nt[range];
                for ((t, raw), field) in times.iter().zip(raws).zip(fields) {
                    extremes(r_nom * field, *t, raw);
                }
            }
        }
    }
    let std = Vector3::from_fn(|a, _| {
        let rss = r
            .view((n_params, n_params + a), (r.nrows() - n_params, 1))
            .norm_squared();
        (rss / (n_used as f64 - 1.0).max(1.0)).sqrt()
    });
    ModelError {
        std,
        max: max.into(),
        min: min.into(),
    }
}

/// Duration of a block: from its first sample to the next block's first sample (the last
/// block: to its last sample plus one of its own sample periods).
fn block_duration_s(samples: &Samples, block: &Range<usize>) -> f64 {
    let t = &samples.t_s;
    let end = match t.get(block.end) {
        Some(next) => *next,
        None if block.len() > 1 => {
            t[block.end - 1] + (t[block.end - 1] - t[block.start]) / (block.len() - 1) as f64
        }
        None => t[block.end - 1],
    };
    end - t[block.start]
}

/// Median duration of the blocks with a non-zero field.
fn field_dwell_s(samples: &Samples, blocks: &[Range<usize>], tolerance_nt: f64) -> Option<f64> {
    let mut durations: Vec<f64> = blocks
        .iter()
        .filter(|b| samples.field_nt[b.start].amax() > tolerance_nt)
        .map(|b| block_duration_s(samples, b))
        .collect();
    if durations.is_empty() {
        return None;
    }
    let mid = durations.len() / 2;
    let (_, m, _) = durations.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Maps recorder time onto `τ ∈ [−1, 1]` over the fitted span, so the trend's powers stay of
/// order one.
#[derive(Debug, Clone, Copy)]
struct TimeScale {
    centre_s: f64,
    inverse_half_span: f64,
}

impl TimeScale {
    fn new(centre_s: f64, half_span_s: f64) -> Self {
        TimeScale {
            centre_s,
            inverse_half_span: 1.0 / half_span_s,
        }
    }

    fn scaled(&self, t_s: f64) -> f64 {
        (t_s - self.centre_s) * self.inverse_half_span
    }
}

/// `Σ_k c_k τ^k`.
fn polynomial(coefficients: &[Vector3<f64>], tau: f64) -> Vector3<f64> {
    let mut power = 1.0;
    let mut sum = Vector3::zeros();
    for c in coefficients {
        sum += c * power;
        power *= tau;
    }
    sum
}

/// The settled part of a block of constant field.
struct UsedBlock {
    range: Range<usize>,
    /// The field, where every sample of the block carries exactly the same value.
    constant_field: Option<Vector3<f64>>,
}

/// One block's share of the least-squares problem: a square matrix `Z` with `ZᵀZ = AᵀA` for
/// the block's rows `A` of the augmented design, and the scatter of its raw data.
struct BlockFactor {
    z: DMatrix<f64>,
    raw_std_ent: Vector3<f64>,
}

/// Sums over one block in local, centred coordinates: raw output relative to the block's
/// first sample `r = B^r − B^r₀`, and time `s = τ − τ_b` relative to the block's centre.
struct LocalSums {
    n: usize,
    /// Σ r rᵀ.
    rr: Matrix3<f64>,
    /// Σ r s^j, one column per power j.
    rs: [Vector3<f64>; MAX_TREND_ORDER + 1],
    /// Σ s^p for p = 0 … 2·MAX_TREND_ORDER.
    s_powers: [f64; 2 * MAX_TREND_ORDER + 1],
}

/// The triangular factor `R` of the QR decomposition of the augmented design
/// `[B^r, τ⁰ … τⁿ | B^c]` over the used samples (one row per sample), computed block by block
/// as a tall-skinny QR: every block contributes a small factor `Z_b = Q_bᵀ A_b`, the factors
/// are stacked and decomposed by Householder QR, which gives the `R` of the whole design up to
/// row signs. The raw scatter of every block comes out of the same pass.
///
/// Each block's factor is found in local coordinates, raw output relative to its first sample
/// and time relative to its centre, where the columns are nearly orthogonal (condition number
/// near 1 after scaling, against 10⁴ and more in global coordinates): there the Cholesky
/// factor of the scaled Gram matrix is as accurate as a Householder factor at a fraction of
/// the cost (CholeskyQR), and the exact change of basis back to `[B^r, τ⁰ … τⁿ]` is a small
/// matrix product. Within a block of constant field the `B^c` columns are multiples of the `τ⁰`
/// column, so their part of `Z_b` follows from it and their residual is zero. A block whose
/// field varies, or whose local Gram matrix is not positive definite, is decomposed by
/// Householder QR directly.
fn block_qr(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    used: &[UsedBlock],
    time: &TimeScale,
    n_poly: usize,
) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
    let n_params = 3 + n_poly;
    let n_cols = n_params + 3;
    let mut stacked_rows: Vec<f64> = Vec::with_capacity(used.len() * n_cols * n_cols);
    let mut n_stacked = 0;
    let mut raw_std = Vec::with_capacity(used.len());
    for block in used {
        let factor = block
            .constant_field
            .and_then(|f| local_factor(samples, &block.range, time, n_poly, &(r_nom * f)))
            .unwrap_or_else(|| householder_factor(samples, r_nom, &block.range, time, n_poly));
        for row in factor.z.row_iter() {
            stacked_rows.extend(row.iter());
        }
        n_stacked += factor.z.nrows();
        raw_std.push(factor.raw_std_ent);
    }
    let stacked = DMatrix::from_row_slice(n_stacked, n_cols, &stacked_rows);
    let r = stacked.qr().unpack_r();
    let r = if r.nrows() == n_cols {
        r
    } else {
        // Fewer stacked rows than columns: pad with zero rows so the residual block exists.
        let mut padded = DMatrix::zeros(n_cols, n_cols);
        padded.view_mut((0, 0), (r.nrows(), n_cols)).copy_from(&r);
        padded
    };
    (r, raw_std)
}

fn local_sums(
    samples: &Samples,
    block: &Range<usize>,
    tau_centre: f64,
    time: &TimeScale,
    n_poly: usize,
) -> LocalSums {
    // Dispatch on the trend order so the inner loops have constant bounds and unroll.
    match n_poly {
        1 => local_sums_for::<1>(samples, block, tau_centre, time),
        2 => local_sums_for::<2>(samples, block, tau_centre, time),
        3 => local_sums_for::<3>(samples, block, tau_centre, time),
        _ => local_sums_for::<4>(samples, block, tau_centre, time),
    }
}

fn local_sums_for<const N_POLY: usize>(
    samples: &Samples,
    block: &Range<usize>,
    tau_centre: f64,
    time: &TimeScale,
) -> LocalSums {
    let raw0 = samples.raw_ent[block.start];
    // Σ r rᵀ as its six distinct elements xx, xy, xz, yy, yz, zz.
    let mut rr = [0.0; 6];
    let mut rs = [Vector3::zeros(); MAX_TREND_ORDER + 1];
    let mut s_powers = [0.0; 2 * MAX_TREND_ORDER + 1];
    let raw = &samples.raw_ent[block.clone()];
    let t = &samples.t_s[block.clone()];
    for (v, &t) in raw.iter().zip(t) {
        let r = v - raw0;
        let s = time.scaled(t) - tau_centre;
        rr[0] += r.x * r.x;
        rr[1] += r.x * r.y;
        rr[2] += r.x * r.z;
        rr[3] += r.y * r.y;
        rr[4] += r.y * r.z;
        rr[5] += r.z * r.z;
        let mut power = 1.0;
        for (p, sum) in s_powers.iter_mut().enumerate().take(2 * N_POLY - 1) {
            *sum += power;
            if p < N_POLY {
                rs[p] += r * power;
            }
            power *= s;
        }
    }
    LocalSums {
        n: block.len(),
        rr: Matrix3::new(
            rr[0], rr[1], rr[2], rr[1], rr[3], rr[4], rr[2], rr[4], rr[5],
        ),
        rs,
        s_powers,
    }
}

/// A block's factor from the Cholesky factor of its local Gram matrix; `None` where that
/// matrix is not numerically positive definite.
fn local_factor(
    samples: &Samples,
    block: &Range<usize>,
    time: &TimeScale,
    n_poly: usize,
    bc: &Vector3<f64>,
) -> Option<BlockFactor> {
    let n_params = 3 + n_poly;
    let n_cols = n_params + 3;
    let tau_centre =
        0.5 * (time.scaled(samples.t_s[block.start]) + time.scaled(samples.t_s[block.end - 1]));
    let sums = local_sums(samples, block, tau_centre, time, n_poly);

    let n = sums.n as f64;
    let raw_mean = sums.rs[0] / n;
    let raw_std_ent = if sums.n > 1 {
        Vector3::from_fn(|a, _| {
            ((sums.rr[(a, a)] - n * raw_mean[a] * raw_mean[a]) / (n - 1.0))
                .max(0.0)
                .sqrt()
        })
    } else {
        Vector3::zeros()
    };

    // Gram matrix of the local columns [r, s⁰ … sⁿ], padded to the largest design with unit
    // columns orthogonal to everything, so all the small matrices have a fixed size; the
    // padding only adds zero rows to the used columns of the factor.
    let used_column = |a: usize| a < n_params;
    let gram = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::from_fn(|a, b| {
        if !(used_column(a) && used_column(b)) {
            return if a == b { 1.0 } else { 0.0 };
        }
        match (a < 3, b < 3) {
            (true, true) => sums.rr[(a, b)],
            (true, false) => sums.rs[b - 3][a],
            (false, true) => sums.rs[a - 3][b],
            (false, false) => sums.s_powers[(a - 3) + (b - 3)],
        }
    });
    let scale = SVector::<f64, MAX_PARAMS>::from_fn(|a, _| gram[(a, a)].sqrt());
    if scale.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return None;
    }
    let scaled = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::from_fn(|a, b| {
        gram[(a, b)] / (scale[a] * scale[b])
    });
    let mut r_local = scaled.cholesky()?.l().transpose();
    for (b, d) in scale.iter().enumerate() {
        r_local.column_mut(b).scale_mut(*d);
    }
    let diagonal_ok = (0..n_params).all(|a| r_local[(a, a)].abs() > 1e-9 * scale[a]);
    if !diagonal_ok {
        return None;
    }

    // Back to global columns: B^r = r + B^r₀·s⁰ and τ^k = Σ_j C(k, j) τ_b^(k−j) s^j.
    let raw0 = samples.raw_ent[block.start];
    let mut basis = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::identity();
    for a in 0..3 {
        basis[(3, a)] = raw0[a];
    }
    for k in 0..n_poly {
        for j in 0..=k {
            basis[(3 + j, 3 + k)] = binomial(k, j) * tau_centre.powi((k - j) as i32);
        }
    }
    let z_params = r_local * basis;
    let z = DMatrix::from_fn(n_params, n_cols, |row, col| {
        if col < n_params {
            z_params[(row, col)]
        } else {
            r_local[(row, 3)] * bc[col - n_params]
        }
    });
    Some(BlockFactor { z, raw_std_ent })
}

/// A block's factor by Householder QR of its rows of the augmented design.
fn householder_factor(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    block: &Range<usize>,
    time: &TimeScale,
    n_poly: usize,
) -> BlockFactor {
    let n_params = 3 + n_poly;
    let n_cols = n_params + 3;
    let mut a = DMatrix::<f64>::zeros(block.len(), n_cols);
    for (row, i) in block.clone().enumerate() {
        let raw = samples.raw_ent[i];
        let bc = r_nom * samples.field_nt[i];
        let tau = time.scaled(samples.t_s[i]);
        let mut power = 1.0;
        for k in 0..n_poly {
            a[(row, 3 + k)] = power;
            power *= tau;
        }
        for axis in 0..3 {
            a[(row, axis)] = raw[axis];
            a[(row, n_params + axis)] = bc[axis];
        }
    }
    BlockFactor {
        z: a.qr().unpack_r(),
        raw_std_ent: Moments::of(&samples.raw_ent[block.clone()]).std(),
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}
