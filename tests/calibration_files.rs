//! The calibration files of a run: one per step, each of a versioned format with provenance,
//! validity and units, valid against its JSON Schema in `docs/calibration/`, and read back into
//! the numbers of `results.json`. The schemas are generated from the same types as
//! `docs/results.schema.json`, so a parameter means the same in both.

use fluxcamp::results::parameters::ParameterFile;
use fluxcamp::results::{FrequencyResult, LinearResult, OffsetResult, ThermalResult};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

const KINDS: [&str; 4] = ["linear", "offset", "frequency", "thermal"];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The published schema of a step's calibration file of `kind` (`docs/calibration/`, which
/// `tests/schemas.rs` holds to the types).
fn schema(kind: &str) -> Value {
    let path = root().join(format!("docs/calibration/{kind}.schema.json"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("the schema")).expect("JSON")
}

fn run(campaign: &str, out: &Path, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", campaign, "--out"])
        .arg(out)
        .args(extra)
        .current_dir(root())
        .output()
        .expect("fluxcamp runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
}

#[test]
fn every_parameter_file_of_both_campaigns_is_valid_and_reads_back() {
    let validators: Vec<(&str, jsonschema::Validator)> = KINDS
        .iter()
        .map(|k| (*k, jsonschema::validator_for(&schema(k)).expect("a schema")))
        .collect();
    let read_schema = |path: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(root().join(path)).expect("a schema"))
            .expect("JSON")
    };
    let published =
        jsonschema::validator_for(&read_schema("docs/results.schema.json")).expect("a schema");
    let contract =
        jsonschema::validator_for(&read_schema("tests/fixtures/results_contract.schema.json"))
            .expect("a schema");
    for campaign in ["campaigns/mascot_2014.camp", "campaigns/tern_2026.camp"] {
        let dir = tempfile::tempdir().expect("temporary folder");
        let out = dir.path().join("out");
        run(campaign, &out, &[]);
        let results: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("results.json")).expect("results"),
        )
        .expect("JSON");
        // The results meet the published schema and the contract fluxcamp was given.
        for (name, validator) in [("published", &published), ("contract", &contract)] {
            let errors: Vec<String> = validator
                .iter_errors(&results)
                .map(|e| format!("{e} at {}", e.instance_path()))
                .collect();
            assert!(errors.is_empty(), "{campaign}, {name} schema: {errors:#?}");
        }
        // Twin data: the report says so up front and on every page.
        let html = std::fs::read_to_string(out.join("report.html")).expect("the report");
        assert!(html.contains(
            "<div class=\"simulated\" role=\"note\">SIMULATED DATA: digital twin, seed 2014"
        ));
        assert!(
            html.contains(".simulated{position:fixed"),
            "fixed, so it repeats on printed pages"
        );
        let markdown = std::fs::read_to_string(out.join("report.md")).expect("the report");
        assert!(markdown.contains("> **Simulated data.**"));
        let mut seen = 0;
        for entry in std::fs::read_dir(out.join("parameters")).expect("parameters") {
            let path = entry.expect("entry").path();
            let text = std::fs::read_to_string(&path).expect("readable");
            assert!(
                text.starts_with("# fluxcamp calibration parameters of step"),
                "{}",
                path.display()
            );
            assert!(
                text.contains("# SIMULATED"),
                "twin data are marked: {}",
                path.display()
            );
            let value: Value = toml::from_str(&text).expect("TOML");
            let kind = value["format"]
                .as_str()
                .and_then(|f| f.strip_prefix("fluxcamp-"))
                .and_then(|f| f.strip_suffix("/1"))
                .expect("a format");
            let (_, validator) = validators
                .iter()
                .find(|(k, _)| *k == kind)
                .expect("a known kind");
            let errors: Vec<String> = validator
                .iter_errors(&value)
                .map(|e| e.to_string())
                .collect();
            assert!(errors.is_empty(), "{}: {errors:#?}", path.display());
            // The schema can fail: another version, or a parameter of the wrong shape.
            let mut newer = value.clone();
            newer["format"] = json!(format!("fluxcamp-{kind}/2"));
            assert!(!validator.is_valid(&newer));
            let mut broken = value.clone();
            broken["parameters"]["id"] = json!(7);
            assert!(!validator.is_valid(&broken));
            assert_eq!(
                value["provenance"]["campaign_sha256"],
                results["campaign"]["source_sha256"]
            );
            assert_eq!(value["provenance"]["data"]["kind"], "twin");
            assert_eq!(value["provenance"]["simulated"], true);
            // The numbers are the results' own.
            let step = value["step"].as_str().expect("a step");
            let listed = results[kind]
                .as_array()
                .expect("a list")
                .iter()
                .find(|r| r["id"] == step)
                .expect("the step in results.json");
            match kind {
                "linear" => {
                    let file: ParameterFile<LinearResult> = toml::from_str(&text).expect("reads");
                    let listed: LinearResult =
                        serde_json::from_value(listed.clone()).expect("reads");
                    assert_eq!(file.parameters, listed);
                    assert_eq!(
                        file.validity.sensor_temperature_c,
                        Some(listed.mean_sensor_temperature_c)
                    );
                    assert_eq!(file.units["phi"], "1");
                    assert_eq!(file.units["b_or_mean_nt"], "nT");
                }
                "offset" => {
                    let file: ParameterFile<OffsetResult> = toml::from_str(&text).expect("reads");
                    let listed: OffsetResult =
                        serde_json::from_value(listed.clone()).expect("reads");
                    assert_eq!(file.parameters, listed);
                    assert_eq!(file.units["offset_ent"], "enT");
                }
                "frequency" => {
                    let file: ParameterFile<FrequencyResult> =
                        toml::from_str(&text).expect("reads");
                    let listed: FrequencyResult =
                        serde_json::from_value(listed.clone()).expect("reads");
                    assert_eq!(file.parameters, listed);
                    assert_eq!(file.units["fs_hz"], "Hz");
                }
                _ => {
                    let file: ParameterFile<ThermalResult> = toml::from_str(&text).expect("reads");
                    let listed: ThermalResult =
                        serde_json::from_value(listed.clone()).expect("reads");
                    assert_eq!(file.parameters, listed);
                    let [lo, hi] = file.validity.sensor_temperature_range_c.expect("a range");
                    assert!(lo < hi, "{lo} {hi}");
                }
            }
            seen += 1;
        }
        let steps = ["linear", "offset", "frequency", "thermal"]
            .iter()
            .map(|k| results[k].as_array().map_or(0, Vec::len))
            .sum::<usize>();
        assert_eq!(seen, steps, "{campaign}: one file per step");
        the_instrument_calibration_is_valid(&out, &results);
        // Every file the plan announces is the one written.
        let plan = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .args(["plan", campaign, "--format", "json"])
            .current_dir(root())
            .output()
            .expect("fluxcamp plan runs");
        let plan: Value = serde_json::from_slice(&plan.stdout).expect("JSON");
        let combined = plan["instrument_calibration"]["writes"]
            .as_str()
            .expect("both campaigns fit σ, ξ and B_off over temperature");
        assert!(
            out.join(combined).is_file(),
            "{campaign}: {combined} announced, not written"
        );
        for step in plan["steps"].as_array().expect("steps") {
            let writes = step["writes"].as_str().expect("writes");
            assert!(
                out.join(writes).is_file(),
                "{campaign}: {writes} announced, not written"
            );
        }
    }
}

