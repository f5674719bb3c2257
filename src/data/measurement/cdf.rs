//! Measurement files as CDF: the same columns as the CSV format, one record-varying scalar
//! zVariable each, named as the column, and the `# key: value` metadata as global attributes.
//! A CDF file is held to the same rules as a CSV file: every required column once, every value
//! finite and possible, `t` strictly increasing, positions whole and declared.

use super::format::Measurement;
use super::format::{
    OPTIONAL_COLUMNS, REQUIRED_COLUMNS, ReadError, ReadOptions, impossible, push_sample,
};
use super::table::{Column, Table};
use crate::data::cdf::{self, Cdf, Data, DataType, Values, Variable};
use crate::engine::Samples;

/// The unit of each column the format knows, for the CDF's `UNITS` attribute.
fn unit(column: &str) -> Option<&'static str> {
    Some(match column {
        "t" => "s",
        "fld_x" | "fld_y" | "fld_z" => "nT",
        "raw_x" | "raw_y" | "raw_z" => "counts",
        "t_sensor" | "t_coil" => "degC",
        "freq_hz" => "Hz",
        _ => return None,
    })
}

/// `table` as a CDF measurement file.
pub fn write_table_cdf(table: &Table, output: &mut impl std::io::Write) -> std::io::Result<()> {
    let variables = table
        .columns
        .iter()
        .map(|(name, column)| {
            let values = match column {
                Column::Float(v) => Values::real8(v.clone()),
                Column::Integer(v) => Values::integers(DataType::Int8, v.clone()),
            };
            let mut attributes = vec![("FIELDNAM".to_owned(), Values::text(name.clone()))];
            if let Some(u) = unit(name) {
                attributes.push(("UNITS".to_owned(), Values::text(u)));
            }
            Variable {
                name: name.clone(),
                dims: vec![],
                record_varying: true,
                values,
                pad: None,
                attributes,
            }
        })
        .collect();
    let globals = table
        .metadata
        .iter()
        .map(|(k, v)| (k.clone(), vec![Values::text(v.clone())]))
        .collect();
    cdf::write_cdf(&Cdf { globals, variables }, output)
}

fn refuse(name: &str, message: impl Into<String>) -> ReadError {
    ReadError::Cdf {
        file: name.to_owned(),
        message: message.into(),
    }
}

