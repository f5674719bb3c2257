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

use nalgebra::Vector3;

use super::{
    OPTIONAL_COLUMNS, REQUIRED_BOUNDS, REQUIRED_COLUMNS, ReadError, ReadOptions, impossible,
};
use crate::engine::Samples;
use crate::engine::limits::MAX_FREQUENCY_HZ;

/// What the reader does with one column of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    /// The k-th of [`REQUIRED_COLUMNS`].
    Required(usize),
    /// `position`.
    Position,
    /// `freq_hz`.
    Frequency,
    /// A column the format does not know: kept by name, its fields not read.
    Ignored,
}

/// The values of one row.
#[derive(Debug, Clone, Copy, Default)]
struct RowValues {
    /// The required columns, in the order of [`REQUIRED_COLUMNS`], raw ones in counts.
    required: [f64; 9],
    position: i64,
    freq_hz: f64,
}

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

/// What reading a row needs to know of the file: its columns and the campaign's options.
struct RowParser<'o> {
    name: String,
    options: ReadOptions<'o>,
    headers: Vec<String>,
    roles: Vec<Role>,
    /// Field index of each required column.
    required: [usize; 9],
    position_index: Option<usize>,
    freq_index: Option<usize>,
}

/// One part of a slab, parsed on its own.
#[derive(Default)]
struct Part {
    range: Range<usize>,
    samples: Samples,
    lines: u64,
    /// Whether every row parsed and kept time increasing within the part.
    ok: bool,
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
        for (slot, column) in required.iter_mut().zip(REQUIRED_COLUMNS) {
            *slot = find(column)?.ok_or_else(|| {
                ReadError::at(
                    name,
                    header_line,
                    None,
                    format!(
                        "required column `{column}` is missing; a measurement file has the columns {}",
                        REQUIRED_COLUMNS.join(", ")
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
            append(samples, &part.samples);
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

/// Appends every column of `part` to `samples`.
fn append(samples: &mut Samples, part: &Samples) {
    samples.t_s.extend_from_slice(&part.t_s);
    samples.field_nt.extend_from_slice(&part.field_nt);
    samples.raw_ent.extend_from_slice(&part.raw_ent);
    samples.t_sensor_c.extend_from_slice(&part.t_sensor_c);
    samples.t_coil_c.extend_from_slice(&part.t_coil_c);
    if let (Some(to), Some(from)) = (samples.position.as_mut(), part.position.as_ref()) {
        to.extend_from_slice(from);
    }
    if let (Some(to), Some(from)) = (samples.freq_hz.as_mut(), part.freq_hz.as_ref()) {
        to.extend_from_slice(from);
    }
}

impl RowParser<'_> {
    fn io(&self, source: std::io::Error) -> ReadError {
        ReadError::Io {
            file: self.name.clone(),
            source,
        }
    }

    /// Parses every row of `text` (whole lines) into `part`, quick path only; `part.ok` is
    /// false at the first row that needs a closer look, which the caller then takes.
    fn part(&self, text: &[u8], previous_t: f64, part: &mut Part) {
        let mut previous_t = previous_t;
        let mut fields = Vec::new();
        part.lines = 0;
        part.ok = true;
        for row in SlabLines::new(text) {
            part.lines += 1;
            if row.is_empty() {
                continue;
            }
            // Line numbers are only for errors, and an error sends the slab the careful way.
            if self
                .row(row, 0, &mut previous_t, &mut part.samples, &mut fields)
                .is_err()
            {
                part.ok = false;
                return;
            }
        }
    }

    /// Reads one row (line number `line`) and appends its sample.
    #[inline]
    fn row(
        &self,
        row: &[u8],
        line: u64,
        previous_t: &mut f64,
        samples: &mut Samples,
        fields: &mut Vec<Range<usize>>,
    ) -> Result<(), ReadError> {
        let conversion = self.options.conversion_nt_per_count;
        let mut values = RowValues::default();
        if quick_row(row, &self.roles, conversion, &mut values).is_none() {
            values = careful_row(
                row,
                &self.headers,
                &self.roles,
                conversion,
                fields,
                (&self.name, line),
            )?;
        }
        let [t, fx, fy, fz, rx, ry, rz, ts, tc] = values.required;
        if t <= *previous_t {
            return Err(ReadError::at(
                &self.name,
                line,
                Some((self.required[0] + 1, "t")),
                format!("time {t} s does not increase (the previous sample is at {previous_t} s)"),
            ));
        }
        *previous_t = t;
        if let (Some(index), Some(column)) = (self.position_index, samples.position.as_mut()) {
            let id = values.position;
            if let Some(declared) = self.options.declared_positions
                && !declared.contains(&id)
            {
                let known: Vec<String> = declared.iter().map(i64::to_string).collect();
                return Err(ReadError::at(
                    &self.name,
                    line,
                    Some((index + 1, "position")),
                    format!(
                        "position {id} is not declared in the campaign (it declares {})",
                        known.join(", ")
                    ),
                ));
            }
            column.push(id);
        }
        if let Some(column) = samples.freq_hz.as_mut() {
            column.push(values.freq_hz);
        }
        samples.t_s.push(t);
        samples.field_nt.push(Vector3::new(fx, fy, fz));
        samples.raw_ent.push(Vector3::new(rx, ry, rz) * conversion);
        samples.t_sensor_c.push(ts);
        samples.t_coil_c.push(tc);
        Ok(())
    }
}

/// The lines of a slab of whole lines, split as [`Lines`] splits them: at `\n`, `\r\n` or a
/// lone `\r`; a last line without a terminator (the end of the file) is a line too.
struct SlabLines<'a> {
    bytes: &'a [u8],
}

impl<'a> SlabLines<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        SlabLines { bytes }
    }
}

impl<'a> Iterator for SlabLines<'a> {
    type Item = &'a [u8];

    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        if self.bytes.is_empty() {
            return None;
        }
        let bytes = self.bytes;
        match memchr::memchr2(b'\n', b'\r', bytes) {
            Some(i) => {
                let crlf = bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n');
                self.bytes = &bytes[i + if crlf { 2 } else { 1 }..];
                Some(&bytes[..i])
            }
            None => {
                self.bytes = &[];
                Some(bytes)
            }
        }
    }
}

/// How many bytes of ASCII white space `bytes` starts with.
#[inline]
fn leading_space(bytes: &[u8]) -> usize {
    // Fields rarely have any: one comparison decides.
    match bytes.first() {
        Some(b) if b.is_ascii_whitespace() => {
            bytes.iter().take_while(|b| b.is_ascii_whitespace()).count()
        }
        _ => 0,
    }
}

/// The quick path: every field of `row` parsed in place, in one pass; `None` unless every used
/// field is a finite number in its column's range (and `position` a plain whole number).
#[inline]
fn quick_row(row: &[u8], roles: &[Role], conversion: f64, out: &mut RowValues) -> Option<()> {
    let last = roles.len() - 1;
    let mut pos = 0;
    for (i, role) in roles.iter().enumerate() {
        let rest = row.get(pos..)?;
        let taken = match *role {
            Role::Ignored => memchr::memchr(b',', rest).unwrap_or(rest.len()),
            Role::Position => {
                let lead = leading_space(rest);
                let digits = &rest[lead..];
                let negative = digits.first() == Some(&b'-');
                let body = &digits[usize::from(negative)..];
                let count = body.iter().take_while(|b| b.is_ascii_digit()).count();
                // Up to 18 digits cannot overflow an i64; anything else goes the careful way.
                if count == 0 || count > 18 {
                    return None;
                }
                let magnitude = body[..count]
                    .iter()
                    .fold(0i64, |n, d| n * 10 + i64::from(d - b'0'));
                out.position = if negative { -magnitude } else { magnitude };
                let end = lead + usize::from(negative) + count;
                end + leading_space(&rest[end..])
            }
            Role::Required(_) | Role::Frequency => {
                let lead = leading_space(rest);
                let (value, length) = fast_float2::parse_partial::<f64, _>(&rest[lead..]).ok()?;
                // A value outside its range, NaN and infinity included, goes the careful way.
                let slot = match *role {
                    Role::Required(k) => {
                        let (lo, hi) = REQUIRED_BOUNDS[k];
                        // Raw values are judged in engineering nT.
                        let judged = if (4..7).contains(&k) {
                            value * conversion
                        } else {
                            value
                        };
                        if !(lo..=hi).contains(&judged) {
                            return None;
                        }
                        &mut out.required[k]
                    }
                    _ => {
                        if !(0.0..=MAX_FREQUENCY_HZ).contains(&value) {
                            return None;
                        }
                        &mut out.freq_hz
                    }
                };
                *slot = value;
                let end = lead + length;
                end + leading_space(&rest[end..])
            }
        };
        pos += taken;
        if i < last {
            if row.get(pos) != Some(&b',') {
                return None;
            }
            pos += 1;
        } else if pos != row.len() {
            return None;
        }
    }
    Some(())
}

/// The careful path: splits `row` at every comma and reads each used field, saying what is
/// wrong at its line and field where the quick path gave up.
fn careful_row(
    row: &[u8],
    headers: &[String],
    roles: &[Role],
    conversion: f64,
    fields: &mut Vec<Range<usize>>,
    (name, line): (&str, u64),
) -> Result<RowValues, ReadError> {
    fields.clear();
    let mut start = 0;
    for (i, byte) in row.iter().enumerate() {
        if *byte == b',' {
            fields.push(start..i);
            start = i + 1;
        }
    }
    fields.push(start..row.len());
    if fields.len() != headers.len() {
        let (len, expected) = (fields.len(), headers.len());
        return Err(ReadError::at(
            name,
            line,
            (len < expected).then(|| (len + 1, headers[len].as_str())),
            format!(
                "this line has {len} fields but the header names {expected} columns{}",
                if len < expected {
                    ": is the file truncated?"
                } else {
                    ""
                }
            ),
        ));
    }
    let bytes = |index: usize| row[fields[index].clone()].trim_ascii();
    let field = |index: usize| -> Result<&str, ReadError> {
        std::str::from_utf8(bytes(index)).map_err(|_| {
            ReadError::at(
                name,
                line,
                Some((index + 1, &headers[index])),
                "the field is not valid UTF-8",
            )
        })
    };
    // Numbers are parsed straight from the bytes (fast-float2: the same correctly rounded
    // algorithm as the standard library, without the UTF-8 pass and with the whole field
    // required to be the number).
    let number = |index: usize| -> Result<f64, ReadError> {
        let bytes = bytes(index);
        match fast_float2::parse::<f64, _>(bytes) {
            Ok(value) if value.is_finite() => Ok(value),
            parsed => {
                let text = String::from_utf8_lossy(bytes);
                let column = Some((index + 1, headers[index].as_str()));
                let message = match parsed {
                    Ok(_) => format!("`{text}` is not a finite number"),
                    Err(_) if text.is_empty() => "an empty field is not a number".to_string(),
                    Err(_) => format!("`{text}` is not a number"),
                };
                Err(ReadError::at(name, line, column, message))
            }
        }
    };
    let mut values = RowValues::default();
    for (index, role) in roles.iter().enumerate() {
        match *role {
            Role::Ignored => {}
            Role::Required(k) => {
                let value = number(index)?;
                let judged = if (4..7).contains(&k) {
                    value * conversion
                } else {
                    value
                };
                if let Some(why) = impossible(REQUIRED_COLUMNS[k], judged) {
                    return Err(ReadError::at(
                        name,
                        line,
                        Some((index + 1, REQUIRED_COLUMNS[k])),
                        format!("`{}` is {why}", field(index)?),
                    ));
                }
                values.required[k] = value;
            }
            Role::Position => {
                let text = field(index)?;
                values.position = text.parse().map_err(|_| {
                    ReadError::at(
                        name,
                        line,
                        Some((index + 1, "position")),
                        format!("`{text}` is not a whole position number"),
                    )
                })?;
            }
            Role::Frequency => {
                let f = number(index)?;
                if let Some(why) = impossible("freq_hz", f) {
                    return Err(ReadError::at(
                        name,
                        line,
                        Some((index + 1, "freq_hz")),
                        format!("`{}` is {why}", field(index)?),
                    ));
                }
                values.freq_hz = f;
            }
        }
    }
    Ok(values)
}

/// The lines of a stream, read in large blocks into one buffer: a line ends at `\n`, `\r\n`
/// or a lone `\r` (as the CSV convention has it), and is handed out as a range of the buffer,
/// without its terminator, copied only when the buffer is compacted.
struct Lines<R> {
    reader: R,
    buffer: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
}

/// Bytes read at a time.
const BLOCK_BYTES: usize = 256 * 1024;

impl<R: Read> Lines<R> {
    fn new(reader: R) -> Self {
        Lines {
            reader,
            buffer: vec![0; BLOCK_BYTES],
            start: 0,
            end: 0,
            eof: false,
        }
    }

