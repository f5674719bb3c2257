//! Calibrated samples as an ISTP-compliant CDF, the form mission data are archived and
//! exchanged in: the global attributes ISTP requires (their values from the calibration file,
//! each replaceable by the caller), Epoch in TT2000, the field with its 1σ as
//! `DELTA_PLUS_VAR`/`DELTA_MINUS_VAR`, and a quality flag for samples outside the
//! calibration's validity in temperature or in time.

use super::calibrated::{ApplyError, TEMPERATURE_WARNING_C};
use crate::data::cdf::{self, Cdf, DataType, Values, Variable, tt2000};
use crate::data::time::parse_utc;
use crate::engine::limits::{MAX_FIELD_NT, MAX_TIME_S};
use crate::results::LinearResult;
use crate::results::instrument::InstrumentCalibration;
use crate::results::parameters::{FileProvenance, ParameterFile, Release};

/// What the caller knows beyond the calibration and the samples.
#[derive(Debug, Clone, Default)]
pub struct CdfOptions {
    /// When the measurement file started (RFC 3339 UTC), in place of its `start_utc`
    /// metadata.
    pub start_utc: Option<String>,
    /// Global attributes to set or replace (`PI_name`, `Project`, …).
    pub attributes: Vec<(String, String)>,
    /// When the CDF is written (RFC 3339 UTC).
    pub generated_utc: String,
    /// The calibration file, as named.
    pub calibration: String,
    /// The measurement file, as named.
    pub input: String,
}

/// Quality bit: the sample's temperature lies outside where the calibration holds.
pub const QUALITY_TEMPERATURE: i64 = 1;
/// Quality bit: the sample's time lies outside the calibration's validity in time.
pub const QUALITY_TIME: i64 = 2;

/// The fill value ISTP gives doubles.
const FILL_F64: f64 = -1.0e31;

/// Global attributes whose default says nothing of the data: `apply` names them.
pub const UNDECLARED: &str = "not declared";

/// A calibration's part of the CDF: what it is and where it came from.
pub(super) struct Source<'a> {
    provenance: &'a FileProvenance,
    release: &'a Release,
    model: String,
    frame: String,
    calibration_sha256: &'a str,
}

/// What a linear step's file says of the samples it calibrated.
pub(super) fn linear_source<'a>(
    calibration: &'a ParameterFile<LinearResult>,
    calibration_sha256: &'a str,
) -> Source<'a> {
    let position = calibration
        .parameters
        .position
        .as_ref()
        .map_or_else(|| "(unknown)".to_owned(), |p| p.to_string());
    Source {
        provenance: &calibration.provenance,
        release: &calibration.release,
        model: format!(
            "B^c = Phi (B^r - B^or(t)), step `{}` ({})",
            calibration.step, calibration.format
        ),
        frame: calibration.frames.as_ref().map_or_else(
            || format!("the nominal sensor axes of position {position}"),
            |f| f.output.clone(),
        ),
        calibration_sha256,
    }
}

/// Whether a sample at `t_c` lies outside where a linear step's file holds (more than
/// [`TEMPERATURE_WARNING_C`] from its temperature).
pub(super) fn linear_out_of_range(
    calibration: &ParameterFile<LinearResult>,
) -> impl Fn(f64) -> bool + Sync {
    let temperature = calibration.validity.sensor_temperature_c;
    move |t_c: f64| temperature.is_some_and(|c| (t_c - c).abs() > TEMPERATURE_WARNING_C)
}

/// What the combined instrument calibration says of the samples it calibrated.
pub(super) fn instrument_source<'a>(
    calibration: &'a InstrumentCalibration,
    calibration_sha256: &'a str,
) -> Source<'a> {
    Source {
        provenance: &calibration.provenance,
        release: &calibration.release,
        model: format!(
            "B = R_nom rho0 omega(xi(T)) sigma(T) (B^r - B_off(T)) at each sample's {} T ({})",
            calibration.temperature_words(),
            calibration.format
        ),
        frame: calibration.frames.output.clone(),
        calibration_sha256,
    }
}

/// Whether a sample at `t_c` lies outside the combined calibration's validity.
pub(super) fn instrument_out_of_range(
    calibration: &InstrumentCalibration,
) -> impl Fn(f64) -> bool + Sync {
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    move |t_c: f64| !(lo..=hi).contains(&t_c)
}

