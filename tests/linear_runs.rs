//! A linear calibration over several files: TERN's −20 °C calibration recorded as three
//! single-axis runs (X_c, then Y_c, then Z_c, each the levels TERN steps on all three) and
//! listed as `files [...]`. One `Φ` is fitted to the three runs, each with an offset trend of
//! its own; neither run determines `Φ` alone.
//!
//! Held against truth: the predicted statistical 1σ against the scatter over eight seeds of a
//! twin without run scatter (only the noise then moves a seed), and each σ and ξ against the
//! twin's truth at the runs' temperature within 5 of the run's own 1σ (statistical and
//! reproducibility); against TERN's own single-file calibration at −20 °C within 5 of the
//! 1σ of their difference.

mod common;

use fluxcamp::check::check_str;
use fluxcamp::data::twin::{TwinTruth, simulate};
use fluxcamp::engine::{calibrate_linear_runs, decompose};
use fluxcamp::interpret::simulate::setups_to_simulate;
use fluxcamp::plan::PlannedKind;
use fluxcamp::plan::predict::{Predicted, predict};

/// The three single-axis runs' files, in the order the step lists them.
const RUNS: [&str; 3] = [
    "26-03-02\\09-10-00.CCR",
    "26-03-02\\09-14-00.CCR",
    "26-03-02\\09-18-00.CCR",
];

/// TERN's campaign with `lin_m20` recorded as three single-axis runs of its levels.
fn tern_runs_text() -> String {
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let single_axis = |axis: &str| {
        format!(
            "program LIN{axis}.MAG linearity {{\n    axes {axis}_c\n    levels ±5000 nT to ±45000 nT step 10000 nT\n    dwell 10 s, zero between\n}}\n"
        )
    };
    let programs = format!(
        "{}{}{}program OFFSET_60.MAG offset {{",
        single_axis("X"),
        single_axis("Y"),
        single_axis("Z")
    );
    let rows = format!(
        "'{}'  LINX.MAG\n        '{}'  LINY.MAG\n        '{}'  LINZ.MAG",
        RUNS[0], RUNS[1], RUNS[2]
    );
    let files = format!("files ['{}', '{}', '{}']", RUNS[0], RUNS[1], RUNS[2]);
    for from in [
        "program OFFSET_60.MAG offset {",
        "'26-03-02\\09-10-00.CCR'  LIN45K.MAG",
        "file '26-03-02\\09-10-00.CCR'",
    ] {
        assert_eq!(text.matches(from).count(), 1, "{from}");
    }
    text.replacen("program OFFSET_60.MAG offset {", &programs, 1)
        .replacen("'26-03-02\\09-10-00.CCR'  LIN45K.MAG", &rows, 1)
        .replacen("file '26-03-02\\09-10-00.CCR'", &files, 1)
}

/// The campaign written into `dir` beside its twin.
fn tern_runs(dir: &std::path::Path) -> std::path::PathBuf {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
    let file = dir.join("tern.camp");
    std::fs::write(&file, tern_runs_text()).unwrap();
    file
}

/// The `[x, y, z]` of a result's `key`, written as an array or as `{xy, xz, yz}`.
fn three(v: &serde_json::Value, key: &str) -> [f64; 3] {
    match &v[key] {
        serde_json::Value::Object(m) => {
            let mut values = m.values().map(|v| v.as_f64().unwrap());
            [0; 3].map(|_| values.next().unwrap())
        }
        other => [0, 1, 2].map(|a| other[a].as_f64().unwrap()),
    }
}

fn linear<'a>(results: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    results["linear"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["id"] == id)
        .unwrap_or_else(|| panic!("{id} has a result"))
}

