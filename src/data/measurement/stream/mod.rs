//! Reading a measurement file row by row: the header first, then the samples in chunks of a
//! size the caller chooses, so a file of any length is read in the memory of one chunk.
//!
//! Every row goes first through a quick path that parses its fields in place, in one pass, and
//! accepts only the plain case: every used field a finite number in its column's range. A row
//! the quick path does not take is read again by the careful path, which accepts exactly what
//! the format allows and says what is wrong with the rest, at its line and field. Both give the
//! same numbers: the same correctly rounded parser reads the same bytes.

use std::io::Read;
use std::ops::Range;

use super::format::{OPTIONAL_COLUMNS, REQUIRED_COLUMNS, ReadError, ReadOptions};
use crate::engine::Samples;
use lines::{Lines, SlabLines};
use rows::{Part, Role, RowParser};

mod lines;
mod rows;

/// A measurement file open for reading: metadata and columns known, samples still to come.
pub struct MeasurementStream<'o, R> {
    lines: Lines<R>,
    parser: RowParser<'o>,
    metadata: Vec<(String, String)>,
    /// 1-based number of the line read last.
    line: u64,
    header_line: u64,
    previous_t: f64,
    rows_read: usize,
    /// Field ranges of the row the careful path reads, kept to reuse their room.
    fields: Vec<Range<usize>>,
    /// The parts of a slab parsed side by side, kept to reuse their room.
    parts: Vec<Part>,
}

/// Bytes of whole lines wanted at a time by [`MeasurementStream::read_chunk`] (a slab is up
/// to twice that), and the size of the parts it is cut into for parsing side by side: small
/// enough that a slab is parsed while it is still in the cache it was read into (a 2 MiB slab
/// read 20 % slower on one core).
const SLAB_BYTES: usize = 1 << 18;

const PART_BYTES: usize = 1 << 16;

impl<'o, R: Read> MeasurementStream<'o, R> {
    /// Reads the comments and the header of `input`; `name` is used in error messages.
    pub fn open(input: R, name: &str, options: &ReadOptions<'o>) -> Result<Self, ReadError> {
        let io = |source| ReadError::Io {
            file: name.to_string(),
            source,
        };
        let mut lines = Lines::new(input);
        let mut metadata = Vec::new();
        let mut line = 0u64;
        let header_range = loop {
            let Some(mut range) = lines.next_line().map_err(io)? else {
                break 0..0;
            };
            line += 1;
            // A byte-order mark, as some editors and spreadsheets write, is not part of the
            // first line.
            if line == 1 && lines.line(range.clone()).starts_with(b"\xEF\xBB\xBF") {
                range.start += 3;
            }
            let bytes = lines.line(range.clone());
            if bytes.first() != Some(&b'#') {
                break range;
            }
            let text = std::str::from_utf8(bytes).map_err(|_| {
                ReadError::at(name, line, None, "the comment line is not valid UTF-8")
            })?;
            let text = text.trim_start_matches('#').trim();
            if let Some((key, value)) = text.split_once(':') {
                let key = key.trim();
                if !key.is_empty() && !key.contains(char::is_whitespace) {
                    metadata.push((key.to_string(), value.trim().to_string()));
                }
            }
        };
        let header_line = line.max(1);
        let header_text = std::str::from_utf8(lines.line(header_range))
            .map_err(|_| ReadError::at(name, header_line, None, "the line is not valid UTF-8"))?;
        let headers: Vec<String> = header_text
            .split(',')
            .map(|h| h.trim().to_string())
            .collect();
        if headers.iter().all(String::is_empty) {
            return Err(ReadError::at(
                name,
                header_line,
                None,
                "the file has no header row: the first line after the comments must name the columns",
            ));
        }
        let find = |column: &str| -> Result<Option<usize>, ReadError> {
            let mut found = headers
                .iter()
                .enumerate()
                .filter(|(_, h)| h.as_str() == column);
            let first = found.next().map(|(i, _)| i);
            if let Some((second, _)) = found.next() {
                return Err(ReadError::at(
                    name,
                    header_line,
                    Some((second + 1, column)),
                    format!(
                        "column `{column}` appears twice (fields {} and {}): keep one",
                        first.unwrap_or(0) + 1,
                        second + 1
                    ),
                ));
            }
            Ok(first)
        };
        let mut required = [0usize; 9];
        let names: Vec<&str> = (0..REQUIRED_COLUMNS.len())
            .map(|k| options.column_name(k))
            .collect();
        for (slot, column) in required.iter_mut().zip(names.iter().copied()) {
            *slot = find(column)?.ok_or_else(|| {
                ReadError::at(
                    name,
                    header_line,
                    None,
                    format!(
                        "required column `{column}` is missing; a measurement file has the columns {}",
                        names.join(", ")
                    ),
                )
            })?;
        }
        let position_index = find(OPTIONAL_COLUMNS[0])?;
        let freq_index = find(OPTIONAL_COLUMNS[1])?;
        let mut roles = vec![Role::Ignored; headers.len()];
        for (k, index) in required.iter().enumerate() {
            roles[*index] = Role::Required(k);
        }
        if let Some(index) = position_index {
            roles[index] = Role::Position;
        }
        if let Some(index) = freq_index {
            roles[index] = Role::Frequency;
        }
        Ok(MeasurementStream {
            lines,
            metadata,
            fields: Vec::with_capacity(headers.len()),
            parser: RowParser {
                name: name.to_string(),
                options: *options,
                headers,
                roles,
                required,
                position_index,
                freq_index,
            },
            line: header_line,
            header_line,
            previous_t: f64::NEG_INFINITY,
            rows_read: 0,
            parts: Vec::new(),
        })
    }

