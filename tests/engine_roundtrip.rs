//! Round trips on synthetic data with known truth: the engine recovers Φ's parts, the offset
//! trend and the offsets from simulated LIN and OFFSET measurements.
//!
//! Data: the LIN11000XYZ program (±1000 … ±11000 nT on each axis, 24 s per step, zero field
//! between), a quadratic B^or drift of about 1 nT, 0.05 enT white noise and a step transient;
//! positions 1 and 4 of the report.
//!
//! Tolerances (from the issue, checked against the noise): with 15 800 used samples and an
//! rms excitation of ≈ 2700 nT per axis, one element of Φ is determined to ≈ 0.05 / (2700 ·
//! √15 800) ≈ 1.5·10⁻⁷, so σ within 2·10⁻⁶ and angles within 1″ (4.8·10⁻⁶ rad) are 10 to 30
//! standard deviations wide: they fail on a wrong model, not on noise. The mean of B^or is
//! known to ≈ 0.05 / √15 800 ≈ 4·10⁻⁴ enT per axis against the 0.02 bound.

mod common;

use common::*;
use fluxcamp::engine::*;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

fn position_1() -> AxisMapping {
    report_position(1)
}

fn position_2() -> AxisMapping {
    report_position(2)
}

fn position_3() -> AxisMapping {
    report_position(3)
}

fn position_4() -> AxisMapping {
    report_position(4)
}

fn arcsec(deg: f64) -> f64 {
    deg * 3600.0
}

fn check_linear_round_trip(mapping: AxisMapping, seed: u64) {
    let r_nom = mapping.r_nom().unwrap();
    let phi = mascot_like_phi();
    let program = lin_program(24.0);
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    let b_or = |t: f64| quadratic_b_or(t, duration_s);
    let samples = simulate(&program, &phi, &r_nom, b_or, seed);
    let truth = decompose(&phi, &r_nom).unwrap();

    let fit = calibrate_linear(&samples, &r_nom, &LinearOptions::default()).unwrap();
    let d = &fit.decomposition;

    let sigma_err = (d.sigma - truth.sigma).amax();
    assert!(sigma_err <= 2e-6, "sigma off by {sigma_err:e}");
    let mis = d.misalignment.as_array();
    let mis_truth = truth.misalignment.as_array();
    for i in 0..3 {
        let e = arcsec((mis[i] - mis_truth[i]).abs());
        assert!(e <= 1.0, "misalignment {i} off by {e}\"");
        let e = arcsec((d.rotation_angles_deg[i] - truth.rotation_angles_deg[i]).abs());
        assert!(e <= 1.0, "rotation angle {i} off by {e}\"");
    }
    let b_or_truth: Vector3<f64> =
        samples.t_s.iter().map(|t| b_or(*t)).sum::<Vector3<f64>>() / samples.len() as f64;
    let b_or_err = (fit.b_or_mean_ent - b_or_truth).amax();
    assert!(b_or_err <= 0.02, "mean B^or off by {b_or_err}");

    // The model residual is the white noise seen through Φ: about 0.05 nT per axis.
    for axis in 0..3 {
        let std = fit.model_error_nt.std[axis];
        assert!((0.04..0.06).contains(&std), "residual std {std}");
    }
    // 73 blocks of 24 s, each with 2 s dropped.
    assert_eq!(fit.blocks_used, 73);
    assert_eq!(fit.samples_used, 73 * 220);
    assert_eq!(fit.field_dwell_s, Some(24.0));
    assert_eq!(
        fit.field_duration_s,
        Some(22.0),
        "the dwell less the 2 s settled"
    );
    assert!((fit.raw_std_ent.mean.amax() - NOISE_ENT).abs() < 0.005);
    // The reported uncertainty of Φ matches the noise estimate of the module docs.
    let phi_std = fit.phi_std();
    assert!(phi_std.amax() < 5e-7 && phi_std.amin() > 5e-8, "{phi_std}");
}

#[test]
fn linear_fit_recovers_truth_in_position_1() {
    check_linear_round_trip(position_1(), 1);
}

#[test]
fn linear_fit_recovers_truth_in_position_4() {
    check_linear_round_trip(position_4(), 4);
}

#[test]
fn linear_fit_recovers_truth_for_every_trend_order_that_covers_the_drift() {
    let r_nom = Matrix3::identity();
    let phi = mascot_like_phi();
    let program = lin_program(24.0);
    let samples = simulate(
        &program,
        &phi,
        &r_nom,
        |_| Vector3::new(20.0, 10.0, -5.0),
        7,
    );
    for trend_order in 0..=3 {
        let options = LinearOptions {
            trend_order,
            ..LinearOptions::default()
        };
        let fit = calibrate_linear(&samples, &r_nom, &options).unwrap();
        assert_eq!(fit.b_or_scaled_coefficients.len(), trend_order + 1);
        assert!((fit.b_or_mean_ent - Vector3::new(20.0, 10.0, -5.0)).amax() < 0.02);
        assert!((fit.decomposition.phi - phi).amax() < 2e-6);
    }
}

