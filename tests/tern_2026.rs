//! The second campaign, `campaigns/tern_2026.camp`: another instrument (128 Hz, counts of
//! 0.25 nT, a nominal mounting turned 90° about Z, channels TS_SENS and TC_COIL), every kind
//! of analysis and the three thermal fits, run on its own twin (`tern_fgm.twin.toml`). Its
//! report and results are snapshots, and the run must give back the twin's truth.
//!
//! Tolerances, from the twin's noise and effects (0.1 enT white noise, 1/f below 0.05 Hz,
//! 0.1 enT of field-dependent noise at 50 000 nT correlated over 1 s, 0.5 nT drift over 180 min,
//! a 0.5° mounting error, a residual field of 2.5 nT):
//! - σ of one LIN run: 11 520 settled samples per axis at an rms field of 28 700 nT determine
//!   it to 0.1 / (28 700 · √11 520) ≈ 3·10⁻⁸ against the white part; the field-dependent part
//!   leaves each 9 s block mean 0.1 (L / 50 000) √(2 · 1 s / 9 s) ≈ 0.05 L / 50 000 enT, so
//!   over the ten blocks of an axis ≈ 3·10⁻⁷; the drift's part a quadratic trend cannot follow
//!   and the nonlinearity's leakage through the settle time add ≈ 10⁻⁷. Bound 1·10⁻⁶ (each
//!   run against its own σ: the polynomial plus the run's deviation).
//!   Misalignment angles and the mounting error likewise: 0.01″ from the noise, bound 1″.
//! - An offset: four times the run's total 1σ, its statistical part (the 1/f noise shared by
//!   a pair's means, the turn disturbances, the drift between a pair's visits: 0.008 enT) and
//!   the residual field its axes keep (`residual_field_leak`, ≤ 0.0064 enT), for each run and
//!   for the fitted polynomial at each input's temperature.
//! - f_s of one axis: the scatter of the segments' estimates over √(segments used), three
//!   times. The corner f_3dB of the boxcar is 0.442 946 f_s: the fitted polynomial has the
//!   true clock's coefficients times that, the slope within four standard deviations of a
//!   line through three steps whose corners scatter as their three axes do (≈ 10⁻⁴ Hz, so the
//!   clock's 0.3 ppm/°C is resolved to about a fifth), and the constant likewise, plus its lift
//!   by the normalisation to the three lowest frequencies, whose gain is 1 − ε: 2 ε f_3dB.

mod common;

use fluxcamp::data::twin::truth::polynomial;
use fluxcamp::data::twin::{TwinTruth, run_deviation};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The boxcar's −3 dB point in units of the sampling frequency.
const BOXCAR_CORNER: f64 = 0.442_946_470_689_452_3;

/// `fluxcamp run campaigns/tern_2026.camp` with `args`, into `out`, which must exit 0.
fn run_into(args: &[&str], out: &Path) {
    let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", "campaigns/tern_2026.camp"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// The outputs of one run of the campaign on its twin, made once and shared.
fn tern_run() -> &'static Path {
    static RUN: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tern_2026");
        run_into(&["--seed", "2026"], &out);
        out
    })
}

fn results() -> Value {
    serde_json::from_slice(&std::fs::read(tern_run().join("results.json")).unwrap()).unwrap()
}

fn truth() -> TwinTruth {
    TwinTruth::from_toml(include_str!("../campaigns/tern_fgm.twin.toml")).unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn step<'a>(results: &'a Value, kind: &str, id: &str) -> &'a Value {
    results[kind]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == id)
        .unwrap_or_else(|| panic!("no {kind} result {id}"))
}