    /// Reads more bytes after what is buffered, moving the unread rest to the front first.
    fn fill(&mut self) -> std::io::Result<()> {
        if self.start > 0 {
            self.buffer.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.end == self.buffer.len() {
            // A line longer than the buffer: the buffer grows with it.
            let len = self.buffer.len();
            self.buffer.resize(2 * len, 0);
        }
        loop {
            match self.reader.read(&mut self.buffer[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// The range of the next line in [`Self::line`], or `None` at the end of the stream.
    fn next_line(&mut self) -> std::io::Result<Option<Range<usize>>> {
        let mut searched = self.start;
        loop {
            let found = memchr::memchr2(b'\n', b'\r', &self.buffer[searched..self.end])
                .map(|i| searched + i);
            // Where to search again once more bytes are in.
            let resume = match found {
                // A `\r` last in the buffer may be the first half of `\r\n`: read on.
                Some(i) if self.buffer[i] == b'\r' && i + 1 == self.end && !self.eof => i,
                Some(i) => {
                    let line = self.start..i;
                    let crlf =
                        self.buffer[i] == b'\r' && i + 1 < self.end && self.buffer[i + 1] == b'\n';
                    self.start = i + if crlf { 2 } else { 1 };
                    return Ok(Some(line));
                }
                None if self.eof => {
                    if self.start == self.end {
                        return Ok(None);
                    }
                    let line = self.start..self.end;
                    self.start = self.end;
                    return Ok(Some(line));
                }
                None => self.end,
            };
            let offset = resume - self.start;
            self.fill()?;
            searched = self.start + offset;
        }
    }

    /// The bytes of a line [`Self::next_line`] handed out, until the next call.
    fn line(&self, range: Range<usize>) -> &[u8] {
        &self.buffer[range]
    }

    /// The range of the next run of whole lines of up to about `want` bytes, ending after a
    /// `\n` (or at the end of the stream: an empty range there); `None` where the buffer
    /// holds no `\n` to end one at. The range stays in the buffer until [`Self::consume`].
    fn next_slab(&mut self, want: usize) -> std::io::Result<Option<Range<usize>>> {
        if self.buffer.len() < 2 * want {
            self.buffer.resize(2 * want, 0);
        }
        while self.end - self.start < want && !self.eof {
            self.fill()?;
        }
        if self.eof {
            return Ok(Some(self.start..self.end));
        }
        let window = &self.buffer[self.start..self.end];
        Ok(memchr::memrchr(b'\n', window).map(|i| self.start..self.start + i + 1))
    }

    /// The bytes of a slab [`Self::next_slab`] handed out.
    fn slab(&self, range: Range<usize>) -> &[u8] {
        &self.buffer[range]
    }

    /// Marks everything up to `end` as read.
    fn consume(&mut self, end: usize) {
        self.start = end;
    }
}
