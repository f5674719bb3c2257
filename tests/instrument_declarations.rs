//! The instrument block reaches the numbers: data recorded in counts of 0.25 nT, made here
//! independently of the twin, come back with the right sensitivities under a campaign that
//! declares `conversion 0.25 nT/count`, and fail their step, naming both rates, under one that
//! declares another sample rate than the data have.
//!
//! The data: the LIN11000XYZ program (±1000 … ±11000 nT, 25 s per step) at 10 Hz on a sensor
//! with a MASCOT-like Φ in a position rotated 90° about Z, 0.05 enT white noise, written as
//! whole counts of 0.25 nT (quantisation adds 0.25/√12 = 0.072 nT rms). With about 4000 settled
//! samples per axis at an rms field of ≈ 7000 nT, σ is determined to ≈ 0.09 / (7000 · √4000)
//! ≈ 2·10⁻⁷: the 2·10⁻⁶ bound is ten standard deviations wide.

mod common;

use common::{lin_program, mascot_like_phi, quadratic_b_or, simulate};
use fluxcamp::data::{Measurement, write_measurement};
use fluxcamp::engine::{AxisMapping, decompose};
use std::path::Path;
use std::process::{Command, Output};

const CONVERSION_NT_PER_COUNT: f64 = 0.25;
const MAPPING: &str = "X_m=Y_c,Y_m=-X_c,Z_m=Z_c";

/// A campaign for the data below, declaring `sample_rate` and `conversion` as given.
fn campaign(sample_rate: &str, conversion: &str) -> String {
    format!(
        r#"campaign "Declarations reach the numbers" {{
    sensor "S2"
    source data 'data'
}}
instrument {{
    sample_rate {sample_rate}
    conversion {conversion}
    channel TS sensor
    channel TC coil
}}
position A "Rotated about Z" {{
    X_m = Y_c, Y_m = -X_c, Z_m = Z_c
}}
program LIN11000XYZ.MAG linearity {{
    axes X_c Y_c Z_c
    levels ±1000 nT to ±11000 nT step 2000 nT
    dwell 25 s, zero between
}}
day 2026-03-02 {{
    position A
    data {{
        '26-03-02\10-00-00.CCR'  LIN11000XYZ.MAG
    }}
}}
linear lin "Calibration on 3 Linear Axes" {{
    file '26-03-02\10-00-00.CCR'
    offset_trend order 2
    settle 2 s
}}
"#
    )
}

/// Writes the independent LIN measurement into `root` as whole counts of 0.25 nT, and returns
/// the true sensitivities.
fn write_data(root: &Path) -> [f64; 3] {
    let mapping: AxisMapping = MAPPING.parse().unwrap();
    let r_nom = mapping.r_nom().unwrap();
    let phi = mascot_like_phi();
    let program = lin_program(25.0);
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    let mut samples = simulate(
        &program,
        &phi,
        &r_nom,
        |t| quadratic_b_or(t, duration_s),
        26,
    );
    for raw in &mut samples.raw_ent {
        *raw = raw.map(|ent| (ent / CONVERSION_NT_PER_COUNT).round());
    }
    let dir = root.join("26-03-02");
    std::fs::create_dir_all(&dir).unwrap();
    let file = std::fs::File::create(dir.join("10-00-00.CCR.csv")).unwrap();
    let measurement = Measurement {
        metadata: vec![("recorder".into(), "counts of 0.25 nT".into())],
        samples,
        ignored_columns: vec![],
    };
    write_measurement(&measurement, std::io::BufWriter::new(file)).unwrap();
    let truth = decompose(&phi, &r_nom).unwrap();
    [truth.sigma.x, truth.sigma.y, truth.sigma.z]
}

fn run(dir: &Path, campaign_text: &str) -> (Output, Option<serde_json::Value>) {
    let path = dir.join("campaign.camp");
    std::fs::write(&path, campaign_text).unwrap();
    let out = dir.join("out");
    let output = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .current_dir(dir)
        .output()
        .unwrap();
    let results = std::fs::read(out.join("results.json"))
        .ok()
        .map(|b| serde_json::from_slice(&b).unwrap());
    (output, results)
}

#[test]
fn counts_of_a_quarter_nanotesla_give_the_true_sensitivities() {
    let dir = tempfile::tempdir().unwrap();
    let truth = write_data(&dir.path().join("data"));
    let (output, results) = run(dir.path(), &campaign("10 Hz", "0.25 nT/count"));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    let results = results.unwrap();
    let sigma = &results["linear"][0]["sigma"];
    for axis in 0..3 {
        let got = sigma[axis].as_f64().unwrap();
        assert!(
            (got - truth[axis]).abs() < 2e-6,
            "σ_{axis} = {got}, truth {}",
            truth[axis]
        );
    }

    // The same files read as counts of 1 nT would give σ ≈ 0.25: the declaration is what
    // makes the difference, so it must be the one the numbers used.
    let (output, results) = run(dir.path(), &campaign("10 Hz", "1.0 nT/count"));
    assert_eq!(output.status.code(), Some(0));
    let sigma_x = results.unwrap()["linear"][0]["sigma"][0].as_f64().unwrap();
    assert!((sigma_x - 0.25 * truth[0]).abs() < 1e-5, "{sigma_x}");
}

#[test]
fn data_at_another_rate_than_declared_fail_their_step_naming_both_rates() {
    let dir = tempfile::tempdir().unwrap();
    write_data(&dir.path().join("data"));
    let (output, results) = run(dir.path(), &campaign("128 Hz", "0.25 nT/count"));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{stderr}");
    let results = results.unwrap();
    assert_eq!(results["linear"].as_array().unwrap().len(), 0);
    let error = results["failures"][0]["error"].as_str().unwrap();
    assert!(
        error.contains("10 Hz") && error.contains("128 Hz"),
        "the message names both rates: {error}"
    );
    assert!(stderr.contains("failed lin"), "{stderr}");
}
