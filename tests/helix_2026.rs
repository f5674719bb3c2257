//! The third campaign, `campaigns/helix_2026.camp`: a magnetometer of two sensors (the inboard
//! one in columns of its own, on a bracket tilted 2°, with its own temperature channel), four
//! field ranges of their own counts (R3 calibrated in a rotating field) and a burst mode, run
//! on its twin (`helix_mag.twin.toml`, whose `parts` give every sensor and range its own
//! parameters). It
//! checks, plans, predicts, simulates and runs; its report and calibration.toml are
//! snapshots; and every sensor in every range gives back its own truth.
//!
//! Tolerances, each from the campaign's predicted 1σ (`plan --predict`: the statistical part
//! with the reproducibility of one run, the twin's facility being ideal), four times:
//! - σ and ξ of each linear run against the part's polynomials at the run's temperature: the
//!   run's own deviation (3·10⁻⁶ and 1.1″ rms) is its reproducibility;
//! - each thermal fit's coefficients against the part's polynomials.
//!
//! - each offset, and each offset's thermal fit, likewise with the residual field the
//!   sensor's own axes leak into it (the prediction's systematic `residual_field_leak`, from
//!   the twin's axes and residual field: ≈ 0.004 enT, the same in every run), which is an
//!   error of the normal/turned method itself, not noise.

use fluxcamp::data::twin::TwinTruth;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const CAMPAIGN: &str = "campaigns/helix_2026.camp";

fn fluxcamp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .unwrap()
}

/// The outputs of one run on the twin, made once and shared.
fn helix_run() -> &'static Path {
    static RUN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("helix_2026");
        common::run_ok(Path::new(CAMPAIGN), &out);
        out
    })
}

fn results() -> Value {
    serde_json::from_slice(&std::fs::read(helix_run().join("results.json")).unwrap()).unwrap()
}

fn truth() -> TwinTruth {
    TwinTruth::from_toml(include_str!("../campaigns/helix_mag.twin.toml")).unwrap()
}

