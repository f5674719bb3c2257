//! `fluxcamp run` on the MASCOT campaign: results that follow the contract, the same bytes for
//! every number of workers, parameter files that read back, and a corrupt file that fails only
//! its own step.

use fluxcamp::results::LinearResult;
use std::path::Path;
use std::process::{Command, Output};

fn fluxcamp(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The outputs of one run of the MASCOT campaign on its twin with default arguments, made
/// once and shared by the tests that only read them (in cargo's scratch folder for tests).
fn mascot_run() -> &'static Path {
    static RUN: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("run_cli-mascot_2014");
        let run = fluxcamp(&["run", "campaigns/mascot_2014.camp"], &out);
        assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
        out
    })
}

/// The reported values of the seed, as tests/fixtures holds them.
fn reported() -> toml::Value {
    toml::from_str(include_str!("fixtures/mascot_2014_reported.toml")).unwrap()
}

fn results(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap()
}

#[test]
fn the_mascot_campaign_runs_on_its_twin_and_follows_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let out = fluxcamp(&["run", "campaigns/mascot_2014.camp", "--jobs", "1"], &one);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        fluxcamp(&["run", "campaigns/mascot_2014.camp", "--jobs", "2"], &two)
            .status
            .code(),
        Some(0)
    );
    for file in ["results.json", "report.md", "report.html"] {
        assert_eq!(
            std::fs::read(one.join(file)).unwrap(),
            std::fs::read(two.join(file)).unwrap(),
            "{file} differs between 1 and 2 workers"
        );
    }
    let figures = |dir: &Path| -> Vec<(String, Vec<u8>)> {
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("figures"))
            .unwrap()
            .map(|e| {
                let path = e.unwrap().path();
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read(&path).unwrap())
            })
            .collect();
        files.sort();
        files
    };
    assert_eq!(
        figures(&one),
        figures(&two),
        "figures differ between 1 and 2 workers"
    );

    let value = results(&one);
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../docs/results.schema.json")).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&value)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert_eq!(value["linear"].as_array().unwrap().len(), 19);
    assert_eq!(value["offset"].as_array().unwrap().len(), 9);
    assert_eq!(value["frequency"].as_array().unwrap().len(), 5);
    assert_eq!(value["thermal"].as_array().unwrap().len(), 3);
    assert!(value["failures"].as_array().unwrap().is_empty());
    let campaign_sha = value["campaign"]["source_sha256"].as_str().unwrap();
    assert_eq!(campaign_sha.len(), 64);

    // The parameter files are the calibration other software loads: they read back.
    let text =
        std::fs::read_to_string(one.join("parameters/PARAMETER_LIN__14-01-14_14-42-36.toml"))
            .unwrap();
    let file: fluxcamp::results::parameters::ParameterFile<LinearResult> =
        toml::from_str(&text).unwrap();
    assert_eq!(file.format, "fluxcamp-linear/1");
    let parameters = file.parameters;
    assert_eq!(parameters.id, "dc_hot_turned_0114");
    assert_eq!(
        parameters.r_nom,
        [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
    );
    // No temporary file is left behind.
    for sub in ["parameters", "figures", "."] {
        let leftovers = std::fs::read_dir(one.join(sub)).unwrap().filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "partial")
        });
        assert_eq!(leftovers.count(), 0, "a .partial file in {sub}");
    }
}

