//! The calibration files a run writes under `parameters/`, one per step, for the software that
//! loads them: each states its format and version, the fluxcamp and campaign (with its sha256)
//! it came from, the instrument, whether the data were simulated or recorded, the temperature
//! it is valid at, the unit of every value and the model its numbers belong to, then the step's
//! parameters in the order of `results.json`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::quantities::units;
use super::run::Results;
use crate::data::source::Provenance;

/// The version of every per-step format; a reader refuses another.
pub const FORMAT_VERSION: u32 = 1;

/// The format name of a step's file of `kind` (`linear`, `offset`, `frequency`, `thermal`):
/// `fluxcamp-linear/1`.
pub fn format_name(kind: &str) -> String {
    format!("fluxcamp-{kind}/{FORMAT_VERSION}")
}

/// What a calibration file says of where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FileProvenance {
    /// The fluxcamp that wrote it.
    pub fluxcamp_version: String,
    /// The campaign's title.
    pub campaign: String,
    /// The report the campaign reproduces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub document: Option<String>,
    /// sha256 of the campaign file.
    #[schemars(pattern(r"^[0-9a-f]{64}$"))]
    pub campaign_sha256: String,
    /// The sensor, as the campaign names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// The electronics, as the campaign names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub electronics: Option<String>,
    /// Engineering nT per ADC count of the raw columns the numbers were fitted to: applying
    /// the file to raw counts needs it.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub conversion_nt_per_count: f64,
    /// Whether the data were simulated (with the twin and seed) or recorded (with the root).
    pub data: Provenance,
    /// `true` when the numbers come from the digital twin, not from measurements: such a file
    /// calibrates no instrument.
    pub simulated: bool,
    /// The measurement file of the step, as the campaign names it (none for thermal fits; the
    /// first run of a linear calibration over several, whose runs and their fingerprints the
    /// parameters list).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// sha256 of that file as read (recorded data only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(pattern(r"^[0-9a-f]{64}$"))]
    pub file_sha256: Option<String>,
}

impl FileProvenance {
    /// The provenance of a file written from `context`'s run, whose data came from `data`;
    /// `file` is the step's measurement file (none for a fit over steps).
    pub fn of_run(context: &Context<'_>, data: Provenance, file: Option<String>) -> Self {
        let campaign = &context.results.campaign;
        FileProvenance {
            fluxcamp_version: env!("CARGO_PKG_VERSION").to_owned(),
            campaign: campaign.name.clone(),
            document: campaign.document.clone(),
            campaign_sha256: campaign.source_sha256.clone(),
            sensor: context.parts.map(|p| p.0.to_owned()),
            electronics: context.parts.map(|p| p.1.to_owned()),
            conversion_nt_per_count: context.conversion_nt_per_count,
            data,
            simulated: context.simulated,
            file_sha256: file
                .as_ref()
                .and_then(|f| campaign.data_sha256.get(f).cloned()),
            file,
        }
    }
}

/// The sensor temperatures a file's numbers hold at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Validity {
    /// The mean sensor temperature of the measurement \[°C\] (a step of one file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
    /// The lowest and highest mean sensor temperature of the inputs \[°C\] (a thermal fit):
    /// its polynomials are fitted there and extrapolate outside.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_range_c: Option<[f64; 2]>,
    /// What the numbers may be used for.
    pub note: String,
}

/// One step's calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ParameterFile<T> {
    /// `fluxcamp-<kind>/<version>`.
    pub format: String,
    /// The step's name.
    pub step: String,
    /// The report section it reproduces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<String>,
    /// The facility's parameter file the step reproduces (`PARAMETER_LIN__….CPF`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reproduces: Option<String>,
    /// The model the numbers belong to, with the order and sign of every term.
    pub model: String,
    /// When it was written, and the calibration and version it issues with its validity in
    /// time, where the campaign declares one.
    #[serde(default, skip_serializing_if = "Release::is_empty")]
    pub release: Release,
    /// The frames its model maps between, for a file that calibrates samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<Frames>,
    /// Where it came from.
    pub provenance: FileProvenance,
    /// Where it holds.
    pub validity: Validity,
    /// The unit of every parameter, by key (`1` for a ratio such as `Φ`'s nT per enT).
    pub units: BTreeMap<String, String>,
    /// The settings the step was analysed with (settle times, trend order, pairs, corner
    /// method), as `plan --format json` gives them: what repeating the analysis needs.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub analysis: BTreeMap<String, serde_json::Value>,
    /// The sensor and range the step calibrated and how its samples were read (columns,
    /// conversion per axis), for an instrument that declares several: applying the file reads
    /// the same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<crate::results::PartResult>,
    /// The step's entry of `results.json`, in its order.
    pub parameters: T,
    /// Known answers of the file's model (a linear step's file: raw samples and the field it
    /// gives them), for a loader to prove itself with; empty for a file that calibrates no
    /// samples.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub test_vectors: Vec<TestVector>,
}

