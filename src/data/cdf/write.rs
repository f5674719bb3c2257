//! Writing a [`Cdf`]: the magic numbers, the CDF and global descriptor records, one attribute
//! descriptor record per attribute with its entries, and per zVariable its descriptor, one
//! index record and one value record of all its records. Record fields are big-endian, as the
//! format fixes; values are in the IBMPC encoding (little-endian IEEE), the one every reader
//! on current machines takes without conversion.

use std::io::{Error, ErrorKind, Write};

use super::model::{Cdf, Data, DataType, MAGIC, Values, Variable};

/// IBMPC encoding: little-endian IEEE.
const ENCODING_IBMPC: i32 = 6;
/// The CDF distribution whose format is written: 3.9.0.
const VERSION: (i32, i32, i32) = (3, 9, 0);
/// The last entry of the leap-second table TT2000 values are computed with (YYYYMMDD).
pub(super) const LEAP_SECONDS_LAST_UPDATED: i32 = 20_170_101;
/// Name fields of attributes and variables are this long.
const NAME_BYTES: usize = 256;

/// Writes `cdf` to `out` as one uncompressed single-file CDF, row-major; stored values
/// ([`Data::Stored`]) are copied from their files.
pub fn write_cdf(cdf: &Cdf, out: &mut (impl Write + ?Sized)) -> std::io::Result<()> {
    let file = to_file(cdf)?;
    let mut from = 0;
    for hole in &file.holes {
        out.write_all(&file.bytes[from..hole.at])?;
        let mut stored = std::fs::File::open(&hole.path)?;
        let copied = std::io::copy(&mut stored, out)?;
        if copied != hole.bytes as u64 {
            return Err(invalid(format!(
                "{} holds {copied} bytes of values, not the {} its variable declares",
                hole.path.display(),
                hole.bytes
            )));
        }
        from = hole.at;
    }
    out.write_all(&file.bytes[from..])
}

fn invalid(message: String) -> Error {
    Error::new(ErrorKind::InvalidInput, message)
}

/// A growing file with offsets to patch: its records in memory, stored values as holes to
/// fill from their files as it is written.
struct File {
    bytes: Vec<u8>,
    holes: Vec<Hole>,
}

/// Stored values, `bytes` long, that come at index `at` of [`File::bytes`].
struct Hole {
    at: usize,
    bytes: usize,
    path: std::path::PathBuf,
}

impl File {
    fn at(&self) -> i64 {
        (self.bytes.len() + self.holes.iter().map(|h| h.bytes).sum::<usize>()) as i64
    }
    /// The index in [`Self::bytes`] of the file offset `at`, which lies in no hole.
    fn index(&self, at: i64) -> usize {
        let at = at as usize;
        let mut before = 0;
        for hole in &self.holes {
            if hole.at + before < at {
                before += hole.bytes;
            } else {
                break;
            }
        }
        at - before
    }
    fn i32(&mut self, v: i32) {
        self.bytes.extend_from_slice(&v.to_be_bytes());
    }
    fn i64(&mut self, v: i64) {
        self.bytes.extend_from_slice(&v.to_be_bytes());
    }
    fn patch_i64(&mut self, at: i64, v: i64) {
        let at = self.index(at);
        self.bytes[at..at + 8].copy_from_slice(&v.to_be_bytes());
    }
    fn name(&mut self, name: &str) -> std::io::Result<()> {
        if name.is_empty() || name.len() >= NAME_BYTES || name.contains('\0') {
            return Err(invalid(format!(
                "the CDF name {name:?} must have 1 to {} bytes and no NUL",
                NAME_BYTES - 1
            )));
        }
        let mut field = [0u8; NAME_BYTES];
        field[..name.len()].copy_from_slice(name.as_bytes());
        self.bytes.extend_from_slice(&field);
        Ok(())
    }
    /// Starts a record of `record_type`: its size is patched by [`Self::end`].
    fn begin(&mut self, record_type: i32) -> i64 {
        let start = self.at();
        self.i64(0);
        self.i32(record_type);
        start
    }
    fn end(&mut self, start: i64) {
        let size = self.at() - start;
        self.patch_i64(start, size);
    }
}