/// The OFFSET_200 program: 200 s in each of positions 1, 2, 3, 4 at zero field, with a
/// decaying disturbance after every move of the box.
fn simulate_offset(phi: &Matrix3<f64>, b_off: Vector3<f64>, b_res_coil: Vector3<f64>) -> Samples {
    let rotations =
        [position_1(), position_2(), position_3(), position_4()].map(|m| m.r_nom().unwrap());
    simulate_offset_in(phi, b_off, b_res_coil, &rotations)
}

/// An offset run through positions 1 to 4 with the nominal rotations `rotations`.
fn simulate_offset_in(
    phi: &Matrix3<f64>,
    b_off: Vector3<f64>,
    b_res_coil: Vector3<f64>,
    rotations: &[Matrix3<f64>; 4],
) -> Samples {
    let mut all = Samples {
        position: Some(Vec::new()),
        ..Samples::default()
    };
    for (k, r) in rotations.iter().enumerate() {
        let r = *r;
        let program = [(200.0, Vector3::zeros())];
        // Disturbance: 5 enT decaying with 1.5 s after the move.
        let part = simulate(
            &program,
            phi,
            &Matrix3::identity(),
            |t| {
                b_off
                    + phi.try_inverse().unwrap() * (r * b_res_coil)
                    + Vector3::repeat(5.0) * (-t / 1.5).exp()
            },
            100 + k as u64,
        );
        let t0 = k as f64 * 200.0;
        all.t_s.extend(part.t_s.iter().map(|t| t + t0));
        all.field_nt.extend(part.field_nt);
        all.raw_ent.extend(part.raw_ent);
        all.t_sensor_c.extend(part.t_sensor_c);
        all.t_coil_c.extend(part.t_coil_c);
        all.position
            .as_mut()
            .unwrap()
            .extend(std::iter::repeat_n(k as i64 + 1, part.t_s.len()));
    }
    all
}

fn report_pairs() -> [OffsetPair; 3] {
    REPORT_PAIRS
}

fn report_mappings() -> BTreeMap<i64, Matrix3<f64>> {
    BTreeMap::from([
        (1, position_1().r_nom().unwrap()),
        (2, position_2().r_nom().unwrap()),
        (3, position_3().r_nom().unwrap()),
        (4, position_4().r_nom().unwrap()),
    ])
}

#[test]
fn offsets_are_recovered_from_an_ideal_axis_sensor() {
    // Sensor axes exactly along the coil axes (Φ = σ): the normal/turned method is exact.
    // Each position mean has a noise of 0.05 / √1900 ≈ 1.1·10⁻³ enT, far inside 0.02 enT.
    let sigma = Vector3::new(0.998496, 0.999127, 0.999074);
    let phi = Matrix3::from_diagonal(&sigma);
    let b_off = Vector3::new(19.58, 13.23, 7.75);
    let b_res_coil = Vector3::new(3.19, -2.26, 1.76);
    let samples = simulate_offset(&phi, b_off, b_res_coil);
    let fit = calibrate_offset(
        &samples,
        &report_pairs(),
        &report_mappings(),
        &OffsetOptions::default(),
    )
    .unwrap();
    assert!((fit.offset_ent - b_off).amax() < 0.02, "{}", fit.offset_ent);
    // B_res in sensor coordinates of the normal positions: σ⁻¹ R_normal B_res.
    let r1 = position_1().r_nom().unwrap();
    let r3 = position_3().r_nom().unwrap();
    let seen_1 = phi.try_inverse().unwrap() * r1 * b_res_coil;
    let seen_3 = phi.try_inverse().unwrap() * r3 * b_res_coil;
    let truth = Vector3::new(seen_1.x, seen_1.y, seen_3.z);
    assert!(
        (fit.residual_ent - truth).amax() < 0.02,
        "{}",
        fit.residual_ent
    );
    for axis in 0..3 {
        // Scatter of one sample's offset estimate: ½ √(2 · 0.05²) ≈ 0.035 enT.
        assert!((fit.offset_std_ent[axis] - 0.5 * (2.0f64).sqrt() * NOISE_ENT).abs() < 0.004);
        assert!(fit.offset_sem_ent[axis] < 1e-3);
    }
    assert_eq!(fit.positions.len(), 4);
}