/// `calibration.toml`: valid against its schema (which refuses another version, a missing
/// quantity or a polynomial of the wrong shape), its polynomials the thermal fits' own, its
/// validity the overlap of the fits' temperatures widened by the stated margin.
fn the_instrument_calibration_is_valid(out: &Path, results: &Value) {
    use fluxcamp::results::instrument::{VALIDITY_MARGIN_C, from_toml};
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("docs/calibration/calibration.schema.json"))
            .expect("the schema"),
    )
    .expect("JSON");
    let validator = jsonschema::validator_for(&schema).expect("a schema");
    let text = std::fs::read_to_string(out.join("calibration.toml")).expect("calibration.toml");
    assert!(text.starts_with("# fluxcamp instrument calibration of "));
    assert!(text.contains("# SIMULATED"));
    let value: Value = toml::from_str(&text).expect("TOML");
    let errors: Vec<String> = validator
        .iter_errors(&value)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let mut newer = value.clone();
    newer["format"] = json!("fluxcamp-calibration/2");
    assert!(!validator.is_valid(&newer));
    let mut missing = value.clone();
    missing
        .as_object_mut()
        .expect("a table")
        .remove("offset_ent");
    assert!(!validator.is_valid(&missing));
    let mut short = value.clone();
    short["sensitivity"]["coefficients"] = json!([[1.0], [1.0]]);
    assert!(!validator.is_valid(&short));

    let file = from_toml(&text).expect("reads");
    let thermal = |kind: &str| -> &Value {
        results["thermal"]
            .as_array()
            .expect("thermal fits")
            .iter()
            .find(|t| t["kind"] == kind)
            .expect("a fit of the kind")
    };
    let coefficients =
        |v: &Value| -> Vec<Vec<f64>> { serde_json::from_value(v.clone()).expect("polynomials") };
    let linear = thermal("linear");
    assert_eq!(
        file.sensitivity.coefficients,
        coefficients(&linear["sigma"])
    );
    assert_eq!(
        file.misalignment_deg.coefficients,
        coefficients(&linear["misalignment_deg"])
    );
    assert_eq!(
        file.sensitivity.coefficient_std,
        coefficients(&linear["coefficient_std"]["sigma"])
    );
    assert_eq!(
        file.offset_ent.coefficients,
        coefficients(&thermal("offset")["b_off_ent"])
    );
    assert_eq!(
        file.corner_hz.as_ref().expect("a corner").coefficients,
        coefficients(&thermal("frequency")["f3db_hz"])
    );
    assert_eq!(
        file.rotation.step,
        linear["initial_step"].as_str().expect("a step")
    );
    // A polynomial's 1σ at a temperature includes one run's scatter about it.
    let t = 20.0;
    for a in 0..3 {
        let scatter = file.sensitivity.residual_std.as_ref().expect("a scatter")[a];
        assert!(file.sensitivity.std(a, t) > scatter);
        assert!(
            file.sensitivity.std(a, t) < scatter + 10.0 * file.sensitivity.coefficient_std[a][0]
        );
    }
    let [lo, hi] = file.validity.sensor_temperature_range_c;
    let [slo, shi] = file.sensitivity.fitted_range_c;
    let [olo, ohi] = file.offset_ent.fitted_range_c;
    assert!((lo - (slo.max(olo) - VALIDITY_MARGIN_C)).abs() < 1e-12);
    assert!((hi - (shi.min(ohi) + VALIDITY_MARGIN_C)).abs() < 1e-12);
}