/// The report's figures: every one the Markdown links exists, is numbered in order, carries
/// its caption and axis labels with units, and is drawn inline in the HTML page; each analysis
/// the report prints in full has the figures the report shows for it; a figure left over from
/// an earlier run into the same folder is removed.
#[test]
fn the_report_links_and_embeds_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = fluxcamp(&["run", "examples/minimal.camp"], &out);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    std::fs::write(out.join("figures/left-over.svg"), "<svg/>").unwrap();
    let run = fluxcamp(&["run", "campaigns/mascot_2014.camp"], &out);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    assert!(!out.join("figures/left-over.svg").exists());

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let links: Vec<(usize, String, String)> = report
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("![Figure ")?;
            let (number, rest) = rest.split_once(": ")?;
            let (caption, rest) = rest.split_once("](")?;
            Some((
                number.parse().unwrap(),
                caption.to_string(),
                rest.strip_suffix(')')?.to_string(),
            ))
        })
        .collect();
    let files = std::fs::read_dir(out.join("figures")).unwrap().count();
    assert_eq!(links.len(), files, "every figure drawn is linked once");
    // 4 linear analyses × 8, 4 frequency × 5, 2 offset × 3, thermal 6 + 4 + 4, the profile.
    assert_eq!(files, 4 * 8 + 4 * 5 + 2 * 3 + 6 + 4 + 4 + 1);
    for (k, (number, caption, target)) in links.iter().enumerate() {
        assert_eq!(*number, k + 1, "figures are numbered in order");
        let svg = std::fs::read_to_string(out.join(target)).unwrap();
        assert!(svg.starts_with("<svg"), "{target}");
        assert!(svg.contains(caption.as_str()), "{target} lacks its caption");
        assert!(
            svg.matches(" [").count() >= 2,
            "{target}: both axes carry a unit"
        );
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{target}");
    }
    for what in [
        "applied-fields",
        "measured-data",
        "model-quality",
        "residuals-vs-fld-x",
        "residuals-vs-fld-y",
        "residuals-vs-fld-z",
        "coil-temperature",
        "sensor-temperature",
    ] {
        assert!(
            out.join(format!("figures/dc_env_0110-{what}.svg")).exists(),
            "{what}"
        );
    }
    for what in ["applied-frequencies", "used-packets", "frequency-response"] {
        assert!(
            out.join(format!("figures/ac_0114_40-{what}.svg")).exists(),
            "{what}"
        );
    }
    assert!(
        out.join("figures/complete-temperature-profile.svg")
            .exists()
    );
    // The frequency response is drawn on logarithmic axes: decades as ticks.
    let response =
        std::fs::read_to_string(out.join("figures/ac_0114_40-frequency-response.svg")).unwrap();
    let texts: Vec<&str> = response
        .split("</text>")
        .filter_map(|t| Some(t.rsplit_once('>')?.1.trim()))
        .collect();
    for tick in ["0.1", "1", "10", "100"] {
        assert!(texts.contains(&tick), "tick {tick} in {texts:?}");
    }
    // The Nyquist frequency is marked, and what lies above it is drawn apart as aliases.
    assert!(
        texts.iter().any(|t| t.starts_with("f_s/2 = 5.00 Hz")),
        "{texts:?}"
    );
    assert!(texts.contains(&"aliased (above f_s/2)"), "{texts:?}");

    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(page.matches("<figure>\n<svg").count(), files);
    assert!(
        !page.contains("<img"),
        "no figure is left as a link to a file"
    );
}

