//! The parts of a step's 1σ besides the statistical one, under the names the statistical part
//! uses (`sigma_std`, `misalignment_std_deg`, `phi_std`, a thermal fit's `coefficient_std`):
//!
//! - **reproducibility**: how far a repeated run lands, from one run's own departure of `σ` and
//!   `ξ` from the instrument's polynomials (the noise model's run scatter), carried to `Φ` and
//!   through a thermal fit;
//! - **systematic**: the facility's declared errors ([`crate::engine::facility`]), each the same
//!   draw for every run, so a thermal fit takes each error's changes of all its inputs together.
//!
//! Both `plan --predict` (from the expected `Φ` of each run) and a run (from its own fits)
//! assemble them here, so a prediction and a result name and add them alike. The total is the
//! quadrature of the three, which are independent.

use nalgebra::{Matrix3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

use crate::engine::EngineError;
use crate::engine::decompose::{DerivedMatrices, Misalignment, compose, decompose};
use crate::engine::facility::{
    Component, FacilityBudget, linear_shift, thermometer_shift, timing_shift,
};

/// The reproducibility and systematic parts of one step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Parts {
    /// One run's own departure, where the noise model has one for the step's quantities.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reproducibility: Option<Value>,
    /// The facility's errors together, where the campaign declares them, and an offset's
    /// residual-field leak.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub systematic: Option<Value>,
    /// Per facility error (and an offset's `residual_field_leak`), the change of each
    /// quantity at its +1σ (signed), under the quantity's own name (`sigma`, `phi`, `fs_hz`,
    /// a thermal fit's polynomial): what a combination of steps needs, since each error is
    /// the same in every run.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub systematic_components: BTreeMap<String, Value>,
    /// The values the parts were taken at, per quantity and axis (`sigma`, `misalignment_deg`,
    /// `b_or_ent`, `b_off_ent`, `f3db_hz`): a thermal fit's thermometer part needs its slope.
    #[serde(skip)]
    #[schemars(skip)]
    pub values: BTreeMap<&'static str, [f64; 3]>,
}

/// The name of the 1σ of a quantity in a statistical part (`sigma` → `sigma_std`).
pub fn std_key(quantity: &str) -> String {
    match quantity {
        "misalignment_deg" => "misalignment_std_deg".into(),
        "rotation_angles_deg" => "rotation_angles_std_deg".into(),
        "initial_rotation_angles_deg" => "initial_rotation_angles_std_deg".into(),
        "mounting_rotation_angles_deg" => "mounting_rotation_angles_std_deg".into(),
        "mean_sensor_temperature_c" => "mean_sensor_temperature_std_c".into(),
        "fs_hz" => "fs_error_std_hz".into(),
        "f3db_hz" => "f3db_std_hz".into(),
        "offset_ent" => "offset_sem_ent".into(),
        "residual_ent" => "residual_std_ent".into(),
        "b_or_mean_nt" => "b_or_mean_std_ent".into(),
        other => format!("{other}_std"),
    }
}

/// The square root of the sum of the squares of `values`, leaf by leaf (objects key by key,
/// arrays element by element; a key or element one value lacks counts as 0).
pub fn root_sum_square(values: &[&Value]) -> Value {
    fn squares(values: &[&Value]) -> Value {
        // A quantity an axis does not have (`null`: a frequency axis that sees no field) has
        // no 1σ; beside numbers it adds nothing.
        if values.iter().all(|v| v.is_null()) && !values.is_empty() {
            return Value::Null;
        }
        if values.iter().all(|v| v.is_number() || v.is_null()) {
            return json!(
                values
                    .iter()
                    .filter_map(|v| v.as_f64())
                    .map(|x| x * x)
                    .sum::<f64>()
            );
        }
        if values.iter().all(|v| v.is_array()) {
            let n = values
                .iter()
                .filter_map(|v| v.as_array())
                .map(Vec::len)
                .max();
            return Value::Array(
                (0..n.unwrap_or(0))
                    .map(|i| {
                        let items: Vec<&Value> =
                            values.iter().filter_map(|v| v.as_array()?.get(i)).collect();
                        squares(&items)
                    })
                    .collect(),
            );
        }
        let mut out = Map::new();
        let keys: std::collections::BTreeSet<&String> = values
            .iter()
            .filter_map(|v| v.as_object())
            .flat_map(|m| m.keys())
            .collect();
        for key in keys {
            let items: Vec<&Value> = values.iter().filter_map(|v| v.get(key)).collect();
            out.insert(key.clone(), squares(&items));
        }
        Value::Object(out)
    }
    fn root(v: Value) -> Value {
        match v {
            Value::Number(n) => json!(n.as_f64().unwrap_or(0.0).max(0.0).sqrt()),
            Value::Array(items) => Value::Array(items.into_iter().map(root).collect()),
            Value::Object(map) => {
                Value::Object(map.into_iter().map(|(k, v)| (k, root(v))).collect())
            }
            other => other,
        }
    }
    root(squares(values))
}

