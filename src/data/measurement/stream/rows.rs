//! One row of samples: the quick path that parses a plain row in place and the careful path
//! that reads what the quick one does not take and says what is wrong with it.

use super::lines::SlabLines;
use crate::data::measurement::format::{
    REQUIRED_BOUNDS, REQUIRED_COLUMNS, ReadError, ReadOptions, impossible, push_sample,
};
use crate::engine::Samples;
use crate::engine::limits::MAX_FREQUENCY_HZ;
use std::ops::Range;

/// What the reader does with one column of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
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
pub(super) struct RowValues {
    /// The required columns, in the order of [`REQUIRED_COLUMNS`], raw ones in counts.
    required: [f64; 9],
    position: i64,
    freq_hz: f64,
}

/// What reading a row needs to know of the file: its columns and the campaign's options.
pub(super) struct RowParser<'o> {
    pub(super) name: String,
    pub(super) options: ReadOptions<'o>,
    pub(super) headers: Vec<String>,
    pub(super) roles: Vec<Role>,
    /// Field index of each required column.
    pub(super) required: [usize; 9],
    pub(super) position_index: Option<usize>,
    pub(super) freq_index: Option<usize>,
}

/// One part of a slab, parsed on its own.
#[derive(Default)]
pub(super) struct Part {
    pub(super) range: Range<usize>,
    pub(super) samples: Samples,
    pub(super) lines: u64,
    /// Whether every row parsed and kept time increasing within the part.
    pub(super) ok: bool,
}

impl RowParser<'_> {
    pub(crate) fn io(&self, source: std::io::Error) -> ReadError {
        ReadError::Io {
            file: self.name.clone(),
            source,
        }
    }

    /// Parses every row of `text` (whole lines) into `part`, quick path only; `part.ok` is
    /// false at the first row that needs a closer look, which the caller then takes.
    pub(crate) fn part(&self, text: &[u8], previous_t: f64, part: &mut Part) {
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
    pub(crate) fn row(
        &self,
        row: &[u8],
        line: u64,
        previous_t: &mut f64,
        samples: &mut Samples,
        fields: &mut Vec<Range<usize>>,
    ) -> Result<(), ReadError> {
        let conversion = &self.options.conversion_nt_per_count;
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
        let t = values.required[0];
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
        push_sample(samples, values.required, *conversion);
        Ok(())
    }
}

/// How many bytes of ASCII white space `bytes` starts with.
#[inline]
pub(super) fn leading_space(bytes: &[u8]) -> usize {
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
pub(super) fn quick_row(
    row: &[u8],
    roles: &[Role],
    conversion: &[f64; 3],
    out: &mut RowValues,
) -> Option<()> {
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
                            value * conversion[k - 4]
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
pub(super) fn careful_row(
    row: &[u8],
    headers: &[String],
    roles: &[Role],
    conversion: &[f64; 3],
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
                    value * conversion[k - 4]
                } else {
                    value
                };
                if let Some(why) = impossible(REQUIRED_COLUMNS[k], judged) {
                    return Err(ReadError::at(
                        name,
                        line,
                        Some((index + 1, headers[index].as_str())),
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
