//! Machine-readable results, shaped exactly like the entries of the results contract
//! (`docs/results.schema.json`). Field names are the contract's and never change; fields
//! beyond it (uncertainties, diagnostics of the fit) are added freely.

use nalgebra::{Matrix3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::engine::linear::{LinearCalibration, Stats3};
use crate::engine::offset::OffsetCalibration;
use crate::plan::uncertainty::Parts;

/// A 3×3 matrix as row-major nested arrays.
pub type Mat3 = [[f64; 3]; 3];

pub(super) fn mat3(m: &Matrix3<f64>) -> Mat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[(r, c)]))
}

/// A results matrix back as nalgebra's, for the computations that take a result's `Φ`.
pub fn matrix3(m: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Minimum, mean and maximum per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Stats3Result {
    /// Smallest per axis.
    pub min: [f64; 3],
    /// Mean per axis.
    pub mean: [f64; 3],
    /// Largest per axis.
    pub max: [f64; 3],
}

impl From<&Stats3> for Stats3Result {
    fn from(s: &Stats3) -> Self {
        Stats3Result {
            min: vec3(&s.min),
            mean: vec3(&s.mean),
            max: vec3(&s.max),
        }
    }
}

/// The three misalignment angles \[deg\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct MisalignmentResult {
    /// `ξ_xy`.
    pub xy: f64,
    /// `ξ_xz`.
    pub xz: f64,
    /// `ξ_yz`.
    pub yz: f64,
}

/// Residuals of the model per axis \[nT\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ModelErrorResult {
    /// Standard deviation.
    pub std: [f64; 3],
    /// Largest residual.
    pub max: [f64; 3],
    /// Smallest residual.
    pub min: [f64; 3],
}

/// A `linear` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LinearResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Beyond the contract: the mean over the file of each housekeeping channel a thermal fit
    /// over this step is against [°C], by channel (`T_ELEC`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub housekeeping_temperature_c: BTreeMap<String, f64>,
    /// Mounting position, where known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<serde_json::Value>,
    /// Nominal rotation.
    pub r_nom: Mat3,
    /// Transfer matrix `Φ`.
    pub phi: Mat3,
    /// `ω σ`.
    pub phi_reduced: Mat3,
    /// Sensitivities.
    pub sigma: [f64; 3],
    /// Orthogonalisation matrix.
    pub omega: Mat3,
    /// Rotation matrix.
    pub rho: Mat3,
    /// `det ρ`.
    pub rho_det: f64,
    /// `λ_x, μ_y, ν_z` \[deg\].
    pub rotation_angles_deg: [f64; 3],
    /// `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_deg: MisalignmentResult,
    /// Mean `B^or` over the file.
    pub b_or_mean_nt: [f64; 3],
    /// Order of the offset trend.
    pub offset_trend_order: usize,
    /// How long each field step was applied to the fit \[s\]: the dwell less the settle time,
    /// as the report prints it ("Fields applied for 24.0 s").
    pub field_duration_s: f64,
    /// The dwell of each field step as recorded \[s\].
    #[serde(default)]
    pub field_dwell_s: f64,
    /// Standard deviation of the used raw data blocks \[enT\].
    pub raw_std_ent: Stats3Result,
    /// Model residuals \[nT\].
    pub model_error_nt: ModelErrorResult,
    /// Samples that entered the fit.
    pub samples_used: usize,
    /// Beyond the contract: 1σ uncertainty of every element of `Φ`, from the residual
    /// variance and the least-squares normal matrix.
    pub phi_std: Mat3,
    /// Beyond the contract: blocks of constant field that entered the fit.
    pub blocks_used: usize,
    /// Beyond the contract: condition number of the column-scaled design.
    pub condition_number: f64,
    /// Beyond the contract: the fitted `B^or(t)` itself, so that the file calibrates samples
    /// at any time of the run (`fluxcamp apply`); the first run's where the step has several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_or_trend: Option<OffsetTrend>,
    /// Beyond the contract: each run of a calibration over several files, with the offset
    /// trend fitted to it; `file`, `b_or_trend` and `b_or_mean_nt` above are then the first
    /// run's file and trend and the mean over every run, weighted by its samples. Empty for a
    /// calibration of one file.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<LinearRun>,
    /// Beyond the contract: 1σ of `σ_x, σ_y, σ_z`, propagated from the covariance of `Φ`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_std: Option<[f64; 3]>,
    /// Beyond the contract: 1σ of `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_std_deg: Option<[f64; 3]>,
    /// Beyond the contract: 1σ of the rotation angles `λ, μ, ν` \[deg\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_angles_std_deg: Option<[f64; 3]>,
    /// Beyond the contract: the rotation relative to the nominal mounting, `R_nom ρ` (the
    /// mounting error; equal to `rho` where `r_nom` is the identity).
    #[serde(default)]
    pub mounting_rotation: Mat3,
    /// Beyond the contract: the angles between each nominal sensor axis and the actual one,
    /// from `mounting_rotation` as `rotation_angles_deg` is from `rho` \[deg\].
    #[serde(default)]
    pub mounting_rotation_angles_deg: [f64; 3],
    /// The residual-based 1σ of each element of `ρ`, `ω`, `Φ̃` and `R_nom ρ` and of `det ρ`,
    /// for the statistical part of a run with no noise model; not written, since the parts
    /// carry it.
    #[serde(skip)]
    #[schemars(skip)]
    pub derived_std: Option<crate::engine::decompose::DerivedMatrices>,
    /// Beyond the contract: the statistical part of the uncertainty, predicted from the design
    /// and the noise model (`noise_model`) as `plan --predict` gives it: what the noise does,
    /// which repeating the run shows. `sigma_std` and its kin are the other part, from this
    /// run's residuals, which the model's error dominates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistical: Option<serde_json::Value>,
    /// Beyond the contract: the reproducibility and systematic parts of the uncertainty,
    /// under the names of `statistical`, with each facility error's signed change.
    #[serde(flatten)]
    pub parts: Parts,
    /// Beyond the contract: the total 1σ, the quadrature of the statistical, reproducibility
    /// and systematic parts, under the same names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<serde_json::Value>,
}

