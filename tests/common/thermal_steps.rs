//! Synthetic steps for the thermal fits, with known polynomials (the report's 8.1.1–8.1.3
//! coefficients) and noise, shared by the thermal tests; each uses some of them.
#![allow(dead_code)]

use super::common;
use fluxcamp::engine::linear::{ModelError, Stats3};
use fluxcamp::engine::*;
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Mean sensor temperatures of 19 linear steps, spread like the campaign's −85 … +80 °C.
pub const LINEAR_TEMPERATURES_C: [f64; 19] = [
    -18.1, -40.3, -61.0, -84.7, -85.2, -70.4, -49.9, -30.2, -9.8, 0.4, 10.1, 20.3, 30.2, 40.6,
    50.1, 60.2, 70.3, 79.6, 80.1,
];
/// Mean sensor temperatures of 9 offset steps.
pub const OFFSET_TEMPERATURES_C: [f64; 9] =
    [-18.0, -60.8, -85.1, -40.2, 0.3, 20.1, 40.4, 60.0, 79.8];
/// Mean sensor temperatures of 5 frequency steps.
pub const FREQUENCY_TEMPERATURES_C: [f64; 5] = [-18.2, -84.9, 0.1, 40.3, 79.9];

/// The report's 8.1.1 coefficients, ascending powers of T in °C.
pub const SIGMA: [[f64; 2]; 3] = [
    [9.98815e-1, -1.78666e-5],
    [9.99394e-1, -1.34155e-5],
    [9.99098e-1, -1.81212e-5],
];
pub const MISALIGNMENT_DEG: [[f64; 2]; 3] = [
    [8.9684e+1, -1.0371e-5],
    [8.9717e+1, 6.9566e-5],
    [9.0113e+1, 2.1981e-5],
];
pub const B_OR_ENT: [[f64; 2]; 3] = [
    [2.220e+1, 3.617e-2],
    [1.240e+1, -3.514e-4],
    [-4.415e+0, 5.270e-2],
];
/// 8.1.2 and 8.1.3.
pub const B_OFF_ENT: [[f64; 2]; 3] = [
    [1.76453e+1, -1.25373e-2],
    [1.46506e+1, 5.57159e-3],
    [4.06089e+0, -6.07191e-3],
];
pub const F3DB_HZ: [[f64; 2]; 3] = [
    [5.47776e+0, -6.74126e-3],
    [5.36743e+0, -4.05430e-3],
    [5.44671e+0, -5.38190e-3],
];

/// Scatter of the step values about their thermal polynomials, of the size the report's
/// figures show: σ 10⁻⁵, ξ 10″, B^or 0.1 enT, B_off 0.05 enT, f_3dB 0.02 Hz.
pub const SIGMA_NOISE: f64 = 1e-5;
pub const MISALIGNMENT_NOISE_DEG: f64 = 10.0 / 3600.0;
pub const B_OR_NOISE_ENT: f64 = 0.1;
pub const B_OFF_NOISE_ENT: f64 = 0.05;
pub const F3DB_NOISE_HZ: f64 = 0.02;

pub const SEEDS: u64 = 200;

pub fn poly(c: &[f64], t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, c| acc * t + c)
}

pub fn rho() -> Matrix3<f64> {
    *Rotation3::from_euler_angles(0.0052, 0.0290, -0.0083).matrix()
}

/// A linear step with the given parts: `Φ = ρ ω(ξ) σ` in position 1.
pub fn linear_step(
    temperature_c: f64,
    sigma: Vector3<f64>,
    misalignment: Misalignment,
    b_or_ent: Vector3<f64>,
) -> LinearCalibration {
    let r_nom = Matrix3::identity();
    let phi = compose(&r_nom, &rho(), &misalignment, &sigma).unwrap();
    let decomposition = decompose(&phi, &r_nom).unwrap();
    // A row covariance of the size a LIN program gives (≈ 1.5·10⁻⁷ per element).
    let row = Matrix3::from_diagonal_element(2.25e-14);
    LinearCalibration {
        decomposition,
        trend_order: 0,
        b_or_scaled_coefficients: vec![b_or_ent],
        time_centre_s: 0.0,
        time_half_span_s: 1.0,
        b_or_mean_ent: b_or_ent,
        raw_std_ent: Stats3 {
            min: Vector3::repeat(0.05),
            mean: Vector3::repeat(0.05),
            max: Vector3::repeat(0.05),
        },
        model_error_nt: ModelError {
            std: Vector3::repeat(0.05),
            max: Vector3::repeat(0.2),
            min: Vector3::repeat(-0.2),
        },
        phi_row_covariance: [row; 3],
        mean_sensor_temperature_c: temperature_c,
        field_duration_s: Some(24.0),
        field_dwell_s: Some(25.0),
        samples_used: 15_800,
        blocks_used: 73,
        condition_number: 10.0,
    }
}