#[test]
fn the_tern_report_and_results_are_stable() {
    let report = std::fs::read_to_string(tern_run().join("report.md")).unwrap();
    common::assert_tables_are_whole(&report);
    // The campaign's own words, not MASCOT's.
    assert!(report.contains("| TS_SENS, TC_COIL | Sensor and coil system temperature channels"));
    assert!(report.contains("ADC counts × the nominal 0.25 nT/count"));
    assert!(!report.contains("T59") && !report.contains("T29"));
    assert!(report.contains("on X_c only"));
    let figures = std::fs::read_dir(tern_run().join("figures"))
        .unwrap()
        .count();
    assert!(figures >= 30, "{figures} figures");
    for entry in std::fs::read_dir(tern_run().join("figures")).unwrap() {
        let svg = std::fs::read_to_string(entry.unwrap().path()).unwrap();
        assert!(!svg.contains("T59") && !svg.contains("T29"));
    }
    // An offset's table gives its 1σ beside the white standard error, ten times smaller here:
    // the report reads as the results' total, with the residual-field leak it holds named.
    let off = step(&results(), "offset", "off_m20").clone();
    let total = off["total"]["offset_sem_ent"][0].as_f64().unwrap();
    let white = off["offset_sem_ent"][0].as_f64().unwrap();
    assert!(total > 5.0 * white, "{total} against {white}");
    let row = format!(
        "| X | {:.2} | {:.3} | {:.4} | {:.4} |",
        off["offset_ent"][0].as_f64().unwrap(),
        off["offset_std_ent"][0].as_f64().unwrap(),
        white,
        total
    );
    assert!(report.contains(&row), "{row}");
    assert!(report.contains("The 1σ holds the residual field the sensor's own axes keep"));
    insta::assert_snapshot!("tern_2026_report_md", report);
    let results = std::fs::read_to_string(tern_run().join("results.json")).unwrap();
    insta::assert_snapshot!("tern_2026_results_json", results);
    // The thermal fits' `reported` values are the twin's truth: each coefficient is within
    // half its last digit plus 3σ of the fit.
    let parsed: serde_json::Value = serde_json::from_str(&results).unwrap();
    let comparison = parsed["comparison"].as_array().unwrap();
    assert_eq!(
        comparison.len(),
        21,
        "3 + 3 two-coefficient σ and ξ, 3 three-coefficient offsets"
    );
    for e in comparison {
        assert!(e["sigma"].as_f64().is_some_and(|s| s > 0.0), "{e}");
        assert_eq!(e["within"], true, "{e}");
    }
}

#[test]
fn every_step_runs_at_its_set_point() {
    let r = results();
    for (kind, id, set_point_c) in [
        ("linear", "lin_m20", -20.0),
        ("linear", "lin_0", 0.0),
        ("linear", "lin_20", 20.0),
        ("linear", "lin_40", 40.0),
        ("offset", "off_m20", -20.0),
        ("offset", "off_40", 40.0),
        ("frequency", "ac_m20", -20.0),
        ("frequency", "ac_40", 40.0),
    ] {
        let t = step(&r, kind, id)["mean_sensor_temperature_c"]
            .as_f64()
            .unwrap();
        assert!((t - set_point_c).abs() < 0.5, "{id}: {t} °C");
    }
    assert!(r["failures"].as_array().unwrap().is_empty());
}

