//! What a plan holds: the instrument (rate, conversion, channel names, declared noise), the
//! steps with every input resolved, and the plan of a whole campaign that a run executes.

use super::{document, setups};
use crate::engine::frequency::FrequencyOptions;
use crate::engine::predict::NoiseModel;
use crate::engine::{LinearOptions, OffsetOptions, OffsetPair};
use crate::syntax::{self, Campaign, Earthfield, ThermalKind};
use nalgebra::Matrix3;
use serde::Serialize;
use std::collections::BTreeMap;

/// The facility's settings during a linear measurement, for the report's "Facility
/// Parameter": they do not enter the fit.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FacilitySettings {
    /// Nominal field source (`SOLARTRON`).
    pub field_source: Option<String>,
    /// Automatic coil correction on or off.
    pub coil_correction: Option<bool>,
    /// Earth-field compensation of coil axes X, Y, Z.
    pub earthfield: [Option<Earthfield>; 3],
}

/// The instrument as the campaign declares it: how its files are read (rate, conversion) and
/// what its temperature channels are called.
#[derive(Debug, Clone, PartialEq)]
pub struct InstrumentPlan {
    /// The declared nominal sample rate \[Hz\]; every step's data are held to it.
    pub sample_rate_hz: Option<f64>,
    /// Engineering nT per ADC count of the raw columns (1.0 when not declared).
    pub conversion_nt_per_count: f64,
    /// Whether the campaign declares the conversion (the report then says so).
    pub conversion_declared: bool,
    /// The sensor temperature channel's name (the `t_sensor` column).
    pub sensor_channel: Option<String>,
    /// The coil-system temperature channel's name (the `t_coil` column).
    pub coil_channel: Option<String>,
    /// The noise the campaign declares (`noise { … }`), which a prediction takes before the
    /// twin truth's.
    pub noise: DeclaredNoise,
    /// The SPICE frames the campaign names for its sensors, for the frames kernel a run
    /// writes.
    pub spice_frames: Vec<SpiceFramePlan>,
}

/// A sensor's SPICE frame as the campaign names it: the frame of the calibration's
/// orthogonalised sensor axes, given relative to the frame of its nominal mounting.
#[derive(Debug, Clone, PartialEq)]
pub struct SpiceFramePlan {
    /// The sensor it belongs to; `None` for the instrument's one sensor.
    pub sensor: Option<String>,
    /// The frame's name.
    pub name: String,
    /// Its NAIF id.
    pub id: i64,
    /// The NAIF id of the body it is on.
    pub center: i64,
    /// The frame of the nominal mounting, which the mission's kernels define.
    pub relative: String,
}

impl SpiceFramePlan {
    fn of(sensor: Option<&str>, frame: &syntax::SpiceFrame) -> Self {
        SpiceFramePlan {
            sensor: sensor.map(str::to_owned),
            name: frame.name.value.clone(),
            id: frame.id.value,
            center: frame.center_id(),
            relative: frame.relative.value.clone(),
        }
    }
}

impl InstrumentPlan {
    /// The instrument of `campaign`.
    pub fn of(campaign: &Campaign) -> Self {
        let instrument = campaign.instrument.as_ref();
        let channel = |role: syntax::ChannelRole| {
            instrument.and_then(|i| {
                i.channels
                    .iter()
                    .find(|c| c.role.value == role)
                    .map(|c| c.name.value.clone())
            })
        };
        let conversion = instrument
            .and_then(|i| i.conversion.as_ref())
            .map(|q| q.value.value);
        InstrumentPlan {
            sample_rate_hz: instrument
                .and_then(|i| i.sample_rate.as_ref())
                .map(|q| q.value.value),
            conversion_nt_per_count: conversion.unwrap_or(1.0),
            conversion_declared: conversion.is_some(),
            sensor_channel: channel(syntax::ChannelRole::Sensor),
            coil_channel: channel(syntax::ChannelRole::Coil),
            noise: instrument
                .and_then(|i| i.noise.as_ref())
                .map(|n| DeclaredNoise {
                    white_ent: n.white.as_ref().map(|q| q.value.value),
                    pink_corner_hz: n.pink_corner.as_ref().map(|q| q.value.value),
                    field: n.field.as_ref().map(|f| {
                        let (axes, reference) = &f.value;
                        (axes.map(|q| q.value), reference.value)
                    }),
                    field_exponent: n.field_exponent.as_ref().map(|e| e.value),
                    field_correlation_s: n.field_correlation.as_ref().map(|q| q.value.value),
                })
                .unwrap_or_default(),
            spice_frames: instrument
                .map(|i| {
                    i.spice_frame
                        .iter()
                        .map(|f| SpiceFramePlan::of(None, &f.value))
                        .chain(i.sensors.iter().filter_map(|s| {
                            let f = s.spice_frame.as_ref()?;
                            Some(SpiceFramePlan::of(Some(&s.name.value), &f.value))
                        }))
                        .collect()
                })
                .unwrap_or_default(),
        }
    }
}

