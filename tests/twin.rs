//! The digital twin against the engine: simulated LIN and OFFSET measurements give back the
//! twin's truth, and the runs the report prints in full give back their printed results.

mod common;

use common::{REPORT_PAIRS, report_position};
use fluxcamp::data::twin::{
    Effects, FieldProgram, MeasurementSetup, Orientation, TwinTruth, simulate, true_phi,
};
use fluxcamp::engine::{
    CoilAxis, LinearOptions, OffsetOptions, OffsetPair, calibrate_linear, calibrate_offset,
    decompose,
};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

fn mascot_truth() -> TwinTruth {
    TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml"))
        .expect("the MASCOT twin reads")
}

fn lin_program() -> FieldProgram {
    FieldProgram::Linearity {
        axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
        levels_nt: (0..6).map(|j| 1000.0 + 2000.0 * j as f64).collect(),
        both_signs: true,
        dwell_s: 25.0,
        zero_between: true,
    }
}

fn positions() -> BTreeMap<i64, Orientation> {
    (1..=4)
        .map(|id| {
            let orientation = Orientation {
                position: Some(id.to_string()),
                coil_to_sensor: report_position(id).r_nom().unwrap(),
            };
            (id, orientation)
        })
        .collect()
}

fn lin_setup(file: &str, position: i64, temperature_c: f64) -> MeasurementSetup {
    MeasurementSetup {
        file: file.to_string(),
        program: lin_program(),
        orientation: positions()[&position].clone(),
        positions: BTreeMap::new(),
        start_s: 3600.0,
        sensor_temperature_c: (temperature_c, temperature_c),
        coil_temperature_c: None,
    }
}

fn offset_setup(file: &str, temperature_c: f64) -> MeasurementSetup {
    MeasurementSetup {
        file: file.to_string(),
        program: FieldProgram::Offset {
            visits: vec![1, 2, 3, 4],
            dwell_s: 200.0,
        },
        orientation: positions()[&1].clone(),
        positions: positions(),
        start_s: 1000.0,
        sensor_temperature_c: (temperature_c, temperature_c),
        coil_temperature_c: None,
    }
}

const PAIRS: [OffsetPair; 3] = REPORT_PAIRS;

fn arcsec(deg: f64) -> f64 {
    deg.abs() * 3600.0
}

/// Fits a simulated LIN run and compares with the twin's truth at that temperature.
fn linear_errors(truth: &TwinTruth, position: i64, seed: u64) -> (f64, f64, f64) {
    let t_c = 20.0;
    let setup = lin_setup("14-01-20\\12-00-00.CCR", position, t_c);
    let samples = simulate(truth, &setup, seed).unwrap();
    let r_nom = setup.orientation.coil_to_sensor;
    let fit = calibrate_linear(&samples, &r_nom, &LinearOptions::default()).unwrap();
    // The run's own Φ: the polynomials at its temperature plus its own deviation.
    let expected = decompose(
        &true_phi(truth, &setup, seed, Some(&position.to_string())).unwrap(),
        &r_nom,
    )
    .unwrap();
    let d = &fit.decomposition;
    let sigma = (d.sigma - expected.sigma).amax();
    let mis = (0..3)
        .map(|i| arcsec(d.misalignment.as_array()[i] - expected.misalignment.as_array()[i]))
        .fold(0.0, f64::max);
    let rot = (0..3)
        .map(|i| arcsec(d.rotation_angles_deg[i] - expected.rotation_angles_deg[i]))
        .fold(0.0, f64::max);
    (sigma, mis, rot.max(mis))
}

#[test]
fn the_mascot_twin_reads_and_holds_the_report_runs() {
    let truth = mascot_truth();
    assert_eq!(truth.measurements.len(), 8);
    assert!(
        truth
            .measurement("14-01-10\\17-37-32.CCR")
            .unwrap()
            .phi
            .is_some()
    );
    // The clock runs at the printed 10.0001 Hz of 7.3.1 (20 °C) and 6.4.1 (40 °C), and its mean
    // over the temperatures of the five runs of 8.1.3 is the printed 9.999182 Hz.
    for t_c in [20.0, 40.0] {
        assert!((truth.true_rate_at(t_c) - 10.0001).abs() < 1e-7, "{t_c} °C");
    }
    let mean = [16.6, 20.0, 40.0, 58.77, 80.0]
        .iter()
        .map(|t| truth.true_rate_at(*t))
        .sum::<f64>()
        / 5.0;
    assert!((mean - 9.999182).abs() < 1e-6, "{mean}");
}

