//! What a design will achieve before anything is measured: the covariance of a least-squares
//! estimate under a declared noise model, from the design alone.
//!
//! Every estimator of the engine is linear least squares, so the error of its parameters is
//! `A⁻¹ Xᵀ n` for the design `X` (`A = XᵀX`) and the noise `n`, with covariance
//! `A⁻¹ Xᵀ C X A⁻¹`. The noise model's parts have covariances whose products with the design
//! take one pass each: white (diagonal), first-order processes (`e^{−2π f_c |t−t'|}`, a forward
//! and a backward recursion) and sinusoids of unknown phase (rank two). The 1/f part is a sum of
//! first-order processes, as the digital twin draws it, so prediction and twin share one model.

mod frequency;
mod linear;
mod noise;
mod offset;
mod thermal;
pub use frequency::{FrequencyPrediction, FrequencySegmentDesign, predict_frequency};
pub use linear::{
    LinearDesign, LinearPrediction, MIN_PREDICTED_ROTATION_DEG, field_inflation,
    field_inflation_runs, predict_linear, predict_linear_runs,
};

pub use noise::{
    DriftLoading, DriftTerm, NoiseModel, PINK_LOWEST_HZ, PINK_TERMS_PER_DECADE,
    PINK_WINDOW_CONSTANT, Process, least_squares_covariance, noise_gram, pink_lorentzians,
};

