//! The noise model a prediction takes: the twin truth's, with the parts the campaign's
//! instrument block declares in their place, and what `--noise` asks "what if" of.

use super::Plan;
use crate::data::twin::TwinTruth;
use crate::engine::predict::NoiseModel;

/// The noise model a prediction of `plan` takes by default, and where it came from: the twin
/// truth's (where there is one) with the parts the instrument block declares in their place;
/// `None` where there is neither.
pub fn default_noise(plan: &Plan, truth: Option<&TwinTruth>) -> Option<(NoiseModel, String)> {
    let declared = &plan.instrument.noise;
    let (mut noise, source) = match truth {
        Some(t) => (
            t.noise_model(),
            format!(
                "the twin truth {}",
                plan.twin.as_deref().unwrap_or("named by the run")
            ),
        ),
        None if declared.is_declared() => (NoiseModel::none(), "the instrument block".to_owned()),
        None => return None,
    };
    let changed = declared.apply(&mut noise);
    let source = if truth.is_some() && !changed.is_empty() {
        format!(
            "the instrument block ({}) and {source} for the rest",
            changed.join(", ")
        )
    } else {
        source
    };
    Some((noise, source))
}

/// Noise-model values `--noise` replaces; every key is optional.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseChange {
    white_ent: Option<f64>,
    pink_corner_hz: Option<f64>,
    field_ent: Option<[f64; 3]>,
    field_reference_nt: Option<f64>,
    field_exponent: Option<f64>,
    field_correlation_s: Option<f64>,
    /// The drift's peak amplitude: the sum of its terms' amplitudes, their shares kept.
    drift_nt: Option<f64>,
    turn_disturbance_ent: Option<f64>,
    turn_disturbance_s: Option<f64>,
    phase_wander_rad: Option<f64>,
    phase_wander_correlation_s: Option<f64>,
    run_scatter_sigma: Option<[f64; 3]>,
    run_scatter_misalignment_deg: Option<[f64; 3]>,
}

impl NoiseChange {
    /// Reads `--noise`: TOML itself where it holds `=`, else a file of it.
    pub fn read(text_or_path: &str) -> Result<Self, String> {
        let text = if text_or_path.contains('=') {
            text_or_path.to_owned()
        } else {
            std::fs::read_to_string(text_or_path)
                .map_err(|e| format!("cannot read the noise model {text_or_path}: {e}"))?
        };
        toml::from_str(&text).map_err(|e| format!("--noise: {}", e.message()))
    }

    /// `model` with these values in place, and the keys changed.
    pub fn apply(&self, model: &mut NoiseModel) -> Vec<&'static str> {
        let mut changed = Vec::new();
        let mut set = |name: &'static str, value: Option<f64>, slot: &mut f64| {
            if let Some(v) = value {
                *slot = v;
                changed.push(name);
            }
        };
        set("white_ent", self.white_ent, &mut model.white_ent);
        set(
            "pink_corner_hz",
            self.pink_corner_hz,
            &mut model.pink_corner_hz,
        );
        set(
            "field_reference_nt",
            self.field_reference_nt,
            &mut model.field_reference_nt,
        );
        set(
            "field_exponent",
            self.field_exponent,
            &mut model.field_exponent,
        );
        set(
            "field_correlation_s",
            self.field_correlation_s,
            &mut model.field_correlation_s,
        );
        set(
            "turn_disturbance_ent",
            self.turn_disturbance_ent,
            &mut model.turn_disturbance_ent,
        );
        set(
            "turn_disturbance_s",
            self.turn_disturbance_s,
            &mut model.turn_disturbance_s,
        );
        set(
            "phase_wander_rad",
            self.phase_wander_rad,
            &mut model.phase_wander_rad,
        );
        set(
            "phase_wander_correlation_s",
            self.phase_wander_correlation_s,
            &mut model.phase_wander_correlation_s,
        );
        for (name, value, slot) in [
            ("field_ent", self.field_ent, &mut model.field_ent),
            (
                "run_scatter_sigma",
                self.run_scatter_sigma,
                &mut model.run_scatter_sigma,
            ),
            (
                "run_scatter_misalignment_deg",
                self.run_scatter_misalignment_deg,
                &mut model.run_scatter_misalignment_deg,
            ),
        ] {
            if let Some(v) = value {
                *slot = v;
                changed.push(name);
            }
        }
        if let Some(d) = self.drift_nt {
            let total: f64 = model.drift.iter().map(|t| t.amplitude_nt).sum();
            if total > 0.0 {
                model
                    .drift
                    .iter_mut()
                    .for_each(|t| t.amplitude_nt *= d / total);
            } else if d > 0.0 {
                // No drift to scale: one of four hours, the slowest the twins know.
                model.drift = vec![crate::engine::predict::DriftTerm {
                    period_s: 4.0 * 3600.0,
                    amplitude_nt: d,
                }];
            }
            changed.push("drift_nt");
        }
        changed
    }
}

