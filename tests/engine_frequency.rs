//! Frequency analysis against known truth: synthetic FREQ runs from the twin (boxcar response,
//! true rate 9.999182 Hz on a 10 Hz recorder clock, 41 frequencies from 1000 to 0.1 Hz, 0.05 enT
//! noise), and the report's own amplitude tables.

use fluxcamp::data::twin::{
    Effects, FieldProgram, MeasurementSetup, NoiseTruth, Orientation, ResponseTruth, TwinTruth,
    boxcar_gain, simulate,
};
use fluxcamp::engine::CoilAxis;
use fluxcamp::engine::frequency::{CornerMethod, FrequencyOptions, analyse_frequency, crossing};
use fluxcamp::plan::setups::box_rotation;
use std::collections::BTreeMap;

const TRUE_RATE_HZ: f64 = 9.999182;
/// `x` where `|sinc x| = 1/√2`.
const SINC_HALF_POWER: f64 = 0.442_946_470_689_452_3;

const FREQUENCIES_HZ: [f64; 41] = [
    1000.0, 794.0, 631.0, 501.0, 398.0, 316.0, 251.0, 199.0, 158.0, 126.0, 100.0, 79.4, 63.1, 50.1,
    39.8, 31.6, 25.1, 19.9, 15.8, 12.6, 10.0, 7.9, 6.31, 5.01, 3.98, 3.16, 2.51, 1.99, 1.58, 1.26,
    1.0, 0.79, 0.631, 0.501, 0.398, 0.316, 0.251, 0.199, 0.158, 0.126, 0.1,
];

fn truth() -> TwinTruth {
    let mut truth =
        TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    truth.clock.true_rate_hz = vec![TRUE_RATE_HZ];
    // A steady clock and exact frequencies: the bounds below are the analysis's precision.
    truth.clock.wander_hz = 0.0;
    truth.coil.phase_wander_rad = 0.0;
    truth.noise = NoiseTruth::default();
    // The continuous boxcar, whose corner is known in closed form.
    truth.response = ResponseTruth::boxcar();
    truth.effects = Effects {
        noise: true,
        frequency_response: true,
        true_clock: true,
        ..Effects::none()
    };
    truth
}

fn setup() -> MeasurementSetup {
    MeasurementSetup {
        file: "14-01-20\\10-00-00.CCR".into(),
        program: FieldProgram::Frequency {
            axis: CoilAxis::Y,
            amplitude_nt: 5000.0,
            frequencies_hz: FREQUENCIES_HZ.to_vec(),
            dwell_s: 60.0,
        },
        orientation: Orientation {
            position: None,
            coil_to_sensor: box_rotation(45.0, 126.0),
        },
        positions: BTreeMap::new(),
        start_s: 0.0,
        sensor_temperature_c: (20.0, 20.0),
        coil_temperature_c: None,
    }
}

/// The twin's recording of `setup` playing `frequencies_hz` on Y_c (5000 nT, 60 s each), seed 41.
fn sweep(
    truth: &TwinTruth,
    setup: &mut MeasurementSetup,
    frequencies_hz: Vec<f64>,
) -> fluxcamp::engine::samples::Samples {
    setup.program = FieldProgram::Frequency {
        axis: CoilAxis::Y,
        amplitude_nt: 5000.0,
        frequencies_hz,
        dwell_s: 60.0,
    };
    simulate(truth, setup, 41).unwrap()
}

