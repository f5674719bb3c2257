//! One measurement file analysed without a campaign: read with its conversion, then one
//! analysis of the engine. `fluxcamp analyse` is the command-line face of this. The linear
//! calibration streams the file in chunks (a long file twice), so its memory does not grow
//! with the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::data::measurement::{MeasurementStream, read_measurement_with};
use crate::data::{ReadError, ReadOptions, read_measurement_file_with};
use crate::engine::frequency::{FrequencyAnalysis, FrequencyOptions, analyse_frequency};
use crate::engine::linear::DEFAULT_RETAINED_SAMPLES;
use crate::engine::{
    EngineError, LinearCalibration, LinearOptions, LinearStream, OffsetCalibration, OffsetOptions,
    OffsetPair, Samples, calibrate_offset,
};

/// Rows read per chunk of a streamed file: 64 Ki rows, about 6 MiB of samples.
pub const CHUNK_ROWS: usize = 1 << 16;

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
    /// The file differs between the two passes of a streamed analysis: it was written to
    /// while it was read.
    #[error(
        "{file} changed while it was read (its samples, length or modification time differ between the two passes): analyse it again once nothing writes to it"
    )]
    Changed {
        /// The file, as given.
        file: String,
    },
}

/// Where a measurement comes from: a file, or bytes already in memory (standard input, which
/// cannot be read twice), with the name messages give it.
#[derive(Debug, Clone, Copy)]
pub enum Input<'a> {
    /// The file at this path.
    File(&'a Path),
    /// These bytes, named `name`.
    Bytes {
        /// The name in messages (`<stdin>`).
        name: &'a str,
        /// The file's bytes.
        bytes: &'a [u8],
    },
}

impl<'a> From<&'a Path> for Input<'a> {
    fn from(path: &'a Path) -> Self {
        Input::File(path)
    }
}

impl<'a> From<&'a PathBuf> for Input<'a> {
    fn from(path: &'a PathBuf) -> Self {
        Input::File(path)
    }
}

impl Input<'_> {
    /// The name messages give the input.
    pub fn name(&self) -> String {
        match self {
            Input::File(path) => path.display().to_string(),
            Input::Bytes { name, .. } => (*name).to_owned(),
        }
    }
}

/// A digest of the samples a pass read (every bit of time, field and raw output, in order)
/// and of the file's length and modification time: two passes that agree read the same data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct PassDigest {
    rows: usize,
    hash: u64,
    length: u64,
    modified: Option<std::time::SystemTime>,
}

impl PassDigest {
    /// Mixes in every sample of `chunk` (a multiply-rotate hash: one cycle a value, where
    /// parsing the value takes tens).
    fn push(&mut self, chunk: &Samples) {
        const K: u64 = 0x9E37_79B9_7F4A_7C15;
        let mix = |h: u64, x: f64| (h ^ x.to_bits()).wrapping_mul(K).rotate_left(23);
        for i in 0..chunk.len() {
            let (f, r) = (&chunk.field_nt[i], &chunk.raw_ent[i]);
            self.hash = [chunk.t_s[i], f.x, f.y, f.z, r.x, r.y, r.z]
                .into_iter()
                .fold(self.hash, mix);
        }
        self.rows += chunk.len();
    }
}

/// Reads the measurement from `input` in chunks of [`CHUNK_ROWS`], giving each to `take`;
/// returns the digest of what it read.
fn stream_file(
    input: Input<'_>,
    options: &ReadOptions,
    mut take: impl FnMut(&Samples) -> Result<(), EngineError>,
) -> Result<PassDigest, AnalyseError> {
    let file = input.name();
    let io = |source| ReadError::Io {
        file: file.clone(),
        source,
    };
    let (reader, mut digest): (Box<dyn std::io::Read>, _) = match input {
        Input::File(path) => {
            let opened = std::fs::File::open(path).map_err(io)?;
            let metadata = opened.metadata().map_err(io)?;
            let digest = PassDigest {
                length: metadata.len(),
                modified: metadata.modified().ok(),
                ..PassDigest::default()
            };
            (Box::new(opened), digest)
        }
        Input::Bytes { bytes, .. } => (Box::new(bytes), PassDigest::default()),
    };
    let mut reader = std::io::BufReader::new(reader);
    let head = std::io::BufRead::fill_buf(&mut reader).map_err(io)?;
    if crate::data::cdf::is_cdf(head) {
        // A CDF file is read whole (its records point anywhere in it), then taken as one
        // chunk.
        let measurement = read_measurement_with(reader, &file, options)?;
        digest.push(&measurement.samples);
        take(&measurement.samples).map_err(|error| AnalyseError::Engine {
            file: file.clone(),
            error,
        })?;
        return Ok(digest);
    }
    let mut stream = MeasurementStream::open(reader, &file, options)?;
    let mut chunk = stream.empty_samples();
    loop {
        chunk.clear();
        while chunk.len() < CHUNK_ROWS && stream.read_chunk(&mut chunk)? > 0 {}
        if chunk.is_empty() {
            break;
        }
        digest.push(&chunk);
        take(&chunk).map_err(|error| AnalyseError::Engine {
            file: file.clone(),
            error,
        })?;
    }
    Ok(digest)
}

