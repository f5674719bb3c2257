//! A thermal fit's predicted coefficient 1σ from its inputs' temperatures and predictions,
//! with the run scatter and the drift's correlation between runs.
use super::{Predicted, ThermalPredicted};
use crate::engine::predict::NoiseModel;
use std::collections::BTreeMap;

/// The predicted statistical 1σ of the coefficients of a thermal fit of `kind` and `order` over
/// `inputs`, from the inputs' predictions in `done`: each input scatters by its statistical 1σ,
/// the drift's share correlated between runs. One run's own departure of `σ` and `ξ` (the run
/// scatter) is the reproducibility part ([`crate::plan::uncertainty::thermal_parts`]).
/// `in_channel` turns an input's sensor temperature into the channel the fit is against.
pub(super) fn predict_thermal(
    kind: crate::syntax::ThermalKind,
    inputs: &[String],
    order: usize,
    done: &BTreeMap<String, Predicted>,
    noise: &NoiseModel,
    in_channel: &dyn Fn(f64) -> Result<f64, String>,
) -> Result<ThermalPredicted, String> {
    use crate::syntax::ThermalKind;
    // Per input: its temperature and, per quantity, its 1σ per axis and its drift loading
    // (the drift's share of that 1σ, correlated between runs).
    let mut temperatures_c = Vec::new();
    type PerInput<'a> = Vec<([f64; 3], Option<&'a crate::engine::predict::DriftLoading>)>;
    let mut stds: BTreeMap<&'static str, PerInput> = BTreeMap::new();
    let no_twin =
        "the inputs' temperatures come from a twin's thermal model, and the campaign names no twin";
    for id in inputs {
        let predicted = done
            .get(id)
            .ok_or_else(|| format!("input {id} has no prediction"))?;
        match (kind, predicted) {
            (ThermalKind::Linear, Predicted::Linear(p)) => {
                temperatures_c.push(in_channel(p.sensor_temperature_c.ok_or(no_twin)?)?);
                stds.entry("sigma").or_default().push((p.sigma_std, None));
                stds.entry("misalignment_deg")
                    .or_default()
                    .push((p.misalignment_std_deg, None));
                stds.entry("b_or_ent")
                    .or_default()
                    .push((p.b_or_mean_std_ent, Some(&p.b_or_drift)));
            }
            (ThermalKind::Offset, Predicted::Offset(p)) => {
                temperatures_c.push(in_channel(p.sensor_temperature_c.ok_or(no_twin)?)?);
                stds.entry("b_off_ent")
                    .or_default()
                    .push((p.offset_sem_ent, Some(&p.offset_drift)));
            }
            (ThermalKind::Frequency, Predicted::Frequency(p)) => {
                temperatures_c.push(in_channel(p.sensor_temperature_c.ok_or(no_twin)?)?);
                let std = p.f3db_std_hz.ok_or_else(|| {
                    format!("input {id}'s corner is not predicted: its design's response never crosses −3 dB")
                })?;
                let [Some(x), Some(y), Some(z)] = std else {
                    return Err(format!(
                        "input {id} will not see the field on every axis, and a thermal fit of the corners takes all three"
                    ));
                };
                let std = [x, y, z];
                stds.entry("f3db_hz").or_default().push((std, None));
            }
            _ => return Err(format!("input {id} is not of the fit's kind")),
        }
    }
    let mut coefficient_std = BTreeMap::new();
    let n = temperatures_c.len();
    for (quantity, per_input) in stds {
        let per_axis: Option<Vec<Vec<f64>>> = (0..3)
            .map(|axis| {
                // The drift's part is shared between runs; the rest is each run's own.
                let covariance = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                    let (std_i, drift_i) = &per_input[i];
                    let (_, drift_j) = &per_input[j];
                    let shared = match (drift_i, drift_j) {
                        (Some(a), Some(b)) => a.covariance(b, axis, &noise.drift),
                        _ => 0.0,
                    };
                    if i == j {
                        std_i[axis].powi(2).max(shared)
                    } else {
                        shared
                    }
                });
                let covariance = crate::engine::predict::predict_polynomial(
                    &temperatures_c,
                    &covariance,
                    order,
                )?;
                Some(
                    (0..=order)
                        .map(|k| covariance[(k, k)].max(0.0).sqrt())
                        .collect(),
                )
            })
            .collect();
        let per_axis = per_axis.ok_or_else(|| {
            format!(
                "the inputs' temperatures ({}) do not determine a polynomial of order {order}",
                temperatures_c
                    .iter()
                    .map(|t| format!("{t:.1} °C"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        coefficient_std.insert(quantity.to_owned(), per_axis);
    }
    Ok(ThermalPredicted {
        coefficient_std,
        temperatures_c,
    })
}
