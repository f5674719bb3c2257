//! Thermal calibration over many steps: polynomial fits over synthetic steps with known
//! polynomials (the report's 8.1.1–8.1.3 coefficients), their uncertainties, the propagation of
//! `Φ`'s covariance to `σ`, `ξ` and the rotation angles, and the errors.
//!
//! Statistics. A coefficient fitted over `N` steps with `p` coefficients has its 1σ estimated
//! from the residuals with `ν = N − p` degrees of freedom, so for Gaussian noise its error in
//! units of the reported σ follows Student's t with ν degrees of freedom, not a unit normal:
//! the fraction within ±2σ is `P(|t_ν| < 2)` (93.8 % for the 19 linear steps at order 1, 91.4 %
//! for the 9 offset steps, 86.1 % for the 5 frequency steps), and the mean |error|/σ is `E|t_ν|`
//! (0.82, 0.85, 0.92). Measured with the true noise σ instead, the fraction is 95.45 %. The tests
//! compare the observed fractions and means over 200 seeds with these values, within 3
//! binomial (or sample) standard deviations of 200 trials per coefficient.

mod common;
#[path = "common/thermal_steps.rs"]
mod thermal_steps;

use fluxcamp::engine::thermal::ThermalFrequency;
use fluxcamp::engine::*;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thermal_steps::*;

#[test]
fn student_t_helpers_match_tables() {
    // Two-sided 95 % points: t_3 = 3.182, t_10 = 2.228, t_17 = 2.110.
    assert!((student_t_coverage(3.182, 3) - 0.95).abs() < 2e-4);
    assert!((student_t_coverage(2.228, 10) - 0.95).abs() < 2e-4);
    assert!((student_t_coverage(2.110, 17) - 0.95).abs() < 2e-4);
    // E|t_3| = 2√3/π.
    assert!((student_t_mean_abs(3) - 2.0 * 3f64.sqrt() / std::f64::consts::PI).abs() < 1e-12);
    // E|t_17| = 0.835384, E|t_200| = 0.800892 (√(ν/π) Γ((ν−1)/2)/Γ(ν/2)).
    assert!((student_t_mean_abs(17) - 0.835384).abs() < 1e-6);
    assert!((student_t_mean_abs(200) - 0.800892).abs() < 1e-6);
}

// ---- Coverage over seeds ---------------------------------------------------------------------

/// Errors of the coefficients in units of their reported σ and of the σ the true noise gives.
#[derive(Default)]
struct Coverage {
    /// Per coefficient (family, axis, power): |error| / reported σ over the seeds.
    reported: Vec<Vec<f64>>,
    /// The same in units of the σ the true noise level gives.
    true_noise: Vec<Vec<f64>>,
}

impl Coverage {
    fn add(&mut self, slot: usize, fit: &PolynomialFit, truth: &[f64], noise: f64) {
        let std = fit.coefficient_std.as_ref().expect("degrees of freedom");
        let s = fit.residual_std.expect("degrees of freedom");
        for (k, (c, t)) in fit.coefficients.iter().zip(truth).enumerate() {
            let index = slot * truth.len() + k;
            if self.reported.len() <= index {
                self.reported.resize(index + 1, Vec::new());
                self.true_noise.resize(index + 1, Vec::new());
            }
            let error = (c - t).abs();
            self.reported[index].push(error / std[k]);
            self.true_noise[index].push(error / (std[k] * noise / s));
        }
    }

