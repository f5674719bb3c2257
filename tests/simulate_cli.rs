//! `fluxcamp simulate` on the MASCOT campaign: deterministic bytes for any thread count,
//! files that read back to exactly the samples the twin made, and exit codes scripts rely on.

mod common;

use fluxcamp::check::check;
use fluxcamp::data::twin::{TwinTruth, simulate};
use fluxcamp::data::{DataRoot, DataSource};
use fluxcamp::interpret::simulate::setups_to_simulate;
use std::path::Path;
use std::process::Command;

fn simulate_into(out: &Path, threads: &str, seed: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "simulate",
            "campaigns/mascot_2014.camp",
            "--only-analysed",
            "--seed",
            seed,
            "--out",
        ])
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("the binary runs")
}

#[test]
fn the_same_seed_gives_the_same_bytes_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let out = simulate_into(&one, "1", "7");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(simulate_into(&two, "2", "7").status.code(), Some(0));
    let (a, b) = (common::read_tree(&one), common::read_tree(&two));
    // Every file an analysis of the campaign reads, and nothing half-written.
    assert_eq!(a.len(), 33);
    assert!(a.keys().all(|k| k.ends_with(".CCR.csv")), "{:?}", a.keys());
    assert!(a == b, "the bytes differ between 1 and 2 threads");
    let other = dir.path().join("other");
    assert_eq!(simulate_into(&other, "2", "8").status.code(), Some(0));
    assert_ne!(common::read_tree(&other), a);
}

#[test]
fn written_files_read_back_to_the_samples_the_twin_made() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(simulate_into(dir.path(), "2", "11").status.code(), Some(0));
    let campaign = check(&std::fs::read("campaigns/mascot_2014.camp").unwrap())
        .campaign
        .unwrap();
    let truth = TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let setups = setups_to_simulate(&plan, &truth, false).setups;
    let root = DataRoot::new(dir.path());
    for file in [
        "14-01-10\\17-37-32.CCR",
        "14-01-10\\16-25-52.CCR",
        "14-01-14\\10-32-56.CCR",
    ] {
        let setup = setups.iter().find(|s| s.file == file).unwrap();
        assert_eq!(
            root.load(file).unwrap(),
            simulate(&truth, setup, 11).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn a_campaign_that_does_not_check_is_not_simulated() {
    let dir = tempfile::tempdir().unwrap();
    let camp = dir.path().join("bad.camp");
    std::fs::write(
        &camp,
        "position 1 \"x\" { X_m = X_c, Y_m = X_c, Z_m = Z_c }\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["simulate"])
        .arg(&camp)
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn a_missing_twin_is_an_io_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "simulate",
            "campaigns/mascot_2014.camp",
            "--twin",
            "/nonexistent.twin.toml",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent.twin.toml"));
}

/// A twin of another instrument is refused before anything is written: the MASCOT twin records
/// at 10 Hz in counts of 1 nT, and the TERN campaign declares 128 Hz and 0.25 nT/count.
#[test]
fn a_twin_that_contradicts_the_campaign_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("data");
    for command in ["simulate", "run"] {
        let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .args([command, "campaigns/tern_2026.camp"])
            .args(["--twin", "campaigns/mascot_m1_fm.twin.toml", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{command}: {stderr}");
        assert!(
            stderr.contains("sample rate of 10 Hz, but the campaign declares 128 Hz"),
            "{command}: {stderr}"
        );
        assert!(!out.exists(), "{command} wrote nothing");
    }
}

/// Files the twin wrote stay simulated when a run reads them as a data root: the results, every
/// calibration file, the report and its banner say so, with the twin and its seed, and the
/// calibrated output of `apply` too; a file without the twin's header among them is counted as
/// recorded.
#[test]
fn files_the_twin_wrote_read_as_simulated() {
    let dir = tempfile::tempdir().unwrap();
    let (data, out) = (dir.path().join("data"), dir.path().join("out"));
    common::fluxcamp_ok([
        "simulate",
        "campaigns/tern_2026.camp",
        "--only-analysed",
        "--seed",
        "77",
        "--out",
        data.to_str().unwrap(),
    ]);
    // One file as a recorder would write it, without the twin's header.
    let recorded = data.join("26-03-02/09-10-00.CCR.csv");
    let text = std::fs::read_to_string(&recorded).unwrap();
    assert!(text.starts_with("# recorder: fluxcamp digital twin\n"));
    std::fs::write(&recorded, common::without_twin_header(&text)).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", "campaigns/tern_2026.camp", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let provenance = &results["campaign"]["data"];
    assert_eq!(provenance["kind"], "simulated_files", "{provenance}");
    assert_eq!(
        provenance["twins"],
        serde_json::json!([{
            "name": "TERN fluxgate magnetometer S2/EQM in a three-axis coil facility",
            "seed": 77
        }])
    );
    let analysed = results["campaign"]["data_sha256"]
        .as_object()
        .unwrap()
        .len();
    assert_eq!(provenance["recorded_files"], 1);
    assert_eq!(provenance["simulated_files"], analysed - 1);
    for entry in std::fs::read_dir(out.join("parameters")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\nsimulated = true\n"), "{}", path.display());
        assert!(
            text.contains("kind = \"simulated_files\""),
            "{}",
            path.display()
        );
    }
    let calibration = std::fs::read_to_string(out.join("calibration.toml")).unwrap();
    assert!(calibration.contains("\nsimulated = true\n"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("> **Simulated data.** The measurement files"),
        "{report:.2000}"
    );
    assert!(report.contains("seed 77"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("class=\"simulated\""));
    common::fluxcamp_ok([
        std::ffi::OsStr::new("apply"),
        out.join("parameters/lin_0.toml").as_os_str(),
        data.join("26-03-02/12-10-00.CCR.csv").as_os_str(),
        std::ffi::OsStr::new("--out"),
        dir.path().join("lin_0.csv").as_os_str(),
    ]);
    let calibrated = std::fs::read_to_string(dir.path().join("lin_0.csv")).unwrap();
    assert!(calibrated.contains("# SIMULATED"), "{calibrated:.400}");
}
