//! Machine-readable results, shaped exactly like the entries of the results contract
//! (`docs/results.schema.json`). Field names are the contract's and never change; fields
//! beyond it (uncertainties, diagnostics of the fit) are added freely.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::engine::linear::{LinearCalibration, Stats3};
use crate::engine::offset::OffsetCalibration;

/// A 3×3 matrix as row-major nested arrays.
pub type Mat3 = [[f64; 3]; 3];

fn mat3(m: &Matrix3<f64>) -> Mat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[(r, c)]))
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Minimum, mean and maximum per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// The three misalignment angles [deg].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MisalignmentResult {
    /// `ξ_xy`.
    pub xy: f64,
    /// `ξ_xz`.
    pub xz: f64,
    /// `ξ_yz`.
    pub yz: f64,
}

/// Residuals of the model per axis [nT].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelErrorResult {
    /// Standard deviation.
    pub std: [f64; 3],
    /// Largest residual.
    pub max: [f64; 3],
    /// Smallest residual.
    pub min: [f64; 3],
}

/// A `linear` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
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
    /// `λ_x, μ_y, ν_z` [deg].
    pub rotation_angles_deg: [f64; 3],
    /// `ξ_xy, ξ_xz, ξ_yz` [deg].
    pub misalignment_deg: MisalignmentResult,
    /// Mean `B^or` over the file.
    pub b_or_mean_nt: [f64; 3],
    /// Order of the offset trend.
    pub offset_trend_order: usize,
    /// Duration of each field step [s].
    pub field_duration_s: f64,
    /// Standard deviation of the used raw data blocks [enT].
    pub raw_std_ent: Stats3Result,
    /// Model residuals [nT].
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
        LinearResult {
            id: id.to_string(),
            file: file.to_string(),
            mean_sensor_temperature_c: fit.mean_sensor_temperature_c,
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
            raw_std_ent: (&fit.raw_std_ent).into(),
            model_error_nt: ModelErrorResult {
                std: vec3(&fit.model_error_nt.std),
                max: vec3(&fit.model_error_nt.max),
                min: vec3(&fit.model_error_nt.min),
            },
            samples_used: fit.samples_used,
            phi_std: mat3(&fit.phi_std()),
            blocks_used: fit.blocks_used,
            condition_number: fit.condition_number,
        }
    }
}

/// A normal/turned pair as it appears in results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairResult {
    /// Sensor axis (`x`, `y`, `z`).
    pub axis: String,
    /// Normal position.
    pub normal: i64,
    /// Turned position.
    pub turned: i64,
}

/// Mean and scatter of one visited position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionResult {
    /// Position id.
    pub position: i64,
    /// Mean raw output [enT].
    pub mean_ent: [f64; 3],
    /// Sample standard deviation [enT].
    pub std_ent: [f64; 3],
    /// Settled samples.
    pub samples: usize,
}

/// An `offset` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OffsetResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Sensor offsets [enT].
    pub offset_ent: [f64; 3],
    /// Scatter of a single-sample offset estimate [enT] (the report's standard deviation).
    pub offset_std_ent: [f64; 3],
    /// Coil residual field in DUT coordinates [enT].
    pub residual_ent: [f64; 3],
    /// Beyond the contract: standard error of the offsets [enT].
    pub offset_sem_ent: [f64; 3],
    /// Beyond the contract: the pairs used.
    pub pairs: Vec<PairResult>,
    /// Beyond the contract: every visited position.
    pub positions: Vec<PositionResult>,
}

impl OffsetResult {
    /// The entry for an offset calculation of `file` by the step `id`.
    pub fn new(id: &str, file: &str, fit: &OffsetCalibration) -> Self {
        OffsetResult {
            id: id.to_string(),
            file: file.to_string(),
            mean_sensor_temperature_c: fit.mean_sensor_temperature_c,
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
        }
    }
}

/// One row of the amplitude table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmplitudeResult {
    /// Applied frequency [Hz].
    pub freq_hz: f64,
    /// Measured amplitude per axis [enT].
    pub ent: [f64; 3],
    /// Beyond the contract: why a segment's frequency was not used, per axis (`null` when used).
    pub excluded: [Option<String>; 3],
}

/// A `frequency` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrequencyResult {
    /// The analysis step's name.
    pub id: String,
    /// Measurement file as written in the campaign.
    pub file: String,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// Sampling frequency per axis [Hz].
    pub fs_hz: [f64; 3],
    /// Its standard deviation over the usable segments [Hz].
    pub fs_std_hz: [f64; 3],
    /// Mean over the axes [Hz].
    pub fs_mean_hz: f64,
    /// Standard deviation of the axis means [Hz].
    pub fs_mean_std_hz: f64,
    /// Corner frequency per axis [Hz].
    pub f3db_hz: [f64; 3],
    /// The amplitude table, in file order.
    pub amplitudes: Vec<AmplitudeResult>,
    /// Beyond the contract: how the corner was found (`crossing` or `fit`).
    pub corner_method: String,
    /// Beyond the contract: the nominal rate the aliases were placed with [Hz].
    pub nominal_rate_hz: f64,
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
            fs_hz: analysis.fs_hz,
            fs_std_hz: analysis.fs_std_hz,
            fs_mean_hz: analysis.fs_mean_hz,
            fs_mean_std_hz: analysis.fs_mean_std_hz,
            f3db_hz: analysis.f3db_hz,
            amplitudes: analysis
                .segments
                .iter()
                .map(|s| AmplitudeResult {
                    freq_hz: s.freq_hz,
                    ent: [0, 1, 2].map(|a| s.axes[a].amplitude_ent),
                    excluded: [0, 1, 2].map(|a| s.axes[a].excluded.as_ref().map(|e| e.to_string())),
                })
                .collect(),
            corner_method: match analysis.corner {
                crate::engine::frequency::CornerMethod::Crossing => "crossing".into(),
                crate::engine::frequency::CornerMethod::Fit => "fit".into(),
            },
            nominal_rate_hz: analysis.nominal_rate_hz,
        }
    }
}
