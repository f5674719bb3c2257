//! Measurement files, version 1 (`docs/measurement-format.md`): one CSV file per recorded
//! measurement, columns matched by name, leading `#` comment lines with optional
//! `# key: value` metadata.

mod stream;

pub use stream::MeasurementStream;

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

pub mod format;
pub use format::{
    FileLocation, Measurement, OPTIONAL_COLUMNS, REQUIRED_COLUMNS, ReadError, ReadOptions,
    SensorColumns,
};

/// Reads the measurement file at `path`.
pub fn read_measurement_file(path: &Path) -> Result<Measurement, ReadError> {
    read_measurement_file_with(path, &ReadOptions::default())
}

/// Reads the measurement file at `path` with `options`.
pub fn read_measurement_file_with(
    path: &Path,
    options: &ReadOptions,
) -> Result<Measurement, ReadError> {
    let name = path.display().to_string();
    let file = File::open(path).map_err(|source| ReadError::Io {
        file: name.clone(),
        source,
    })?;
    read_measurement_with(file, &name, options)
}

/// Reads one measurement from `input`, a stream in the measurement-file format; `name` is
/// used in error messages.
pub fn read_measurement(input: impl Read, name: &str) -> Result<Measurement, ReadError> {
    read_measurement_with(input, name, &ReadOptions::default())
}

/// [`read_measurement`] with the campaign's knowledge of what the file may contain.
pub fn read_measurement_with(
    input: impl Read,
    name: &str,
    options: &ReadOptions,
) -> Result<Measurement, ReadError> {
    let mut stream = MeasurementStream::open(input, name, options)?;
    let mut samples = stream.empty_samples();
    while stream.read_chunk(&mut samples)? > 0 {}
    Ok(Measurement {
        metadata: stream.metadata().to_vec(),
        ignored_columns: stream.ignored_columns(),
        samples,
    })
}

/// Writes `measurement` in the measurement-file format. Numbers are written in their shortest
/// form that reads back to the same bits, so a write and a read give identical samples.
pub fn write_measurement(
    measurement: &Measurement,
    output: impl Write,
) -> Result<(), std::io::Error> {
    write_measurement_with(measurement, 1.0, output)
}

/// [`write_measurement`] for a recorder whose counts are `conversion_nt_per_count`
/// engineering nT each: the raw columns hold `B^r / conversion`.
pub fn write_measurement_with(
    measurement: &Measurement,
    conversion_nt_per_count: f64,
    output: impl Write,
) -> Result<(), std::io::Error> {
    write_measurement_of_sensors(
        measurement,
        &SensorOutput::plain(conversion_nt_per_count),
        &[],
        &[],
        output,
    )
}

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

