//! The calibration files loaded by `scripts/calibration_loader.py`, a loader written from
//! docs/calibration-files.md alone with numpy and tomllib: on MASCOT's and TERN's runs of their
//! own simulated files it passes every file's known answers (`test_vectors`, to 1e-12 relative
//! to the field) and applies a linear step's file and `calibration.toml` to a measurement file
//! as `fluxcamp apply` does, sample by sample within 1e-12 of the field's magnitude (the
//! floating-point difference of two implementations of one formula, not a tolerance of the
//! model). It needs python3 with numpy; without them the test fails, it does not skip.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn fluxcamp(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("fluxcamp runs");
    assert!(
        out.status.success(),
        "fluxcamp {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn loader(args: &[&str]) -> String {
    common::python_ok("scripts/calibration_loader.py", args, "numpy")
}

/// `t,b_x,b_y,b_z` of a CSV after its `#` lines.
fn fields(text: &str) -> Vec<[f64; 4]> {
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    csv::Reader::from_reader(body.as_bytes())
        .records()
        .map(|r| {
            let r = r.expect("a row");
            [0, 1, 2, 3].map(|i| r[i].parse::<f64>().expect("a number"))
        })
        .collect()
}

/// The campaign simulated into `dir/data` and run on those files into `dir/out`.
fn run_on_files(campaign: &str, dir: &Path) -> (PathBuf, PathBuf) {
    let (data, out) = (dir.join("data"), dir.join("out"));
    let path = |p: &Path| p.to_str().expect("UTF-8").to_owned();
    fluxcamp(&[
        "simulate",
        campaign,
        "--only-analysed",
        "--out",
        &path(&data),
    ]);
    fluxcamp(&[
        "run",
        campaign,
        "--data",
        &path(&data),
        "--out",
        &path(&out),
    ]);
    (data, out)
}

/// Every file's known answers hold in the loader: five in each linear step's file and five
/// in each calibration of `calibration.toml`, none in the files that calibrate no samples.
fn check_all(out: &Path, calibrations: usize) {
    let mut files: Vec<PathBuf> = std::fs::read_dir(out.join("parameters"))
        .expect("parameters")
        .map(|e| e.expect("an entry").path())
        .collect();
    files.sort();
    files.push(out.join("calibration.toml"));
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let args: Vec<&str> = std::iter::once("check")
        .chain(names.iter().map(String::as_str))
        .collect();
    let said = loader(&args);
    for (file, name) in files.iter().zip(&names) {
        let text = std::fs::read_to_string(file).expect("readable");
        let expected = if text.contains("format = \"fluxcamp-linear/1\"") {
            5
        } else if file.ends_with("calibration.toml") {
            5 * calibrations
        } else {
            0
        };
        assert!(
            said.contains(&format!("{name}: {expected} test vectors hold\n")),
            "{name}: {expected} expected in\n{said}"
        );
    }
}

/// `apply` and the loader on one measurement file: the same field at every sample.
fn assert_applies_alike(calibration: &Path, measurement: &Path, dir: &Path, name: &str) {
    let ours = dir.join(format!("{name}.csv"));
    fluxcamp(&[
        "apply",
        calibration.to_str().unwrap(),
        measurement.to_str().unwrap(),
        "--out",
        ours.to_str().unwrap(),
    ]);
    let ours = fields(&std::fs::read_to_string(&ours).expect("apply's output"));
    let theirs = fields(&loader(&[
        "apply",
        calibration.to_str().unwrap(),
        measurement.to_str().unwrap(),
    ]));
    assert_eq!(ours.len(), theirs.len(), "{name}");
    assert!(!ours.is_empty());
    let mut worst: f64 = 0.0;
    for (a, b) in ours.iter().zip(&theirs) {
        assert_eq!(a[0], b[0], "{name}: the samples' times");
        let scale = (a[1] * a[1] + a[2] * a[2] + a[3] * a[3]).sqrt().max(1.0);
        for k in 1..4 {
            worst = worst.max((a[k] - b[k]).abs() / scale);
        }
    }
    println!(
        "{name}: {} samples, worst relative difference {worst:.2e}",
        ours.len()
    );
    assert!(worst < 1e-12, "{name}: {worst:e}");
}

#[test]
fn a_loader_written_from_the_docs_passes_tern_s_test_vectors_and_applies_as_apply_does() {
    let dir = tempfile::tempdir().unwrap();
    let (data, out) = run_on_files("campaigns/tern_2026.camp", dir.path());
    check_all(&out, 1);
    let measurement = data.join("26-03-02/12-10-00.CCR.csv");
    assert_applies_alike(
        &out.join("parameters/lin_0.toml"),
        &measurement,
        dir.path(),
        "lin_0",
    );
    assert_applies_alike(
        &out.join("calibration.toml"),
        &measurement,
        dir.path(),
        "calibration",
    );
}

#[test]
fn a_loader_written_from_the_docs_passes_mascot_s_test_vectors_and_applies_as_apply_does() {
    let dir = tempfile::tempdir().unwrap();
    let (data, out) = run_on_files("campaigns/mascot_2014.camp", dir.path());
    check_all(&out, 1);
    let measurement = data.join("14-01-14/14-42-36.CCR.csv");
    let linear = std::fs::read_dir(out.join("parameters"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().contains("14-01-14_14-42-36"))
        .expect("the linear file of 14-01-14 14:42:36");
    assert_applies_alike(&linear, &measurement, dir.path(), "mascot linear");
    assert_applies_alike(
        &out.join("calibration.toml"),
        &measurement,
        dir.path(),
        "mascot calibration",
    );
}
