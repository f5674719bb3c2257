//! The solve and residual passes the in-memory and the streamed fit share: the gathered
//! normal equations, the excitation check, the solution with its covariance and the statistics
//! of the residuals.

use super::factor::scaled_condition_number;
use super::model::TimeScale;
use super::{MAX_CONDITION_NUMBER, MAX_EXCITATION_CONDITION, MAX_TREND_ORDER, ModelError, Stats3};
use crate::engine::decompose::decompose;
use crate::engine::frame::CoilAxis;
use crate::engine::{EngineError, LinearCalibration, LinearOptions};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};

/// Checks the settings of a linear calibration.
pub(super) fn check_options(options: &LinearOptions) -> Result<(), EngineError> {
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
pub(super) fn fit_time_scale(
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

/// One offset trend of a fit: the time scale of its run and the mean of `τ^k` over every
/// sample of the run's file.
pub(super) struct Trend {
    pub(super) time: TimeScale,
    pub(super) mean_tau_powers: [f64; MAX_TREND_ORDER + 1],
    /// Samples of the run's file, which weigh its `B^or` in the mean over the runs.
    pub(super) samples: usize,
}

/// What a pass over the samples gathers for the fit.
pub(super) struct Gathered {
    /// Triangular factor of the augmented design `[B^r, τ⁰ … τⁿ (per trend) | B^c]`, each
    /// trend in its run's time scale, `n_cols × n_cols`.
    pub(super) r: DMatrix<f64>,
    /// The trends, one per run (a single file has one).
    pub(super) trends: Vec<Trend>,
    pub(super) n_used: usize,
    pub(super) blocks_used: usize,
    pub(super) raw_std_ent: Stats3,
    pub(super) dwell_s: Option<f64>,
    pub(super) mean_sensor_temperature_c: f64,
}

/// One run's offset trend as solved: `B^or(τ) = Σ_k b_k τ^k` in its time scale, and its mean
/// over the run's file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTrend {
    /// `b_k` \[enT\], ascending.
    pub b_or_scaled_coefficients: Vec<Vector3<f64>>,
    /// Centre of the run's fitted span \[s, in its file's time\].
    pub time_centre_s: f64,
    /// Half of that span \[s\].
    pub time_half_span_s: f64,
    /// `B^or` averaged over every sample of the run's file \[enT\].
    pub b_or_mean_ent: Vector3<f64>,
}

/// A solved calibration whose residual extremes are still to be found by a pass over the
/// used samples.
pub(super) struct Fitted {
    calibration: LinearCalibration,
    /// The residual extremes of the first trend's run; a fit over several runs gathers each
    /// run's with [`Fitted::extremes_of`] and merges them.
    pub(super) extremes: ResidualExtremes,
    /// Every run's trend, in the order of [`Gathered::trends`].
    pub(super) trends: Vec<RunTrend>,
    trend_d: Vec<Vec<Vector3<f64>>>,
    times: Vec<TimeScale>,
}

impl Fitted {
    /// An empty pass of the residuals of run `index` (its trend and time scale).
    pub(super) fn extremes_of(&self, index: usize) -> ResidualExtremes {
        let phi = self.calibration.decomposition.phi;
        ResidualExtremes::new(&phi, &self.trend_d[index], self.times[index])
    }

    /// The calibration, once every used sample has been through [`ResidualExtremes::push`].
    pub(crate) fn complete(mut self) -> Result<LinearCalibration, EngineError> {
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
pub(super) fn solve(
    gathered: Gathered,
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<Fitted, EngineError> {
    let Gathered {
        r, n_used, trends, ..
    } = gathered;
    let n_poly = options.trend_order + 1;
    let n_params = 3 + trends.len() * n_poly;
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
    // Each trend's coefficients: the columns after Φ's, n_poly a trend.
    let trend_d: Vec<Vec<Vector3<f64>>> = (0..trends.len())
        .map(|g| {
            (0..n_poly)
                .map(|k| Vector3::from_fn(|axis, _| solution[(3 + g * n_poly + k, axis)]))
                .collect()
        })
        .collect();
    let run_trends: Vec<RunTrend> = trends
        .iter()
        .zip(&trend_d)
        .map(|(trend, d)| {
            let b: Vec<Vector3<f64>> = d.iter().map(|d| -(phi_inv * d)).collect();
            let b_or_mean_ent = b
                .iter()
                .zip(&trend.mean_tau_powers)
                .map(|(b, m)| b * *m)
                .sum();
            RunTrend {
                b_or_scaled_coefficients: b,
                time_centre_s: trend.time.centre_s,
                time_half_span_s: trend.time.half_span_s,
                b_or_mean_ent,
            }
        })
        .collect();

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

    // Over several runs, the mean of their B^or weighted by their files' samples.
    let b_or_mean_ent = match run_trends.as_slice() {
        [one] => one.b_or_mean_ent,
        all => {
            let total: usize = trends.iter().map(|t| t.samples).sum();
            all.iter()
                .zip(&trends)
                .map(|(r, t)| r.b_or_mean_ent * (t.samples as f64 / total.max(1) as f64))
                .sum()
        }
    };
    let first = &run_trends[0];
    let extremes = ResidualExtremes::new(&phi, &trend_d[0], trends[0].time);
    let dwell_s = gathered.dwell_s;
    Ok(Fitted {
        calibration: LinearCalibration {
            decomposition,
            trend_order: options.trend_order,
            b_or_scaled_coefficients: first.b_or_scaled_coefficients.clone(),
            time_centre_s: first.time_centre_s,
            time_half_span_s: first.time_half_span_s,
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
        times: trends.iter().map(|t| t.time).collect(),
        trends: run_trends,
        trend_d,
    })
}

/// The largest and smallest residual `B^c − Φ B^r − Σ d_k τ^k` per axis, over the samples
/// pushed.
#[derive(Clone)]
pub(super) struct ResidualExtremes {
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

    /// Takes in another run's extremes.
    pub(super) fn merge(&mut self, other: &ResidualExtremes) {
        for a in 0..3 {
            self.max[a] = self.max[a].max(other.max[a]);
            self.min[a] = self.min[a].min(other.min[a]);
        }
        self.count += other.count;
    }

    /// One used sample: coil field `bc` = `R_nom B^FLD`, time and raw output.
    #[inline]
    pub(crate) fn push(&mut self, bc: &Vector3<f64>, t_s: f64, raw: &Vector3<f64>) {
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
pub(super) struct Excitation {
    /// The first used sample's field: sums about it stay accurate.
    shift: Vector3<f64>,
    n: f64,
    sum: Vector3<f64>,
    sum_outer: Matrix3<f64>,
}

impl Excitation {
    pub(crate) fn new(shift: Vector3<f64>) -> Self {
        Excitation {
            shift,
            n: 0.0,
            sum: Vector3::zeros(),
            sum_outer: Matrix3::zeros(),
        }
    }

    /// `count` samples of one field.
    pub(crate) fn push_constant(&mut self, field: &Vector3<f64>, count: usize) {
        let count = count as f64;
        let d = field - self.shift;
        self.n += count;
        self.sum += d * count;
        self.sum_outer += d * d.transpose() * count;
    }

    pub(crate) fn push(&mut self, field: &Vector3<f64>) {
        let d = field - self.shift;
        self.n += 1.0;
        self.sum += d;
        self.sum_outer += d * d.transpose();
    }

    /// Checks that the applied field varied in every direction of coil space, naming the coil
    /// axis (or direction) that was never excited.
    pub(crate) fn check(&self) -> Result<(), EngineError> {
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
pub(super) struct StatsAccumulator {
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
    pub(crate) fn push(&mut self, value: &Vector3<f64>) {
        self.n += 1;
        self.min = self.min.inf(value);
        self.sum += value;
        self.max = self.max.sup(value);
    }

    pub(crate) fn stats(&self) -> Stats3 {
        Stats3 {
            min: self.min,
            mean: self.sum / self.n.max(1) as f64,
            max: self.max,
        }
    }
}