pub use offset::{OffsetDesign, OffsetPrediction, predict_offset};
pub use thermal::predict_polynomial;

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Vector3};
    use std::f64::consts::PI;

    /// The full covariance matrix of `process` at `times_s`, for checking the recursions.
    fn dense(times_s: &[f64], process: Process, scale: &[f64]) -> DMatrix<f64> {
        let n = times_s.len();
        DMatrix::from_fn(n, n, |i, j| {
            let dt = times_s[i] - times_s[j];
            let c = match process {
                Process::White { variance } => {
                    if i == j {
                        variance
                    } else {
                        0.0
                    }
                }
                Process::FirstOrder {
                    corner_hz,
                    variance,
                } => variance * (-2.0 * PI * corner_hz * dt.abs()).exp(),
                Process::Sinusoid {
                    frequency_hz,
                    variance,
                } => variance * (2.0 * PI * frequency_hz * dt).cos(),
            };
            c * scale[i] * scale[j]
        })
    }

    #[test]
    fn the_recursions_give_the_dense_products() {
        // Irregular times with a gap, three columns, a scale per sample.
        let times: Vec<f64> = (0..60)
            .map(|i| i as f64 * 0.1 + if i >= 30 { 2.5 } else { 0.0 })
            .collect();
        let x = DMatrix::from_fn(60, 3, |i, j| ((i * (j + 2)) as f64 * 0.37).sin() + j as f64);
        let scale: Vec<f64> = (0..60).map(|i| 1.0 + 0.01 * i as f64).collect();
        for process in [
            Process::White { variance: 0.7 },
            Process::FirstOrder {
                corner_hz: 0.3,
                variance: 1.3,
            },
            Process::Sinusoid {
                frequency_hz: 0.05,
                variance: 2.0,
            },
        ] {
            let fast = noise_gram(&x, &times, process, Some(&scale));
            let slow = x.transpose() * dense(&times, process, &scale) * &x;
            assert!(
                (&fast - &slow).amax() < 1e-10 * slow.amax(),
                "{process:?}: {fast} vs {slow}"
            );
        }
    }

    #[test]
    fn a_straight_line_through_two_temperatures_has_the_textbook_slope_error() {
        // Two inputs at 0 and 40 °C, each of 1σ 2: slope 1σ = 2√2 / 40, intercept 1σ = 2.
        let c = predict_polynomial(&[0.0, 40.0], &DMatrix::from_diagonal_element(2, 2, 4.0), 1)
            .unwrap();
        assert!((c[(0, 0)].sqrt() - 2.0).abs() < 1e-12, "{c}");
        assert!(
            (c[(1, 1)].sqrt() - 2.0 * 2f64.sqrt() / 40.0).abs() < 1e-12,
            "{c}"
        );
    }

    /// A field that steps independently of the time has no inflation; one that rises through
    /// the run like the trend has a large one.
    #[test]
    fn a_field_that_follows_the_trend_is_inflated() {
        let design = |field: &dyn Fn(usize) -> [f64; 3]| LinearDesign {
            t_s: (0..600).map(|k| k as f64).collect(),
            field_nt: (0..600).map(|k| Vector3::from(field(k))).collect(),
            start_s: 0.0,
            step_s: 1.0,
        };
        // ±1000 nT on each axis in turn, the signs alternating every 10 s: balanced in time.
        let sign = |k: usize| {
            if (k / 10).is_multiple_of(2) {
                1000.0
            } else {
                -1000.0
            }
        };
        let balanced = design(&|k| {
            let mut f = [0.0; 3];
            f[k / 200] = sign(k);
            f
        });
        let inflation = field_inflation(&balanced, 1).unwrap();
        assert!(
            inflation.iter().all(|v| (1.0..1.05).contains(v)),
            "{inflation:?}"
        );
        // X rises with the time (with a little of its own to step about), Y and Z balanced.
        let ramp = design(&|k| [10.0 * (k + k % 7) as f64, sign(k), sign(k + 5)]);
        let inflation = field_inflation(&ramp, 1).unwrap();
        assert!(inflation[0] > 1e3, "{inflation:?}");
        assert!(inflation[1] < 1.1 && inflation[2] < 1.1, "{inflation:?}");
    }

    /// White noise alone: an amplitude fitted over N samples has the textbook 1σ
    /// `σ √(2/N)`, whatever the phase, and the run's own Φ adds in quadrature.
    #[test]
    fn white_noise_gives_an_amplitude_the_textbook_error() {
        let mut noise = NoiseModel::none();
        noise.white_ent = 0.1;
        let segment = |freq_hz: f64, first_sample: usize, phase: f64| FrequencySegmentDesign {
            freq_hz,
            first_sample,
            samples: 2000,
            amplitude_ent: [100.0, 50.0, 20.0],
            field_peak_nt: 100.0,
            output_phase_rad: phase,
            field_phase_rad: phase,
            amplitude_run_std_ent: [0.0, 0.0, 0.003],
        };
        let design = [segment(1.0, 0, 0.3), segment(2.0, 2000, 1.9)];
        let p = predict_frequency(
            &design,
            100.0,
            super::super::frequency::CornerMethod::Crossing,
            super::super::frequency::MIN_AMPLITUDE_SNR,
            &noise,
        )
        .unwrap();
        let textbook = 0.1 * (2.0f64 / 2000.0).sqrt();
        for k in 0..2 {
            let noise_std = p.amplitude_noise_std_ent[k].unwrap();
            assert!(
                noise_std.iter().all(|v| (v / textbook - 1.0).abs() < 1e-9),
                "{noise_std:?}"
            );
            let with_run = p.amplitude_std_ent[k].unwrap();
            assert!(
                (with_run[2] - textbook.hypot(0.003)).abs() < 1e-12,
                "{with_run:?}"
            );
        }
    }

    #[test]
    fn white_noise_gives_the_textbook_covariance() {
        // A mean of 100 samples of white noise of variance 4: 1σ = 2/√100.
        let x = DMatrix::from_element(100, 1, 1.0);
        let times: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let gram = noise_gram(&x, &times, Process::White { variance: 4.0 }, None);
        let covariance = least_squares_covariance(&x, &gram).unwrap();
        assert!((covariance[(0, 0)].sqrt() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_1_over_f_terms_hold_the_density_they_stand_for() {
        // Σ variance_j over the terms is ∫ S_w f_c / f df from the lowest corner to Nyquist,
        // to within the half-spacing at either end: S_w f_c ln(f_N / 10⁻⁴).
        let (white, corner, step) = (0.003, 14.0, 0.1);
        let total: f64 = pink_lorentzians(white, corner, step)
            .iter()
            .map(|(_, v)| v)
            .sum();
        let nyquist = 0.5 / step;
        let expected = white * white / nyquist * corner * (nyquist / PINK_LOWEST_HZ).ln();
        assert!((total / expected - 1.0).abs() < 1e-12, "{total} {expected}");
    }
}
