//! Conformance of the measurement-file reader: on generated files (columns in any order,
//! ignored and optional columns, numbers written every way the format allows and many ways it
//! does not, white space, empty lines, `\n`, `\r\n` and lone `\r` line ends, a byte-order mark,
//! comments, read in chunks of any size) the reader gives bit for bit the samples, metadata and
//! ignored columns of a reference reader built on the `csv` crate and the standard library's
//! number parser, or fails at the same line where the reference fails.
//!
//! 400 cases under `cargo test --release`, 60 in a debug build; `PROPTEST_CASES` overrides.

use fluxcamp::data::{MeasurementStream, ReadOptions, read_measurement};
use fluxcamp::engine::Samples;
use nalgebra::Vector3;
use proptest::prelude::*;

const REQUIRED: [&str; 9] = [
    "t", "fld_x", "fld_y", "fld_z", "raw_x", "raw_y", "raw_z", "t_sensor", "t_coil",
];

/// What the reference reader gives: samples, metadata and ignored columns, or the 1-based line
/// of the first error.
type Reference = Result<(Samples, Vec<(String, String)>, Vec<String>), u64>;

/// Splits off one line ending at `\n`, `\r\n` or a lone `\r`.
fn split_line(bytes: &[u8]) -> (&[u8], &[u8]) {
    match bytes.iter().position(|b| *b == b'\n' || *b == b'\r') {
        None => (bytes, &[]),
        Some(i) if bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n') => {
            (&bytes[..i], &bytes[i + 2..])
        }
        Some(i) => (&bytes[..i], &bytes[i + 1..]),
    }
}

/// The format as `docs/measurement-format.md` states it, read with the `csv` crate.
fn reference(bytes: &[u8]) -> Reference {
    let mut rest = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut metadata = Vec::new();
    let mut comments = 0u64;
    while rest.first() == Some(&b'#') {
        let (line, after) = split_line(rest);
        comments += 1;
        let text = std::str::from_utf8(line).map_err(|_| comments)?;
        let text = text.trim_start_matches('#').trim();
        if let Some((key, value)) = text.split_once(':') {
            let key = key.trim();
            if !key.is_empty() && !key.contains(char::is_whitespace) {
                metadata.push((key.to_string(), value.trim().to_string()));
            }
        }
        rest = after;
    }
    // The csv crate splits the fields of each line; its line numbers are not those of a
    // file with `\r\n` ends, so the lines are counted here.
    let fields = |line: &[u8]| -> csv::ByteRecord {
        let mut csv = csv::ReaderBuilder::new()
            .has_headers(false)
            .quoting(false)
            .flexible(true)
            .from_reader(line);
        csv.byte_records()
            .next()
            .and_then(Result::ok)
            .unwrap_or_default()
    };
    let header_line = comments + 1;
    let (first, mut rest) = split_line(rest);
    let header = fields(first);
    let names: Vec<String> = header
        .iter()
        .map(|h| std::str::from_utf8(h).map(|s| s.trim().to_string()))
        .collect::<Result<_, _>>()
        .map_err(|_| header_line)?;
    let find = |name: &str| -> Result<Option<usize>, u64> {
        let mut hits = names.iter().enumerate().filter(|(_, n)| *n == name);
        let first = hits.next().map(|(i, _)| i);
        if hits.next().is_some() {
            return Err(header_line);
        }
        Ok(first)
    };
    let mut required = [0usize; 9];
    for (slot, name) in required.iter_mut().zip(REQUIRED) {
        *slot = find(name)?.ok_or(header_line)?;
    }
    let position = find("position")?;
    let freq = find("freq_hz")?;
    let ignored = names
        .iter()
        .filter(|n| !REQUIRED.contains(&n.as_str()) && *n != "position" && *n != "freq_hz")
        .cloned()
        .collect();
    let mut samples = Samples {
        position: position.map(|_| Vec::new()),
        freq_hz: freq.map(|_| Vec::new()),
        ..Samples::default()
    };
    let limits = |k: usize| match k {
        0 => (-1e9, 1e9),
        1..=6 => (-1e8, 1e8),
        _ => (-273.15, 1000.0),
    };
    let mut previous_t = f64::NEG_INFINITY;
    let mut line = header_line;
    while !rest.is_empty() {
        let (bytes, after) = split_line(rest);
        rest = after;
        line += 1;
        if bytes.is_empty() {
            continue;
        }
        let record = fields(bytes);
        if record.len() != names.len() {
            return Err(line);
        }
        let text = |i: usize| -> Result<&str, u64> {
            std::str::from_utf8(&record[i])
                .map(str::trim)
                .map_err(|_| line)
        };
        let number = |i: usize| -> Result<f64, u64> {
            let v: f64 = text(i)?.parse().map_err(|_| line)?;
            if v.is_finite() { Ok(v) } else { Err(line) }
        };
        let mut v = [0.0; 9];
        for k in 0..9 {
            v[k] = number(required[k])?;
            let (lo, hi) = limits(k);
            if !(lo..=hi).contains(&v[k]) {
                return Err(line);
            }
        }
        if v[0] <= previous_t {
            return Err(line);
        }
        previous_t = v[0];
        if let (Some(i), Some(column)) = (position, samples.position.as_mut()) {
            column.push(text(i)?.parse::<i64>().map_err(|_| line)?);
        }
        if let (Some(i), Some(column)) = (freq, samples.freq_hz.as_mut()) {
            let f = number(i)?;
            if !(0.0..=1e7).contains(&f) {
                return Err(line);
            }
            column.push(f);
        }
        samples.t_s.push(v[0]);
        samples.field_nt.push(Vector3::new(v[1], v[2], v[3]));
        samples.raw_ent.push(Vector3::new(v[4], v[5], v[6]));
        samples.t_sensor_c.push(v[7]);
        samples.t_coil_c.push(v[8]);
    }
    if samples.is_empty() {
        return Err(header_line);
    }
    Ok((samples, metadata, ignored))
}