    /// Checks every coefficient's coverage of ±2σ and its mean |error|/σ against Student's t
    /// with ν degrees of freedom, and the true-noise coverage against the normal 95.45 %.
    fn check(&self, what: &str, nu: usize) -> (f64, f64, f64) {
        let p = student_t_coverage(2.0, nu);
        let mean_abs = student_t_mean_abs(nu);
        // Var |t| = ν/(ν−2) − (E|t|)², finite for ν > 2.
        let sd_abs = (nu as f64 / (nu as f64 - 2.0) - mean_abs * mean_abs).sqrt();
        let p_normal = 0.9545;
        let n = SEEDS as f64;
        let band = |p: f64| 3.0 * (p * (1.0 - p) / n).sqrt();
        let fraction = |v: &[f64]| v.iter().filter(|e| **e <= 2.0).count() as f64 / v.len() as f64;
        for (k, (reported, true_noise)) in self.reported.iter().zip(&self.true_noise).enumerate() {
            let f = fraction(reported);
            assert!(
                f >= p - band(p),
                "{what} coefficient {k}: {f} within 2σ, expected {p:.4}"
            );
            let m = reported.iter().sum::<f64>() / n;
            assert!(
                (m - mean_abs).abs() <= 3.0 * sd_abs / n.sqrt(),
                "{what} coefficient {k}: mean |error|/σ {m:.3}, expected {mean_abs:.3}"
            );
            let f = fraction(true_noise);
            assert!(
                f >= p_normal - band(p_normal),
                "{what} coefficient {k}: {f} within 2 true σ, expected 0.9545"
            );
        }
        let pooled = |v: &[Vec<f64>]| {
            let all: Vec<f64> = v.iter().flatten().copied().collect();
            (fraction(&all), all.iter().sum::<f64>() / all.len() as f64)
        };
        let (reported_fraction, reported_mean) = pooled(&self.reported);
        let (true_fraction, _) = pooled(&self.true_noise);
        eprintln!(
            "{what}: ν = {nu}: within 2 reported σ {reported_fraction:.4} (expected {p:.4}), mean \
             |error|/σ {reported_mean:.3} (expected {mean_abs:.3}); within 2 true σ \
             {true_fraction:.4} (expected 0.9545)"
        );
        (reported_fraction, reported_mean, true_fraction)
    }
}

fn linear_coverage(order: usize) {
    let quadratic = order == 2;
    let sigma = if quadratic {
        rows_quadratic(&SIGMA, 2e-8)
    } else {
        rows(&SIGMA)
    };
    let misalignment = if quadratic {
        rows_quadratic(&MISALIGNMENT_DEG, -3e-7)
    } else {
        rows(&MISALIGNMENT_DEG)
    };
    let b_or = if quadratic {
        rows_quadratic(&B_OR_ENT, 1e-4)
    } else {
        rows(&B_OR_ENT)
    };
    let noise = [SIGMA_NOISE, MISALIGNMENT_NOISE_DEG, B_OR_NOISE_ENT];
    let mut coverage = Coverage::default();
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let steps = linear_steps(
            &LINEAR_TEMPERATURES_C,
            &sigma,
            &misalignment,
            &b_or,
            noise,
            &mut rng,
        );
        let fit = thermal_linear(&named(&steps), order).unwrap();
        for axis in 0..3 {
            coverage.add(axis, &fit.sigma[axis], &sigma[axis], noise[0]);
            coverage.add(
                3 + axis,
                &fit.misalignment_deg[axis],
                &misalignment[axis],
                noise[1],
            );
            coverage.add(6 + axis, &fit.b_or_ent[axis], &b_or[axis], noise[2]);
        }
    }
    let nu = LINEAR_TEMPERATURES_C.len() - (order + 1);
    let (_, mean, true_fraction) = coverage.check(&format!("linear, order {order}"), nu);
    // The σ are honest, not huge: a mean |error|/σ near 0.8 (the mean of |t|), not near 0.
    assert!((0.7..0.95).contains(&mean), "{mean}");
    // Pooled over 200 seeds and every coefficient, with the true noise's σ: the normal 95.45 %
    // within 3 binomial standard deviations of 200 · 9 independent polynomials.
    assert!(true_fraction >= 0.9545 - 3.0 * (0.9545f64 * 0.0455 / 1800.0).sqrt());
}

#[test]
fn thermal_linear_order_1_covers_the_truth_as_its_uncertainty_says() {
    linear_coverage(1);
}

#[test]
fn thermal_linear_order_2_covers_the_truth_as_its_uncertainty_says() {
    linear_coverage(2);
}

