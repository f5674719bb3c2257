//! Analysis settings a step declares instead of taking MASCOT's: an offset step's `settle`
//! against a sensor that relaxes slowly after each turn, and every step's settings written into
//! its parameter file.

mod common;

use fluxcamp::data::twin::TwinTruth;
use std::path::Path;
use std::process::Command;

/// TERN's twin with a relaxation after each turn of the box of `amplitude_ent` decaying in
/// 5 s, where the campaign's own twin has 2 enT in 1 s.
fn relaxing_twin(amplitude_ent: f64) -> String {
    let twin = std::fs::read_to_string("campaigns/tern_fgm.twin.toml").unwrap();
    let slow = twin
        .replace(
            "turn_disturbance_ent = 2.0",
            &format!("turn_disturbance_ent = {amplitude_ent:.1}"),
        )
        .replace("turn_disturbance_s = 1.0", "turn_disturbance_s = 5.0");
    assert_ne!(slow, twin);
    slow
}

/// Runs TERN's campaign, its offset steps given `settle` (or the default), on the twin whose
/// relaxation after a turn is `amplitude_ent`; the offset steps' (mean sensor temperature,
/// offset) and the parameter file of `off_20`.
fn offsets(
    dir: &Path,
    amplitude_ent: f64,
    settle: Option<&str>,
) -> (Vec<(f64, Vec<f64>)>, toml::Value) {
    std::fs::write(dir.join("tern_fgm.twin.toml"), relaxing_twin(amplitude_ent)).unwrap();
    let mut campaign = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    if let Some(settle) = settle {
        let with = campaign
            .replacen(
                "    pairs x 1/2, y 1/2, z 3/4\n}",
                &format!("    pairs x 1/2, y 1/2, z 3/4\n    settle {settle}\n}}"),
                1,
            )
            .replace(
                "pairs x 1/2, y 1/2, z 3/4 }",
                &format!("pairs x 1/2, y 1/2, z 3/4; settle {settle} }}"),
            );
        assert_eq!(with.matches("settle 40 s").count(), 4);
        campaign = with;
    }
    let file = dir.join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let out = dir.join("out");
    let results = common::run_ok(&file, &out);
    let offsets = results["offset"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let t = o["mean_sensor_temperature_c"].as_f64().unwrap();
            let b: Vec<f64> = o["offset_ent"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            (t, b)
        })
        .collect();
    let parameters =
        toml::from_str(&std::fs::read_to_string(out.join("parameters/off_20.toml")).unwrap())
            .unwrap();
    (offsets, parameters)
}

/// The largest difference between two runs' offsets over the steps and axes \[enT\].
fn worst_difference(a: &[(f64, Vec<f64>)], b: &[(f64, Vec<f64>)]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|((_, a), (_, b))| (0..3).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0, f64::max)
}

/// The largest |B_off − the twin's| over the steps and axes \[enT\].
fn worst_error(offsets: &[(f64, Vec<f64>)]) -> f64 {
    let truth = TwinTruth::from_toml(&relaxing_twin(0.0)).unwrap();
    offsets
        .iter()
        .flat_map(|(t, b)| {
            let want = truth.offset_at(*t);
            (0..3).map(move |a| (b[a] - want[a]).abs())
        })
        .fold(0.0, f64::max)
}