/// A number in a temperature's range, written one of the ways the format allows.
fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-200f64..900.0).prop_map(|v| v.to_string()),
        2 => (-200f64..900.0).prop_map(|v| format!("{v:e}")),
        2 => (-200f64..900.0).prop_map(|v| format!("{v:.3}")),
        1 => (-200f64..900.0).prop_map(|v| format!("  {v} ")),
        1 => (-200f64..900.0).prop_map(|v| format!("\t{v:E}")),
        1 => (-99i64..99).prop_map(|v| v.to_string()),
        1 => (0i64..99).prop_map(|v| format!("+{v}")),
        1 => (0i64..99).prop_map(|v| format!("{v}.")),
        1 => (0i64..99).prop_map(|v| format!(".{v}e-1")),
    ]
}

/// A field as a recorder or a person might write it, valid or not.
fn field_text() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e4f64..1e4).prop_map(|v| v.to_string()),
        1 => (-1e4f64..1e4).prop_map(|v| format!("{v:e}")),
        2 => number_text(),
        2 => prop::sample::select(vec![
            "", " ", "nan", "NaN", "inf", "-inf", "infinity", "-", "+", ".", "1e", "1e+", "1.2.3",
            ".5", "5.", "-.5", "1e400", "-1e400", "1e-400", "0x10", "1_0", "１", "\"1\"", "1 2",
            "2e8", "-2e8", "1e9", "-1e9", "1000.5", "-300", "00012", "-0", "9223372036854775807",
            "9223372036854775808", "\u{e9}", "1d5", "1E5", "+.5e-3",
        ])
        .prop_map(str::to_string),
    ]
}