/// The measurement in the CDF `bytes` (named `name` in messages), read with `options`.
pub fn read_cdf_measurement(
    bytes: &[u8],
    name: &str,
    options: &ReadOptions,
) -> Result<Measurement, ReadError> {
    let file = cdf::read_cdf(bytes).map_err(|e| refuse(name, e.0))?;
    let metadata = file
        .globals
        .iter()
        .filter_map(|(key, entries)| {
            let text: Vec<&str> = entries.iter().filter_map(|e| e.data.as_text()).collect();
            (!text.is_empty()).then(|| (key.clone(), text.join("\n")))
        })
        .collect();
    let column = |column: &str| -> Result<Option<Vec<f64>>, ReadError> {
        let Some(variable) = file.variable(column) else {
            return Ok(None);
        };
        if !variable.dims.is_empty() || !variable.record_varying {
            return Err(refuse(
                name,
                format!(
                    "variable `{column}` must be one number per record (a record-varying scalar)"
                ),
            ));
        }
        match &variable.values.data {
            Data::Text(_) => Err(refuse(
                name,
                format!("variable `{column}` holds characters, not numbers"),
            )),
            data if variable.values.data_type == DataType::Tt2000 => Err(refuse(
                name,
                format!(
                    "variable `{column}` is a TT2000 time; `t` is seconds since the file's start ({} records)",
                    data.len()
                ),
            )),
            data => Ok(data.as_f64()),
        }
    };
    let names: Vec<&str> = (0..REQUIRED_COLUMNS.len())
        .map(|k| options.column_name(k))
        .collect();
    let mut required: Vec<Vec<f64>> = Vec::with_capacity(names.len());
    for column_name in &names {
        required.push(column(column_name)?.ok_or_else(|| {
            refuse(
                name,
                format!(
                    "required variable `{column_name}` is missing; a measurement file has the columns {}",
                    names.join(", ")
                ),
            )
        })?);
    }
    let position = column(OPTIONAL_COLUMNS[0])?;
    let freq_hz = column(OPTIONAL_COLUMNS[1])?;
    let rows = required[0].len();
    if rows == 0 {
        return Err(refuse(name, "the file holds no records"));
    }
    for (values, column_name) in required
        .iter()
        .chain(position.iter())
        .chain(freq_hz.iter())
        .zip(names.iter().chain(OPTIONAL_COLUMNS.iter()))
    {
        if values.len() != rows {
            return Err(refuse(
                name,
                format!(
                    "variable `{column_name}` holds {} records, `t` {rows}: every column holds one value per sample",
                    values.len()
                ),
            ));
        }
    }
    let conversion = options.conversion_nt_per_count;
    let check = |k: usize, column_name: &str, value: f64| -> Result<f64, ReadError> {
        // The format's own column names decide the bounds, whatever the file calls them; raw
        // values are judged in enT.
        let index = names.iter().position(|n| *n == column_name);
        let format_name = index.map_or(column_name, |i| REQUIRED_COLUMNS[i]);
        let judged = match index {
            Some(i @ 4..=6) => value * conversion[i - 4],
            _ => value,
        };
        if !value.is_finite() {
            return Err(refuse(
                name,
                format!(
                    "record {k} of `{column_name}` is {value}: every value must be a finite number"
                ),
            ));
        }
        if let Some(why) = impossible(format_name, judged) {
            return Err(refuse(
                name,
                format!("record {k} of `{column_name}` is {value}: {why}"),
            ));
        }
        Ok(value)
    };
    let mut samples = Samples {
        position: position.as_ref().map(|_| Vec::with_capacity(rows)),
        freq_hz: freq_hz.as_ref().map(|_| Vec::with_capacity(rows)),
        ..Samples::default()
    };
    let mut previous_t = f64::NEG_INFINITY;
    for k in 0..rows {
        let mut v = [0.0; 9];
        for (slot, (values, column_name)) in v.iter_mut().zip(required.iter().zip(&names)) {
            *slot = check(k, column_name, values[k])?;
        }
        let t = v[0];
        if t <= previous_t {
            return Err(refuse(
                name,
                format!(
                    "record {k} of `t`: time {t} s does not increase (the previous sample is at {previous_t} s)"
                ),
            ));
        }
        previous_t = t;
        if let (Some(values), Some(out)) = (&position, samples.position.as_mut()) {
            let p = check(k, "position", values[k])?;
            if p.fract() != 0.0 || p.abs() > 9.0e15 {
                return Err(refuse(
                    name,
                    format!("record {k} of `position` is {p}, not a whole number"),
                ));
            }
            let id = p as i64;
            if let Some(declared) = options.declared_positions
                && !declared.contains(&id)
            {
                let known: Vec<String> = declared.iter().map(i64::to_string).collect();
                return Err(refuse(
                    name,
                    format!(
                        "record {k} of `position`: position {id} is not declared in the campaign (it declares {})",
                        known.join(", ")
                    ),
                ));
            }
            out.push(id);
        }
        if let (Some(values), Some(out)) = (&freq_hz, samples.freq_hz.as_mut()) {
            out.push(check(k, "freq_hz", values[k])?);
        }
        push_sample(&mut samples, v, conversion);
    }
    let used: Vec<&str> = names.iter().copied().chain(OPTIONAL_COLUMNS).collect();
    Ok(Measurement {
        metadata,
        ignored_columns: file
            .variables
            .iter()
            .filter(|v| !used.contains(&v.name.as_str()))
            .map(|v| v.name.clone())
            .collect(),
        samples,
    })
}
