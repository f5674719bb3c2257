//! The truth's parts as its TOML file writes them: the sensor, its mounting, the coil and its
//! drift, the recorder and its clock, the response, the noise, the temperatures, the effects
//! switched on and each measurement's own truth.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A polynomial per component, ascending coefficients in the sensor temperature [°C], as the
/// report prints its thermal tables.
pub type Poly3 = [Vec<f64>; 3];

/// Evaluates `c0 + c1 T + c2 T² …`.
pub fn polynomial(coefficients: &[f64], t_c: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, c| acc * t_c + c)
}

pub(super) fn poly3(p: &Poly3, t_c: f64) -> Vector3<f64> {
    Vector3::new(
        polynomial(&p[0], t_c),
        polynomial(&p[1], t_c),
        polynomial(&p[2], t_c),
    )
}

/// The whole truth of one instrument in one facility.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwinTruth {
    /// What the twin models, for reports.
    pub name: String,
    /// The sensor's temperature-dependent parameters.
    pub sensor: SensorTruth,
    /// How the sensor sits in each mounting position.
    pub mounting: MountingTruth,
    /// The coil system.
    pub coil: CoilTruth,
    /// How the recorder stamps and scales what the instrument delivers.
    pub recorder: RecorderTruth,
    /// The instrument's sample clock.
    pub clock: ClockTruth,
    /// The thermal box.
    pub thermal: ThermalTruth,
    /// The noise of the raw output.
    pub noise: NoiseTruth,
    /// How the instrument forms a sample from the field: its frequency response.
    pub response: ResponseTruth,
    /// Which effects are simulated.
    pub effects: Effects,
    /// The facility's own errors (1σ), drawn once per seed for the whole campaign where
    /// `effects.facility_errors` is on.
    #[serde(default)]
    pub facility: crate::engine::facility::FacilityBudget,
    /// Truth of single measurements, by file name as the campaign writes it, overriding the
    /// polynomials.
    #[serde(default, rename = "measurement")]
    pub measurements: Vec<MeasurementTruth>,
    /// The other sensors and ranges of an instrument with several, by `sensor/range`,
    /// `sensor` or `range` as the campaign names them: each its own parameters, in the same
    /// coil, recorder and thermal box. `sensor`, `mounting` and `noise` above are the first
    /// sensor's in its first range.
    #[serde(default)]
    pub parts: BTreeMap<String, PartTruth>,
    /// The housekeeping temperatures the files hold beside the sensor's, by column
    /// (`t_elec`): each follows the thermal box as [`HousekeepingTruth`] says.
    #[serde(default)]
    pub housekeeping: BTreeMap<String, HousekeepingTruth>,
    /// Each sensor after the first, by name: how much warmer it sits than the first \[°C\]
    /// (a sensor nearer the spacecraft, or in its own part of the box). Its temperature
    /// channel reads it, and its parameters are polynomials in it.
    #[serde(default, rename = "sensor_temperature_offset_c")]
    pub sensor_temperature_offsets_c: BTreeMap<String, f64>,
    /// The offset of the sensor this truth is for (set by [`TwinTruth::for_part`]; 0 for the
    /// first): its temperature is the setup's plus this \[°C\].
    #[serde(skip)]
    pub temperature_offset_c: f64,
}

/// A housekeeping thermistor (the electronics'): outside the thermal box, it sits above the
/// hall by its own heat and follows a fraction of the box's departure from the hall, with no
/// lag of its own, `T = ambient + above_ambient_c + coupling (T_sensor − ambient)`. Every
/// parameter of the sensor, a polynomial in its own temperature, is so one of the same order
/// in this channel: a fit against it has a known truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HousekeepingTruth {
    /// Its temperature above the hall with the box at the hall's \[°C\].
    pub above_ambient_c: f64,
    /// The fraction of the box's departure from the hall it follows (0 to 1].
    pub coupling: f64,
}

impl TwinTruth {
    /// The temperature of the housekeeping `column` where the sensor is at `sensor_c` \[°C\],
    /// or `None` where the truth does not model that column.
    pub fn housekeeping_at(&self, column: &str, sensor_c: f64) -> Option<f64> {
        let h = self.housekeeping.get(column)?;
        let ambient_c = self.thermal.ambient_c;
        Some(ambient_c + h.above_ambient_c + h.coupling * (sensor_c - ambient_c))
    }
}