#[test]
fn the_linear_runs_the_report_prints_in_full_are_reproduced() {
    // 2.2.1, 6.7.1, 7.2.1, 7.4.1 from simulated raw data: σ within 2·10⁻⁵, misalignment and
    // rotation angles within 5″, B^or within 0.2 nT of the printed values.
    let value = results(mascot_run());
    let reported = reported();
    for printed in reported["linear"].as_array().unwrap() {
        let file = printed["file"].as_str().unwrap();
        let entry = value["linear"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["file"] == file)
            .unwrap();
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        // Printed to 0.1 s, the sample period.
        let duration = printed["field_duration_s"].as_float().unwrap();
        assert!(
            (f(&entry["field_duration_s"]) - duration).abs() < 0.05,
            "{file} field duration {} s, printed {duration} s",
            entry["field_duration_s"]
        );
        for axis in 0..3 {
            let sigma = printed["sigma"][axis].as_float().unwrap();
            assert!(
                (f(&entry["sigma"][axis]) - sigma).abs() < 2e-5,
                "{file} sigma {axis}"
            );
            let b_or = printed["b_or_mean_nt"][axis].as_float().unwrap();
            assert!(
                (f(&entry["b_or_mean_nt"][axis]) - b_or).abs() < 0.2,
                "{file} B^or {axis}"
            );
            let angle = fluxcamp::report::format::parse_dms(
                printed["rotation_angles"][axis].as_str().unwrap(),
            )
            .unwrap();
            let error_arcsec = (f(&entry["rotation_angles_deg"][axis]) - angle).abs() * 3600.0;
            assert!(error_arcsec < 5.0, "{file} angle {axis}");
            // The twin's truth is the printed run, so the error is the print's rounding
            // (≤ 0.5″) plus the fit's noise: the propagated 1σ must cover it.
            let std_arcsec = f(&entry["rotation_angles_std_deg"][axis]) * 3600.0;
            assert!(
                error_arcsec <= 0.5 + 4.0 * std_arcsec,
                "{file} angle {axis}: off by {error_arcsec:.2}″, 1σ {std_arcsec:.2}″"
            );
        }
        for (k, key) in ["xy", "xz", "yz"].iter().enumerate() {
            let angle =
                fluxcamp::report::format::parse_dms(printed["misalignment"][key].as_str().unwrap())
                    .unwrap();
            let got = f(&entry["misalignment_deg"][key]);
            let error_arcsec = (got - angle).abs() * 3600.0;
            assert!(error_arcsec < 5.0, "{file} xi {k}");
            let std_arcsec = f(&entry["misalignment_std_deg"][k]) * 3600.0;
            assert!(
                error_arcsec <= 0.5 + 4.0 * std_arcsec,
                "{file} xi {k}: off by {error_arcsec:.2}″, 1σ {std_arcsec:.2}″"
            );
        }
    }
}

#[test]
fn a_corrupt_file_fails_its_step_and_no_other() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let sim = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "simulate",
            "campaigns/mascot_2014.camp",
            "--only-analysed",
            "--out",
        ])
        .arg(&data)
        .output()
        .unwrap();
    assert_eq!(sim.status.code(), Some(0));
    let victim = data.join("14-01-13/08-12-34.CCR.csv");
    let text = std::fs::read_to_string(&victim).unwrap();
    std::fs::write(&victim, text.replacen(",0,", ",zero,", 1)).unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", "campaigns/mascot_2014.camp", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(3), "{}", stderr(&run));
    let value = results(&out);
    let failures = value["failures"].as_array().unwrap();
    assert_eq!(failures.len(), 1, "{failures:#?}");
    assert_eq!(failures[0]["file"], "14-01-13\\08-12-34.CCR");
    assert!(
        failures[0]["error"]
            .as_str()
            .unwrap()
            .contains("is not a number")
    );
    assert_eq!(value["linear"].as_array().unwrap().len(), 18);
    // The report says so at its top and names the file; the rest of it is there.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("**1 step(s) could not be computed**"));
    assert!(report.contains("(`14-01-13\\08-12-34.CCR`): "));
    assert!(report.contains("## 10 Nomenclature"));
    assert!(
        out.join("figures/complete-temperature-profile.svg")
            .exists()
    );
    // The thermal fit of the linear axes uses the 18 that succeeded and says which it dropped.
    let thermal = value["thermal"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["kind"] == "linear")
        .unwrap();
    assert_eq!(thermal["inputs"].as_array().unwrap().len(), 18);
    assert_eq!(thermal["dropped"].as_array().unwrap().len(), 1);
    // Every data file read is fingerprinted with the sha256 of its bytes.
    let digests = value["campaign"]["data_sha256"].as_object().unwrap();
    assert_eq!(digests.len(), 32);
    use sha2::Digest;
    let file = std::fs::read(data.join("14-01-10/17-37-32.CCR.csv")).unwrap();
    let expected: String = sha2::Sha256::digest(&file)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(digests["14-01-10\\17-37-32.CCR"], expected.as_str());
}

