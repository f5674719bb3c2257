//! The digital twin's truth: what the instrument and the facility really are, read from a TOML
//! file (`campaigns/mascot_m1_fm.twin.toml`). Every number the twin uses to make samples is in
//! that file; nothing is hidden in code.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::engine::decompose::Misalignment;
use crate::engine::{EngineError, compose};

/// A polynomial per component, ascending coefficients in the sensor temperature [°C], as the
/// report prints its thermal tables.
pub type Poly3 = [Vec<f64>; 3];

/// Evaluates `c0 + c1 T + c2 T² …`.
pub fn polynomial(coefficients: &[f64], t_c: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, c| acc * t_c + c)
}

fn poly3(p: &Poly3, t_c: f64) -> Vector3<f64> {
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
    /// Truth of single measurements, by file name as the campaign writes it, overriding the
    /// polynomials.
    #[serde(default, rename = "measurement")]
    pub measurements: Vec<MeasurementTruth>,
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

/// A recorder setting on which a campaign and a twin truth disagree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disagreement {
    /// Which setting.
    pub setting: RecorderSetting,
    /// What the campaign declares.
    pub declared: f64,
    /// What the twin records at.
    pub recorded: f64,
}

impl std::fmt::Display for Disagreement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (what, unit) = match self.setting {
            RecorderSetting::SampleRate => ("sample rate", "Hz"),
            RecorderSetting::Conversion => ("conversion", "nT/count"),
        };
        write!(
            f,
            "the twin records at a {what} of {} {unit}, but the campaign declares {} {unit}",
            self.recorded, self.declared
        )
    }
}

/// Why a twin file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// Not valid TOML or not the twin's shape.
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
    /// A value that cannot describe an instrument.
    #[error("twin truth: {0}")]
    Invalid(String),
    /// A geometry that cannot be composed.
    #[error("twin truth: {0}")]
    Engine(#[from] EngineError),
}