/// One sensor or range of an instrument with several: its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartTruth {
    /// Its sensitivity, misalignment, offset, nonlinearity and run scatter.
    pub sensor: SensorTruth,
    /// Its true rotation against its nominal mounting (`ρ`), the first sensor's where not
    /// given.
    #[serde(default)]
    pub rotation: Option<[[f64; 3]; 3]>,
    /// Its noise, the first sensor's where not given.
    #[serde(default)]
    pub noise: Option<NoiseTruth>,
}

/// Sensitivity, misalignment and offset of the sensor as polynomials in its temperature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorTruth {
    /// `σ_i(T)`.
    pub sigma: Poly3,
    /// `ξ_xy(T), ξ_xz(T), ξ_yz(T)` \[deg\].
    pub misalignment_deg: Poly3,
    /// `B_off,i(T)` \[enT\].
    pub offset_ent: Poly3,
    /// Amplitude of the even (`u²`) nonlinearity per axis at the full-scale field \[nT\]; see
    /// `docs/twin.md`.
    pub nonlinearity_even_nt: [f64; 3],
    /// Amplitude of the cross nonlinearity per axis, the response to the square of the
    /// field on the other two axes \[nT\].
    pub nonlinearity_cross_nt: [f64; 3],
    /// Amplitude of the odd (`u³`) nonlinearity per axis at the full-scale field \[nT\]: with
    /// the even part it makes the model residuals two-sided.
    pub nonlinearity_odd_nt: [f64; 3],
    /// The field at which the nonlinearity has its amplitude: `u = B / full scale` \[nT\].
    pub nonlinearity_full_scale_nt: f64,
    /// Rms of each run's own deviation of `σ_i` from the polynomial: what makes runs at one
    /// temperature differ by more than their noise (the sensor's repeatability).
    pub run_scatter_sigma: [f64; 3],
    /// Rms of each run's own deviation of `ξ_xy, ξ_xz, ξ_yz` from the polynomial \[deg\].
    pub run_scatter_misalignment_deg: [f64; 3],
}

/// The rotation of the sensor against its nominal orientation, per mounting position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountingTruth {
    /// Rotation `ρ` in the standard position (row-major), re-orthonormalised when read.
    pub rotation: [[f64; 3]; 3],
    /// Rotations `R_nom ρ` for positions where the sensor sits differently, by position id.
    #[serde(default)]
    pub positions: BTreeMap<String, PositionMounting>,
}

/// How the sensor sits in one position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionMounting {
    /// The rotation of the sensor axes against the ideal sensor frame of this position,
    /// `R_nom ρ` in the report's terms.
    pub rotation: [[f64; 3]; 3],
}

/// The coil system: residual field and its drift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoilTruth {
    /// Residual field at the centre of the coil system, coil coordinates \[nT\].
    pub residual_nt: [f64; 3],
    /// Peak amplitude of the slow residual-field drift (earth-field compensation) \[nT\].
    pub drift_nt: f64,
    /// The drift's sinusoids: each with its period and its share of `drift_nt`, phases seeded.
    pub drift_components: Vec<DriftComponent>,
    /// Coil-system temperature where the campaign has no reading of its channel [°C].
    pub temperature_c: f64,
    /// Time constant of a field step's settling \[s\].
    pub step_settling_s: f64,
    /// Amplitude of the disturbance after the box has been turned \[enT\] and its decay \[s\].
    pub turn_disturbance_ent: f64,
    /// Decay time of that disturbance \[s\].
    pub turn_disturbance_s: f64,
    /// Rms of the applied AC field's phase wander (the generator's and amplifier's phase
    /// noise, a first-order process) \[rad\]: it moves the sampling frequency fitted at the
    /// lowest frequencies and nothing at the highest.
    pub phase_wander_rad: f64,
    /// Correlation time of that wander \[s\].
    pub phase_wander_correlation_s: f64,
}

/// One sinusoid of the residual-field drift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriftComponent {
    /// Period \[min\].
    pub period_min: f64,
    /// Share of the drift's peak amplitude.
    pub weight: f64,
}

