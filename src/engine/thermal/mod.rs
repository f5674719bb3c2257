//! Thermal calibration over many steps (section 8.1 of the report): polynomials in the sensor
//! temperature of the parameters that single linear, offset and frequency steps produce.
//!
//! - linear (8.1.1): `σ_i(T)`, `ξ_ij(T)` \[deg\] and `B^or_i(T)` over the linear steps' mean
//!   sensor temperatures, with the first step's `ρ` and rotation angles as the "initial sensor
//!   rotation";
//! - offset (8.1.2): `B_off,i(T)`;
//! - frequency (8.1.3): `f_3dB,i(T)`, and the mean and standard deviation of the sample rate.
//!
//! Every polynomial is fitted by [`fit_polynomial`] on centred and scaled temperature
//! `τ = (T − T̄)/s` (an SVD of the design `[τ⁰ … τⁿ]`, never normal equations on raw powers)
//! and reported, like the report prints it, as ascending powers of `T` in °C: the exact linear
//! map of the binomial expansion carries the coefficients and their covariance over.
//!
//! Beyond the report: the 1σ uncertainty of every coefficient and the residual rms, and, for
//! every linear step, the uncertainty of `σ`, `ξ` and the rotation angles propagated from the
//! covariance of `Φ` ([`propagate_linear_uncertainty`]).
//!
//! An input that failed is left out and named in the result's `dropped`; when too few inputs
//! remain the error names the dropped ones.

use nalgebra::{Matrix3, Vector3};

use super::EngineError;
use super::frequency::FrequencyAnalysis;
use super::linear::LinearCalibration;
use super::offset::OffsetCalibration;

pub use super::limits::MAX_THERMAL_ORDER;

mod polynomial;
mod uncertainty;
pub use polynomial::{
    DroppedInput, MAX_THERMAL_CONDITION, PolynomialFit, fit_polynomial, scaled_to_celsius,
};
use polynomial::{fit3, prepare, residuals3};
pub use uncertainty::{LinearUncertainty, propagate_linear_uncertainty, propagate_phi_uncertainty};

/// One linear step of a thermal linear calibration: its values, their residuals from the
/// thermal model and their uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalLinearStep {
    /// The step's id.
    pub id: String,
    /// Mean sensor temperature of the step [°C].
    pub temperature_c: f64,
    /// Sensitivities of the step.
    pub sigma: Vector3<f64>,
    /// Misalignment angles `ξ_xy, ξ_xz, ξ_yz` of the step \[deg\].
    pub misalignment_deg: Vector3<f64>,
    /// Mean `B^or` of the step \[enT\].
    pub b_or_ent: Vector3<f64>,
    /// Rotation angles `λ, μ, ν` of the step \[deg\] ("sensor rotation during test").
    pub rotation_angles_deg: Vector3<f64>,
    /// Residual `σ − σ(T)` of the thermal model.
    pub sigma_residual: Vector3<f64>,
    /// Residual `ξ − ξ(T)` of the thermal model \[deg\].
    pub misalignment_residual_deg: Vector3<f64>,
    /// Residual `B^or − B^or(T)` of the thermal model \[enT\].
    pub b_or_residual_ent: Vector3<f64>,
    /// Smallest residual of the step's own field model \[nT\].
    pub model_error_min_nt: Vector3<f64>,
    /// Largest residual of the step's own field model \[nT\].
    pub model_error_max_nt: Vector3<f64>,
    /// Uncertainty of the step's `σ`, `ξ` and rotation angles from the covariance of its `Φ`;
    /// an error where the propagation failed (the fit does not depend on it).
    pub uncertainty: Result<LinearUncertainty, EngineError>,
}