#[test]
fn thermal_offset_and_frequency_cover_the_truth_as_their_uncertainty_says() {
    let b_off = rows(&B_OFF_ENT);
    let f3db = rows(&F3DB_HZ);
    let mut offsets = Coverage::default();
    let mut frequencies = Coverage::default();
    for seed in 0..SEEDS {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let mut draw = |s: f64| s * Distribution::<f64>::sample(&StandardNormal, &mut rng);
        let steps: Vec<OffsetCalibration> = OFFSET_TEMPERATURES_C
            .iter()
            .map(|&t| {
                offset_step(
                    t,
                    Vector3::from_fn(|i, _| poly(&b_off[i], t) + draw(B_OFF_NOISE_ENT)),
                )
            })
            .collect();
        let fit = thermal_offset(&named(&steps), 1).unwrap();
        for (axis, (fit, truth)) in fit.offset_ent.iter().zip(&b_off).enumerate() {
            offsets.add(axis, fit, truth, B_OFF_NOISE_ENT);
        }
        let inputs: Vec<(String, Result<FrequencyStepSummary, String>)> = FREQUENCY_TEMPERATURES_C
            .iter()
            .map(|&t| {
                let summary = FrequencyStepSummary {
                    mean_sensor_temperature_c: t,
                    f3db_hz: [0, 1, 2].map(|i| poly(&f3db[i], t) + draw(F3DB_NOISE_HZ)),
                    sample_rate_hz: 10.0 + draw(0.0017),
                    sample_rate_std_hz: None,
                };
                (format!("FREQ{t}"), Ok(summary))
            })
            .collect();
        let fit = thermal_frequency(&inputs, 1).unwrap();
        for (axis, (fit, truth)) in fit.f3db_hz.iter().zip(&f3db).enumerate() {
            frequencies.add(axis, fit, truth, F3DB_NOISE_HZ);
        }
    }
    offsets.check("offset, order 1", OFFSET_TEMPERATURES_C.len() - 2);
    frequencies.check("frequency, order 1", FREQUENCY_TEMPERATURES_C.len() - 2);
}

// ---- Exact recovery ----------------------------------------------------------------------------

#[test]
fn noiseless_steps_give_the_polynomials_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for order in [1, 2] {
        let c2 = if order == 2 { 1.0 } else { 0.0 };
        let sigma = rows_quadratic(&SIGMA, 2e-8 * c2);
        let misalignment = rows_quadratic(&MISALIGNMENT_DEG, -3e-7 * c2);
        let b_or = rows_quadratic(&B_OR_ENT, 1e-4 * c2);
        let steps = linear_steps(
            &LINEAR_TEMPERATURES_C,
            &sigma,
            &misalignment,
            &b_or,
            [0.0; 3],
            &mut rng,
        );
        let fit = thermal_linear(&named(&steps), order).unwrap();
        for axis in 0..3 {
            // Relative to the size of the polynomial's term over ±85 °C: decompose returns σ
            // to 10⁻¹², the angles to 10⁻¹⁰ deg.
            for k in 0..=order {
                let scale = 85f64.powi(k as i32);
                let e = (fit.sigma[axis].coefficients[k] - sigma[axis][k]).abs() * scale;
                assert!(e < 1e-11, "σ {axis} c{k}: {e:e}");
                let e = (fit.misalignment_deg[axis].coefficients[k] - misalignment[axis][k]).abs()
                    * scale;
                assert!(e < 1e-9, "ξ {axis} c{k}: {e:e}");
                let e = (fit.b_or_ent[axis].coefficients[k] - b_or[axis][k]).abs() * scale;
                assert!(e < 1e-11, "B^or {axis} c{k}: {e:e}");
            }
            assert!(fit.sigma[axis].residual_rms < 1e-12);
        }
        // The initial rotation is the first step's.
        assert_eq!(fit.initial_step, "LIN00");
        assert!((fit.initial_rho - rho()).amax() < 1e-12);
        assert!((fit.initial_rho_det - 1.0).abs() < 1e-12);
        assert_eq!(fit.steps.len(), 19);
        assert!(fit.dropped.is_empty());
    }
}

#[test]
fn fit_polynomial_recovers_every_order_exactly_and_converts_to_celsius() {
    let temperatures: Vec<f64> = (0..12).map(|i| -85.0 + 15.0 * i as f64).collect();
    for order in 0..=5 {
        let truth: Vec<f64> = (0..=order)
            .map(|k| (k as f64 + 1.0) * 0.5 / 40f64.powi(k as i32))
            .collect();
        let values: Vec<f64> = temperatures.iter().map(|t| poly(&truth, *t)).collect();
        let fit = fit_polynomial(&temperatures, &values, order).unwrap();
        assert_eq!(fit.degrees_of_freedom, 12 - order - 1);
        for (k, (c, t)) in fit.coefficients.iter().zip(&truth).enumerate() {
            let e = (c - t).abs() * 85f64.powi(k as i32);
            assert!(e < 1e-12, "order {order} c{k}: {e:e}");
        }
        // The °C coefficients and the scaled evaluation describe the same polynomial.
        for t in [-100.0, -3.3, 0.0, 47.0, 120.0] {
            let direct = poly(&fit.coefficients, t);
            assert!((direct - fit.value_at(t)).abs() < 1e-12, "{direct}");
        }
        assert!(fit.residual_rms < 1e-13);
        assert!(fit.coefficient_std.unwrap().iter().all(|s| s.is_finite()));
    }
}

