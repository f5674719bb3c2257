//! The columns of a measurement file as the writers see them: each sensor's under its names
//! and conversion, then housekeeping, and the CSV written from them.

use std::io::Write;

use super::format::{Measurement, SensorColumns};

/// How one sensor's samples are written: under which column names, at which conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorOutput {
    /// Its raw and temperature columns.
    pub columns: SensorColumns,
    /// Engineering nT per count of each raw axis.
    pub conversion_nt_per_count: [f64; 3],
}

impl SensorOutput {
    /// The format's own columns at one conversion.
    pub fn plain(conversion_nt_per_count: f64) -> Self {
        SensorOutput {
            columns: SensorColumns::default(),
            conversion_nt_per_count: [conversion_nt_per_count; 3],
        }
    }
}

/// The columns of a measurement file, in file order: what the CSV and the CDF writers write.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// `# key: value` metadata, in order.
    pub metadata: Vec<(String, String)>,
    /// Each column's name and values.
    pub columns: Vec<(String, Column)>,
}

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers.
    Float(Vec<f64>),
    /// Whole numbers (`position`).
    Integer(Vec<i64>),
}

impl Column {
    fn text(&self, i: usize) -> String {
        match self {
            Column::Float(v) => v[i].to_string(),
            Column::Integer(v) => v[i].to_string(),
        }
    }
}

/// The table of a measurement of an instrument with several sensors: `measurement`'s samples
/// as the first sensor's (written as `first` says), and each other sensor's raw output and
/// temperature beside them under its own columns (a temperature column another sensor already
/// writes is written once), then each `housekeeping` column (`t_elec`) with its values.
pub fn measurement_table(
    measurement: &Measurement,
    first: &SensorOutput,
    others: &[(SensorOutput, &crate::engine::Samples)],
    housekeeping: &[(String, Vec<f64>)],
) -> Result<Table, std::io::Error> {
    let samples = &measurement.samples;
    if let Some((other, _)) = others.iter().find(|(_, o)| o.len() != samples.len()) {
        return Err(std::io::Error::other(format!(
            "sensor columns {} hold another number of samples than the file",
            other.columns.raw.join(", ")
        )));
    }
    let mut columns: Vec<(String, Column)> = Vec::new();
    let float = |name: &str, values: Vec<f64>| (name.to_owned(), Column::Float(values));
    let axis = |v: &[nalgebra::Vector3<f64>], a: usize, conversion: f64| {
        v.iter().map(|x| x[a] / conversion).collect::<Vec<f64>>()
    };
    columns.push(float("t", samples.t_s.clone()));
    for (a, name) in ["fld_x", "fld_y", "fld_z"].iter().enumerate() {
        columns.push(float(name, axis(&samples.field_nt, a, 1.0)));
    }
    let raw_columns = |columns: &mut Vec<(String, Column)>, output: &SensorOutput, raw| {
        for (a, name) in output.columns.raw.iter().enumerate() {
            columns.push(float(name, axis(raw, a, output.conversion_nt_per_count[a])));
        }
    };
    raw_columns(&mut columns, first, &samples.raw_ent);
    columns.push(float(
        &first.columns.temperature,
        samples.t_sensor_c.clone(),
    ));
    columns.push(float("t_coil", samples.t_coil_c.clone()));
    if let Some(p) = &samples.position {
        columns.push(("position".to_owned(), Column::Integer(p.clone())));
    }
    if let Some(f) = &samples.freq_hz {
        columns.push(float("freq_hz", f.clone()));
    }
    // Each other sensor's raw columns, and its temperature where no column before holds it.
    for (other, seen) in others {
        raw_columns(&mut columns, other, &seen.raw_ent);
        if !columns.iter().any(|(n, _)| *n == other.columns.temperature) {
            columns.push(float(&other.columns.temperature, seen.t_sensor_c.clone()));
        }
    }
    for (column, values) in housekeeping {
        if columns.iter().any(|(n, _)| n == column) || values.len() != samples.len() {
            return Err(std::io::Error::other(format!(
                "housekeeping column {column} is another column's name, or holds another number of samples than the file"
            )));
        }
        columns.push(float(column, values.clone()));
    }
    Ok(Table {
        metadata: measurement.metadata.clone(),
        columns,
    })
}

/// [`measurement_table`] written in the measurement-file format (CSV).
pub fn write_measurement_of_sensors(
    measurement: &Measurement,
    first: &SensorOutput,
    others: &[(SensorOutput, &crate::engine::Samples)],
    housekeeping: &[(String, Vec<f64>)],
    output: impl Write,
) -> Result<(), std::io::Error> {
    write_table(
        &measurement_table(measurement, first, others, housekeeping)?,
        output,
    )
}

/// `table` as a measurement file (CSV).
pub fn write_table(table: &Table, output: impl Write) -> Result<(), std::io::Error> {
    let mut output = output;
    for (key, value) in &table.metadata {
        writeln!(output, "# {key}: {value}")?;
    }
    let mut csv = csv::Writer::from_writer(output);
    csv.write_record(table.columns.iter().map(|(n, _)| n))?;
    let rows = table.columns.first().map_or(0, |(_, c)| match c {
        Column::Float(v) => v.len(),
        Column::Integer(v) => v.len(),
    });
    let mut row: Vec<String> = Vec::with_capacity(table.columns.len());
    for i in 0..rows {
        row.clear();
        row.extend(table.columns.iter().map(|(_, c)| c.text(i)));
        csv.write_record(&row)?;
    }
    csv.flush()
}