/// The keys of a statistical part that are 1σ of a quantity (`sigma_std`, `offset_sem_ent`,
/// `coefficient_std`), without the statistics beside them (`samples_used`, `fs_std_hz`, the
/// spread of the segments, and the amplitudes' list).
pub fn uncertainty_keys(statistical: &Value) -> Value {
    let kept: Map<String, Value> = statistical
        .as_object()
        .into_iter()
        .flatten()
        .filter(|(k, _)| {
            (k.contains("_std") || k.contains("_sem"))
                && !matches!(k.as_str(), "fs_std_hz" | "amplitudes_std")
        })
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    Value::Object(kept)
}

/// The total of a step's parts: their quadrature, under the statistical part's names.
pub fn total(statistical: Option<&Value>, parts: &Parts) -> Option<Value> {
    let present: Vec<&Value> = [
        statistical,
        parts.reproducibility.as_ref(),
        parts.systematic.as_ref(),
    ]
    .into_iter()
    .flatten()
    .collect();
    (!present.is_empty()).then(|| root_sum_square(&present))
}

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn m3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[(r, c)]))
}

/// The 1σ of each quantity from its components' signed changes, under the 1σ names.
fn systematic_of(components: &BTreeMap<String, Value>) -> Option<Value> {
    if components.is_empty() {
        return None;
    }
    let all: Vec<&Value> = components.values().collect();
    let rss = root_sum_square(&all);
    let renamed: Map<String, Value> = rss
        .as_object()
        .into_iter()
        .flatten()
        .map(|(k, v)| (std_key(k), v.clone()))
        .collect();
    Some(Value::Object(renamed))
}

/// The temperature part of every step: the thermometer's error, where declared.
fn thermometer_component(budget: &FacilityBudget, components: &mut BTreeMap<String, Value>) {
    for (name, c) in budget.components() {
        if let Component::Thermometer(delta_c) = c {
            components.insert(name, json!({ "mean_sensor_temperature_c": delta_c }));
        }
    }
}