/// Appends `values` in the IBMPC encoding, each string `num_elems` bytes (NUL-padded).
fn encode(values: &Values, num_elems: usize, out: &mut Vec<u8>) -> std::io::Result<()> {
    match (&values.data, values.data_type) {
        (Data::Float(v), DataType::Real4) => {
            v.iter()
                .for_each(|x| out.extend_from_slice(&(*x as f32).to_le_bytes()));
        }
        (Data::Float(v), DataType::Real8 | DataType::Epoch) => {
            v.iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
        }
        (Data::Integer(v), t) if !t.is_float() && t != DataType::Char => {
            for x in v {
                let fits = |lo: i64, hi: i64| {
                    (lo..=hi)
                        .contains(x)
                        .then_some(())
                        .ok_or_else(|| invalid(format!("{x} does not fit a {t:?}")))
                };
                match t {
                    DataType::Int1 => fits(i8::MIN.into(), i8::MAX.into())
                        .map(|()| out.extend_from_slice(&(*x as i8).to_le_bytes()))?,
                    DataType::Int2 => fits(i16::MIN.into(), i16::MAX.into())
                        .map(|()| out.extend_from_slice(&(*x as i16).to_le_bytes()))?,
                    DataType::Int4 => fits(i32::MIN.into(), i32::MAX.into())
                        .map(|()| out.extend_from_slice(&(*x as i32).to_le_bytes()))?,
                    DataType::Uint1 => fits(0, u8::MAX.into()).map(|()| out.push(*x as u8))?,
                    DataType::Uint2 => fits(0, u16::MAX.into())
                        .map(|()| out.extend_from_slice(&(*x as u16).to_le_bytes()))?,
                    DataType::Uint4 => fits(0, u32::MAX.into())
                        .map(|()| out.extend_from_slice(&(*x as u32).to_le_bytes()))?,
                    _ => out.extend_from_slice(&x.to_le_bytes()),
                }
            }
        }
        (Data::Text(v), DataType::Char) => {
            for s in v {
                if s.len() > num_elems {
                    return Err(invalid(format!("{s:?} is longer than {num_elems} bytes")));
                }
                out.extend_from_slice(s.as_bytes());
                out.resize(out.len() + num_elems - s.len(), 0);
            }
        }
        (Data::Stored { .. }, _) => {
            return Err(invalid(
                "stored values are a variable's records, not an attribute's".into(),
            ));
        }
        (_, t) => {
            return Err(invalid(format!("values of the wrong kind for a CDF {t:?}")));
        }
    }
    Ok(())
}

fn count(n: usize, what: &str) -> std::io::Result<i32> {
    i32::try_from(n).map_err(|_| invalid(format!("{n} {what} are more than a CDF holds")))
}

/// One attribute entry (AgrEDR or AzEDR): `num` the entry's number or the variable's.
fn entry(
    file: &mut File,
    record_type: i32,
    attribute: i32,
    num: i32,
    values: &Values,
) -> std::io::Result<i64> {
    let num_elems = match &values.data {
        Data::Text(v) if v.len() == 1 => v[0].len().max(1),
        Data::Text(_) => {
            return Err(invalid(
                "an attribute entry holds one string; give several entries".into(),
            ));
        }
        data => data.len(),
    };
    if num_elems == 0 {
        return Err(invalid(
            "an attribute entry holds at least one value".into(),
        ));
    }
    let start = file.begin(record_type);
    file.i64(0); // AEDRnext
    file.i32(attribute);
    file.i32(values.data_type.code());
    file.i32(num);
    file.i32(count(num_elems, "elements")?);
    file.i32(i32::from(values.data_type == DataType::Char)); // NumStrings
    file.i32(0);
    file.i32(0);
    file.i32(-1);
    file.i32(-1);
    encode(values, num_elems, &mut file.bytes)?;
    file.end(start);
    Ok(start)
}

/// An attribute entry to write: its number and its values.
type Entry<'a> = (i32, &'a Values);