#[test]
fn plan_resolves_every_step_without_reading_anything() {
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["plan", "campaigns/mascot_2014.camp", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps = value["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 36);
    let turned = steps
        .iter()
        .find(|s| s["id"] == "dc_hot_turned_0114")
        .unwrap();
    // Values are typed: numbers, booleans and matrices, not their text.
    assert_eq!(turned["settings"]["position"], 4);
    assert_eq!(turned["settings"]["settle_s"], 1.0);
    assert_eq!(turned["settings"]["trend_order"], 2);
    assert_eq!(turned["settings"]["coil_correction"], true);
    assert_eq!(
        turned["settings"]["r_nom"],
        serde_json::json!([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    );
    assert_eq!(turned["settings"]["earthfield"]["z"], "dynamic");
    // What the plan announces is what the run writes.
    assert_eq!(
        turned["writes"],
        "parameters/PARAMETER_LIN__14-01-14_14-42-36.toml"
    );
    let offset = steps.iter().find(|s| s["id"] == "off_env_0110").unwrap();
    assert_eq!(
        offset["settings"]["pairs"]["z"],
        serde_json::json!({ "normal": 3, "turned": 4 })
    );
    assert_eq!(offset["settings"]["settle_s"], 10.0);
    let thermal = steps.iter().find(|s| s["id"] == "th_lin").unwrap();
    assert_eq!(thermal["depends_on"].as_array().unwrap().len(), 19);
    // Thermal fits come after every step they use.
    let first_thermal = steps.iter().position(|s| s["kind"] == "thermal").unwrap();
    assert!(
        steps[first_thermal..]
            .iter()
            .all(|s| s["kind"] == "thermal")
    );
    let text = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["plan", "campaigns/mascot_2014.camp"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains("└─ thermal th_ac"));
}

#[test]
fn the_offset_and_frequency_runs_the_report_prints_in_full_are_reproduced() {
    // 2.2.2 and 7.4.2: offsets and residual field within 0.05 enT. 6.4.1 and 7.3.1: amplitudes
    // below 8 Hz within 1 % and f_s within 2·10⁻⁴ Hz of the printed values.
    let value = results(mascot_run());
    let reported = reported();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    for printed in reported["offset"].as_array().unwrap() {
        let file = printed["file"].as_str().unwrap();
        let entry = value["offset"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["file"] == file)
            .unwrap();
        for axis in 0..3 {
            for (key, got) in [
                ("offset_ent", "offset_ent"),
                ("residual_ent", "residual_ent"),
            ] {
                let want = printed[key][axis].as_float().unwrap();
                assert!(
                    (f(&entry[got][axis]) - want).abs() < 0.05,
                    "{file} {key} {axis}"
                );
            }
        }
    }
    for printed in reported["frequency"].as_array().unwrap() {
        let file = printed["file"].as_str().unwrap();
        let entry = value["frequency"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["file"] == file)
            .unwrap();
        let fs = printed["fs_mean_hz"].as_float().unwrap();
        for axis in 0..3 {
            assert!(
                (f(&entry["fs_hz"][axis]) - fs).abs() < 2e-4,
                "{file} f_s {axis}"
            );
        }
        for row in printed["amplitudes"].as_array().unwrap() {
            let row = row.as_array().unwrap();
            let freq = row[0].as_float().unwrap();
            if freq >= 8.0 {
                continue;
            }
            let got = entry["amplitudes"]
                .as_array()
                .unwrap()
                .iter()
                .find(|a| f(&a["freq_hz"]) == freq)
                .unwrap();
            for axis in 0..3 {
                let want = row[axis + 1].as_float().unwrap();
                let relative = (f(&got["ent"][axis]) - want).abs() / want;
                assert!(
                    relative < 0.01,
                    "{file} {freq} Hz axis {axis}: {} vs {want}",
                    got["ent"][axis]
                );
            }
        }
    }
}

#[test]
fn the_minimal_example_runs_as_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let out = fluxcamp(&["run", "examples/minimal.camp"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value = results(dir.path());
    assert_eq!(value["linear"].as_array().unwrap().len(), 1);
    assert!(dir.path().join("parameters/lin.toml").exists());
    // Its unnumbered analysis is numbered into the chapter of the day that recorded it, after
    // the data table (unnumbered in plain words); without a thermal analysis the profile is
    // the first combined section.
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("\n### Data\n\n| Measurement file | Field program | Remark |"));
    assert!(report.contains("\n### 2.1 Calibration on 3 Linear Axes (`lin`)\n"));
    assert!(report.contains("\n### 3.1 Complete Temperature Profile\n"));
    assert!(dir.path().join("figures/lin-model-quality.svg").exists());
}

/// The thermal fit of the linear axes states its initial rotation as the report does: `R`
/// within 1e-5 per element (the twin's mounting rotation is the report's, printed to 1e-6;
/// the fitted ρ of one run scatters by about 1e-6, the 1σ of its Φ) and the angles within
/// 5 arcsec.
#[test]
fn the_initial_rotation_of_the_thermal_fit_is_the_printed_one() {
    let value = results(mascot_run());
    let thermal = value["thermal"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["kind"] == "linear")
        .unwrap();
    let reported = reported();
    let printed = &reported["thermal"]["linear"];
    for r in 0..3 {
        for c in 0..3 {
            let want = printed["initial_rho"][r][c].as_float().unwrap();
            let got = thermal["initial_rho"][r][c].as_f64().unwrap();
            assert!(
                (got - want).abs() < 1e-5,
                "R[{r}][{c}] = {got}, printed {want}"
            );
        }
    }
    for axis in 0..3 {
        let want = fluxcamp::report::format::parse_dms(
            printed["initial_rotation_angles"][axis].as_str().unwrap(),
        )
        .unwrap();
        let got = thermal["initial_rotation_angles_deg"][axis]
            .as_f64()
            .unwrap();
        assert!(
            (got - want).abs() * 3600.0 < 5.0,
            "angle {axis}: {got}° vs {want}°"
        );
    }
    assert_eq!(thermal["initial_step"], "tl_0110_1707");
}

/// The folders a run reads are checked before anything is written, with the same verdict from
/// any working directory: an output folder that holds the campaign's folder (which the run
/// would replace) or lies inside the data root is refused, and so is a data root that is not
/// a folder (exit 2, nothing written, the folder named in the message).
#[test]
fn the_folders_a_run_reads_are_checked_before_anything_is_written() {
    for (cwd, campaign, out) in [
        (".", "campaigns/mascot_2014.camp", "campaigns"),
        ("campaigns", "mascot_2014.camp", "."),
        ("campaigns", "mascot_2014.camp", "../campaigns"),
    ] {
        let run = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .current_dir(cwd)
            .args(["run", campaign, "--out", out])
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{cwd}: {}", stderr(&run));
        assert!(
            stderr(&run).contains("holds the campaign's folder"),
            "{cwd}: {}",
            stderr(&run)
        );
    }

    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    let data_arg = data.to_str().unwrap();
    // Spelled through `..`, it is still the data root.
    let out = data.join("x/../results");
    let run = fluxcamp(
        &["run", "campaigns/mascot_2014.camp", "--data", data_arg],
        &out,
    );
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("inside the data root"),
        "{}",
        stderr(&run)
    );
    assert!(!data.join("results").exists());
}

/// `x / y` as a factor of at least 1, so "within a factor k" is `factor(x, y) <= k`.
fn factor(x: f64, y: f64) -> f64 {
    assert!(x > 0.0 && y > 0.0, "{x} and {y} must be positive");
    (x / y).max(y / x)
}

/// The entry of `kind` in results.json for the file a printed section names.
fn entry_for<'a>(value: &'a serde_json::Value, kind: &str, file: &str) -> &'a serde_json::Value {
    value[kind]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["file"] == file)
        .unwrap_or_else(|| panic!("no {kind} result for {file}"))
}