#[test]
fn the_linear_runs_and_their_thermal_fit_give_back_the_twin() {
    // Each run gives back its own σ and ξ: the polynomials at its temperature plus the run's
    // own deviation (sensor.run_scatter_*, 3·10⁻⁶ and 1.1″ rms), within 1·10⁻⁶ and 1″.
    let r = results();
    let truth = truth();
    let mounting = truth.mounting_rotation(None);
    for id in ["lin_m20", "lin_0", "lin_20", "lin_40"] {
        let s = step(&r, "linear", id);
        let t = s["mean_sensor_temperature_c"].as_f64().unwrap();
        let sigma = f64s(&s["sigma"]);
        let deviation = run_deviation(&truth, s["file"].as_str().unwrap(), 2026);
        let sigma_truth = truth.sigma_at(t) + nalgebra::Vector3::from(deviation.sigma);
        for axis in 0..3 {
            assert!(
                (sigma[axis] - sigma_truth[axis]).abs() < 1e-6,
                "{id} σ_{axis}: {} against {}",
                sigma[axis],
                sigma_truth[axis]
            );
        }
        let xi = truth.misalignment_at(t);
        let d = deviation.misalignment_deg;
        for (key, want) in [
            ("xy", xi.xy_deg + d[0]),
            ("xz", xi.xz_deg + d[1]),
            ("yz", xi.yz_deg + d[2]),
        ] {
            let got = s["misalignment_deg"][key].as_f64().unwrap();
            assert!((got - want).abs() * 3600.0 < 1.0, "{id} ξ_{key}: {got}");
        }
        // The rotation relative to the nominal mounting is the bracket's error, in every run.
        let m = &s["mounting_rotation"];
        for row in 0..3 {
            for col in 0..3 {
                let got = m[row][col].as_f64().unwrap();
                assert!(
                    (got - mounting[(row, col)]).abs() < 5e-6,
                    "{id} R_nom ρ [{row}][{col}]"
                );
            }
        }
    }
    // The thermal fit through four runs at -20, 0, 20, 40 °C, each off the polynomial by its
    // own deviation of rms s: its constant term (at 0 °C, near the runs' mean of 10 °C) is
    // off by ≈ s/2 rms, its slope by s/√2000 °C². Bounds: 4 of those, plus the fit's 1·10⁻⁶
    // (0.03·10⁻⁶ per °C) of noise.
    let th = step(&r, "thermal", "th_lin");
    let spread_c2: f64 = [-20.0f64, 0.0, 20.0, 40.0]
        .iter()
        .map(|t| (t - 10.0).powi(2))
        .sum();
    for axis in 0..3 {
        let s_sigma = truth.sensor.run_scatter_sigma[axis];
        let fitted = f64s(&th["sigma"][axis]);
        let true_poly = &truth.sensor.sigma[axis];
        assert!(
            (fitted[0] - true_poly[0]).abs() < 4.0 * s_sigma / 2.0 + 1e-6,
            "σ_0,{axis}"
        );
        assert!(
            (fitted[1] - true_poly[1]).abs() < 4.0 * s_sigma / spread_c2.sqrt() + 3e-8,
            "σ_1,{axis}"
        );
        let s_xi = truth.sensor.run_scatter_misalignment_deg[axis] * 3600.0;
        let fitted = f64s(&th["misalignment_deg"][axis]);
        let true_poly = &truth.sensor.misalignment_deg[axis];
        assert!(
            (fitted[0] - true_poly[0]).abs() * 3600.0 < 4.0 * s_xi / 2.0 + 1.0,
            "ξ_0,{axis}"
        );
        assert!(
            (fitted[1] - true_poly[1]).abs() * 3600.0 < 4.0 * s_xi / spread_c2.sqrt() + 1.0 / 30.0,
            "ξ_1,{axis}"
        );
    }
}

#[test]
fn the_offset_runs_and_their_thermal_fit_give_back_the_twin() {
    let r = results();
    let truth = truth();
    let th = step(&r, "thermal", "th_off");
    let fitted: Vec<Vec<f64>> = (0..3).map(|a| f64s(&th["b_off_ent"][a])).collect();
    for id in ["off_m20", "off_0", "off_20", "off_40"] {
        let s = step(&r, "offset", id);
        let t = s["mean_sensor_temperature_c"].as_f64().unwrap();
        let offset = f64s(&s["offset_ent"]);
        let want = truth.offset_at(t);
        for axis in 0..3 {
            // The run's total: the statistical part and the residual field its axes keep.
            let bound = 4.0 * s["total"]["offset_sem_ent"][axis].as_f64().unwrap();
            assert!(
                (offset[axis] - want[axis]).abs() < bound,
                "{id} B_off,{axis}: {} against {} (4σ {bound:e})",
                offset[axis],
                want[axis]
            );
            // A least-squares fit is no further from the truth at an input than the input.
            let at_t = polynomial(&fitted[axis], t);
            assert!(
                (at_t - want[axis]).abs() < bound,
                "th_off at {t} °C, axis {axis}: {at_t} against {} (4σ {bound:e})",
                want[axis]
            );
        }
    }
    assert_eq!(fitted[0].len(), 3, "an order-2 fit");
}

