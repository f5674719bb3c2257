//! What applying a calibration gives, and why it may not.

/// The calibrated samples of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// `t` \[s\], as in the file.
    pub t_s: Vec<f64>,
    /// `B^c` \[nT\] per sample.
    pub field_nt: Vec<[f64; 3]>,
    /// `R_nom B^FLD` \[nT\] per sample: the applied field in the same axes, where the file
    /// records it (a ground measurement), for comparison.
    pub applied_nt: Vec<[f64; 3]>,
    /// The mean sensor temperature of the file \[°C\].
    pub mean_sensor_temperature_c: f64,
    /// The sensor temperature of every sample \[°C\] (the combined calibration's input).
    pub sensor_temperature_c: Vec<f64>,
    /// The predicted 1σ of every sample's field \[nT\] (the combined calibration), all parts.
    pub field_std_nt: Option<Vec<[f64; 3]>>,
    /// The facility's part of [`Self::field_std_nt`] \[nT\]: one draw for every sample (and
    /// every calibration of the same facility), so it does not average down over samples.
    pub field_std_facility_nt: Option<Vec<[f64; 3]>>,
    /// Samples whose sensor temperature lies outside the calibration's validity range.
    pub outside_validity: usize,
    /// The sha256 of the measurement file's bytes, hashed as they were read.
    pub input_sha256: String,
    /// When the file started (its `start_utc` metadata, RFC 3339), where it says.
    pub start_utc: Option<String>,
}

/// What the whole file was, known once its last sample is calibrated.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    /// Samples calibrated.
    pub samples: usize,
    /// The mean sensor temperature \[°C\].
    pub mean_sensor_temperature_c: f64,
    /// The lowest and highest sensor temperature \[°C\].
    pub sensor_temperature_range_c: [f64; 2],
    /// Samples whose sensor temperature lies outside the calibration's validity range.
    pub outside_validity: usize,
    /// The sha256 of the measurement file's bytes, hashed as they were read.
    pub input_sha256: String,
    /// When the file started (its `start_utc` metadata, RFC 3339), where it says.
    pub start_utc: Option<String>,
}

/// A file's sensor temperature further than this from a linear step's is warned of, and
/// flagged in a CDF's quality \[°C\].
pub const TEMPERATURE_WARNING_C: f64 = 2.0;

/// Why a calibration could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum ApplyError {
    /// The calibration file is not one `apply` knows.
    #[error("{0}")]
    Calibration(String),
    /// The measurement file cannot be read.
    #[error(transparent)]
    Read(#[from] crate::data::measurement::ReadError),
    /// The samples cannot be placed in time (a CDF's Epoch needs the file's start).
    #[error("{0}")]
    Time(String),
    /// The output cannot be written.
    #[error("cannot write {what}: {source}")]
    Write {
        /// The output, or what was being written.
        what: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file cannot be opened.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}