impl TwinTruth {
    /// Reads and checks a twin truth from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, TruthError> {
        let truth: TwinTruth = toml::from_str(text)?;
        truth.validate()?;
        Ok(truth)
    }

    fn validate(&self) -> Result<(), TruthError> {
        let invalid = |m: String| Err(TruthError::Invalid(m));
        // TOML has `inf` and `nan`: no number of an instrument is either.
        if let Some(field) = toml::Value::try_from(self)
            .ok()
            .and_then(|v| non_finite_field(&v, ""))
        {
            return invalid(format!("{field} is not a finite number"));
        }
        if !(self.recorder.nominal_rate_hz > 0.0 && self.recorder.nominal_rate_hz <= 1e6) {
            return invalid("recorder.nominal_rate_hz must be positive and at most 1 MHz".into());
        }
        let conversion = self.recorder.conversion_nt_per_count;
        if !(conversion.is_finite() && conversion > 0.0) {
            return invalid("recorder.conversion_nt_per_count must be positive".into());
        }
        if self.clock.true_rate_hz.is_empty() {
            return invalid("clock.true_rate_hz needs at least one coefficient".into());
        }
        for (name, value) in [
            ("thermal.time_constant_min", self.thermal.time_constant_min),
            (
                "thermal.passive_time_constant_h",
                self.thermal.passive_time_constant_h,
            ),
            (
                "sensor.nonlinearity_full_scale_nt",
                self.sensor.nonlinearity_full_scale_nt,
            ),
            ("recorder.max_zero_field_s", self.recorder.max_zero_field_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(format!("{name} must be positive"));
            }
        }
        for c in &self.coil.drift_components {
            if !(c.period_min.is_finite() && c.period_min > 0.0 && c.weight.is_finite()) {
                return invalid(
                    "every coil.drift_components entry needs a positive period_min and a weight"
                        .into(),
                );
            }
        }
        for (name, value) in [
            ("coil.phase_wander_rad", self.coil.phase_wander_rad),
            (
                "coil.phase_wander_correlation_s",
                self.coil.phase_wander_correlation_s,
            ),
            (
                "sensor.run_scatter_sigma",
                self.sensor
                    .run_scatter_sigma
                    .into_iter()
                    .fold(0.0, f64::min),
            ),
            (
                "sensor.run_scatter_misalignment_deg",
                self.sensor
                    .run_scatter_misalignment_deg
                    .into_iter()
                    .fold(0.0, f64::min),
            ),
            (
                "response.integration_window_s",
                self.response.integration_window_s,
            ),
            ("response.pole_hz", self.response.pole_hz),
            ("response.zero_hz", self.response.zero_hz),
            ("noise.white_ent", self.noise.white_ent),
            ("noise.pink_corner_hz", self.noise.pink_corner_hz),
            (
                "noise.field_ent",
                self.noise.field_ent.into_iter().fold(0.0, f64::min),
            ),
            ("noise.field_exponent", self.noise.field_exponent),
            ("noise.field_correlation_s", self.noise.field_correlation_s),
            ("clock.wander_hz", self.clock.wander_hz),
            (
                "clock.wander_correlation_s",
                self.clock.wander_correlation_s,
            ),
        ] {
            if value < 0.0 {
                return invalid(format!("{name} must not be negative"));
            }
        }
        if self.noise.field_reference_nt.is_nan() || self.noise.field_reference_nt <= 0.0 {
            return invalid("noise.field_reference_nt must be positive".into());
        }
        if self.coil.phase_wander_rad > 0.0 && self.coil.phase_wander_correlation_s <= 0.0 {
            return invalid(
                "coil.phase_wander_correlation_s must be positive where the phase wanders".into(),
            );
        }
        if self.clock.wander_hz > 0.0 && self.clock.wander_correlation_s <= 0.0 {
            return invalid(
                "clock.wander_correlation_s must be positive where the rate wanders".into(),
            );
        }
        for p in self
            .sensor
            .sigma
            .iter()
            .chain(&self.sensor.misalignment_deg)
            .chain(&self.sensor.offset_ent)
        {
            if p.is_empty() {
                return invalid("every sensor polynomial needs at least one coefficient".into());
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for m in &self.measurements {
            if !seen.insert(m.file.as_str()) {
                return invalid(format!("measurement `{}` is given twice", m.file));
            }
        }
        // The default geometry must compose at a typical temperature.
        self.phi_at(20.0, None)?;
        Ok(())
    }

    /// The recorder's nominal sample rate \[Hz\].
    pub fn recorder_rate_hz(&self) -> f64 {
        self.recorder.nominal_rate_hz
    }

    /// Engineering nT per count of the files the twin writes.
    pub fn conversion_nt_per_count(&self) -> f64 {
        self.recorder.conversion_nt_per_count
    }

    /// Where the twin's recorder disagrees with a campaign that declares `sample_rate_hz` and
    /// `conversion_nt_per_count` (each where declared): a twin that records at another rate
    /// or conversion would give the numbers of another instrument.
    pub fn disagreements(
        &self,
        sample_rate_hz: Option<f64>,
        conversion_nt_per_count: Option<f64>,
    ) -> Vec<Disagreement> {
        [
            (
                RecorderSetting::SampleRate,
                sample_rate_hz,
                self.recorder.nominal_rate_hz,
            ),
            (
                RecorderSetting::Conversion,
                conversion_nt_per_count,
                self.recorder.conversion_nt_per_count,
            ),
        ]
        .into_iter()
        .filter_map(|(setting, declared, recorded)| {
            let declared = declared?;
            ((declared - recorded).abs() > 1e-9 * declared.abs().max(recorded.abs())).then_some(
                Disagreement {
                    setting,
                    declared,
                    recorded,
                },
            )
        })
        .collect()
    }

    /// Per-measurement truth for `file`, if the twin has one.
    pub fn measurement(&self, file: &str) -> Option<&MeasurementTruth> {
        self.measurements.iter().find(|m| m.file == file)
    }

    /// The sensor's rotation against the ideal sensor frame of `position` (`R_nom ρ`).
    pub fn mounting_rotation(&self, position: Option<&str>) -> Matrix3<f64> {
        let rows = position
            .and_then(|p| self.mounting.positions.get(p))
            .map_or(self.mounting.rotation, |m| m.rotation);
        orthonormalise(&Matrix3::from_fn(|r, c| rows[r][c]))
    }

    /// `σ(T)`.
    pub fn sigma_at(&self, t_c: f64) -> Vector3<f64> {
        poly3(&self.sensor.sigma, t_c)
    }

    /// `ξ(T)`.
    pub fn misalignment_at(&self, t_c: f64) -> Misalignment {
        let m = poly3(&self.sensor.misalignment_deg, t_c);
        Misalignment {
            xy_deg: m.x,
            xz_deg: m.y,
            yz_deg: m.z,
        }
    }

    /// `B_off(T)` \[enT\].
    pub fn offset_at(&self, t_c: f64) -> Vector3<f64> {
        poly3(&self.sensor.offset_ent, t_c)
    }

    /// The true sample rate at sensor temperature `t_c` \[Hz\].
    pub fn true_rate_at(&self, t_c: f64) -> f64 {
        polynomial(&self.clock.true_rate_hz, t_c)
    }

    /// The transfer matrix `Φ` (field in the ideal sensor frame ← raw output) at `t_c` in
    /// `position`, from the polynomials: `Φ = (R_nom ρ) ω σ`.
    pub fn phi_at(&self, t_c: f64, position: Option<&str>) -> Result<Matrix3<f64>, EngineError> {
        self.phi_deviating(t_c, position, &RunDeviation::default())
    }

    /// [`TwinTruth::phi_at`] for a run whose `σ` and `ξ` deviate from the polynomials by
    /// `deviation`.
    pub fn phi_deviating(
        &self,
        t_c: f64,
        position: Option<&str>,
        deviation: &RunDeviation,
    ) -> Result<Matrix3<f64>, EngineError> {
        let mut misalignment = self.misalignment_at(t_c);
        misalignment.xy_deg += deviation.misalignment_deg[0];
        misalignment.xz_deg += deviation.misalignment_deg[1];
        misalignment.yz_deg += deviation.misalignment_deg[2];
        compose(
            &Matrix3::identity(),
            &self.mounting_rotation(position),
            &misalignment,
            &(self.sigma_at(t_c) + Vector3::from(deviation.sigma)),
        )
    }
}

/// One run's own deviation of the sensor's `σ` and `ξ` from their polynomials.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunDeviation {
    /// Added to `σ_x, σ_y, σ_z`.
    pub sigma: [f64; 3],
    /// Added to `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_deg: [f64; 3],
}