#[test]
fn the_frequency_runs_and_their_thermal_fit_give_back_the_twin() {
    let r = results();
    let truth = truth();
    for id in ["ac_m20", "ac_20", "ac_40"] {
        let s = step(&r, "frequency", id);
        let t = s["mean_sensor_temperature_c"].as_f64().unwrap();
        let want = truth.true_rate_at(t);
        let fs = f64s(&s["fs_hz"]);
        let fs_std = f64s(&s["fs_std_hz"]);
        for axis in 0..3 {
            let used = s["amplitudes"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|a| a["excluded"][["x", "y", "z"][axis]].is_null())
                .count();
            let bound = 3.0 * fs_std[axis] / (used as f64).sqrt() + 1e-7;
            assert!(
                (fs[axis] - want).abs() < bound,
                "{id} f_s,{axis}: {} against {want} (bound {bound:e})",
                fs[axis]
            );
        }
    }
    // The boxcar's corner over the true clock, lifted by the normalisation to the plateau of
    // the three lowest frequencies (0.5, 1 and 2 Hz), whose gain is 1 − ε.
    let sinc = |x: f64| (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x);
    let rate = truth.true_rate_at(0.0);
    let epsilon = 1.0 - [0.5, 1.0, 2.0].map(|f| sinc(f / rate)).iter().sum::<f64>() / 3.0;
    // The noise of one step's corner, pooled from the scatter of its three axes about their
    // mean (the three share one truth): 6 degrees of freedom.
    let steps: Vec<(f64, Vec<f64>)> = ["ac_m20", "ac_20", "ac_40"]
        .iter()
        .map(|id| {
            let s = step(&r, "frequency", id);
            (
                s["mean_sensor_temperature_c"].as_f64().unwrap(),
                f64s(&s["f3db_hz"]),
            )
        })
        .collect();
    let squares: f64 = steps
        .iter()
        .map(|(_, f)| {
            let mean = f.iter().sum::<f64>() / 3.0;
            f.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
        })
        .sum();
    let noise_hz = (squares / 6.0).sqrt();
    let mean_t = steps.iter().map(|(t, _)| t).sum::<f64>() / 3.0;
    let sxx: f64 = steps.iter().map(|(t, _)| (t - mean_t).powi(2)).sum();
    let slope_bound = 4.0 * noise_hz / sxx.sqrt();
    let intercept_noise = 4.0 * noise_hz * (1.0 / 3.0 + mean_t * mean_t / sxx).sqrt();
    let th = step(&r, "thermal", "th_ac");
    let true_clock = &truth.clock.true_rate_hz;
    for axis in 0..3 {
        let fitted = f64s(&th["f3db_hz"][axis]);
        let corner = BOXCAR_CORNER * true_clock[0];
        let bound = 2.0 * epsilon * corner + intercept_noise;
        assert!(
            (fitted[0] - corner).abs() < bound,
            "f_3dB,0,{axis}: {} against {corner} (bound {bound:e}, ε = {epsilon:e})",
            fitted[0]
        );
        let slope = BOXCAR_CORNER * true_clock[1];
        assert!(
            (fitted[1] - slope).abs() < slope_bound,
            "f_3dB,1,{axis}: {} against {slope} (bound {slope_bound:e})",
            fitted[1]
        );
    }
    assert!(
        noise_hz < 1e-3,
        "the corner of one step to a millihertz: {noise_hz}"
    );
}

