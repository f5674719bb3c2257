//! Every result's uncertainty in its three parts: the statistical part predicted from the
//! step's design and the run's noise model (as `plan --predict` gives it; without a noise
//! model, the fit's own residual-based 1σ, marked `"basis": "residuals"`), the reproducibility
//! part from the noise model's run scatter (without one, from the scatter of the campaign's
//! repeated runs about their thermal fit, less their statistical part; for the statistics of
//! a run's noise and residuals, their scatter over the campaign's runs), and the systematic
//! part from the campaign's facility declaration, the last two taken at the run's own fits;
//! and their total.

use std::collections::BTreeMap;

use crate::data::twin::TwinTruth;
use crate::plan::Plan;
use crate::plan::uncertainty::{
    Parts, ThermalInput, frequency_parts, linear_parts, offset_parts, thermal_parts, total,
    uncertainty_keys,
};
use crate::results::{Results, matrix3 as matrix};

/// The thermal polynomials whose inputs' statistical 1σ the data-driven parts read, and the
/// key of that 1σ in an input's statistical part.
const INPUT_STD: [(&str, &str); 3] = [
    ("sigma", "sigma_std"),
    ("misalignment_deg", "misalignment_std_deg"),
    ("b_off_ent", "offset_sem_ent"),
];

/// The 1σ of a quantity's value, per axis, under `key` of a step's statistical part.
fn statistical_axes(part: Option<&serde_json::Value>, key: &str) -> Option<[f64; 3]> {
    serde_json::from_value(part?.get(key)?.clone()).ok()
}

/// The run-to-run scatter of one run's value about a thermal fit, per axis, where the data
/// show it: the scatter of the fit's inputs about their polynomial (`residual_std`, which
/// holds each input's statistical noise and its run's own departure) less the inputs' mean
/// statistical variance, by quantity of the inputs (`sigma_std`, …), for each input of the fit.
fn scatter_about_fits(
    results: &Results,
    statistical: &BTreeMap<String, serde_json::Value>,
) -> BTreeMap<String, BTreeMap<&'static str, [f64; 3]>> {
    let mut out: BTreeMap<String, BTreeMap<&'static str, [f64; 3]>> = BTreeMap::new();
    for fit in &results.thermal {
        for (polynomial, std_key) in INPUT_STD {
            let Some(residual) = fit.residual_std.get(polynomial).filter(|r| r.len() == 3) else {
                continue;
            };
            let inputs: Vec<[f64; 3]> = fit
                .inputs
                .iter()
                .filter_map(|id| statistical_axes(statistical.get(id), std_key))
                .collect();
            let mean_variance = |a: usize| {
                if inputs.is_empty() {
                    0.0
                } else {
                    inputs.iter().map(|s| s[a] * s[a]).sum::<f64>() / inputs.len() as f64
                }
            };
            let scatter =
                [0, 1, 2].map(|a| (residual[a].powi(2) - mean_variance(a)).max(0.0).sqrt());
            for id in &fit.inputs {
                out.entry(id.clone())
                    .or_default()
                    .insert(polynomial, scatter);
            }
            out.entry(fit.id.clone())
                .or_default()
                .insert(polynomial, scatter);
        }
    }
    out
}

/// How many runs of one kind a campaign needs before the scatter of their noise statistics
/// stands for a run's reproducibility: two give a standard deviation with one degree of freedom.
const MIN_RUNS_FOR_SCATTER: usize = 3;

/// The sample standard deviation of `values` per axis, where there are enough of them.
fn scatter_per_axis(values: &[[f64; 3]]) -> Option<[f64; 3]> {
    if values.len() < MIN_RUNS_FOR_SCATTER {
        return None;
    }
    let n = values.len() as f64;
    Some([0, 1, 2].map(|a| {
        let mean = values.iter().map(|v| v[a]).sum::<f64>() / n;
        let square = values.iter().map(|v| (v[a] - mean).powi(2)).sum::<f64>();
        (square / (n - 1.0)).sqrt()
    }))
}

/// The reproducibility of the statistics of one run's noise and residuals (block stds, the
/// model error's std and extremes, the spread at an offset position, the spread of the rate):
/// no design predicts them, and one run is one draw of a floor that moves between runs, so
/// their 1σ is their standard deviation over the campaign's runs of the same kind (at least
/// three), the same for each run. Keys as the comparison and `diff` read them
/// (`raw_std_ent_std.min`, `fs_std_hz_std`); one object per kind, `None` with too few runs.
struct NoiseStatisticsScatter {
    linear: Option<serde_json::Value>,
    offset: Option<serde_json::Value>,
    frequency: Option<serde_json::Value>,
}

