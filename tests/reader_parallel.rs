//! The slab reader (`MeasurementStream::read_chunk`, which parses parts of a slab side by side)
//! against the line-by-line reader (`read_into`) on files of several slabs: the same samples
//! bit for bit, and the same first error with the same line and message wherever it falls,
//! at the boundaries between parts and slabs included.
//!
//! A part is about 64 KiB and a slab about 512 KiB; the files here are 2.6 to 5 MB, and the
//! faults are put on the two rows at each multiple of 64 KiB, so some fall on the first row
//! of a part, some on the last.

use fluxcamp::data::measurement::{MeasurementStream, ReadOptions};
use fluxcamp::engine::Samples;
use std::collections::BTreeSet;

const HEADER: &str =
    "# file: parallel\nt,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,position\n";
const ROWS: usize = 60_000;

/// The rows of a clean file, one string each (without terminator).
fn rows() -> Vec<String> {
    (0..ROWS)
        .map(|i| {
            let t = i as f64 * 0.1;
            let raw = 1000.0 + (i as f64 * 0.731).sin() * 1_234.567_890_123;
            format!(
                "{t:.1},{},0,-3000,{raw:?},{:?},-2999.875,{:?},18.25,{}",
                (i / 250 % 5) * 1000,
                raw * 0.5,
                20.0 + i as f64 * 1e-5,
                1 + (i / 20_000)
            )
        })
        .collect()
}

/// The file with `rows` joined by `terminator`, a trailing terminator, blank lines here and
/// there.
fn file(rows: &[String], terminator: &str) -> Vec<u8> {
    let mut text = HEADER.replace('\n', terminator);
    for (i, row) in rows.iter().enumerate() {
        text.push_str(row);
        text.push_str(terminator);
        if i % 9_973 == 0 {
            text.push_str(terminator);
        }
    }
    text.into_bytes()
}

/// Every sample, or the first error's text, reading with `read_chunk` (true) or with
/// `read_into` in chunks of 1000 rows.
fn read(bytes: &[u8], slabs: bool, options: &ReadOptions) -> Result<Samples, String> {
    let mut stream =
        MeasurementStream::open(bytes, "parallel.csv", options).map_err(|e| e.to_string())?;
    let mut all = stream.empty_samples();
    loop {
        let n = if slabs {
            stream.read_chunk(&mut all)
        } else {
            stream.read_into(&mut all, 1000)
        }
        .map_err(|e| e.to_string())?;
        if n == 0 {
            return Ok(all);
        }
    }
}

fn bits(s: &Samples) -> Vec<u64> {
    let mut out: Vec<u64> = s.t_s.iter().map(|x| x.to_bits()).collect();
    for v in s.field_nt.iter().chain(&s.raw_ent) {
        out.extend(v.iter().map(|x| x.to_bits()));
    }
    out.extend(s.t_sensor_c.iter().chain(&s.t_coil_c).map(|x| x.to_bits()));
    out.extend(s.position.iter().flatten().map(|p| *p as u64));
    out
}

fn assert_same(bytes: &[u8], options: &ReadOptions, what: &str) {
    let slabs = read(bytes, true, options);
    let lines = read(bytes, false, options);
    match (&slabs, &lines) {
        (Ok(a), Ok(b)) => assert_eq!(bits(a), bits(b), "{what}"),
        (Err(a), Err(b)) => assert_eq!(a, b, "{what}"),
        _ => panic!(
            "{what}: slabs {:?}, lines {:?}",
            slabs.as_ref().map(Samples::len),
            lines.as_ref().map(Samples::len)
        ),
    }
}

/// Indices of the rows within `reach` rows of every multiple of 64 KiB of the file.
fn rows_near_part_boundaries(rows: &[String], reach: usize) -> Vec<usize> {
    let mut offset = HEADER.len();
    let mut starts = Vec::with_capacity(rows.len());
    for row in rows {
        starts.push(offset);
        offset += row.len() + 1;
    }
    let mut near = BTreeSet::new();
    for boundary in (1..).map(|k| k << 16).take_while(|b| *b < offset) {
        let at = starts.partition_point(|s| *s < boundary);
        near.extend(at.saturating_sub(reach)..(at + reach).min(rows.len()));
    }
    near.into_iter().collect()
}

#[test]
fn clean_files_read_the_same_with_every_line_ending() {
    let rows = rows();
    for terminator in ["\n", "\r\n"] {
        let bytes = file(&rows, terminator);
        assert!(bytes.len() > 4 << 20);
        assert_same(&bytes, &ReadOptions::default(), terminator);
        let read = read(&bytes, true, &ReadOptions::default()).unwrap();
        assert_eq!(read.len(), ROWS);
    }
    // Lone `\r` endings have no `\n` to cut slabs at: read line by line, the same.
    assert_same(&file(&rows[..5000], "\r"), &ReadOptions::default(), "\\r");
    // No terminator after the last row.
    let mut bytes = file(&rows, "\n");
    bytes.pop();
    assert_same(&bytes, &ReadOptions::default(), "unterminated");
}

#[test]
fn the_first_error_is_the_same_wherever_it_falls() {
    // 30 000 rows, 2.6 MB: about forty part boundaries and five slab boundaries.
    let mut clean = rows();
    clean.truncate(30_000);
    let near = rows_near_part_boundaries(&clean, 1);
    assert!(near.len() >= 60, "{}", near.len());
    let declared: BTreeSet<i64> = [1, 2, 3].into();
    let campaign = ReadOptions {
        declared_positions: Some(&declared),
        ..ReadOptions::default()
    };
    for &i in &near {
        // Time that does not increase.
        let mut rows = clean.clone();
        rows[i] = rows[i].replacen(&format!("{:.1},", i as f64 * 0.1), "0.0,", 1);
        assert_same(&file(&rows, "\n"), &ReadOptions::default(), "time");
        // A field that is not a number, and a second fault later in the file.
        let mut rows = clean.clone();
        rows[i] = rows[i].replacen(",0,", ",zero,", 1);
        rows[(i + 15_000) % clean.len()] = "1,2,3".into();
        assert_same(
            &file(&rows, "\r\n"),
            &ReadOptions::default(),
            "not a number",
        );
        // An undeclared position on a row whose time also goes back: the time is said.
        let mut rows = clean.clone();
        let t = format!("{:.1},", i as f64 * 0.1);
        rows[i] = rows[i].replacen(&t, "0.0,", 1);
        let last_comma = rows[i].rfind(',').unwrap();
        rows[i].replace_range(last_comma + 1.., "9");
        assert_same(&file(&rows, "\n"), &campaign, "position and time");
        // An undeclared position alone.
        let mut rows = clean.clone();
        let last_comma = rows[i].rfind(',').unwrap();
        rows[i].replace_range(last_comma + 1.., "9");
        assert_same(&file(&rows, "\n"), &campaign, "position");
    }
}