#[test]
fn the_true_rate_amplitudes_and_corner_come_back() {
    let truth = truth();
    let setup = setup();
    let samples = simulate(&truth, &setup, 41).unwrap();
    let analysis = analyse_frequency(&samples, &FrequencyOptions::default()).unwrap();
    // f_s: every usable segment pins it to ~10⁻⁶ Hz or better; the bound is 2·10⁻⁵ Hz.
    for axis in 0..3 {
        let error = (analysis.fs_hz[axis].unwrap() - TRUE_RATE_HZ).abs();
        assert!(error < 2e-5, "axis {axis}: f_s off by {error:e} Hz");
    }
    // Amplitudes below 8 Hz against the twin's own: |Φ⁻¹ R e_Y|·5000 nT·sinc(f/f_s).
    let phi_inverse = truth.phi_at(20.0, None).unwrap().try_inverse().unwrap();
    let seen = phi_inverse * setup.orientation.coil_to_sensor * nalgebra::Vector3::y() * 5000.0;
    for segment in analysis.segments.iter().filter(|s| s.freq_hz < 8.0) {
        for axis in 0..3 {
            let expected = seen[axis].abs() * boxcar_gain(segment.freq_hz, TRUE_RATE_HZ);
            let got = segment.axes[axis].amplitude_ent;
            let relative = (got - expected).abs() / expected;
            assert!(
                relative < 0.005,
                "{} Hz axis {axis}: {got} vs {expected}",
                segment.freq_hz
            );
        }
    }
    // The corner: the boxcar's −3 dB point is 0.442 946 f_s = 4.4290 Hz.
    let corner = SINC_HALF_POWER * TRUE_RATE_HZ;
    for axis in 0..3 {
        let error = (analysis.f3db_hz[axis].unwrap() - corner).abs();
        assert!(
            error < 0.08,
            "axis {axis}: crossing at {} Hz",
            analysis.f3db_hz[axis].unwrap()
        );
    }
    let fitted = analyse_frequency(
        &samples,
        &FrequencyOptions {
            corner: CornerMethod::Fit,
            ..FrequencyOptions::default()
        },
    )
    .unwrap();
    for axis in 0..3 {
        let error = (fitted.f3db_hz[axis].unwrap() - corner).abs();
        assert!(
            error < 0.01,
            "axis {axis}: fitted corner at {} Hz",
            fitted.f3db_hz[axis].unwrap()
        );
    }
    // Excluded segments say why: 10 Hz is a multiple of f_s, 5.01 Hz sits next to Nyquist.
    let reason = |f: f64| {
        analysis
            .segments
            .iter()
            .find(|s| s.freq_hz == f)
            .unwrap()
            .axes[0]
            .excluded
            .as_ref()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    assert!(
        reason(10.0).contains("multiple of the sampling frequency"),
        "{}",
        reason(10.0)
    );
    assert!(reason(5.01).contains("Nyquist"), "{}", reason(5.01));
}

fn report_table(section: &str) -> Vec<[f64; 4]> {
    let reference: toml::Value =
        toml::from_str(include_str!("fixtures/mascot_2014_reported.toml")).unwrap();
    let table = reference["frequency"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["section"].as_str() == Some(section))
        .unwrap();
    table["amplitudes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let r = r.as_array().unwrap();
            [0, 1, 2, 3].map(|i| r[i].as_float().unwrap())
        })
        .collect()
}

/// The −3 dB crossing the report's own amplitude table implies, with the analysis' rules:
/// normalised to the mean of the three lowest frequencies, below the sampling frequency, the
/// segment next to Nyquist (5.01 Hz) and the multiple of f_s (10 Hz) excluded.
fn table_crossing(section: &str, axis: usize) -> f64 {
    let rows = report_table(section);
    let mut sorted = rows.clone();
    sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let plateau = sorted[..3].iter().map(|r| r[axis + 1]).sum::<f64>() / 3.0;
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r[0] < 10.0 && r[0] != 5.01)
        .map(|r| (r[0], r[axis + 1] / plateau))
        .collect();
    crossing(&points).unwrap()
}

#[test]
fn the_report_tables_imply_crossings_near_4_4_hz_not_the_printed_corners() {
    // The crossing of PCHIP through the printed amplitudes between 3.98 Hz and 6.31 Hz, pinned
    // to its fourth decimal. The report prints 5.10 / 4.86 / 5.02 Hz (6.4.1) and
    // 5.59 / 5.58 / 5.59 Hz (7.3.1); docs/frequency-response.md shows that no method tried gets
    // those from these tables.
    for (section, expected) in [
        ("6.4.1", [4.4330, 4.4095, 4.4214]),
        ("7.3.1", [4.4347, 4.4118, 4.4271]),
    ] {
        for (axis, expected) in expected.iter().enumerate() {
            let f = table_crossing(section, axis);
            assert!((f - expected).abs() < 5e-4, "{section} axis {axis}: {f:.4}");
        }
    }
}