/// The thermal frequency fit gives back the clock's drift with temperature, f_s(T) (the twin's
/// `true_rate_hz`, 3.84·10⁻⁵ Hz/°C): its constant and slope within 4σ, σ propagated from each
/// step's stated 1σ of its weighted f_s (`fs_mean_std_hz`) through the straight line's
/// least squares (a 1-in-16 000 miss for a normal error). Before, the fit gave the mean only.
#[test]
fn the_thermal_frequency_fit_gives_back_the_clocks_drift() {
    let r = results();
    let truth = truth();
    let steps: Vec<(f64, f64)> = ["ac_m20", "ac_20", "ac_40"]
        .iter()
        .map(|id| {
            let s = step(&r, "frequency", id);
            (
                s["mean_sensor_temperature_c"].as_f64().unwrap(),
                s["fs_mean_std_hz"].as_f64().unwrap(),
            )
        })
        .collect();
    let mean_t = steps.iter().map(|(t, _)| t).sum::<f64>() / 3.0;
    let sxx: f64 = steps.iter().map(|(t, _)| (t - mean_t).powi(2)).sum();
    let slope_sigma = steps
        .iter()
        .map(|(t, s)| ((t - mean_t) * s).powi(2))
        .sum::<f64>()
        .sqrt()
        / sxx;
    // The constant is the line at 0 °C: the mean's 1σ and the slope's carried from mean_t.
    let mean_sigma = steps.iter().map(|(_, s)| s * s).sum::<f64>().sqrt() / 3.0;
    let constant_sigma = mean_sigma.hypot(mean_t * slope_sigma);
    let th = step(&r, "thermal", "th_ac");
    let fitted = f64s(&th["sample_rate_hz"]);
    let true_clock = &truth.clock.true_rate_hz;
    assert!(
        (fitted[1] - true_clock[1]).abs() < 4.0 * slope_sigma,
        "slope {} against {} (1σ {slope_sigma:e})",
        fitted[1],
        true_clock[1]
    );
    assert!(
        (fitted[0] - true_clock[0]).abs() < 4.0 * constant_sigma,
        "f_s(0 °C) {} against {} (1σ {constant_sigma:e})",
        fitted[0],
        true_clock[0]
    );
    let calibration: toml::Value =
        toml::from_str(&std::fs::read_to_string(tern_run().join("calibration.toml")).unwrap())
            .unwrap();
    let written: Vec<f64> = calibration["sample_rate"]["coefficients_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    assert_eq!(written, fitted, "calibration.toml carries f_s(T)");
}

/// The twin writes its files in counts of the campaign's 0.25 nT; read back under the
/// campaign's conversion they give the very results of the run on the twin itself.
#[test]
fn its_files_in_counts_read_back_to_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let simulated = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["simulate", "campaigns/tern_2026.camp", "--seed", "2026"])
        .args(["--only-analysed", "--out"])
        .arg(&data)
        .output()
        .unwrap();
    assert_eq!(simulated.status.code(), Some(0));
    let text = std::fs::read_to_string(data.join("26-03-02/09-10-00.CCR.csv")).unwrap();
    assert!(text.contains("# twin: TERN fluxgate magnetometer"));
    let out = dir.path().join("out");
    run_into(&["--data", data.to_str().unwrap()], &out);
    let mut from_files: Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let mut from_twin = results();
    // The run on the twin predicts each step's statistical 1σ and its reproducibility from the
    // twin's noise model; files carry none (and TERN declares none), so the run on them takes
    // both from the data (the fits' residuals, the runs' scatter about the thermal fits), and
    // they and the total differ. The facility's part is the same in both.
    assert!(from_files.get("noise_model").is_none());
    assert!(from_twin["noise_model"].is_object());
    for kind in ["linear", "offset", "frequency", "thermal"] {
        let entries = from_twin[kind].as_array_mut().unwrap();
        // Every step of every kind is predicted.
        assert!(
            entries.iter().all(|e| e["statistical"].is_object()),
            "{kind}"
        );
        for entry in entries {
            for part in ["statistical", "reproducibility", "total"] {
                entry.as_object_mut().unwrap().remove(part);
            }
        }
        let files = from_files[kind].as_array_mut().unwrap();
        for entry in files.iter_mut() {
            assert!(
                entry["systematic"].is_object(),
                "{kind}: the facility's part"
            );
            if kind != "frequency" && entry["kind"] != "frequency" {
                assert_eq!(
                    entry["statistical"]["basis"], "residuals",
                    "{kind}: the data's own statistical part"
                );
            }
            for part in ["statistical", "reproducibility", "total"] {
                entry.as_object_mut().unwrap().remove(part);
            }
        }
        assert_eq!(from_files[kind], from_twin[kind], "{kind}");
    }
}

