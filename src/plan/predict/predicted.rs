//! What a prediction says of each step, under the names results.json uses: each kind's
//! predicted 1σ, and what is not predicted and why.
use crate::engine::predict::NoiseModel;
use serde::Serialize;
use std::collections::BTreeMap;

/// Where a prediction's noise model came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prediction {
    /// The noise model used.
    pub noise: NoiseModel,
    /// Where it came from, in words (the twin truth's file, and what `--noise` changed).
    pub noise_source: String,
    /// One entry per step of the plan, in its order.
    pub steps: Vec<StepPrediction>,
}

/// The prediction for one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepPrediction {
    /// The step's id.
    pub id: String,
    /// The predicted 1σ, named as `results.json` names the uncertainties.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted: Option<Predicted>,
    /// Why the step has no prediction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_predicted: Option<String>,
    /// The reproducibility and systematic parts, under the names of `predicted`.
    #[serde(flatten)]
    pub parts: crate::plan::uncertainty::Parts,
    /// The quadrature of the statistical part (`predicted`) and the other two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total: Option<serde_json::Value>,
}

/// The predicted statistical 1σ of one step, by its kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Predicted {
    /// A linear calibration.
    Linear(LinearPredicted),
    /// An offset calculation.
    Offset(OffsetPredicted),
    /// A frequency analysis.
    Frequency(FrequencyPredicted),
    /// A thermal fit.
    Thermal(ThermalPredicted),
}

/// The predicted 1σ of a thermal fit's coefficients.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThermalPredicted {
    /// Per quantity (named as `results.json` names it: `sigma`, `misalignment_deg`,
    /// `b_or_ent`, `b_off_ent`, `f3db_hz`) and axis, the 1σ of each coefficient, ascending powers of `T`.
    pub coefficient_std: BTreeMap<String, Vec<Vec<f64>>>,
    /// The inputs' temperatures \[°C\], in input order.
    pub temperatures_c: Vec<f64>,
}

/// The predicted statistical 1σ of an offset step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OffsetPredicted {
    /// 1σ of `B_off` \[enT\].
    pub offset_sem_ent: [f64; 3],
    /// 1σ of `B_res` \[enT\].
    pub residual_std_ent: [f64; 3],
    /// How `B_off` depends on the drift, for a thermal fit's covariance between runs.
    #[serde(skip)]
    pub offset_drift: crate::engine::predict::DriftLoading,
    /// Settled samples of each axis's two positions.
    pub samples_used: [usize; 3],
    /// The run's mean sensor temperature \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}

/// The predicted statistical 1σ of a frequency step's sampling frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyPredicted {
    /// 1σ of each axis's `f_s` \[Hz\]; `null` for an axis that will not see the field.
    pub fs_error_std_hz: [Option<f64>; 3],
    /// The expected spread of the segments' `f_s` about their mean, as `results.json`'s
    /// `fs_std_hz` \[Hz\].
    pub fs_std_hz: [Option<f64>; 3],
    /// Segments each axis will use.
    pub segments_used: [usize; 3],
    /// The sample rate the design is taken at \[Hz\]: the twin's true rate, or the declared.
    pub rate_hz: f64,
    /// Per segment of the program, in file order (as `results.json`'s `amplitudes`), the 1σ
    /// of its amplitude and of its response.
    pub amplitudes_std: Vec<AmplitudeStd>,
    /// The corner the design's response gives \[Hz\], where it crosses −3 dB below `f_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f3db_expected_hz: Option<[Option<f64>; 3]>,
    /// 1σ of the corner per axis \[Hz\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f3db_std_hz: Option<[Option<f64>; 3]>,
    /// The run's mean sensor temperature \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}

/// The predicted 1σ of one segment's amplitude, or why it is not predicted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AmplitudeStd {
    /// The applied frequency \[Hz\].
    pub freq_hz: f64,
    /// Why the amplitude is not predicted: the analysis fits no frequency to the segment, so
    /// its amplitude follows the rate the other segments give.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_predicted: Option<String>,
    /// 1σ of the amplitude per axis \[enT\], with the run's own departure of `σ` and `ξ`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ent: Option<[f64; 3]>,
    /// The noise's part alone \[enT\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_ent: Option<[f64; 3]>,
    /// 1σ of the amplitude over the plateau, which the corner is found from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<[f64; 3]>,
}

/// 1σ of each element of the matrices a linear step derives from `Φ`, and of `det ρ`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DerivedStd {
    /// 1σ of every element of `ρ`.
    pub rho_std: [[f64; 3]; 3],
    /// 1σ of every element of `ω`.
    pub omega_std: [[f64; 3]; 3],
    /// 1σ of every element of `Φ̃ = ω σ`.
    pub phi_reduced_std: [[f64; 3]; 3],
    /// 1σ of every element of the mounting rotation `R_nom ρ`.
    pub mounting_rotation_std: [[f64; 3]; 3],
    /// 1σ of `det ρ`.
    pub rho_det_std: f64,
}

/// The predicted statistical 1σ of a linear step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearPredicted {
    /// 1σ of every element of `Φ`.
    pub phi_std: [[f64; 3]; 3],
    /// 1σ of `σ_x, σ_y, σ_z`.
    pub sigma_std: [f64; 3],
    /// 1σ of `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_std_deg: [f64; 3],
    /// 1σ of the rotation angles \[deg\]; absent where an angle is too near 0 for a Gaussian
    /// spread (the nominal `Φ` of a campaign without a twin has none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation_angles_std_deg: Option<[f64; 3]>,
    /// 1σ of the matrices derived from `Φ`.
    #[serde(flatten)]
    pub derived_std: Box<DerivedStd>,
    /// 1σ of the run's mean `B^or` \[enT\].
    pub b_or_mean_std_ent: [f64; 3],
    /// How the mean `B^or` depends on the drift, for a thermal fit's covariance between runs.
    #[serde(skip)]
    pub b_or_drift: crate::engine::predict::DriftLoading,
    /// Samples the fit will use.
    pub samples_used: usize,
    /// The sensor temperature the expected `Φ` is taken at \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}
