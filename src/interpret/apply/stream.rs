//! A measurement file calibrated a chunk at a time: read in chunks of a few ten thousand
//! samples, each chunk calibrated in parts side by side, and handed on in file order, so a file
//! of any length is calibrated in the memory of one chunk.

use std::io::Read;

use rayon::prelude::*;

use super::calibrated::{Applied, ApplyError};
use super::model::{CalibratedSample, Model, TemperatureTerms};
use crate::data::fingerprint::HashingReader;
use crate::data::measurement::{ReadOptions, SampleReader};
use crate::engine::Samples;

/// Samples read before a chunk is calibrated: large enough that its parts keep both cores
/// busy, small enough that the chunk stays a few megabytes.
const CHUNK_SAMPLES: usize = 1 << 16;

/// Samples of one part of a chunk, calibrated (and formatted) on one thread.
const PART_SAMPLES: usize = 1 << 12;

/// What is done with each calibrated part: [`Self::process`] side by side on the threads there
/// are (formatting rows, say), then [`Self::take`] in file order (writing them).
pub(super) trait PartSink: Sync {
    /// What a part's processing leaves for [`Self::take`]; kept to reuse its room.
    type Part: Default + Send;
    /// Works on one part's samples, in parallel with the other parts.
    fn process(&self, samples: &[CalibratedSample], part: &mut Self::Part);
    /// Takes one processed part, in file order.
    fn take(
        &mut self,
        samples: &[CalibratedSample],
        part: &mut Self::Part,
    ) -> Result<(), ApplyError>;
    /// Learns the file's metadata before any sample comes.
    fn begin(&mut self, _metadata: &[(String, String)]) -> Result<(), ApplyError> {
        Ok(())
    }
}

/// One part of a chunk: its samples' range, its own temperature cache, its results.
struct Part<P> {
    range: std::ops::Range<usize>,
    cache: Option<TemperatureTerms>,
    calibrated: Vec<CalibratedSample>,
    processed: P,
    result: Result<(), ApplyError>,
}

/// Calibrates every sample of the measurement file read from `input` (named `name` in
/// messages) with `model`, handing each part to `sink`; the file is read once and hashed as
/// it is read.
pub(super) fn calibrate_stream<S: PartSink>(
    model: &Model,
    input: impl Read + Send,
    name: &str,
    options: &ReadOptions,
    sink: &mut S,
) -> Result<Applied, ApplyError> {
    let mut hashing = HashingReader::new(input);
    let mut reader = SampleReader::open(&mut hashing, name, options)?;
    let start_utc = reader
        .metadata()
        .iter()
        .find(|(k, _)| k == "start_utc")
        .map(|(_, v)| v.clone());
    let mut samples = reader.empty_samples();
    let mut next = reader.empty_samples();
    let mut parts: Vec<Part<S::Part>> = Vec::new();
    let mut totals = Totals::new(model.validity_c());
    sink.begin(reader.metadata())?;
    fill(&mut reader, &mut samples)?;
    while !samples.is_empty() {
        let n_parts = samples.len().div_ceil(PART_SAMPLES);
        if parts.len() < n_parts {
            parts.resize_with(n_parts, || Part {
                range: 0..0,
                cache: None,
                calibrated: Vec::new(),
                processed: S::Part::default(),
                result: Ok(()),
            });
        }
        for (k, part) in parts[..n_parts].iter_mut().enumerate() {
            part.range = k * PART_SAMPLES..((k + 1) * PART_SAMPLES).min(samples.len());
        }
        let shared: &S = sink;
        let samples_ref = &samples;
        let calibrating = &mut parts[..n_parts];
        // The next chunk is read while this one is calibrated: the reading's sequential
        // part (the bytes read and hashed, lines found) fills the gaps between the parts.
        let (read, ()) = rayon::join(
            || fill(&mut reader, &mut next),
            || {
                calibrating.par_iter_mut().for_each(|part| {
                    part.result = model.calibrate(
                        samples_ref,
                        part.range.clone(),
                        &mut part.cache,
                        &mut part.calibrated,
                    );
                    if part.result.is_ok() {
                        shared.process(&part.calibrated, &mut part.processed);
                    }
                })
            },
        );
        // In file order: this chunk's problems come before the next one's.
        for part in &mut parts[..n_parts] {
            std::mem::replace(&mut part.result, Ok(()))?;
            totals.add(&part.calibrated);
            sink.take(&part.calibrated, &mut part.processed)?;
        }
        read?;
        std::mem::swap(&mut samples, &mut next);
    }
    drop(reader);
    let input_sha256 = hashing.finish().map_err(|source| ApplyError::Io {
        path: name.to_owned(),
        source,
    })?;
    Ok(totals.applied(input_sha256, start_utc))
}