/// One run of a linear calibration over several files: its file and its own offset trend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LinearRun {
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean `B^or` over the run's file \[enT\].
    pub b_or_mean_nt: [f64; 3],
    /// The run's fitted `B^or(t)`, in its file's time.
    pub b_or_trend: OffsetTrend,
    /// Mean sensor temperature over the run's file \[°C\].
    pub mean_sensor_temperature_c: f64,
    /// sha256 of the run's file as read (recorded data only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(pattern(r"^[0-9a-f]{64}$"))]
    pub file_sha256: Option<String>,
}

/// `B^or(t) = Σ_k b_k τ^k` with `τ = (t − time_centre_s) / time_half_span_s`, `t` the file's
/// time column \[s\]: the offset plus coil residual field over one run \[enT\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct OffsetTrend {
    /// Centre of the fitted time span \[s\].
    pub time_centre_s: f64,
    /// Half the fitted time span \[s\].
    pub time_half_span_s: f64,
    /// `b_0 … b_n`, each `[x, y, z]` \[enT\].
    pub coefficients_ent: Vec<[f64; 3]>,
}

impl OffsetTrend {
    /// `B^or` at the file's time `t_s` \[enT\].
    pub fn at(&self, t_s: f64) -> [f64; 3] {
        let tau = (t_s - self.time_centre_s) / self.time_half_span_s;
        let mut power = 1.0;
        let mut sum = [0.0; 3];
        for b in &self.coefficients_ent {
            for (s, b) in sum.iter_mut().zip(b) {
                *s += b * power;
            }
            power *= tau;
        }
        sum
    }
}