/// Linear steps at `temperatures` whose σ, ξ and B^or follow the given polynomials plus
/// Gaussian noise of the given size (zero for exact values).
pub fn linear_steps(
    temperatures: &[f64],
    sigma: &[Vec<f64>; 3],
    misalignment: &[Vec<f64>; 3],
    b_or: &[Vec<f64>; 3],
    noise: [f64; 3],
    rng: &mut ChaCha8Rng,
) -> Vec<LinearCalibration> {
    let mut draw = |s: f64| s * Distribution::<f64>::sample(&StandardNormal, &mut *rng);
    temperatures
        .iter()
        .map(|&t| {
            let s = Vector3::from_fn(|i, _| poly(&sigma[i], t) + draw(noise[0]));
            let m = Vector3::from_fn(|i, _| poly(&misalignment[i], t) + draw(noise[1]));
            let b = Vector3::from_fn(|i, _| poly(&b_or[i], t) + draw(noise[2]));
            let mis = Misalignment {
                xy_deg: m.x,
                xz_deg: m.y,
                yz_deg: m.z,
            };
            linear_step(t, s, mis, b)
        })
        .collect()
}

pub fn named<T>(steps: &[T]) -> Vec<(String, Result<&T, String>)> {
    steps
        .iter()
        .enumerate()
        .map(|(i, s)| (format!("LIN{i:02}"), Ok(s)))
        .collect()
}

pub fn offset_step(temperature_c: f64, offset_ent: Vector3<f64>) -> OffsetCalibration {
    OffsetCalibration {
        offset_ent,
        offset_std_ent: Vector3::repeat(0.07),
        offset_sem_ent: Vector3::repeat(0.002),
        residual_ent: Vector3::new(3.0, -1.0, 0.5),
        pairs: common::REPORT_PAIRS,
        positions: Vec::new(),
        mean_sensor_temperature_c: temperature_c,
        method: Default::default(),
    }
}

pub fn rows(c: &[[f64; 2]; 3]) -> [Vec<f64>; 3] {
    c.map(|r| r.to_vec())
}

/// With a quadratic term added, order 2.
pub fn rows_quadratic(c: &[[f64; 2]; 3], c2: f64) -> [Vec<f64>; 3] {
    c.map(|r| vec![r[0], r[1], c2])
}

// ---- Student's t, for the expected coverage -------------------------------------------------

/// `P(|t_ν| < x)` for integer ν ≥ 1 (Abramowitz & Stegun 26.7.3, 26.7.4).
pub fn student_t_coverage(x: f64, nu: usize) -> f64 {
    let theta = (x / (nu as f64).sqrt()).atan();
    let (s, c) = theta.sin_cos();
    if nu % 2 == 1 {
        let mut sum = 0.0;
        if nu > 1 {
            let mut term = c;
            sum = term;
            for k in (3..nu).step_by(2) {
                term *= c * c * (k - 1) as f64 / k as f64;
                sum += term;
            }
        }
        2.0 / std::f64::consts::PI * (theta + s * sum)
    } else {
        let mut term = 1.0;
        let mut sum = 1.0;
        for k in (2..nu).step_by(2) {
            term *= c * c * (k - 1) as f64 / k as f64;
            sum += term;
        }
        s * sum
    }
}

/// `Γ(m/2)` for integer m ≥ 1.
pub fn gamma_half(m: usize) -> f64 {
    let mut x = if m.is_multiple_of(2) { 1.0 } else { 0.5 };
    let mut g = if m.is_multiple_of(2) {
        1.0
    } else {
        std::f64::consts::PI.sqrt()
    };
    while x < m as f64 / 2.0 - 1e-9 {
        g *= x;
        x += 1.0;
    }
    g
}

/// `E|t_ν|` for ν ≥ 2.
pub fn student_t_mean_abs(nu: usize) -> f64 {
    (nu as f64).sqrt() * gamma_half(nu - 1) / (std::f64::consts::PI.sqrt() * gamma_half(nu))
}
