//! Linear-axis calibration of one measurement: the fit of `Φ` and of the offset-plus-residual
//! trend `B^or(t)` such that `B^c ≈ Φ (B^r − B^or(t))` (sections 2.2.1 and 9 of the report).

use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use std::ops::Range;

mod factor;
mod stream;

pub use stream::{DEFAULT_PIECE_SAMPLES, DEFAULT_RETAINED_SAMPLES, LinearStream, ResidualStream};

use crate::engine::EngineError;
use crate::engine::decompose::{Decomposition, decompose};
use crate::engine::frame::CoilAxis;
use crate::engine::samples::{Samples, mean, settled};
use factor::{block_qr, scaled_condition_number};

pub use crate::engine::limits::MAX_TREND_ORDER;
use crate::engine::limits::linear_min_samples;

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
    check_options(options)?;
    samples.validate()?;
    let n_poly = options.trend_order + 1;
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

    let mut excitation = Excitation::new(samples.field_nt[used[0].range.start]);
    for block in &used {
        match block.constant_field {
            Some(f) => excitation.push_constant(&f, block.range.len()),
            None => samples.field_nt[block.range.clone()]
                .iter()
                .for_each(|f| excitation.push(f)),
        }
    }
    excitation.check()?;

    let t_first = samples.t_s[used[0].range.start];
    let t_last = samples.t_s[used[used.len() - 1].range.end - 1];
    let time = fit_time_scale(t_first, t_last, n_used, needed)?;
    let (r, block_std) = block_qr(samples, r_nom, &used, &time, n_poly);
    let mut raw_std = StatsAccumulator::default();
    block_std.iter().for_each(|s| raw_std.push(s));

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
    let gathered = Gathered {
        r,
        time,
        n_used,
        blocks_used: used.len(),
        raw_std_ent: raw_std.stats(),
        dwell_s: field_dwell_s(samples, &blocks, options.step_tolerance_nt),
        mean_tau_powers: power_sums.map(|m| m / n),
        mean_sensor_temperature_c: mean(&samples.t_sensor_c),
    };
    let mut fitted = solve(gathered, r_nom, options)?;

    // The extremes of the residuals B^c − Φ (B^r − B^or(t)) over the used samples.
    for block in &used {
        let range = block.range.clone();
        let times = &samples.t_s[range.clone()];
        let raws = &samples.raw_ent[range.clone()];
        match block.constant_field {
            Some(field) => {
                let bc = r_nom * field;
                for (t, raw) in times.iter().zip(raws) {
                    fitted.extremes.push(&bc, *t, raw);
                }
            }
            None => {
                let fields = &samples.field_nt[range];
                for ((t, raw), field) in times.iter().zip(raws).zip(fields) {
                    fitted.extremes.push(&(r_nom * field), *t, raw);
                }
            }
        }
    }
    fitted.complete()
}

/// Checks the settings of a linear calibration.
fn check_options(options: &LinearOptions) -> Result<(), EngineError> {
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
    Ok(())
}

/// The fit's time scale over the used samples, from the first to the last; an error where
/// they span no time.
fn fit_time_scale(
    t_first: f64,
    t_last: f64,
    n_used: usize,
    needed: usize,
) -> Result<TimeScale, EngineError> {
    let half_span_s = 0.5 * (t_last - t_first);
    if half_span_s <= 0.0 {
        return Err(EngineError::TooFewSamples {
            analysis: "offset trend (the used samples span no time)",
            got: n_used,
            needed,
        });
    }
    Ok(TimeScale::new(0.5 * (t_first + t_last), half_span_s))
}

/// What a pass over the samples gathers for the fit.
struct Gathered {
    /// Triangular factor of the augmented design `[B^r, τ⁰ … τⁿ | B^c]` in the fit's time
    /// scale, `n_cols × n_cols`.
    r: DMatrix<f64>,
    time: TimeScale,
    n_used: usize,
    blocks_used: usize,
    raw_std_ent: Stats3,
    dwell_s: Option<f64>,
    /// Mean of `τ^k` over every sample of the file.
    mean_tau_powers: [f64; MAX_TREND_ORDER + 1],
    mean_sensor_temperature_c: f64,
}