/// The three runs check clean, run on the twin with every step computed, and give one
/// calibration that lists its runs with their own `B^or`; its σ and ξ agree with the twin's
/// truth at the runs' temperature and with TERN's own single-file calibration.
#[test]
fn three_single_axis_runs_form_one_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let file = tern_runs(dir.path());
    assert_eq!(
        common::check_errors(&tern_runs_text()),
        Vec::<String>::new()
    );
    let (status, predicted, err) = common::plan_predict(&file);
    assert_eq!(status, Some(0), "{err}");
    assert!(predicted.contains("\"files\""), "the plan lists the runs");
    let runs = common::run_ok(&file, &dir.path().join("out"));
    assert_eq!(runs["failures"], serde_json::json!([]));
    let step = linear(&runs, "lin_m20");
    let listed: Vec<&str> = step["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["file"].as_str().unwrap())
        .collect();
    assert_eq!(listed, RUNS);
    // The same runs as files: every run read and fingerprinted, and every number but the
    // 1σ parts (which for recorded data come from the residuals) the twin's.
    let data = dir.path().join("data");
    common::fluxcamp_ok([
        "simulate",
        file.to_str().unwrap(),
        "--out",
        data.to_str().unwrap(),
    ]);
    let recorded = dir.path().join("recorded.camp");
    std::fs::write(
        &recorded,
        tern_runs_text().replace(
            "source twin 'tern_fgm.twin.toml'",
            &format!("source data '{}'", data.display()),
        ),
    )
    .unwrap();
    let from_files = common::run_ok(&recorded, &dir.path().join("from_files"));
    let read = linear(&from_files, "lin_m20");
    for (k, f) in RUNS.iter().enumerate() {
        let sha = &from_files["campaign"]["data_sha256"][f];
        assert!(sha.is_string(), "{f}");
        assert_eq!(&read["runs"][k]["file_sha256"], sha, "{f}");
    }
    // `apply` takes each run's own offset trend, and refuses a file that is none of the runs.
    let parameters = dir.path().join("from_files/parameters/lin_m20.toml");
    let apply = |input: &str, out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .args(["apply", parameters.to_str().unwrap()])
            .arg(data.join(input))
            .arg("--out")
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let second = apply("26-03-02/09-14-00.CCR.csv", "second.csv");
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let other = apply("26-03-02/12-10-00.CCR.csv", "other.csv");
    assert_eq!(other.status.code(), Some(1));
    let why = String::from_utf8_lossy(&other.stderr);
    assert!(
        why.contains("fitted to 3 runs") && why.contains("is none of them"),
        "{why}"
    );
    let measured = |v: &serde_json::Value| {
        let mut v = v.clone();
        for part in ["statistical", "reproducibility", "systematic", "total"] {
            v.as_object_mut().unwrap().remove(part);
        }
        for run in v["runs"].as_array_mut().into_iter().flatten() {
            run.as_object_mut().unwrap().remove("file_sha256");
        }
        v
    };
    assert_eq!(measured(read), measured(step), "the runs read from files");
    // The mean B^or is the runs' mean, weighted by their samples (the same count in each:
    // the three programs last alike).
    let mean = [0, 1, 2].map(|a| {
        step["runs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["b_or_mean_nt"][a].as_f64().unwrap())
            .sum::<f64>()
            / 3.0
    });
    let b_or = three(step, "b_or_mean_nt");
    for a in 0..3 {
        assert!((b_or[a] - mean[a]).abs() < 1e-9, "{b_or:?} {mean:?}");
    }

    // Against the truth at the runs' temperature: within 5 of the statistical ⊕
    // reproducibility 1σ (the twin moves each run's Φ by its run scatter).
    let truth =
        TwinTruth::from_toml(&std::fs::read_to_string("campaigns/tern_fgm.twin.toml").unwrap())
            .unwrap();
    let r_nom = nalgebra::Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let t_c = step["mean_sensor_temperature_c"].as_f64().unwrap();
    let want = decompose(&truth.phi_at(t_c, Some("1")).unwrap(), &r_nom).unwrap();
    let (want_sigma, want_xi) = (
        [want.sigma.x, want.sigma.y, want.sigma.z],
        want.misalignment.as_array(),
    );
    for (key, std, truth) in [
        ("sigma", "sigma_std", want_sigma),
        ("misalignment_deg", "misalignment_std_deg", want_xi),
    ] {
        let got = three(step, key);
        for a in 0..3 {
            let stat = step["statistical"][std][a].as_f64().unwrap();
            let repro = step["reproducibility"][std][a].as_f64().unwrap();
            let bound = 5.0 * stat.hypot(repro);
            assert!(
                (got[a] - truth[a]).abs() < bound,
                "{key}[{a}]: {} against the truth {} (bound {bound:e})",
                got[a],
                truth[a]
            );
        }
    }

    // Against TERN's single-file calibration at −20 °C: within 5 of the 1σ of a difference.
    let single = common::run_ok(
        std::path::Path::new("campaigns/tern_2026.camp"),
        &dir.path().join("tern"),
    );
    let one = linear(&single, "lin_m20");
    for (key, std) in [
        ("sigma", "sigma_std"),
        ("misalignment_deg", "misalignment_std_deg"),
    ] {
        let (a3, b3) = (three(step, key), three(one, key));
        for a in 0..3 {
            let stat = step["statistical"][std][a].as_f64().unwrap();
            let repro = one["reproducibility"][std][a].as_f64().unwrap();
            let bound = 5.0 * std::f64::consts::SQRT_2 * stat.hypot(repro);
            assert!(
                (a3[a] - b3[a]).abs() < bound,
                "{key}[{a}]: {} from three runs against {} from one (bound {bound:e})",
                a3[a],
                b3[a]
            );
        }
    }
    // The other linear steps' own numbers are untouched by the change (their reproducibility
    // part is the scatter over every linear step of the campaign, which now holds the runs).
    for id in ["lin_0", "lin_20", "lin_40"] {
        assert_eq!(
            measured(linear(&runs, id)),
            measured(linear(&single, id)),
            "{id}"
        );
    }
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(report.contains("One `Φ` was fitted to the 3 runs together"));
    for f in RUNS {
        assert!(
            report.contains(&format!("| `{f}` | LIN")),
            "{f} in the report"
        );
    }
}

/// The sample standard deviation over the seeds of each axis.
fn scatter(values: &[[f64; 3]]) -> [f64; 3] {
    [0, 1, 2].map(|a| {
        let n = values.len() as f64;
        let mean = values.iter().map(|v| v[a]).sum::<f64>() / n;
        (values.iter().map(|v| (v[a] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    })
}

/// The predicted statistical 1σ of the three runs' σ, ξ and mean B^or against their scatter
/// over eight seeds of a twin without run scatter: the ratio, pooled over the three axes
/// (21 degrees of freedom, ±15 % at 1σ), within 0.6–1.6, more than 3σ of that spread either
/// way, for each quantity.
#[test]
fn the_prediction_of_three_runs_holds_over_seeds() {
    let campaign = check_str(&tern_runs_text()).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let twin_text = std::fs::read_to_string("campaigns/tern_fgm.twin.toml").unwrap();
    assert_eq!(twin_text.matches("run_scatter = true").count(), 1);
    let truth =
        TwinTruth::from_toml(&twin_text.replace("run_scatter = true", "run_scatter = false"))
            .unwrap();
    let prediction = predict(&plan, Some(&truth), truth.noise_model(), "twin".into());
    let (index, step) = plan
        .steps
        .iter()
        .enumerate()
        .find(|(_, s)| s.id == "lin_m20")
        .unwrap();
    let Some(Predicted::Linear(p)) = prediction.steps[index].predicted.as_ref() else {
        panic!("lin_m20 is predicted");
    };
    let PlannedKind::Linear { r_nom, options, .. } = &step.kind else {
        unreachable!()
    };
    let setups = setups_to_simulate(&plan, &truth, false).setups;
    let run_setups: Vec<_> = RUNS
        .iter()
        .map(|f| setups.iter().find(|s| s.file == *f).unwrap())
        .collect();
    let fits: Vec<[[f64; 3]; 3]> = (1..=8u64)
        .map(|k| {
            let samples: Vec<_> = run_setups
                .iter()
                .map(|s| simulate(&truth, s, 101 * k).unwrap())
                .collect();
            let refs: Vec<&_> = samples.iter().collect();
            let fit = calibrate_linear_runs(&refs, r_nom, options)
                .unwrap()
                .calibration;
            let d = &fit.decomposition;
            [
                [d.sigma.x, d.sigma.y, d.sigma.z],
                d.misalignment.as_array(),
                [
                    fit.b_or_mean_ent.x,
                    fit.b_or_mean_ent.y,
                    fit.b_or_mean_ent.z,
                ],
            ]
        })
        .collect();
    for (q, (name, predicted)) in [
        ("σ", p.sigma_std),
        ("ξ", p.misalignment_std_deg),
        ("B^or", p.b_or_mean_std_ent),
    ]
    .into_iter()
    .enumerate()
    {
        let observed = scatter(&fits.iter().map(|f| f[q]).collect::<Vec<_>>());
        let pooled = ((0..3)
            .map(|a| (observed[a] / predicted[a]).powi(2))
            .sum::<f64>()
            / 3.0)
            .sqrt();
        println!("{name}: predicted {predicted:?}, observed {observed:?}, ratio {pooled:.2}");
        assert!(
            (0.6..1.6).contains(&pooled),
            "{name}: observed {observed:?} against predicted {predicted:?} (ratio {pooled:.2})"
        );
    }
}

/// Two single-axis runs leave the third axis without field: `check` refuses the step, naming
/// the axis, though each run alone is a fine program.
#[test]
fn runs_that_leave_an_axis_without_field_are_refused() {
    let text = tern_runs_text().replacen(&format!(", '{}']", RUNS[2]), "]", 1);
    let errors = common::check_errors(&text);
    assert!(
        errors
            .iter()
            .any(|e| e.starts_with("camp::step::axis_not_excited")
                && e.contains("Z_c never carries a field in any of them")),
        "{errors:?}"
    );
}
