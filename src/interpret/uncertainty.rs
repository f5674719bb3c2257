//! Every result's uncertainty in its three parts: the statistical part predicted from the
//! step's design and the run's noise model (as `plan --predict` gives it), the reproducibility
//! part from the noise model's run scatter, and the systematic part from the campaign's
//! facility declaration, the last two taken at the run's own fits; and their total.

use std::collections::BTreeMap;

use crate::data::twin::TwinTruth;
use crate::plan::Plan;
use crate::plan::uncertainty::{
    Parts, ThermalInput, frequency_parts, linear_parts, offset_parts, thermal_parts, total,
    uncertainty_keys,
};
use crate::results::{Mat3, Results};

fn matrix(m: &Mat3) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_fn(|r, c| m[r][c])
}

/// Gives every result of `results` its parts and total.
pub(super) fn attach(plan: &Plan, truth: Option<&TwinTruth>, results: &mut Results) {
    let noise = crate::plan::noise::default_noise(plan, truth);
    let statistical: BTreeMap<String, serde_json::Value> = match &noise {
        Some((model, from)) => {
            let prediction =
                crate::plan::predict::predict(plan, truth, model.clone(), from.clone());
            results.noise_model = Some(serde_json::json!({
                "from": prediction.noise_source,
                "model": prediction.noise,
            }));
            prediction
                .steps
                .iter()
                .filter_map(|s| {
                    Some((
                        s.id.clone(),
                        serde_json::to_value(s.predicted.as_ref()?).ok()?,
                    ))
                })
                .collect()
        }
        None => BTreeMap::new(),
    };
    let budget = plan.facility.as_ref().map(|f| &f.budget);
    let (scatter_sigma, scatter_xi) = noise.as_ref().map_or(([0.0; 3], [0.0; 3]), |(n, _)| {
        (n.run_scatter_sigma, n.run_scatter_misalignment_deg)
    });
    let part = |id: &str| statistical.get(id).cloned();
    let with_total = |stat: &Option<serde_json::Value>, parts: &Parts| {
        let stat = stat.as_ref().map(uncertainty_keys);
        total(stat.as_ref(), parts)
    };
    let mut inputs: BTreeMap<String, (f64, Parts)> = BTreeMap::new();
    for r in &mut results.linear {
        r.statistical = part(&r.id);
        let parts = linear_parts(
            &matrix(&r.phi),
            &matrix(&r.r_nom),
            scatter_sigma,
            scatter_xi,
            budget,
        );
        if let Ok(mut parts) = parts {
            parts.values.insert("b_or_mean_nt", r.b_or_mean_nt);
            r.total = with_total(&r.statistical, &parts);
            inputs.insert(r.id.clone(), (r.mean_sensor_temperature_c, parts.clone()));
            r.parts = parts;
        }
    }
    for r in &mut results.offset {
        r.statistical = part(&r.id);
        let mut parts = offset_parts(budget);
        parts.values.insert("offset_ent", r.offset_ent);
        r.total = with_total(&r.statistical, &parts);
        inputs.insert(r.id.clone(), (r.mean_sensor_temperature_c, parts.clone()));
        r.parts = parts;
    }
    for r in &mut results.frequency {
        r.statistical = part(&r.id);
        let parts = frequency_parts(r.fs_hz, Some(r.f3db_hz), budget);
        r.total = with_total(&r.statistical, &parts);
        inputs.insert(r.id.clone(), (r.mean_sensor_temperature_c, parts.clone()));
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
                let (t, parts) = inputs.get(id)?;
                Some(ThermalInput {
                    temperature_c: *t,
                    parts,
                })
            })
            .collect();
        let Some(of_inputs) = of_inputs else { continue };
        let run_scatter: BTreeMap<&str, [f64; 3]> = if r.kind == "linear" {
            BTreeMap::from([("sigma", scatter_sigma), ("misalignment_deg", scatter_xi)])
        } else {
            BTreeMap::new()
        };
        if let Ok(parts) = thermal_parts(&polynomials, r.order, &of_inputs, &run_scatter, budget) {
            r.total = with_total(&r.statistical, &parts);
            r.parts = parts;
        }
    }
}