#[test]
fn misaligned_sensor_leaks_the_residual_field_of_other_axes_into_the_offset() {
    // With a real sensor (axes 1.7° off the coil axes) the turned position does not flip the
    // whole field seen by an axis: the other coil axes' residual field leaks in through the
    // off-diagonal of Φ⁻¹. The estimate is B_off + ½ (Φ⁻¹ (R_n + R_t) B_res)_i; the engine
    // measures exactly that, within noise. For the MASCOT residual field this bias is up to
    // 0.05 enT, larger than the round-trip bound: the report's method carries it too.
    let phi = mascot_like_phi();
    let b_off = Vector3::new(19.58, 13.23, 7.75);
    let b_res_coil = Vector3::new(3.19, -2.26, 1.76);
    let samples = simulate_offset(&phi, b_off, b_res_coil);
    let fit = calibrate_offset(
        &samples,
        &report_pairs(),
        &report_mappings(),
        &OffsetOptions::default(),
    )
    .unwrap();
    let phi_inv = phi.try_inverse().unwrap();
    let r = |m: AxisMapping| m.r_nom().unwrap();
    let leak_xy = 0.5 * phi_inv * (r(position_1()) + r(position_2())) * b_res_coil;
    let leak_z = 0.5 * phi_inv * (r(position_3()) + r(position_4())) * b_res_coil;
    let expected = b_off + Vector3::new(leak_xy.x, leak_xy.y, leak_z.z);
    assert!(
        (fit.offset_ent - expected).amax() < 0.02,
        "{} vs {}",
        fit.offset_ent,
        expected
    );
    assert!((fit.offset_ent - b_off).amax() > 0.02, "the leak is real");
}

/// A sensor tilted 3° about its own X axis on its bracket (the report's four positions, then
/// `turn 3 deg about X_m`): no position turns an axis exactly onto its opposite, so the pair
/// formula would leak sin 3° of the residual field into Y and Z (up to 0.1 enT with this
/// field). The offsets are solved over all four positions instead: within 0.02 enT of the
/// truth on an ideal-axis sensor (the position means' noise is 1.1·10⁻³ enT), the leak of the
/// pair formula five times that bound, and the stated 1σ at the position means' noise.
#[test]
fn a_tilted_mounting_gives_its_offsets_from_every_position() {
    use fluxcamp::engine::OffsetMethod;
    let tilt = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 3f64.to_radians())
        .into_inner()
        .transpose();
    let rotations =
        [position_1(), position_2(), position_3(), position_4()].map(|m| tilt * m.r_nom().unwrap());
    let sigma = Vector3::new(0.998496, 0.999127, 0.999074);
    let phi = Matrix3::from_diagonal(&sigma);
    let b_off = Vector3::new(19.58, 13.23, 7.75);
    // A residual field of the size a facility leaves: the leak grows with it.
    let b_res_coil = Vector3::new(3.19, -2.26, 1.76) * 2.0;
    let samples = simulate_offset_in(&phi, b_off, b_res_coil, &rotations);
    let tilted: BTreeMap<i64, Matrix3<f64>> =
        (1..=4).map(|id| (id, rotations[id as usize - 1])).collect();
    let fit = calibrate_offset(
        &samples,
        &report_pairs(),
        &tilted,
        &OffsetOptions::default(),
    )
    .unwrap();
    assert_eq!(fit.method, OffsetMethod::LeastSquares);
    assert!(
        (fit.offset_ent - b_off).amax() < 0.02,
        "{} vs {b_off}",
        fit.offset_ent
    );
    for axis in 0..3 {
        assert!(
            fit.offset_sem_ent[axis] > 1e-4 && fit.offset_sem_ent[axis] < 2e-3,
            "{}",
            fit.offset_sem_ent
        );
    }
    // B_res in the sensor coordinates of each axis's normal position, as the pairs give it.
    let seen_1 = phi.try_inverse().unwrap() * rotations[0] * b_res_coil;
    let seen_3 = phi.try_inverse().unwrap() * rotations[2] * b_res_coil;
    let residual = Vector3::new(seen_1.x, seen_1.y, seen_3.z);
    assert!(
        (fit.residual_ent - residual).amax() < 0.02,
        "{} vs {residual}",
        fit.residual_ent
    );
    // The pair formula on the same data, told the untilted positions: off by the leak.
    let pairs_only = calibrate_offset(
        &samples,
        &report_pairs(),
        &report_mappings(),
        &OffsetOptions::default(),
    )
    .unwrap();
    assert_eq!(pairs_only.method, OffsetMethod::Pairs);
    let leak = (pairs_only.offset_ent - b_off).amax();
    assert!(leak > 0.1, "the pair formula's leak: {leak}");
}

