//! Where a printed value's reproduction comes from: a comparison is only as strong as the
//! independence of what it compares. A value the twin was given (this run's printed Φ) is
//! reproduced by construction; one whose twin parameter was derived from printed statistics
//! (a noise level, the 8.1.1 polynomials) is reproduced in distribution; one that echoes the
//! campaign (R_nom, the field duration) says only that it was transcribed; the rest are free.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::data::twin::{MeasurementTruth, TwinTruth};
use crate::plan::{PlannedKind, PlannedStep};

/// What a reproduced value owes to the printed one.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Provenance {
    /// Reproduced independently of the print: recorded data, or a twin value nothing printed
    /// fixed (the extremes of the model error, the corner frequencies).
    Free,
    /// The twin holds this run's printed value as its truth (a run the report prints in full).
    Imposed,
    /// A twin parameter was derived from printed values or statistics (the 8.1.1 polynomials,
    /// the noise levels, the clock's parabola); the run reproduces them through its noise.
    Tuned,
    /// Echoes the campaign or the model's construction (R_nom, the field duration, the trend
    /// order, the determinant of a rotation), whatever the data.
    Setting,
}

impl Provenance {
    /// Every provenance, in the order a report lists them (the free ones first).
    pub const ALL: [Provenance; 4] = [
        Provenance::Free,
        Provenance::Tuned,
        Provenance::Imposed,
        Provenance::Setting,
    ];

    /// Its name in results.json and the report.
    pub fn name(self) -> &'static str {
        match self {
            Provenance::Free => "free",
            Provenance::Imposed => "imposed",
            Provenance::Tuned => "tuned",
            Provenance::Setting => "setting",
        }
    }
}

/// The provenance of quantity `key` (a reported key: `sigma`, `raw_std_ent.min`) of `step`,
/// run on the twin `twin` (`None` for recorded data).
pub fn provenance(step: &PlannedStep, key: &str, twin: Option<&TwinTruth>) -> Provenance {
    use Provenance::{Free, Imposed, Setting, Tuned};
    if matches!(
        key,
        "r_nom" | "field_duration_s" | "offset_trend_order" | "rho_det" | "initial_rho_det"
    ) {
        return Setting;
    }
    let Some(twin) = twin else {
        return Free;
    };
    let printed = step.file().and_then(|f| twin.measurement(f));
    let imposed_if = |held: bool| if held { Imposed } else { Tuned };
    let m = |f: &dyn Fn(&MeasurementTruth) -> bool| printed.is_some_and(f);
    match (&step.kind, key) {
        // The twin's temperatures follow the campaign's set points, unless a run's printed
        // mean temperature is its truth.
        (_, "mean_sensor_temperature_c") => {
            if m(&|t| t.mean_sensor_temperature_c.is_some()) {
                Imposed
            } else {
                Setting
            }
        }
        (PlannedKind::Linear { .. }, key) => match key {
            "b_or_mean_nt" => imposed_if(m(&|t| t.b_or_ent.is_some())),
            "model_error_nt.std" => imposed_if(m(&|t| t.model_error_std_nt.is_some())),
            "model_error_nt.max" | "model_error_nt.min" => Free,
            k if k.starts_with("raw_std_ent") => Tuned,
            _ => imposed_if(m(&|t| t.phi.is_some())),
        },
        (PlannedKind::Offset { .. }, "offset_ent") => imposed_if(m(&|t| t.offset_ent.is_some())),
        (PlannedKind::Offset { .. }, "residual_ent") => {
            imposed_if(m(&|t| t.residual_ent.is_some()))
        }
        (PlannedKind::Offset { .. }, _) => Tuned,
        (PlannedKind::Frequency { .. }, "fs_hz" | "fs_mean_hz") => {
            imposed_if(m(&|t| t.sample_rate_hz.is_some()))
        }
        (PlannedKind::Frequency { .. }, "amplitudes") => imposed_if(m(&|t| t.response.is_some())),
        (_, "f3db_hz") => Free,
        // The spreads of the rate, the thermal fits' polynomials (the twin's own σ(T), ξ(T),
        // B_off(T) and clock are the printed ones).
        _ => Tuned,
    }
}