/// The standard deviation of `σ` a LIN run's field-dependent noise leaves (the largest axis):
/// the slope through the block means, each block mean carrying the noise of its level,
/// `field_ent (L / reference)^exponent`, averaged over the settled block by a first-order
/// process of the noise's correlation time. The other parts of the noise are an order of
/// magnitude smaller at the levels that set `σ`.
fn field_noise_sigma_std(truth: &TwinTruth) -> f64 {
    let noise = &truth.noise;
    let used_s = 25.0 - LinearOptions::default().settle_s;
    let tau = noise.field_correlation_s;
    let mean_fraction = if tau > 0.0 {
        2.0 * (tau / used_s).powi(2) * (used_s / tau - 1.0 + (-used_s / tau).exp())
    } else {
        1.0 / (used_s * truth.recorder.nominal_rate_hz)
    };
    let rms = noise.field_ent.iter().copied().fold(0.0, f64::max);
    let (mut weighted, mut sum_sq) = (0.0, 0.0);
    for level in (0..6).map(|j| 1000.0 + 2000.0 * j as f64) {
        let block_mean_var = (rms * (level / noise.field_reference_nt).powf(noise.field_exponent))
            .powi(2)
            * mean_fraction;
        // Both signs of every level.
        weighted += 2.0 * block_mean_var * level * level;
        sum_sq += 2.0 * level * level;
    }
    weighted.sqrt() / sum_sq
}

#[test]
fn without_nonlinearity_the_engine_recovers_the_twin_exactly() {
    // Noise, drift, transients and the true clock on; only the nonlinearity off. The drift is
    // uncorrelated with the field steps, the transients end inside the settle time, and the
    // true clock only shifts block edges by a sample: what is left is the noise, mostly its
    // field-dependent part (σ's std ≈ 2.3·10⁻⁶ for MASCOT, field_noise_sigma_std). Angles
    // carry the same relative error in radians. Bound: 5 standard deviations.
    let mut truth = mascot_truth();
    truth.effects.nonlinearity = false;
    let sigma_bound = 5.0 * field_noise_sigma_std(&truth);
    let angle_bound = sigma_bound.to_degrees() * 3600.0;
    assert!(sigma_bound < 2e-5, "the bound is no test: {sigma_bound}");
    for position in [1, 4] {
        let (sigma, _, angles) = linear_errors(&truth, position, 7);
        assert!(
            sigma <= sigma_bound,
            "position {position}: sigma off by {sigma:e} (bound {sigma_bound:e})"
        );
        assert!(
            angles <= angle_bound,
            "position {position}: angles off by {angles}\" (bound {angle_bound}\")"
        );
    }
}

#[test]
fn with_every_effect_on_the_engine_recovers_the_twin_as_closely() {
    // The nonlinearity adds model residuals of up to 1 nT rms (z), but it is built orthogonal
    // to the linear design over the program (docs/twin.md), so it moves Φ by < 10⁻⁷; the part
    // of the drift a quadratic trend cannot follow moves it by ≈ 3·10⁻⁷. What is left is the
    // noise: the bounds without the nonlinearity hold with every effect on, for every seed.
    let truth = mascot_truth();
    let sigma_bound = 5.0 * field_noise_sigma_std(&truth);
    let angle_bound = sigma_bound.to_degrees() * 3600.0;
    for seed in 1..=5 {
        for position in [1, 4] {
            let (sigma, _, angles) = linear_errors(&truth, position, seed);
            assert!(
                sigma <= sigma_bound,
                "seed {seed} position {position}: sigma off by {sigma:e} (bound {sigma_bound:e})"
            );
            assert!(
                angles <= angle_bound,
                "seed {seed} position {position}: angles off by {angles}\" (bound {angle_bound}\")"
            );
        }
    }
}

