//! Reading a CDF held in memory: every offset the file gives is checked to lie inside it and
//! inside its record, every chain is followed at most as many times as the file says it is
//! long, and no allocation exceeds the file's size, so a damaged or hostile file gives a
//! reason, never a panic or a runaway.

use std::collections::BTreeSet;

use super::model::{Cdf, Data, DataType, MAGIC, Values, Variable};

/// Why a file cannot be read as a CDF.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CdfError(pub String);

type Result<T> = std::result::Result<T, CdfError>;

fn fail<T>(message: impl Into<String>) -> Result<T> {
    Err(CdfError(message.into()))
}

/// Index records nested deeper than this are refused (the C library writes at most 3).
const MAX_INDEX_DEPTH: usize = 16;

/// The file and the byte order of its values.
struct File<'a> {
    bytes: &'a [u8],
    little_endian: bool,
}

/// One internal record: where it starts and how long it says it is.
#[derive(Clone, Copy)]
struct Record {
    at: usize,
    size: usize,
}

impl<'a> File<'a> {
    /// The record at `offset`, which must be of `record_type` (one of `types`).
    fn record(&self, offset: i64, types: &[i32], what: &str) -> Result<(Record, i32)> {
        let at = usize::try_from(offset)
            .ok()
            .filter(|at| *at >= 8)
            .ok_or_else(|| {
                CdfError(format!("the {what} is at offset {offset}, not in the file"))
            })?;
        let head = self.span(at, 12, what)?;
        let size = i64::from_be_bytes(head[..8].try_into().unwrap_or_default());
        let record_type = i32::from_be_bytes(head[8..12].try_into().unwrap_or_default());
        if !types.contains(&record_type) {
            return fail(format!(
                "the {what} at byte {at} is a record of type {record_type}, not the type the format gives it: the file is damaged"
            ));
        }
        let size = usize::try_from(size)
            .ok()
            .filter(|s| *s >= 12)
            .ok_or_else(|| CdfError(format!("the {what} at byte {at} gives its size as {size}")))?;
        self.span(at, size, what)?;
        Ok((Record { at, size }, record_type))
    }

    /// `len` bytes at `at`, inside the file.
    fn span(&self, at: usize, len: usize, what: &str) -> Result<&'a [u8]> {
        at.checked_add(len)
            .and_then(|end| self.bytes.get(at..end))
            .ok_or_else(|| {
                CdfError(format!(
                    "the file ends at byte {}, inside the {what} at byte {at}: it is cut short or damaged",
                    self.bytes.len()
                ))
            })
    }

    /// `len` bytes at `offset` into `record`, inside it.
    fn field(&self, record: Record, offset: usize, len: usize, what: &str) -> Result<&'a [u8]> {
        if offset.checked_add(len).is_none_or(|end| end > record.size) {
            return fail(format!(
                "the {what} at byte {} is {} bytes long, too short for its fields",
                record.at, record.size
            ));
        }
        self.span(record.at + offset, len, what)
    }

    fn i32(&self, record: Record, offset: usize, what: &str) -> Result<i32> {
        let b = self.field(record, offset, 4, what)?;
        Ok(i32::from_be_bytes(b.try_into().unwrap_or_default()))
    }

    fn i64(&self, record: Record, offset: usize, what: &str) -> Result<i64> {
        let b = self.field(record, offset, 8, what)?;
        Ok(i64::from_be_bytes(b.try_into().unwrap_or_default()))
    }

    fn name(&self, record: Record, offset: usize, what: &str) -> Result<String> {
        let b = self.field(record, offset, 256, what)?;
        let end = b.iter().position(|c| *c == 0).unwrap_or(b.len());
        String::from_utf8(b[..end].to_vec()).map_err(|_| {
            CdfError(format!(
                "the name of the {what} at byte {} is not UTF-8",
                record.at
            ))
        })
    }

    /// `count` values of `data_type` (each `num_elems` elements) from `bytes`.
    fn decode(&self, bytes: &[u8], data_type: DataType, num_elems: usize) -> Data {
        let size = data_type.size();
        let le = self.little_endian;
        let word = |chunk: &[u8]| -> [u8; 8] {
            let mut w = [0u8; 8];
            if le {
                w[..chunk.len()].copy_from_slice(chunk);
            } else {
                w[8 - chunk.len()..].copy_from_slice(chunk);
            }
            w
        };
        let uint = |chunk: &[u8]| {
            let w = word(chunk);
            if le {
                u64::from_le_bytes(w)
            } else {
                u64::from_be_bytes(w)
            }
        };
        match data_type {
            DataType::Char => Data::Text(
                bytes
                    .chunks_exact(num_elems.max(1))
                    .map(|c| {
                        let end = c.iter().rposition(|b| *b != 0).map_or(0, |p| p + 1);
                        String::from_utf8_lossy(&c[..end]).into_owned()
                    })
                    .collect(),
            ),
            DataType::Real4 => Data::Float(
                bytes
                    .chunks_exact(4)
                    .map(|c| f64::from(f32::from_bits(uint(c) as u32)))
                    .collect(),
            ),
            DataType::Real8 | DataType::Epoch => Data::Float(
                bytes
                    .chunks_exact(8)
                    .map(|c| f64::from_bits(uint(c)))
                    .collect(),
            ),
            signed @ (DataType::Int1
            | DataType::Int2
            | DataType::Int4
            | DataType::Int8
            | DataType::Tt2000) => {
                let shift = 64 - 8 * signed.size() as u32;
                Data::Integer(
                    bytes
                        .chunks_exact(size)
                        .map(|c| ((uint(c) << shift) as i64) >> shift)
                        .collect(),
                )
            }
            DataType::Uint1 | DataType::Uint2 | DataType::Uint4 => {
                Data::Integer(bytes.chunks_exact(size).map(|c| uint(c) as i64).collect())
            }
        }
    }
}