/// With MASCOT's 10 s settle, what is left of a 20 enT relaxation of 5 s biases B_off by up
/// to 0.27 enT (the offset's statistical 1σ is 0.005 enT); with `settle 40 s` the offsets are
/// those of a sensor that does not relax, read over the same samples, to 0.005 enT: the
/// relaxation's rest after 40 s is 1.7·10⁻³ enT on average over a visit, about one 1σ of the
/// noise (1.4·10⁻³ enT). Against the twin's own offset both carry the coil's drift between
/// visits (0.025 enT at worst here). The parameter file says which settle it used.
#[test]
fn a_declared_offset_settle_removes_a_slow_relaxation_s_bias() {
    let dirs = [(); 3].map(|()| tempfile::tempdir().unwrap());
    let (default, default_file) = offsets(dirs[0].path(), 20.0, None);
    let (declared, declared_file) = offsets(dirs[1].path(), 20.0, Some("40 s"));
    let (still, _) = offsets(dirs[2].path(), 0.0, Some("40 s"));
    let biased = worst_difference(&default, &still);
    let settled = worst_difference(&declared, &still);
    assert!(
        biased > 0.1,
        "10 s settle: {biased} enT from a sensor at rest"
    );
    assert!(
        settled < 0.005,
        "40 s settle: {settled} enT from a sensor at rest"
    );
    assert!(worst_error(&still) < 0.05, "{}", worst_error(&still));
    assert_eq!(default_file["analysis"]["settle_s"].as_float(), Some(10.0));
    assert_eq!(declared_file["analysis"]["settle_s"].as_float(), Some(40.0));
    assert_eq!(
        declared_file["analysis"]["pairs"]["z"]["turned"].as_integer(),
        Some(4)
    );
}