/// A polynomial of results.json or the fixture (ascending coefficients) at `t_c`.
fn poly_at(coefficients: &serde_json::Value, t_c: f64) -> f64 {
    coefficients
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .fold(0.0, |acc, c| acc * t_c + c.as_f64().unwrap())
}

#[test]
fn the_twin_is_as_noisy_as_the_instrument_the_report_measured() {
    // What the twin does not take from a printed run — its noise, clock, residual field and
    // nonlinearity — against the statistics the report prints (docs/twin.md derives each
    // parameter). Statistics of the same kind are averaged over the printed runs per axis
    // (four LIN runs, two OFFSET runs): one run's minimum block, or one disturbed segment, is
    // an accident of that run; a model of the instrument answers for the typical one.
    let value = results(mascot_run());
    let printed_value: serde_json::Value =
        serde_json::to_value(reported()).expect("the fixture is plain data");
    let reported = &printed_value;
    let linear = reported["linear"].as_array().unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let average =
        |runs: &[serde_json::Value], kind: &str, pick: &dyn Fn(&serde_json::Value) -> f64| {
            runs.iter()
                .map(|p| pick(entry_for(&value, kind, p["file"].as_str().unwrap())))
                .sum::<f64>()
                / runs.len() as f64
        };
    let printed_average = |runs: &[serde_json::Value], pick: &dyn Fn(&serde_json::Value) -> f64| {
        runs.iter().map(pick).sum::<f64>() / runs.len() as f64
    };
    for axis in 0..3 {
        // Block std: mean within 1.5, minimum and maximum within 2.
        for (stat, bound) in [("mean", 1.5), ("min", 2.0), ("max", 2.0)] {
            let got = average(linear, "linear", &|e| f(&e["raw_std_ent"][stat][axis]));
            let want = printed_average(linear, &|p| f(&p["raw_std_ent"][stat][axis]));
            assert!(
                factor(got, want) <= bound,
                "block std {stat} axis {axis}: {got:.4} vs printed {want:.4}"
            );
        }
        // Model error: both extremes within 1.5, and two-sided as printed.
        for stat in ["max", "min"] {
            let got = average(linear, "linear", &|e| f(&e["model_error_nt"][stat][axis]));
            let want = printed_average(linear, &|p| f(&p["model_error_nt"][stat][axis]));
            assert!(
                factor(got.abs(), want.abs()) <= 1.5 && got.signum() == want.signum(),
                "model error {stat} axis {axis}: {got:.3} vs printed {want:.3}"
            );
        }
        // Offset std: within 1.5.
        let offsets = reported["offset"].as_array().unwrap();
        let got = average(offsets, "offset", &|e| f(&e["offset_std_ent"][axis]));
        let want = printed_average(offsets, &|p| f(&p["offset_std_ent"][axis]));
        assert!(
            factor(got, want) <= 1.5,
            "offset std axis {axis}: {got:.3} vs printed {want:.3}"
        );
    }
    // f_s std, the mean over the axes (one clock samples all three; that the print's axes differ
    // by up to 10 is one of its inconsistencies) and over the two printed FREQ runs: a run's
    // f_s std is set by its few lowest frequencies, so one run's is an accident of those (the
    // print's two differ by 3.5, the twin's over seeds by 3). Within 3.
    let frequency = reported["frequency"].as_array().unwrap();
    let axis_mean = |v: &serde_json::Value| (0..3).map(|a| f(&v[a])).sum::<f64>() / 3.0;
    let got = average(frequency, "frequency", &|e| axis_mean(&e["fs_std_hz"]));
    let want = printed_average(frequency, &|p| axis_mean(&p["fs_std_hz"]));
    assert!(
        factor(got, want) <= 3.0,
        "f_s std: {got:e} vs printed {want:e}"
    );
    // 8.1.3: the mean sample rate of the five AC runs within 2·10⁻⁴ Hz.
    let thermal = |id: &str| {
        value["thermal"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["id"] == id)
            .unwrap_or_else(|| panic!("no thermal result {id}"))
    };
    let rate = f(&thermal("th_ac")["sample_rate_mean_hz"]);
    let printed_rate = f(&reported["thermal"]["frequency"]["sample_rate_mean_hz"]);
    assert!(
        (rate - printed_rate).abs() < 2e-4,
        "{rate} vs {printed_rate}"
    );
    // 8.1.1 and 8.1.2 at 20 °C: B^or within 1.5 enT, B_off within 0.5 enT.
    for axis in 0..3 {
        let b_or = poly_at(&thermal("th_lin")["b_or_ent"][axis], 20.0);
        let printed_b_or = poly_at(&reported["thermal"]["linear"]["b_or_ent"][axis], 20.0);
        assert!(
            (b_or - printed_b_or).abs() < 1.5,
            "B^or(20 °C) axis {axis}: {b_or:.2} vs printed {printed_b_or:.2}"
        );
        let b_off = poly_at(&thermal("th_off")["b_off_ent"][axis], 20.0);
        let printed_b_off = poly_at(&reported["thermal"]["offset"]["b_off_ent"][axis], 20.0);
        assert!(
            (b_off - printed_b_off).abs() < 0.5,
            "B_off(20 °C) axis {axis}: {b_off:.2} vs printed {printed_b_off:.2}"
        );
    }
}

