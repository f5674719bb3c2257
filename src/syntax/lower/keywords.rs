//! The keywords each kind of block reads, as the lowering reads them: one list per block, for
//! "did you mean", completion and docs/language.md's table.

/// The top level of a file.
pub const TOP: &[&str] = &[
    "campaign",
    "instrument",
    "facility_uncertainty",
    "position",
    "program",
    "day",
    "defaults",
    "linear",
    "offset",
    "frequency",
    "thermal",
];

/// A `campaign` block.
pub const CAMPAIGN: &[&str] = &[
    "document",
    "issue",
    "revision",
    "date",
    "author",
    "institute",
    "facility",
    "report",
    "sensor",
    "electronics",
    "period",
    "person",
    "role",
    "supply",
    "meta",
    "tempctrl",
    "note",
    "source",
    "file_names",
    "wording",
    "calibration",
    "version",
    "valid_from",
    "valid_to",
];

/// A `facility_uncertainty` block.
pub const FACILITY_UNCERTAINTY: &[&str] = &[
    "coil_constant",
    "coil_orthogonality",
    "alignment",
    "thermometer",
    "timing",
    "source",
    "assumed",
];

/// An `instrument` block.
pub const INSTRUMENT: &[&str] = &[
    "phase",
    "sample_rate",
    "conversion",
    "channel",
    "noise",
    "sensor",
    "range",
    "mode",
    "spice_frame",
];

/// An instrument's `sensor` block.
pub const SENSOR: &[&str] = &[
    "columns",
    "temperature",
    "conversion",
    "rotation",
    "turn",
    "spice_frame",
];

/// What every measurement step (linear, offset, frequency) accepts besides its own settings.
pub const MEASUREMENT_STEP: &[&str] = &["sensor", "range", "mode"];

/// An instrument's `noise` block.
pub const NOISE: &[&str] = &[
    "white",
    "pink_corner",
    "field",
    "field_exponent",
    "field_correlation",
];

/// A `position` block, besides its axis equations.
pub const POSITION: &[&str] = &["elevation", "azimuth", "rotation", "turn", "note"];

/// A linearity program.
pub const PROGRAM_LINEARITY: &[&str] = &[
    "axes", "levels", "vector", "rotate", "dwell", "zero", "note",
];

/// An offset program.
pub const PROGRAM_OFFSET: &[&str] = &["visit", "dwell", "note"];

/// A zero-field program.
pub const PROGRAM_ZERO_FIELD: &[&str] = &["dwell", "note"];

/// A frequency program.
pub const PROGRAM_FREQUENCY: &[&str] = &["axis", "peak_to_peak", "frequencies", "dwell", "note"];

/// A `day` block.
pub const DAY: &[&str] = &[
    "at",
    "note",
    "section",
    "thermistors",
    "target",
    "phase",
    "position",
    "data",
];

/// A row of a `data` table, after its file name and program.
pub const DATA_ROW: &[&str] = &["position", "assumed", "no_data", "at"];

/// A `linear` step; `defaults linear` takes all but the first three.
pub const LINEAR: &[&str] = &[
    "file",
    "files",
    "position",
    "offset_trend",
    "settle",
    "field_source",
    "coil_correction",
    "earthfield",
];

/// An `offset` step.
pub const OFFSET: &[&str] = &["file", "pairs", "settle"];

/// A `frequency` step.
pub const FREQUENCY: &[&str] = &[
    "file",
    "settle",
    "elevation",
    "azimuth",
    "field",
    "attenuator",
    "corner",
    "rate_mean",
    "normalise",
    "snr",
];

/// A `thermal` step.
pub const THERMAL: &[&str] = &["inputs", "order", "sensor", "coil", "temperature"];

/// Every analysis step, besides its own.
pub const EVERY_STEP: &[&str] = &["parameter_file", "text", "reported"];

/// Every list above: every keyword the language reads is in one of them.
pub const ALL: [&[&str]; 19] = [
    TOP,
    CAMPAIGN,
    INSTRUMENT,
    SENSOR,
    MEASUREMENT_STEP,
    NOISE,
    FACILITY_UNCERTAINTY,
    POSITION,
    PROGRAM_LINEARITY,
    PROGRAM_OFFSET,
    PROGRAM_ZERO_FIELD,
    PROGRAM_FREQUENCY,
    DAY,
    DATA_ROW,
    LINEAR,
    OFFSET,
    FREQUENCY,
    THERMAL,
    EVERY_STEP,
];

/// The keywords of the block opened by a statement whose words begin with `head`
/// (`["program", "X.MAG", "offset"]`, `["day", …]`), or of the top level for none.
pub fn of_block(head: &[&str]) -> Vec<&'static str> {
    let own: &[&str] = match head {
        [] => TOP,
        ["campaign", ..] => CAMPAIGN,
        ["instrument", ..] => INSTRUMENT,
        ["sensor", ..] => SENSOR,
        ["noise", ..] => NOISE,
        ["facility_uncertainty", ..] => FACILITY_UNCERTAINTY,
        ["position", ..] => POSITION,
        ["program", _, "linearity", ..] => PROGRAM_LINEARITY,
        ["program", _, "offset", ..] => PROGRAM_OFFSET,
        ["program", _, "zero_field", ..] => PROGRAM_ZERO_FIELD,
        ["program", _, "frequency", ..] => PROGRAM_FREQUENCY,
        ["day", ..] => DAY,
        ["data", ..] => DATA_ROW,
        ["defaults", ..] => &LINEAR[2..],
        ["linear", ..] => LINEAR,
        ["offset", ..] => OFFSET,
        ["frequency", ..] => FREQUENCY,
        ["thermal", ..] => THERMAL,
        _ => &[],
    };
    let step = matches!(
        head.first(),
        Some(&("linear" | "offset" | "frequency" | "thermal"))
    );
    let measurement = matches!(head.first(), Some(&("linear" | "offset" | "frequency")));
    own.iter()
        .chain(if step { EVERY_STEP } else { &[] })
        .chain(if measurement { MEASUREMENT_STEP } else { &[] })
        .copied()
        .collect()
}