/// A sweep whose lowest frequencies lie above Nyquist has no plateau to normalise the response
/// to: the analysis refuses it with why, where before it gave a corner with no complaint
/// (TERN's sweep cut to 70-200 Hz at 128 Hz: 89.45 Hz for a true 56.70 Hz).
#[test]
fn a_sweep_above_nyquist_only_gives_no_corner() {
    let truth = truth();
    let mut setup = setup();
    // Between Nyquist (5 Hz) and the rate (10 Hz), clear of both.
    let above = vec![6.31, 7.0, 7.9, 8.7];
    let samples = sweep(&truth, &mut setup, above);
    for corner in [CornerMethod::Crossing, CornerMethod::Fit] {
        let options = FrequencyOptions {
            corner,
            ..FrequencyOptions::default()
        };
        let error = analyse_frequency(&samples, &options)
            .unwrap_err()
            .to_string();
        assert!(error.contains("above Nyquist"), "{error}");
    }
}

/// An axis that sees the field only by cross-talk pins f_s far less well than the one that sees
/// it: the inverse-variance mean follows what each axis knows, the plain mean (the report's
/// rule) takes the weak axes' scatter in full. The box is turned 1° about X_m, so with the field
/// on Y_c the sensor's Z sees 1.7 % of it and X only its misalignment's share. Over 8 seeds the
/// weighted mean is within 4 of its stated 1σ of the truth every time (a 1-in-16 000 miss
/// for a normal error), and its rms error is less than a fifth of the plain mean's.
#[test]
fn the_weighted_rate_follows_the_axes_that_see_the_field() {
    use fluxcamp::engine::frequency::RateMean;
    let truth = truth();
    let mut setup = setup();
    setup.orientation.coil_to_sensor =
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), 1f64.to_radians())
            .into_inner();
    let (mut weighted_sq, mut plain_sq) = (0.0, 0.0);
    let seeds = 8;
    for seed in 0..seeds {
        let samples = simulate(&truth, &setup, 100 + seed).unwrap();
        let weighted = analyse_frequency(&samples, &FrequencyOptions::default()).unwrap();
        let plain = analyse_frequency(
            &samples,
            &FrequencyOptions {
                rate_mean: RateMean::Unweighted,
                ..FrequencyOptions::default()
            },
        )
        .unwrap();
        assert_eq!(
            weighted.fs_hz, plain.fs_hz,
            "the axes' own values do not change"
        );
        let error = weighted.fs_mean_hz - TRUE_RATE_HZ;
        assert!(
            error.abs() < 4.0 * weighted.fs_mean_std_hz,
            "seed {seed}: weighted f_s off by {error:e} Hz, stated 1σ {:e}",
            weighted.fs_mean_std_hz
        );
        weighted_sq += error * error;
        plain_sq += (plain.fs_mean_hz - TRUE_RATE_HZ).powi(2);
    }
    let (weighted_rms, plain_rms) = (
        (weighted_sq / seeds as f64).sqrt(),
        (plain_sq / seeds as f64).sqrt(),
    );
    eprintln!("rms error: weighted {weighted_rms:e} Hz, plain {plain_rms:e} Hz");
    assert!(
        weighted_rms < plain_rms / 5.0,
        "weighted {weighted_rms:e} Hz against plain {plain_rms:e} Hz"
    );
}