/// How a frequency measurement applied its field, for the report's words: the coil axis and
/// the rotation from coil to sensor coordinates (the box's elevation and azimuth, or the
/// position's `R_nom`), where the campaign gives them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrequencySetup {
    /// The coil axis carrying the field.
    pub field_axis: Option<crate::engine::CoilAxis>,
    /// Coil → sensor rotation during the measurement.
    pub coil_to_sensor: Option<Matrix3<f64>>,
    /// The box's elevation and azimuth \[deg\], where given.
    pub elevation_azimuth_deg: Option<(f64, f64)>,
}

impl FrequencySetup {
    /// The sensor axes that see the field (`|R_ij| > 0.1`: within 84° of it), in order.
    pub fn axes_seeing_field(&self) -> Option<Vec<crate::engine::SensorAxis>> {
        let (axis, r) = (self.field_axis?, self.coil_to_sensor?);
        Some(
            crate::engine::SensorAxis::ALL
                .into_iter()
                .filter(|s| r[(s.index(), axis.index())].abs() > 0.1)
                .collect(),
        )
    }
}

/// What one step computes, with its inputs resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum PlannedKind {
    /// A linear calibration of one file, or of several runs in one position.
    Linear {
        /// The files, as the campaign writes them: one, or each run of the calibration.
        files: Vec<String>,
        /// The position the sensor was in.
        position: String,
        /// `R_nom` of that position.
        r_nom: Matrix3<f64>,
        /// Trend order, settle time, step tolerance.
        options: LinearOptions,
        /// What the facility did during the measurement, as the report states it.
        facility: FacilitySettings,
    },
    /// An offset calculation of one file.
    Offset {
        /// The file.
        file: String,
        /// Normal/turned positions of x, y, z.
        pairs: [OffsetPair; 3],
        /// The nominal rotation (coil → sensor) of every numbered position.
        rotations: BTreeMap<i64, nalgebra::Matrix3<f64>>,
        /// Settle time.
        options: OffsetOptions,
    },
    /// A frequency analysis of one file.
    Frequency {
        /// The file.
        file: String,
        /// Nominal rate and corner method.
        options: FrequencyOptions,
        /// How the field was applied, where the campaign says.
        setup: FrequencySetup,
    },
    /// A thermal fit over other steps' results.
    Thermal {
        /// What is fitted.
        kind: ThermalKind,
        /// Ids of the input steps, in order.
        inputs: Vec<String>,
        /// Polynomial order.
        order: usize,
        /// The housekeeping channel it is against, where not the sensor's own temperature.
        against: Option<super::part::Housekeeping>,
    },
}

/// One step of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedStep {
    /// The step's name in the campaign; results and reports use it.
    pub id: String,
    /// The report section it reproduces.
    pub section: Option<String>,
    /// The facility parameter file whose numbers it reproduces.
    pub parameter_file: Option<String>,
    /// The words of its report section, one paragraph each.
    pub text: Vec<String>,
    /// The values its report section printed, which the run is compared with.
    pub reported: Vec<syntax::reported::Reported>,
    /// The sensor, range and mode it calibrates, and how its file is read.
    pub part: super::part::StepPart,
    /// What it computes.
    pub kind: PlannedKind,
}

impl PlannedStep {
    /// The measurement file the step reads, if any.
    pub fn file(&self) -> Option<&str> {
        match &self.kind {
            PlannedKind::Linear { files, .. } => files.first().map(String::as_str),
            PlannedKind::Offset { file, .. } | PlannedKind::Frequency { file, .. } => Some(file),
            PlannedKind::Thermal { .. } => None,
        }
    }

    /// Every measurement file the step reads, in order: one, or each run of a linear
    /// calibration over several.
    pub fn files(&self) -> Vec<&str> {
        match &self.kind {
            PlannedKind::Linear { files, .. } => files.iter().map(String::as_str).collect(),
            _ => self.file().into_iter().collect(),
        }
    }