/// Follows a chain of records from `head` by the next-record field at byte 12, at most
/// `count` records (the number the file declares), refusing loops.
fn chain(file: &File, head: i64, count: i32, types: &[i32], what: &str) -> Result<Vec<Record>> {
    let mut out = Vec::new();
    let mut seen = BTreeSet::new();
    let mut next = head;
    while next != 0 {
        if out.len() >= usize::try_from(count).unwrap_or(0) || !seen.insert(next) {
            return fail(format!(
                "the chain of {what}s holds more than the {count} the file declares, or loops: it is damaged"
            ));
        }
        let (record, _) = file.record(next, types, what)?;
        next = file.i64(record, 12, what)?;
        out.push(record);
    }
    Ok(out)
}

/// Reads the CDF in `bytes`.
pub fn read_cdf(bytes: &[u8]) -> Result<Cdf> {
    if bytes.len() < 8 {
        return fail(format!(
            "the file ends after {} bytes, before the CDF magic numbers",
            bytes.len()
        ));
    }
    match bytes[..4] {
        [0xCD, 0xF3, 0x00, 0x01] => {}
        [0xCD, 0xF2, 0x60, 0x02] | [0x00, 0x00, 0xFF, 0xFF] => {
            return fail(
                "a CDF of version 2: only version 3 files are read (convert it with the CDF tools' cdfconvert)",
            );
        }
        _ => return fail("not a CDF: the file does not begin with the magic number 0xCDF30001"),
    }
    if bytes[4..8] != MAGIC[4..8] {
        return fail(
            "a compressed CDF: only uncompressed files are read (write it uncompressed, or decompress it with cdfconvert -compression cdf:none)",
        );
    }
    let mut file = File {
        bytes,
        little_endian: true,
    };
    let (cdr, _) = file.record(8, &[1], "CDF descriptor record")?;
    let encoding = file.i32(cdr, 28, "CDF descriptor record")?;
    file.little_endian = match encoding {
        4 | 6 | 13 | 16 => true,
        1 | 2 | 5 | 7 | 9 | 11 | 12 => false,
        3 | 14 | 15 => {
            return fail(
                "the file's values are in a VAX encoding: only IEEE encodings are read (convert it with cdfconvert -encoding host)",
            );
        }
        other => {
            return fail(format!(
                "the file's encoding {other} is not one the format defines"
            ));
        }
    };
    let flags = file.i32(cdr, 32, "CDF descriptor record")?;
    if flags & 0b10 == 0 {
        return fail("a multi-file CDF: only single-file CDFs are read");
    }
    let row_major = flags & 1 == 1;
    let gdr_offset = file.i64(cdr, 12, "CDF descriptor record")?;
    let (gdr, _) = file.record(gdr_offset, &[2], "global descriptor record")?;
    let g = |offset| file.i32(gdr, offset, "global descriptor record");
    if g(44)? != 0 {
        return fail(
            "the file holds rVariables: only zVariables are read (convert them with cdfconvert -zmode 2)",
        );
    }
    let (attributes, variable_count) = (g(48)?, g(60)?);
    let zvdr_head = file.i64(gdr, 20, "global descriptor record")?;
    let adr_head = file.i64(gdr, 28, "global descriptor record")?;

    let mut variables = Vec::new();
    for vdr in chain(
        &file,
        zvdr_head,
        variable_count,
        &[8],
        "zVariable descriptor record",
    )? {
        variables.push(variable(&file, vdr, row_major)?);
    }
    let mut cdf = Cdf {
        globals: Vec::new(),
        variables: Vec::new(),
    };
    let mut by_number: Vec<(i32, Variable)> = variables;
    by_number.sort_by_key(|(n, _)| *n);
    for adr in chain(
        &file,
        adr_head,
        attributes,
        &[4],
        "attribute descriptor record",
    )? {
        let what = "attribute descriptor record";
        let name = file.name(adr, 68, what)?;
        let global = matches!(file.i32(adr, 28, what)?, 1 | 3);
        let (gr_head, gr_count) = (file.i64(adr, 20, what)?, file.i32(adr, 36, what)?);
        let (z_head, z_count) = (file.i64(adr, 48, what)?, file.i32(adr, 56, what)?);
        let mut entries = Vec::new();
        for aedr in chain(&file, gr_head, gr_count, &[5], "attribute entry")? {
            entries.push(entry(&file, aedr)?);
        }
        if global {
            entries.sort_by_key(|(n, _)| *n);
            cdf.globals
                .push((name, entries.into_iter().map(|(_, v)| v).collect()));
            continue;
        }
        for aedr in chain(&file, z_head, z_count, &[9], "attribute entry")? {
            let (number, values) = entry(&file, aedr)?;
            let Some((_, variable)) = by_number.iter_mut().find(|(n, _)| *n == number) else {
                return fail(format!(
                    "attribute `{name}` has an entry for zVariable {number}, which the file does not hold"
                ));
            };
            variable.attributes.push((name.clone(), values));
        }
    }
    cdf.variables = by_number.into_iter().map(|(_, v)| v).collect();
    Ok(cdf)
}