/// The derived matrices under their names in `results.json` (`rho`, `omega`, `phi_reduced`,
/// `mounting_rotation`, `rho_det`).
pub fn derived_json(d: &DerivedMatrices) -> [(&'static str, Value); 5] {
    [
        ("rho", json!(m3(&d.rho))),
        ("omega", json!(m3(&d.omega))),
        ("phi_reduced", json!(m3(&d.phi_reduced))),
        ("mounting_rotation", json!(m3(&d.mounting))),
        ("rho_det", json!(d.rho_det)),
    ]
}

/// A linear step's parts, for its fitted (or expected) `phi` in a position of nominal rotation
/// `r_nom`: the run scatter of `σ` and `ξ` carried to `Φ`, and each field error of `budget`.
pub fn linear_parts(
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    run_scatter_sigma: [f64; 3],
    run_scatter_misalignment_deg: [f64; 3],
    budget: Option<&FacilityBudget>,
) -> Result<Parts, EngineError> {
    let d = decompose(phi, r_nom)?;
    let mut parts = Parts::default();
    parts.values.insert("sigma", v3(&d.sigma));
    parts
        .values
        .insert("misalignment_deg", d.misalignment.as_array());
    if run_scatter_sigma
        .iter()
        .chain(&run_scatter_misalignment_deg)
        .any(|s| *s > 0.0)
    {
        // Each departure at its 1σ, as the half-difference of ±, composed back into Φ and
        // decomposed again for the derived matrices.
        let mut phi_var = Matrix3::zeros();
        let mut derived_var = [0.0; DerivedMatrices::LEN];
        let mut add = |plus: Matrix3<f64>, minus: Matrix3<f64>| -> Result<(), EngineError> {
            let change = (plus - minus) * 0.5;
            phi_var += change.component_mul(&change);
            let derived = DerivedMatrices::half_difference(
                &decompose(&plus, r_nom)?.derived(),
                &decompose(&minus, r_nom)?.derived(),
            )
            .to_flat();
            for (v, d) in derived_var.iter_mut().zip(derived) {
                *v += d * d;
            }
            Ok(())
        };
        for a in 0..3 {
            let at = |sign: f64| -> Result<Matrix3<f64>, EngineError> {
                let mut sigma = d.sigma;
                sigma[a] += sign * run_scatter_sigma[a];
                compose(r_nom, &d.rho, &d.misalignment, &sigma)
            };
            add(at(1.0)?, at(-1.0)?)?;
        }
        for k in 0..3 {
            let at = |sign: f64| -> Result<Matrix3<f64>, EngineError> {
                let mut angles = d.misalignment.as_array();
                angles[k] += sign * run_scatter_misalignment_deg[k];
                let misalignment = Misalignment {
                    xy_deg: angles[0],
                    xz_deg: angles[1],
                    yz_deg: angles[2],
                };
                compose(r_nom, &d.rho, &misalignment, &d.sigma)
            };
            add(at(1.0)?, at(-1.0)?)?;
        }
        let derived = DerivedMatrices::from_flat(&derived_var.map(f64::sqrt));
        let mut part = json!({
            "sigma_std": run_scatter_sigma,
            "misalignment_std_deg": run_scatter_misalignment_deg,
            "phi_std": m3(&phi_var.map(f64::sqrt)),
        });
        for (key, value) in derived_json(&derived) {
            part[std_key(key)] = value;
        }
        parts.reproducibility = Some(part);
    }
    if let Some(budget) = budget {
        for (name, c) in budget.components() {
            if let Component::Field(m) = c {
                let s = linear_shift(phi, r_nom, &m)?;
                parts.systematic_components.insert(name, {
                    let mut shift = json!({
                        "sigma": v3(&s.sigma),
                        "misalignment_deg": s.misalignment_deg,
                        "rotation_angles_deg": s.rotation_angles_deg,
                        "mounting_rotation_angles_deg": s.mounting_angles_deg,
                        "phi": m3(&s.phi),
                    });
                    for (key, value) in derived_json(&s.derived) {
                        shift[key] = value;
                    }
                    shift
                });
            }
        }
        thermometer_component(budget, &mut parts.systematic_components);
        parts.systematic = systematic_of(&parts.systematic_components);
    }
    Ok(parts)
}

/// An offset step's parts: the facility's field errors do not enter offsets measured at zero
/// field, so only the thermometer's part of its temperature, and the residual field the
/// sensor's own axes leak into the offsets (`leak_ent`, where known: see
/// [`crate::engine::offset::residual_field_leak`]).
pub fn offset_parts(budget: Option<&FacilityBudget>, leak_ent: Option<[f64; 3]>) -> Parts {
    let mut parts = Parts::default();
    if let Some(budget) = budget {
        thermometer_component(budget, &mut parts.systematic_components);
    }
    if let Some(leak) = leak_ent {
        parts
            .systematic_components
            .insert(RESIDUAL_FIELD_LEAK.into(), json!({ "offset_ent": leak }));
    }
    parts.systematic = systematic_of(&parts.systematic_components);
    parts
}

/// The systematic component of an offset that is the residual field seen through the sensor's
/// own axes rather than its nominal ones: the pair formula and the least squares both take it
/// for offset. An error of one instrument in one facility, not noise: a thermal fit takes its
/// inputs' together, as it takes a facility error's.
pub const RESIDUAL_FIELD_LEAK: &str = "residual_field_leak";

/// A frequency step's parts, for its sample rate `fs_hz` and corner `f3db_hz` (each per axis,
/// the corner where there is one): the time base scales both.
pub fn frequency_parts(
    fs_hz: [Option<f64>; 3],
    f3db_hz: Option<[Option<f64>; 3]>,
    budget: Option<&FacilityBudget>,
) -> Parts {
    let mut parts = Parts::default();
    // The values a thermal fit takes: only where every axis has its corner.
    if let Some([Some(x), Some(y), Some(z)]) = f3db_hz {
        parts.values.insert("f3db_hz", [x, y, z]);
    }
    if let Some(budget) = budget {
        for (name, c) in budget.components() {
            if let Component::Timing(tau) = c {
                // An axis that sees no field has no value to move: `null`.
                let shift = |v: [Option<f64>; 3]| v.map(|f| f.map(|f| timing_shift(f, tau)));
                let mut change = json!({ "fs_hz": shift(fs_hz) });
                if let Some(f) = f3db_hz {
                    change["f3db_hz"] = json!(shift(f));
                }
                parts.systematic_components.insert(name, change);
            }
        }
        thermometer_component(budget, &mut parts.systematic_components);
        parts.systematic = systematic_of(&parts.systematic_components);
    }
    parts
}

/// What a thermal fit needs of one input: its temperature and its parts.
#[derive(Debug, Clone, Copy)]
pub struct ThermalInput<'a> {
    /// Its mean sensor temperature \[°C\].
    pub temperature_c: f64,
    /// Its parts.
    pub parts: &'a Parts,
}

