//! Measurement files, version 1 (`docs/measurement-format.md`): one CSV file per recorded
//! measurement, columns matched by name, leading `#` comment lines with optional
//! `# key: value` metadata.

pub mod cdf;
mod reader;
mod stream;
mod table;

pub use table::{
    Column, SensorOutput, Table, measurement_table, write_measurement_of_sensors, write_table,
};

pub use reader::SampleReader;
pub use stream::MeasurementStream;

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

pub mod format;
pub use format::{
    FileLocation, Measurement, OPTIONAL_COLUMNS, REQUIRED_COLUMNS, ReadError, ReadOptions,
    SensorColumns,
};

/// The two forms a measurement file takes on disk: the CSV of the format's specification, or
/// CDF with the same columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MeasurementFormat {
    /// Comma-separated text (`….CCR.csv`).
    Csv,
    /// NASA's Common Data Format, one zVariable per column (`….CCR.cdf`).
    Cdf,
}

impl MeasurementFormat {
    /// Both formats.
    pub const ALL: [MeasurementFormat; 2] = [MeasurementFormat::Csv, MeasurementFormat::Cdf];

    /// The file-name extension.
    pub fn extension(self) -> &'static str {
        match self {
            MeasurementFormat::Csv => "csv",
            MeasurementFormat::Cdf => "cdf",
        }
    }
}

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
    let size_bytes = file.metadata().ok().map(|m| m.len());
    read_measurement_sized(file, &name, options, size_bytes)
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
    read_measurement_sized(input, name, options, None)
}

/// The most samples [`read_measurement_sized`] makes room for ahead (2²², 300 MB of columns):
/// past them the columns grow as they fill.
const RESERVED_SAMPLES_MAX: usize = 1 << 22;

/// [`read_measurement_with`] of an input of about `size_bytes` bytes, where that is known: the
/// samples are given room for the whole file once its first rows say how long a row is, rather
/// than grown (and copied) as they come. The same samples either way.
pub fn read_measurement_sized(
    input: impl Read,
    name: &str,
    options: &ReadOptions,
    size_bytes: Option<u64>,
) -> Result<Measurement, ReadError> {
    let mut reader = SampleReader::open(input, name, options)?;
    let mut samples = reader.empty_samples();
    let first = reader.read_chunk(&mut samples)?;
    if let (Some(total), Some(read)) = (size_bytes, reader.bytes_read())
        && first > 0
        && read > 0
    {
        // The rest at the first rows' length, 1/64 more for rows a little shorter; never more
        // than RESERVED_SAMPLES_MAX at once, whatever size the file claims.
        let rest = total.saturating_sub(read) as f64 * first as f64 / read as f64;
        let expected = (rest * (1.0 + 1.0 / 64.0)) as usize + 64;
        samples.reserve(expected.min(RESERVED_SAMPLES_MAX));
    }
    while reader.read_chunk(&mut samples)? > 0 {}
    Ok(Measurement {
        metadata: reader.metadata().to_vec(),
        ignored_columns: reader.ignored_columns(),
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

    /// A size given (right, too small, too large, or none) changes the room the samples are
    /// given, never the samples: a file of many slabs, rows of changing length.
    #[test]
    fn the_size_of_the_input_changes_no_sample() {
        let mut text = String::from(
            "# recorder: test\nt,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n",
        );
        for i in 0..60_000 {
            let raw = if i < 5_000 {
                "1".to_owned()
            } else {
                format!("{}", 1.0 / (i as f64 + 0.3))
            };
            text.push_str(&format!("{},0,0,0,{raw},2,3,20,18\n", i as f64 * 0.1));
        }
        let plain = read(&text).unwrap();
        assert_eq!(plain.samples.len(), 60_000);
        let len = text.len() as u64;
        for size in [
            Some(len),
            Some(0),
            Some(len / 100),
            Some(len * 50),
            Some(u64::MAX),
            None,
        ] {
            let sized =
                read_measurement_sized(text.as_bytes(), "test.csv", &ReadOptions::default(), size)
                    .unwrap();
            assert_eq!(sized, plain, "size {size:?}");
        }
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