/// A measurement of an instrument with several sensors: `measurement`'s samples as the first
/// sensor's (written as `first` says), and each other sensor's raw output and temperature
/// beside them under its own columns (a temperature column another sensor already writes is
/// written once), then each `housekeeping` column (`t_elec`) with its values.
pub fn write_measurement_of_sensors(
    measurement: &Measurement,
    first: &SensorOutput,
    others: &[(SensorOutput, &crate::engine::Samples)],
    housekeeping: &[(String, Vec<f64>)],
    output: impl Write,
) -> Result<(), std::io::Error> {
    let mut output = output;
    for (key, value) in &measurement.metadata {
        writeln!(output, "# {key}: {value}")?;
    }
    let samples = &measurement.samples;
    let mut header: Vec<&str> = vec!["t", "fld_x", "fld_y", "fld_z"];
    header.extend(first.columns.raw.iter().map(String::as_str));
    header.push(&first.columns.temperature);
    header.push("t_coil");
    if samples.position.is_some() {
        header.push("position");
    }
    if samples.freq_hz.is_some() {
        header.push("freq_hz");
    }
    if let Some((other, _)) = others.iter().find(|(_, o)| o.len() != samples.len()) {
        return Err(std::io::Error::other(format!(
            "sensor columns {} hold another number of samples than the file",
            other.columns.raw.join(", ")
        )));
    }
    // Each other sensor's raw columns, and its temperature where no column before holds it.
    let mut own_temperature = Vec::with_capacity(others.len());
    for (other, _) in others {
        header.extend(other.columns.raw.iter().map(String::as_str));
        let new = !header.contains(&other.columns.temperature.as_str());
        if new {
            header.push(&other.columns.temperature);
        }
        own_temperature.push(new);
    }
    for (column, values) in housekeeping {
        if header.contains(&column.as_str()) || values.len() != samples.len() {
            return Err(std::io::Error::other(format!(
                "housekeeping column {column} is another column's name, or holds another number of samples than the file"
            )));
        }
        header.push(column);
    }
    let mut csv = csv::Writer::from_writer(output);
    csv.write_record(&header)?;
    let mut row: Vec<String> = Vec::with_capacity(header.len());
    for i in 0..samples.len() {
        row.clear();
        row.push(samples.t_s[i].to_string());
        row.extend(samples.field_nt[i].iter().map(f64::to_string));
        let counts = |raw: nalgebra::Vector3<f64>, conversion: [f64; 3]| {
            [0, 1, 2].map(|a| (raw[a] / conversion[a]).to_string())
        };
        row.extend(counts(samples.raw_ent[i], first.conversion_nt_per_count));
        row.push(samples.t_sensor_c[i].to_string());
        row.push(samples.t_coil_c[i].to_string());
        if let Some(p) = &samples.position {
            row.push(p[i].to_string());
        }
        if let Some(f) = &samples.freq_hz {
            row.push(f[i].to_string());
        }
        for ((other, seen), own) in others.iter().zip(&own_temperature) {
            row.extend(counts(seen.raw_ent[i], other.conversion_nt_per_count));
            if *own {
                row.push(seen.t_sensor_c[i].to_string());
            }
        }
        row.extend(housekeeping.iter().map(|(_, values)| values[i].to_string()));
        csv.write_record(&row)?;
    }
    csv.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use std::collections::BTreeSet;

    const EXAMPLE: &str = "# recorder: MRode CDRS\n# program: LIN11000XYZ.MAG\n\
t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,position,freq_hz\n\
0.0,0.0,0.0,0.0,21.112,11.402,-4.871,16.61,18.02,1,0\n\
0.1,0.0,0.0,0.0,21.058,11.371,-4.833,16.61,18.02,1,0\n";

    fn read(text: &str) -> Result<Measurement, ReadError> {
        read_measurement(text.as_bytes(), "test.csv")
    }

    fn location(text: &str) -> (u64, Option<usize>, String) {
        let err = read(text).unwrap_err();
        let loc = err.location().expect("a format error").clone();
        (loc.line, loc.column.map(|c| c.0), err.to_string())
    }

    #[test]
    fn the_example_of_the_format_reads() {
        let m = read(EXAMPLE).unwrap();
        assert_eq!(
            m.metadata[0],
            ("recorder".to_string(), "MRode CDRS".to_string())
        );
        assert_eq!(m.samples.len(), 2);
        assert_eq!(m.samples.raw_ent[1], Vector3::new(21.058, 11.371, -4.833));
        assert_eq!(m.samples.position, Some(vec![1, 1]));
    }

    #[test]
    fn impossible_values_are_format_errors_at_their_field() {
        let header = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,freq_hz\n";
        let ok = "0,0,0,0,0,0,0,16,18,0\n";
        for (row, column, words) in [
            (
                "0.1,0,0,0,1e308,0,0,16,18,0",
                5,
                "beyond any field a magnetometer records",
            ),
            ("0.1,0,0,0,0,0,1e300,16,18,0", 7, "beyond any field"),
            (
                "0.1,0,1e9,0,0,0,0,16,18,0",
                3,
                "beyond any field a coil system applies",
            ),
            ("0.1,0,0,0,0,0,0,-1e308,18,0", 8, "below absolute zero"),
            ("0.1,0,0,0,0,0,0,16,5000,0", 9, "hotter than any instrument"),
            (
                "0.1,0,0,0,0,0,0,16,18,-1e15",
                10,
                "not an applied frequency",
            ),
            (
                "0.1,0,0,0,0,0,0,16,18,1e305",
                10,
                "not an applied frequency",
            ),
            ("1e12,0,0,0,0,0,0,16,18,0", 1, "not a time stamp"),
        ] {
            let (line, col, msg) = location(&format!("{header}{ok}{row}\n"));
            assert_eq!((line, col), (3, Some(column)), "{row}: {msg}");
            assert!(msg.contains(words), "{row}: {msg}");
        }
        // The raw limit is in engineering nT: 2·10⁸ counts of 0.25 nT are 5·10⁷ enT.
        let counts = format!("{header}{ok}0.1,0,0,0,2e8,0,0,16,18,0\n");
        let options = ReadOptions {
            conversion_nt_per_count: [0.25; 3],
            ..ReadOptions::default()
        };
        assert!(read_measurement_with(counts.as_bytes(), "x", &options).is_ok());
        assert!(read(&counts).is_err());
    }

    #[test]
    fn a_byte_order_mark_before_the_comments_is_skipped() {
        let text = format!("\u{feff}{EXAMPLE}");
        let m = read(&text).unwrap();
        assert_eq!(m.metadata[0].0, "recorder");
        assert_eq!(m.samples.len(), 2);
    }

    #[test]
    fn columns_match_by_name_in_any_order_and_unknown_ones_are_kept() {
        let text =
            "raw_z,t,extra,fld_x,fld_y,fld_z,raw_x,raw_y,t_sensor,t_coil\n1,0,9,2,3,4,5,6,7,8\n";
        let m = read(text).unwrap();
        assert_eq!(m.samples.raw_ent[0], Vector3::new(5.0, 6.0, 1.0));
        assert_eq!(m.ignored_columns, vec!["extra".to_string()]);
        assert!(m.samples.position.is_none());
    }

    #[test]
    fn one_sensor_of_several_is_read_from_its_own_columns_at_its_own_conversion() {
        let text = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,\
                    raw_ib_x,raw_ib_y,raw_ib_z,t_ib\n0,1,2,3,5,6,7,20,18,40,80,120,-30\n";
        let inboard = SensorColumns {
            raw: ["raw_ib_x", "raw_ib_y", "raw_ib_z"].map(String::from),
            temperature: "t_ib".into(),
        };
        let options = ReadOptions {
            conversion_nt_per_count: [0.25, 0.5, 1.0],
            sensor_columns: Some(&inboard),
            ..ReadOptions::default()
        };
        let m = read_measurement_with(text.as_bytes(), "x", &options).unwrap();
        // 40, 80, 120 counts at 0.25, 0.5, 1 nT/count.
        assert_eq!(m.samples.raw_ent[0], Vector3::new(10.0, 40.0, 120.0));
        assert_eq!(m.samples.t_sensor_c[0], -30.0);
        // The other sensor's columns are the unused ones.
        assert_eq!(m.ignored_columns, ["raw_x", "raw_y", "raw_z", "t_sensor"]);
        // A file without the sensor's columns names the one missing.
        let other = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0,0\n";
        let err = read_measurement_with(other.as_bytes(), "x", &options).unwrap_err();
        assert!(
            err.to_string()
                .contains("required column `raw_ib_x` is missing"),
            "{err}"
        );
        // An impossible value is located at the sensor's own column.
        let wild = text.replace(",40,80,", ",1e300,80,");
        let err = read_measurement_with(wild.as_bytes(), "x", &options).unwrap_err();
        assert!(err.to_string().contains("column `raw_ib_x`"), "{err}");
    }

    #[test]
    fn write_then_read_gives_identical_samples() {
        let mut m = read(EXAMPLE).unwrap();
        m.samples.raw_ent[0].x = 0.1 + 0.2; // not exactly representable in decimal
        m.samples.t_s[1] = 1.0 / 3.0;
        let mut bytes = Vec::new();
        write_measurement(&m, &mut bytes).unwrap();
        let back = read_measurement(bytes.as_slice(), "x").unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn a_missing_column_is_named() {
        let (line, _, msg) =
            location("# c\nt,fld_x,fld_y,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0\n");
        assert_eq!(line, 2);
        assert!(msg.contains("required column `fld_z` is missing"), "{msg}");
    }

    #[test]
    fn a_duplicated_column_is_an_error() {
        let (line, column, msg) =
            location("t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,raw_x\n");
        assert_eq!((line, column), (1, Some(10)));
        assert!(msg.contains("appears twice"), "{msg}");
    }

    #[test]
    fn a_field_that_is_not_a_number_is_located() {
        let text = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0,0\n0.1,0,0,0,1.0,abc,0,0,0\n";
        let (line, column, msg) = location(text);
        assert_eq!((line, column), (3, Some(6)));
        assert!(
            msg.contains("test.csv:3:6 (column `raw_y`): `abc` is not a number"),
            "{msg}"
        );
        // A number followed by anything else is not a number either.
        let (_, column, msg) = location(&text.replace("abc", "1.5x"));
        assert_eq!(column, Some(6));
        assert!(msg.contains("`1.5x` is not a number"), "{msg}");
    }

    #[test]
    fn nan_inf_and_empty_fields_are_errors() {
        for (field, what) in [
            ("NaN", "not a finite"),
            ("inf", "not a finite"),
            ("", "empty field"),
        ] {
            let text = format!(
                "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,{field},0\n"
            );
            let (line, column, msg) = location(&text);
            assert_eq!((line, column), (2, Some(8)), "{field}");
            assert!(msg.contains(what), "{msg}");
        }
    }

    #[test]
    fn time_must_increase() {
        let text = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0,0\n0,0,0,0,0,0,0,0,0\n";
        let (line, column, msg) = location(text);
        assert_eq!((line, column), (3, Some(1)));
        assert!(msg.contains("does not increase"), "{msg}");
    }

    #[test]
    fn a_position_must_be_a_whole_number() {
        let text = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,position\n0,0,0,0,0,0,0,0,0,1.5\n";
        let (line, column, _) = location(text);
        assert_eq!((line, column), (2, Some(10)));
    }

    #[test]
    fn an_undeclared_position_is_located() {
        let text = "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,position\n0,0,0,0,0,0,0,0,0,1\n0.1,0,0,0,0,0,0,0,0,7\n";
        let declared = BTreeSet::from([1, 2, 3, 4]);
        let options = ReadOptions {
            declared_positions: Some(&declared),
            ..ReadOptions::default()
        };
        let err = read_measurement_with(text.as_bytes(), "test.csv", &options).unwrap_err();
        let loc = err.location().unwrap();
        assert_eq!((loc.line, loc.column.as_ref().map(|c| c.0)), (3, Some(10)));
        assert!(
            err.to_string()
                .contains("position 7 is not declared in the campaign (it declares 1, 2, 3, 4)"),
            "{err}"
        );
        // Without the campaign's list any whole number is accepted.
        assert!(read_measurement(text.as_bytes(), "test.csv").is_ok());
    }

    #[test]
    fn an_empty_file_is_an_error() {
        let (line, _, msg) = location("");
        assert_eq!(line, 1);
        assert!(msg.contains("no header"), "{msg}");
        let (line, _, msg) =
            location("# only a comment\nt,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n");
        assert_eq!(line, 2);
        assert!(msg.contains("no samples"), "{msg}");
    }

    #[test]
    fn a_truncated_last_line_is_an_error() {
        let text =
            "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0,0\n0.1,0,0,0,1";
        let (line, column, msg) = location(text);
        // The line stops after `raw_x`: the first missing field is `raw_y`, the sixth.
        assert_eq!((line, column), (3, Some(6)));
        assert!(msg.contains("truncated"), "{msg}");
    }
}
