//! `fluxcamp apply`: a linear step's calibration file applied to its own measurement file gives
//! the applied field back, `B^c = R_nom B^FLD`, with exactly the model quality the step
//! reports; the output says what it is; what cannot calibrate is refused.

mod common;

use fluxcamp::engine::facility::Component;
use fluxcamp::results::LinearResult;
use fluxcamp::results::parameters::ParameterFile;
use std::path::Path;
use std::process::Command;

fn fluxcamp(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("fluxcamp runs");
    (
        out.status.code().expect("exit code"),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// Every measurement file under `root` as a recorder writes it, without the twin's header.
fn as_recorded(root: &Path) {
    for entry in std::fs::read_dir(root).expect("the data root") {
        let path = entry.expect("an entry").path();
        if path.is_dir() {
            as_recorded(&path);
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("readable");
        std::fs::write(&path, common::without_twin_header(&text)).expect("writable");
    }
}

/// `(t, [x, y, z])` rows of a CSV after its `#` lines, for the named columns.
fn rows(file: &Path, columns: [&str; 4]) -> Vec<(f64, [f64; 3])> {
    let text = std::fs::read_to_string(file).expect("readable");
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut reader = csv::Reader::from_reader(body.as_bytes());
    let header = reader.headers().expect("a header").clone();
    let at = |name: &str| header.iter().position(|h| h == name).expect("a column");
    let index = columns.map(at);
    reader
        .records()
        .map(|r| {
            let r = r.expect("a row");
            let f = |i: usize| r[index[i]].parse::<f64>().expect("a number");
            (f(0), [f(1), f(2), f(3)])
        })
        .collect()
}

#[test]
fn a_step_s_calibration_applied_to_its_own_data_gives_the_applied_field_back() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let (data, out) = (dir.path().join("data"), dir.path().join("out"));
    let (status, err) = fluxcamp(&[
        "simulate",
        "campaigns/tern_2026.camp",
        "--out",
        path(&data),
        "--only-analysed",
    ]);
    assert_eq!(status, 0, "{err}");
    // The files as a recorder writes them: without the twin's header, which would mark every
    // output simulated (tests/simulate_cli.rs).
    as_recorded(&data);
    let (status, err) = fluxcamp(&[
        "run",
        "campaigns/tern_2026.camp",
        "--data",
        path(&data),
        "--out",
        path(&out),
    ]);
    assert_eq!(status, 0, "{err}");

    // Recorded data: the report carries no mark of simulation.
    let html = std::fs::read_to_string(out.join("report.html")).expect("the report");
    assert!(!html.contains("class=\"simulated\""));
    let markdown = std::fs::read_to_string(out.join("report.md")).expect("the report");
    assert!(!markdown.contains("Simulated data"));
    assert!(markdown.contains("## Summary of results"));

    let calibration = out.join("parameters/lin_m20.toml");
    let file: ParameterFile<LinearResult> =
        toml::from_str(&std::fs::read_to_string(&calibration).expect("readable")).expect("reads");
    assert_eq!(
        file.provenance.data.clone(),
        fluxcamp::data::source::Provenance::Recorded {
            data_root: path(&data).to_owned()
        }
    );
    assert!(!file.provenance.simulated);
    assert!(
        file.provenance.file_sha256.is_some(),
        "a recorded file's sha256"
    );
    let measurement = data.join("26-03-02/09-10-00.CCR.csv");
    let calibrated = dir.path().join("lin_m20.csv");
    let (status, err) = fluxcamp(&[
        "apply",
        path(&calibration),
        path(&measurement),
        "--out",
        path(&calibrated),
    ]);
    assert_eq!(status, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");

    let text = std::fs::read_to_string(&calibrated).expect("readable");
    assert!(
        text.contains("# frame: the nominal sensor axes of position 1"),
        "{text:.600}"
    );
    assert!(text.contains("sha256"), "provenance");
    let b = rows(&calibrated, ["t", "b_x", "b_y", "b_z"]);
    let input = rows(&measurement, ["t", "fld_x", "fld_y", "fld_z"]);
    assert_eq!(b.len(), input.len());

    // The residual B^c − R_nom B^FLD over the samples the fit used (blocks of a constant field,
    // less the first `settle` second) is the step's model error with its sign turned: the
    // report's model error is B^c(applied) − Φ(B^r − B^or).
    let r_nom = file.parameters.r_nom;
    let settle_s = 1.0;
    let mut residuals: [Vec<f64>; 3] = Default::default();
    let mut block: Option<([f64; 3], f64)> = None;
    for ((t, calibrated), (t_in, field)) in b.iter().zip(&input) {
        assert_eq!(t, t_in);
        let new_block = block
            .is_none_or(|(start, _)| start.iter().zip(field).any(|(a, f)| (a - f).abs() > 0.5));
        if new_block {
            block = Some((*field, *t));
        }
        let (_, started) = block.expect("a block");
        if t - started < settle_s {
            continue;
        }
        for (axis, residual) in residuals.iter_mut().enumerate() {
            let applied: f64 = (0..3).map(|c| r_nom[axis][c] * field[c]).sum();
            residual.push(calibrated[axis] - applied);
        }
    }
    let reported = &file.parameters.model_error_nt;
    assert_eq!(residuals[0].len(), file.parameters.samples_used);
    for (axis, r) in residuals.iter().enumerate() {
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        // The sample standard deviation (n − 1), as the fit reports it.
        let std = (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r.len() - 1) as f64).sqrt();
        // The CSV holds every value to its shortest round-trip form, so the numbers agree to
        // rounding.
        assert!(
            (std - reported.std[axis]).abs() < 1e-9 * reported.std[axis].max(1.0),
            "{axis}: {std} vs {}",
            reported.std[axis]
        );
        let max = r.iter().copied().fold(f64::MIN, f64::max);
        let min = r.iter().copied().fold(f64::MAX, f64::min);
        assert!((max + reported.min[axis]).abs() < 1e-9, "{axis}");
        assert!((min + reported.max[axis]).abs() < 1e-9, "{axis}");
    }

    // Another temperature: applied, with a warning that the calibration holds elsewhere.
    let warm = data.join("26-03-03/11-10-00.CCR.csv");
    let (status, err) = fluxcamp(&[
        "apply",
        path(&calibration),
        path(&warm),
        "--out",
        path(&dir.path().join("warm.csv")),
    ]);
    assert_eq!(status, 0, "{err}");
    assert!(
        err.contains("warning: the calibration holds at a sensor temperature of -20.0 °C"),
        "{err}"
    );

    // An output is never replaced; a file that cannot calibrate is refused.
    let (status, err) = fluxcamp(&[
        "apply",
        path(&calibration),
        path(&measurement),
        "--out",
        path(&calibrated),
    ]);
    assert_eq!(status, 2);
    assert!(err.contains("exists"), "{err}");
    let offset = out.join("parameters/off_m20.toml");
    let (status, err) = fluxcamp(&[
        "apply",
        path(&offset),
        path(&measurement),
        "--out",
        path(&dir.path().join("x.csv")),
    ]);
    assert_eq!(status, 1);
    assert!(
        err.contains("`fluxcamp-offset/1` file cannot calibrate samples"),
        "{err}"
    );
    let (status, err) = fluxcamp(&[
        "apply",
        path(&measurement),
        path(&measurement),
        "--out",
        path(&dir.path().join("y.csv")),
    ]);
    assert_eq!(status, 1, "{err}");
    assert!(!dir.path().join("x.csv").exists() && !dir.path().join("y.csv").exists());
}

/// The combined calibration applied to twin data the run did not see (another seed) at
/// temperatures in its range gives the applied field back within the 1σ it predicts per
/// sample: the rms of (error / predicted 1σ) is 1 within the 25 % its estimate from one
/// campaign allows (the predicted 1σ is dominated by the linear model's error, the rms of
/// the inputs' residuals), on each axis of runs at both ends and inside the range. The twin's
/// coil residual and drift are switched off: they are the facility's field, not the
/// instrument's, and no instrument calibration removes them.
#[test]
fn the_instrument_calibration_gives_the_field_within_its_predicted_error() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let campaign_dir = dir.path().join("campaign");
    std::fs::create_dir(&campaign_dir).expect("folder");
    std::fs::copy(
        "campaigns/tern_2026.camp",
        campaign_dir.join("tern_2026.camp"),
    )
    .expect("copied");
    let twin = std::fs::read_to_string("campaigns/tern_fgm.twin.toml").expect("the twin");
    let quiet = twin
        .replace(
            "residual_nt = [1.5, -2.0, 0.8]",
            "residual_nt = [0.0, 0.0, 0.0]",
        )
        .replace("drift_nt = 0.5", "drift_nt = 0.0");
    assert_ne!(quiet, twin);
    std::fs::write(campaign_dir.join("tern_fgm.twin.toml"), quiet).expect("written");
    let camp = campaign_dir.join("tern_2026.camp");
    let (out, data) = (dir.path().join("out"), dir.path().join("data"));
    let (status, err) = fluxcamp(&["run", path(&camp), "--out", path(&out)]);
    assert_eq!(status, 0, "{err}");
    let (status, err) = fluxcamp(&[
        "simulate",
        path(&camp),
        "--out",
        path(&data),
        "--seed",
        "7",
        "--only-analysed",
    ]);
    assert_eq!(status, 0, "{err}");
    let calibration = out.join("calibration.toml");
    let file = fluxcamp::results::instrument::from_toml(
        &std::fs::read_to_string(&calibration).expect("readable"),
    )
    .expect("reads");
    let r_nom = file.rotation.r_nom;
    let r_nom_matrix = nalgebra::Matrix3::from_fn(|r, c| r_nom[r][c]);
    let campaign = fluxcamp::check::check(&std::fs::read(&camp).expect("readable"))
        .campaign
        .expect("checks");
    let components = fluxcamp::plan::lower(&campaign)
        .expect("lowers")
        .facility
        .expect("TERN declares its facility's uncertainty")
        .budget
        .components();
    let mut facility_ratio = (f64::INFINITY, 0.0_f64);
    // −20, 0 and +40 °C: the linear runs at both ends of the range and one inside.
    for (name, temperature_c) in [
        ("26-03-02/09-10-00.CCR.csv", -20.0),
        ("26-03-02/12-10-00.CCR.csv", 0.0),
        ("26-03-03/11-10-00.CCR.csv", 40.0),
    ] {
        let input = data.join(name);
        let output = dir.path().join(format!("{}.csv", temperature_c));
        let (status, err) = fluxcamp(&[
            "apply",
            path(&calibration),
            path(&input),
            "--out",
            path(&output),
        ]);
        assert_eq!(status, 0, "{err}");
        assert!(!err.contains("outside"), "{name} is in range: {err}");
        let calibrated = rows(&output, ["t", "b_x", "b_y", "b_z"]);
        let predicted = rows(
            &output,
            ["sensor_temperature_c", "b_x_std", "b_y_std", "b_z_std"],
        );
        let facility = rows(
            &output,
            [
                "sensor_temperature_c",
                "b_x_std_facility",
                "b_y_std_facility",
                "b_z_std_facility",
            ],
        );
        let applied = rows(&input, ["t", "fld_x", "fld_y", "fld_z"]);
        assert_eq!(calibrated.len(), applied.len());
        let mut sums = [(0.0f64, 0.0f64, 0usize); 3];
        let mut since = 0.0;
        for i in 0..applied.len() {
            if i > 0 && applied[i].1 != applied[i - 1].1 {
                since = applied[i].0;
            }
            // Skip the second after each field step, where the facility settles.
            if applied[i].0 - since < 1.0 {
                continue;
            }
            assert!((predicted[i].0 - temperature_c).abs() < 1.0);
            let f = applied[i].1;
            // The facility's part: every declared field error E moves the calibrated field
            // by E B (coil axes) to first order, whatever it does to σ, ξ and ρ₀ on the way.
            let f_coil = nalgebra::Vector3::from(f);
            let mut expected_facility = [0.0; 3];
            for (_, component) in &components {
                if let Component::Field(m) = component {
                    let change = r_nom_matrix * (m - nalgebra::Matrix3::identity()) * f_coil;
                    for (sum, c) in expected_facility.iter_mut().zip(change.iter()) {
                        *sum += c * c;
                    }
                }
            }
            for (variance, got) in expected_facility.iter().zip(facility[i].1) {
                let expected = variance.sqrt();
                if expected > 1.0 {
                    let ratio = got / expected;
                    facility_ratio.0 = facility_ratio.0.min(ratio);
                    facility_ratio.1 = facility_ratio.1.max(ratio);
                }
            }
            for a in 0..3 {
                let expected: f64 = (0..3).map(|c| r_nom[a][c] * f[c]).sum();
                let error = calibrated[i].1[a] - expected;
                // The twin's facility is ideal here: the error is the independent part alone.
                let independent = (predicted[i].1[a].powi(2) - facility[i].1[a].powi(2)).sqrt();
                let z = error / independent;
                sums[a].0 += z * z;
                sums[a].1 += error;
                sums[a].2 += 1;
            }
        }
        for (a, (z2, error, n)) in sums.iter().enumerate() {
            let rms_z = (z2 / *n as f64).sqrt();
            let mean_error = error / *n as f64;
            assert!(
                (0.75..=1.25).contains(&rms_z),
                "{name} axis {a}: rms of error/σ {rms_z:.3}"
            );
            assert!(
                mean_error.abs() < 0.1,
                "{name} axis {a}: mean error {mean_error:.3} nT"
            );
        }
    }
    // Measured 0.9999–1.0003 where E B exceeds 1 nT: the thermometer's part and the
    // decomposition's curvature are all that separate the file's propagation from E B.
    println!("facility's part against E B: {facility_ratio:?}");
    assert!(
        facility_ratio.0 > 0.99 && facility_ratio.1 < 1.01,
        "the facility's part against E B: {facility_ratio:?}"
    );
    // Samples outside the range are flagged and warned of: here the range is narrowed.
    let text = std::fs::read_to_string(&calibration).expect("readable");
    let narrowed = dir.path().join("narrowed.toml");
    let mut value: toml::Value = toml::from_str(&text).expect("TOML");
    value["validity"]["sensor_temperature_range_c"] =
        toml::Value::try_from([0.0, 10.0]).expect("a range");
    std::fs::write(&narrowed, toml::to_string(&value).expect("TOML")).expect("written");
    let output = dir.path().join("outside.csv");
    let (status, err) = fluxcamp(&[
        "apply",
        path(&narrowed),
        path(&data.join("26-03-02/09-10-00.CCR.csv")),
        "--out",
        path(&output),
    ]);
    assert_eq!(status, 0, "{err}");
    assert!(
        err.contains("samples have sensor temperatures outside 0.0 … 10.0 °C"),
        "{err}"
    );
    let flags = rows(
        &output,
        [
            "t",
            "outside_validity",
            "outside_validity",
            "outside_validity",
        ],
    );
    assert!(flags.iter().all(|(_, f)| f[0] == 1.0));
}