/// The thermal calibration of the linear axes (8.1.1).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalLinear {
    /// Order of every polynomial.
    pub order: usize,
    /// `σ_x(T), σ_y(T), σ_z(T)`.
    pub sigma: [PolynomialFit; 3],
    /// `ξ_xy(T), ξ_xz(T), ξ_yz(T)` \[deg\].
    pub misalignment_deg: [PolynomialFit; 3],
    /// `B^or_x(T), B^or_y(T), B^or_z(T)` \[enT\], from each step's mean `B^or`.
    pub b_or_ent: [PolynomialFit; 3],
    /// Id of the first used step, whose rotation is the initial one.
    pub initial_step: String,
    /// "Calculated initial sensor rotation": `ρ` of the first used step.
    pub initial_rho: Matrix3<f64>,
    /// Initial rotation angles `λ, μ, ν` \[deg\], of the first used step.
    pub initial_rotation_angles_deg: Vector3<f64>,
    /// `det ρ` of the first used step.
    pub initial_rho_det: f64,
    /// Every used step, in input order (the order of the fits' residuals).
    pub steps: Vec<ThermalLinearStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `σ_i(T)`, `ξ_ij(T)` and `B^or_i(T)` of order `order` over the mean sensor
/// temperatures of the linear steps that succeeded; failed inputs are dropped and named.
pub fn thermal_linear(
    inputs: &[(String, Result<&LinearCalibration, String>)],
    order: usize,
) -> Result<ThermalLinear, EngineError> {
    thermal_linear_at(inputs, order, |_, c| c.mean_sensor_temperature_c)
}

/// [`thermal_linear`] against another temperature than the sensor's: each input's by its id
/// (the mean of a housekeeping channel over its file, the electronics').
pub fn thermal_linear_at(
    inputs: &[(String, Result<&LinearCalibration, String>)],
    order: usize,
    temperature_c: impl Fn(&str, &LinearCalibration) -> f64,
) -> Result<ThermalLinear, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |id, c| temperature_c(id, c),
        |c| {
            let d = &c.decomposition;
            let mut v: Vec<f64> = d.sigma.iter().copied().collect();
            v.extend(d.misalignment.as_array());
            v.extend(c.b_or_mean_ent.iter());
            v.extend(d.rotation_angles_deg.iter());
            v
        },
    )?;
    let sigma = fit3(&design, &used, |c| c.decomposition.sigma.into());
    let misalignment_deg = fit3(&design, &used, |c| c.decomposition.misalignment.as_array());
    let b_or_ent = fit3(&design, &used, |c| c.b_or_mean_ent.into());
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, c))| {
            let d = &c.decomposition;
            ThermalLinearStep {
                id: id.to_string(),
                temperature_c: temperature_c(id, c),
                sigma: d.sigma,
                misalignment_deg: d.misalignment.as_array().into(),
                b_or_ent: c.b_or_mean_ent,
                rotation_angles_deg: d.rotation_angles_deg,
                sigma_residual: residuals3(&sigma, index),
                misalignment_residual_deg: residuals3(&misalignment_deg, index),
                b_or_residual_ent: residuals3(&b_or_ent, index),
                model_error_min_nt: c.model_error_nt.min,
                model_error_max_nt: c.model_error_nt.max,
                uncertainty: propagate_linear_uncertainty(c),
            }
        })
        .collect();
    // `prepare` guarantees at least order + 1 ≥ 1 used steps.
    let (first_id, first) = used[0];
    Ok(ThermalLinear {
        order,
        sigma,
        misalignment_deg,
        b_or_ent,
        initial_step: first_id.to_string(),
        initial_rho: first.decomposition.rho,
        initial_rotation_angles_deg: first.decomposition.rotation_angles_deg,
        initial_rho_det: first.decomposition.rho_det,
        steps,
        dropped,
    })
}

/// One offset step of a thermal offset calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalOffsetStep {
    /// The step's id.
    pub id: String,
    /// Mean sensor temperature of the step [°C].
    pub temperature_c: f64,
    /// Offsets of the step \[enT\].
    pub offset_ent: Vector3<f64>,
    /// Standard error of the step's offsets \[enT\].
    pub offset_sem_ent: Vector3<f64>,
    /// Residual field of the coil system in the step \[enT\] (the report's figure 57).
    pub residual_field_ent: Vector3<f64>,
    /// Residual `B_off − B_off(T)` of the thermal model \[enT\].
    pub offset_residual_ent: Vector3<f64>,
}