/// One generated file: its bytes, and the chunk size to read it in.
fn file() -> impl Strategy<Value = (Vec<u8>, usize)> {
    let columns = (
        Just(REQUIRED.to_vec()).prop_shuffle(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
    );
    let rows = prop::collection::vec(
        (
            prop::collection::vec(field_text(), 13),
            number_text(),
            0.01f64..5.0,
            prop::sample::select(vec!["\n", "\n", "\n", "\r\n", "\r", "\n\n", " \n"]),
            any::<prop::sample::Index>(),
            prop::bool::weighted(0.02),
        ),
        0..40,
    );
    let preamble = (
        any::<bool>(),
        prop::collection::vec(
            prop::sample::select(vec![
                "# recorder: bench\n",
                "#program:LIN.MAG\r\n",
                "# a comment without a key\n",
                "# key with space: no\n",
                "#\n",
            ]),
            0..3,
        ),
    );
    (columns, rows, preamble, 1usize..50, any::<bool>()).prop_map(
        |(
            (mut names, position, freq, extra, field_count_error),
            rows,
            (bom, comments),
            chunk,
            strict,
        )| {
            if position {
                names.push("position");
            }
            if freq {
                names.push("freq_hz");
            }
            if extra {
                names.insert(names.len() / 2, " note ");
            }
            let mut out = Vec::new();
            if bom {
                out.extend_from_slice(b"\xEF\xBB\xBF");
            }
            for c in comments {
                out.extend_from_slice(c.as_bytes());
            }
            out.extend_from_slice(names.join(",").as_bytes());
            out.push(b'\n');
            let mut t = 0.0;
            for (texts, valid, dt, end, which, corrupt) in rows {
                t += dt;
                let mut fields: Vec<String> = names
                    .iter()
                    .enumerate()
                    .map(|(i, name)| match name.trim() {
                        "t" => t.to_string(),
                        "position" => ((i * 7) % 5).to_string(),
                        "freq_hz" => "0.5".to_string(),
                        "note" => "free text; ok".to_string(),
                        _ => format!("{}", (i as f64) * 10.0 - 33.3),
                    })
                    .collect();
                // A few rows have a field of any text; without `strict`, every row has a number
                // written another way in a column where any such number is in range.
                let i = which.index(fields.len());
                if corrupt {
                    fields[i] = texts[i].clone();
                } else if !strict && !matches!(names[i].trim(), "t" | "position" | "freq_hz") {
                    fields[i] = valid;
                }
                if field_count_error && corrupt && which.index(7) == 0 {
                    fields.pop();
                }
                out.extend_from_slice(fields.join(",").as_bytes());
                out.extend_from_slice(end.as_bytes());
            }
            (out, chunk)
        },
    )
}

fn cases() -> u32 {
    let default = if cfg!(debug_assertions) { 60 } else { 400 };
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn bits(samples: &Samples) -> Vec<u64> {
    let mut out: Vec<u64> = samples.t_s.iter().map(|v| v.to_bits()).collect();
    for v in samples.field_nt.iter().chain(&samples.raw_ent) {
        out.extend(v.iter().map(|x| x.to_bits()));
    }
    out.extend(samples.t_sensor_c.iter().map(|v| v.to_bits()));
    out.extend(samples.t_coil_c.iter().map(|v| v.to_bits()));
    out.extend(samples.freq_hz.iter().flatten().map(|v| v.to_bits()));
    out.extend(samples.position.iter().flatten().map(|v| *v as u64));
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_reader_agrees_with_the_reference((bytes, chunk) in file()) {
        let expected = reference(&bytes);
        let got = read_measurement(bytes.as_slice(), "generated.csv");
        match (&expected, &got) {
            (Ok((samples, metadata, ignored)), Ok(m)) => {
                prop_assert_eq!(bits(&m.samples), bits(samples));
                prop_assert_eq!(&m.samples.position, &samples.position);
                prop_assert_eq!(&m.metadata, metadata);
                prop_assert_eq!(&m.ignored_columns, ignored);
            }
            (Err(line), Err(e)) => {
                let location = e.location().expect("a format error has a place");
                prop_assert_eq!(location.line, *line, "{}", e);
            }
            _ => prop_assert!(
                false,
                "reference {:?} but the reader {:?} on {:?}",
                expected.as_ref().map(|r| r.0.len()),
                got.as_ref().map(|m| m.samples.len()),
                String::from_utf8_lossy(&bytes)
            ),
        }
        // Read in chunks of `chunk` samples, the stream gives the same samples.
        if let Ok(m) = &got {
            let mut stream =
                MeasurementStream::open(bytes.as_slice(), "generated.csv", &ReadOptions::default())
                    .expect("the header was read once already");
            let mut all = stream.empty_samples();
            let mut part = stream.empty_samples();
            loop {
                part.clear();
                let n = stream.read_into(&mut part, chunk).expect("read once already");
                prop_assert!(n <= chunk);
                if n == 0 {
                    break;
                }
                all.t_s.extend(&part.t_s);
                all.field_nt.extend(&part.field_nt);
                all.raw_ent.extend(&part.raw_ent);
                all.t_sensor_c.extend(&part.t_sensor_c);
                all.t_coil_c.extend(&part.t_coil_c);
                if let (Some(a), Some(p)) = (all.position.as_mut(), &part.position) {
                    a.extend(p);
                }
                if let (Some(a), Some(p)) = (all.freq_hz.as_mut(), &part.freq_hz) {
                    a.extend(p);
                }
            }
            prop_assert_eq!(bits(&all), bits(&m.samples));
        }
    }
}