    /// The `# key: value` comment lines, in file order.
    pub fn metadata(&self) -> &[(String, String)] {
        &self.metadata
    }

    /// Names of the columns the reader does not use.
    pub fn ignored_columns(&self) -> Vec<String> {
        self.parser
            .headers
            .iter()
            .zip(&self.parser.roles)
            .filter(|(_, role)| **role == Role::Ignored)
            .map(|(h, _)| h.clone())
            .collect()
    }

    /// Empty samples with the optional columns this file has.
    pub fn empty_samples(&self) -> Samples {
        Samples {
            position: self.parser.position_index.map(|_| Vec::new()),
            freq_hz: self.parser.freq_index.map(|_| Vec::new()),
            ..Samples::default()
        }
    }

    /// Samples read so far.
    pub fn rows_read(&self) -> usize {
        self.rows_read
    }

    /// Bytes of the input read so far: comments, header and the rows handed out.
    pub fn bytes_read(&self) -> u64 {
        self.lines.position()
    }

    /// The input, positioned after what the reader took from it.
    pub fn into_inner(self) -> R {
        self.lines.reader
    }

    /// Appends up to `max_rows` samples to `samples` (made by [`Self::empty_samples`]) and
    /// returns how many; 0 at the end of the file. A file without a single sample is an error.
    pub fn read_into(
        &mut self,
        samples: &mut Samples,
        max_rows: usize,
    ) -> Result<usize, ReadError> {
        let mut appended = 0;
        while appended < max_rows {
            let next = self
                .lines
                .next_line()
                .map_err(|source| self.parser.io(source))?;
            let Some(range) = next else {
                self.check_not_empty()?;
                break;
            };
            self.line += 1;
            let row = self.lines.line(range);
            // An empty line is no record.
            if row.is_empty() {
                continue;
            }
            self.parser.row(
                row,
                self.line,
                &mut self.previous_t,
                samples,
                &mut self.fields,
            )?;
            appended += 1;
            self.rows_read += 1;
        }
        Ok(appended)
    }

