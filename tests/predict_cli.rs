//! `fluxcamp plan --predict`: each step's predicted 1σ in the plan's JSON under the names
//! `results.json` uses, "what if" with `--noise`, and a clear refusal without a noise model.

use std::process::{Command, Output};

fn fluxcamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json(out: &Output) -> serde_json::Value {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn step<'a>(plan: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    plan["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == id)
        .unwrap()
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn every_kind_of_step_is_predicted_under_the_names_results_use() {
    let plan = json(&fluxcamp(&[
        "plan",
        "campaigns/tern_2026.camp",
        "--predict",
        "--format",
        "json",
    ]));
    assert_eq!(plan["noise"]["from"], "the twin truth tern_fgm.twin.toml");
    assert_eq!(plan["noise"]["model"]["white_ent"], 0.1);
    let linear = &step(&plan, "lin_m20")["predicted"];
    for key in [
        "sigma_std",
        "misalignment_std_deg",
        "rotation_angles_std_deg",
        "b_or_mean_std_ent",
    ] {
        let v = numbers(&linear[key]);
        assert!(v.iter().all(|x| x.is_finite() && *x > 0.0), "{key}: {v:?}");
    }
    assert!(numbers(&step(&plan, "off_m20")["predicted"]["offset_sem_ent"])[0] > 0.0);
    assert!(numbers(&step(&plan, "ac_m20")["predicted"]["fs_std_hz"])[0] > 0.0);
    let ac = &step(&plan, "ac_m20")["predicted"];
    assert!(numbers(&ac["f3db_std_hz"]).iter().all(|x| *x > 0.0));
    let amplitudes = ac["amplitudes_std"].as_array().unwrap();
    assert_eq!(amplitudes.len(), 16, "one per frequency of FREQ4K.MAG");
    for a in amplitudes {
        assert!(numbers(&a["ent"]).iter().all(|x| *x > 0.0), "{a}");
        assert!(numbers(&a["response"]).iter().all(|x| *x > 0.0), "{a}");
    }
    let thermal = &step(&plan, "th_lin")["predicted"]["coefficient_std"];
    assert_eq!(thermal["sigma"].as_array().unwrap().len(), 3);
    let corner = &step(&plan, "th_ac")["predicted"]["coefficient_std"]["f3db_hz"];
    assert_eq!(corner.as_array().unwrap().len(), 3);
    // What is not predicted says why, instead of a number: MASCOT's 10 Hz segment, a whole
    // multiple of its 10 Hz rate, gives no f_s, so its amplitude follows the others' rate.
    let mascot = json(&fluxcamp(&[
        "plan",
        "campaigns/mascot_2014.camp",
        "--predict",
        "--format",
        "json",
    ]));
    let at_10_hz = step(&mascot, "ac_0115_20")["predicted"]["amplitudes_std"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["freq_hz"] == 10.0)
        .unwrap()
        .clone();
    assert!(at_10_hz.get("ent").is_none(), "{at_10_hz}");
    assert!(
        at_10_hz["not_predicted"]
            .as_str()
            .unwrap()
            .contains("multiple of the sampling frequency"),
        "{at_10_hz}"
    );
    // Without --predict the plan holds no prediction.
    let plain = json(&fluxcamp(&[
        "plan",
        "campaigns/tern_2026.camp",
        "--format",
        "json",
    ]));
    assert!(step(&plain, "lin_m20").get("predicted").is_none());
    assert!(plain.get("noise").is_none());
}

#[test]
fn what_if_scales_the_prediction_as_the_noise() {
    // White noise alone: the 1σ of every linear parameter scales with its level exactly.
    let white_only = "pink_corner_hz = 0\nfield_ent = [0, 0, 0]\ndrift_nt = 0\nwhite_ent = ";
    let predict = |white: &str| {
        let noise = format!("{white_only}{white}");
        json(&fluxcamp(&[
            "plan",
            "campaigns/tern_2026.camp",
            "--predict",
            "--noise",
            &noise,
            "--format",
            "json",
        ]))
    };
    let (one, two) = (predict("0.1"), predict("0.2"));
    assert!(
        one["noise"]["from"]
            .as_str()
            .unwrap()
            .contains("white_ent, pink_corner_hz")
    );
    let sigma = |p: &serde_json::Value| numbers(&step(p, "lin_0")["predicted"]["sigma_std"]);
    for (a, b) in sigma(&one).iter().zip(sigma(&two)) {
        assert!((b / a - 2.0).abs() < 1e-9, "{a} {b}");
    }
}

#[test]
fn without_a_noise_model_or_with_a_bad_one_the_prediction_is_refused() {
    // A campaign without a twin has no default noise model.
    let dir = tempfile::tempdir().unwrap();
    let camp = dir.path().join("no_twin.camp");
    let text = std::fs::read_to_string("campaigns/tern_2026.camp")
        .unwrap()
        .replace("    source twin 'tern_fgm.twin.toml'\n", "");
    std::fs::write(&camp, text).unwrap();
    let camp = camp.to_str().unwrap();
    let out = fluxcamp(&["plan", camp, "--predict"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("give one with --noise"), "{err}");
    // With --noise it predicts the measurement steps; thermal fits need the twin's
    // temperatures and say so.
    let plan = json(&fluxcamp(&[
        "plan",
        camp,
        "--predict",
        "--noise",
        "white_ent = 0.1",
        "--format",
        "json",
    ]));
    assert!(step(&plan, "lin_0")["predicted"]["sigma_std"].is_array());
    // No twin, so no rotation to take the angles' spread at.
    assert!(
        step(&plan, "lin_0")["predicted"]
            .get("rotation_angles_std_deg")
            .is_none()
    );
    assert!(
        step(&plan, "th_lin")["not_predicted"]
            .as_str()
            .unwrap()
            .contains("twin")
    );
    for bad in ["whit_ent = 0.1", "white_ent = -1", "white_ent = 'loud'"] {
        let out = fluxcamp(&[
            "plan",
            "campaigns/tern_2026.camp",
            "--predict",
            "--noise",
            bad,
        ]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--noise"), "{bad}: {err}");
    }
    let out = fluxcamp(&[
        "plan",
        "campaigns/tern_2026.camp",
        "--noise",
        "white_ent = 1",
    ]);
    assert_eq!(out.status.code(), Some(2), "--noise needs --predict");
}

/// TERN's campaign edited by `edit`, beside its twin truth in a folder of its own: the folder
/// (kept while it is held) and the campaign's path.
fn tern_edited(edit: impl Fn(String) -> String) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        "campaigns/tern_fgm.twin.toml",
        dir.path().join("tern_fgm.twin.toml"),
    )
    .unwrap();
    let camp = dir.path().join("edited.camp");
    std::fs::write(
        &camp,
        edit(std::fs::read_to_string("campaigns/tern_2026.camp").unwrap()),
    )
    .unwrap();
    let camp = camp.to_str().unwrap().to_owned();
    (dir, camp)
}

#[test]
fn a_thermal_fit_over_temperatures_too_close_together_is_warned_of_with_its_numbers() {
    // TERN with its set-points moved to 19, 20 and 21 °C: the four linear runs span 2 °C, and
    // each run's ξ departs from ξ(T) by 3·10⁻⁴ deg, so ξ's slope (5·10⁻⁵ to 1.5·10⁻⁴ deg per °C in
    // the twin) cannot be told from zero.
    let (_dir, camp) = tern_edited(|text| {
        text.replace("target -20 °C", "target 19 °C")
            .replace("target 0 °C", "target 20 °C")
            .replace("target 40 °C", "target 21 °C")
    });
    let camp = camp.as_str();
    let out = fluxcamp(&["plan", camp, "--predict"]);
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("camp::design::weak_thermal_fit"), "{err}");
    assert!(
        err.contains("cannot tell ξ's temperature coefficient from zero"),
        "{err}"
    );
    let plan = json(&fluxcamp(&["plan", camp, "--predict", "--format", "json"]));
    let design = plan["design"].as_array().unwrap();
    let weak = design
        .iter()
        .find(|d| d["code"] == "camp::design::weak_thermal_fit")
        .unwrap();
    assert_eq!(weak["severity"], "warning");
    assert!(weak["labels"][0].as_str().unwrap().contains("predicted 1σ"));
    // The campaign as designed spreads them over 60 °C, and its fits are not warned of.
    let designed = json(&fluxcamp(&[
        "plan",
        "campaigns/tern_2026.camp",
        "--predict",
        "--format",
        "json",
    ]));
    assert!(
        designed["design"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["code"] != "camp::design::weak_thermal_fit")
    );
}

