//! The propagation of `Φ`'s covariance to `σ`, `ξ` and the rotation angles, against Monte
//! Carlo draws and through simulated linearity measurements, as the thermal fits take it.

mod common;
#[path = "common/thermal_steps.rs"]
mod thermal_steps;

use fluxcamp::engine::thermal::propagate_phi_uncertainty;
use fluxcamp::engine::*;
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thermal_steps::*;

/// A symmetric positive definite 3×3 matrix with standard deviations `scale` and correlations.
fn row_covariance(scale: f64, correlation: f64) -> Matrix3<f64> {
    let c = correlation;
    Matrix3::new(1.0, c, -c / 2.0, c, 1.3, c / 3.0, -c / 2.0, c / 3.0, 0.8) * (scale * scale)
}

fn monte_carlo_matches_propagation(r_nom: Matrix3<f64>, scale: f64) {
    let phi = r_nom * common::mascot_like_phi();
    let covariance = [
        row_covariance(scale, 0.4),
        row_covariance(scale * 0.7, -0.3),
        row_covariance(scale * 1.4, 0.2),
    ];
    let propagated = propagate_phi_uncertainty(&phi, &r_nom, &covariance).unwrap();
    let factors = covariance.map(|c| c.cholesky().unwrap().l());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 4000;
    let mut sum = [0.0; 9];
    let mut sum_sq = [0.0; 9];
    let truth = decompose(&phi, &r_nom).unwrap();
    let values = |d: &Decomposition| {
        let m = d.misalignment.as_array();
        let r = d.rotation_angles_deg;
        [
            d.sigma.x, d.sigma.y, d.sigma.z, m[0], m[1], m[2], r.x, r.y, r.z,
        ]
    };
    let centre = values(&truth);
    for _ in 0..n {
        let mut p = phi;
        for (row, l) in factors.iter().enumerate() {
            let z = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let d = l * z;
            for col in 0..3 {
                p[(row, col)] += d[col];
            }
        }
        let v = values(&decompose(&p, &r_nom).unwrap());
        for k in 0..9 {
            let d = v[k] - centre[k];
            sum[k] += d;
            sum_sq[k] += d * d;
        }
    }
    let expected = [
        propagated.sigma.x,
        propagated.sigma.y,
        propagated.sigma.z,
        propagated.misalignment_deg.x,
        propagated.misalignment_deg.y,
        propagated.misalignment_deg.z,
        propagated.rotation_angles_deg.x,
        propagated.rotation_angles_deg.y,
        propagated.rotation_angles_deg.z,
    ];
    let nf = n as f64;
    for k in 0..9 {
        let mean = sum[k] / nf;
        let std = ((sum_sq[k] - nf * mean * mean) / (nf - 1.0)).sqrt();
        // The sample std of 4000 draws scatters by 1/√(2·4000) ≈ 1.1 %: 5 % is 4.5 of those.
        let ratio = std / expected[k];
        eprintln!("output {k}: Monte Carlo / propagated = {ratio:.4}");
        assert!(
            (0.95..1.05).contains(&ratio),
            "output {k}: Monte Carlo {std:e}, propagated {:e}",
            expected[k]
        );
    }
}

#[test]
fn propagated_uncertainty_matches_a_monte_carlo_in_position_1() {
    // Ten times the covariance of a LIN program, still well inside the linear regime.
    monte_carlo_matches_propagation(Matrix3::identity(), 1.5e-6);
}

#[test]
fn propagated_uncertainty_matches_a_monte_carlo_in_position_4() {
    let r_nom = common::report_position(4).r_nom().unwrap();
    monte_carlo_matches_propagation(r_nom, 1.5e-6);
}

#[test]
fn every_linear_step_carries_its_propagated_uncertainty() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let steps = linear_steps(
        &LINEAR_TEMPERATURES_C[..4],
        &rows(&SIGMA),
        &rows(&MISALIGNMENT_DEG),
        &rows(&B_OR_ENT),
        [0.0; 3],
        &mut rng,
    );
    let fit = thermal_linear(&named(&steps), 1).unwrap();
    for (step, calibration) in fit.steps.iter().zip(&steps) {
        let u = step.uncertainty.as_ref().unwrap();
        assert_eq!(*u, propagate_linear_uncertainty(calibration).unwrap());
        // Elements known to 1.5·10⁻⁷: σ to about that, angles to about 1.5·10⁻⁷ rad ≈ 10⁻⁵ deg.
        assert!(
            u.sigma.iter().all(|s| (5e-8..5e-7).contains(s)),
            "{}",
            u.sigma
        );
        let angles = u
            .misalignment_deg
            .iter()
            .chain(u.rotation_angles_deg.iter());
        for a in angles {
            assert!((2e-6..5e-5).contains(a), "{a}");
        }
    }
}

#[test]
fn propagation_through_a_simulated_lin_measurement() {
    // The covariance a real fit reports propagates to the scatter the round trips show
    // (tests/engine_roundtrip.rs: σ to ≈ 10⁻⁷, angles well inside 1″).
    let r_nom = Matrix3::identity();
    let program = common::lin_program(24.0);
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    let samples = common::simulate(
        &program,
        &common::mascot_like_phi(),
        &r_nom,
        |t| common::quadratic_b_or(t, duration_s),
        1,
    );
    let fit = calibrate_linear(&samples, &r_nom, &LinearOptions::default()).unwrap();
    let u = propagate_linear_uncertainty(&fit).unwrap();
    assert!(
        u.sigma.iter().all(|s| (1e-8..1e-6).contains(s)),
        "{}",
        u.sigma
    );
    for a in u
        .misalignment_deg
        .iter()
        .chain(u.rotation_angles_deg.iter())
    {
        assert!((1e-7 * 57.3 / 10.0..1.0 / 3600.0).contains(a), "{a}");
    }
}