#[test]
fn the_printed_run_of_section_2_2_1_is_reproduced() {
    let truth = mascot_truth();
    let file = "14-01-10\\17-37-32.CCR";
    let setup = lin_setup(file, 1, 16.6);
    let samples = simulate(&truth, &setup, 2014).unwrap();
    let fit = calibrate_linear(&samples, &Matrix3::identity(), &LinearOptions::default()).unwrap();
    let printed = truth.measurement(file).unwrap();
    let phi = printed.phi.unwrap();
    let printed_phi = Matrix3::from_fn(|r, c| phi[r][c]);
    let expected = decompose(&printed_phi, &Matrix3::identity()).unwrap();
    assert!((fit.decomposition.sigma - expected.sigma).amax() < 2e-5);
    let b_or = Vector3::from(printed.b_or_ent.unwrap());
    assert!(
        (fit.b_or_mean_ent - b_or).amax() < 0.2,
        "{}",
        fit.b_or_mean_ent
    );
    let std = Vector3::from(printed.model_error_std_nt.unwrap());
    for a in 0..3 {
        let got = fit.model_error_nt.std[a];
        assert!(
            (got - std[a]).abs() < 0.1 * std[a] + 0.02,
            "axis {a}: {got} vs {}",
            std[a]
        );
    }
    assert!((fit.mean_sensor_temperature_c - 16.6).abs() < 0.05);
}

#[test]
fn offsets_of_section_2_2_2_are_reproduced() {
    let truth = mascot_truth();
    let file = "14-01-10\\16-25-52.CCR";
    let samples = simulate(&truth, &offset_setup(file, 16.6), 2014).unwrap();
    let mappings: BTreeMap<i64, Matrix3<f64>> = (1..=4)
        .map(|id| (id, report_position(id).r_nom().unwrap()))
        .collect();
    let fit = calibrate_offset(&samples, &PAIRS, &mappings, &OffsetOptions::default()).unwrap();
    let printed = truth.measurement(file).unwrap();
    let offset = Vector3::from(printed.offset_ent.unwrap());
    let residual = Vector3::from(printed.residual_ent.unwrap());
    // The drift of the residual field during the 800 s of the run (≤ 1.5 nT, slow) moves the
    // pair means by a few hundredths at most; each mean's noise is 0.05/√1900 ≈ 0.001.
    assert!(
        (fit.offset_ent - offset).amax() < 0.05,
        "{} vs {}",
        fit.offset_ent,
        offset
    );
    assert!(
        (fit.residual_ent - residual).amax() < 0.05,
        "{} vs {}",
        fit.residual_ent,
        residual
    );
}

#[test]
fn the_same_seed_gives_the_same_samples_and_another_seed_others() {
    let truth = mascot_truth();
    let setup = lin_setup("14-01-13\\08-12-34.CCR", 1, -12.0);
    let a = simulate(&truth, &setup, 1).unwrap();
    let b = simulate(&truth, &setup, 1).unwrap();
    let c = simulate(&truth, &setup, 2).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.raw_ent, c.raw_ent);
    // The program is the same; the wandering clock moves a step's edge by a sample at most.
    let moved = a
        .field_nt
        .iter()
        .zip(&c.field_nt)
        .filter(|(x, y)| x != y)
        .count();
    assert!(moved <= 73, "{moved} samples of the field differ");
}

#[test]
fn effects_off_give_the_ideal_instrument() {
    let mut truth = mascot_truth();
    truth.effects = Effects::none();
    let setup = lin_setup("14-01-13\\08-12-34.CCR", 1, 20.0);
    let samples = simulate(&truth, &setup, 1).unwrap();
    let fit = calibrate_linear(
        &samples,
        &Matrix3::identity(),
        &LinearOptions {
            settle_s: 0.0,
            ..LinearOptions::default()
        },
    )
    .unwrap();
    let expected = truth.phi_at(20.0, Some("1")).unwrap();
    assert!((fit.decomposition.phi - expected).amax() < 1e-12);
    assert!(fit.model_error_nt.std.amax() < 1e-9);
}

/// What the normal/turned method measures on the twin: the offset at the run's temperature
/// plus half the residual field the two positions do not cancel (the sensor's axes are not
/// exactly along the coil axes, docs/mathematics.md).
fn expected_offset(truth: &TwinTruth, t_c: f64) -> Vector3<f64> {
    let orientation = positions();
    let seen = |id: i64| {
        let o = &orientation[&id];
        truth
            .phi_at(t_c, o.position.as_deref())
            .unwrap()
            .try_inverse()
            .unwrap()
            * o.coil_to_sensor
            * Vector3::from(truth.coil.residual_nt)
    };
    let xy = 0.5 * (seen(1) + seen(2));
    let z = 0.5 * (seen(3) + seen(4));
    truth.offset_at(t_c) + Vector3::new(xy.x, xy.y, z.z)
}