/// The noise model of a prediction of `plan`: [`default_noise`] with `change` (`--noise`) in
/// place, and where it came from; a message where there is none or it is not valid.
pub fn noise_for(
    plan: &Plan,
    truth: Option<&TwinTruth>,
    change: Option<&NoiseChange>,
) -> Result<(NoiseModel, String), String> {
    let (mut noise, mut source) = match (default_noise(plan, truth), change) {
        (Some(found), _) => found,
        (None, Some(_)) => (NoiseModel::none(), "--noise".to_owned()),
        (None, None) => {
            return Err(
                "the campaign names no twin truth, whose noise model a prediction takes, and \
                 declares none in its instrument block: declare one (`noise { white 0.01 enT }`) \
                 or give one with --noise (for example --noise 'white_ent = 0.01')"
                    .into(),
            );
        }
    };
    if let Some(change) = change {
        let changed = change.apply(&mut noise);
        if truth.is_some() && !changed.is_empty() {
            source = format!("{source}, with {} from --noise", changed.join(", "));
        }
    }
    if !noise.is_valid() {
        return Err(
            "--noise: every value must be a finite number, none negative, and field_reference_nt above 0"
                .into(),
        );
    }
    Ok((noise, source))
}

/// The noise model of one sensor and range of an instrument with several: `model` (the run's,
/// from `base`'s twin truth with the campaign's and `--noise`'s changes) with the sensor's own
/// parts (its noise and run scatter) taken from `part`'s truth wherever `model` has the twin's
/// own value; a value the campaign or `--noise` changed stays changed. The facility's parts
/// (drift, turn disturbance, phase wander) are the instrument's.
pub fn for_part(model: &NoiseModel, base: &TwinTruth, part: &TwinTruth) -> NoiseModel {
    let (twin, own) = (base.noise_model(), part.noise_model());
    let pick = |m: f64, t: f64, o: f64| if m == t { o } else { m };
    let pick3 = |m: [f64; 3], t: [f64; 3], o: [f64; 3]| [0, 1, 2].map(|a| pick(m[a], t[a], o[a]));
    NoiseModel {
        white_ent: pick(model.white_ent, twin.white_ent, own.white_ent),
        pink_corner_hz: pick(
            model.pink_corner_hz,
            twin.pink_corner_hz,
            own.pink_corner_hz,
        ),
        field_ent: pick3(model.field_ent, twin.field_ent, own.field_ent),
        field_reference_nt: pick(
            model.field_reference_nt,
            twin.field_reference_nt,
            own.field_reference_nt,
        ),
        field_exponent: pick(
            model.field_exponent,
            twin.field_exponent,
            own.field_exponent,
        ),
        field_correlation_s: pick(
            model.field_correlation_s,
            twin.field_correlation_s,
            own.field_correlation_s,
        ),
        run_scatter_sigma: pick3(
            model.run_scatter_sigma,
            twin.run_scatter_sigma,
            own.run_scatter_sigma,
        ),
        run_scatter_misalignment_deg: pick3(
            model.run_scatter_misalignment_deg,
            twin.run_scatter_misalignment_deg,
            own.run_scatter_misalignment_deg,
        ),
        ..model.clone()
    }
}

/// The twin truth of `step`'s sensor and range, where `truth` gives that part its own.
pub fn step_truth(step: &crate::plan::PlannedStep, truth: Option<&TwinTruth>) -> Option<TwinTruth> {
    let sensor = step.part.reading.sensor.as_ref();
    truth?.for_part(
        sensor.map(|(i, n)| (*i, n.as_str())),
        step.part.reading.range.as_deref(),
    )
}

/// The noise model of `step` under `model`: its sensor and range's own (see [`for_part`])
/// where `truth` gives that part its own parameters, `model` otherwise.
pub fn step_noise(
    step: &crate::plan::PlannedStep,
    model: &NoiseModel,
    truth: Option<&TwinTruth>,
) -> NoiseModel {
    match (step_truth(step, truth), truth) {
        (Some(part), Some(base)) => for_part(model, base, &part),
        _ => model.clone(),
    }
}