/// Which quantity of an input each of a thermal fit's polynomials is fitted to.
fn input_quantity(polynomial: &str) -> &'static str {
    match polynomial {
        "sigma" => "sigma",
        "misalignment_deg" => "misalignment_deg",
        "b_or_ent" => "b_or_mean_nt",
        "b_off_ent" => "offset_ent",
        _ => "f3db_hz",
    }
}

/// A thermal fit's parts for its `polynomials` (by name, per axis, ascending coefficients) of
/// `order` over `inputs`: the run scatter of each input (`run_scatter` per polynomial and axis,
/// independent between runs) through the fit, and each facility error's changes of all the
/// inputs refitted together, with the thermometer's move of every polynomial along `T`.
pub fn thermal_parts(
    polynomials: &BTreeMap<String, Vec<Vec<f64>>>,
    order: usize,
    inputs: &[ThermalInput<'_>],
    run_scatter: &BTreeMap<&str, [f64; 3]>,
    budget: Option<&FacilityBudget>,
    against: Option<&crate::plan::part::Housekeeping>,
) -> Result<Parts, EngineError> {
    let temperatures: Vec<f64> = inputs.iter().map(|i| i.temperature_c).collect();
    let mut parts = Parts::default();
    let mut reproducibility = Map::new();
    for (name, scatter) in run_scatter {
        if !polynomials.contains_key(*name) || scatter.iter().all(|s| *s == 0.0) {
            continue;
        }
        let per_axis: Option<Vec<Vec<f64>>> = (0..3)
            .map(|a| {
                let n = temperatures.len();
                let c = nalgebra::DMatrix::from_diagonal_element(n, n, scatter[a] * scatter[a]);
                let cov = crate::engine::predict::predict_polynomial(&temperatures, &c, order)?;
                Some((0..=order).map(|k| cov[(k, k)].max(0.0).sqrt()).collect())
            })
            .collect();
        if let Some(per_axis) = per_axis {
            reproducibility.insert((*name).to_owned(), json!(per_axis));
        }
    }
    if !reproducibility.is_empty() {
        parts.reproducibility = Some(json!({ "coefficient_std": reproducibility }));
    }
    // Every facility error, then every error the inputs carry that the facility does not
    // declare (an offset's residual-field leak): each the same in every input.
    let mut components: Vec<(String, Option<f64>)> = budget
        .map(FacilityBudget::components)
        .unwrap_or_default()
        .into_iter()
        .filter_map(|(name, c)| match c {
            // A fit against a housekeeping channel is in that channel's thermometer.
            Component::Thermometer(_) if against.is_some() => None,
            Component::Thermometer(delta_c) => Some((name, Some(delta_c))),
            _ => Some((name, None)),
        })
        .collect();
    if let Some((channel, delta_c)) = against.and_then(|h| Some((&h.channel, h.thermometer_c?)))
        && delta_c > 0.0
    {
        components.push((format!("thermometer {channel}"), Some(delta_c)));
    }
    for input in inputs {
        for name in input.parts.systematic_components.keys() {
            if !components.iter().any(|(n, _)| n == name) {
                components.push((name.clone(), None));
            }
        }
    }
    for (component, thermometer_c) in components {
        let mut change = Map::new();
        for (name, coefficients) in polynomials {
            let per_axis: Result<Vec<Vec<f64>>, EngineError> = (0..3)
                .map(|a| match thermometer_c {
                    Some(delta_c) => Ok(thermometer_shift(&coefficients[a], delta_c)),
                    None => {
                        let quantity = input_quantity(name);
                        let shifts: Vec<f64> = inputs
                            .iter()
                            .map(|i| {
                                i.parts
                                    .systematic_components
                                    .get(&component)
                                    .and_then(|v| v.get(quantity))
                                    .and_then(|v| v.get(a))
                                    .and_then(Value::as_f64)
                                    .unwrap_or(0.0)
                            })
                            .collect();
                        if shifts.iter().all(|s| *s == 0.0) {
                            return Ok(vec![0.0; order + 1]);
                        }
                        let fit = crate::engine::fit_polynomial(&temperatures, &shifts, order)?;
                        Ok(fit.coefficients)
                    }
                })
                .collect();
            let per_axis = per_axis?;
            if per_axis.iter().flatten().any(|x| *x != 0.0) {
                change.insert(name.clone(), json!(per_axis));
            }
        }
        if !change.is_empty() {
            parts
                .systematic_components
                .insert(component, Value::Object(change));
        }
    }
    if !parts.systematic_components.is_empty() {
        let all: Vec<&Value> = parts.systematic_components.values().collect();
        parts.systematic = Some(json!({ "coefficient_std": root_sum_square(&all) }));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_add_in_quadrature_leaf_by_leaf() {
        let a = json!({ "sigma_std": [3.0, 0.0, 1.0], "phi_std": [[1.0]] });
        let b = json!({ "sigma_std": [4.0, 2.0, 0.0] });
        let t = root_sum_square(&[&a, &b]);
        assert_eq!(t["sigma_std"], json!([5.0, 2.0, 1.0]));
        assert_eq!(t["phi_std"], json!([[1.0]]));
    }

    #[test]
    fn run_scatter_reaches_phi_and_a_coil_constant_reaches_sigma() {
        let r_nom = Matrix3::identity();
        let phi = Matrix3::from_diagonal(&Vector3::new(0.999, 1.001, 1.0));
        let budget = FacilityBudget {
            coil_constant: [1e-4, 0.0, 0.0],
            ..Default::default()
        };
        let parts = linear_parts(&phi, &r_nom, [1e-4, 0.0, 0.0], [0.0; 3], Some(&budget)).unwrap();
        let repro = parts.reproducibility.unwrap();
        // σ_x's departure is Φ_xx's, one for one.
        assert!((repro["phi_std"][0][0].as_f64().unwrap() - 1e-4).abs() < 1e-12);
        let sys = parts.systematic.unwrap();
        assert!((sys["sigma_std"][0].as_f64().unwrap() - 0.999e-4).abs() < 1e-9);
        assert!(parts.systematic_components.contains_key("coil_constant.x"));
    }

    #[test]
    fn a_coil_constant_error_moves_a_thermal_fit_s_intercept_and_not_its_slope() {
        let budget = FacilityBudget {
            coil_constant: [1e-4, 0.0, 0.0],
            thermometer_c: 0.5,
            ..Default::default()
        };
        let r_nom = Matrix3::identity();
        let inputs: Vec<(f64, Parts)> = [-20.0, 20.0, 60.0]
            .into_iter()
            .map(|t| {
                let phi = Matrix3::from_diagonal(&Vector3::new(1.0 + 2e-5 * t, 1.0, 1.0));
                (
                    t,
                    linear_parts(&phi, &r_nom, [0.0; 3], [0.0; 3], Some(&budget)).unwrap(),
                )
            })
            .collect();
        let inputs: Vec<ThermalInput> = inputs
            .iter()
            .map(|(t, p)| ThermalInput {
                temperature_c: *t,
                parts: p,
            })
            .collect();
        let polynomials = BTreeMap::from([(
            "sigma".to_owned(),
            vec![vec![1.0, 2e-5], vec![1.0, 0.0], vec![1.0, 0.0]],
        )]);
        let parts = thermal_parts(
            &polynomials,
            1,
            &inputs,
            &BTreeMap::new(),
            Some(&budget),
            None,
        )
        .unwrap();
        let coil = &parts.systematic_components["coil_constant.x"]["sigma"][0];
        // σ_x is 10⁻⁴ low at every temperature: the intercept by 10⁻⁴, the slope by 10⁻⁴ of itself.
        assert!((coil[0].as_f64().unwrap() + 1e-4).abs() < 1e-8, "{coil}");
        assert!(coil[1].as_f64().unwrap().abs() < 1e-8, "{coil}");
        // The thermometer reading 0.5 °C high moves the intercept by −slope × 0.5.
        let thermometer = &parts.systematic_components["thermometer"]["sigma"][0];
        assert!(
            (thermometer[0].as_f64().unwrap() + 1e-5).abs() < 1e-15,
            "{thermometer}"
        );
    }
}