#[test]
fn without_the_settle_time_step_transients_bias_the_sensitivity() {
    // The same data with nothing dropped: the transient samples pull σ off the truth by far
    // more than the 2·10⁻⁶ the settled fit achieves, which shows the settle time is what
    // removes them.
    let r_nom = Matrix3::identity();
    let phi = mascot_like_phi();
    let samples = simulate(&lin_program(24.0), &phi, &r_nom, |_| Vector3::zeros(), 3);
    let truth = decompose(&phi, &r_nom).unwrap();
    let unsettled = LinearOptions {
        settle_s: 0.0,
        ..LinearOptions::default()
    };
    let fit = calibrate_linear(&samples, &r_nom, &unsettled).unwrap();
    assert!((fit.decomposition.sigma - truth.sigma).amax() > 1e-4);
}

/// Φ by one Householder QR of the whole augmented design, the plain textbook solution the
/// block-wise factorisation must agree with.
fn phi_by_direct_qr(samples: &Samples, options: &LinearOptions) -> Matrix3<f64> {
    let blocks = fluxcamp::engine::linear::field_blocks(samples, options.step_tolerance_nt);
    let mut rows: Vec<usize> = Vec::new();
    for b in blocks {
        let t0 = samples.t_s[b.start];
        rows.extend(b.filter(|&i| samples.t_s[i] >= t0 + options.settle_s));
    }
    let (t_first, t_last) = (samples.t_s[rows[0]], samples.t_s[*rows.last().unwrap()]);
    let n_poly = options.trend_order + 1;
    let n_params = 3 + n_poly;
    let mut a = nalgebra::DMatrix::<f64>::zeros(rows.len(), n_params + 3);
    for (row, &i) in rows.iter().enumerate() {
        let tau = (samples.t_s[i] - 0.5 * (t_first + t_last)) / (0.5 * (t_last - t_first));
        for axis in 0..3 {
            a[(row, axis)] = samples.raw_ent[i][axis];
            a[(row, n_params + axis)] = samples.field_nt[i][axis];
        }
        for k in 0..n_poly {
            a[(row, 3 + k)] = tau.powi(k as i32);
        }
    }
    let r = a.qr().unpack_r();
    let x = r
        .view((0, 0), (n_params, n_params))
        .into_owned()
        .solve_upper_triangular(&r.view((0, n_params), (n_params, 3)).into_owned())
        .unwrap();
    Matrix3::from_fn(|row, col| x[(col, row)])
}

#[test]
fn block_wise_factorisation_agrees_with_one_direct_qr() {
    let phi = mascot_like_phi();
    let program = lin_program(24.0);
    let mut samples = simulate(
        &program,
        &phi,
        &Matrix3::identity(),
        |t| quadratic_b_or(t, 1752.0),
        21,
    );
    for trend_order in 0..=3 {
        let options = LinearOptions {
            trend_order,
            ..LinearOptions::default()
        };
        let fit = calibrate_linear(&samples, &Matrix3::identity(), &options).unwrap();
        let direct = phi_by_direct_qr(&samples, &options);
        let diff = (fit.decomposition.phi - direct).amax();
        assert!(diff < 1e-12, "order {trend_order}: {diff:e}");
    }
    // A field that wanders within the step tolerance takes the general path of every block.
    for (i, f) in samples.field_nt.iter_mut().enumerate() {
        *f += Vector3::repeat(0.1 * ((i % 7) as f64 / 7.0 - 0.5));
    }
    let options = LinearOptions::default();
    let fit = calibrate_linear(&samples, &Matrix3::identity(), &options).unwrap();
    let diff = (fit.decomposition.phi - phi_by_direct_qr(&samples, &options)).amax();
    assert!(diff < 1e-12, "wandering field: {diff:e}");
}

/// The residuals the figures plot are the ones the fit's model quality summarises: the same
/// samples, the same extremes, and a standard deviation equal to the one from the QR's
/// residual sums (n − 1 denominators on both sides, so only rounding differs).
#[test]
fn residuals_agree_with_the_model_quality() {
    let r_nom = position_1().r_nom().unwrap();
    let samples = simulate_lin(&r_nom, 3);
    let options = LinearOptions::default();
    let fit = calibrate_linear(&samples, &r_nom, &options).unwrap();
    let residuals = fit.residuals_nt(&samples, &options);
    assert_eq!(residuals.len(), fit.samples_used);
    for axis in 0..3 {
        let values: Vec<f64> = residuals.iter().map(|(_, e)| e[axis]).collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = (values.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let max = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = values.iter().cloned().fold(f64::INFINITY, f64::min);
        // The design holds a constant column, so the residuals' mean is zero to rounding.
        assert!(mean.abs() < 1e-9, "axis {axis}: mean residual {mean:e}");
        assert!((std / fit.model_error_nt.std[axis] - 1.0).abs() < 1e-6);
        assert!((max - fit.model_error_nt.max[axis]).abs() < 1e-9);
        assert!((min - fit.model_error_nt.min[axis]).abs() < 1e-9);
    }
}