/// A thermal fit with as many coefficients as inputs leaves no scatter to estimate a 1σ from;
/// its coefficients still carry the uncertainty of their inputs: calibration.toml and the
/// report give the total of the parts, and say so.
#[test]
fn an_exactly_determined_thermal_fit_keeps_its_uncertainty() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let campaign = std::fs::read_to_string(root().join("campaigns/tern_2026.camp"))
        .expect("the campaign")
        .replacen(
            "inputs [lin_m20, lin_0, lin_20, lin_40]",
            "inputs [lin_m20, lin_40]",
            1,
        )
        .replacen(
            "inputs [off_m20, off_0, off_20, off_40]",
            "inputs [off_m20, off_20, off_40]",
            1,
        );
    assert!(
        campaign.contains("inputs [lin_m20, lin_40]")
            && campaign.contains("[off_m20, off_20, off_40]")
    );
    let folder = dir.path().join("campaign");
    std::fs::create_dir(&folder).expect("created");
    std::fs::write(folder.join("exact.camp"), campaign).expect("written");
    std::fs::copy(
        root().join("campaigns/tern_fgm.twin.toml"),
        folder.join("tern_fgm.twin.toml"),
    )
    .expect("copied");
    let out = dir.path().join("out");
    run(folder.join("exact.camp").to_str().unwrap(), &out, &[]);
    let calibration: toml::Value =
        toml::from_str(&std::fs::read_to_string(out.join("calibration.toml")).expect("written"))
            .expect("TOML");
    for key in ["sensitivity", "misalignment_deg", "offset_ent"] {
        let p = &calibration[key];
        assert_eq!(p["coefficient_std_from"].as_str(), Some("total"), "{key}");
        assert!(p.get("covariance").is_none(), "{key}");
        // The parts beside it: their total is the 1σ given, the facility's errors each apart.
        let parts = p.get("parts").expect("the parts");
        assert_eq!(parts.get("total"), Some(&p["coefficient_std"]), "{key}");
        // The twin's run scatter is of σ and ξ; offsets have no reproducibility part here.
        let expected: &[&str] = if key == "offset_ent" {
            &["statistical", "systematic"]
        } else {
            &["statistical", "reproducibility", "systematic"]
        };
        for part in expected {
            assert!(
                parts.get(*part).is_some_and(toml::Value::is_array),
                "{key}: {part}"
            );
        }
        let components = parts.get("systematic_components");
        let coil = components.and_then(|c| c.get("coil_constant.x"));
        let thermometer = components.and_then(|c| c.get("thermometer"));
        assert!(
            coil.or(thermometer).is_some_and(toml::Value::is_array),
            "{key}: each facility error's signed change"
        );
        for axis in p["coefficient_std"].as_array().expect("per axis") {
            let stds = axis.as_array().expect("per coefficient");
            assert_eq!(stds.len(), p["coefficients"][0].as_array().unwrap().len());
            assert!(
                stds.iter().all(|s| s.as_float().is_some_and(|s| s > 0.0)),
                "{key}: {axis}"
            );
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("the report");
    assert!(
        report.contains(
            "the 1σ rows are the total of its statistical, reproducibility and systematic parts"
        ),
        "the report says what its 1σ is"
    );
}

/// TERN declared with two field ranges at its one conversion, every step calibrated once in
/// each (the same files): `range R0` on TERN's own steps, a copy of every step in `R1`.
fn tern_in_two_ranges(dir: &Path) -> std::path::PathBuf {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(root().join("campaigns").join(twin), dir.join(twin)).unwrap();
    let text = std::fs::read_to_string(root().join("campaigns/tern_2026.camp")).unwrap();
    let steps_at = text.find("\nlinear lin_m20").unwrap() + 1;
    let (head, steps) = text.split_at(steps_at);
    let head = head.replace(
        "    conversion 0.25 nT/count\n",
        "    conversion 0.25 nT/count\n    range R0 conversion 0.25 nT/count\n    range R1 conversion 0.25 nT/count\n",
    );
    // Each measurement step names its range: after its opening brace.
    let in_range = |steps: &str, range: &str| -> String {
        let mut out = String::new();
        for line in steps.lines() {
            let measurement = ["linear ", "offset ", "frequency "]
                .iter()
                .any(|k| line.starts_with(k));
            match (measurement, line.find('{')) {
                (true, Some(_)) if line.trim_end().ends_with('{') => {
                    out.push_str(line);
                    out.push_str(&format!("\n    range {range}\n"));
                }
                (true, Some(at)) => {
                    out.push_str(&format!(
                        "{} range {range};{}\n",
                        &line[..=at],
                        &line[at + 1..]
                    ));
                }
                _ => {
                    out.push_str(line);
                    out.push('\n');
                }
            }
        }
        out
    };
    // The copy: every step renamed, without its section title (one section each).
    let renamed: String = steps
        .lines()
        .map(|line| {
            let mut line = line.to_owned();
            for prefix in ["lin_", "off_", "ac_", "th_"] {
                let mut at = 0;
                while let Some(found) = line[at..].find(prefix) {
                    let start = at + found;
                    // Names only: `b_off_ent` is no step.
                    let inside = line[..start]
                        .chars()
                        .next_back()
                        .is_some_and(|c| c.is_alphanumeric() || c == '_');
                    if inside {
                        at = start + prefix.len();
                        continue;
                    }
                    let end = line[start..]
                        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                        .map_or(line.len(), |e| start + e);
                    line.insert_str(end, "_r1");
                    at = end + 3;
                }
            }
            let is_step = ["linear ", "offset ", "frequency ", "thermal "]
                .iter()
                .any(|k| line.starts_with(k));
            if is_step && let (Some(a), Some(b)) = (line.find('"'), line.rfind('"')) {
                line.replace_range(a..=b, "");
            }
            line + "\n"
        })
        .collect();
    let file = dir.join("tern_ranges.camp");
    std::fs::write(
        &file,
        format!(
            "{head}{}{}",
            in_range(steps, "R0"),
            in_range(&renamed, "R1")
        ),
    )
    .unwrap();
    file
}

/// A two-range instrument's calibration.toml holds one calibration per range, each from that
/// range's fits alone: each equal, number for number, to TERN's own single calibration (the
/// same files, so the same noise), and each naming the range it calibrates. `apply` needs
/// `--part` to choose, and gives the field TERN's calibration gives.
#[test]
fn a_two_range_instrument_has_one_calibration_per_range() {
    let dir = tempfile::tempdir().unwrap();
    let campaign = tern_in_two_ranges(dir.path());
    let text = std::fs::read_to_string(&campaign).unwrap();
    let checked = fluxcamp::check::check_str(&text);
    let errors: Vec<_> = checked
        .diagnostics
        .iter()
        .filter(|d| d.severity == fluxcamp::check::Severity::Error)
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect();
    assert_eq!(errors, Vec::<String>::new(), "{text}");
    let (ranges, single) = (dir.path().join("ranges"), dir.path().join("single"));
    run(campaign.to_str().unwrap(), &ranges, &[]);
    run("campaigns/tern_2026.camp", &single, &[]);
    let read = |p: &Path| -> toml::Value {
        toml::from_str(&std::fs::read_to_string(p.join("calibration.toml")).unwrap()).unwrap()
    };
    let (set, one) = (read(&ranges), read(&single));
    assert_eq!(set["format"].as_str(), Some("fluxcamp-calibration-set/1"));
    let parts = set["parts"].as_table().unwrap();
    assert_eq!(parts.keys().collect::<Vec<_>>(), ["R0", "R1"]);
    for (name, member) in parts {
        assert_eq!(member["part"]["range"].as_str(), Some(name.as_str()));
        for key in ["sensitivity", "misalignment_deg", "offset_ent", "corner_hz"] {
            for field in ["coefficients", "coefficient_std"] {
                let (a, b) = (&member[key][field], &one[key][field]);
                let (a, b) = (a.as_array().unwrap(), b.as_array().unwrap());
                for (x, y) in a
                    .iter()
                    .flat_map(|r| r.as_array().unwrap())
                    .zip(b.iter().flat_map(|r| r.as_array().unwrap()))
                {
                    let (x, y) = (x.as_float().unwrap(), y.as_float().unwrap());
                    assert!(
                        (x - y).abs() <= 1e-12 * y.abs().max(1e-300),
                        "{name} {key}.{field}: {x} against {y}"
                    );
                }
            }
        }
    }
    // R1's fits are its own steps'.
    assert_eq!(
        parts["R1"]["sensitivity"]["step"].as_str(),
        Some("th_lin_r1")
    );
    // apply chooses a range, and gives the field TERN's calibration gives.
    let input = ranges.join("input.csv");
    let simulated = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["simulate", campaign.to_str().unwrap(), "--out"])
        .arg(dir.path().join("data"))
        .output()
        .unwrap();
    assert!(
        simulated.status.success(),
        "{}",
        String::from_utf8_lossy(&simulated.stderr)
    );
    std::fs::copy(dir.path().join("data/26-03-03/08-40-00.CCR.csv"), &input).unwrap();
    let apply = |calibration: &Path, out: &Path, part: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_fluxcamp"));
        c.arg("apply")
            .arg(calibration)
            .arg(&input)
            .arg("--out")
            .arg(out);
        if let Some(p) = part {
            c.args(["--part", p]);
        }
        c.output().unwrap()
    };
    let unchosen = apply(
        &ranges.join("calibration.toml"),
        &dir.path().join("x.csv"),
        None,
    );
    assert_eq!(unchosen.status.code(), Some(2));
    let said = String::from_utf8_lossy(&unchosen.stderr);
    assert!(
        said.contains("choose one with --part") && said.contains("R0, R1"),
        "{said}"
    );
    let (r1, tern) = (dir.path().join("r1.csv"), dir.path().join("tern.csv"));
    assert!(
        apply(&ranges.join("calibration.toml"), &r1, Some("R1"))
            .status
            .success()
    );
    assert!(
        apply(&single.join("calibration.toml"), &tern, None)
            .status
            .success()
    );
    let field = |p: &Path| -> Vec<Vec<String>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.split(',').take(4).map(str::to_owned).collect())
            .collect()
    };
    assert_eq!(field(&r1), field(&tern));
}