/// The recorder: the nominal clock by which it stamps samples and the conversion of its raw
/// output. A campaign run on this twin must declare the same (`check` refuses one that does
/// not), so the files it writes read back as they were made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderTruth {
    /// The recorder's nominal rate, by which it stamps samples \[Hz\].
    pub nominal_rate_hz: f64,
    /// Engineering nT per ADC count: the files hold `raw = B^r / conversion` counts.
    pub conversion_nt_per_count: f64,
    /// Longest zero-field recording the twin writes \[s\]: a facility runs them for hours
    /// with nothing to analyse in them.
    pub max_zero_field_s: f64,
}

/// The instrument's true sample rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClockTruth {
    /// The instrument's true rate as a polynomial in sensor temperature [Hz, °C].
    pub true_rate_hz: Vec<f64>,
    /// Rms of the rate's wander about that polynomial \[Hz\]: what makes the sampling
    /// frequency fitted segment by segment scatter.
    pub wander_hz: f64,
    /// Correlation time of the wander (a first-order process) \[s\].
    pub wander_correlation_s: f64,
}

/// How a sample is formed: an analog stage (a pole and a zero), an integration window at each
/// internal sample, and the average of the internal samples of one output period. Its gain at
/// `f` is `D_N(f / f_s) · sinc(f τ) · |1 + i f/f_z| / |1 + i f/f_p|`, with `D_N` the average of
/// `N` samples (the continuous boxcar `sinc(f / f_s)` for `N` = 0); above the Nyquist
/// frequency it is what sets the aliases' amplitudes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseTruth {
    /// Internal samples averaged into one output sample; 0 for a continuous average.
    pub samples_averaged: u32,
    /// Integration window of each internal sample \[s\]; 0 for none.
    pub integration_window_s: f64,
    /// The analog stage's pole \[Hz\]; 0 for none.
    pub pole_hz: f64,
    /// The analog stage's zero \[Hz\]; 0 for none.
    pub zero_hz: f64,
}

impl ResponseTruth {
    /// The continuous average over one sample period and nothing else: `sinc(f / f_s)`.
    pub fn boxcar() -> Self {
        ResponseTruth {
            samples_averaged: 0,
            integration_window_s: 0.0,
            pole_hz: 0.0,
            zero_hz: 0.0,
        }
    }

    /// The gain (with its sign, which flips the phase) at `f_hz` for a true sample rate of
    /// `sample_rate_hz`.
    pub fn gain(&self, f_hz: f64, sample_rate_hz: f64) -> f64 {
        let sinc = |x: f64| {
            if x.abs() < 1e-12 {
                1.0
            } else {
                (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
            }
        };
        let x = f_hz / sample_rate_hz;
        let average = match self.samples_averaged {
            0 => sinc(x),
            n => {
                let n = f64::from(n);
                let denominator = n * (std::f64::consts::PI * x / n).sin();
                if denominator.abs() < 1e-12 {
                    // At a multiple of the internal rate every internal sample is the same.
                    1.0
                } else {
                    (std::f64::consts::PI * x).sin() / denominator
                }
            }
        };
        let window = sinc(f_hz * self.integration_window_s);
        let stage = |corner_hz: f64| {
            if corner_hz > 0.0 {
                (1.0 + (f_hz / corner_hz).powi(2)).sqrt()
            } else {
                1.0
            }
        };
        average * window * stage(self.zero_hz) / stage(self.pole_hz)
    }
}

/// The noise of the raw output, per axis: a white part, a 1/f part above it below its
/// corner, and a part that grows with the applied field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseTruth {
    /// The white part \[enT rms per sample\].
    pub white_ent: f64,
    /// Where the 1/f part's density equals the white part's \[Hz\]; 0 for none. A corner
    /// above the Nyquist frequency makes the noise 1/f throughout the band.
    pub pink_corner_hz: f64,
    /// The field-dependent part: its rms per sensor axis at an applied field of
    /// `field_reference_nt` \[enT\]; every axis sees the magnitude of the whole field.
    pub field_ent: [f64; 3],
    /// The field at which the field-dependent part has the rms `field_ent` \[nT\].
    pub field_reference_nt: f64,
    /// How the field-dependent part grows with the field: `rms ∝ |B|^exponent`.
    pub field_exponent: f64,
    /// Correlation time of the field-dependent part (a first-order process) \[s\]; 0 for white.
    /// The coil current's noise is slow: blocks show it in their scatter, single samples
    /// less in their extremes.
    pub field_correlation_s: f64,
}