/// A sweep that starts near the corner (0.1 Hz, then 1.99 to 7.9 Hz): normalised to its three
/// lowest frequencies (0.1, 1.99 and 2.51 Hz, where the 4.43 Hz boxcar has fallen 0, 6 and 10 %)
/// the corner reads high and the analysis says by about how much; normalised at 0.1 Hz, far
/// below the corner, it reads true (the fitted boxcar corner, within 0.01 Hz on this twin).
#[test]
fn a_sweep_starting_near_the_corner_is_noted_and_a_reference_frequency_cures_it() {
    use fluxcamp::engine::frequency::Normalisation;
    let truth = truth();
    let corner = SINC_HALF_POWER * TRUE_RATE_HZ;
    let mut setup = setup();
    let near: Vec<f64> = FREQUENCIES_HZ
        .iter()
        .copied()
        .filter(|f| (1.99..=8.0).contains(f) || *f == 0.1)
        .collect();
    let samples = sweep(&truth, &mut setup, near);
    let options = |normalisation| FrequencyOptions {
        corner: CornerMethod::Fit,
        normalisation,
        ..FrequencyOptions::default()
    };
    let referenced = analyse_frequency(&samples, &options(Normalisation::At(0.1))).unwrap();
    for axis in 0..3 {
        let error = referenced.f3db_hz[axis].unwrap() - corner;
        assert!(error.abs() < 0.01, "axis {axis}: {error} Hz off at 0.1 Hz");
    }
    assert!(referenced.notes.is_empty(), "{:?}", referenced.notes);
    // The plateau of 0.1, 1.99 and 2.51 Hz has fallen 5.5 % on average; either method reads
    // the corner high, and the note's estimate of by how much (from the corner read, for a
    // boxcar) is within a tenth of the bias (the twin's response is that boxcar).
    for method in [CornerMethod::Crossing, CornerMethod::Fit] {
        let lowest = analyse_frequency(
            &samples,
            &FrequencyOptions {
                corner: method,
                ..options(Normalisation::Lowest(3))
            },
        )
        .unwrap();
        let high = lowest.f3db_hz[1].unwrap() / corner - 1.0;
        assert!(high > 0.01, "{method:?}: the corner reads {high:e} high");
        let note = lowest.notes.join(" ");
        assert!(note.contains("reads about"), "{note}");
        let said: f64 = note
            .split("reads about ")
            .nth(1)
            .and_then(|t| t.split(" %").next())
            .and_then(|t| t.parse().ok())
            .unwrap();
        assert!(
            (said / 100.0 - high).abs() < high / 10.0,
            "{method:?}: note says {said} %, the corner reads {:.2} % high",
            100.0 * high
        );
    }
    // A reference frequency the sweep does not play is refused with why.
    let error = analyse_frequency(&samples, &options(Normalisation::At(0.2)))
        .unwrap_err()
        .to_string();
    assert!(error.contains("plays no field at 0.2 Hz"), "{error}");
}

