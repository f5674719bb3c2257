//! The measurement format's contract: its columns and their bounds, the options a reader
//! takes, the measurement read and what can be wrong with a file, at which line and field.

use crate::engine::Samples;
use crate::engine::limits::{MAX_FIELD_NT, MAX_FREQUENCY_HZ, MAX_TEMPERATURE_C, MAX_TIME_S};
use std::collections::BTreeSet;
use std::fmt;

/// Columns every measurement file has.
pub const REQUIRED_COLUMNS: [&str; 9] = [
    "t", "fld_x", "fld_y", "fld_z", "raw_x", "raw_y", "raw_z", "t_sensor", "t_coil",
];

/// Columns a file may have; analyses that need them say so.
pub const OPTIONAL_COLUMNS: [&str; 2] = ["position", "freq_hz"];

/// One measurement file as read: its metadata and its samples.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measurement {
    /// `# key: value` comment lines, in file order.
    pub metadata: Vec<(String, String)>,
    /// The samples.
    pub samples: Samples,
    /// Names of the columns the reader did not use, kept so tools can show them.
    pub ignored_columns: Vec<String>,
}

/// Where in a file a problem is: 1-based line and column (field number and name).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLocation {
    /// File name as given to the reader.
    pub file: String,
    /// 1-based line number, counting comment lines.
    pub line: u64,
    /// 1-based field number and the column's name, where one field is at fault.
    pub column: Option<(usize, String)>,
}

impl fmt::Display for FileLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file, self.line)?;
        if let Some((number, name)) = &self.column {
            write!(f, ":{number} (column `{name}`)")?;
        }
        Ok(())
    }
}

/// A measurement file that breaks the format's rules, or could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{file}: {source}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A rule of the format is broken at a known place.
    #[error("{location}: {message}")]
    Format {
        /// Where.
        location: FileLocation,
        /// What is wrong and what to do.
        message: String,
    },
    /// A CDF measurement file that cannot be read or breaks a rule of the format; the message
    /// names the record and variable.
    #[error("{file}: {message}")]
    Cdf {
        /// File name as given.
        file: String,
        /// What is wrong and what to do.
        message: String,
    },
}

impl ReadError {
    pub(crate) fn at(
        file: &str,
        line: u64,
        column: Option<(usize, &str)>,
        message: impl Into<String>,
    ) -> Self {
        ReadError::Format {
            location: FileLocation {
                file: file.to_string(),
                line,
                column: column.map(|(n, name)| (n, name.to_string())),
            },
            message: message.into(),
        }
    }

    /// The place in the file, for format errors.
    pub fn location(&self) -> Option<&FileLocation> {
        match self {
            ReadError::Format { location, .. } => Some(location),
            ReadError::Io { .. } | ReadError::Cdf { .. } => None,
        }
    }
}

/// The range of every required column, in the order of [`REQUIRED_COLUMNS`]: a value outside
/// is one [`impossible`] explains.
pub(crate) const REQUIRED_BOUNDS: [(f64, f64); 9] = [
    (-MAX_TIME_S, MAX_TIME_S),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-MAX_FIELD_NT, MAX_FIELD_NT),
    (-273.15, MAX_TEMPERATURE_C),
    (-273.15, MAX_TEMPERATURE_C),
];

/// Why a value of `column` cannot be a measurement, if it cannot: beyond what the recorder and
/// the instrument can hold, or below absolute zero, or a negative frequency. Raw values are
/// judged in engineering nT (after the conversion).
pub(crate) fn impossible(column: &str, value: f64) -> Option<String> {
    match column {
        "t" if value.abs() > MAX_TIME_S => Some(format!(
            "not a time stamp of a recording (|t| ≤ {MAX_TIME_S:e} s)"
        )),
        "fld_x" | "fld_y" | "fld_z" if value.abs() > MAX_FIELD_NT => Some(format!(
            "beyond any field a coil system applies (|B| ≤ {MAX_FIELD_NT:e} nT)"
        )),
        "raw_x" | "raw_y" | "raw_z" if value.abs() > MAX_FIELD_NT => Some(format!(
            "beyond any field a magnetometer records (|raw × conversion| ≤ {MAX_FIELD_NT:e} enT)"
        )),
        "t_sensor" | "t_coil" if value < -273.15 => Some("below absolute zero (−273.15 °C)".into()),
        "t_sensor" | "t_coil" if value > MAX_TEMPERATURE_C => Some(format!(
            "hotter than any instrument works (≤ {MAX_TEMPERATURE_C} °C)"
        )),
        "freq_hz" if !(0.0..=MAX_FREQUENCY_HZ).contains(&value) => Some(format!(
            "not an applied frequency (0 to {MAX_FREQUENCY_HZ:e} Hz; 0 for DC)"
        )),
        _ => None,
    }
}

/// What a reader knows beyond the format itself.
#[derive(Debug, Clone, Copy)]
pub struct ReadOptions<'a> {
    /// The positions the campaign declares; a `position` outside them is an error. `None`
    /// accepts any whole number.
    pub declared_positions: Option<&'a BTreeSet<i64>>,
    /// Engineering nT per ADC count of each raw axis (x, y, z): the raw columns are counts,
    /// the samples engineering nT.
    pub conversion_nt_per_count: [f64; 3],
    /// The file's names of one sensor's columns, for an instrument with several sensors in
    /// one file; `None` reads `raw_x`, `raw_y`, `raw_z` and `t_sensor`.
    pub sensor_columns: Option<&'a SensorColumns>,
}

/// The columns of one sensor of an instrument whose files hold several: its three raw axes
/// and its temperature, in place of `raw_x`, `raw_y`, `raw_z` and `t_sensor`.
#[derive(
    Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct SensorColumns {
    /// The raw x, y and z columns.
    pub raw: [String; 3],
    /// The sensor temperature column.
    pub temperature: String,
}

impl Default for SensorColumns {
    fn default() -> Self {
        SensorColumns {
            raw: ["raw_x", "raw_y", "raw_z"].map(String::from),
            temperature: "t_sensor".to_string(),
        }
    }
}

impl ReadOptions<'_> {
    /// The name in the file of the k-th of [`REQUIRED_COLUMNS`].
    pub fn column_name(&self, k: usize) -> &str {
        match (self.sensor_columns, k) {
            (Some(c), 4..=6) => &c.raw[k - 4],
            (Some(c), 7) => &c.temperature,
            _ => REQUIRED_COLUMNS[k],
        }
    }
}

impl Default for ReadOptions<'_> {
    fn default() -> Self {
        ReadOptions {
            declared_positions: None,
            conversion_nt_per_count: [1.0; 3],
            sensor_columns: None,
        }
    }
}

/// Appends one sample of the required columns' values (in the order of [`REQUIRED_COLUMNS`],
/// raw ones in counts) to `samples`, the raw ones as counts × `conversion` enT.
#[inline]
pub(crate) fn push_sample(samples: &mut Samples, values: [f64; 9], conversion: [f64; 3]) {
    let [t, fx, fy, fz, rx, ry, rz, ts, tc] = values;
    samples.t_s.push(t);
    samples.field_nt.push(nalgebra::Vector3::new(fx, fy, fz));
    samples.raw_ent.push(nalgebra::Vector3::new(
        rx * conversion[0],
        ry * conversion[1],
        rz * conversion[2],
    ));
    samples.t_sensor_c.push(ts);
    samples.t_coil_c.push(tc);
}