impl Default for NoiseTruth {
    /// White noise of 0.05 enT, nothing else: a plain instrument for code that builds a truth.
    fn default() -> Self {
        NoiseTruth {
            white_ent: 0.05,
            pink_corner_hz: 0.0,
            field_ent: [0.0; 3],
            field_reference_nt: 1.0,
            field_exponent: 1.0,
            field_correlation_s: 0.0,
        }
    }
}

/// The thermal box: a first-order approach of the sensor to the set-point while the
/// temperature control runs, and a much slower drift back to the hall when it is off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalTruth {
    /// Time constant of the sensor's approach to a set-point \[min\].
    pub time_constant_min: f64,
    /// Time constant of the insulated box's drift to the hall with the control off \[h\].
    pub passive_time_constant_h: f64,
    /// Temperature of the hall, where the box rests with heating and cooling off [°C].
    pub ambient_c: f64,
}

/// Switches for every effect the twin can simulate. A truth file states every one;
/// [`Effects::default`] (all on) is for code that builds a truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    /// The noise of `[noise]`.
    pub noise: bool,
    /// The slow drift of the residual field.
    pub drift: bool,
    /// The sensor's cubic nonlinearity.
    pub nonlinearity: bool,
    /// The settling transient after a field step, and the disturbance after a turn.
    pub transients: bool,
    /// The instrument's frequency response (boxcar over one sample period).
    pub frequency_response: bool,
    /// Each run's own deviation of `σ` and `ξ` (`sensor.run_scatter_*`).
    pub run_scatter: bool,
    /// Sampling at the true rate while the recorder stamps the nominal clock.
    pub true_clock: bool,
    /// The facility's errors of `[facility]`, one draw per seed for every run: the applied
    /// field off the set one, the thermometer off the sensor's temperature, the time base off
    /// the set frequencies. Off unless a truth turns it on.
    #[serde(default)]
    pub facility_errors: bool,
}

impl Default for Effects {
    fn default() -> Self {
        Effects {
            noise: true,
            drift: true,
            nonlinearity: true,
            transients: true,
            frequency_response: true,
            run_scatter: true,
            true_clock: true,
            facility_errors: false,
        }
    }
}

impl Effects {
    /// Every effect off: the ideal instrument, for tests of the engine's exactness.
    pub fn none() -> Self {
        Effects {
            noise: false,
            drift: false,
            nonlinearity: false,
            transients: false,
            frequency_response: false,
            run_scatter: false,
            true_clock: false,
            facility_errors: false,
        }
    }
}

/// The truth of one measurement where the report prints it, overriding the polynomials.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementTruth {
    /// The file, as the campaign writes it.
    pub file: String,
    /// The transfer matrix `Φ` (with `R_nom` of the measurement's position).
    pub phi: Option<[[f64; 3]; 3]>,
    /// Mean offset plus residual field `B^or` \[enT\].
    pub b_or_ent: Option<[f64; 3]>,
    /// Standard deviation of the model residual the nonlinearity should produce \[nT\].
    pub model_error_std_nt: Option<[f64; 3]>,
    /// Mean sensor temperature [°C].
    pub mean_sensor_temperature_c: Option<f64>,
    /// Sensor offset \[enT\].
    pub offset_ent: Option<[f64; 3]>,
    /// Coil residual field in the sensor coordinates of the normal positions \[enT\].
    pub residual_ent: Option<[f64; 3]>,
    /// The instrument's true sample rate \[Hz\].
    pub sample_rate_hz: Option<f64>,
    /// Measured amplitude response per axis: rows `[f Hz, x, y, z]`, normalised by the twin
    /// to its low-frequency plateau.
    pub response: Option<Vec<[f64; 4]>>,
}

/// What a campaign declares of its recorder that a twin truth must agree with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecorderSetting {
    /// `sample_rate` \[Hz\].
    SampleRate,
    /// `conversion` \[nT/count\].
    Conversion,
}

/// One run's own deviation of the sensor's `σ` and `ξ` from their polynomials.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunDeviation {
    /// Added to `σ_x, σ_y, σ_z`.
    pub sigma: [f64; 3],
    /// Added to `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_deg: [f64; 3],
}