#[test]
fn the_celsius_covariance_is_the_exact_map_of_the_scaled_one() {
    // The variance of the prediction at T is the same computed from the °C covariance and
    // from the scaled fit refitted on shifted values: check it against a direct computation
    // s² xᵀ (XᵀX)⁻¹ x with X the raw-power design (well conditioned enough at order 1).
    let temperatures = [-80.0, -41.0, -3.0, 22.0, 58.0, 79.0];
    let values = [1.0, 1.4, 2.1, 2.3, 3.2, 3.4];
    let fit = fit_polynomial(&temperatures, &values, 1).unwrap();
    let x = nalgebra::DMatrix::from_fn(6, 2, |r, k| temperatures[r].powi(k as i32));
    let xtx_inv = (x.transpose() * &x).try_inverse().unwrap();
    let s2 = fit.residual_std.unwrap().powi(2);
    let covariance = fit.covariance.unwrap();
    for a in 0..2 {
        for b in 0..2 {
            let direct = s2 * xtx_inv[(a, b)];
            assert!(
                (covariance[(a, b)] - direct).abs() <= 1e-10 * direct.abs().max(1e-30),
                "{a}{b}: {} vs {direct}",
                covariance[(a, b)]
            );
        }
    }
}

// ---- Failed inputs and errors ------------------------------------------------------------------

#[test]
fn failed_inputs_are_dropped_and_named() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let steps = linear_steps(
        &LINEAR_TEMPERATURES_C[..6],
        &rows(&SIGMA),
        &rows(&MISALIGNMENT_DEG),
        &rows(&B_OR_ENT),
        [SIGMA_NOISE, MISALIGNMENT_NOISE_DEG, B_OR_NOISE_ENT],
        &mut rng,
    );
    let mut inputs = named(&steps);
    inputs[0].1 = Err("axis x was never excited".into());
    inputs[3].1 = Err("file not found".into());
    let fit = thermal_linear(&inputs, 1).unwrap();
    let dropped: Vec<(&str, &str)> = fit
        .dropped
        .iter()
        .map(|d| (d.id.as_str(), d.reason.as_str()))
        .collect();
    assert_eq!(
        dropped,
        [
            ("LIN00", "axis x was never excited"),
            ("LIN03", "file not found")
        ]
    );
    let ids: Vec<&str> = fit.steps.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids, ["LIN01", "LIN02", "LIN04", "LIN05"]);
    // The initial rotation is the first step that succeeded.
    assert_eq!(fit.initial_step, "LIN01");
    // The fit is the fit over the remaining steps.
    let remaining: Vec<_> = [1, 2, 4, 5].iter().map(|&i| &steps[i]).collect();
    let t: Vec<f64> = remaining
        .iter()
        .map(|s| s.mean_sensor_temperature_c)
        .collect();
    let v: Vec<f64> = remaining.iter().map(|s| s.decomposition.sigma.y).collect();
    let direct = fit_polynomial(&t, &v, 1).unwrap();
    assert_eq!(direct.coefficients, fit.sigma[1].coefficients);
    for (step, r) in fit.steps.iter().zip(&direct.residuals) {
        assert_eq!(step.sigma_residual.y, *r);
    }

    // Too few left: the error names the dropped ones.
    let err = thermal_linear(&inputs[..3], 2).unwrap_err();
    assert!(
        matches!(&err, EngineError::TooFewThermalInputs { got: 2, needed: 3, order: 2, dropped }
            if dropped.len() == 1),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains("LIN00 (axis x was never excited)"), "{text}");
    assert!(text.contains("lower the order"), "{text}");
}

