//! CDF in and out, checked against an independent implementation: `apply --format cdf` read
//! back by cdflib (from PyPI) with every ISTP attribute present and the values bit for bit those
//! of `apply`'s CSV; measurement files written as CDF (by `simulate --format cdf`, and by
//! cdflib) giving the results their CSV gives. Needs python3 with numpy and cdflib; without them
//! the test fails, it does not skip.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::fluxcamp_ok;

fn path(p: &Path) -> String {
    p.to_str().expect("UTF-8").to_owned()
}

fn cdf_check(args: &[&str]) -> String {
    common::python_ok("tests/cdf_check.py", args, "numpy and cdflib")
}

/// TERN simulated (its analysed files) as CSV and as CDF with one seed, and run on each.
struct Tern {
    _dir: tempfile::TempDir,
    csv_data: PathBuf,
    cdf_data: PathBuf,
    csv_run: PathBuf,
    cdf_run: PathBuf,
}

fn tern() -> &'static Tern {
    static TERN: OnceLock<Tern> = OnceLock::new();
    TERN.get_or_init(|| {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let campaign = "campaigns/tern_2026.camp";
        let run = |format: &str| {
            let (data, out) = (
                dir.path().join(format),
                dir.path().join(format!("{format}-out")),
            );
            fluxcamp_ok([
                "simulate",
                campaign,
                "--only-analysed",
                "--format",
                format,
                "--out",
                &path(&data),
            ]);
            let ran = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
                .env("SOURCE_DATE_EPOCH", common::GENERATED_SECONDS.to_string())
                .args([
                    "run",
                    campaign,
                    "--data",
                    &path(&data),
                    "--out",
                    &path(&out),
                ])
                .output()
                .expect("fluxcamp runs");
            assert!(
                ran.status.success(),
                "{}",
                String::from_utf8_lossy(&ran.stderr)
            );
            (data, out)
        };
        let (csv_data, csv_run) = run("csv");
        let (cdf_data, cdf_run) = run("cdf");
        Tern {
            _dir: dir,
            csv_data,
            cdf_data,
            csv_run,
            cdf_run,
        }
    })
}

/// `value` with every fingerprint and the data root's path replaced by a mark: what differs
/// between the same samples in two formats.
fn normalised(value: &serde_json::Value, root: &str) -> serde_json::Value {
    use serde_json::Value;
    match value {
        Value::String(s) if s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit()) => {
            Value::String("<sha256>".into())
        }
        Value::String(s) => Value::String(s.replace(root, "<root>")),
        Value::Array(a) => Value::Array(a.iter().map(|v| normalised(v, root)).collect()),
        Value::Object(o) => Value::Object(
            o.iter()
                .map(|(k, v)| (k.clone(), normalised(v, root)))
                .collect(),
        ),
        other => other.clone(),
    }
}

#[test]
fn measurement_files_as_cdf_give_the_results_their_csv_gives() {
    let tern = tern();
    let read = |run: &Path| -> serde_json::Value {
        let text = std::fs::read_to_string(run.join("results.json")).expect("results.json");
        serde_json::from_str(&text).expect("JSON")
    };
    let (csv, cdf) = (read(&tern.csv_run), read(&tern.cdf_run));
    assert_eq!(
        normalised(&csv, &path(&tern.csv_data)),
        normalised(&cdf, &path(&tern.cdf_data)),
        "the same samples as CDF and as CSV give other results"
    );
    // The twin's own header travels in the CDF's global attributes: the run says simulated.
    let data = &cdf["campaign"]["data"];
    assert_eq!(data["kind"], "simulated_files", "{data}");
    assert_eq!(data["twins"][0]["seed"], 2014, "{data}");
    let calibration = std::fs::read_to_string(tern.cdf_run.join("calibration.toml")).unwrap();
    assert!(calibration.contains("simulated = true"), "{calibration}");
    // The files are CDF, not CSV under another name.
    let file = tern.cdf_data.join("26-03-02/09-10-00.CCR.cdf");
    let bytes = std::fs::read(&file).expect("a CDF measurement file");
    assert!(fluxcamp::data::cdf::is_cdf(&bytes));
    assert!(!tern.cdf_data.join("26-03-02/09-10-00.CCR.csv").exists());
}

/// `apply` of `calibration` to `input` as CSV and as CDF into `dir`; the two paths.
fn apply_both(calibration: &Path, input: &Path, dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    let (csv, cdf) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.cdf")),
    );
    for out in [&csv, &cdf] {
        fluxcamp_ok([
            "apply",
            &path(calibration),
            &path(input),
            "--out",
            &path(out),
        ]);
    }
    (csv, cdf)
}

