//! What a campaign will achieve, before anything is measured: each step's predicted statistical
//! 1σ from its design (levels, dwell, settle, rate, trend order) and a noise model, by the
//! design's covariance ([`crate::engine::predict`]), not by simulation.

use rayon::prelude::*;
use std::collections::BTreeMap;

use super::{Plan, PlannedKind};
use crate::data::twin::{self, TwinTruth};
use crate::engine::predict::NoiseModel;

mod frequency;
mod linear;
mod offset;
mod predicted;
mod runs;
mod thermal;
use frequency::predict_frequency_step;
pub use linear::linear_design;
use linear::predict_linear_step;
pub use offset::offset_design;
use offset::predict_offset_step;
pub use predicted::{
    AmplitudeStd, FrequencyPredicted, LinearPredicted, OffsetPredicted, Predicted, Prediction,
    StepPrediction, ThermalPredicted,
};
use runs::run_temperature_c;
use thermal::predict_thermal;

/// Predicts every step of `plan` under `noise`, with `truth` (the campaign's twin, where it
/// names one) for the expected `Φ` at each run's temperature; without it, `Φ` is the nominal
/// `R_nom`. `noise_source` says where the noise model came from.
pub fn predict(
    plan: &Plan,
    truth: Option<&TwinTruth>,
    noise: NoiseModel,
    noise_source: String,
) -> Prediction {
    let rate_hz = plan
        .instrument
        .sample_rate_hz
        .or_else(|| truth.map(TwinTruth::recorder_rate_hz));
    let setups = truth.map(|t| {
        twin::setups(
            t,
            &plan.recordings.recordings,
            &plan.recordings.thermal_events,
        )
    });
    // The measurement steps are independent of each other: predicted side by side, each
    // the same whatever the number of threads.
    let measured: Vec<Option<Result<Predicted, String>>> = plan
        .steps
        .par_iter()
        .map(|step| {
            Some(match &step.kind {
                PlannedKind::Linear {
                    file,
                    position,
                    r_nom,
                    options,
                    ..
                } => predict_linear_step(
                    plan,
                    file,
                    position,
                    r_nom,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .map(Predicted::Linear),
                PlannedKind::Offset {
                    file,
                    pairs,
                    options,
                    ..
                } => predict_offset_step(plan, file, pairs, options, rate_hz, &noise).map(|p| {
                    Predicted::Offset(OffsetPredicted {
                        sensor_temperature_c: truth
                            .zip(setups.as_deref())
                            .and_then(|(t, s)| run_temperature_c(t, s, file)),
                        ..p
                    })
                }),
                PlannedKind::Frequency { file, options, .. } => predict_frequency_step(
                    plan,
                    file,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .map(Predicted::Frequency),
                PlannedKind::Thermal { .. } => return None,
            })
        })
        .collect();
    // The thermal fits, in plan order, over the predictions before them.
    let mut done: BTreeMap<String, Predicted> = BTreeMap::new();
    let steps = plan
        .steps
        .iter()
        .zip(measured)
        .map(|(step, outcome)| {
            let outcome = match (outcome, &step.kind) {
                (Some(o), _) => o,
                (
                    None,
                    PlannedKind::Thermal {
                        kind,
                        inputs,
                        order,
                    },
                ) => predict_thermal(*kind, inputs, *order, &done, &noise).map(Predicted::Thermal),
                (None, _) => Err("not a step a prediction knows".into()),
            };
            let (predicted, not_predicted) = match outcome {
                Ok(p) => {
                    done.insert(step.id.clone(), p.clone());
                    (Some(p), None)
                }
                Err(why) => (None, Some(why)),
            };
            StepPrediction {
                id: step.id.clone(),
                predicted,
                not_predicted,
            }
        })
        .collect();
    Prediction {
        noise,
        noise_source,
        steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CoilAxis;
    use crate::plan::predict::twin::FieldProgram;

    #[test]
    fn the_design_drops_each_block_s_settle_time() {
        // Zero, +1000, zero, −1000, zero on X for 2 s each at 10 Hz, 0.5 s settle: five blocks
        // of 20 samples, each less its first 5.
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X],
            levels_nt: vec![1000.0],
            both_signs: true,
            dwell_s: 2.0,
            zero_between: true,
        };
        let design = linear_design(&program, 10.0, 0.5, 1e-6, 0.0);
        assert_eq!(design.t_s.len(), 5 * 15);
        assert_eq!(design.t_s[0], 0.5);
        assert_eq!(design.field_nt[15].x, 1000.0);
        assert_eq!(design.field_nt[45].x, -1000.0);
    }
}