/// The prediction, by step.
fn prediction() -> std::collections::BTreeMap<String, Value> {
    let (status, out, err) = common::plan_predict(Path::new(CAMPAIGN));
    assert_eq!(status, Some(0), "{err}");
    let p: Value = serde_json::from_str(&out).unwrap();
    p["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["id"].as_str().unwrap().to_owned(), s.clone()))
        .collect()
}

/// The twin's truth of the sensor and range `step` calibrated, as results.json names them.
fn part_truth(truth: &TwinTruth, results: &Value, step: &str) -> TwinTruth {
    let part = &results["parts"][step];
    let sensor = part["sensor"].as_str().unwrap();
    let index = usize::from(sensor == "inboard");
    truth
        .for_part(Some((index, sensor)), part["range"].as_str())
        .unwrap()
}

/// `√(a² + b²)` of the predicted statistical part and reproducibility of `key` in `step`.
fn predicted(step: &Value, key: &str, axis: usize) -> f64 {
    let part = |p: &str| step[p][key][axis].as_f64().unwrap_or(0.0);
    part("predicted").hypot(part("reproducibility"))
}

#[test]
fn the_helix_campaign_checks_plans_predicts_simulates_and_runs() {
    let text = std::fs::read_to_string(CAMPAIGN).unwrap();
    let checked = fluxcamp::check::check_str(&text);
    assert!(checked.diagnostics.is_empty(), "{:?}", checked.diagnostics);
    let results = results();
    assert_eq!(results["failures"], serde_json::json!([]));
    assert_eq!(results["linear"].as_array().unwrap().len(), 24);
    assert_eq!(results["offset"].as_array().unwrap().len(), 24);
    assert_eq!(results["thermal"].as_array().unwrap().len(), 16);
    // The burst-mode runs are held to 64 Hz, and their fitted f_s is the twin's clock there.
    let truth = truth();
    for f in results["frequency"].as_array().unwrap() {
        assert_eq!(results["parts"][f["id"].as_str().unwrap()]["mode"], "burst");
        let t = f["mean_sensor_temperature_c"].as_f64().unwrap();
        let want = truth.in_mode(64.0).true_rate_at(t);
        let got = f["fs_mean_hz"].as_f64().unwrap();
        assert!(
            (got - want).abs() < 1e-3,
            "{}: f_s {got} against {want}",
            f["id"]
        );
    }
    // The inboard sensor sits 1.5 °C warmer (the twin's `sensor_temperature_offset_c`), and
    // its steps read its own channel: each file's inboard mean is the outboard's plus 1.5 °C,
    // to the thermometer noise of the two means (10⁻⁶ °C here).
    let linear = |id: &str| {
        results["linear"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["id"] == id)
            .unwrap()["mean_sensor_temperature_c"]
            .as_f64()
            .unwrap()
    };
    for range in ["r0", "r3"] {
        for set_point in ["m20", "p50"] {
            let (ob, ib) = (
                linear(&format!("lin_ob_{range}_{set_point}")),
                linear(&format!("lin_ib_{range}_{set_point}")),
            );
            assert!(
                (ib - ob - 1.5).abs() < 1e-3,
                "{range} {set_point}: {ib} against {ob}"
            );
        }
    }
    // calibration.toml holds every sensor × range.
    let calibration: toml::Value =
        toml::from_str(&std::fs::read_to_string(helix_run().join("calibration.toml")).unwrap())
            .unwrap();
    let parts: Vec<&String> = calibration["parts"].as_table().unwrap().keys().collect();
    let mut expected = Vec::new();
    for sensor in ["inboard", "outboard"] {
        for range in ["R0", "R1", "R2", "R3"] {
            expected.push(format!("{sensor}/{range}"));
        }
    }
    assert_eq!(parts, expected.iter().collect::<Vec<_>>());
    assert_eq!(
        calibration["parts"]["inboard/R2"]["validity"]["sensor_channel"].as_str(),
        Some("T_IB")
    );
    assert_eq!(
        calibration["parts"]["inboard/R2"]["part"]["columns"]["raw"][0].as_str(),
        Some("raw_ib_x")
    );
    let report = std::fs::read_to_string(helix_run().join("report.md")).unwrap();
    common::assert_tables_are_whole(&report);
    insta::assert_snapshot!("helix_2026_report_md", report);
    insta::assert_snapshot!(
        "helix_2026_calibration_toml",
        std::fs::read_to_string(helix_run().join("calibration.toml")).unwrap()
    );
    // Its files, simulated with both sensors' columns in each range's counts, read back to
    // the same numbers.
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let simulated = fluxcamp(&["simulate", CAMPAIGN, "--out", data.to_str().unwrap()]);
    assert!(
        simulated.status.success(),
        "{}",
        String::from_utf8_lossy(&simulated.stderr)
    );
    let header = std::fs::read_to_string(data.join("26-06-08/09-05-00.CCR.csv")).unwrap();
    assert!(
        header.contains("t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,raw_ib_x,raw_ib_y,raw_ib_z,t_ib,t_elec\n"),
        "{}",
        &header[..400]
    );
    let recorded = dir.path().join("helix.camp");
    std::fs::write(
        &recorded,
        text.replace(
            "source twin 'helix_mag.twin.toml'",
            &format!("source data '{}'", data.display()),
        ),
    )
    .unwrap();
    // Every number but the 1σ parts, which for recorded data come from the residuals rather
    // than from the twin's noise model.
    let from_files = common::run_ok(&recorded, &dir.path().join("out"));
    let measured = |v: &Value| -> Value {
        let mut v = v.clone();
        for step in v.as_array_mut().unwrap() {
            for part in ["statistical", "reproducibility", "total"] {
                step.as_object_mut().unwrap().remove(part);
            }
        }
        v
    };
    for kind in ["linear", "offset", "thermal"] {
        assert_eq!(
            measured(&from_files[kind]),
            measured(&results[kind]),
            "{kind}"
        );
    }
}

#[test]
fn every_sensor_and_range_gives_back_its_own_truth() {
    let results = results();
    let truth = truth();
    let prediction = prediction();
    let mut compared = 0;
    for step in results["linear"].as_array().unwrap() {
        let id = step["id"].as_str().unwrap();
        let part = part_truth(&truth, &results, id);
        let t = step["mean_sensor_temperature_c"].as_f64().unwrap();
        let p = &prediction[id];
        let sigma = part.sigma_at(t);
        let xi = part.misalignment_at(t);
        let xi = [xi.xy_deg, xi.xz_deg, xi.yz_deg];
        for axis in 0..3 {
            let bound = 4.0 * predicted(p, "sigma_std", axis);
            let got = step["sigma"][axis].as_f64().unwrap();
            assert!(
                (got - sigma[axis]).abs() < bound,
                "{id} σ_{axis}: {got} against {} (4σ {bound:e})",
                sigma[axis]
            );
            let key = ["xy", "xz", "yz"][axis];
            let bound = 4.0 * predicted(p, "misalignment_std_deg", axis);
            let got = step["misalignment_deg"][key].as_f64().unwrap();
            assert!(
                (got - xi[axis]).abs() < bound,
                "{id} ξ_{key}: {got} against {} (4σ {bound:e})",
                xi[axis]
            );
            compared += 2;
        }
    }
    for step in results["offset"].as_array().unwrap() {
        let id = step["id"].as_str().unwrap();
        let t = step["mean_sensor_temperature_c"].as_f64().unwrap();
        let want = part_truth(&truth, &results, id).offset_at(t);
        let p = &prediction[id];
        for axis in 0..3 {
            let got = step["offset_ent"][axis].as_f64().unwrap();
            // The statistical part and the leak, whose quadrature the prediction's total is.
            let bound = 4.0 * p["total"]["offset_sem_ent"][axis].as_f64().unwrap();
            assert!(
                (got - want[axis]).abs() < bound,
                "{id} B_off,{axis}: {got} against {} (4σ {bound:e})",
                want[axis]
            );
            compared += 1;
        }
    }
    for fit in results["thermal"].as_array().unwrap() {
        let id = fit["id"].as_str().unwrap();
        let part = part_truth(&truth, &results, id);
        let p = &prediction[id];
        let keys: &[(&str, &[[f64; 2]; 3])] = match fit["kind"].as_str().unwrap() {
            "linear" => &[
                ("sigma", &part_poly(&part.sensor.sigma)),
                (
                    "misalignment_deg",
                    &part_poly(&part.sensor.misalignment_deg),
                ),
            ],
            _ => &[("b_off_ent", &part_poly(&part.sensor.offset_ent))],
        };
        // A fit against the electronics temperature: the truth's polynomials in it.
        let against = fit["temperature_channel"].as_str();
        let in_channel = |p: [[f64; 2]; 3]| match against {
            Some("T_ELEC") => p.map(|c| in_electronics(&truth, c)),
            None => p,
            Some(other) => panic!("{id}: against {other}"),
        };
        for (key, want) in keys {
            let want = &in_channel(**want);
            for axis in 0..3 {
                for k in 0..2 {
                    let std = |part: &str| {
                        p[part]["coefficient_std"][key][axis][k]
                            .as_f64()
                            .unwrap_or(0.0)
                    };
                    // An offset's fit takes its inputs' leak with it (the same in each).
                    let leak = p["systematic_components"]["residual_field_leak"][key][axis][k]
                        .as_f64()
                        .unwrap_or(0.0);
                    let bound = 4.0 * std("predicted").hypot(std("reproducibility")).hypot(leak);
                    let got = fit[key][axis][k].as_f64().unwrap();
                    assert!(
                        (got - want[axis][k]).abs() < bound,
                        "{id} {key}[{axis}][{k}]: {got} against {} (bound {bound:e})",
                        want[axis][k]
                    );
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 24 * 6 + 24 * 3 + 8 * 12 + 8 * 6);
}

/// A part's polynomials of order 1, per axis.
fn part_poly(p: &[Vec<f64>; 3]) -> [[f64; 2]; 3] {
    [0, 1, 2].map(|a| [p[a][0], p[a].get(1).copied().unwrap_or(0.0)])
}

/// `a + b T_sensor` as a polynomial in the electronics temperature T_ELEC, which the twin
/// holds at `ambient + above + coupling (T_sensor − ambient)`.
fn in_electronics(truth: &TwinTruth, [a, b]: [f64; 2]) -> [f64; 2] {
    let h = truth.housekeeping["t_elec"];
    let ambient = truth.thermal.ambient_c;
    [
        a + b * ambient - b * (ambient + h.above_ambient_c) / h.coupling,
        b / h.coupling,
    ]
}

/// Outboard range R0 is fitted against the electronics temperature T_ELEC: each input carries
/// its mean T_ELEC (the twin's thermistor, exact to rounding), the polynomials and the
/// calibration hold in it, and `apply` reads the file's `t_elec` as every sample's
/// temperature. With the sensor temperature written in its place, the calibrated field is off
/// by the sensitivity's change over the 3.65 °C between them (2.7·10⁻⁴ at +20 °C), which a
/// fit of the calibrated field against the applied one tells from the run's 3·10⁻⁶ scatter.
#[test]
fn a_part_fitted_against_the_electronics_temperature_holds_in_it() {
    let results = results();
    let truth = truth();
    for kind in ["linear", "offset"] {
        for step in results[kind].as_array().unwrap() {
            let id = step["id"].as_str().unwrap();
            let t_elec = step["housekeeping_temperature_c"]["T_ELEC"].as_f64();
            if !id.contains("_ob_r0_") {
                assert_eq!(t_elec, None, "{id} reads no T_ELEC");
                continue;
            }
            let sensor = step["mean_sensor_temperature_c"].as_f64().unwrap();
            let want = truth.housekeeping_at("t_elec", sensor).unwrap();
            assert!(
                (t_elec.unwrap() - want).abs() < 1e-9,
                "{id}: {t_elec:?} against {want}"
            );
        }
    }
    // Its fits are in T_ELEC's thermometer (0.3 °C), not the facility's (0.1 °C, T_OB's):
    // the intercept moves by −slope × 0.3 °C, the slope not at all; the run and the
    // prediction alike.
    let prediction = prediction();
    for fit in results["thermal"].as_array().unwrap() {
        let id = fit["id"].as_str().unwrap();
        // The run's at its own slope, the prediction's at the expected one (within 1 %).
        let components = [
            (&fit["systematic_components"], 1e-9),
            (&prediction[id]["systematic_components"], 1e-2),
        ];
        if fit["temperature_channel"].as_str() != Some("T_ELEC") {
            assert!(components[0].0.get("thermometer").is_some(), "{id}");
            continue;
        }
        let key = if fit["kind"] == "linear" {
            "sigma"
        } else {
            "b_off_ent"
        };
        for (c, relative) in components {
            assert!(c.get("thermometer").is_none(), "{id}: {c}");
            let moved = &c["thermometer T_ELEC"][key];
            for axis in 0..3 {
                let slope = fit[key][axis][1].as_f64().unwrap();
                let change = moved[axis][0].as_f64().unwrap();
                assert!(
                    (change + 0.3 * slope).abs() <= relative * 0.3 * slope.abs() + 1e-15,
                    "{id} {key}[{axis}]: {change} against {}",
                    -0.3 * slope
                );
                assert_eq!(moved[axis][1].as_f64(), Some(0.0), "{id}");
            }
        }
    }
    let calibration: toml::Value =
        toml::from_str(&std::fs::read_to_string(helix_run().join("calibration.toml")).unwrap())
            .unwrap();
    let r0 = &calibration["parts"]["outboard/R0"];
    assert_eq!(
        r0["validity"]["housekeeping_channel"].as_str(),
        Some("T_ELEC")
    );
    assert_eq!(
        r0["part"]["columns"]["temperature"].as_str(),
        Some("t_elec")
    );
    let range = r0["validity"]["sensor_temperature_range_c"]
        .as_array()
        .unwrap();
    // T_ELEC over the inputs at −20, +20 and +50 °C: 9.65 … 34.15 °C, widened by 0.5 °C.
    assert!(
        (range[0].as_float().unwrap() - 9.15).abs() < 0.01,
        "{range:?}"
    );
    assert!(
        (range[1].as_float().unwrap() - 34.65).abs() < 0.01,
        "{range:?}"
    );
    assert_eq!(
        calibration["parts"]["outboard/R1"]["validity"].get("housekeeping_channel"),
        None
    );

    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let simulated = fluxcamp(&["simulate", CAMPAIGN, "--out", data.to_str().unwrap()]);
    assert!(simulated.status.success());
    // lin_ob_r0_p20's file: both sensors, and the electronics thermistor.
    let file = data.join("26-06-09/08-35-00.CCR.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    let wrong = dir.path().join("wrong.csv");
    std::fs::write(&wrong, sensor_temperature_as_electronics(&text)).unwrap();
    let slope = |input: &Path, name: &str| -> f64 {
        let out = dir.path().join(name);
        let applied = fluxcamp(&[
            "apply",
            helix_run().join("calibration.toml").to_str().unwrap(),
            input.to_str().unwrap(),
            "--part",
            "outboard/R0",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            applied.status.success(),
            "{}",
            String::from_utf8_lossy(&applied.stderr)
        );
        let csv = std::fs::read_to_string(&out).unwrap();
        assert!(csv.contains("\nt,b_x,b_y,b_z,t_elec_c,"), "{}", &csv[..600]);
        relative_gain_x(&text, &csv)
    };
    let right = slope(&file, "right.csv");
    let with_sensor = slope(&wrong, "wrong_out.csv");
    eprintln!(
        "gain error on X: {right:e} with T_ELEC, {with_sensor:e} with the sensor temperature"
    );
    assert!(right.abs() < 3e-5, "gain error {right:e} in T_ELEC");
    assert!(
        (with_sensor - right).abs() > 1.5e-4,
        "{with_sensor:e} with the sensor temperature, {right:e} with T_ELEC"
    );
}

/// `text` (a measurement file) with each row's `t_elec` replaced by its `t_sensor`.
fn sensor_temperature_as_electronics(text: &str) -> String {
    let mut header: Vec<&str> = Vec::new();
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with('#') {
            out.push_str(line);
        } else if header.is_empty() {
            header = line.split(',').collect();
            out.push_str(line);
        } else {
            let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
            let mut fields: Vec<&str> = line.split(',').collect();
            fields[at("t_elec")] = fields[at("t_sensor")];
            out.push_str(&fields.join(","));
        }
        out.push('\n');
    }
    out
}

/// The least-squares slope of `b_x − fld_x` against `fld_x` over the samples of a settled
/// applied field (the same for the second before): the calibrated gain's relative error on X.
fn relative_gain_x(measurement: &str, applied: &str) -> f64 {
    let column = |text: &str, name: &str| -> Vec<f64> {
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let at = header.iter().position(|h| *h == name).unwrap();
        lines
            .map(|l| l.split(',').nth(at).unwrap().parse().unwrap())
            .collect()
    };
    let field = column(measurement, "fld_x");
    let b = column(applied, "b_x");
    let (mut sxy, mut sxx, mut sy, mut sx, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // 16 samples are a second at the normal rate.
    for (i, (f, b)) in field.iter().zip(&b).enumerate() {
        if f.abs() > 100.0 && i >= 16 && field[i - 16..i].iter().all(|g| g == f) {
            let d = b - f;
            sxy += f * d;
            sxx += f * f;
            sy += d;
            sx += f;
            n += 1.0;
        }
    }
    (sxy - sx * sy / n) / (sxx - sx * sx / n)
}

/// Each sensor and range is predicted, and its run's statistical 1σ stated, with its own
/// noise: range R3's white noise of 0.1 enT against R0's 0.01 makes the zero-field offset's
/// 1σ more than 5 times larger (6.8: the facility's turn disturbance and drift are the same
/// in both); with the first part's noise for all, the two would be equal.
#[test]
fn every_sensor_and_range_is_predicted_with_its_own_noise() {
    let prediction = prediction();
    let results = results();
    let offset = |id: &str| {
        results["offset"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .unwrap()["statistical"]["offset_sem_ent"]
            .clone()
    };
    for sensor in ["ob", "ib"] {
        let (r0, r3) = (
            format!("off_{sensor}_r0_p20"),
            format!("off_{sensor}_r3_p20"),
        );
        let sem = |id: &str| -> Vec<f64> {
            prediction[id]["predicted"]["offset_sem_ent"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        for (a, b) in sem(&r3).iter().zip(sem(&r0)) {
            assert!(*a > 5.0 * b, "{r3}: {a} against {r0}: {b}");
        }
        assert_eq!(offset(&r3), prediction[&r3]["predicted"]["offset_sem_ent"]);
    }
}

/// The outboard sensor aligned with the coils in range R2 (no misalignment, no mounting
/// error): the burst run's field along X_c reaches its X axis only. The campaign still runs
/// with exit 0; that step gives X's f_s and corner and none for Y and Z (before, the step
/// failed: "no segment gives the sampling frequency on axis y"), and the report says which
/// axes saw the field.
#[test]
fn a_frequency_run_that_one_axis_sees_runs_and_says_which() {
    let dir = tempfile::tempdir().unwrap();
    let twin = include_str!("../campaigns/helix_mag.twin.toml")
        .replace(
            "rotation = [[0.999956061, -0.007813414, -0.005179521], [0.007799815, 0.999966095, -0.002640477], [0.005199977, 0.002599962, 0.999983100]]",
            "rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
        )
        .replace(
            "misalignment_deg = [[89.946, 1.2e-04], [90.043, -7.0e-05], [89.972, 4.0e-05]]",
            "misalignment_deg = [[90.0], [90.0], [90.0]]",
        );
    assert!(twin.contains("[[90.0], [90.0], [90.0]]") && twin.contains("[[1.0, 0.0, 0.0]"));
    std::fs::write(dir.path().join("helix_mag.twin.toml"), twin).unwrap();
    let campaign = dir.path().join("helix.camp");
    std::fs::copy(CAMPAIGN, &campaign).unwrap();
    let results = common::run_ok(&campaign, &dir.path().join("out"));
    let step = results["frequency"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["id"] == "ac_ob_burst")
        .unwrap();
    for key in ["fs_hz", "f3db_hz", "fs_std_hz"] {
        assert!(step[key][0].is_number(), "{key}: {}", step[key]);
        assert!(
            step[key][1].is_null() && step[key][2].is_null(),
            "{key}: {}",
            step[key]
        );
    }
    assert_eq!(step["fs_mean_hz"], step["fs_hz"][0]);
    // Predicted as run: a statistical 1σ for X, none for the axes that see nothing.
    for key in ["fs_error_std_hz", "f3db_std_hz"] {
        let predicted = &step["statistical"][key];
        assert!(
            predicted[0].as_f64().is_some_and(|s| s > 0.0),
            "{key}: {predicted}"
        );
        assert!(
            predicted[1].is_null() && predicted[2].is_null(),
            "{key}: {predicted}"
        );
    }
    let notes = step["notes"].to_string();
    assert!(notes.contains("only axis x sees the field"), "{notes}");
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(
        report.contains("| Y | – (sees no field) |"),
        "the report says so"
    );
    // The inboard sensor, tilted on its bracket, still sees the field on every axis.
    let inboard = results["frequency"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["id"] == "ac_ib_burst")
        .unwrap();
    assert!(
        inboard["f3db_hz"]
            .as_array()
            .unwrap()
            .iter()
            .all(|v| v.is_number())
    );
}

/// The twin mounts the inboard sensor on its bracket: a thermal fit of the inboard sensor
/// (whose part carries no file) once gave the twin the identity for its mounting, so the
/// twin's inboard sensor sat untilted while the campaign said 2°, and its offsets, solved with
/// the tilted rotations, were off by the tilt's share of the residual field (0.012 enT).
#[test]
fn the_twin_mounts_the_inboard_sensor_on_its_bracket() {
    let text = std::fs::read_to_string(CAMPAIGN).unwrap();
    let campaign = fluxcamp::check::check_str(&text).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let mountings = fluxcamp::interpret::source::sensor_mountings(&plan);
    let bracket =
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), 2f64.to_radians());
    let inboard = mountings["inboard"];
    let turn = (inboard * bracket.matrix().transpose()).trace();
    let inverse_turn = (inboard * bracket.matrix()).trace();
    // One of the two senses of a 2° turn about Y_m, not the identity.
    assert!(
        (turn - 3.0).abs() < 1e-12 || (inverse_turn - 3.0).abs() < 1e-12,
        "{inboard}"
    );
    // And its fitted Φ (the raw output to the field in the bracket's nominal frame) holds no
    // 2° of it: the inboard part's error against its bracket is 0.4°.
    let results = results();
    for step in results["linear"].as_array().unwrap() {
        let id = step["id"].as_str().unwrap();
        if !id.contains("_ib_") {
            continue;
        }
        let phi = &step["phi"];
        let xz = phi[0][2].as_f64().unwrap();
        assert!(xz.abs() < 0.01, "{id}: Φ_xz {xz}");
    }
}