impl NoiseStatisticsScatter {
    fn of(results: &Results) -> Self {
        let linear = |pick: fn(&crate::results::LinearResult) -> [f64; 3]| {
            scatter_per_axis(&results.linear.iter().map(pick).collect::<Vec<_>>())
        };
        let linear = (|| {
            Some(serde_json::json!({
                "raw_std_ent_std": {
                    "min": linear(|r| r.raw_std_ent.min)?,
                    "mean": linear(|r| r.raw_std_ent.mean)?,
                    "max": linear(|r| r.raw_std_ent.max)?,
                },
                "model_error_nt_std": {
                    "std": linear(|r| r.model_error_nt.std)?,
                    "max": linear(|r| r.model_error_nt.max)?,
                    "min": linear(|r| r.model_error_nt.min)?,
                },
            }))
        })();
        let offset = scatter_per_axis(
            &results
                .offset
                .iter()
                .map(|r| r.offset_std_ent)
                .collect::<Vec<_>>(),
        )
        .map(|s| serde_json::json!({ "offset_std_ent_std": s }));
        let frequency = scatter_per_axis(
            &results
                .frequency
                .iter()
                .filter_map(|r| match r.fs_std_hz {
                    [Some(x), Some(y), Some(z)] => Some([x, y, z]),
                    _ => None,
                })
                .collect::<Vec<_>>(),
        )
        .and_then(|fs| {
            let mean: Vec<[f64; 3]> = results
                .frequency
                .iter()
                .map(|r| [r.fs_mean_std_hz; 3])
                .collect();
            Some(serde_json::json!({
                "fs_std_hz_std": fs,
                "fs_mean_std_hz_std": scatter_per_axis(&mean)?[0],
            }))
        });
        NoiseStatisticsScatter {
            linear,
            offset,
            frequency,
        }
    }
}

/// A thermal linear fit's initial rotation is its first input's: the 1σ of that step's `ρ` and
/// rotation angles, in its statistical and reproducibility parts, under the fit's names
/// (`initial_rho_std`, `initial_rotation_angles_std_deg`, `initial_rho_det_std`).
fn initial_rotation_parts(
    statistical: Option<&serde_json::Value>,
    parts: Option<&Parts>,
) -> (Option<serde_json::Value>, Option<serde_json::Value>) {
    let renamed = |part: Option<&serde_json::Value>| {
        let part = part?;
        let mut out = serde_json::Map::new();
        for (from, to) in [
            ("rho_std", "initial_rho_std"),
            ("rotation_angles_std_deg", "initial_rotation_angles_std_deg"),
            ("rho_det_std", "initial_rho_det_std"),
        ] {
            if let Some(v) = part.get(from) {
                out.insert(to.to_owned(), v.clone());
            }
        }
        (!out.is_empty()).then_some(serde_json::Value::Object(out))
    };
    (
        renamed(statistical),
        renamed(parts.and_then(|p| p.reproducibility.as_ref())),
    )
}

/// Adds the keys of `extra` (an object) to a part, creating it where there is none.
fn merge_into(part: &mut Option<serde_json::Value>, extra: &Option<serde_json::Value>) {
    let Some(serde_json::Value::Object(extra)) = extra else {
        return;
    };
    let target = part.get_or_insert_with(|| serde_json::json!({}));
    if let serde_json::Value::Object(map) = target {
        map.extend(extra.clone());
    }
}

/// A step's residual-based 1σ as its statistical part, where no noise model predicts one:
/// too small where the noise is correlated (docs/uncertainty.md), but the data's own.
fn from_residuals(values: serde_json::Value) -> serde_json::Value {
    let mut v = values;
    v["basis"] = serde_json::json!("residuals");
    v
}

/// A thermal fit's statistical part from its inputs' statistical 1σ (`std_key` of each
/// input, by polynomial), where no noise model predicts one.
fn thermal_from_inputs(
    fit: &crate::results::ThermalResult,
    temperatures_c: &[f64],
    statistical: &BTreeMap<String, serde_json::Value>,
) -> Option<serde_json::Value> {
    let mut coefficient_std = serde_json::Map::new();
    for (polynomial, std_key) in INPUT_STD {
        if !fit.residual_std.contains_key(polynomial)
            && !fit.coefficient_std.contains_key(polynomial)
        {
            continue;
        }
        let inputs: Option<Vec<[f64; 3]>> = fit
            .inputs
            .iter()
            .map(|id| statistical_axes(statistical.get(id), std_key))
            .collect();
        let Some(inputs) = inputs else { continue };
        let per_axis: Option<Vec<Vec<f64>>> = (0..3)
            .map(|a| {
                let variances: Vec<f64> = inputs.iter().map(|s| s[a] * s[a]).collect();
                let c = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(variances));
                let cov =
                    crate::engine::predict::predict_polynomial(temperatures_c, &c, fit.order)?;
                Some(
                    (0..=fit.order)
                        .map(|k| cov[(k, k)].max(0.0).sqrt())
                        .collect(),
                )
            })
            .collect();
        if let Some(per_axis) = per_axis {
            coefficient_std.insert(polynomial.to_owned(), serde_json::json!(per_axis));
        }
    }
    (!coefficient_std.is_empty()).then(|| {
        from_residuals(serde_json::json!({
            "coefficient_std": coefficient_std,
            "temperatures_c": temperatures_c,
        }))
    })
}

