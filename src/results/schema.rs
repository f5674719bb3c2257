//! The JSON Schemas of the results contract, generated from the types that write it, so a
//! schema cannot say what the code does not: `results.json`, each kind of step's calibration
//! file and `calibration.toml` (its TOML read into JSON). The calibration files' schemas are
//! closed: a key their format does not define is refused; `results.json` may grow within its
//! version, as its contract says. `docs/results.schema.json` and
//! `docs/calibration/` hold them as generated, and a test holds those files to these
//! functions.

use schemars::JsonSchema;
use serde_json::{Value, json};

use super::instrument::{FORMAT as CALIBRATION_FORMAT, InstrumentCalibration};
use super::parameters::{ParameterFile, format_name};
use super::quantities::KINDS;
use super::run::{RESULTS_FORMAT, Results};
use super::steps::{FrequencyResult, LinearResult, OffsetResult};
use super::thermal::ThermalResult;

/// Where the schemas say they are published.
const ID_BASE: &str = "https://fluxcamp.invalid/schemas";

/// The schema of `T` as a root document, with its `$id`, title and description.
fn root<T: JsonSchema>(id: &str, title: &str, description: &str) -> Value {
    let mut schema = schemars::schema_for!(T).to_value();
    if let Value::Object(map) = &mut schema {
        map.insert("$id".into(), json!(format!("{ID_BASE}/{id}")));
        map.insert("title".into(), json!(title));
        map.insert("description".into(), json!(description));
    }
    schema
}

/// Closes every object the schema describes by its properties (`additionalProperties:
/// false`): a calibration file with a key its format does not define is refused, so that a
/// misspelt or foreign key in a file a mission loads cannot pass unseen. Maps (objects
/// without `properties`) stay open to their keys.
fn close_objects(schema: &mut Value) {
    match schema {
        Value::Object(map) => {
            if map.contains_key("properties") && !map.contains_key("additionalProperties") {
                map.insert("additionalProperties".into(), Value::Bool(false));
            }
            map.values_mut().for_each(close_objects);
        }
        Value::Array(items) => items.iter_mut().for_each(close_objects),
        _ => {}
    }
}

/// Pins the root's `format` to the one version this fluxcamp writes.
fn pin_format(schema: &mut Value, format: &str) {
    if let Some(property) = schema.pointer_mut("/properties/format") {
        *property = json!({ "const": format });
    }
}

/// The schema of `results.json`.
pub fn results_schema() -> Value {
    let mut schema = root::<Results>(
        "results.schema.json",
        "fluxcamp results, version 1 (results.json)",
        "The results of one campaign run. Every number is in the unit its name says; vectors are \
         [x, y, z] in sensor coordinates unless stated; matrices are row-major 3×3 arrays; \
         polynomials are ascending coefficients [c0, c1, …] of c0 + c1 T + c2 T² … with T in °C. \
         Fields beyond these may be added; no field changes its meaning within a version.",
    );
    pin_format(&mut schema, RESULTS_FORMAT);
    schema
}

/// The schema of a step's calibration file of `kind` (`linear`, `offset`, `frequency`,
/// `thermal`), or `None` for another kind.
pub fn parameter_file_schema(kind: &str) -> Option<Value> {
    let id = format!("{kind}.schema.json");
    let title = format!(
        "fluxcamp {kind} calibration file ({}), as TOML read into JSON",
        format_name(kind)
    );
    let description = "One step's calibration: the model its numbers belong to, where they came \
                       from, where they hold, the unit of every parameter, and the step's entry \
                       of results.json as its parameters. See docs/calibration-files.md.";
    let mut schema = match kind {
        "linear" => root::<ParameterFile<LinearResult>>(&id, &title, description),
        "offset" => root::<ParameterFile<OffsetResult>>(&id, &title, description),
        "frequency" => root::<ParameterFile<FrequencyResult>>(&id, &title, description),
        "thermal" => root::<ParameterFile<ThermalResult>>(&id, &title, description),
        _ => return None,
    };
    pin_format(&mut schema, &format_name(kind));
    close_objects(&mut schema);
    Some(schema)
}

/// The schema of `calibration.toml`.
pub fn calibration_schema() -> Value {
    let mut schema = root::<InstrumentCalibration>(
        "calibration.schema.json",
        "fluxcamp-calibration/1: the instrument calibration of one run (calibration.toml)",
        "Everything ground software needs to calibrate the sensor at any sensor temperature the \
         campaign covered: B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T)). Read as TOML; this schema \
         holds its parsed form. See docs/calibration-files.md.",
    );
    pin_format(&mut schema, CALIBRATION_FORMAT);
    close_objects(&mut schema);
    schema
}

/// The schema of a `calibration.toml` with one calibration per sensor and range.
pub fn calibration_set_schema() -> Value {
    let mut schema = root::<super::instrument::CalibrationSet>(
        "calibration-set.schema.json",
        "fluxcamp-calibration-set/1: the instrument calibrations of one run, one per sensor and range (calibration.toml)",
        "For an instrument that declares several sensors or ranges: each member, by          `sensor/range`, is a fluxcamp-calibration/1 calibration of that part, with the columns          and conversion its samples are read with. Read as TOML; this schema holds its parsed          form. See docs/calibration-files.md.",
    );
    pin_format(&mut schema, super::instrument::SET_FORMAT);
    close_objects(&mut schema);
    schema
}

/// Every schema with the path under `docs/` it is published at.
pub fn published() -> Vec<(String, Value)> {
    let mut out = vec![("results.schema.json".to_owned(), results_schema())];
    for kind in KINDS {
        if let Some(schema) = parameter_file_schema(kind) {
            out.push((format!("calibration/{kind}.schema.json"), schema));
        }
    }
    out.push((
        "calibration/calibration.schema.json".into(),
        calibration_schema(),
    ));
    out.push((
        "calibration/calibration-set.schema.json".into(),
        calibration_set_schema(),
    ));
    out
}