/// The frames a calibration's model maps between, as identifiers a loader maps onto its own
/// (a SPICE frame, a mission's sensor frame): `<sensor>:raw`, the sensor's raw output axes,
/// and `<sensor>:nominal`, its nominal mechanical axes, in which `B = R_nom B^FLD` is given
/// (the same axes in every position: `R_nom` carries the turn).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Frames {
    /// The frame of the raw samples the model takes.
    #[schemars(pattern(r"^[^:]+:raw$"))]
    pub input: String,
    /// The frame of the field it gives.
    #[schemars(pattern(r"^[^:]+:nominal$"))]
    pub output: String,
}

impl Frames {
    /// The frames of sensor `sensor` (the part's, the campaign's, or `sensor`).
    pub fn of(sensor: Option<&str>) -> Self {
        let sensor = sensor
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .unwrap_or("sensor")
            .replace(':', "_");
        Frames {
            input: format!("{sensor}:raw"),
            output: format!("{sensor}:nominal"),
        }
    }
}

/// When a calibration file was written and which issue of which calibration it is: ground
/// software loads, of the files of one calibration valid at a sample's time, the one of the
/// highest version.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Release {
    /// When the file was written, UTC, as RFC 3339 (`2026-12-25T06:40:00Z`): the clock's, or
    /// `SOURCE_DATE_EPOCH`'s where the environment sets it (for reproducible outputs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(pattern(r"^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z$"))]
    pub generated_utc: Option<String>,
    /// The calibration's identifier, as the campaign declares it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<String>,
    /// Its version: every new issue of the calibration a higher one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1))]
    pub version: Option<u32>,
    /// The first day of data it calibrates (`YYYY-MM-DD`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_from: Option<String>,
    /// The last day of data it calibrates; open without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid_to: Option<String>,
}

impl Release {
    /// Whether it says nothing (a file written without a clock or a declared calibration).
    pub fn is_empty(&self) -> bool {
        *self == Release::default()
    }

    /// The release of a run's files: written at `generated_utc`, issuing `calibration`.
    pub fn new(
        generated_utc: Option<String>,
        calibration: Option<&crate::plan::document::CalibrationDoc>,
    ) -> Self {
        Release {
            generated_utc,
            calibration: calibration.map(|c| c.id.clone()),
            version: calibration.map(|c| c.version),
            valid_from: calibration.and_then(|c| c.valid_from.clone()),
            valid_to: calibration.and_then(|c| c.valid_to.clone()),
        }
    }
}

pub use crate::data::time::utc_timestamp;

/// Why the calibration file `new` may not replace `old` (both TOML texts of calibration files)
/// as the next issue of the same calibration, if it may not: every new issue of a calibration
/// needs a higher version, since ground software loads the highest valid one. A file that
/// issues no declared calibration, another calibration, or the same numbers again is none of
/// this rule's business.
pub fn reissue_problem(old: &str, new: &str) -> Option<String> {
    let (mut old, mut new): (toml::Value, toml::Value) =
        (toml::from_str(old).ok()?, toml::from_str(new).ok()?);
    let release = |v: &toml::Value| -> Option<(String, i64)> {
        let r = v.get("release")?;
        let id = r.get("calibration")?.as_str()?.to_owned();
        Some((
            id,
            r.get("version")
                .and_then(toml::Value::as_integer)
                .unwrap_or(1),
        ))
    };
    let ((old_id, old_version), (new_id, new_version)) = (release(&old)?, release(&new)?);
    if old_id != new_id {
        return None;
    }
    if new_version < old_version {
        return Some(format!(
            "it issues {new_id} version {new_version}, lower than the version {old_version} it replaces: ground software would keep loading version {old_version}; give the campaign `calibration \"{new_id}\" version {}`",
            old_version + 1
        ));
    }
    // What changes from one writing to the next without changing the calibration.
    for v in [&mut old, &mut new] {
        for (table, key) in [
            ("release", "generated_utc"),
            ("provenance", "fluxcamp_version"),
        ] {
            if let Some(t) = v.get_mut(table).and_then(toml::Value::as_table_mut) {
                t.remove(key);
            }
        }
    }
    (new_version == old_version && old != new).then(|| {
        format!(
            "it issues {new_id} version {new_version} with other numbers than the version {old_version} it replaces: two different files under one version cannot be told apart; give the campaign `calibration \"{new_id}\" version {}`",
            old_version + 1
        )
    })
}