/// A printed value the run does not reproduce, with no explanation, is a finding: the run
/// warns of it by name, counts it in its JSON summary, and the report lists it first.
#[test]
fn an_unexplained_deviation_from_a_printed_value_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let campaign_dir = dir.path().join("campaign");
    std::fs::create_dir(&campaign_dir).unwrap();
    for f in ["tern_2026.camp", "tern_fgm.twin.toml"] {
        std::fs::copy(Path::new("campaigns").join(f), campaign_dir.join(f)).unwrap();
    }
    let camp = campaign_dir.join("tern_2026.camp");
    let text = std::fs::read_to_string(&camp).unwrap();
    // σ_x at 0 °C off by 10⁻⁴, forty times its tolerance.
    let wrong = text.replace("sigma [0.99210, 3.1e-5]", "sigma [0.99220, 3.1e-5]");
    assert_ne!(wrong, text);
    std::fs::write(&camp, wrong).unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", "--format", "json", "--seed", "2026", "--out"])
        .arg(&out)
        .arg(&camp)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("warning: th_lin sigma.x.c0: printed 0.99220, reproduced 0.99209"),
        "{stderr}"
    );
    assert!(
        stderr
            .contains("20 within tolerance, 0 outside with an explanation, 1 outside unexplained"),
        "{stderr}"
    );
    let summary: Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["comparison"]["unexplained"], 1);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let unexplained = report
        .split("**Unexplained deviations.**")
        .nth(1)
        .expect("the report lists the unexplained deviation");
    assert!(
        unexplained.contains("| `th_lin` | `sigma.x.c0` | 0.99220 |"),
        "{unexplained}"
    );
}

/// In plain words no number is the report's: a thermal fit numbered 4.1, where the Magnetsrode
/// reports put their "Thermal-Analysis", checks without a warning and keeps its number; the
/// fits are sections of the combined chapter, the profile follows the last of them and the
/// closing chapters the combined one, and no heading's number is printed twice.
#[test]
fn the_plain_report_reserves_no_number() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        "campaigns/tern_fgm.twin.toml",
        dir.path().join("tern_fgm.twin.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let from = "thermal linear th_lin \"Temperature Calibration on Linear Axes\"";
    assert!(text.contains(from));
    let text = text.replace(
        from,
        "thermal linear th_lin \"4.1 Temperature Calibration on Linear Axes\"",
    );
    let checked = fluxcamp::check::check_str(&text);
    let codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
    assert!(!codes.contains(&"camp::section::reserved"), "{codes:?}");
    let file = dir.path().join("tern.camp");
    std::fs::write(&file, text).unwrap();
    common::run_ok(&file, &dir.path().join("out"));
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    for heading in [
        "\n### 4.1 Temperature Calibration on Linear Axes (`th_lin`)\n",
        "\n### 4.2 Temperature Calibration of the Sensor Offset (`th_off`)\n",
        "\n### 4.3 Temperature Calibration of the AC Transfer Function (`th_ac`)\n",
        "\n### 4.4 Complete Temperature Profile\n",
        "\n## 5 Mathematical Description of the Calibration\n",
        "\n## 6 Nomenclature\n",
    ] {
        assert!(report.contains(heading), "{heading}");
    }
    assert!(!report.contains("Thermal-Analysis"));
    let mut numbers: Vec<&str> = report
        .lines()
        .filter(|l| l.starts_with("## ") || l.starts_with("### ") || l.starts_with("#### "))
        .filter_map(|l| l.split_whitespace().nth(1))
        .filter(|n| n.chars().next().is_some_and(|c| c.is_ascii_digit()))
        .collect();
    let all = numbers.len();
    numbers.sort_unstable();
    numbers.dedup();
    assert_eq!(numbers.len(), all, "a heading number printed twice");
}
