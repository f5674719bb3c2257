//! Linear-axis calibration of one measurement: the fit of `Φ` and of the offset-plus-residual
//! trend `B^or(t)` such that `B^c ≈ Φ (B^r − B^or(t))` (sections 2.2.1 and 9 of the report).

use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use std::ops::Range;

use super::EngineError;
use super::decompose::{Decomposition, decompose};
use super::frame::CoilAxis;
use super::samples::{Moments, Samples, mean, runs, settled};

/// Highest supported order of the offset trend polynomial.
pub const MAX_TREND_ORDER: usize = 3;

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
    /// block's first sample by at most this [nT].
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

/// Residual `B^c − Φ B^m` of the fitted model per axis [nT].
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
    /// Coefficients `b_k` of `B^or` in scaled time `τ = (t − t_centre) / half_span` [enT].
    pub b_or_scaled_coefficients: Vec<Vector3<f64>>,
    /// Centre of the fitted time span [s].
    pub time_centre_s: f64,
    /// Half the fitted time span [s].
    pub time_half_span_s: f64,
    /// Mean of `B^or(t)` over all samples of the file [enT].
    pub b_or_mean_ent: Vector3<f64>,
    /// Standard deviation of the raw data in every used block [enT], as min / mean / max.
    pub raw_std_ent: Stats3,
    /// Residuals of the model over the used samples [nT].
    pub model_error_nt: ModelError,
    /// Covariance of each row of `Φ` (one 3×3 matrix per coil-frame output axis), from the
    /// residual variance and the least-squares normal matrix. The report prints none.
    pub phi_row_covariance: [Matrix3<f64>; 3],
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Median duration of the blocks with a non-zero field [s]; `None` without any.
    pub field_duration_s: Option<f64>,
    /// Samples that entered the fit.
    pub samples_used: usize,
    /// Blocks of constant field that entered the fit.
    pub blocks_used: usize,
    /// Condition number of the column-scaled design matrix.
    pub condition_number: f64,
}

impl LinearCalibration {
    /// `B^or` at recorder time `t_s` [enT].
    pub fn b_or_at(&self, t_s: f64) -> Vector3<f64> {
        let tau = (t_s - self.time_centre_s) / self.time_half_span_s;
        let mut power = 1.0;
        let mut sum = Vector3::zeros();
        for b in &self.b_or_scaled_coefficients {
            sum += b * power;
            power *= tau;
        }
        sum
    }

    /// Standard deviation of every element of `Φ`, from [`Self::phi_row_covariance`].
    pub fn phi_std(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.phi_row_covariance[r][(c, c)].max(0.0).sqrt())
    }
}