/// A solved calibration whose residual extremes are still to be found by a pass over the
/// used samples.
struct Fitted {
    calibration: LinearCalibration,
    extremes: ResidualExtremes,
}

impl Fitted {
    /// The calibration, once every used sample has been through [`ResidualExtremes::push`].
    fn complete(mut self) -> Result<LinearCalibration, EngineError> {
        if self.extremes.count != self.calibration.samples_used {
            return Err(EngineError::InvalidArgument(format!(
                "the residual pass saw {} used samples where the fit used {}: the data changed between the passes",
                self.extremes.count, self.calibration.samples_used
            )));
        }
        self.calibration.model_error_nt.max = self.extremes.max.into();
        self.calibration.model_error_nt.min = self.extremes.min.into();
        Ok(self.calibration)
    }
}

/// Solves the least-squares problem whose factor a pass gathered, and decomposes `Φ`.
fn solve(
    gathered: Gathered,
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<Fitted, EngineError> {
    let Gathered {
        r, time, n_used, ..
    } = gathered;
    let n_poly = options.trend_order + 1;
    let n_params = 3 + n_poly;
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

    // Residuals B^c − Φ (B^r − B^or(t)) over the used samples. Their mean is zero (the
    // design holds the constant column), so their standard deviation follows from the
    // residual sums of squares in R; a pass finds the extremes.
    let rss = Vector3::from_fn(|axis, _| {
        r.view((n_params, n_params + axis), (r.nrows() - n_params, 1))
            .norm_squared()
    });
    let model_std = rss.map(|rss| (rss / (n_used as f64 - 1.0).max(1.0)).sqrt());

    // Parameter covariance: s_i² (R11ᵀ R11)⁻¹, restricted to the raw columns.
    let dof = (n_used - n_params) as f64;
    let r11_inv = r11.clone().try_inverse().ok_or(ill_conditioned)?;
    let normal_inv = &r11_inv * r11_inv.transpose();
    let phi_row_covariance = [0, 1, 2].map(|axis| {
        let variance = rss[axis] / dof;
        Matrix3::from_fn(|a, b| variance * normal_inv[(a, b)])
    });

    let b_or_mean_ent = b_or_scaled_coefficients
        .iter()
        .zip(&gathered.mean_tau_powers)
        .map(|(b, m)| b * *m)
        .sum();
    let extremes = ResidualExtremes::new(&phi, &trend_d, time);
    let dwell_s = gathered.dwell_s;
    Ok(Fitted {
        calibration: LinearCalibration {
            decomposition,
            trend_order: options.trend_order,
            b_or_scaled_coefficients,
            time_centre_s: time.centre_s,
            time_half_span_s: time.half_span_s,
            b_or_mean_ent,
            raw_std_ent: gathered.raw_std_ent,
            model_error_nt: ModelError {
                std: model_std,
                max: Vector3::repeat(f64::NEG_INFINITY),
                min: Vector3::repeat(f64::INFINITY),
            },
            phi_row_covariance,
            mean_sensor_temperature_c: gathered.mean_sensor_temperature_c,
            field_duration_s: dwell_s.map(|d| (d - options.settle_s).max(0.0)),
            field_dwell_s: dwell_s,
            samples_used: n_used,
            blocks_used: gathered.blocks_used,
            condition_number,
        },
        extremes,
    })
}

/// The largest and smallest residual `B^c − Φ B^r − Σ d_k τ^k` per axis, over the samples
/// pushed.
struct ResidualExtremes {
    /// Trend coefficients padded to the highest order, so the loop has constant bounds.
    trend: [[f64; 3]; MAX_TREND_ORDER + 1],
    phi_rows: [[f64; 3]; 3],
    time: TimeScale,
    max: [f64; 3],
    min: [f64; 3],
    count: usize,
}

impl ResidualExtremes {
    fn new(phi: &Matrix3<f64>, trend_d: &[Vector3<f64>], time: TimeScale) -> Self {
        let mut trend = [[0.0; 3]; MAX_TREND_ORDER + 1];
        for (k, d) in trend_d.iter().enumerate() {
            trend[k] = [d.x, d.y, d.z];
        }
        ResidualExtremes {
            trend,
            phi_rows: [0, 1, 2].map(|a| [phi[(a, 0)], phi[(a, 1)], phi[(a, 2)]]),
            time,
            max: [f64::NEG_INFINITY; 3],
            min: [f64::INFINITY; 3],
            count: 0,
        }
    }

    /// One used sample: coil field `bc` = `R_nom B^FLD`, time and raw output.
    #[inline]
    fn push(&mut self, bc: &Vector3<f64>, t_s: f64, raw: &Vector3<f64>) {
        let tau = (t_s - self.time.centre_s) * self.time.inverse_half_span;
        let c = &self.trend;
        for a in 0..3 {
            let d = c[0][a] + tau * (c[1][a] + tau * (c[2][a] + tau * c[3][a]));
            let p = self.phi_rows[a];
            let e = bc[a] - (p[0] * raw.x + p[1] * raw.y + p[2] * raw.z) - d;
            if e > self.max[a] {
                self.max[a] = e;
            }
            if e < self.min[a] {
                self.min[a] = e;
            }
        }
        self.count += 1;
    }
}

/// Scatter of the applied field over the used samples, for [`Excitation::check`].
struct Excitation {
    /// The first used sample's field: sums about it stay accurate.
    shift: Vector3<f64>,
    n: f64,
    sum: Vector3<f64>,
    sum_outer: Matrix3<f64>,
}

impl Excitation {
    fn new(shift: Vector3<f64>) -> Self {
        Excitation {
            shift,
            n: 0.0,
            sum: Vector3::zeros(),
            sum_outer: Matrix3::zeros(),
        }
    }

    /// `count` samples of one field.
    fn push_constant(&mut self, field: &Vector3<f64>, count: usize) {
        let count = count as f64;
        let d = field - self.shift;
        self.n += count;
        self.sum += d * count;
        self.sum_outer += d * d.transpose() * count;
    }

    fn push(&mut self, field: &Vector3<f64>) {
        let d = field - self.shift;
        self.n += 1.0;
        self.sum += d;
        self.sum_outer += d * d.transpose();
    }

    /// Checks that the applied field varied in every direction of coil space, naming the coil
    /// axis (or direction) that was never excited.
    fn check(&self) -> Result<(), EngineError> {
        let mean = self.sum / self.n;
        let scatter = self.sum_outer / self.n - mean * mean.transpose();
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
}

/// Minimum, mean and maximum per axis of values pushed one at a time.
#[derive(Debug, Clone, Copy)]
struct StatsAccumulator {
    n: usize,
    min: Vector3<f64>,
    sum: Vector3<f64>,
    max: Vector3<f64>,
}

impl Default for StatsAccumulator {
    fn default() -> Self {
        StatsAccumulator {
            n: 0,
            min: Vector3::repeat(f64::INFINITY),
            sum: Vector3::zeros(),
            max: Vector3::repeat(f64::NEG_INFINITY),
        }
    }
}

impl StatsAccumulator {
    fn push(&mut self, value: &Vector3<f64>) {
        self.n += 1;
        self.min = self.min.inf(value);
        self.sum += value;
        self.max = self.max.sup(value);
    }

    fn stats(&self) -> Stats3 {
        Stats3 {
            min: self.min,
            mean: self.sum / self.n.max(1) as f64,
            max: self.max,
        }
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
    median(&mut durations)
}

/// The median (the upper one of an even count); `None` for no values.
fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Maps recorder time onto `τ ∈ [−1, 1]` over the fitted span, so the trend's powers stay of
/// order one.
#[derive(Debug, Clone, Copy)]
struct TimeScale {
    centre_s: f64,
    half_span_s: f64,
    inverse_half_span: f64,
}

impl TimeScale {
    fn new(centre_s: f64, half_span_s: f64) -> Self {
        TimeScale {
            centre_s,
            half_span_s,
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