/// A known answer of a calibration file: a raw sample as a measurement file's raw columns
/// hold it, and the field the file's model gives it, so that a loader in any language can
/// prove it applies the model with the right conversion, signs and order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TestVector {
    /// The time of the sample in its measurement file \[s\]: a step's `B^or(t)` depends on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_s: Option<f64>,
    /// The temperature of the sample \[°C\] that `calibration.toml`'s polynomials take: the
    /// sensor's, or the housekeeping channel's where its validity names one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_c: Option<f64>,
    /// Raw x, y, z as the raw columns hold them: counts of the file's conversion (its `part`'s
    /// per axis, where it has one, else `provenance.conversion_nt_per_count`).
    pub raw: [f64; 3],
    /// The calibrated field x, y, z \[nT\], in the file's output frame.
    pub b_nt: [f64; 3],
}

/// The model of a step of `kind`, in words and symbols.
pub fn model(kind: &str) -> &'static str {
    match kind {
        "linear" => {
            "B^c = Φ (B^r − B^or(t)), Φ = R_nom ρ ω σ: B^r the raw output [enT], B^c = R_nom B^FLD the applied field in the position's nominal sensor axes [nT], B^or(t) the offset plus coil residual field (its polynomial in the file's time); vectors [x, y, z], matrices row-major"
        }
        "offset" => {
            "B^r(normal) + B^r(turned) = 2 B_off on an axis the turn flips: B_off the sensor offset [enT] in sensor coordinates, residual the coil's residual field [enT]; vectors [x, y, z]"
        }
        "frequency" => {
            "the amplitude of each axis at each applied frequency relative to the lowest, the -3 dB corner f_3dB and the true sample rate f_s [Hz] per axis; vectors [x, y, z]"
        }
        _ => {
            "q(T) = Σ_k c_k T^k per quantity and axis, T the mean sensor temperature [°C], coefficients ascending; σ(T) a ratio, ξ(T) [deg], B^or(T), B_off(T) [enT], f_3dB(T) [Hz]"
        }
    }
}

/// What a file needs from the run besides its entry.
#[derive(Debug, Clone)]
pub struct Context<'a> {
    /// The run's results (provenance, and the inputs of thermal fits).
    pub results: &'a Results,
    /// The sensor and electronics the campaign names.
    pub parts: Option<(&'a str, &'a str)>,
    /// Whether the data were simulated.
    pub simulated: bool,
    /// The campaign's conversion, nT per count.
    pub conversion_nt_per_count: f64,
    /// When the files are written, and the calibration they issue.
    pub release: Release,
}

/// The calibration file of one step: `kind`, its `id`, its `section` and facility file, the
/// settings it was analysed with (`analysis`), and its entry of `results.json` (`entry`, whose
/// serialisation gives the order of the keys).
pub fn parameter_file<T: Serialize + Clone>(
    kind: &str,
    entry: &T,
    section: Option<&str>,
    reproduces: Option<&str>,
    analysis: BTreeMap<String, serde_json::Value>,
    context: &Context<'_>,
) -> Result<ParameterFile<T>, String> {
    let json = serde_json::to_value(entry).map_err(|e| e.to_string())?;
    let id = json["id"].as_str().unwrap_or_default().to_owned();
    let file = json["file"].as_str().map(str::to_owned);
    let campaign = &context.results.campaign;
    let data = campaign
        .data
        .clone()
        .ok_or("the run does not say where its data came from")?;
    let temperature = json["mean_sensor_temperature_c"].as_f64();
    let range = (kind == "thermal")
        .then(|| thermal_range(context.results, &json))
        .flatten();
    let note = match (temperature, range) {
        (Some(_), _) => {
            "measured at this sensor temperature; elsewhere use the thermal calibration"
        }
        (None, Some(_)) => {
            "fitted over this range of sensor temperatures; outside it the polynomials extrapolate"
        }
        (None, None) => "no temperature is known for these numbers",
    };
    let part = context.results.parts.get(&id).cloned();
    Ok(ParameterFile {
        format: format_name(kind),
        step: id,
        section: section.map(str::to_owned),
        reproduces: reproduces.map(str::to_owned),
        model: model(kind).to_owned(),
        release: context.release.clone(),
        // Of the step files only a linear step's calibrates samples.
        frames: (kind == "linear").then(|| {
            Frames::of(
                part.as_ref()
                    .and_then(|p| p.sensor.as_deref())
                    .or(context.parts.map(|p| p.0)),
            )
        }),
        provenance: FileProvenance::of_run(context, data, file),
        validity: Validity {
            sensor_temperature_c: temperature,
            sensor_temperature_range_c: range,
            note: note.to_owned(),
        },
        units: units(&json),
        analysis,
        part,
        parameters: entry.clone(),
        test_vectors: Vec::new(),
    })
}

/// The lowest and highest mean temperature of a thermal fit's inputs (its entry of
/// `results.json`), in the channel the fit is against.
pub fn thermal_range(results: &Results, entry: &serde_json::Value) -> Option<[f64; 2]> {
    let inputs: Vec<&str> = entry["inputs"]
        .as_array()?
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    inputs_range(results, &inputs, entry["temperature_channel"].as_str())
}