/// Reads the next chunk of samples into `samples` (emptied first); none at the end.
fn fill<R: Read>(reader: &mut SampleReader<R>, samples: &mut Samples) -> Result<(), ApplyError> {
    samples.clear();
    while samples.len() < CHUNK_SAMPLES && reader.read_chunk(samples)? > 0 {}
    Ok(())
}

/// What is summed over the file, in file order.
struct Totals {
    samples: usize,
    temperature_sum_c: f64,
    min_c: f64,
    max_c: f64,
    outside: usize,
    validity_c: Option<[f64; 2]>,
}

impl Totals {
    fn new(validity_c: Option<[f64; 2]>) -> Self {
        Totals {
            samples: 0,
            // As `Iterator::sum` of floats starts.
            temperature_sum_c: -0.0,
            min_c: f64::INFINITY,
            max_c: f64::NEG_INFINITY,
            outside: 0,
            validity_c,
        }
    }

    fn add(&mut self, calibrated: &[CalibratedSample]) {
        for s in calibrated {
            let t_c = s.sensor_temperature_c;
            self.temperature_sum_c += t_c;
            self.min_c = self.min_c.min(t_c);
            self.max_c = self.max_c.max(t_c);
            if let Some([lo, hi]) = self.validity_c
                && !(lo..=hi).contains(&t_c)
            {
                self.outside += 1;
            }
        }
        self.samples += calibrated.len();
    }

    fn applied(&self, input_sha256: String, start_utc: Option<String>) -> Applied {
        Applied {
            samples: self.samples,
            mean_sensor_temperature_c: self.temperature_sum_c / self.samples.max(1) as f64,
            sensor_temperature_range_c: [self.min_c, self.max_c],
            outside_validity: self.outside,
            input_sha256,
            start_utc,
        }
    }
}

/// Keeps every calibrated sample, for an output built whole (a CDF) or a caller's use.
#[derive(Default)]
pub(super) struct Collect {
    pub(super) samples: Vec<CalibratedSample>,
}

impl PartSink for Collect {
    type Part = ();

    fn process(&self, _: &[CalibratedSample], (): &mut ()) {}

    fn take(&mut self, samples: &[CalibratedSample], (): &mut ()) -> Result<(), ApplyError> {
        self.samples.extend_from_slice(samples);
        Ok(())
    }
}

/// Samples of `samples` as the in-memory form of `apply`.
pub(super) fn collected(
    samples: &[CalibratedSample],
    applied: Applied,
    with_std: bool,
) -> super::calibrated::Calibrated {
    let column = |f: fn(&CalibratedSample) -> [f64; 3]| samples.iter().map(f).collect::<Vec<_>>();
    super::calibrated::Calibrated {
        t_s: samples.iter().map(|s| s.t_s).collect(),
        field_nt: column(|s| s.field_nt),
        applied_nt: column(|s| s.applied_nt),
        mean_sensor_temperature_c: applied.mean_sensor_temperature_c,
        sensor_temperature_c: samples.iter().map(|s| s.sensor_temperature_c).collect(),
        field_std_nt: with_std.then(|| column(|s| s.field_std_nt)),
        field_std_facility_nt: with_std.then(|| column(|s| s.field_std_facility_nt)),
        outside_validity: applied.outside_validity,
        input_sha256: applied.input_sha256,
        start_utc: applied.start_utc,
    }
}