/// Chains `records` by their next-record field, at `next_at` bytes into each.
fn chain(file: &mut File, records: &[i64], next_at: i64) {
    for pair in records.windows(2) {
        file.patch_i64(pair[0] + next_at, pair[1]);
    }
}

fn to_file(cdf: &Cdf) -> std::io::Result<File> {
    let mut file = File {
        bytes: MAGIC.to_vec(),
        holes: Vec::new(),
    };
    // CDF descriptor record.
    let cdr = file.begin(1);
    let gdr_field = file.at();
    file.i64(0);
    file.i32(VERSION.0);
    file.i32(VERSION.1);
    file.i32(ENCODING_IBMPC);
    file.i32(0b11); // row majority, single file
    file.i32(0);
    file.i32(0);
    file.i32(VERSION.2);
    file.i32(-1);
    file.i32(-1);
    let mut copyright = [0u8; 256];
    let notice = b"\nCommon Data Format (CDF)\nwritten by fluxcamp from the CDF Internal Format Description\n";
    copyright[..notice.len()].copy_from_slice(notice);
    file.bytes.extend_from_slice(&copyright);
    file.end(cdr);

    // Global descriptor record, its heads patched below.
    let gdr = file.begin(2);
    file.patch_i64(gdr_field, gdr);
    let (zvdr_head, adr_head, eof) = (gdr + 20, gdr + 28, gdr + 36);
    file.i64(0); // rVDRhead
    file.i64(0); // zVDRhead
    file.i64(0); // ADRhead
    file.i64(0); // eof
    file.i32(0); // NrVars
    let variable_attributes = variable_attribute_names(&cdf.variables);
    file.i32(count(
        cdf.globals.len() + variable_attributes.len(),
        "attributes",
    )?);
    file.i32(-1); // rMaxRec
    file.i32(0); // rNumDims
    file.i32(count(cdf.variables.len(), "variables")?);
    file.i64(0); // UIRhead
    file.i32(0);
    file.i32(LEAP_SECONDS_LAST_UPDATED);
    file.i32(-1);
    file.end(gdr);

    // Attributes: the global ones, then every variable-scoped one.
    let mut adrs = Vec::new();
    let attributes = cdf
        .globals
        .iter()
        .map(|(name, entries)| (name.as_str(), Some(entries.as_slice())))
        .chain(variable_attributes.iter().map(|name| (name.as_str(), None)));
    for (number, (name, global_entries)) in attributes.enumerate() {
        let number = count(number, "attributes")?;
        let adr = file.begin(4);
        adrs.push(adr);
        file.i64(0); // ADRnext
        file.i64(0); // AgrEDRhead
        file.i32(if global_entries.is_some() { 1 } else { 2 });
        file.i32(number);
        let (gr, z): (Vec<Entry>, Vec<Entry>) = match global_entries {
            Some(entries) => (
                entries
                    .iter()
                    .enumerate()
                    .map(|(k, v)| Ok((count(k, "entries")?, v)))
                    .collect::<std::io::Result<_>>()?,
                vec![],
            ),
            None => (
                vec![],
                cdf.variables
                    .iter()
                    .enumerate()
                    .filter_map(|(k, v)| v.attribute(name).map(|a| (k, a)))
                    .map(|(k, v)| Ok((count(k, "variables")?, v)))
                    .collect::<std::io::Result<_>>()?,
            ),
        };
        let max = |entries: &[Entry]| entries.iter().map(|(k, _)| *k).max().unwrap_or(-1);
        file.i32(count(gr.len(), "entries")?);
        file.i32(max(&gr));
        file.i32(0);
        file.i64(0); // AzEDRhead
        file.i32(count(z.len(), "entries")?);
        file.i32(max(&z));
        file.i32(-1);
        file.name(name)?;
        file.end(adr);
        for (entries, head, record_type) in [(&gr, adr + 20, 5), (&z, adr + 48, 9)] {
            let written = entries
                .iter()
                .map(|(k, v)| entry(&mut file, record_type, number, *k, v))
                .collect::<std::io::Result<Vec<i64>>>()?;
            if let Some(first) = written.first() {
                file.patch_i64(head, *first);
            }
            chain(&mut file, &written, 12);
        }
    }
    if let Some(first) = adrs.first() {
        file.patch_i64(adr_head, *first);
    }
    chain(&mut file, &adrs, 12);

    // zVariables, each followed by its index and value records.
    let mut vdrs = Vec::new();
    for (number, variable) in cdf.variables.iter().enumerate() {
        vdrs.push(variable_records(
            &mut file,
            variable,
            count(number, "variables")?,
        )?);
    }
    if let Some(first) = vdrs.first() {
        file.patch_i64(zvdr_head, *first);
    }
    chain(&mut file, &vdrs, 12);
    let end = file.at();
    file.patch_i64(eof, end);
    Ok(file)
}