/// The lowest and highest mean temperature of the steps `inputs` names, in housekeeping
/// `channel` (the sensor's where `None`).
pub fn inputs_range(results: &Results, inputs: &[&str], channel: Option<&str>) -> Option<[f64; 2]> {
    use super::MeanTemperature;
    let of = |id: &str, r: &dyn MeanTemperature| (id.to_owned(), r.mean_temperature_c(channel));
    let temperatures = results
        .linear
        .iter()
        .map(|r| of(&r.id, r))
        .chain(results.offset.iter().map(|r| of(&r.id, r)))
        .chain(results.frequency.iter().map(|r| of(&r.id, r)))
        .filter(|(id, _)| inputs.contains(&id.as_str()))
        .filter_map(|(_, t)| t);
    temperatures.fold(None, |range, t| match range {
        None => Some([t, t]),
        Some([lo, hi]) => Some([lo.min(t), hi.max(t)]),
    })
}

/// The file as TOML, under a comment that says what it is.
pub fn to_toml<T: Serialize>(file: &ParameterFile<T>) -> Result<String, String> {
    // TOML has no null: a value an axis does not have (a frequency axis that sees no field,
    // `null` in results.json) is written as TOML's not-a-number, `nan`.
    let body = match toml::to_string(file) {
        Ok(body) => body,
        Err(_) => {
            let json = serde_json::to_value(file).map_err(|e| e.to_string())?;
            toml::to_string(&toml_of(&json)).map_err(|e| e.to_string())?
        }
    };
    let simulated = if file.provenance.simulated {
        "\n# SIMULATED: computed from the digital twin, not from measurements; it calibrates no instrument."
    } else {
        ""
    };
    Ok(format!(
        "# fluxcamp calibration parameters of step `{}`{}.{simulated}\n{body}",
        file.step,
        file.section
            .as_deref()
            .map(|s| format!(" (report section {s})"))
            .unwrap_or_default(),
    ))
}

/// `json` as TOML: an absent value in a list is `nan`, elsewhere it is left out.
fn toml_of(json: &serde_json::Value) -> toml::Value {
    use serde_json::Value;
    match json {
        Value::Null => toml::Value::Float(f64::NAN),
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => toml::Value::String(s.clone()),
        Value::Array(items) => toml::Value::Array(items.iter().map(toml_of).collect()),
        Value::Object(map) => toml::Value::Table(
            map.iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| (k.clone(), toml_of(v)))
                .collect(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::{reissue_problem, utc_timestamp};

    #[test]
    fn a_reissue_needs_a_higher_version_unless_it_is_the_same_file() {
        let file = |version: u32, sigma: f64, at: &str| {
            format!(
                "format = \"fluxcamp-calibration/1\"\n[release]\ngenerated_utc = \"{at}\"\ncalibration = \"C\"\nversion = {version}\n[sensitivity]\nvalue = {sigma}\n"
            )
        };
        let old = file(2, 1.0, "2026-01-01T00:00:00Z");
        // Written again later: the same issue.
        assert_eq!(
            reissue_problem(&old, &file(2, 1.0, "2026-02-01T00:00:00Z")),
            None
        );
        assert_eq!(
            reissue_problem(&old, &file(3, 1.1, "2026-02-01T00:00:00Z")),
            None
        );
        let same = reissue_problem(&old, &file(2, 1.1, "2026-02-01T00:00:00Z")).unwrap();
        assert!(same.contains("version 3"), "{same}");
        let lower = reissue_problem(&old, &file(1, 1.0, "2026-02-01T00:00:00Z")).unwrap();
        assert!(lower.contains("lower than the version 2"), "{lower}");
        // Another calibration, or none declared: not this rule's business.
        let other = old.replace("\"C\"", "\"D\"");
        assert_eq!(reissue_problem(&other, &file(1, 9.0, "x")), None);
        assert_eq!(reissue_problem("format = 1", &file(1, 9.0, "x")), None);
    }

    /// Against Python's datetime: the epoch, a leap day's last second, the day after a
    /// century's leap day, a second before the epoch, and a day of this era.
    #[test]
    fn seconds_since_1970_read_as_utc_dates() {
        for (seconds, utc) in [
            (0, "1970-01-01T00:00:00Z"),
            (1_709_251_199, "2024-02-29T23:59:59Z"),
            (951_868_800, "2000-03-01T00:00:00Z"),
            (-1, "1969-12-31T23:59:59Z"),
            (1_798_180_800, "2026-12-25T06:40:00Z"),
        ] {
            assert_eq!(utc_timestamp(seconds), utc, "{seconds}");
        }
    }
}