/// The thermal calibration of the sensor offsets (8.1.2).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalOffset {
    /// Order of every polynomial.
    pub order: usize,
    /// `B_off,x(T), B_off,y(T), B_off,z(T)` \[enT\].
    pub offset_ent: [PolynomialFit; 3],
    /// Every used step, in input order.
    pub steps: Vec<ThermalOffsetStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `B_off,i(T)` of order `order` over the offset steps that succeeded.
pub fn thermal_offset(
    inputs: &[(String, Result<&OffsetCalibration, String>)],
    order: usize,
) -> Result<ThermalOffset, EngineError> {
    thermal_offset_at(inputs, order, |_, c| c.mean_sensor_temperature_c)
}

/// [`thermal_offset`] against another temperature than the sensor's, each input's by its id.
pub fn thermal_offset_at(
    inputs: &[(String, Result<&OffsetCalibration, String>)],
    order: usize,
    temperature_c: impl Fn(&str, &OffsetCalibration) -> f64,
) -> Result<ThermalOffset, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |id, c| temperature_c(id, c),
        |c| c.offset_ent.iter().copied().collect(),
    )?;
    let offset_ent = fit3(&design, &used, |c| c.offset_ent.into());
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, c))| ThermalOffsetStep {
            id: id.to_string(),
            temperature_c: temperature_c(id, c),
            offset_ent: c.offset_ent,
            offset_sem_ent: c.offset_sem_ent,
            residual_field_ent: c.residual_ent,
            offset_residual_ent: residuals3(&offset_ent, index),
        })
        .collect();
    Ok(ThermalOffset {
        order,
        offset_ent,
        steps,
        dropped,
    })
}

/// What a thermal frequency calibration needs of one frequency step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyStepSummary {
    /// Mean temperature of the step in the channel the fit is against (the sensor's, unless
    /// the fit names a housekeeping channel) [°C].
    pub mean_sensor_temperature_c: f64,
    /// −3 dB corner frequency of each axis \[Hz\].
    pub f3db_hz: [f64; 3],
    /// Sample rate of the instrument found in the step \[Hz\].
    pub sample_rate_hz: f64,
    /// Scatter of the sample rate within the step \[Hz\], where the analysis gives one: the
    /// report's "mean standard deviation of samplerate" reads as the mean of these.
    pub sample_rate_std_hz: Option<f64>,
}

impl FrequencyStepSummary {
    /// The summary of `analysis`, or why it cannot enter a fit of every axis's corner (an axis
    /// that did not see the field has none). The rate is the axes' combined one
    /// (`fs_mean_hz`), its scatter the mean of the per-axis standard deviations of the
    /// per-segment rates (`fs_std_hz`), left out where it is not a number (it is secondary:
    /// the step's corner frequencies still count).
    pub fn of(analysis: &FrequencyAnalysis) -> Result<Self, String> {
        let [Some(x), Some(y), Some(z)] = analysis.f3db_hz else {
            let seen: Vec<&str> = (0..3)
                .filter(|a| analysis.f3db_hz[*a].is_some())
                .map(|a| ["x", "y", "z"][a])
                .collect();
            return Err(format!(
                "it sees the field on axis {} only, and a thermal fit of the corners takes all three: turn the box so that every axis sees the field",
                seen.join(", ")
            ));
        };
        let stds: Vec<f64> = analysis.fs_std_hz.iter().flatten().copied().collect();
        Ok(FrequencyStepSummary {
            mean_sensor_temperature_c: analysis.mean_sensor_temperature_c,
            f3db_hz: [x, y, z],
            sample_rate_hz: analysis.fs_mean_hz,
            sample_rate_std_hz: Some(stds.iter().sum::<f64>() / stds.len() as f64)
                .filter(|s| s.is_finite()),
        })
    }
}