/// The start of a file, given (`--start`) or in its metadata: seconds since 1970 (UTC) and
/// TT2000.
pub(super) fn start_of(
    options: &CdfOptions,
    metadata_start_utc: Option<&str>,
) -> Result<(i64, i64), ApplyError> {
    let start = options
        .start_utc
        .as_deref()
        .or(metadata_start_utc)
        .ok_or_else(|| {
            ApplyError::Time(
                "a CDF places every sample in time (Epoch, TT2000), and the measurement file names no start (`# start_utc: …`): give it with --start 2014-01-10T17:37:32Z".to_owned(),
            )
        })?;
    let (seconds, nanos) = parse_utc(start).map_err(ApplyError::Time)?;
    let start_tt2000 = tt2000::from_unix(seconds, nanos).ok_or_else(|| {
        ApplyError::Time(format!(
            "the file's start {start} is before 1972, where TT2000 has no leap-second table"
        ))
    })?;
    Ok((seconds, start_tt2000))
}

/// The Epoch (TT2000) of a sample at `t` \[s\] after a start of `start_tt2000`.
pub(super) fn epoch_of(start_tt2000: i64, t: f64) -> Result<i64, ApplyError> {
    let offset_ns = (t * 1e9).round();
    (offset_ns.abs() < 9.0e18)
        .then(|| start_tt2000.checked_add(offset_ns as i64))
        .flatten()
        .ok_or_else(|| ApplyError::Time(format!("t = {t} s is beyond TT2000's range")))
}

fn day_of(date: &str) -> Option<i64> {
    let (seconds, _) = parse_utc(&format!("{}T00:00:00Z", date.trim())).ok()?;
    Some(seconds.div_euclid(86_400))
}

/// The calibration's validity in time as a TT2000 interval: from the first day's start to the
/// last day's end (open where it does not say).
/// The Epochs (TT2000) a release is valid from and to, both included.
pub(super) fn valid_epochs(release: &Release) -> (i64, i64) {
    let at = |day: i64| tt2000::from_unix(day * 86_400, 0);
    let from = release
        .valid_from
        .as_deref()
        .and_then(day_of)
        .and_then(at)
        .unwrap_or(i64::MIN);
    let to = release
        .valid_to
        .as_deref()
        .and_then(day_of)
        .and_then(|d| at(d + 1))
        .map_or(i64::MAX, |t| t - 1);
    (from, to)
}

fn text(name: &str, value: impl Into<String>) -> (String, Values) {
    (name.to_owned(), Values::text(value))
}

fn real(name: &str, values: Vec<f64>) -> (String, Values) {
    (name.to_owned(), Values::real8(values))
}

/// A record-varying double variable of `dims` with the ISTP attributes every one carries.
fn double_variable(
    name: &str,
    dims: Vec<usize>,
    values: Values,
    describe: [&str; 3],
    (valid_min, valid_max): (f64, f64),
    attributes: Vec<(String, Values)>,
) -> Variable {
    let [catdesc, units, var_type] = describe;
    let n = dims.first().copied().unwrap_or(1);
    let mut all = vec![
        text("CATDESC", catdesc),
        text("FIELDNAM", name),
        text("UNITS", units),
        text("VAR_TYPE", var_type),
        text("DEPEND_0", "Epoch"),
        text("FORMAT", "E24.16"),
        real("FILLVAL", vec![FILL_F64]),
        text("DISPLAY_TYPE", "time_series"),
    ];
    if !dims.is_empty() {
        all.push(text("LABL_PTR_1", "b_label"));
    } else {
        all.push(text("LABLAXIS", name));
    }
    all.push(real("VALIDMIN", vec![valid_min; n]));
    all.push(real("VALIDMAX", vec![valid_max; n]));
    all.extend(attributes);
    Variable {
        name: name.to_owned(),
        dims,
        record_varying: true,
        values,
        pad: Some(Values::real8(vec![FILL_F64])),
        attributes: all,
    }
}

/// The short form of an ISTP `long>short` value, for file names: `MAG`.
fn short(value: &str) -> String {
    let head = value.split('>').next().unwrap_or(value);
    let mut out: String = head
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    while out.contains("__") {
        out = out.replace("__", "_");
    }
    out.trim_matches('_').to_owned()
}

/// The record-varying variables of a CDF: each sample's values, in the order of the file.
pub(super) struct SampleColumns {
    /// TT2000.
    pub(super) epoch: Values,
    /// `t` \[s\].
    pub(super) t: Values,
    /// The field, three values a record \[nT\].
    pub(super) b: Values,
    /// Its 1σ, all parts and the facility's (the combined calibration).
    pub(super) b_std: Option<(Values, Values)>,
    /// The temperature the calibration was evaluated at \[°C\].
    pub(super) temperature: Values,
    /// The quality bits.
    pub(super) quality: Values,
}