#[test]
fn the_instrument_block_s_noise_comes_before_the_twin_s() {
    // TERN declaring its white noise and no field-dependent part, with --noise taking away
    // the twin's 1/f part and drift (--noise comes after the declaration): σ's 1σ is what
    // white noise alone gives, and doubling the declared level doubles it.
    let declare = |white: &str| {
        let (_dir, camp) = tern_edited(|original| {
            let text = original.replace(
                "    conversion 0.25 nT/count\n",
                &format!(
                    "    conversion 0.25 nT/count\n    noise {{\n        white {white} enT\n        field 0 enT 0 enT 0 enT at 50000 nT\n    }}\n"
                ),
            );
            assert_ne!(text, original);
            text
        });
        json(&fluxcamp(&[
            "plan",
            &camp,
            "--predict",
            "--noise",
            "pink_corner_hz = 0\ndrift_nt = 0",
            "--format",
            "json",
        ]))
    };
    let (one, two) = (declare("0.1"), declare("0.2"));
    let from = one["noise"]["from"].as_str().unwrap();
    assert!(
        from.contains("the instrument block (white, field) and the twin truth"),
        "{from}"
    );
    assert_eq!(two["noise"]["model"]["white_ent"], 0.2);
    let sigma = |p: &serde_json::Value| numbers(&step(p, "lin_0")["predicted"]["sigma_std"]);
    for (a, b) in sigma(&one).iter().zip(sigma(&two)) {
        assert!((b / a - 2.0).abs() < 1e-9, "{a} {b}");
    }
    // A negative part is an error of the campaign, where it is written.
    let (_dir, bad) = tern_edited(|original| {
        original.replace(
            "    conversion 0.25 nT/count\n",
            "    conversion 0.25 nT/count\n    noise { white -0.1 enT }\n",
        )
    });
    let out = fluxcamp(&["check", &bad]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`white` cannot be negative"), "{err}");
}

#[test]
fn a_campaign_allows_a_prediction_s_warning_where_it_accepts_it() {
    // TERN's offset runs trip camp::design::offset_drift marginally. Allowing it on off_m20,
    // with the reason, silences it there and nowhere else; an allow on a step that raises
    // nothing is noted by the prediction, and check, which never raises it, leaves both be.
    let (_dir, camp) = tern_edited(|text| {
        assert!(text.contains("\noffset off_m20 ") && text.contains("\nlinear lin_0 "));
        text.replace(
            "\noffset off_m20 ",
            "\n# camp: allow(design::offset_drift) the facility visits 1-2-3-4\noffset off_m20 ",
        )
        .replace(
            "\nlinear lin_0 ",
            "\n# camp: allow(design::offset_drift) no offsets here\nlinear lin_0 ",
        )
    });
    let camp = camp.as_str();
    let checked = fluxcamp(&["check", camp]);
    assert_eq!(checked.status.code(), Some(0));
    let said = String::from_utf8_lossy(&checked.stdout).into_owned()
        + &String::from_utf8_lossy(&checked.stderr);
    assert!(!said.contains("allow::"), "{said}");
    let plan = json(&fluxcamp(&["plan", camp, "--predict", "--format", "json"]));
    let design = plan["design"].as_array().unwrap();
    let drifting: Vec<&str> = design
        .iter()
        .filter(|d| d["code"] == "camp::design::offset_drift")
        .map(|d| d["message"].as_str().unwrap())
        .collect();
    assert_eq!(drifting.len(), 3, "{design:?}");
    assert!(
        drifting.iter().all(|m| !m.contains("off_m20")),
        "{drifting:?}"
    );
    let unused: Vec<&serde_json::Value> = design
        .iter()
        .filter(|d| d["code"] == "camp::allow::unused")
        .collect();
    assert_eq!(unused.len(), 1, "{design:?}");
}

/// Every code the prediction raises is one the registry knows as the prediction's, so that a
/// campaign can allow it and `explain` knows it.
#[test]
fn the_prediction_s_codes_are_in_the_registry() {
    use fluxcamp::check::codes::{RAISED_BY_PREDICTION, registry};
    // The prediction's diagnostics are `check::design::prediction_diagnostics`, the file's
    // last function.
    let text = std::fs::read_to_string("src/check/design.rs").unwrap();
    let start = text
        .find("pub fn prediction_diagnostics(")
        .expect("the prediction's diagnostics");
    let mut raised = std::collections::BTreeSet::new();
    for (i, _) in text[start..].match_indices("\"camp::") {
        let code: String = text[start + i + 1..]
            .chars()
            .take_while(|c| *c != '"')
            .collect();
        raised.insert(code);
    }
    assert_eq!(raised.iter().map(String::as_str).collect::<Vec<_>>(), {
        let mut codes = RAISED_BY_PREDICTION.to_vec();
        codes.sort();
        codes
    });
    assert!(
        RAISED_BY_PREDICTION
            .iter()
            .all(|c| registry().contains_key(*c))
    );
}