/// The names of the variable-scoped attributes, in order of first use.
fn variable_attribute_names(variables: &[Variable]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (name, _) in variables.iter().flat_map(|v| &v.attributes) {
        if !names.contains(name) {
            names.push(name.clone());
        }
    }
    names
}

/// One zVariable's descriptor, index and value records; returns the descriptor's offset.
fn variable_records(file: &mut File, variable: &Variable, number: i32) -> std::io::Result<i64> {
    let values = &variable.values;
    let per_record = variable.values_per_record();
    if !values.data.len().is_multiple_of(per_record) {
        return Err(invalid(format!(
            "variable `{}` holds {} values, not a whole number of records of {per_record}",
            variable.name,
            values.data.len()
        )));
    }
    let records = values.data.len() / per_record;
    if !variable.record_varying && records > 1 {
        return Err(invalid(format!(
            "variable `{}` does not vary by record but holds {records} records",
            variable.name
        )));
    }
    let num_elems = match &variable.pad {
        Some(pad) => values.num_elems().max(pad.num_elems()),
        None => values.num_elems(),
    };
    let vdr = file.begin(8);
    file.i64(0); // VDRnext
    file.i32(values.data_type.code());
    file.i32(count(records, "records")? - 1); // MaxRec
    let vxr_head = file.at();
    file.i64(0);
    file.i64(0);
    let pad_flag = if variable.pad.is_some() { 0b10 } else { 0 };
    file.i32(i32::from(variable.record_varying) | pad_flag);
    file.i32(0); // sRecords: none
    file.i32(0);
    file.i32(-1);
    file.i32(-1);
    file.i32(count(num_elems, "elements")?);
    file.i32(number);
    file.i64(-1); // CPRorSPRoffset: neither
    file.i32(0); // BlockingFactor
    file.name(&variable.name)?;
    file.i32(count(variable.dims.len(), "dimensions")?);
    for d in &variable.dims {
        file.i32(count(*d, "values per dimension")?);
    }
    for _ in &variable.dims {
        file.i32(-1); // every dimension varies
    }
    if let Some(pad) = &variable.pad {
        if pad.data_type != values.data_type || pad.data.len() != 1 {
            return Err(invalid(format!(
                "the pad value of `{}` is one value of its type",
                variable.name
            )));
        }
        // A pad value fills one value of the variable (all its elements).
        encode(pad, num_elems, &mut file.bytes)?;
    }
    file.end(vdr);
    if records > 0 {
        let vxr = file.begin(6);
        file.i64(0); // VXRnext
        file.i32(1); // Nentries
        file.i32(1); // NusedEntries
        file.i32(0); // First
        file.i32(count(records, "records")? - 1); // Last
        let vvr_field = file.at();
        file.i64(0);
        file.end(vxr);
        let vvr = file.begin(7);
        match &values.data {
            Data::Stored { values: n, path } => {
                let bytes = n * values.data_type.size() * num_elems;
                file.holes.push(Hole {
                    at: file.bytes.len(),
                    bytes,
                    path: path.clone(),
                });
            }
            _ => encode(values, num_elems, &mut file.bytes)?,
        }
        file.end(vvr);
        file.patch_i64(vvr_field, vvr);
        file.patch_i64(vxr_head, vxr);
        file.patch_i64(vxr_head + 8, vxr);
    }
    Ok(vdr)
}
