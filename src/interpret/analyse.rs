//! One measurement file analysed without a campaign: read with its conversion, then one
//! analysis of the engine. `fluxcamp analyse` is the command-line face of this.

use std::collections::BTreeMap;
use std::path::Path;

use crate::data::{ReadError, ReadOptions, read_measurement_file_with};
use crate::engine::frequency::{FrequencyAnalysis, FrequencyOptions, analyse_frequency};
use crate::engine::{
    EngineError, LinearCalibration, LinearOptions, OffsetCalibration, OffsetOptions, OffsetPair,
    Samples, calibrate_linear, calibrate_offset,
};

/// Why one file gave no result.
#[derive(Debug, thiserror::Error)]
pub enum AnalyseError {
    /// The file cannot be read or breaks the measurement format.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The data give no result; the engine says why.
    #[error("{file}: {error}")]
    Engine {
        /// The file, as given.
        file: String,
        /// Why.
        error: EngineError,
    },
}

/// Reads the measurement at `path` (raw counts of `conversion_nt_per_count` enT each) and
/// runs `analysis` on its samples.
pub fn analyse_file<T>(
    path: &Path,
    conversion_nt_per_count: f64,
    analysis: impl FnOnce(&Samples) -> Result<T, EngineError>,
) -> Result<T, AnalyseError> {
    let options = ReadOptions {
        conversion_nt_per_count,
        ..ReadOptions::default()
    };
    let measurement = read_measurement_file_with(path, &options)?;
    analysis(&measurement.samples).map_err(|error| AnalyseError::Engine {
        file: path.display().to_string(),
        error,
    })
}

/// The linear calibration of the file at `path`, taken in a position with `r_nom`.
pub fn linear(
    path: &Path,
    conversion_nt_per_count: f64,
    r_nom: &nalgebra::Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, AnalyseError> {
    analyse_file(path, conversion_nt_per_count, |s| {
        calibrate_linear(s, r_nom, options)
    })
}

/// The offset calculation of the file at `path` with one normal/turned pair per sensor axis.
pub fn offset(
    path: &Path,
    conversion_nt_per_count: f64,
    pairs: &[OffsetPair; 3],
    mappings: &BTreeMap<i64, crate::engine::AxisMapping>,
    options: &OffsetOptions,
) -> Result<OffsetCalibration, AnalyseError> {
    analyse_file(path, conversion_nt_per_count, |s| {
        calibrate_offset(s, pairs, mappings, options)
    })
}

/// The frequency analysis of the file at `path`.
pub fn frequency(
    path: &Path,
    conversion_nt_per_count: f64,
    options: &FrequencyOptions,
) -> Result<FrequencyAnalysis, AnalyseError> {
    analyse_file(path, conversion_nt_per_count, |s| {
        analyse_frequency(s, options)
    })
}