/// One attribute entry: its number (the entry's, or the variable's) and its values.
fn entry(file: &File, aedr: Record) -> Result<(i32, Values)> {
    let what = "attribute entry";
    let code = file.i32(aedr, 24, what)?;
    let data_type = DataType::from_code(code).ok_or_else(|| {
        CdfError(format!(
            "the attribute entry at byte {} has data type {code}, which is not read",
            aedr.at
        ))
    })?;
    let number = file.i32(aedr, 28, what)?;
    let num_elems = usize::try_from(file.i32(aedr, 32, what)?)
        .ok()
        .filter(|n| *n > 0)
        .ok_or_else(|| {
            CdfError(format!(
                "the attribute entry at byte {} has no elements",
                aedr.at
            ))
        })?;
    let len = num_elems.checked_mul(data_type.size()).ok_or_else(|| {
        CdfError(format!(
            "the attribute entry at byte {} is too large",
            aedr.at
        ))
    })?;
    let bytes = file.field(aedr, 56, len, what)?;
    let data = match data_type {
        DataType::Char => file.decode(bytes, data_type, num_elems),
        _ => file.decode(bytes, data_type, 1),
    };
    Ok((number, Values { data_type, data }))
}

/// One zVariable: its number and its contents.
fn variable(file: &File, vdr: Record, row_major: bool) -> Result<(i32, Variable)> {
    let what = "zVariable descriptor record";
    let name = file.name(vdr, 84, what)?;
    let refuse = |why: &str| fail(format!("zVariable `{name}`: {why}"));
    let code = file.i32(vdr, 20, what)?;
    let Some(data_type) = DataType::from_code(code) else {
        return refuse(&format!("its data type {code} is not read"));
    };
    let max_record = file.i32(vdr, 24, what)?;
    let vxr_head = file.i64(vdr, 28, what)?;
    let flags = file.i32(vdr, 44, what)?;
    let num_elems = usize::try_from(file.i32(vdr, 64, what)?)
        .ok()
        .filter(|n| *n > 0);
    let Some(num_elems) = num_elems else {
        return refuse("it gives no elements per value");
    };
    let number = file.i32(vdr, 68, what)?;
    let dim_count = usize::try_from(file.i32(vdr, 340, what)?)
        .ok()
        .filter(|n| *n <= 10);
    let Some(dim_count) = dim_count else {
        return refuse("it has a number of dimensions the format does not allow");
    };
    let mut dims = Vec::with_capacity(dim_count);
    for k in 0..dim_count {
        let size = file.i32(vdr, 344 + 4 * k, what)?;
        match usize::try_from(size) {
            Ok(size) if size > 0 => dims.push(size),
            _ => return refuse(&format!("dimension {k} has size {size}")),
        }
    }
    for k in 0..dim_count {
        if file.i32(vdr, 344 + 4 * (dim_count + k), what)? == 0 {
            return refuse("a dimension does not vary; only varying dimensions are read");
        }
    }
    if dims.len() > 1 && !row_major {
        return refuse("a column-major array of more than one dimension is not read");
    }
    let value_bytes = num_elems
        .checked_mul(data_type.size())
        .filter(|b| *b <= file.bytes.len());
    let Some(value_bytes) = value_bytes else {
        return refuse("one value is larger than the file");
    };
    let pad = if flags & 0b10 != 0 {
        let bytes = file.field(vdr, 344 + 8 * dim_count, value_bytes, what)?;
        let values = Values {
            data_type,
            data: file.decode(bytes, data_type, num_elems),
        };
        Some(values)
    } else {
        None
    };
    let per_record = dims.iter().try_fold(1usize, |a, d| a.checked_mul(*d));
    let record_bytes = per_record
        .and_then(|n| n.checked_mul(value_bytes))
        .filter(|b| *b <= file.bytes.len());
    let Some(record_bytes) = record_bytes else {
        return refuse("one record is larger than the file");
    };
    let records = usize::try_from(max_record.saturating_add(1)).unwrap_or(0);
    let total = records
        .checked_mul(record_bytes)
        .filter(|b| *b <= file.bytes.len());
    let Some(total) = total else {
        return refuse(&format!(
            "its {records} records would be larger than the file"
        ));
    };
    let mut data = vec![0u8; total];
    let mut filled = vec![false; records];
    if records > 0 {
        let mut seen = BTreeSet::new();
        index(
            file,
            vxr_head,
            record_bytes,
            &mut data,
            &mut filled,
            &mut seen,
            0,
        )
        .map_err(|CdfError(e)| CdfError(format!("zVariable `{name}`: {e}")))?;
    }
    if let Some(missing) = filled.iter().position(|f| !f) {
        return refuse(&format!(
            "record {missing} of {records} was never written (sparse or virtual records are not read)"
        ));
    }
    let values = Values {
        data_type,
        data: file.decode(&data, data_type, num_elems),
    };
    Ok((
        number,
        Variable {
            name,
            dims,
            record_varying: flags & 1 == 1,
            values,
            pad,
            attributes: Vec::new(),
        },
    ))
}