    /// Whether the report gives the step a section of its own (its section names a title, as
    /// in `"2.2.1 Calibration on 3 Linear Axes"` or an unnumbered `"Calibration"`), rather
    /// than listing it as an input of another section (`"8.1.1"`): such steps get the full
    /// write-up and their figures.
    pub fn has_own_section(&self) -> bool {
        self.section
            .as_deref()
            .is_some_and(|s| match syntax::section_number(s) {
                Some((_, title)) => !title.is_empty(),
                None => !s.trim().is_empty(),
            })
    }

    /// The steps whose results this one needs.
    pub fn depends_on(&self) -> &[String] {
        match &self.kind {
            PlannedKind::Thermal { inputs, .. } => inputs,
            _ => &[],
        }
    }
}

/// Why a name cannot be a file name of its own inside an output folder: it is empty, `.` or
/// `..`, holds a path separator or a drive, or holds a control character. `None` when it can.
pub fn unsafe_file_name(name: &str) -> Option<&'static str> {
    if name.trim().is_empty() {
        return Some("it is empty");
    }
    if name == "." || name == ".." {
        return Some("it names a folder, not a file");
    }
    if name.contains(['/', '\\']) {
        return Some("it holds a path separator");
    }
    if name.contains(':') {
        return Some("it holds a drive or stream separator `:`");
    }
    if name.chars().any(char::is_control) {
        return Some("it holds a control character");
    }
    if name != name.trim() {
        return Some("it starts or ends with white space");
    }
    None
}

/// The longest a file name may be on the file systems a run writes to (ext4, XFS, APFS, NTFS:
/// 255 bytes or UTF-16 units), in bytes.
pub const FILE_NAME_MAX_BYTES: usize = 255;

/// The longest part a step's own output files add to its id: its figures are named
/// `<id>-<what>.svg`, the longest `<id>-temperature-profile.svg`.
pub const LONGEST_STEP_FILE_SUFFIX: &str = "-temperature-profile.svg";

/// The name of the parameter file a step writes under `parameters/`: its facility parameter
/// file with the extension `.toml`, or its id. Two steps must not share one (`check` refuses
/// it), and it is always a single file name (`check` refuses a `parameter_file` that is not).
pub fn parameter_output_name(id: &str, parameter_file: Option<&str>) -> String {
    match parameter_file {
        Some(p) => std::path::Path::new(p)
            .with_extension("toml")
            .to_string_lossy()
            .into_owned(),
        None => format!("{id}.toml"),
    }
}

impl PlannedStep {
    /// Where the step's calibration file is written in the output folder:
    /// `parameters/<facility file stem or id>.toml`.
    pub fn parameter_output(&self) -> String {
        format!(
            "parameters/{}",
            parameter_output_name(&self.id, self.parameter_file.as_deref())
        )
    }
}

/// The whole plan of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The campaign's title.
    pub name: String,
    /// The report it reproduces, if named.
    pub document: Option<String>,
    /// The twin truth the campaign names (relative to the campaign file).
    pub twin: Option<String>,
    /// The data root the campaign names (relative to the campaign file).
    pub data: Option<String>,
    /// The instrument: rate, conversion and channel names.
    pub instrument: InstrumentPlan,
    /// The facility's declared errors, where the campaign declares them.
    pub facility: Option<super::facility::FacilityPlan>,
    /// What every data-table row recorded, and the campaign's thermal events.
    pub recordings: setups::Recordings,
    /// What the report says besides the results.
    pub report: document::Document,
    /// Steps in campaign order: every measurement step before the thermal fits that use it.
    pub steps: Vec<PlannedStep>,
}

impl Plan {
    /// Whether the report gives `step` a section of its own with its full write-up and
    /// figures: its section names a title, or it has no section at all and no thermal fit
    /// takes it as an input (whose section then shows it), so that every step appears.
    pub fn reports_separately(&self, step: &PlannedStep) -> bool {
        step.has_own_section()
            || (step.section.is_none()
                && step.file().is_some()
                && !self.steps.iter().any(|t| t.depends_on().contains(&step.id)))
    }

