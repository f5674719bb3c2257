//! The reproducers of a hostile audit, each as a test: names from a campaign that would write
//! outside the output folder, samples that killed, hung or poisoned a run, and what a rerun or
//! a second command must not overwrite.

mod common;

use fluxcamp::engine::frequency::{FrequencyOptions, analyse_frequency};
use fluxcamp::engine::{OffsetOptions, OffsetPair, Samples, calibrate_offset};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn fluxcamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Replaces the field of `column` in every `every`-th data row of a measurement file by
/// `value`, counting rows from `first`.
fn poison(path: &Path, column: &str, value: &str, first: usize, every: usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::with_capacity(text.len());
    let mut row = 0usize;
    let mut index: Option<usize> = None;
    for line in text.lines() {
        match index {
            _ if line.starts_with('#') => out.push_str(line),
            None => {
                index = line.split(',').position(|h| h == column);
                assert!(index.is_some(), "{}: no column {column}", path.display());
                out.push_str(line);
            }
            Some(column) => {
                let mut fields: Vec<&str> = line.split(',').collect();
                if row >= first && (row - first).is_multiple_of(every) {
                    fields[column] = value;
                }
                out.push_str(&fields.join(","));
                row += 1;
            }
        }
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

/// Bad samples in the MASCOT data fail their steps, fast, and nothing non-finite, null or
/// empty reaches an output file.
#[test]
fn bad_samples_fail_their_steps_and_no_output_holds_a_non_finite_value() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let sim = fluxcamp(&[
        "simulate",
        "campaigns/mascot_2014.camp",
        "--only-analysed",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert_eq!(sim.status.code(), Some(0), "{}", stderr(&sim));
    let bad = [
        (
            "14-01-14/10-32-56.CCR.csv",
            "raw_x",
            "1e308",
            5000,
            1_000_000,
        ), // one FREQ row
        ("14-01-15/09-42-36.CCR.csv", "freq_hz", "1e305", 3000, 1), // a FREQ segment on
        ("14-01-10/16-25-52.CCR.csv", "raw_z", "1e308", 0, 100),    // every 100th OFFSET row
        (
            "14-01-13/08-12-34.CCR.csv",
            "raw_x",
            "1e300",
            700,
            1_000_000,
        ), // one LIN sample
        (
            "14-01-13/09-23-03.CCR.csv",
            "t_sensor",
            "-1e308",
            10,
            1_000_000,
        ),
        (
            "14-01-14/13-28-50.CCR.csv",
            "freq_hz",
            "-1e15",
            200,
            1_000_000,
        ),
    ];
    for (file, column, value, first, every) in bad {
        poison(&data.join(file), column, value, first, every);
    }
    let out = dir.path().join("out");
    let started = Instant::now();
    let run = fluxcamp(&[
        "run",
        "campaigns/mascot_2014.camp",
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(started.elapsed() < Duration::from_secs(30), "no hang");
    assert_eq!(run.status.code(), Some(3), "{}", stderr(&run));
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let failed: Vec<&str> = results["failures"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["file"].as_str())
        .collect();
    for (file, ..) in bad {
        let name = file.trim_end_matches(".csv").replace('/', "\\");
        assert!(failed.contains(&name.as_str()), "{name} in {failed:?}");
    }
    assert_eq!(failed.len(), bad.len(), "{failed:?}");
    // The other steps are there: 19 linear steps less the two poisoned.
    assert_eq!(results["linear"].as_array().unwrap().len(), 17);
    for (path, bytes) in common::read_tree(&out) {
        let text = String::from_utf8(bytes).unwrap();
        let lower = text.to_ascii_lowercase();
        let machine = path.ends_with(".json") || path.ends_with(".toml");
        for word in ["nan", "inf", "null", "= \"\"", ", \"\"", "[\"\""] {
            // The report's prose names programs like NULL.MAG: only the numbers' files are
            // searched for empty values.
            if !machine && !matches!(word, "nan" | "inf") {
                continue;
            }
            let found = match word {
                // Words of the report's prose contain these letters; numbers do not.
                "nan" | "inf" => lower
                    .split(|c: char| !c.is_ascii_alphanumeric() && c != '.' && c != '-')
                    .any(|w| w == word || w == format!("-{word}")),
                _ => lower.contains(word),
            };
            let at = lower.find(word).unwrap_or(0);
            let context = &text[text.floor_char_boundary(at.saturating_sub(120))
                ..text.ceil_char_boundary((at + 60).min(text.len()))];
            assert!(!found, "{path} holds `{word}`: …{context}…");
        }
    }
}

/// The engine itself, given impossible samples by a library caller, says why instead of
/// panicking or spinning.
#[test]
fn the_engine_refuses_impossible_samples_without_panicking_or_hanging() {
    let n = 2000;
    let mut samples = Samples {
        t_s: (0..n).map(|k| k as f64 * 0.1).collect(),
        field_nt: vec![Vector3::zeros(); n],
        raw_ent: (0..n)
            .map(|k| Vector3::repeat((k as f64 * 0.7).sin() * 100.0))
            .collect(),
        t_sensor_c: vec![20.0; n],
        t_coil_c: vec![20.0; n],
        position: Some((0..n).map(|k| 1 + (k * 4 / n) as i64).collect()),
        freq_hz: Some(vec![1.0; n]),
    };
    samples.raw_ent[500].x = 1e308;
    let started = Instant::now();
    let err = analyse_frequency(&samples, &FrequencyOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .contains("beyond what an instrument records"),
        "{err}"
    );
    samples.raw_ent[500].x = 0.0;
    samples.freq_hz.as_mut().unwrap()[100] = 1e305;
    assert!(analyse_frequency(&samples, &FrequencyOptions::default()).is_err());
    samples.freq_hz.as_mut().unwrap()[100] = 1.0;
    samples.raw_ent[700].z = 1e308;
    let pairs = [OffsetPair {
        normal: 1,
        turned: 2,
    }; 3];
    assert!(
        calibrate_offset(
            &samples,
            &pairs,
            &BTreeMap::new(),
            &OffsetOptions::default()
        )
        .is_err()
    );
    assert!(started.elapsed() < Duration::from_secs(10));
}

/// A parameter file named with a path, or named twice, does not check, and nothing is written
/// outside the output folder.
#[test]
fn a_parameter_file_cannot_leave_the_output_folder_or_be_written_twice() {
    let dir = tempfile::tempdir().unwrap();
    let twin = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_m1_fm.twin.toml");
    let minimal = std::fs::read_to_string("examples/minimal.camp")
        .unwrap()
        .replace(
            "'../campaigns/mascot_m1_fm.twin.toml'",
            &format!("'{}'", twin.display()),
        );
    let inside = dir.path().join("campaigns");
    std::fs::create_dir_all(&inside).unwrap();
    for (parameter_file, code) in [
        ("../../escaped.CPF", "camp::step::parameter_file_path"),
        ("/tmp/escaped.CPF", "camp::step::parameter_file_path"),
        ("..", "camp::step::parameter_file_path"),
        ("lin.CPF", "camp::step::duplicate_parameter_file"),
    ] {
        let text = minimal.replace(
            "    position 1\n    offset_trend order 2",
            &format!(
                "    position 1\n    parameter_file '{parameter_file}'\n    offset_trend order 2"
            ),
        ) + "linear lin2 { file '14-01-10\\17-37-32.CCR'; position 1; offset_trend order 2; parameter_file 'lin.TPF' }\n";
        let camp = inside.join("c.camp");
        std::fs::write(&camp, &text).unwrap();
        let out = dir.path().join("out");
        for command in ["check", "run"] {
            let mut args = vec![command, camp.to_str().unwrap()];
            if command == "run" {
                args.extend(["--out", out.to_str().unwrap()]);
            }
            let o = fluxcamp(&args);
            assert_eq!(o.status.code(), Some(1), "{parameter_file}: {}", stderr(&o));
            assert!(
                stderr(&o).contains(code),
                "{parameter_file}: {}",
                stderr(&o)
            );
        }
        assert!(!out.exists());
        assert!(!dir.path().join("escaped.toml").exists());
        assert!(!Path::new("/tmp/escaped.toml").exists());
    }
}

/// An output folder holds one run: a rerun after a data file went missing leaves no parameter
/// file of the step that now fails, what a killed run left beside the folder is removed, and a
/// folder of other files is not replaced.
#[test]
fn an_output_folder_holds_exactly_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let sim = fluxcamp(&[
        "simulate",
        "campaigns/tern_2026.camp",
        "--only-analysed",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert_eq!(sim.status.code(), Some(0), "{}", stderr(&sim));
    let out = dir.path().join("out");
    let run = |expected: i32| {
        let o = fluxcamp(&[
            "run",
            "campaigns/tern_2026.camp",
            "--data",
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(expected), "{}", stderr(&o));
    };
    run(0);
    assert!(out.join("parameters/lin_0.toml").exists());
    // A killed run's staging folder, and a file of no run at all inside the outputs.
    let leftover = dir.path().join(".out.staging-999999");
    std::fs::create_dir_all(&leftover).unwrap();
    std::fs::write(out.join("parameters/stale.toml"), "x = 1\n").unwrap();
    std::fs::remove_file(data.join("26-03-02/12-10-00.CCR.csv")).unwrap();
    run(3);
    assert!(
        !out.join("parameters/lin_0.toml").exists(),
        "the failed step's old file is gone"
    );
    assert!(!out.join("parameters/stale.toml").exists());
    assert!(out.join("parameters/lin_m20.toml").exists());
    assert!(!leftover.exists(), "the killed run's leftovers are gone");
    let siblings: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(siblings.len(), 2, "only data and out: {siblings:?}");

    // A folder that is no run's outputs is refused, and left as it was.
    let foreign = dir.path().join("notes");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("mine.txt"), "keep me").unwrap();
    let o = fluxcamp(&[
        "run",
        "campaigns/tern_2026.camp",
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a fluxcamp run's outputs"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("mine.txt")).unwrap(),
        "keep me"
    );
}

/// `simulate` does not write over recordings: files that exist, or the campaign's own data
/// root, need `--force`.
#[test]
fn simulate_does_not_write_over_recordings_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let campaign_dir = dir.path().join("c");
    std::fs::create_dir_all(campaign_dir.join("data")).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("campaigns/tern_2026.camp"))
        .unwrap()
        .replace(
            "source twin 'tern_fgm.twin.toml'",
            &format!(
                "source twin '{}'\n    source data 'data'",
                root.join("campaigns/tern_fgm.twin.toml").display()
            ),
        );
    let camp = campaign_dir.join("tern.camp");
    std::fs::write(&camp, text).unwrap();
    let simulate = |out: &Path, force: bool| {
        let mut args = vec![
            "simulate",
            camp.to_str().unwrap(),
            "--only-analysed",
            "--out",
            out.to_str().unwrap(),
        ];
        if force {
            args.push("--force");
        }
        fluxcamp(&args)
    };
    let own = campaign_dir.join("data");
    let o = simulate(&own, false);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the data root"), "{}", stderr(&o));
    assert!(
        std::fs::read_dir(&own).unwrap().next().is_none(),
        "nothing written"
    );
    assert_eq!(simulate(&own, true).status.code(), Some(0));

    let elsewhere = dir.path().join("rehearsal");
    assert_eq!(simulate(&elsewhere, false).status.code(), Some(0));
    // What a killed simulation left half-written is removed by the next.
    let partial = elsewhere.join("26-03-02/09-10-00.CCR.csv.partial");
    std::fs::write(&partial, "t,fld").unwrap();
    let o = simulate(&elsewhere, false);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("exist already"), "{}", stderr(&o));
    assert_eq!(simulate(&elsewhere, true).status.code(), Some(0));
    assert!(!partial.exists());
}

/// Output that cannot be written is exit 2 for every command, and a control character in a
/// file name does not reach the terminal raw.
#[cfg(target_os = "linux")]
#[test]
fn write_failures_are_exit_2_and_file_names_are_escaped() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let check = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "check",
            "--format",
            "json",
            "tests/ui/step_wrong_program.camp",
        ])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(2), "{}", stderr(&check));

    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let simulate = fluxcamp(&[
        "simulate",
        "examples/minimal.camp",
        "--out",
        blocker.join("data").to_str().unwrap(),
    ]);
    assert_eq!(simulate.status.code(), Some(2), "{}", stderr(&simulate));

    let odd = dir.path().join("bell\u{7}\u{1b}[31m.camp");
    std::fs::write(&odd, "campaign \"x\" { source twin 't' }\n").unwrap();
    let check = fluxcamp(&["check", odd.to_str().unwrap()]);
    let text = stderr(&check);
    assert!(
        !text.contains('\u{7}') && !text.contains('\u{1b}'),
        "{text:?}"
    );
    assert!(text.contains("bell\\u{7}\\u{1b}[31m.camp"), "{text}");
}

/// A program of astronomical length is refused by `check` at once, not simulated for ever.
#[test]
fn a_program_of_astronomical_length_does_not_check() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("examples/minimal.camp")
        .unwrap()
        .replace("±11000 nT step 2000 nT", "±1e308 nT step 1 nT");
    let camp = dir.path().join("huge.camp");
    std::fs::write(&camp, text).unwrap();
    let started = Instant::now();
    let o = fluxcamp(&["check", camp.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("camp::program::too_long"),
        "{}",
        stderr(&o)
    );
    assert!(started.elapsed() < Duration::from_secs(5));
}