    /// Appends the samples of the next slab of the file (a few hundred kilobytes of text, whole
    /// lines), parsed in parts side by side on the threads there are, and returns how many;
    /// 0 at the end of the file. The same samples and the same errors as [`Self::read_into`].
    pub fn read_chunk(&mut self, samples: &mut Samples) -> Result<usize, ReadError> {
        let slab = self
            .lines
            .next_slab(SLAB_BYTES)
            .map_err(|source| self.parser.io(source))?;
        let Some(slab) = slab else {
            // No whole line ends with `\n` in a full buffer (lone `\r` endings, or a line
            // longer than the buffer): line by line.
            return self.read_into(samples, 4096);
        };
        if slab.is_empty() {
            self.check_not_empty()?;
            return Ok(0);
        }
        let bytes = self.lines.slab(slab.clone());
        // Parts end after a `\n`, so no `\r\n` is cut in two.
        let mut cuts = vec![0];
        while let Some(&last) = cuts.last() {
            let target = last + PART_BYTES;
            if target >= bytes.len() {
                break;
            }
            match memchr::memchr(b'\n', &bytes[target..]) {
                Some(i) if target + i + 1 < bytes.len() => cuts.push(target + i + 1),
                _ => break,
            }
        }
        cuts.push(bytes.len());
        let n_parts = cuts.len() - 1;
        if n_parts == 1 || rayon::current_num_threads() == 1 {
            // Nothing to share: straight into the samples, without parts to copy from.
            return self.slab_line_by_line(slab, samples);
        }
        if self.parts.len() < n_parts {
            let template = self.empty_samples();
            self.parts.resize_with(n_parts, || Part {
                samples: template.clone(),
                ..Part::default()
            });
        }
        for (part, w) in self.parts.iter_mut().zip(cuts.windows(2)) {
            part.range = w[0]..w[1];
            part.samples.clear();
        }
        let parser = &self.parser;
        let previous_t = self.previous_t;
        let parts = &mut self.parts[..n_parts];
        rayon::scope(|scope| {
            for (k, part) in parts.iter_mut().enumerate() {
                let text = &bytes[part.range.clone()];
                scope.spawn(move |_| {
                    let start_t = if k == 0 {
                        previous_t
                    } else {
                        f64::NEG_INFINITY
                    };
                    parser.part(text, start_t, part);
                });
            }
        });
        // Time must increase across the parts too.
        let mut last_t = previous_t;
        let mut increasing = true;
        for part in parts.iter() {
            if let Some(&first) = part.samples.t_s.first() {
                increasing &= first > last_t;
                last_t = *part.samples.t_s.last().unwrap_or(&first);
            }
        }
        if !(increasing && parts.iter().all(|p| p.ok)) {
            // Something is wrong in this slab: read it again line by line, which finds the
            // first problem and says it as the sequential reader does.
            return self.slab_line_by_line(slab, samples);
        }
        let mut appended = 0;
        for part in parts.iter() {
            samples.append(&part.samples);
            appended += part.samples.len();
            self.line += part.lines;
        }
        self.previous_t = last_t;
        self.rows_read += appended;
        self.lines.consume(slab.end);
        Ok(appended)
    }

    /// The rows of a slab one after the other, with line numbers and every check in order.
    fn slab_line_by_line(
        &mut self,
        slab: Range<usize>,
        samples: &mut Samples,
    ) -> Result<usize, ReadError> {
        let mut appended = 0;
        let mut line = self.line;
        let mut previous_t = self.previous_t;
        let bytes = self.lines.slab(slab.clone());
        for row in SlabLines::new(bytes) {
            line += 1;
            if row.is_empty() {
                continue;
            }
            self.parser
                .row(row, line, &mut previous_t, samples, &mut self.fields)?;
            appended += 1;
        }
        self.line = line;
        self.previous_t = previous_t;
        self.rows_read += appended;
        self.lines.consume(slab.end);
        Ok(appended)
    }

    /// At the end of the file: an error if it held no sample at all.
    fn check_not_empty(&self) -> Result<(), ReadError> {
        if self.rows_read == 0 {
            return Err(ReadError::at(
                &self.parser.name,
                self.header_line,
                None,
                "the file has a header but no samples",
            ));
        }
        Ok(())
    }
}