impl LinearResult {
    /// The entry for a linear calibration of `file` by the step `id`.
    pub fn new(
        id: &str,
        file: &str,
        position: Option<serde_json::Value>,
        fit: &LinearCalibration,
    ) -> Self {
        let d = &fit.decomposition;
        let uncertainty = crate::engine::propagate_linear_uncertainty(fit).ok();
        LinearResult {
            id: id.to_string(),
            file: file.to_string(),
            mean_sensor_temperature_c: fit.mean_sensor_temperature_c,
            housekeeping_temperature_c: BTreeMap::new(),
            position,
            r_nom: mat3(&d.r_nom),
            phi: mat3(&d.phi),
            phi_reduced: mat3(&d.phi_reduced),
            sigma: vec3(&d.sigma),
            omega: mat3(&d.omega),
            rho: mat3(&d.rho),
            rho_det: d.rho_det,
            rotation_angles_deg: vec3(&d.rotation_angles_deg),
            misalignment_deg: MisalignmentResult {
                xy: d.misalignment.xy_deg,
                xz: d.misalignment.xz_deg,
                yz: d.misalignment.yz_deg,
            },
            b_or_mean_nt: vec3(&fit.b_or_mean_ent),
            offset_trend_order: fit.trend_order,
            field_duration_s: fit.field_duration_s.unwrap_or(0.0),
            field_dwell_s: fit.field_dwell_s.unwrap_or(0.0),
            raw_std_ent: (&fit.raw_std_ent).into(),
            model_error_nt: ModelErrorResult {
                std: vec3(&fit.model_error_nt.std),
                max: vec3(&fit.model_error_nt.max),
                min: vec3(&fit.model_error_nt.min),
            },
            samples_used: fit.samples_used,
            phi_std: mat3(&fit.phi_std()),
            sigma_std: uncertainty.map(|u| vec3(&u.sigma)),
            misalignment_std_deg: uncertainty.map(|u| vec3(&u.misalignment_deg)),
            rotation_angles_std_deg: uncertainty.map(|u| vec3(&u.rotation_angles_deg)),
            derived_std: uncertainty.map(|u| u.derived),
            mounting_rotation: mat3(&d.mounting),
            mounting_rotation_angles_deg: vec3(&d.mounting_angles_deg),
            blocks_used: fit.blocks_used,
            condition_number: fit.condition_number,
            b_or_trend: Some(OffsetTrend {
                time_centre_s: fit.time_centre_s,
                time_half_span_s: fit.time_half_span_s,
                coefficients_ent: fit.b_or_scaled_coefficients.iter().map(vec3).collect(),
            }),
            runs: Vec::new(),
            statistical: None,
            parts: Parts::default(),
            total: None,
        }
    }
}

/// A normal/turned pair as it appears in results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PairResult {
    /// Sensor axis (`x`, `y`, `z`).
    pub axis: String,
    /// Normal position.
    pub normal: i64,
    /// Turned position.
    pub turned: i64,
}

/// Mean and scatter of one visited position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PositionResult {
    /// Position id.
    pub position: i64,
    /// Mean raw output \[enT\].
    pub mean_ent: [f64; 3],
    /// Sample standard deviation \[enT\].
    pub std_ent: [f64; 3],
    /// Settled samples.
    pub samples: usize,
}

/// An `offset` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct OffsetResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Beyond the contract: the mean over the file of each housekeeping channel a thermal fit
    /// over this step is against [°C], by channel (`T_ELEC`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub housekeeping_temperature_c: BTreeMap<String, f64>,
    /// Sensor offsets \[enT\].
    pub offset_ent: [f64; 3],
    /// Scatter of a single-sample offset estimate \[enT\] (the report's standard deviation).
    pub offset_std_ent: [f64; 3],
    /// Coil residual field in DUT coordinates \[enT\].
    pub residual_ent: [f64; 3],
    /// Beyond the contract: standard error of the offsets \[enT\].
    pub offset_sem_ent: [f64; 3],
    /// Beyond the contract: the pairs used.
    pub pairs: Vec<PairResult>,
    /// Beyond the contract: every visited position.
    pub positions: Vec<PositionResult>,
    /// Beyond the contract: how B_off was solved: `pairs` (the report's formula) or
    /// `least_squares` over every visited position (a mounting whose pairs do not flip exactly).
    #[serde(default = "pairs_method", skip_serializing_if = "is_pairs_method")]
    pub method: String,
    /// Beyond the contract: the statistical part of the uncertainty, predicted from the design
    /// and the noise model (`noise_model`), as `plan --predict` gives it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistical: Option<serde_json::Value>,
    /// Beyond the contract: the reproducibility and systematic parts of the uncertainty,
    /// under the names of `statistical`, with each facility error's signed change.
    #[serde(flatten)]
    pub parts: Parts,
    /// Beyond the contract: the total 1σ, the quadrature of the statistical, reproducibility
    /// and systematic parts, under the same names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<serde_json::Value>,
}