/// The whole CDF of the samples `columns` from `source`: the file started at
/// `start_unix_s`, its first sample at `first_t_s`, its bytes' sha256 `input_sha256`.
pub(super) fn product(
    columns: SampleColumns,
    (start_unix_s, first_t_s): (i64, Option<f64>),
    input_sha256: &str,
    source: &Source,
    options: &CdfOptions,
    temperature_name: &str,
) -> Cdf {
    let p = source.provenance;
    let version = source.release.version.unwrap_or(1);
    let instrument = match (&p.sensor, &p.electronics) {
        (Some(s), Some(e)) => format!("{s} {e}"),
        (Some(s), None) => s.clone(),
        _ => p.campaign.clone(),
    };
    // The civil day (UTC) of the first sample.
    let first_day = first_t_s.map_or_else(String::new, |t| {
        let unix = start_unix_s.saturating_add(t.floor() as i64);
        crate::data::time::utc_timestamp(unix)[..10].replace('-', "")
    });
    let simulated = match p.data.simulated_by() {
        Some(by) => format!(
            "yes: the calibration was computed from data of the {by}; it calibrates no instrument"
        ),
        None => "no".to_owned(),
    };
    let mut globals: Vec<(String, Vec<Values>)> = vec![
        ("Project".into(), vec![Values::text(p.campaign.clone())]),
        ("Source_name".into(), vec![Values::text(instrument)]),
        (
            "Discipline".into(),
            vec![Values::text("Space Physics>Magnetospheric Science")],
        ),
        (
            "Data_type".into(),
            vec![Values::text("L1>Level 1 calibrated field")],
        ),
        (
            "Descriptor".into(),
            vec![Values::text("MAG>Fluxgate magnetometer")],
        ),
        (
            "Data_version".into(),
            vec![Values::text(version.to_string())],
        ),
        ("PI_name".into(), vec![Values::text(UNDECLARED)]),
        ("PI_affiliation".into(), vec![Values::text(UNDECLARED)]),
        (
            "Mission_group".into(),
            vec![Values::text(p.campaign.clone())],
        ),
        (
            "Instrument_type".into(),
            vec![Values::text("Magnetic Fields (space)")],
        ),
        (
            "Logical_source_description".into(),
            vec![Values::text(format!(
                "Calibrated magnetic field in {}",
                source.frame
            ))],
        ),
        ("TEXT".into(), vec![Values::text(source.model.clone())]),
        (
            "Parents".into(),
            vec![
                Values::text(format!(
                    "{} sha256 {}",
                    options.calibration, source.calibration_sha256
                )),
                Values::text(format!("{} sha256 {}", options.input, input_sha256)),
                Values::text(format!("{} sha256 {}", p.campaign, p.campaign_sha256)),
            ],
        ),
        (
            "Generation_date".into(),
            vec![Values::text(
                options
                    .generated_utc
                    .get(..10)
                    .unwrap_or("")
                    .replace('-', ""),
            )],
        ),
        (
            "Generated_utc".into(),
            vec![Values::text(options.generated_utc.clone())],
        ),
        (
            "Software_version".into(),
            vec![Values::text(format!(
                "fluxcamp {}",
                env!("CARGO_PKG_VERSION")
            ))],
        ),
        ("Simulated".into(), vec![Values::text(simulated)]),
    ];
    if let Some(id) = &source.release.calibration {
        globals.push((
            "Calibration".into(),
            vec![Values::text(format!("{id} version {version}"))],
        ));
    }
    for (key, value) in &options.attributes {
        match globals.iter_mut().find(|(k, _)| k == key) {
            Some((_, entries)) => *entries = vec![Values::text(value.clone())],
            None => globals.push((key.clone(), vec![Values::text(value.clone())])),
        }
    }
    let global = |key: &str| {
        globals
            .iter()
            .find(|(k, _)| k == key)
            .and_then(|(_, v)| v.first())
            .and_then(|v| v.data.as_text())
            .unwrap_or("")
            .to_owned()
    };
    let logical_source = format!(
        "{}_{}_{}",
        short(&global("Source_name")),
        short(&global("Data_type")),
        short(&global("Descriptor"))
    );
    let logical_file_id = format!(
        "{logical_source}_{first_day}_v{:0>2}",
        global("Data_version")
    );
    for (key, value) in [
        ("Logical_source", logical_source),
        ("Logical_file_id", logical_file_id),
    ] {
        if !globals.iter().any(|(k, _)| k == key) {
            globals.push((key.into(), vec![Values::text(value)]));
        }
    }

    let epoch_bound = |text: &str| {
        parse_utc(text)
            .ok()
            .and_then(|(s, n)| tt2000::from_unix(s, n))
    };
    let tt = |name: &str, values: Vec<i64>| {
        (name.to_owned(), Values::integers(DataType::Tt2000, values))
    };
    let mut variables = vec![
        Variable {
            name: "Epoch".into(),
            dims: vec![],
            record_varying: true,
            values: columns.epoch,
            pad: Some(Values::integers(DataType::Tt2000, vec![tt2000::FILL])),
            attributes: vec![
                text(
                    "CATDESC",
                    "Time of the sample: the measurement file's start plus its t, in TT2000",
                ),
                text("FIELDNAM", "Epoch"),
                text("UNITS", "ns"),
                text("VAR_TYPE", "support_data"),
                text("LABLAXIS", "Epoch"),
                text("FORMAT", "I20"),
                tt("FILLVAL", vec![tt2000::FILL]),
                tt(
                    "VALIDMIN",
                    vec![epoch_bound("1990-01-01T00:00:00Z").unwrap_or(0)],
                ),
                tt(
                    "VALIDMAX",
                    vec![epoch_bound("2100-01-01T00:00:00Z").unwrap_or(i64::MAX)],
                ),
                text("MONOTON", "INCREASE"),
                text("TIME_BASE", "J2000"),
                text("TIME_SCALE", "Terrestrial Time"),
                text("REFERENCE_POSITION", "Rotating Earth Geoid"),
            ],
        },
        double_variable(
            "t",
            vec![],
            columns.t,
            [
                "Time of the sample since the measurement file's start, as the recorder stamped it",
                "s",
                "support_data",
            ],
            (-MAX_TIME_S, MAX_TIME_S),
            vec![],
        ),
    ];
    let mut field_attributes = vec![
        text("COORDINATE_SYSTEM", source.frame.clone()),
        text("SI_conversion", "1.0E-9>T"),
    ];
    if columns.b_std.is_some() {
        field_attributes.push(text("DELTA_PLUS_VAR", "b_std"));
        field_attributes.push(text("DELTA_MINUS_VAR", "b_std"));
    }
    variables.push(double_variable(
        "b",
        vec![3],
        columns.b,
        [
            &format!("Calibrated magnetic field in {}", source.frame),
            "nT",
            "data",
        ],
        (-MAX_FIELD_NT, MAX_FIELD_NT),
        field_attributes,
    ));
    if let Some((std, facility)) = columns.b_std {
        variables.push(double_variable(
            "b_std",
            vec![3],
            std,
            ["1 sigma of b, every part: statistical, reproducibility, the facility's systematic and the model error", "nT", "support_data"],
            (0.0, MAX_FIELD_NT),
            vec![],
        ));
        variables.push(double_variable(
            "b_std_facility",
            vec![3],
            facility,
            ["The facility's systematic part of b_std: one draw for every sample, it does not average down", "nT", "support_data"],
            (0.0, MAX_FIELD_NT),
            vec![],
        ));
    }
    variables.push(double_variable(
        temperature_name,
        vec![],
        columns.temperature,
        [
            "The temperature the calibration was evaluated at",
            "degC",
            "support_data",
        ],
        (-273.15, crate::engine::limits::MAX_TEMPERATURE_C),
        vec![],
    ));
    let uint = |name: &str, v: i64| (name.to_owned(), Values::integers(DataType::Uint1, vec![v]));
    variables.push(Variable {
        name: "quality".into(),
        dims: vec![],
        record_varying: true,
        values: columns.quality,
        pad: Some(Values::integers(DataType::Uint1, vec![255])),
        attributes: vec![
            text("CATDESC", "Quality: bit 0 the temperature lies outside where the calibration holds, bit 1 the time lies outside its validity (valid_from to valid_to)"),
            text("FIELDNAM", "quality"),
            text("UNITS", " "),
            text("VAR_TYPE", "support_data"),
            text("DEPEND_0", "Epoch"),
            text("FORMAT", "I3"),
            text("LABLAXIS", "quality"),
            text("DISPLAY_TYPE", "time_series"),
            uint("FILLVAL", 255),
            uint("VALIDMIN", 0),
            uint("VALIDMAX", QUALITY_TEMPERATURE | QUALITY_TIME),
        ],
    });
    variables.push(Variable {
        name: "b_label".into(),
        dims: vec![3],
        record_varying: false,
        values: Values {
            data_type: DataType::Char,
            data: cdf::Data::Text(vec!["B_x".into(), "B_y".into(), "B_z".into()]),
        },
        pad: None,
        attributes: vec![
            text("CATDESC", "Labels of the field's components"),
            text("FIELDNAM", "b_label"),
            text("VAR_TYPE", "metadata"),
            text("FORMAT", "A3"),
        ],
    });
    Cdf { globals, variables }
}
