//! The predicted 1σ of a thermal fit's polynomial coefficients.

use super::least_squares_covariance;
use nalgebra::DMatrix;

/// The predicted covariance of the coefficients (ascending powers of `T` in °C) of a
/// polynomial of `order` fitted by least squares to inputs at `temperatures_c` whose values
/// have the covariance `input_covariance`; `None` where the temperatures do not determine it.
pub fn predict_polynomial(
    temperatures_c: &[f64],
    input_covariance: &DMatrix<f64>,
    order: usize,
) -> Option<DMatrix<f64>> {
    let n = temperatures_c.len();
    if n <= order || input_covariance.shape() != (n, n) {
        return None;
    }
    // Centred and scaled, then mapped to °C: `T^k = Σ_j C(k, j) c^(k−j) s^j τ^j`.
    let centre = temperatures_c.iter().sum::<f64>() / n as f64;
    let scale = temperatures_c
        .iter()
        .map(|t| (t - centre).abs())
        .fold(0.0, f64::max)
        .max(1e-9);
    let p = order + 1;
    let a = DMatrix::from_fn(n, p, |i, k| {
        ((temperatures_c[i] - centre) / scale).powi(k as i32)
    });
    let gram = a.transpose() * input_covariance * &a;
    let scaled = least_squares_covariance(&a, &gram)?;
    // τ^k = ((T − c)/s)^k = Σ_m C(k, m) T^m (−c)^(k−m) / s^k: the map to °C coefficients.
    let binomial = |k: usize, m: usize| -> f64 {
        (0..m).fold(1.0, |b, i| b * (k - i) as f64 / (i + 1) as f64)
    };
    let to_celsius = DMatrix::from_fn(p, p, |m, k| {
        if m > k {
            0.0
        } else {
            binomial(k, m) * (-centre).powi((k - m) as i32) / scale.powi(k as i32)
        }
    });
    Some(&to_celsius * scaled * to_celsius.transpose())
}