/// Copies the records the index chain from `head` points to into `data`.
fn index(
    file: &File,
    head: i64,
    record_bytes: usize,
    data: &mut [u8],
    filled: &mut [bool],
    seen: &mut BTreeSet<i64>,
    depth: usize,
) -> Result<()> {
    if depth > MAX_INDEX_DEPTH {
        return fail("its index records nest deeper than any writer makes them");
    }
    let what = "variable index record";
    let mut next = head;
    while next != 0 {
        if !seen.insert(next) {
            return fail("its index records loop: the file is damaged");
        }
        let (vxr, _) = file.record(next, &[6], what)?;
        next = file.i64(vxr, 12, what)?;
        let entries = usize::try_from(file.i32(vxr, 20, what)?).unwrap_or(0);
        let used = usize::try_from(file.i32(vxr, 24, what)?).unwrap_or(0);
        if used > entries {
            return fail("an index record uses more entries than it has");
        }
        for k in 0..used {
            let first = file.i32(vxr, 28 + 4 * k, what)?;
            let last = file.i32(vxr, 28 + 4 * (entries + k), what)?;
            let offset = file.i64(vxr, 28 + 8 * entries + 8 * k, what)?;
            let (Ok(first), Ok(last)) = (usize::try_from(first), usize::try_from(last)) else {
                return fail("an index entry names a negative record");
            };
            if first > last || last >= filled.len() {
                return fail(format!(
                    "an index entry names records {first} to {last} of {}",
                    filled.len()
                ));
            }
            let (record, record_type) =
                file.record(offset, &[6, 7, 13], "variable value record")?;
            match record_type {
                6 => index(file, offset, record_bytes, data, filled, seen, depth + 1)?,
                13 => {
                    return fail("its records are compressed, and compressed records are not read");
                }
                _ => {
                    let count = last - first + 1;
                    let bytes =
                        file.field(record, 12, count * record_bytes, "variable value record")?;
                    data[first * record_bytes..(last + 1) * record_bytes].copy_from_slice(bytes);
                    filled[first..=last].iter_mut().for_each(|f| *f = true);
                }
            }
        }
    }
    Ok(())
}