/// One frequency step of a thermal frequency calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalFrequencyStep {
    /// The step's id.
    pub id: String,
    /// The step's values.
    pub summary: FrequencyStepSummary,
    /// Residual `f_3dB − f_3dB(T)` of the thermal model \[Hz\].
    pub f3db_residual_hz: Vector3<f64>,
}

/// The thermal calibration of the AC transfer function (8.1.3).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalFrequency {
    /// Order of every polynomial.
    pub order: usize,
    /// `f_3dB,x(T), f_3dB,y(T), f_3dB,z(T)` \[Hz\].
    pub f3db_hz: [PolynomialFit; 3],
    /// `f_s(T)`: the sample rate against the sensor temperature, of the same order as the
    /// corners (the clock follows temperature) \[Hz\].
    pub sample_rate_hz: PolynomialFit,
    /// Mean sample rate over the used steps \[Hz\].
    pub sample_rate_mean_hz: f64,
    /// Sample standard deviation (N − 1) of the sample rate over the used steps \[Hz\]; `None`
    /// with a single step.
    pub sample_rate_std_hz: Option<f64>,
    /// Mean over the used steps of each step's own scatter of the sample rate \[Hz\]; `None`
    /// where no step gives one.
    pub sample_rate_mean_step_std_hz: Option<f64>,
    /// Every used step, in input order.
    pub steps: Vec<ThermalFrequencyStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `f_3dB,i(T)` of order `order` over the frequency steps that succeeded, with the mean