/// Gives every result of `results` its parts and total; `predicted` is the statistical part
/// the noise model predicts ([`super::prediction::predicted_parts`]), where it predicts one.
pub(super) fn attach(
    plan: &Plan,
    truth: Option<&TwinTruth>,
    predicted: Option<&super::prediction::PredictedParts>,
    results: &mut Results,
) {
    let noise = crate::plan::noise::default_noise(plan, truth);
    let statistical: BTreeMap<String, serde_json::Value> = match (&noise, predicted) {
        (Some(_), Some(predicted)) => {
            results.noise_model = Some(predicted.noise_model.clone());
            predicted.steps.clone()
        }
        _ => BTreeMap::new(),
    };
    let mut statistical = statistical;
    if noise.is_none() {
        for r in &results.linear {
            let mut v = serde_json::json!({ "phi_std": r.phi_std });
            if let Some(derived) = &r.derived_std {
                for (key, value) in crate::plan::uncertainty::derived_json(derived) {
                    v[crate::plan::uncertainty::std_key(key)] = value;
                }
            }
            for (key, value) in [
                ("sigma_std", r.sigma_std),
                ("misalignment_std_deg", r.misalignment_std_deg),
                ("rotation_angles_std_deg", r.rotation_angles_std_deg),
            ] {
                if let Some(value) = value {
                    v[key] = serde_json::json!(value);
                }
            }
            statistical.insert(r.id.clone(), from_residuals(v));
        }
        for r in &results.offset {
            let v = serde_json::json!({ "offset_sem_ent": r.offset_sem_ent });
            statistical.insert(r.id.clone(), from_residuals(v));
        }
    }
    let budget = plan.facility.as_ref().map(|f| &f.budget);
    // Each step's run scatter: its sensor and range's own noise model's.
    // Each step's run scatter, its sensor and range's own noise model's, found once.
    let scatter: BTreeMap<&str, ([f64; 3], [f64; 3])> = plan
        .steps
        .iter()
        .filter_map(|step| {
            let (n, _) = noise.as_ref()?;
            let n = crate::plan::noise::step_noise(step, n, truth);
            Some((
                step.id.as_str(),
                (n.run_scatter_sigma, n.run_scatter_misalignment_deg),
            ))
        })
        .collect();
    let declared_of = |id: &str| scatter.get(id).copied().unwrap_or(([0.0; 3], [0.0; 3]));
    // The noise model's run scatter where it declares one, else what the thermal fits show.
    let declared = scatter
        .values()
        .any(|(sigma, xi)| sigma.iter().chain(xi).any(|s| *s > 0.0));
    let shown = if declared {
        BTreeMap::new()
    } else {
        scatter_about_fits(results, &statistical)
    };
    let scatter_of = |id: &str, name: &str, declared: [f64; 3]| -> [f64; 3] {
        shown
            .get(id)
            .and_then(|s| s.get(name))
            .copied()
            .unwrap_or(declared)
    };
    let part = |id: &str| statistical.get(id).cloned();
    let with_total = |stat: &Option<serde_json::Value>, parts: &Parts| {
        let stat = stat.as_ref().map(uncertainty_keys);
        total(stat.as_ref(), parts)
    };
    let noise_statistics = NoiseStatisticsScatter::of(results);
    // Each input's sensor temperature, its housekeeping ones and its parts.
    type Input = (f64, BTreeMap<String, f64>, Parts);
    let mut inputs: BTreeMap<String, Input> = BTreeMap::new();
    for r in &mut results.linear {
        r.statistical = part(&r.id);
        let parts = linear_parts(
            &matrix(&r.phi),
            &matrix(&r.r_nom),
            scatter_of(&r.id, "sigma", declared_of(&r.id).0),
            scatter_of(&r.id, "misalignment_deg", declared_of(&r.id).1),
            budget,
        );
        if let Ok(mut parts) = parts {
            parts.values.insert("b_or_mean_nt", r.b_or_mean_nt);
            merge_into(&mut parts.reproducibility, &noise_statistics.linear);
            r.total = with_total(&r.statistical, &parts);
            inputs.insert(
                r.id.clone(),
                (
                    r.mean_sensor_temperature_c,
                    r.housekeeping_temperature_c.clone(),
                    parts.clone(),
                ),
            );
            r.parts = parts;
        }
    }
    for r in &mut results.offset {
        r.statistical = part(&r.id);
        let leak = super::leak::offset_leak(plan, &results.linear, r);
        let mut parts = offset_parts(budget, leak);
        parts.values.insert("offset_ent", r.offset_ent);
        let scatter = scatter_of(&r.id, "b_off_ent", [0.0; 3]);
        if scatter.iter().any(|s| *s > 0.0) {
            parts.reproducibility = Some(serde_json::json!({ "offset_sem_ent": scatter }));
        }
        merge_into(&mut parts.reproducibility, &noise_statistics.offset);
        r.total = with_total(&r.statistical, &parts);
        inputs.insert(
            r.id.clone(),
            (
                r.mean_sensor_temperature_c,
                r.housekeeping_temperature_c.clone(),
                parts.clone(),
            ),
        );
        r.parts = parts;
    }
    for r in &mut results.frequency {
        r.statistical = part(&r.id);
        let mut parts = frequency_parts(r.fs_hz, Some(r.f3db_hz), budget);
        merge_into(&mut parts.reproducibility, &noise_statistics.frequency);
        r.total = with_total(&r.statistical, &parts);
        inputs.insert(
            r.id.clone(),
            (
                r.mean_sensor_temperature_c,
                r.housekeeping_temperature_c.clone(),
                parts.clone(),
            ),
        );
        r.parts = parts;
    }
    for r in &mut results.thermal {
        r.statistical = part(&r.id);
        let polynomials: BTreeMap<String, Vec<Vec<f64>>> = [
            ("sigma", &r.sigma),
            ("misalignment_deg", &r.misalignment_deg),
            ("b_or_ent", &r.b_or_ent),
            ("b_off_ent", &r.b_off_ent),
            ("f3db_hz", &r.f3db_hz),
        ]
        .into_iter()
        .filter_map(|(name, p)| Some((name.to_owned(), p.clone()?)))
        .collect();
        let of_inputs: Option<Vec<ThermalInput>> = r
            .inputs
            .iter()
            .map(|id| {
                let (sensor_c, housekeeping_c, parts) = inputs.get(id)?;
                // In the channel the fit is against.
                let temperature_c = match &r.temperature_channel {
                    Some(channel) => *housekeeping_c.get(channel)?,
                    None => *sensor_c,
                };
                Some(ThermalInput {
                    temperature_c,
                    parts,
                })
            })
            .collect();
        let Some(of_inputs) = of_inputs else { continue };
        if r.statistical.is_none() && noise.is_none() {
            let temperatures: Vec<f64> = of_inputs.iter().map(|i| i.temperature_c).collect();
            r.statistical = thermal_from_inputs(r, &temperatures, &statistical);
        }
        let run_scatter: BTreeMap<&str, [f64; 3]> = match r.kind.as_str() {
            "linear" => BTreeMap::from([
                ("sigma", scatter_of(&r.id, "sigma", declared_of(&r.id).0)),
                (
                    "misalignment_deg",
                    scatter_of(&r.id, "misalignment_deg", declared_of(&r.id).1),
                ),
            ]),
            "offset" => BTreeMap::from([("b_off_ent", scatter_of(&r.id, "b_off_ent", [0.0; 3]))]),
            _ => BTreeMap::new(),
        };
        let against = plan
            .steps
            .iter()
            .find(|s| s.id == r.id)
            .and_then(|s| match &s.kind {
                crate::plan::PlannedKind::Thermal { against, .. } => against.as_ref(),
                _ => None,
            });
        if let Ok(mut parts) = thermal_parts(
            &polynomials,
            r.order,
            &of_inputs,
            &run_scatter,
            budget,
            against,
        ) {
            if let Some(initial) = r.initial_step.clone() {
                let (stat, repro) = initial_rotation_parts(
                    statistical.get(&initial),
                    inputs.get(&initial).map(|(_, _, p)| p),
                );
                merge_into(&mut r.statistical, &stat);
                merge_into(&mut parts.reproducibility, &repro);
            }
            r.total = with_total(&r.statistical, &parts);
            r.parts = parts;
        }
    }
}