#[test]
fn apply_writes_a_cdf_cdflib_reads_with_istp_attributes_and_the_csv_values() {
    let tern = tern();
    let dir = tempfile::tempdir().unwrap();
    let input = tern.csv_data.join("26-03-02/09-10-00.CCR.csv");
    // TERN's combined calibration: the field with its 1σ and quality.
    let (csv, cdf) = apply_both(
        &tern.csv_run.join("calibration.toml"),
        &input,
        dir.path(),
        "tern",
    );
    let said = cdf_check(&["product", &path(&cdf), &path(&csv), "2026-03-02T09:10:00Z"]);
    assert!(
        said.contains("b, b_std, b_std_facility, quality bit for bit"),
        "{said}"
    );
    // A linear step's file: the field alone.
    let step = tern.csv_run.join("parameters/lin_m20.toml");
    let input = tern.csv_data.join("26-03-02/09-10-00.CCR.csv");
    let (csv, cdf) = apply_both(&step, &input, dir.path(), "lin");
    let said = cdf_check(&["product", &path(&cdf), &path(&csv), "2026-03-02T09:10:00Z"]);
    assert!(said.contains("t, b bit for bit"), "{said}");
    // The same input as CDF gives the same samples.
    let cdf_input = tern.cdf_data.join("26-03-02/09-10-00.CCR.cdf");
    let (from_cdf, _) = apply_both(&step, &cdf_input, dir.path(), "lin-from-cdf");
    let body = |p: &Path| {
        let text = std::fs::read_to_string(p).unwrap();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&from_cdf), body(&csv));
}

#[test]
fn a_measurement_cdf_cdflib_wrote_is_read_as_the_csv_it_came_from() {
    let tern = tern();
    let dir = tempfile::tempdir().unwrap();
    let input = tern.csv_data.join("26-03-02/09-10-00.CCR.csv");
    let converted = dir.path().join("converted.cdf");
    cdf_check(&["to-cdf", &path(&input), &path(&converted)]);
    let calibration = tern.csv_run.join("calibration.toml");
    let (from_csv, _) = apply_both(&calibration, &input, dir.path(), "csv");
    let (from_cdflib, _) = apply_both(&calibration, &converted, dir.path(), "cdflib");
    let body = |p: &Path| {
        let text = std::fs::read_to_string(p).unwrap();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let (a, b) = (body(&from_csv), body(&from_cdflib));
    assert!(a.len() > 70_000, "{} rows", a.len());
    assert_eq!(
        a, b,
        "cdflib's CDF of the file calibrates otherwise than the file"
    );
}

#[test]
fn a_cdf_without_a_start_is_refused_and_start_places_it() {
    let tern = tern();
    let dir = tempfile::tempdir().unwrap();
    // The file without its `start_utc` line, as a recorder that does not write one.
    let text = std::fs::read_to_string(tern.csv_data.join("26-03-02/09-10-00.CCR.csv")).unwrap();
    let bare: String = text
        .lines()
        .filter(|l| !l.starts_with("# start_utc"))
        .map(|l| format!("{l}\n"))
        .collect();
    let input = dir.path().join("bare.csv");
    std::fs::write(&input, bare).unwrap();
    let calibration = path(&tern.csv_run.join("calibration.toml"));
    let out = dir.path().join("bare.cdf");
    let refused = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["apply", &calibration, &path(&input), "--out", &path(&out)])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--start"), "{stderr}");
    assert!(!out.exists(), "nothing is written");
    fluxcamp_ok([
        "apply",
        &calibration,
        &path(&input),
        "--out",
        &path(&out),
        "--start",
        "2026-03-02T09:10:00Z",
        "--attribute",
        "PI_name=A. Person",
    ]);
    let csv = dir.path().join("bare-values.csv");
    fluxcamp_ok(["apply", &calibration, &path(&input), "--out", &path(&csv)]);
    cdf_check(&["product", &path(&out), &path(&csv), "2026-03-02T09:10:00Z"]);
    let read = fluxcamp::data::cdf::read_cdf(&std::fs::read(&out).unwrap()).unwrap();
    let pi = read.global("PI_name").unwrap()[0]
        .data
        .as_text()
        .unwrap()
        .to_owned();
    assert_eq!(pi, "A. Person");
}

#[test]
fn samples_outside_the_validity_in_time_are_flagged() {
    let tern = tern();
    let dir = tempfile::tempdir().unwrap();
    // Valid from the day after the file was recorded (2026-03-02): every sample is before.
    let calibration = tern.csv_run.join("calibration.toml");
    let text = std::fs::read_to_string(&calibration).unwrap();
    let release = "[release]\n";
    assert!(
        text.contains(release),
        "calibration.toml has a [release] table"
    );
    let dated = text.replacen(
        release,
        "[release]\nvalid_from = \"2026-03-03\"\nvalid_to = \"2026-04-01\"\n",
        1,
    );
    let edited = dir.path().join("dated.toml");
    std::fs::write(&edited, dated).unwrap();
    let input = tern.csv_data.join("26-03-02/09-10-00.CCR.csv");
    let out = dir.path().join("dated.cdf");
    fluxcamp_ok(["apply", &path(&edited), &path(&input), "--out", &path(&out)]);
    let read = fluxcamp::data::cdf::read_cdf(&std::fs::read(&out).unwrap()).unwrap();
    let quality = read
        .variable("quality")
        .unwrap()
        .values
        .data
        .as_f64()
        .unwrap();
    assert!(
        quality.iter().all(|q| (*q as i64) & 2 == 2),
        "a file recorded the day before valid_from is outside the validity in time"
    );
}