/// The offset method of results that do not name one.
fn pairs_method() -> String {
    "pairs".into()
}

/// Whether `method` is the report's pair formula, which results leave unsaid.
fn is_pairs_method(method: &str) -> bool {
    method == "pairs"
}

impl OffsetResult {
    /// The entry for an offset calculation of `file` by the step `id`.
    pub fn new(id: &str, file: &str, fit: &OffsetCalibration) -> Self {
        OffsetResult {
            id: id.to_string(),
            file: file.to_string(),
            mean_sensor_temperature_c: fit.mean_sensor_temperature_c,
            housekeeping_temperature_c: BTreeMap::new(),
            offset_ent: vec3(&fit.offset_ent),
            offset_std_ent: vec3(&fit.offset_std_ent),
            residual_ent: vec3(&fit.residual_ent),
            offset_sem_ent: vec3(&fit.offset_sem_ent),
            pairs: ["x", "y", "z"]
                .iter()
                .zip(&fit.pairs)
                .map(|(axis, p)| PairResult {
                    axis: axis.to_string(),
                    normal: p.normal,
                    turned: p.turned,
                })
                .collect(),
            positions: fit
                .positions
                .iter()
                .map(|p| PositionResult {
                    position: p.position,
                    mean_ent: vec3(&p.mean_ent),
                    std_ent: vec3(&p.std_ent),
                    samples: p.samples,
                })
                .collect(),
            method: match fit.method {
                crate::engine::OffsetMethod::Pairs => "pairs".into(),
                crate::engine::OffsetMethod::LeastSquares => "least_squares".into(),
            },
            statistical: None,
            parts: Parts::default(),
            total: None,
        }
    }
}

/// One row of the amplitude table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AmplitudeResult {
    /// Applied frequency \[Hz\].
    pub freq_hz: f64,
    /// Measured amplitude per axis \[enT\].
    pub ent: [f64; 3],
    /// Beyond the contract: why a segment's frequency was not used, by axis (`x`, `y`, `z`),
    /// for the axes that did not use it; absent when every axis used it.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub excluded: BTreeMap<String, String>,
}

/// What results written before the rule was recorded used.
fn unweighted() -> String {
    "unweighted".into()
}

/// A `frequency` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FrequencyResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Beyond the contract: the mean over the file of each housekeeping channel a thermal fit
    /// over this step is against [°C], by channel (`T_ELEC`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub housekeeping_temperature_c: BTreeMap<String, f64>,
    /// Sampling frequency per axis \[Hz\]; `null` for an axis that does not see the field.
    pub fs_hz: [Option<f64>; 3],
    /// Its standard deviation over the usable segments \[Hz\].
    pub fs_std_hz: [Option<f64>; 3],
    /// The axes combined by `fs_mean_rule` \[Hz\].
    pub fs_mean_hz: f64,
    /// Its spread: the inverse-variance mean's 1σ (`weighted`), or the standard deviation of
    /// the axis means (`unweighted`, the report's rule) \[Hz\].
    pub fs_mean_std_hz: f64,
    /// Beyond the contract: how the axes were combined, `weighted` or `unweighted`.
    #[serde(default = "unweighted")]
    pub fs_mean_rule: String,
    /// Corner frequency per axis \[Hz\]; `null` for an axis that does not see the field.
    pub f3db_hz: [Option<f64>; 3],
    /// The amplitude table, in file order.
    pub amplitudes: Vec<AmplitudeResult>,
    /// Beyond the contract: how the corner was found (`crossing` or `fit`).
    pub corner_method: String,
    /// Beyond the contract: what the amplitudes are normalised to, in words ("its 3 lowest
    /// frequencies", "1 Hz").
    #[serde(default)]
    pub normalisation: String,
    /// Beyond the contract: how far the corner can be trusted, where the sweep limits it (a
    /// plateau where the response has already fallen, a corner extrapolated past the sweep).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Beyond the contract: the nominal rate the aliases were placed with \[Hz\].
    pub nominal_rate_hz: f64,
    /// Beyond the contract: the timing delay per axis \[s\], how far the output lags the
    /// applied field, from its phase at the frequencies up to an eighth of the nominal rate;
    /// `null` for an axis that gives none.
    #[serde(default)]
    pub delay_s: [Option<f64>; 3],
    /// Beyond the contract: its 1σ \[s\], statistical (the phase fits' own, widened by the
    /// scatter between the segments where that is larger).
    #[serde(default)]
    pub delay_std_s: [Option<f64>; 3],
    /// Beyond the contract: the statistical part of the uncertainty, predicted from the design
    /// and the noise model (`noise_model`), as `plan --predict` gives it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistical: Option<serde_json::Value>,
    /// Beyond the contract: the reproducibility and systematic parts of the uncertainty,
    /// under the names of `statistical`, with each facility error's signed change.
    #[serde(flatten)]
    pub parts: Parts,
    /// Beyond the contract: the total 1σ, the quadrature of the statistical, reproducibility
    /// and systematic parts, under the same names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<serde_json::Value>,
}

