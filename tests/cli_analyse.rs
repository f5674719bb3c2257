//! `fluxcamp analyse` as a user runs it: on files written in the measurement format, with
//! exit codes scripts can rely on and JSON that follows the results contract.

mod common;

use common::*;
use fluxcamp::data::{Measurement, write_measurement};
use fluxcamp::engine::{AxisMapping, Samples, decompose};
use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fluxcamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn write_file(dir: &Path, name: &str, samples: Samples) -> PathBuf {
    let path = dir.join(name);
    let measurement = Measurement {
        metadata: vec![("program".into(), "LIN11000XYZ.MAG".into())],
        samples,
        ignored_columns: vec![],
    };
    write_measurement(&measurement, std::fs::File::create(&path).unwrap()).unwrap();
    path
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The definition of one kind of entry (`linear`, `offset`, `frequency`) in the published
/// results schema, with its `$defs` beside it.
fn entry_schema(kind: &str) -> serde_json::Value {
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../docs/results.schema.json")).unwrap();
    let name = match kind {
        "linear" => "LinearResult",
        "offset" => "OffsetResult",
        _ => "FrequencyResult",
    };
    let mut entry = schema["$defs"][name].clone();
    assert!(entry.is_object(), "the schema defines {name}");
    entry["$defs"] = schema["$defs"].clone();
    entry
}

/// The same kind of entry as the results contract fluxcamp was given defines it.
fn contract_entry_schema(kind: &str) -> serde_json::Value {
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("fixtures/results_contract.schema.json")).unwrap();
    let mut entry = schema["$defs"][kind].clone();
    assert!(entry.is_object(), "the contract defines {kind}");
    entry["$defs"] = schema["$defs"].clone();
    entry
}