/// and standard deviation of their sample rates.
pub fn thermal_frequency(
    inputs: &[(String, Result<FrequencyStepSummary, String>)],
    order: usize,
) -> Result<ThermalFrequency, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |_, s| s.mean_sensor_temperature_c,
        |s| {
            let mut v = s.f3db_hz.to_vec();
            v.push(s.sample_rate_hz);
            v.extend(s.sample_rate_std_hz);
            v
        },
    )?;
    let f3db_hz = fit3(&design, &used, |s| s.f3db_hz);
    let rates: Vec<f64> = used.iter().map(|(_, s)| s.sample_rate_hz).collect();
    let sample_rate_hz = design.fit(&rates);
    let n = rates.len() as f64;
    let sample_rate_mean_hz = rates.iter().sum::<f64>() / n;
    let sample_rate_std_hz = (rates.len() > 1).then(|| {
        (rates
            .iter()
            .map(|r| (r - sample_rate_mean_hz).powi(2))
            .sum::<f64>()
            / (n - 1.0))
            .sqrt()
    });
    let step_stds: Vec<f64> = used
        .iter()
        .filter_map(|(_, s)| s.sample_rate_std_hz)
        .collect();
    let sample_rate_mean_step_std_hz =
        (!step_stds.is_empty()).then(|| step_stds.iter().sum::<f64>() / step_stds.len() as f64);
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, s))| ThermalFrequencyStep {
            id: id.to_string(),
            summary: **s,
            f3db_residual_hz: residuals3(&f3db_hz, index),
        })
        .collect();
    Ok(ThermalFrequency {
        order,
        f3db_hz,
        sample_rate_hz,
        sample_rate_mean_hz,
        sample_rate_std_hz,
        sample_rate_mean_step_std_hz,
        steps,
        dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;
    use polynomial::scaled_to_celsius;

    #[test]
    fn scaled_to_celsius_is_the_binomial_expansion() {
        // a(τ) = 1 + 2τ + 3τ², τ = (T − 10)/4 ⇒ c = (1 − 5 + 18.75, 0.5 − 3.75, 0.1875).
        let m = scaled_to_celsius(2, 10.0, 4.0);
        let c = m * DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let expected = [1.0 - 5.0 + 18.75, 0.5 - 3.75, 0.1875];
        for (c, e) in c.iter().zip(expected) {
            assert!((c - e).abs() < 1e-14, "{c} vs {e}");
        }
    }

    #[test]
    fn a_polynomial_through_order_plus_one_points_has_no_uncertainty() {
        let fit = fit_polynomial(&[-50.0, 0.0, 60.0], &[1.0, 2.0, 0.5], 2).unwrap();
        assert_eq!(fit.degrees_of_freedom, 0);
        assert!(fit.coefficient_std.is_none() && fit.covariance.is_none());
        assert!(fit.residual_std.is_none());
        assert!(fit.residual_rms < 1e-14);
        assert!((fit.value_at(60.0) - 0.5).abs() < 1e-14);
    }

    #[test]
    fn a_frequency_analysis_is_a_thermal_input() {
        let analysis = FrequencyAnalysis {
            nominal_rate_hz: 10.0,
            segments: Vec::new(),
            fs_hz: [Some(9.9990), Some(9.9992), Some(9.9994)],
            fs_std_hz: [Some(0.001), Some(0.002), Some(0.003)],
            fs_mean_hz: 9.9992,
            fs_mean_std_hz: 0.0002,
            f3db_hz: [Some(5.48), Some(5.37), Some(5.45)],
            corner: crate::engine::frequency::CornerMethod::Crossing,
            plateau_ent: [1000.0; 3],
            normalisation: Default::default(),
            notes: Vec::new(),
            rate_mean: Default::default(),
            mean_sensor_temperature_c: -18.1,
            delay_s: [None; 3],
        };
        let summary = FrequencyStepSummary::of(&analysis).unwrap();
        assert_eq!(summary.mean_sensor_temperature_c, -18.1);
        assert_eq!(summary.f3db_hz, [5.48, 5.37, 5.45]);
        assert_eq!(summary.sample_rate_hz, 9.9992);
        assert!((summary.sample_rate_std_hz.unwrap() - 0.002).abs() < 1e-15);
        let nan = FrequencyAnalysis {
            fs_std_hz: [Some(f64::NAN); 3],
            ..analysis.clone()
        };
        assert_eq!(
            FrequencyStepSummary::of(&nan).unwrap().sample_rate_std_hz,
            None
        );
        // An axis that did not see the field has no corner to fit.
        let blind = FrequencyAnalysis {
            f3db_hz: [Some(5.48), None, None],
            ..analysis
        };
        let why = FrequencyStepSummary::of(&blind).unwrap_err();
        assert!(why.contains("axis x only"), "{why}");
    }

    #[test]
    fn a_straight_line_is_known_best_at_its_centre() {
        let t = [-80.0, -40.0, 0.0, 40.0, 80.0];
        let v = [1.0, 2.2, 2.9, 4.1, 5.0];
        let fit = fit_polynomial(&t, &v, 1).unwrap();
        let s = fit.residual_std.unwrap();
        // At the mean temperature the line is the mean of the values: s/√N.
        let centre = fit.value_std_at(0.0).unwrap();
        assert!(
            (centre - s / 5f64.sqrt()).abs() < 1e-14 * s,
            "{centre} vs {}",
            s / 5f64.sqrt()
        );
        // At the ends: s √(1/N + T²/Σ T²) = s √(1/5 + 6400/16000).
        let end = fit.value_std_at(80.0).unwrap();
        assert!((end - s * (0.2f64 + 0.4).sqrt()).abs() < 1e-13 * s);
    }

    #[test]
    fn order_zero_over_one_temperature_is_the_mean() {
        let fit = fit_polynomial(&[20.0, 20.0, 20.0], &[1.0, 2.0, 3.0], 0).unwrap();
        assert!((fit.coefficients[0] - 2.0).abs() < 1e-15);
        let std = fit.coefficient_std.unwrap()[0];
        // s = 1, and the mean of three values has 1/√3 of it.
        assert!((std - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    }
}