/// Reads the measurement from `input` (raw counts of `conversion_nt_per_count` enT each) and
/// runs `analysis` on its samples.
pub fn analyse_file<'a, T>(
    input: impl Into<Input<'a>>,
    conversion_nt_per_count: f64,
    analysis: impl FnOnce(&Samples) -> Result<T, EngineError>,
) -> Result<T, AnalyseError> {
    let input = input.into();
    let options = ReadOptions {
        conversion_nt_per_count: [conversion_nt_per_count; 3],
        ..ReadOptions::default()
    };
    let measurement = match input {
        Input::File(path) => read_measurement_file_with(path, &options)?,
        Input::Bytes { name, bytes } => read_measurement_with(bytes, name, &options)?,
    };
    analysis(&measurement.samples).map_err(|error| AnalyseError::Engine {
        file: input.name(),
        error,
    })
}

/// The linear calibration of the measurement `input`, taken in a position with `r_nom`: the same
/// numbers as [`crate::engine::calibrate_linear`] on the whole file (to 1e-12 relative),
/// streamed: the file is read once, the fit gathered as it goes, and its residuals found from
/// the used samples it kept (in memory up to a budget, past it as their bits in a scratch file
/// the system removes); only where no scratch file can be written is the file read a second
/// time, refused if it changed in between.
pub fn linear<'a>(
    input: impl Into<Input<'a>>,
    conversion_nt_per_count: f64,
    r_nom: &nalgebra::Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, AnalyseError> {
    linear_retaining(
        input,
        conversion_nt_per_count,
        r_nom,
        options,
        DEFAULT_RETAINED_SAMPLES,
    )
}

/// [`linear`], keeping up to `retain_samples` used samples in memory for the residuals instead
/// of the default budget, the rest in the scratch file (0: all of them there).
pub fn linear_retaining<'a>(
    input: impl Into<Input<'a>>,
    conversion_nt_per_count: f64,
    r_nom: &nalgebra::Matrix3<f64>,
    options: &LinearOptions,
    retain_samples: usize,
) -> Result<LinearCalibration, AnalyseError> {
    let input = input.into();
    let file = input.name();
    let engine = |error| AnalyseError::Engine {
        file: file.clone(),
        error,
    };
    let read_options = ReadOptions {
        conversion_nt_per_count: [conversion_nt_per_count; 3],
        ..ReadOptions::default()
    };
    let mut fit = LinearStream::new(r_nom, options)
        .map_err(engine)?
        .retaining(retain_samples);
    // Past the budget, the used samples go to a scratch file; without one, a second reading.
    if let Ok(spill) = super::spill::FileSpill::new() {
        fit = fit.spilling(Box::new(spill));
    }
    let first = stream_file(input, &read_options, |chunk| fit.push(chunk))?;
    let mut residuals = fit.finish().map_err(engine)?;
    if residuals.needs_samples() {
        let second = stream_file(input, &read_options, |chunk| residuals.push(chunk))?;
        if first != second {
            return Err(AnalyseError::Changed { file });
        }
    }
    residuals.finish().map_err(engine)
}

/// The offset calculation of the measurement `input` with one normal/turned pair per sensor axis.
pub fn offset<'a>(
    input: impl Into<Input<'a>>,
    conversion_nt_per_count: f64,
    pairs: &[OffsetPair; 3],
    rotations: &BTreeMap<i64, nalgebra::Matrix3<f64>>,
    options: &OffsetOptions,
) -> Result<OffsetCalibration, AnalyseError> {
    analyse_file(input, conversion_nt_per_count, |s| {
        calibrate_offset(s, pairs, rotations, options)
    })
}

/// The frequency analysis of the measurement `input`.
pub fn frequency<'a>(
    input: impl Into<Input<'a>>,
    conversion_nt_per_count: f64,
    options: &FrequencyOptions,
) -> Result<FrequencyAnalysis, AnalyseError> {
    analyse_file(input, conversion_nt_per_count, |s| {
        analyse_frequency(s, options)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n\
                        0.0,0,0,0,1.5,2.5,3.5,20,18\n\
                        0.1,0,0,0,1.5,2.5,3.5,20,18\n";

    fn digest_of(path: &Path) -> PassDigest {
        stream_file(Input::File(path), &ReadOptions::default(), |_| Ok(())).unwrap()
    }

    #[test]
    fn a_pass_digest_sees_a_changed_value_of_the_same_length_and_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.csv");
        std::fs::write(&path, FILE).unwrap();
        let modified = std::fs::metadata(&path).unwrap().modified().unwrap();
        let first = digest_of(&path);
        assert_eq!(first, digest_of(&path));
        assert_eq!(first.rows, 2);
        std::fs::write(&path, FILE.replace("3.5,20,18\n0.1", "3.6,20,18\n0.1")).unwrap();
        let file = std::fs::File::options().write(true).open(&path).unwrap();
        file.set_modified(modified).unwrap();
        let second = digest_of(&path);
        assert_eq!(
            (second.length, second.modified),
            (first.length, first.modified)
        );
        assert_ne!(first, second);
    }
}
