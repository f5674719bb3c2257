//! `apply` streams a file of any length: its rows are calibrated a chunk at a time, in parts
//! side by side, with the combined calibration's terms kept while the temperature stays. None
//! of that may show in the numbers: every row of a long file is the row the same sample gives
//! applied on its own, every number is the library's as `Display` writes it, the header's
//! sha256 and counts are the whole file's, and a file that fails half-way leaves nothing.

mod common;

use std::path::Path;
use std::process::Command;

use fluxcamp::data::fingerprint::sha256_hex;

fn fluxcamp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("fluxcamp runs")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// A measurement file of `n` samples: raw values with all their digits, and a sensor
/// temperature that changes every seven samples and runs past the calibration's validity on
/// both sides (−60 … 100 °C).
fn long_file(n: usize) -> String {
    let mut text = String::from(
        "# start_utc: 2014-01-10T17:37:32Z\nt,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n",
    );
    let mut temperature_c = 0.0;
    for j in 0..n {
        if j % 7 == 0 {
            let phase = (j as f64 / n as f64 * 3.0).fract();
            temperature_c =
                ((-60.0 + 160.0 * (1.0 - (2.0 * phase - 1.0).abs())) * 100.0).round() / 100.0;
        }
        let x = j as f64;
        let raw = [
            40_000.0 * (x * 1e-3).sin(),
            -25_000.0 * (x * 7e-4).cos(),
            10_000.0 * (x * 3e-4 + 1.0).sin(),
        ];
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},20\n",
            x / 10.0,
            raw[0] * 0.999,
            raw[1] * 1.001,
            raw[2],
            raw[0],
            raw[1],
            raw[2],
            temperature_c
        ));
    }
    text
}

/// The data rows of a CSV output (after the `#` lines and the column names).
fn data_rows(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect()
}

/// The twin's MASCOT run, for its calibration files.
fn calibrated_run(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("run");
    let run = fluxcamp(&["run", "campaigns/mascot_2014.camp", "--out", s(&out)]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

#[test]
fn a_long_file_gives_each_sample_the_row_it_gives_alone() {
    let dir = tempfile::tempdir().unwrap();
    let run = calibrated_run(dir.path());
    let combined = run.join("calibration.toml");
    let step = run.join("parameters/PARAMETER_LIN__14-01-10_17-37-32.toml");
    // Over two chunks of 2¹⁶ samples, in parts of 2¹².
    let text = long_file(150_001);
    let input = dir.path().join("long.csv");
    std::fs::write(&input, &text).unwrap();
    let every: usize = 997;
    let thinned: String = text
        .lines()
        .take(2)
        .chain(text.lines().skip(2).step_by(every))
        .map(|l| format!("{l}\n"))
        .collect();
    let thinned_input = dir.path().join("thinned.csv");
    std::fs::write(&thinned_input, &thinned).unwrap();
    for calibration in [&combined, &step] {
        let whole = dir.path().join("whole.csv");
        let alone = dir.path().join("alone.csv");
        for (file, out) in [(&input, &whole), (&thinned_input, &alone)] {
            let _ = std::fs::remove_file(out);
            let applied = fluxcamp(&["apply", s(calibration), s(file), "--out", s(out)]);
            assert!(
                applied.status.success(),
                "{}",
                String::from_utf8_lossy(&applied.stderr)
            );
        }
        let whole = std::fs::read_to_string(&whole).unwrap();
        let alone = std::fs::read_to_string(&alone).unwrap();
        let whole_rows = data_rows(&whole);
        assert_eq!(whole_rows.len(), 150_001);
        let picked: Vec<&str> = whole_rows.iter().copied().step_by(every).collect();
        assert_eq!(picked, data_rows(&alone), "{}", calibration.display());
        assert!(
            whole.contains(&format!("sha256 {}", sha256_hex(text.as_bytes()))),
            "the header holds the whole input's sha256"
        );
        // Nothing but the output is left beside it.
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("partial"))
            .collect();
        assert!(names.is_empty(), "{names:?}");
    }
}

#[test]
fn every_number_is_the_library_s_as_display_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = calibrated_run(dir.path());
    let combined = run.join("calibration.toml");
    let text = long_file(70_000);
    let input = dir.path().join("long.csv");
    std::fs::write(&input, &text).unwrap();
    let out = dir.path().join("out.csv");
    let applied = fluxcamp(&["apply", s(&combined), s(&input), "--out", s(&out)]);
    assert!(
        applied.status.success(),
        "{}",
        String::from_utf8_lossy(&applied.stderr)
    );
    let written = std::fs::read_to_string(&out).unwrap();

    let toml_text = std::fs::read_to_string(&combined).unwrap();
    let Ok(fluxcamp::interpret::apply::CalibrationFile::Instrument(calibration)) =
        fluxcamp::interpret::apply::read_calibration(&toml_text)
    else {
        panic!("calibration.toml is the combined calibration");
    };
    let calibrated =
        fluxcamp::interpret::apply::apply_instrument(&calibration, text.as_bytes(), "long.csv")
            .unwrap();
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    let stds = calibrated.field_std_nt.as_ref().unwrap();
    let facility = calibrated.field_std_facility_nt.as_ref().unwrap();
    let expected: Vec<String> = (0..calibrated.t_s.len())
        .map(|i| {
            let t_c = calibrated.sensor_temperature_c[i];
            let mut fields = vec![calibrated.t_s[i].to_string()];
            fields.extend(calibrated.field_nt[i].iter().map(f64::to_string));
            fields.push(t_c.to_string());
            fields.extend(stds[i].iter().map(f64::to_string));
            fields.extend(facility[i].iter().map(f64::to_string));
            fields.push(u8::from(!(lo..=hi).contains(&t_c)).to_string());
            fields.join(",")
        })
        .collect();
    assert_eq!(data_rows(&written), expected);
    // The counts of the header are the file's: the samples and those outside the validity.
    let outside = calibrated.outside_validity;
    assert!(outside > 0 && outside < 70_000, "{outside}");
    assert!(
        written.contains(&format!("{outside} of 70000 samples lie outside")),
        "{}",
        written.lines().take(8).collect::<Vec<_>>().join("\n")
    );
    // Standard input to standard output: the same bytes.
    let piped = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["apply", s(&combined), "-", "--out", "-"])
        .stdin(std::fs::File::open(&input).unwrap())
        .output()
        .unwrap();
    assert!(piped.status.success());
    let piped = String::from_utf8(piped.stdout).unwrap();
    assert_eq!(
        piped.replace("input: <stdin>", "input: X"),
        written.replace(&format!("input: {}", s(&input)), "input: X")
    );
}

#[test]
fn a_file_that_fails_after_its_first_chunks_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let run = calibrated_run(dir.path());
    let mut text = long_file(140_000);
    // A row well past the first chunk, already calibrated and written to the body.
    let at = text.match_indices('\n').nth(120_000).unwrap().0;
    text.insert_str(at + 1, "1e9,x,0,0,0,0,0,20,20\n");
    let line = text[..at].matches('\n').count() + 2;
    let input = dir.path().join("bad.csv");
    std::fs::write(&input, &text).unwrap();
    for out in ["out.csv", "out.cdf"] {
        let out = dir.path().join(out);
        let applied = fluxcamp(&[
            "apply",
            s(&run.join("calibration.toml")),
            s(&input),
            "--out",
            s(&out),
        ]);
        assert_eq!(applied.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&applied.stderr);
        assert!(
            stderr.contains(&format!(":{line}:2")),
            "the line is named: {stderr}"
        );
        let mut left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["bad.csv", "run"], "no output and no scratch file");
    }
}