#[test]
fn offsets_from_the_polynomials_are_recovered_without_drift() {
    // Every effect but the drift and the disturbance after a turn (whose sign is the turn's
    // own; the next test bounds it). What remains is the noise of the position means: the 1/f
    // part, whose slow terms the normal and the turned position share, carries ≈ 0.011 enT
    // rms into a 190 s mean (S_w f_c (ln(1/(f_lo T)) + 0.4) with S_w = 0.003²/5 Hz⁻¹,
    // f_c = 14 Hz, f_lo = 10⁻⁴ Hz); 0.05 enT is above four times that.
    let mut truth = mascot_truth();
    truth.effects.drift = false;
    truth.coil.turn_disturbance_ent = 0.0;
    let t_c = -40.0;
    let samples = simulate(&truth, &offset_setup("14-01-13\\10-25-04.CCR", t_c), 5).unwrap();
    let fit = calibrate_offset(
        &samples,
        &PAIRS,
        &BTreeMap::new(),
        &OffsetOptions::default(),
    )
    .unwrap();
    let expected = expected_offset(&truth, t_c);
    assert!(
        (fit.offset_ent - expected).amax() < 0.05,
        "{} vs {}",
        fit.offset_ent,
        expected
    );
    // The leak itself is real and larger than the bound: the pair does not measure B_off alone.
    assert!((expected - truth.offset_at(t_c)).amax() > 0.05);
}

#[test]
fn with_drift_an_offset_pair_is_off_by_at_most_half_the_drift_between_its_visits() {
    // The residual field drifts by at most 2π·3 nT·(0.7/240 min + 0.3/120 min) ≈ 1.7·10⁻³ nT/s;
    // the two positions of a pair are 200 s apart, so a pair's offset moves by at most
    // ½ · 0.34 nT. Each visit begins with the disturbance of a placed box, of either sign,
    // whose mean over the settled part of the visit (10 s to 200 s) is a·τ/190 s·(e^(−10/τ) −
    // e^(−200/τ)): a pair's offset moves by at most that. Plus the 0.05 enT of the quiet case.
    let truth = mascot_truth();
    let t_c = -40.0;
    let drift =
        0.5 * 2.0 * std::f64::consts::PI * truth.coil.drift_nt * (0.7 / 240.0 + 0.3 / 120.0) / 60.0
            * 200.0;
    let (a, tau) = (
        truth.coil.turn_disturbance_ent,
        truth.coil.turn_disturbance_s,
    );
    let settle = OffsetOptions::default().settle_s;
    let disturbance = a * tau / (200.0 - settle) * ((-settle / tau).exp() - (-200.0 / tau).exp());
    let bound = drift + disturbance + 0.05;
    for seed in 1..=5 {
        let samples = simulate(&truth, &offset_setup("14-01-13\\10-25-04.CCR", t_c), seed).unwrap();
        let fit = calibrate_offset(
            &samples,
            &PAIRS,
            &BTreeMap::new(),
            &OffsetOptions::default(),
        )
        .unwrap();
        let error = (fit.offset_ent - expected_offset(&truth, t_c)).amax();
        assert!(error < bound, "seed {seed}: {error} ≥ {bound}");
    }
}

#[test]
fn the_twin_is_a_data_source_like_any_other() {
    use fluxcamp::data::{DataSource, TwinSource};
    let setup = lin_setup("14-01-13\\08-12-34.CCR", 1, -12.0);
    let source = TwinSource::new(mascot_truth(), 3, [setup.clone()]);
    let samples = source.load("14-01-13\\08-12-34.CCR").unwrap();
    assert_eq!(samples, simulate(&mascot_truth(), &setup, 3).unwrap());
    let err = source.load("14-01-13\\99-99-99.CCR").unwrap_err();
    assert!(err.to_string().contains("in no data table"), "{err}");
    assert!(source.describe().contains("seed 3"));
}