#[test]
fn too_few_inputs_singular_designs_and_non_finite_values_are_errors() {
    // Fewer inputs than order + 1.
    let err = fit_polynomial(&[1.0, 2.0], &[1.0, 2.0], 2).unwrap_err();
    assert!(matches!(
        err,
        EngineError::TooFewThermalInputs {
            got: 2,
            needed: 3,
            ..
        }
    ));
    // All temperatures equal.
    let err = fit_polynomial(&[20.0; 5], &[1.0, 2.0, 3.0, 4.0, 5.0], 1).unwrap_err();
    assert!(
        matches!(
            err,
            EngineError::SingularThermalDesign {
                distinct: 1,
                order: 1,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("measure at more temperatures"));
    // Five inputs at two temperatures cannot determine a parabola.
    let err = fit_polynomial(
        &[-20.0, -20.0, 40.0, 40.0, 40.0],
        &[1.0, 1.1, 2.0, 2.1, 2.2],
        2,
    )
    .unwrap_err();
    assert!(matches!(
        err,
        EngineError::SingularThermalDesign { distinct: 2, .. }
    ));
    // Temperatures that differ only in the last bits.
    let t = [20.0, 20.0 + 1e-13, 20.0 + 2e-13, 20.0 + 3e-13];
    let err = fit_polynomial(&t, &[1.0, 2.0, 3.0, 4.0], 3).unwrap_err();
    assert!(
        matches!(err, EngineError::SingularThermalDesign { .. }),
        "{err:?}"
    );
    // Non-finite inputs.
    let err = fit_polynomial(&[1.0, f64::NAN, 3.0], &[1.0, 2.0, 3.0], 1).unwrap_err();
    assert!(matches!(err, EngineError::NonFinite(_)));
    let err = fit_polynomial(&[1.0, 2.0, 3.0], &[1.0, f64::INFINITY, 3.0], 1).unwrap_err();
    assert!(matches!(err, EngineError::NonFinite(_)));
    // Lengths and order.
    assert!(matches!(
        fit_polynomial(&[1.0, 2.0, 3.0], &[1.0, 2.0], 1),
        Err(EngineError::ColumnLengths(_))
    ));
    assert!(matches!(
        fit_polynomial(&[1.0; 10], &[1.0; 10], 6),
        Err(EngineError::InvalidArgument(_))
    ));

    // Through a thermal analysis: the step is named.
    let mut step = offset_step(f64::NAN, Vector3::repeat(17.0));
    let good = offset_step(20.0, Vector3::repeat(17.0));
    let inputs = vec![
        ("OFF1".to_string(), Ok(&good)),
        ("OFF2".to_string(), Ok(&step)),
    ];
    let err = thermal_offset(&inputs, 0).unwrap_err();
    assert!(err.to_string().contains("OFF2"), "{err}");
    step.mean_sensor_temperature_c = 30.0;
    step.offset_ent.x = f64::NAN;
    let inputs = vec![
        ("OFF1".to_string(), Ok(&good)),
        ("OFF2".to_string(), Ok(&step)),
    ];
    let err = thermal_offset(&inputs, 0).unwrap_err();
    assert!(err.to_string().contains("OFF2"), "{err}");
}

#[test]
fn frequency_sample_rate_statistics() {
    let summary = |t: f64, rate: f64| FrequencyStepSummary {
        mean_sensor_temperature_c: t,
        f3db_hz: [5.4, 5.3, 5.4],
        sample_rate_hz: rate,
        sample_rate_std_hz: Some(rate - 9.99),
    };
    let inputs = vec![
        ("F1".to_string(), Ok(summary(-80.0, 9.998))),
        ("F2".to_string(), Ok(summary(0.0, 10.000))),
        ("F3".to_string(), Err("no sweep".to_string())),
        ("F4".to_string(), Ok(summary(80.0, 10.002))),
    ];
    let fit: ThermalFrequency = thermal_frequency(&inputs, 1).unwrap();
    assert!((fit.sample_rate_mean_hz - 10.0).abs() < 1e-12);
    assert!((fit.sample_rate_std_hz.unwrap() - 0.002).abs() < 1e-12);
    // The steps' own scatter: 0.008, 0.010 and 0.012 Hz.
    assert!((fit.sample_rate_mean_step_std_hz.unwrap() - 0.010).abs() < 1e-12);
    assert_eq!(fit.dropped.len(), 1);
    assert_eq!(fit.dropped[0].id, "F3");
    // Constant corner frequencies: slope zero, no scatter.
    assert!(fit.f3db_hz[0].coefficients[1].abs() < 1e-15);
    assert!(fit.f3db_hz[0].residual_rms < 1e-14);
    // One step, order 0: the value itself, no standard deviation of the rate, no σ.
    let fit = thermal_frequency(&inputs[..1], 0).unwrap();
    assert_eq!(fit.sample_rate_std_hz, None);
    assert!(fit.f3db_hz[0].coefficient_std.is_none());
}

// ---- Propagation of Φ's covariance ---------------------------------------------------------------