/// A sweep that stops above −3 dB: `crossing` refuses it and says how to go on, `fit`
/// extrapolates and says so.
#[test]
fn a_sweep_that_stops_above_minus_3_db_is_said_to() {
    let truth = truth();
    let mut setup = setup();
    let low: Vec<f64> = FREQUENCIES_HZ
        .iter()
        .copied()
        .filter(|f| *f <= 3.2)
        .collect();
    let samples = sweep(&truth, &mut setup, low);
    let error = analyse_frequency(&samples, &FrequencyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(error.contains("corner fit"), "{error}");
    let fitted = analyse_frequency(
        &samples,
        &FrequencyOptions {
            corner: CornerMethod::Fit,
            ..FrequencyOptions::default()
        },
    )
    .unwrap();
    assert_eq!(fitted.notes.len(), 3, "{:?}", fitted.notes);
    assert!(
        fitted.notes[0].contains("extrapolated"),
        "{}",
        fitted.notes[0]
    );
}

/// The amplitude threshold is the step's: raised to 5000 (an amplitude of 250 enT over the
/// twin's 0.05 enT of noise), the segments far above Nyquist, where the boxcar has fallen
/// below that, are left out of f_s with the amplitude as the reason, while the plateau keeps
/// every axis's f_s.
#[test]
fn the_amplitude_threshold_is_the_steps() {
    use fluxcamp::engine::frequency::Exclusion;
    let truth = truth();
    let samples = simulate(&truth, &setup(), 7).unwrap();
    let used = |a: &fluxcamp::engine::frequency::FrequencyAnalysis, axis: usize| -> usize {
        a.segments
            .iter()
            .filter(|s| s.axes[axis].excluded.is_none())
            .count()
    };
    let default = analyse_frequency(&samples, &FrequencyOptions::default()).unwrap();
    let strict = analyse_frequency(
        &samples,
        &FrequencyOptions {
            min_snr: 5000.0,
            ..FrequencyOptions::default()
        },
    )
    .unwrap();
    for axis in 0..3 {
        assert!(
            used(&strict, axis) < used(&default, axis) && used(&strict, axis) >= 10,
            "axis {axis}: {} against {}",
            used(&strict, axis),
            used(&default, axis)
        );
        assert!((strict.fs_hz[axis].unwrap() - TRUE_RATE_HZ).abs() < 2e-5);
    }
    let too_small = strict
        .segments
        .iter()
        .filter(|s| {
            matches!(
                s.axes[0].excluded,
                Some(Exclusion::AmplitudeTooSmall { snr }) if snr < 5000.0
            )
        })
        .count();
    assert!(too_small > 0);
    // A threshold that is no ratio is refused.
    let error = analyse_frequency(
        &samples,
        &FrequencyOptions {
            min_snr: f64::NAN,
            ..FrequencyOptions::default()
        },
    )
    .unwrap_err();
    assert!(error.to_string().contains("threshold"), "{error}");
}

/// A field along one coil axis on a sensor aligned with the coils (no misalignment, no turn):
/// only that sensor axis sees it. The analysis gives that axis's f_s and corner, none for the
/// two that see nothing (before, the whole step failed: "no segment gives the sampling
/// frequency on axis x"), takes the step's f_s from the axis that sees the field under either
/// rule, and says which axes it used. Bounds as for three axes above.
#[test]
fn a_field_that_one_axis_sees_gives_that_axis_and_says_so() {
    use fluxcamp::engine::frequency::RateMean;
    let mut truth = truth();
    truth.sensor.misalignment_deg = [vec![90.0], vec![90.0], vec![90.0]];
    truth.sensor.run_scatter_misalignment_deg = [0.0; 3];
    truth.mounting.rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut setup = setup();
    setup.orientation.coil_to_sensor = nalgebra::Matrix3::identity();
    let samples = simulate(&truth, &setup, 41).unwrap();
    for rate_mean in [RateMean::Weighted, RateMean::Unweighted] {
        let options = FrequencyOptions {
            rate_mean,
            ..FrequencyOptions::default()
        };
        let analysis = analyse_frequency(&samples, &options).unwrap();
        assert_eq!((analysis.fs_hz[0], analysis.fs_hz[2]), (None, None));
        assert_eq!((analysis.f3db_hz[0], analysis.f3db_hz[2]), (None, None));
        let fs = analysis.fs_hz[1].unwrap();
        assert!((fs - TRUE_RATE_HZ).abs() < 2e-5, "f_s {fs}");
        assert_eq!(analysis.fs_mean_hz, fs);
        let error = analysis.fs_mean_hz - TRUE_RATE_HZ;
        assert!(
            analysis.fs_mean_std_hz > 0.0 && error.abs() < 4.0 * analysis.fs_mean_std_hz,
            "{rate_mean:?}: f_s off by {error:e} Hz, stated 1σ {:e}",
            analysis.fs_mean_std_hz
        );
        let corner = SINC_HALF_POWER * TRUE_RATE_HZ;
        let f3db = analysis.f3db_hz[1].unwrap();
        assert!(
            (f3db - corner).abs() < 0.08,
            "f_3dB {f3db} against {corner}"
        );
        assert!(
            analysis
                .notes
                .iter()
                .any(|n| n.contains("only axis y sees the field") && n.contains("axes x, z give")),
            "{:?}",
            analysis.notes
        );
    }
}