    /// The thermal linear and offset fits the combined `calibration.toml` is built from, when
    /// the plan has exactly one of each (with none, or two of a kind, no file is written).
    pub fn instrument_calibration_fits(&self) -> Option<(&str, &str)> {
        let of_kind = |kind: ThermalKind| -> Vec<&str> {
            self.steps
                .iter()
                .filter(|s| matches!(&s.kind, PlannedKind::Thermal { kind: k, .. } if *k == kind))
                .map(|s| s.id.as_str())
                .collect()
        };
        match (
            of_kind(ThermalKind::Linear).as_slice(),
            of_kind(ThermalKind::Offset).as_slice(),
        ) {
            ([linear], [offset]) => Some((linear, offset)),
            _ => None,
        }
    }
}

/// A setting's value as `fluxcamp plan` prints it: text bare, a pair `1/2`, a table of axes
/// `x 1/2, y 1/2`, a number as Rust prints it (`1`, `0.5`), a matrix `[[1, 0, 0], …]`.
pub fn setting_text(value: &serde_json::Value) -> String {
    use serde_json::Value;
    match value {
        Value::String(s) => s.clone(),
        Value::Bool(true) => "on".to_owned(),
        Value::Bool(false) => "off".to_owned(),
        Value::Object(map) if map.contains_key("normal") => {
            format!(
                "{}/{}",
                setting_text(&map["normal"]),
                setting_text(map.get("turned").unwrap_or(&Value::Null))
            )
        }
        Value::Object(map) => map
            .iter()
            .map(|(k, v)| format!("{k} {}", setting_text(v)))
            .collect::<Vec<_>>()
            .join(", "),
        Value::Array(items) => format!(
            "[{}]",
            items
                .iter()
                .map(setting_text)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), |x| x.to_string()),
        Value::Null => "none".to_owned(),
    }
}

/// A step as `fluxcamp plan --format json` prints it.
#[derive(Debug, Serialize)]
pub struct StepView<'a> {
    /// Step id.
    pub id: &'a str,
    /// `linear`, `offset`, `frequency` or `thermal`.
    pub kind: &'static str,
    /// Report section.
    pub section: Option<&'a str>,
    /// Facility parameter file.
    pub parameter_file: Option<&'a str>,
    /// The calibration file the run writes for it, in the output folder.
    pub writes: String,
    /// Measurement file read.
    pub file: Option<&'a str>,
    /// Resolved settings, typed: numbers as numbers (`settle_s`, `trend_order`, a numbered
    /// position), switches as booleans, `r_nom` as a matrix, pairs and earth-field modes by axis.
    pub settings: BTreeMap<&'static str, serde_json::Value>,
    /// Steps it depends on.
    pub depends_on: &'a [String],
}

