//! A measurement file of either form, read a chunk of samples at a time: CSV streamed, CDF
//! (whose records point anywhere in the file) read whole first and handed out at once.

use std::io::{Cursor, Read};

use super::format::{Measurement, ReadError, ReadOptions};
use super::stream::MeasurementStream;
use crate::engine::Samples;

/// A measurement file open for reading, its form known by its first bytes.
pub struct SampleReader<'o, R> {
    form: Form<'o, R>,
}

enum Form<'o, R> {
    Csv(MeasurementStream<'o, std::io::Chain<Cursor<Vec<u8>>, R>>),
    /// The whole file read; the samples taken by the first [`SampleReader::read_chunk`].
    Cdf(Measurement),
}

impl<'o, R: Read> SampleReader<'o, R> {
    /// Opens `input` (named `name` in messages): reads a CSV file's comments and header, or a
    /// CDF file whole.
    pub fn open(input: R, name: &str, options: &ReadOptions<'o>) -> Result<Self, ReadError> {
        let io = |source| ReadError::Io {
            file: name.to_string(),
            source,
        };
        let mut input = input;
        let mut head = vec![0u8; 8];
        let mut filled = 0;
        while filled < head.len() {
            match input.read(&mut head[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(io(e)),
            }
        }
        head.truncate(filled);
        let is_cdf = crate::data::cdf::is_cdf(&head);
        let mut input = Cursor::new(head).chain(input);
        if is_cdf {
            let mut bytes = Vec::new();
            input.read_to_end(&mut bytes).map_err(io)?;
            let measurement = super::cdf::read_cdf_measurement(&bytes, name, options)?;
            return Ok(SampleReader {
                form: Form::Cdf(measurement),
            });
        }
        Ok(SampleReader {
            form: Form::Csv(MeasurementStream::open(input, name, options)?),
        })
    }

    /// The file's metadata (`# key: value` lines, or a CDF's global attributes), in order.
    pub fn metadata(&self) -> &[(String, String)] {
        match &self.form {
            Form::Csv(stream) => stream.metadata(),
            Form::Cdf(measurement) => &measurement.metadata,
        }
    }

    /// Names of the columns the reader does not use.
    pub fn ignored_columns(&self) -> Vec<String> {
        match &self.form {
            Form::Csv(stream) => stream.ignored_columns(),
            Form::Cdf(measurement) => measurement.ignored_columns.clone(),
        }
    }

    /// Empty samples with the optional columns this file has.
    pub fn empty_samples(&self) -> Samples {
        match &self.form {
            Form::Csv(stream) => stream.empty_samples(),
            Form::Cdf(measurement) => Samples {
                position: measurement.samples.position.as_ref().map(|_| Vec::new()),
                freq_hz: measurement.samples.freq_hz.as_ref().map(|_| Vec::new()),
                ..Samples::default()
            },
        }
    }

    /// Bytes of the input read so far, for a CSV file (a CDF file is read whole at once).
    pub fn bytes_read(&self) -> Option<u64> {
        match &self.form {
            Form::Csv(stream) => Some(stream.bytes_read()),
            Form::Cdf(_) => None,
        }
    }

    /// Appends the next samples to `samples` (made by [`Self::empty_samples`]) and returns
    /// how many; 0 at the end of the file.
    pub fn read_chunk(&mut self, samples: &mut Samples) -> Result<usize, ReadError> {
        match &mut self.form {
            Form::Csv(stream) => stream.read_chunk(samples),
            Form::Cdf(measurement) => {
                let taken = std::mem::take(&mut measurement.samples);
                let n = taken.len();
                if samples.is_empty() {
                    *samples = taken;
                } else {
                    samples.append(&taken);
                }
                Ok(n)
            }
        }
    }
}