#[test]
fn the_boxcar_response_matches_the_printed_amplitude_tables_below_8_hz() {
    // Each table normalised to the mean of its three lowest frequencies, against sinc(f/f_s)
    // at the printed sampling frequency: within 2 % for every row below 8 Hz (the largest
    // deviation is at 7.9 Hz: 1.4 / 1.7 / 0.8 % in 7.3.1, 1.3 / 2.0 / 0.5 % in 6.4.1), except
    // the 5.01 Hz row of 6.4.1, which lies 34 / 11 / 35 % below its neighbours in the report's
    // own table (7.3.1 has it where sinc puts it) and which the twin therefore does not follow.
    use fluxcamp::data::twin::boxcar_gain;
    let reference: toml::Value =
        toml::from_str(include_str!("fixtures/mascot_2014_reported.toml")).unwrap();
    for table in reference["frequency"].as_array().unwrap() {
        let section = table["section"].as_str().unwrap();
        let fs = table["fs_mean_hz"].as_float().unwrap();
        let mut rows: Vec<[f64; 4]> = table["amplitudes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                let r = r.as_array().unwrap();
                [0, 1, 2, 3].map(|i| r[i].as_float().unwrap())
            })
            .collect();
        rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let plateau = [1, 2, 3].map(|a| rows[..3].iter().map(|r| r[a]).sum::<f64>() / 3.0);
        for row in rows.iter().filter(|r| r[0] < 8.0) {
            let gain = boxcar_gain(row[0], fs);
            for a in 0..3 {
                let deviation = (row[a + 1] / plateau[a] - gain) / gain;
                if section == "6.4.1" && row[0] == 5.01 {
                    assert!(deviation < -0.1, "the outlier row moved: {deviation}");
                } else {
                    assert!(
                        deviation.abs() < 0.02,
                        "{section} {} Hz axis {a}: {:.2} %",
                        row[0],
                        100.0 * deviation
                    );
                }
            }
        }
    }
}

/// Every field of a twin truth, as a dotted path (`coil.drift_components`), from its TOML.
fn field_paths(value: &toml::Value, prefix: &str, out: &mut std::collections::BTreeSet<String>) {
    match value {
        toml::Value::Table(table) => {
            for (key, v) in table {
                // Positions are keyed by their id: `mounting.positions.<id>`.
                let key = if prefix == "mounting.positions" {
                    "<id>"
                } else {
                    key
                };
                let path = if prefix.is_empty() {
                    key.to_string()
                } else {
                    format!("{prefix}.{key}")
                };
                field_paths(v, &path, out);
            }
        }
        toml::Value::Array(items)
            if items.iter().all(toml::Value::is_table) && !items.is_empty() =>
        {
            if prefix == "coil.drift_components" {
                out.insert(prefix.to_string());
            } else {
                for item in items {
                    field_paths(item, prefix, out);
                }
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

/// docs/twin.md documents every field of the truth, and nothing that is not one: a number the
/// twin uses without a row in that table is a hidden number.
#[test]
fn the_field_table_of_the_docs_is_the_truth_s_fields() {
    let mut fields = std::collections::BTreeSet::new();
    // Serialised, a truth shows every field it has, the optional ones of a measurement too.
    let mut truth: TwinTruth =
        TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    truth.measurements = vec![fluxcamp::data::twin::MeasurementTruth {
        file: "x".into(),
        phi: Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        b_or_ent: Some([0.0; 3]),
        model_error_std_nt: Some([0.0; 3]),
        mean_sensor_temperature_c: Some(0.0),
        offset_ent: Some([0.0; 3]),
        residual_ent: Some([0.0; 3]),
        sample_rate_hz: Some(10.0),
        response: Some(vec![[1.0, 1.0, 1.0, 1.0]]),
    }];
    let serialised = toml::Value::try_from(&truth).unwrap();
    field_paths(&serialised, "", &mut fields);
    let docs = std::fs::read_to_string("docs/twin.md").unwrap();
    let documented: std::collections::BTreeSet<String> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`').map(|(field, _)| field.to_string()))
        .filter(|f| !f.contains(' '))
        .collect();
    let hidden: Vec<&String> = fields.difference(&documented).collect();
    assert!(
        hidden.is_empty(),
        "fields without a row in docs/twin.md: {hidden:?}"
    );
    let stale: Vec<&String> = documented
        .iter()
        .filter(|d| d.contains('.') || *d == "name")
        .filter(|d| !fields.contains(*d))
        .collect();
    assert!(
        stale.is_empty(),
        "rows of docs/twin.md that are no field: {stale:?}"
    );
}