/// Blocks of constant applied field, as index ranges into the samples.
pub fn field_blocks(samples: &Samples, tolerance_nt: f64) -> Vec<Range<usize>> {
    runs(&samples.field_nt, |a, b| (a - b).amax() <= tolerance_nt)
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
    if samples.len() < n_params + 1 {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration",
            got: samples.len(),
            needed: n_params + 1,
        });
    }

    let dt = samples.median_dt_s().unwrap_or(0.0);
    let blocks = field_blocks(samples, options.step_tolerance_nt);
    let used: Vec<_> = blocks
        .iter()
        .map(|b| settled(&samples.t_s, b.clone(), options.settle_s))
        .filter(|b| !b.is_empty())
        .collect();
    if used.is_empty() {
        let longest_s = blocks
            .iter()
            .map(|b| samples.t_s[b.end - 1] - samples.t_s[b.start] + dt)
            .fold(0.0, f64::max);
        return Err(EngineError::NoSettledBlock {
            settle_s: options.settle_s,
            longest_s,
        });
    }
    let n_used: usize = used.iter().map(|b| b.len()).sum();
    if n_used < n_params + 1 {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration after dropping the settle time",
            got: n_used,
            needed: n_params + 1,
        });
    }

    check_excitation(samples, &used)?;

    let t_first = samples.t_s[used[0].start];
    let t_last = samples.t_s[used[used.len() - 1].end - 1];
    let time_centre_s = 0.5 * (t_first + t_last);
    let time_half_span_s = 0.5 * (t_last - t_first);
    if time_half_span_s <= 0.0 {
        return Err(EngineError::TooFewSamples {
            analysis: "offset trend (the used samples span no time)",
            got: n_used,
            needed: n_params + 1,
        });
    }
    let raw_scale = used
        .iter()
        .flat_map(|b| samples.raw_ent[b.clone()].iter())
        .map(|v| v.amax())
        .fold(0.0, f64::max)
        .max(1.0);

    // Augmented design [B^r / scale, τ⁰ … τⁿ | B^c], column-major, one row per used sample.
    let n_cols = n_params + 3;
    let mut design = DMatrix::<f64>::zeros(n_used, n_cols);
    {
        let data = design.as_mut_slice();
        let mut row = 0;
        for block in &used {
            for i in block.clone() {
                let raw = samples.raw_ent[i] / raw_scale;
                let bc = r_nom * samples.field_nt[i];
                let tau = (samples.t_s[i] - time_centre_s) / time_half_span_s;
                for axis in 0..3 {
                    data[axis * n_used + row] = raw[axis];
                    data[(n_params + axis) * n_used + row] = bc[axis];
                }
                let mut power = 1.0;
                for k in 0..n_poly {
                    data[(3 + k) * n_used + row] = power;
                    power *= tau;
                }
                row += 1;
            }
        }
    }
    let r = design.qr().unpack_r();
    let r11 = r.view((0, 0), (n_params, n_params)).into_owned();
    let r12 = r.view((0, n_params), (n_params, 3)).into_owned();

    let condition_number = scaled_condition_number(&r11);
    if !(condition_number.is_finite() && condition_number <= MAX_CONDITION_NUMBER) {
        return Err(EngineError::IllConditioned {
            condition: condition_number,
        });
    }
    let solution = r11
        .solve_upper_triangular(&r12)
        .ok_or(EngineError::IllConditioned {
            condition: condition_number,
        })?;

    // Row i of Φ: the coefficients of the raw columns for output axis i.
    let phi = Matrix3::from_fn(|row, col| solution[(col, row)] / raw_scale);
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

    // Residuals B^c − Φ (B^r − B^or(t)) and raw block scatter over the used samples.
    let mut residual = Moments::default();
    let mut res_max = Vector3::repeat(f64::NEG_INFINITY);
    let mut res_min = Vector3::repeat(f64::INFINITY);
    let mut block_std = Vec::with_capacity(used.len());
    for block in &used {
        block_std.push(Moments::of(&samples.raw_ent[block.clone()]).std());
        for i in block.clone() {
            let tau = (samples.t_s[i] - time_centre_s) / time_half_span_s;
            let mut power = 1.0;
            let mut trend = Vector3::zeros();
            for d in &trend_d {
                trend += d * power;
                power *= tau;
            }
            let e = r_nom * samples.field_nt[i] - phi * samples.raw_ent[i] - trend;
            residual.push(&e);
            res_max = res_max.sup(&e);
            res_min = res_min.inf(&e);
        }
    }
    let model_error_nt = ModelError {
        std: residual.std(),
        max: res_max,
        min: res_min,
    };
    let raw_std_ent = stats3(&block_std);

    // Parameter covariance: s_i² (R11ᵀ R11)⁻¹, restricted to the raw columns and unscaled.
    let dof = (n_used - n_params) as f64;
    let r11_inv = r11
        .clone()
        .try_inverse()
        .ok_or(EngineError::IllConditioned {
            condition: condition_number,
        })?;
    let normal_inv = &r11_inv * r11_inv.transpose();
    let rss = Vector3::from_fn(|axis, _| {
        let tail = r.view((n_params, n_params + axis), (r.nrows() - n_params, 1));
        tail.norm_squared()
    });
    let phi_row_covariance = [0, 1, 2].map(|axis| {
        let variance = rss[axis] / dof;
        Matrix3::from_fn(|a, b| variance * normal_inv[(a, b)] / (raw_scale * raw_scale))
    });

    let b_or_mean_ent = {
        let mut power_means = vec![0.0; n_poly];
        for &t in &samples.t_s {
            let tau = (t - time_centre_s) / time_half_span_s;
            let mut power = 1.0;
            for m in power_means.iter_mut() {
                *m += power;
                power *= tau;
            }
        }
        let n = samples.len() as f64;
        b_or_scaled_coefficients
            .iter()
            .zip(&power_means)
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
        field_duration_s: field_duration_s(samples, &blocks, options.step_tolerance_nt, dt),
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
fn check_excitation(samples: &Samples, used: &[Range<usize>]) -> Result<(), EngineError> {
    let mut n = 0.0;
    let mut mean = Vector3::zeros();
    for block in used {
        for f in &samples.field_nt[block.clone()] {
            n += 1.0;
            mean += f;
        }
    }
    mean /= n;
    let mut scatter = Matrix3::zeros();
    for block in used {
        for f in &samples.field_nt[block.clone()] {
            let d = f - mean;
            scatter += d * d.transpose();
        }
    }
    let eigen = SymmetricEigen::new(scatter / n);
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

/// Median duration of the non-zero field blocks, each lasting from its first sample to the
/// next block's first sample (the last one: to its last sample plus one sample period).
fn field_duration_s(
    samples: &Samples,
    blocks: &[Range<usize>],
    tolerance_nt: f64,
    dt: f64,
) -> Option<f64> {
    let mut durations: Vec<f64> = blocks
        .iter()
        .filter(|b| samples.field_nt[b.start].amax() > tolerance_nt)
        .map(|b| {
            let end = samples
                .t_s
                .get(b.end)
                .copied()
                .unwrap_or(samples.t_s[b.end - 1] + dt);
            end - samples.t_s[b.start]
        })
        .collect();
    if durations.is_empty() {
        return None;
    }
    let mid = durations.len() / 2;
    let (_, m, _) = durations.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}