#[test]
fn run_prints_a_summary_for_scripts_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "run",
            "campaigns/tern_2026.camp",
            "--format",
            "json",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["status"], 0);
    assert_eq!(summary["simulated"], true);
    assert_eq!(summary["data"]["kind"], "twin");
    assert_eq!(summary["data"]["seed"], 2014);
    assert_eq!(summary["steps"], summary["computed"]);
    assert_eq!(summary["failed"], serde_json::json!([]));
    let files = summary["parameter_files"].as_array().unwrap();
    assert_eq!(files.len() as u64, summary["computed"].as_u64().unwrap());
    for f in files {
        assert!(out_dir.join(f.as_str().unwrap()).is_file(), "{f}");
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["campaign_sha256"],
        results["campaign"]["source_sha256"]
    );
    // The messages stay on stderr.
    assert!(stderr(&out).contains("computed"), "{}", stderr(&out));
}

#[test]
fn plan_shows_what_the_campaign_costs_in_facility_time() {
    // TERN's programs: LIN45K.MAG plays 61 steps of 10 s (3 axes × 5 levels × 2 signs, each
    // followed by zero, after a first zero) = 610 s; OFFSET_60.MAG 4 visits of 60 s = 240 s;
    // FREQ4K.MAG 16 frequencies of 8 s = 128 s. Day one holds two offset, two linear and one
    // frequency run (1828 s) and a zero-field run; day two two of each (1956 s) and one.
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["plan", "campaigns/tern_2026.camp", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let timeline = &value["timeline"];
    assert_eq!(
        timeline["days"],
        serde_json::json!([
            { "date": "2026-03-02", "programmed": 5, "programmed_s": 1828.0, "zero_field": 1 },
            { "date": "2026-03-03", "programmed": 6, "programmed_s": 1956.0, "zero_field": 1 },
        ])
    );
    assert_eq!(timeline["programmed_s"], 3784.0);
    let text = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["plan", "campaigns/tern_2026.camp"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("timeline: 1 h 03 min of programmed fields over 2 days"),
        "{text}"
    );
    assert!(
        text.contains(
            "2026-03-02: 5 programmed recordings, 30 min 28 s, and a zero-field run as long as it was left"
        ),
        "{text}"
    );
}
