//! A truth read and checked: every number finite and in range, and where the twin's recorder
//! disagrees with what a campaign declares.

use super::model::*;
use crate::engine::EngineError;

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
        // Every part as the twin simulates it: the truth with that part's parameters.
        for (label, part) in &truth.parts {
            truth
                .with_part(part)
                .validate()
                .map_err(|e| TruthError::Invalid(format!("in parts.\"{label}\": {e}")))?;
        }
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
        for (column, h) in &self.housekeeping {
            if !(h.coupling > 0.0 && h.coupling <= 1.0) {
                return invalid(format!(
                    "housekeeping.{column}.coupling must be above 0 and at most 1 (the fraction of the box's departure it follows)"
                ));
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
            (
                "facility.coil_constant",
                self.facility.coil_constant.into_iter().fold(0.0, f64::min),
            ),
            (
                "facility.coil_orthogonality_deg",
                self.facility
                    .coil_orthogonality_deg
                    .into_iter()
                    .fold(0.0, f64::min),
            ),
            (
                "facility.alignment_deg",
                self.facility.alignment_deg.into_iter().fold(0.0, f64::min),
            ),
            ("facility.thermometer_c", self.facility.thermometer_c),
            ("facility.timing", self.facility.timing),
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
