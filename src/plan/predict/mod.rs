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
use crate::plan::uncertainty::{
    Parts, ThermalInput, frequency_parts, linear_parts, offset_parts, thermal_parts, total,
    uncertainty_keys,
};
use frequency::predict_frequency_step;
pub use linear::linear_design;
use linear::predict_linear_step;
pub use offset::offset_design;
use offset::predict_offset_step;
pub use predicted::{
    AmplitudeStd, DerivedStd, FrequencyPredicted, LinearPredicted, OffsetPredicted, Predicted,
    Prediction, StepPrediction, ThermalPredicted,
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
    let budget = plan.facility.as_ref().map(|f| &f.budget);
    // A fit against a housekeeping channel sees each input at the twin's temperature there.
    let in_channel = |against: Option<&crate::plan::part::Housekeeping>, sensor_c: f64| {
        match against {
        None => Ok(sensor_c),
        Some(h) => truth
            .and_then(|t| t.housekeeping_at(&h.column, sensor_c))
            .ok_or_else(|| {
                format!(
                    "the fit is against {} (column {}), which the twin truth does not model: give it `[housekeeping.{}]`",
                    h.channel, h.column, h.column
                )
            }),
    }
    };
    // The measurement steps are independent of each other: predicted side by side, each
    // the same whatever the number of threads.
    let measured: Vec<Option<Result<(Predicted, Parts), String>>> = plan
        .steps
        .par_iter()
        .map(|step| {
            // A step recorded in a mode of its own is predicted at that mode's rate.
            let rate_hz = step.part.sample_rate_hz.or(rate_hz);
            // A sensor or range of its own is predicted with its own truth and noise.
            let part_truth = crate::plan::noise::step_truth(step, truth);
            let noise = match (&part_truth, truth) {
                (Some(part), Some(base)) => crate::plan::noise::for_part(&noise, base, part),
                _ => noise.clone(),
            };
            let truth = part_truth.as_ref().or(truth);
            Some(match &step.kind {
                PlannedKind::Linear {
                    files,
                    position,
                    r_nom,
                    options,
                    ..
                } => predict_linear_step(
                    plan,
                    files,
                    position,
                    r_nom,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .and_then(|(p, phi)| {
                    let mut parts = linear_parts(
                        &phi,
                        r_nom,
                        noise.run_scatter_sigma,
                        noise.run_scatter_misalignment_deg,
                        budget,
                    )
                    .map_err(|e| e.to_string())?;
                    // B^or follows the offset with temperature: its slope is the offset's.
                    if let (Some(t), Some(truth)) = (p.sensor_temperature_c, truth) {
                        let offset = truth.offset_at(t);
                        parts
                            .values
                            .insert("b_or_mean_nt", [offset.x, offset.y, offset.z]);
                    }
                    Ok((Predicted::Linear(p), parts))
                }),
                PlannedKind::Offset {
                    file,
                    pairs,
                    rotations,
                    options,
                } => {
                    // The part's own truth: a sensor after the first at its own temperature.
                    let sensor_temperature_c = truth
                        .zip(setups.as_deref())
                        .and_then(|(t, s)| run_temperature_c(t, s, file));
                    predict_offset_step(
                        plan,
                        file,
                        pairs,
                        rotations,
                        options,
                        rate_hz,
                        &noise,
                        truth.zip(sensor_temperature_c),
                    )
                    .map(|(p, leak)| {
                        let mut parts = offset_parts(budget, leak);
                        if let (Some(t), Some(truth)) = (sensor_temperature_c, truth) {
                            let offset = truth.offset_at(t);
                            parts
                                .values
                                .insert("offset_ent", [offset.x, offset.y, offset.z]);
                        }
                        let p = OffsetPredicted {
                            sensor_temperature_c,
                            ..p
                        };
                        (Predicted::Offset(p), parts)
                    })
                }
                PlannedKind::Frequency { file, options, .. } => predict_frequency_step(
                    plan,
                    file,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .map(|p| {
                    let parts = frequency_parts(
                        p.fs_error_std_hz.map(|s| s.map(|_| p.rate_hz)),
                        p.f3db_expected_hz,
                        budget,
                    );
                    (Predicted::Frequency(p), parts)
                }),
                PlannedKind::Thermal { .. } => return None,
            })
        })
        .collect();
    // The thermal fits, in plan order, over the predictions before them.
    let mut done: BTreeMap<String, Predicted> = BTreeMap::new();
    let mut done_parts: BTreeMap<String, Parts> = BTreeMap::new();
    let steps = plan
        .steps
        .iter()
        .zip(measured)
        .map(|(step, outcome)| {
            // A thermal fit of a sensor or range of its own, with its noise.
            let noise = crate::plan::noise::step_noise(step, &noise, truth);
            let outcome = match (outcome, &step.kind) {
                (Some(o), _) => o,
                (
                    None,
                    PlannedKind::Thermal {
                        kind,
                        inputs,
                        order,
                        against,
                    },
                ) => predict_thermal(*kind, inputs, *order, &done, &noise, &|sensor_c| {
                    in_channel(against.as_ref(), sensor_c)
                })
                .and_then(|p| {
                    let parts = thermal_prediction_parts(
                        *kind,
                        inputs,
                        *order,
                        &p,
                        &done_parts,
                        &noise,
                        budget,
                        against.as_ref(),
                    )?;
                    Ok((Predicted::Thermal(p), parts))
                }),
                (None, _) => Err("not a step a prediction knows".into()),
            };
            let (predicted, parts, not_predicted) = match outcome {
                Ok((p, parts)) => {
                    done.insert(step.id.clone(), p.clone());
                    done_parts.insert(step.id.clone(), parts.clone());
                    (Some(p), parts, None)
                }
                Err(why) => (None, Parts::default(), Some(why)),
            };
            let statistical = predicted
                .as_ref()
                .and_then(|p| serde_json::to_value(p).ok())
                .map(|v| uncertainty_keys(&v));
            StepPrediction {
                id: step.id.clone(),
                total: predicted
                    .as_ref()
                    .and_then(|_| total(statistical.as_ref(), &parts)),
                predicted,
                not_predicted,
                parts,
            }
        })
        .collect();
    Prediction {
        noise,
        noise_source,
        steps,
    }
}

/// A thermal fit's reproducibility and systematic parts from its inputs' parts: the run
/// scatter of `σ` and `ξ` through the fit, and each facility error's changes of all the inputs
/// together, with the thermometer's move of the polynomials the inputs' expected values give
/// (the channel's, for a fit `against` a housekeeping channel).
#[allow(clippy::too_many_arguments)]
fn thermal_prediction_parts(
    kind: crate::syntax::ThermalKind,
    inputs: &[String],
    order: usize,
    predicted: &ThermalPredicted,
    done_parts: &BTreeMap<String, Parts>,
    noise: &NoiseModel,
    budget: Option<&crate::engine::facility::FacilityBudget>,
    against: Option<&crate::plan::part::Housekeeping>,
) -> Result<Parts, String> {
    use crate::syntax::ThermalKind;
    let parts: Vec<&Parts> = inputs
        .iter()
        .map(|id| {
            done_parts
                .get(id)
                .ok_or(format!("input {id} has no prediction"))
        })
        .collect::<Result<_, _>>()?;
    let temperatures = &predicted.temperatures_c;
    let thermal_inputs: Vec<ThermalInput> = parts
        .iter()
        .zip(temperatures)
        .map(|(parts, t)| ThermalInput {
            temperature_c: *t,
            parts,
        })
        .collect();
    // The polynomials the inputs' expected values give, for the thermometer's part.
    let names: &[(&str, &str)] = match kind {
        ThermalKind::Linear => &[
            ("sigma", "sigma"),
            ("misalignment_deg", "misalignment_deg"),
            ("b_or_ent", "b_or_mean_nt"),
        ],
        ThermalKind::Offset => &[("b_off_ent", "offset_ent")],
        ThermalKind::Frequency => &[("f3db_hz", "f3db_hz")],
    };
    let mut polynomials = BTreeMap::new();
    for (polynomial, quantity) in names {
        let per_axis: Option<Vec<Vec<f64>>> = (0..3)
            .map(|a| {
                let values: Option<Vec<f64>> = parts
                    .iter()
                    .map(|p| p.values.get(quantity).map(|v| v[a]))
                    .collect();
                crate::engine::fit_polynomial(temperatures, &values?, order)
                    .ok()
                    .map(|f| f.coefficients)
            })
            .collect();
        if let Some(per_axis) = per_axis {
            polynomials.insert((*polynomial).to_owned(), per_axis);
        }
    }
    let run_scatter: BTreeMap<&str, [f64; 3]> = match kind {
        ThermalKind::Linear => BTreeMap::from([
            ("sigma", noise.run_scatter_sigma),
            ("misalignment_deg", noise.run_scatter_misalignment_deg),
        ]),
        _ => BTreeMap::new(),
    };
    // A polynomial without expected values still takes the run scatter.
    for name in run_scatter.keys() {
        polynomials
            .entry((*name).to_owned())
            .or_insert_with(|| vec![vec![0.0; order + 1]; 3]);
    }
    thermal_parts(
        &polynomials,
        order,
        &thermal_inputs,
        &run_scatter,
        budget,
        against,
    )
    .map_err(|e| e.to_string())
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