/// Runs `check` and `run` on TERN's campaign with every linear step's settle set to
/// `settle`; `check`'s JSON lines and `lin_20`'s results.
fn with_linear_settle(dir: &Path, settle: &str) -> (String, serde_json::Value) {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
    let campaign = std::fs::read_to_string("campaigns/tern_2026.camp")
        .unwrap()
        .replacen("    settle 1 s\n", &format!("    settle {settle}\n"), 1);
    let file = dir.join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let check = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["check", file.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    let out = dir.join("out");
    let results = common::run_ok(&file, &out);
    let lin_20 = results["linear"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == "lin_20")
        .unwrap()
        .clone();
    (String::from_utf8(check.stdout).unwrap(), lin_20)
}

/// A settle shorter than the twin's coil needs (TERN's coil settles with 0.05 s; 0.1 s leaves
/// 6000 nT of a 45 000 nT step at the first sample kept) is warned of by `check`, for every
/// linear step, and shows in the fit: `lin_20`'s model error std grows from the noise's
/// 0.23-0.43 nT to 106-112 nT and σ moves by 5.6·10⁻⁴, 1500 of its 1σ. TERN's own 1 s is not
/// warned of.
#[test]
fn a_settle_shorter_than_the_coil_is_warned_of_and_biases_the_fit() {
    let (short_dir, own_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (short_check, short) = with_linear_settle(short_dir.path(), "0.1 s");
    let (own_check, own) = with_linear_settle(own_dir.path(), "1 s");
    let code = "camp::source::settle_shorter_than_coil";
    assert_eq!(short_check.matches(code).count(), 4, "{short_check}");
    assert!(!own_check.contains(code), "{own_check}");
    let std = |s: &serde_json::Value| -> f64 {
        s["model_error_nt"]["std"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(std(&own) < 0.5, "1 s: model error std {}", std(&own));
    assert!(std(&short) > 50.0, "0.1 s: model error std {}", std(&short));
    let sigma_shift: f64 = (0..3)
        .map(|a| {
            let (s, o) = (
                short["sigma"][a].as_f64().unwrap(),
                own["sigma"][a].as_f64().unwrap(),
            );
            (s - o).abs() / own["statistical"]["sigma_std"][a].as_f64().unwrap()
        })
        .fold(0.0, f64::max);
    assert!(sigma_shift > 100.0, "σ moves by {sigma_shift} of its 1σ");
}

/// `plan --predict --format json` of TERN's campaign with every frequency step given
/// `settle`; the predicted f_s 1σ of `ac_20` per axis and its settings.
fn predicted_frequency(dir: &Path, settle: Option<&str>) -> (Vec<f64>, serde_json::Value) {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
    let mut campaign = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    if let Some(settle) = settle {
        campaign = campaign.replace(
            "    corner fit\n",
            &format!("    corner fit\n    settle {settle}\n"),
        );
    }
    let file = dir.join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let (status, stdout, stderr) = common::plan_predict(&file);
    assert_eq!(status, Some(0), "{stderr}");
    let plan: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let step = plan["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == "ac_20")
        .unwrap()
        .clone();
    let std = step["predicted"]["fs_std_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    (std, step["settings"].clone())
}

/// A frequency step's settle is its own: `settle 4 s` of TERN's 8 s dwell keeps 4 s of each
/// frequency instead of 6, and the predicted f_s 1σ grows by (6/4)^(3/2) = 1.837 (a rate fitted
/// to a phase slope over `T` seconds has a 1σ ∝ T^(−3/2)), to 1 %; a settle of the whole
/// dwell leaves no segment, which `check` says with the settle it used.
#[test]
fn a_declared_frequency_settle_is_planned_predicted_and_checked() {
    let (own_dir, declared_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (own, own_settings) = predicted_frequency(own_dir.path(), None);
    let (declared, settings) = predicted_frequency(declared_dir.path(), Some("4 s"));
    assert_eq!(own_settings["settle_s"].as_f64(), Some(2.0));
    assert_eq!(settings["settle_s"].as_f64(), Some(4.0));
    for axis in 0..3 {
        let ratio = declared[axis] / own[axis];
        assert!(
            (ratio / 1.5f64.powf(1.5) - 1.0).abs() < 0.01,
            "axis {axis}: {ratio}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        "campaigns/tern_fgm.twin.toml",
        dir.path().join("tern_fgm.twin.toml"),
    )
    .unwrap();
    let campaign = std::fs::read_to_string("campaigns/tern_2026.camp")
        .unwrap()
        .replace("    corner fit\n", "    corner fit\n    settle 8 s\n");
    let file = dir.path().join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let check = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&check.stderr).into_owned()
        + &String::from_utf8_lossy(&check.stdout);
    assert_eq!(check.status.code(), Some(1), "{said}");
    assert!(
        said.contains("camp::frequency::no_usable_segment"),
        "{said}"
    );
    assert!(said.contains("after the 8 s settle"), "{said}");
}

/// A frequency step's amplitude threshold, rate rule and plateau are declared, planned and
/// written into its parameter file (`[analysis]`), with today's values where it says none.
#[test]
fn a_frequency_steps_threshold_rule_and_plateau_are_written_with_its_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.path().join(twin)).unwrap();
    let campaign = std::fs::read_to_string("campaigns/tern_2026.camp")
        .unwrap()
        .replacen(
            "    corner fit\n}",
            "    corner fit\n    snr 40; rate_mean unweighted; normalise at 0.5 Hz\n}",
            1,
        );
    assert!(campaign.contains("snr 40"));
    let file = dir.path().join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let out = dir.path().join("out");
    let results = common::run_ok(&file, &out);
    let parameters = |id: &str| -> toml::Value {
        toml::from_str(&std::fs::read_to_string(out.join(format!("parameters/{id}.toml"))).unwrap())
            .unwrap()
    };
    let declared = parameters("ac_m20");
    assert_eq!(declared["analysis"]["min_snr"].as_float(), Some(40.0));
    assert_eq!(
        declared["analysis"]["rate_mean"].as_str(),
        Some("unweighted")
    );
    assert_eq!(
        declared["analysis"]["normalisation"]["at_hz"].as_float(),
        Some(0.5)
    );
    let default = parameters("ac_20");
    assert_eq!(default["analysis"]["min_snr"].as_float(), Some(20.0));
    assert_eq!(default["analysis"]["rate_mean"].as_str(), Some("weighted"));
    assert_eq!(
        default["analysis"]["normalisation"]["lowest"].as_integer(),
        Some(3)
    );
    let frequency = &results["frequency"][0];
    assert_eq!(frequency["fs_mean_rule"], "unweighted");
    assert_eq!(frequency["normalisation"], "0.5 Hz");
}