/// Every calibration file says when it was written and, where the campaign declares its
/// calibration, which issue it is: the identifier, the version and the validity in time, the
/// same in the step files and in calibration.toml. The time is `SOURCE_DATE_EPOCH`'s where
/// the environment sets it, else the clock's during the run.
#[test]
fn every_file_says_when_it_was_written_and_which_calibration_it_issues() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        root().join("campaigns/tern_fgm.twin.toml"),
        dir.path().join("tern_fgm.twin.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string(root().join("campaigns/tern_2026.camp")).unwrap();
    let from = "    document \"TERN-MAG-CAL-0002\" issue 1 revision 0 date 2026-03-04\n";
    assert!(text.contains(from));
    let campaign = dir.path().join("tern.camp");
    std::fs::write(
        &campaign,
        text.replace(
            from,
            &format!("{from}    calibration \"TERN-MAG-CAL\" version 3 valid_from 2026-03-04\n"),
        ),
    )
    .unwrap();
    let run = |out: &Path, epoch: Option<&str>| {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"));
        command.arg("run").arg(&campaign).arg("--out").arg(out);
        match epoch {
            Some(e) => command.env("SOURCE_DATE_EPOCH", e),
            None => command.env_remove("SOURCE_DATE_EPOCH"),
        };
        let output = command.output().unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
    };
    let releases = |out: &Path| -> Vec<(String, toml::Value)> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(out.join("parameters"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.push(out.join("calibration.toml"));
        files
            .into_iter()
            .map(|f| {
                let value: toml::Value =
                    toml::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
                (f.display().to_string(), value["release"].clone())
            })
            .collect()
    };
    let fixed = dir.path().join("fixed");
    run(&fixed, Some("1798180800"));
    let all = releases(&fixed);
    assert_eq!(all.len(), 15);
    for (file, release) in &all {
        assert_eq!(
            release["generated_utc"].as_str(),
            Some("2026-12-25T06:40:00Z"),
            "{file}"
        );
        assert_eq!(
            release["calibration"].as_str(),
            Some("TERN-MAG-CAL"),
            "{file}"
        );
        assert_eq!(release["version"].as_integer(), Some(3), "{file}");
        assert_eq!(release["valid_from"].as_str(), Some("2026-03-04"), "{file}");
        assert!(release.get("valid_to").is_none(), "{file}: open");
    }
    // The clock's time, between the moments before and after the run.
    let stamp = |s: u64| fluxcamp::results::parameters::utc_timestamp(s as i64);
    let now = || {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs()
    };
    let clock = dir.path().join("clock");
    let before = stamp(now());
    run(&clock, None);
    let after = stamp(now());
    for (file, release) in releases(&clock) {
        let at = release["generated_utc"].as_str().unwrap().to_owned();
        assert!(
            before <= at && at <= after,
            "{file}: {at} outside {before} … {after}"
        );
    }
}

/// Every unit a calibration file states is a symbol of one vocabulary (`1`, `nT`, `enT`,
/// `deg`, `Hz`, `s`, `°C`, a coefficient `c_k` of a temperature polynomial its quantity's unit
/// per °C^k), in the step files and calibration.toml of all three campaigns: a loader reads
/// them without parsing words. Every file that calibrates samples names its frames as
/// identifiers of its sensor: the campaign's (`M1`, `S2`), or the part's (`outboard`).
#[test]
fn every_unit_and_frame_is_an_identifier_a_loader_reads() {
    let machine_readable = |unit: &str| {
        let (base, per) = unit
            .split_once('/')
            .map_or((unit, None), |(b, p)| (b, Some(p)));
        ["1", "nT", "enT", "deg", "Hz", "s", "°C"].contains(&base)
            && per.is_none_or(|p| {
                p == "°C"
                    || p.strip_prefix("°C^")
                        .is_some_and(|k| k.parse::<u32>().is_ok_and(|k| k >= 2))
            })
    };
    let dir = tempfile::tempdir().unwrap();
    let mut seen = 0;
    for campaign in ["mascot_2014", "tern_2026", "helix_2026"] {
        let out = dir.path().join(campaign);
        run(&format!("campaigns/{campaign}.camp"), &out, &[]);
        let mut files: Vec<PathBuf> = std::fs::read_dir(out.join("parameters"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.push(out.join("calibration.toml"));
        for file in files {
            let value: toml::Value =
                toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
            let tables: Vec<&toml::Value> = match value.get("parts") {
                Some(parts) => parts.as_table().unwrap().values().collect(),
                None => vec![&value],
            };
            let calibrates = value["format"].as_str() == Some("fluxcamp-linear/1")
                || file.ends_with("calibration.toml");
            for table in tables {
                if calibrates {
                    let frames = &table["frames"];
                    let sensor = match campaign {
                        "mascot_2014" => "M1",
                        "tern_2026" => "S2",
                        _ => table["part"]["sensor"].as_str().unwrap(),
                    };
                    assert_eq!(
                        frames["input"].as_str(),
                        Some(format!("{sensor}:raw").as_str()),
                        "{}",
                        file.display()
                    );
                    assert_eq!(
                        frames["output"].as_str(),
                        Some(format!("{sensor}:nominal").as_str()),
                        "{}",
                        file.display()
                    );
                } else {
                    assert!(table.get("frames").is_none(), "{}", file.display());
                }
                let units = table["units"].as_table().unwrap();
                assert!(!units.is_empty(), "{}", file.display());
                for (key, unit) in units {
                    let unit = unit.as_str().unwrap();
                    assert!(
                        machine_readable(unit),
                        "{}: {key} = {unit:?}",
                        file.display()
                    );
                    seen += 1;
                }
            }
        }
    }
    assert!(seen > 1000, "{seen} units");
}