/// The first field of `value` (a dotted path) that holds a non-finite float.
fn non_finite_field(value: &toml::Value, path: &str) -> Option<String> {
    match value {
        toml::Value::Float(f) if !f.is_finite() => Some(path.to_string()),
        toml::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| non_finite_field(v, &format!("{path}[{i}]"))),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| {
            let path = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            non_finite_field(v, &path)
        }),
        _ => None,
    }
}

/// The nearest rotation to `m` (polar decomposition by SVD), so a printed, rounded rotation
/// matrix becomes an exact one.
pub fn orthonormalise(m: &Matrix3<f64>) -> Matrix3<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return Matrix3::identity();
    }
    let Some(svd) = m.try_svd(
        true,
        true,
        crate::engine::SVD_EPSILON,
        crate::engine::MAX_SVD_ITERATIONS,
    ) else {
        return Matrix3::identity();
    };
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => {
            let r = u * v_t;
            if r.determinant() < 0.0 {
                let mut u = u;
                u.column_mut(2).neg_mut();
                u * v_t
            } else {
                r
            }
        }
        _ => Matrix3::identity(),
    }
}

impl TwinTruth {
    /// The noise model a prediction takes from this truth: its raw-output noise and its coil's
    /// drift, each only where its effect is on.
    pub fn noise_model(&self) -> crate::engine::predict::NoiseModel {
        let noise = if self.effects.noise {
            self.noise.clone()
        } else {
            NoiseTruth {
                white_ent: 0.0,
                pink_corner_hz: 0.0,
                field_ent: [0.0; 3],
                ..self.noise.clone()
            }
        };
        let drift = if self.effects.drift {
            self.coil
                .drift_components
                .iter()
                .map(|c| crate::engine::predict::DriftTerm {
                    period_s: c.period_min * 60.0,
                    amplitude_nt: c.weight * self.coil.drift_nt,
                })
                .collect()
        } else {
            Vec::new()
        };
        crate::engine::predict::NoiseModel {
            white_ent: noise.white_ent,
            pink_corner_hz: noise.pink_corner_hz,
            field_ent: noise.field_ent,
            field_reference_nt: noise.field_reference_nt,
            field_exponent: noise.field_exponent,
            field_correlation_s: noise.field_correlation_s,
            drift,
            turn_disturbance_ent: if self.effects.transients {
                self.coil.turn_disturbance_ent
            } else {
                0.0
            },
            turn_disturbance_s: self.coil.turn_disturbance_s,
            phase_wander_rad: if self.effects.true_clock {
                self.coil.phase_wander_rad
            } else {
                0.0
            },
            phase_wander_correlation_s: self.coil.phase_wander_correlation_s,
            run_scatter_sigma: if self.effects.run_scatter {
                self.sensor.run_scatter_sigma
            } else {
                [0.0; 3]
            },
            run_scatter_misalignment_deg: if self.effects.run_scatter {
                self.sensor.run_scatter_misalignment_deg
            } else {
                [0.0; 3]
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_response_is_its_parts_closed_forms() {
        let boxcar = ResponseTruth::boxcar();
        // The continuous boxcar: 1 at DC, zeros at multiples of f_s, 2/π at f_s/2.
        assert_eq!(boxcar.gain(0.0, 10.0), 1.0);
        assert!(boxcar.gain(20.0, 10.0).abs() < 1e-15);
        assert!((boxcar.gain(5.0, 10.0) - 2.0 / std::f64::consts::PI).abs() < 1e-15);
        let averaged = ResponseTruth {
            samples_averaged: 10,
            ..ResponseTruth::boxcar()
        };
        // Ten samples averaged: the same zeros at multiples of f_s, but the full gain back at
        // multiples of the internal rate 10 f_s, and close to the boxcar far below f_s.
        assert!(averaged.gain(30.0, 10.0).abs() < 1e-12);
        assert!((averaged.gain(100.0, 10.0).abs() - 1.0).abs() < 1e-12);
        assert!((averaged.gain(1.0, 10.0) / boxcar.gain(1.0, 10.0) - 1.0).abs() < 2e-3);
        // sin(π/2) / (10 sin(π/20)) at f_s / 2.
        let half = 1.0 / (10.0 * (std::f64::consts::PI / 20.0).sin());
        assert!((averaged.gain(5.0, 10.0) - half).abs() < 1e-14);
        // The window's first zero at 1/τ; the pole alone 1/√2 at its frequency, the zero √2.
        let window = ResponseTruth {
            integration_window_s: 0.004,
            ..ResponseTruth::boxcar()
        };
        assert!((window.gain(250.0, 1e9) - 0.0).abs() < 1e-12);
        let pole = ResponseTruth {
            pole_hz: 60.0,
            ..ResponseTruth::boxcar()
        };
        let zero = ResponseTruth {
            zero_hz: 60.0,
            ..ResponseTruth::boxcar()
        };
        let at_60 = boxcar.gain(60.0, 1e6);
        assert!((pole.gain(60.0, 1e6) / at_60 - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((zero.gain(60.0, 1e6) / at_60 - 2.0f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn polynomials_ascend_in_temperature() {
        assert_eq!(polynomial(&[1.0, 2.0, 3.0], 2.0), 1.0 + 4.0 + 12.0);
        assert_eq!(polynomial(&[5.0], 100.0), 5.0);
    }

    #[test]
    fn a_printed_rotation_becomes_an_exact_one() {
        let printed = Matrix3::new(
            0.999545, 0.008266, 0.029000, -0.008118, 0.999953, -0.005231, -0.029042, 0.004994,
            0.999566,
        );
        let r = orthonormalise(&printed);
        assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-14);
        assert!((r - printed).amax() < 2e-6);
    }
}