impl PlannedStep {
    /// The step for display.
    pub fn view(&self) -> StepView<'_> {
        use serde_json::{Value, json};
        let mut settings: BTreeMap<&'static str, Value> = BTreeMap::new();
        // A position named by a number is that number.
        let position = |p: &str| p.parse::<i64>().map_or_else(|_| json!(p), |n| json!(n));
        let kind = match &self.kind {
            PlannedKind::Linear {
                files,
                position: at,
                r_nom,
                options,
                facility,
            } => {
                settings.insert("position", position(at));
                if files.len() > 1 {
                    settings.insert("files", json!(files));
                }
                if let Some(source) = &facility.field_source {
                    settings.insert("field_source", json!(source));
                }
                if let Some(on) = facility.coil_correction {
                    settings.insert("coil_correction", json!(on));
                }
                if facility.earthfield.iter().any(Option::is_some) {
                    let axes: serde_json::Map<String, Value> = ["x", "y", "z"]
                        .iter()
                        .zip(&facility.earthfield)
                        .filter_map(|(a, e)| {
                            Some((a.to_string(), json!(e.as_ref()?.word().to_lowercase())))
                        })
                        .collect();
                    settings.insert("earthfield", Value::Object(axes));
                }
                settings.insert(
                    "r_nom",
                    json!([0, 1, 2].map(|r| [0, 1, 2].map(|c| r_nom[(r, c)]))),
                );
                settings.insert("trend_order", json!(options.trend_order));
                settings.insert("settle_s", json!(options.settle_s));
                "linear"
            }
            PlannedKind::Offset { pairs, options, .. } => {
                let p: serde_json::Map<String, Value> = ["x", "y", "z"]
                    .iter()
                    .zip(pairs)
                    .map(|(a, p)| {
                        (
                            a.to_string(),
                            json!({ "normal": p.normal, "turned": p.turned }),
                        )
                    })
                    .collect();
                settings.insert("pairs", Value::Object(p));
                settings.insert("settle_s", json!(options.settle_s));
                "offset"
            }
            PlannedKind::Frequency { options, .. } => {
                settings.insert(
                    "corner",
                    json!(format!("{:?}", options.corner).to_lowercase()),
                );
                if let Some(r) = options.nominal_rate_hz {
                    settings.insert("nominal_rate_hz", json!(r));
                }
                settings.insert("settle_s", json!(options.settle_s));
                settings.insert("min_snr", json!(options.min_snr));
                settings.insert(
                    "rate_mean",
                    json!(format!("{:?}", options.rate_mean).to_lowercase()),
                );
                settings.insert(
                    "normalisation",
                    match options.normalisation {
                        crate::engine::frequency::Normalisation::Lowest(n) => {
                            json!({ "lowest": n })
                        }
                        crate::engine::frequency::Normalisation::At(f) => json!({ "at_hz": f }),
                    },
                );
                "frequency"
            }
            PlannedKind::Thermal {
                kind,
                order,
                against,
                ..
            } => {
                settings.insert("fit", json!(kind.keyword()));
                settings.insert("order", json!(order));
                if let Some(h) = against {
                    settings.insert(
                        "against",
                        json!(format!("{} (column {})", h.channel, h.column)),
                    );
                }
                "thermal"
            }
        };
        // Which part of the instrument it calibrates, and how its file is read.
        let part = &self.part;
        for (key, value) in [
            ("sensor", &part.sensor),
            ("range", &part.range),
            ("mode", &part.mode),
        ] {
            if let Some(v) = value {
                settings.insert(key, json!(v));
            }
        }
        if let Some(c) = &part.reading.columns {
            settings.insert(
                "columns",
                json!(format!(
                    "{}, {}, {}, {}",
                    c.raw[0], c.raw[1], c.raw[2], c.temperature
                )),
            );
        }
        if let Some(c) = part.reading.conversion_nt_per_count {
            settings.insert("conversion_nt_per_count", json!(c));
        }
        if !part.housekeeping.is_empty() {
            let read: Vec<String> = part
                .housekeeping
                .iter()
                .map(|h| format!("{} (column {})", h.channel, h.column))
                .collect();
            settings.insert("housekeeping", json!(read.join(", ")));
        }
        if part.mode.is_some()
            && let Some(rate) = part.sample_rate_hz
        {
            settings.insert("sample_rate_hz", json!(rate));
        }
        StepView {
            id: &self.id,
            kind,
            section: self.section.as_deref(),
            parameter_file: self.parameter_file.as_deref(),
            writes: self.parameter_output(),
            file: self.file(),
            settings,
            depends_on: self.depends_on(),
        }
    }
}

/// The instrument's noise as the campaign declares it, each part where it is given: white
/// \[enT\], 1/f corner \[Hz\], field-dependent rms per axis \[enT\] at a field \[nT\], its
/// exponent and its correlation time \[s\].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeclaredNoise {
    /// `white`.
    pub white_ent: Option<f64>,
    /// `pink_corner`.
    pub pink_corner_hz: Option<f64>,
    /// `field … at …`: rms per axis and the field it is given at.
    pub field: Option<([f64; 3], f64)>,
    /// `field_exponent`.
    pub field_exponent: Option<f64>,
    /// `field_correlation`.
    pub field_correlation_s: Option<f64>,
}

impl DeclaredNoise {
    /// Whether the campaign declares any part.
    pub fn is_declared(&self) -> bool {
        self.white_ent.is_some()
            || self.pink_corner_hz.is_some()
            || self.field.is_some()
            || self.field_exponent.is_some()
            || self.field_correlation_s.is_some()
    }

    /// `model` with the declared parts in place, and their names.
    pub fn apply(&self, model: &mut NoiseModel) -> Vec<&'static str> {
        let mut changed = Vec::new();
        if let Some(v) = self.white_ent {
            model.white_ent = v;
            changed.push("white");
        }
        if let Some(v) = self.pink_corner_hz {
            model.pink_corner_hz = v;
            changed.push("pink_corner");
        }
        if let Some((axes, reference)) = self.field {
            model.field_ent = axes;
            model.field_reference_nt = reference;
            changed.push("field");
        }
        if let Some(v) = self.field_exponent {
            model.field_exponent = v;
            changed.push("field_exponent");
        }
        if let Some(v) = self.field_correlation_s {
            model.field_correlation_s = v;
            changed.push("field_correlation");
        }
        changed
    }
}