fn assert_valid(schema: &serde_json::Value, value: &serde_json::Value) {
    let validator = jsonschema::validator_for(schema).expect("the contract compiles");
    let errors: Vec<String> = validator
        .iter_errors(value)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn linear_text_prints_the_report_block() {
    let dir = tempfile::tempdir().unwrap();
    let samples = simulate(
        &lin_program(24.0),
        &mascot_like_phi(),
        &Matrix3::identity(),
        |t| quadratic_b_or(t, 1752.0),
        5,
    );
    let file = write_file(dir.path(), "lin.csv", samples);
    let out = fluxcamp(&["analyse", "linear", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    for expected in [
        "Transfermatrix Phi = R_nom rho omega sigma =",
        "+0.998496  +0.000000  +0.000000",
        "Fields applied for 22.0 s (dwell 24.0 s less the settle time)",
        "A polynomial offset trend of order 2",
        "xi_xy = +89°41'1\"",
        // Plain words unless asked for the Magnetsrode reports'.
        "Nominal Sensor Setup B_m = R_nom B_c",
        "Standard Deviation of used Raw Data Blocks [enT]:",
    ] {
        assert!(text.contains(expected), "missing `{expected}` in\n{text}");
    }
    let out = fluxcamp(&[
        "analyse",
        "linear",
        file.to_str().unwrap(),
        "--wording",
        "magnetsrode",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let magnetsrode = stdout(&out);
    for expected in [
        "Nominal Sensor Setup B_DUT = R_nom B_c",
        "Standard Deviation of used Raw Data Blocks [eng nT]:",
    ] {
        assert!(
            magnetsrode.contains(expected),
            "missing `{expected}` in\n{magnetsrode}"
        );
    }
}

#[test]
fn linear_json_follows_the_contract_and_recovers_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let mapping: AxisMapping = "X_m=-Z_c,Y_m=Y_c,Z_m=X_c".parse().unwrap();
    let r_nom = mapping.r_nom().unwrap();
    let phi = mascot_like_phi();
    let samples = simulate(
        &lin_program(24.0),
        &phi,
        &r_nom,
        |_| Vector3::new(31.6, 12.8, 7.1),
        6,
    );
    let file = write_file(dir.path(), "lin4.csv", samples);
    let out = fluxcamp(&[
        "analyse",
        "linear",
        file.to_str().unwrap(),
        "--mapping",
        "X_m=-Z_c, Y_m=Y_c, Z_m=X_c",
        "--format",
        "json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_valid(&entry_schema("linear"), &value);
    assert_valid(&contract_entry_schema("linear"), &value);
    // The contract really is checked: without a required field the entry is rejected.
    let mut incomplete = value.clone();
    incomplete.as_object_mut().unwrap().remove("sigma");
    for schema in [entry_schema("linear"), contract_entry_schema("linear")] {
        let validator = jsonschema::validator_for(&schema).unwrap();
        assert!(!validator.is_valid(&incomplete));
    }
    let truth = decompose(&phi, &r_nom).unwrap();
    for axis in 0..3 {
        let sigma = value["sigma"][axis].as_f64().unwrap();
        assert!((sigma - truth.sigma[axis]).abs() < 2e-6);
    }
    assert_eq!(
        value["r_nom"],
        serde_json::json!([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    );
    assert!((value["b_or_mean_nt"][0].as_f64().unwrap() - 31.6).abs() < 0.02);
}

#[test]
fn offset_json_follows_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let mut samples = Samples {
        position: Some(vec![]),
        ..Samples::default()
    };
    for (k, offset_seen) in [21.0, 17.0, 9.0, 6.0].iter().enumerate() {
        for i in 0..2000 {
            samples.t_s.push((k * 2000 + i) as f64 * 0.1);
            samples.field_nt.push(Vector3::zeros());
            samples.raw_ent.push(Vector3::repeat(*offset_seen));
            samples.t_sensor_c.push(16.0);
            samples.t_coil_c.push(18.0);
            samples.position.as_mut().unwrap().push(k as i64 + 1);
        }
    }
    let file = write_file(dir.path(), "off.csv", samples);
    let args = [
        "analyse",
        "offset",
        file.to_str().unwrap(),
        "--pair",
        "x=1/2",
        "--pair",
        "y=1/2",
        "--pair",
        "z=3/4",
    ];
    let out = fluxcamp(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_valid(&entry_schema("offset"), &value);
    assert_valid(&contract_entry_schema("offset"), &value);
    assert_eq!(value["offset_ent"], serde_json::json!([19.0, 19.0, 7.5]));
    assert_eq!(value["residual_ent"], serde_json::json!([2.0, 2.0, 1.5]));
    // The text says what its standard error leaves out: one file gives no offset's 1σ.
    let text = fluxcamp(&args);
    assert_eq!(text.status.code(), Some(0), "{}", stderr(&text));
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("Std. error, white [enT]"), "{text}");
    assert!(
        text.contains("the standard error takes the samples' scatter as white"),
        "{text}"
    );
    assert!(
        text.contains("Residual field is given in sensor coordinates"),
        "{text}"
    );
    let magnetsrode = fluxcamp(&[&args[..], &["--wording", "magnetsrode"]].concat());
    let magnetsrode = String::from_utf8_lossy(&magnetsrode.stdout);
    assert!(
        magnetsrode.contains("Residual field is given in actual DUT coordinates"),
        "{magnetsrode}"
    );
}

#[test]
fn offset_pair_that_does_not_flip_exits_1_and_names_the_positions() {
    let dir = tempfile::tempdir().unwrap();
    let mut samples = Samples {
        position: Some(vec![]),
        ..Samples::default()
    };
    for i in 0..400 {
        samples.t_s.push(i as f64 * 0.1);
        samples.field_nt.push(Vector3::zeros());
        samples.raw_ent.push(Vector3::zeros());
        samples.t_sensor_c.push(16.0);
        samples.t_coil_c.push(18.0);
        samples
            .position
            .as_mut()
            .unwrap()
            .push(1 + (i / 100) as i64);
    }
    let file = write_file(dir.path(), "off.csv", samples);
    let out = fluxcamp(&[
        "analyse",
        "offset",
        file.to_str().unwrap(),
        "--pair",
        "x=1/2",
        "--pair",
        "y=1/2",
        "--pair",
        "z=3/4",
        "--position",
        "3=X_m=-Z_c,Y_m=-Y_c,Z_m=-X_c",
        "--position",
        "4=X_m=-Z_c,Y_m=-Y_c,Z_m=-X_c",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("axis Z_m does not flip between positions 3"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_mapping_that_is_not_a_rotation_is_a_usage_error() {
    let out = fluxcamp(&[
        "analyse",
        "linear",
        "x.csv",
        "--mapping",
        "X_m=-X_c,Y_m=Y_c,Z_m=Z_c",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("determinant -1"), "{}", stderr(&out));
    let out = fluxcamp(&[
        "analyse",
        "linear",
        "x.csv",
        "--mapping",
        "X_m=X_c,Y_m=X_c,Z_m=Z_c",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("both use X_c"), "{}", stderr(&out));
}

#[test]
fn a_missing_pair_is_a_usage_error() {
    let out = fluxcamp(&[
        "analyse", "offset", "x.csv", "--pair", "x=1/2", "--pair", "y=1/2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("no --pair for axis z"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_malformed_file_exits_2_with_its_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,x,0,0,0\n").unwrap();
    let out = fluxcamp(&["analyse", "linear", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("bad.csv:3:6 (column `raw_y`): `x` is not a number"),
        "{}",
        stderr(&out)
    );
    let out = fluxcamp(&["analyse", "linear", "/nonexistent/file.csv"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn data_without_a_result_exit_1_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let program: Vec<_> = lin_program(24.0)
        .into_iter()
        .filter(|(_, f)| f.y == 0.0)
        .collect();
    let samples = simulate(
        &program,
        &mascot_like_phi(),
        &Matrix3::identity(),
        |_| Vector3::zeros(),
        9,
    );
    let file = write_file(dir.path(), "no_y.csv", samples);
    let out = fluxcamp(&["analyse", "linear", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("axis Y_c was never excited: Φ is undetermined"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn frequency_json_follows_the_contract() {
    use fluxcamp::data::twin::{FieldProgram, MeasurementSetup, Orientation, TwinTruth, simulate};
    use fluxcamp::plan::setups::box_rotation;
    let mut truth =
        TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    // A steady clock and exact frequencies: the bound below is the fit's precision, not the
    // clock's wander or the applied field's phase wander.
    truth.clock.wander_hz = 0.0;
    truth.coil.phase_wander_rad = 0.0;
    let setup = MeasurementSetup {
        file: "14-01-20\\10-00-00.CCR".into(),
        program: FieldProgram::Frequency {
            axis: fluxcamp::engine::CoilAxis::Y,
            amplitude_nt: 5000.0,
            frequencies_hz: vec![6.31, 3.98, 2.51, 1.0, 0.5, 0.2, 0.1],
            dwell_s: 60.0,
        },
        orientation: Orientation {
            position: None,
            coil_to_sensor: box_rotation(45.0, 126.0),
        },
        positions: std::collections::BTreeMap::new(),
        start_s: 0.0,
        sensor_temperature_c: (20.0, 20.0),
        coil_temperature_c: None,
    };
    let dir = tempfile::tempdir().unwrap();
    let file = write_file(dir.path(), "freq.csv", simulate(&truth, &setup, 3).unwrap());
    let out = fluxcamp(&[
        "analyse",
        "frequency",
        file.to_str().unwrap(),
        "--format",
        "json",
        "--method",
        "fit",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_valid(&entry_schema("frequency"), &value);
    assert_valid(&contract_entry_schema("frequency"), &value);
    assert_eq!(value["amplitudes"].as_array().unwrap().len(), 7);
    let fs = value["fs_mean_hz"].as_f64().unwrap();
    assert!((fs - truth.true_rate_at(20.0)).abs() < 2e-5, "{fs}");
    // A file without the applied frequency gives no frequency result.
    let lin = simulate(
        &truth,
        &MeasurementSetup {
            program: FieldProgram::ZeroField { duration_s: 60.0 },
            ..setup
        },
        1,
    )
    .unwrap();
    let file = write_file(dir.path(), "dc.csv", lin);
    let out = fluxcamp(&["analyse", "frequency", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("freq_hz"), "{}", stderr(&out));
}

/// A file in counts of 0.25 nT gives the sensor's σ under `--conversion 0.25`, and a quarter
/// of it without: the conversion is what turns counts into engineering nT.
#[test]
fn conversion_turns_counts_into_engineering_nanotesla() {
    let dir = tempfile::tempdir().unwrap();
    let phi = mascot_like_phi();
    let program = lin_program(24.0);
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    let mut samples = simulate(
        &program,
        &phi,
        &Matrix3::identity(),
        |t| quadratic_b_or(t, duration_s),
        7,
    );
    for raw in &mut samples.raw_ent {
        *raw /= 0.25;
    }
    let path = write_file(dir.path(), "counts.csv", samples);
    let file = path.to_str().unwrap();
    let truth = decompose(&phi, &Matrix3::identity()).unwrap().sigma;
    let sigma = |extra: &[&str]| -> Vector3<f64> {
        let mut args = vec!["analyse", "linear", file, "--format", "json"];
        args.extend_from_slice(extra);
        let out = fluxcamp(&args);
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        Vector3::from_fn(|i, _| v["sigma"][i].as_f64().unwrap())
    };
    // 0.05 enT of noise over ≈ 15 800 samples at ≈ 2700 nT rms: σ to 1.5·10⁻⁷; 2·10⁻⁶ is wide.
    assert!((sigma(&["--conversion", "0.25"]) - truth).amax() < 2e-6);
    assert!((sigma(&[]) - truth * 0.25).amax() < 1e-6);
    let out = fluxcamp(&["analyse", "linear", file, "--conversion", "-1"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a negative conversion is a usage error"
    );
}