impl FrequencyResult {
    /// The entry for a frequency analysis of `file` by the step `id`.
    pub fn new(
        id: &str,
        file: &str,
        analysis: &crate::engine::frequency::FrequencyAnalysis,
    ) -> Self {
        FrequencyResult {
            id: id.to_string(),
            file: file.to_string(),
            mean_sensor_temperature_c: analysis.mean_sensor_temperature_c,
            housekeeping_temperature_c: BTreeMap::new(),
            fs_hz: analysis.fs_hz,
            fs_std_hz: analysis.fs_std_hz,
            fs_mean_hz: analysis.fs_mean_hz,
            fs_mean_std_hz: analysis.fs_mean_std_hz,
            fs_mean_rule: format!("{:?}", analysis.rate_mean).to_lowercase(),
            f3db_hz: analysis.f3db_hz,
            amplitudes: analysis
                .segments
                .iter()
                .map(|s| AmplitudeResult {
                    freq_hz: s.freq_hz,
                    ent: [0, 1, 2].map(|a| s.axes[a].amplitude_ent),
                    excluded: ["x", "y", "z"]
                        .iter()
                        .zip(&s.axes)
                        .filter_map(|(axis, fit)| {
                            Some((axis.to_string(), fit.excluded.as_ref()?.to_string()))
                        })
                        .collect(),
                })
                .collect(),
            corner_method: match analysis.corner {
                crate::engine::frequency::CornerMethod::Crossing => "crossing".into(),
                crate::engine::frequency::CornerMethod::Fit => "fit".into(),
            },
            normalisation: crate::engine::frequency::normalisation_text(analysis.normalisation),
            notes: analysis.notes.clone(),
            nominal_rate_hz: analysis.nominal_rate_hz,
            delay_s: analysis.delay_s.map(|d| d.map(|(v, _)| v)),
            delay_std_s: analysis.delay_s.map(|d| d.map(|(_, s)| s)),
            statistical: None,
            parts: Parts::default(),
            total: None,
        }
    }
}

/// A measurement step's mean temperature over its file, in the channel a thermal fit over it
/// is against.
pub trait MeanTemperature {
    /// In housekeeping `channel`, or the sensor's temperature where `None`; `None` where the
    /// step did not read that channel.
    fn mean_temperature_c(&self, channel: Option<&str>) -> Option<f64>;
}

macro_rules! mean_temperature {
    ($($result:ty),*) => {$(
        impl MeanTemperature for $result {
            fn mean_temperature_c(&self, channel: Option<&str>) -> Option<f64> {
                match channel {
                    None => Some(self.mean_sensor_temperature_c),
                    Some(c) => self.housekeeping_temperature_c.get(c).copied(),
                }
            }
        }
    )*};
}
mean_temperature!(LinearResult, OffsetResult, FrequencyResult);
