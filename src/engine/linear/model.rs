//! The linear model and its fit's results: the options, `Φ` with its decomposition and
//! covariance, the `B^or(t)` polynomial on its scaled time base, the model error and the limits.

use super::MAX_TREND_ORDER;
use super::blocks::scan_blocks;
use crate::engine::decompose::Decomposition;
use crate::engine::samples::{Samples, settled};
use nalgebra::{Matrix3, Vector3};
use std::ops::Range;

/// Parameters of the largest design: three raw columns and the trend's coefficients.
pub(super) const MAX_PARAMS: usize = 3 + MAX_TREND_ORDER + 1;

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

/// Maps recorder time onto `τ ∈ [−1, 1]` over the fitted span, so the trend's powers stay of
/// order one.
#[derive(Debug, Clone, Copy)]
pub(super) struct TimeScale {
    pub(super) centre_s: f64,
    pub(super) half_span_s: f64,
    pub(super) inverse_half_span: f64,
}

impl TimeScale {
    pub(crate) fn new(centre_s: f64, half_span_s: f64) -> Self {
        TimeScale {
            centre_s,
            half_span_s,
            inverse_half_span: 1.0 / half_span_s,
        }
    }

    pub(crate) fn scaled(&self, t_s: f64) -> f64 {
        (t_s - self.centre_s) * self.inverse_half_span
    }
}

/// `Σ_k c_k τ^k`.
pub(super) fn polynomial(coefficients: &[Vector3<f64>], tau: f64) -> Vector3<f64> {
    let mut power = 1.0;
    let mut sum = Vector3::zeros();
    for c in coefficients {
        sum += c * power;
        power *= tau;
    }
    sum
}

/// The settled part of a block of constant field.
pub(super) struct UsedBlock {
    pub(super) range: Range<usize>,
    /// The field, where every sample of the block carries exactly the same value.
    pub(super) constant_field: Option<Vector3<f64>>,
}
