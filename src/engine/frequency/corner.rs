//! The -3 dB corner of an amplitude response: where the interpolated response crosses
//! 1/√2, or the corner of the boxcar filter that fits it.

use std::f64::consts::PI;

/// Monotone cubic Hermite (PCHIP, Fritsch–Carlson) slopes for points sorted by x.
pub(super) fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut d = vec![0.0; n];
    if n == 2 {
        d[0] = delta[0];
        d[1] = delta[0];
        return d;
    }
    for k in 1..n - 1 {
        if delta[k - 1] * delta[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let v = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if v * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && v.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            v
        }
    };
    d[0] = end(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// The frequency where the normalised response first falls to `1/√2` (−3 dB), on a PCHIP
/// interpolant in log frequency. `points` are (f \[Hz\], normalised amplitude), any order.
pub fn crossing(points: &[(f64, f64)]) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(f, a)| *f > 0.0 && a.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    if p.len() < 2 {
        return None;
    }
    let x: Vec<f64> = p.iter().map(|(f, _)| f.ln()).collect();
    let y: Vec<f64> = p.iter().map(|(_, a)| *a).collect();
    let d = pchip_slopes(&x, &y);
    let level = std::f64::consts::FRAC_1_SQRT_2;
    let k = (0..p.len() - 1).find(|&k| y[k] >= level && y[k + 1] < level)?;
    let hk = x[k + 1] - x[k];
    let value = |t: f64| {
        let s = (t - x[k]) / hk;
        let (h00, h10, h01, h11) = (
            2.0 * s.powi(3) - 3.0 * s * s + 1.0,
            s.powi(3) - 2.0 * s * s + s,
            -2.0 * s.powi(3) + 3.0 * s * s,
            s.powi(3) - s * s,
        );
        h00 * y[k] + h10 * hk * d[k] + h01 * y[k + 1] + h11 * hk * d[k + 1]
    };
    // The interpolant is monotone on the interval: bisect.
    let (mut lo, mut hi) = (x[k], x[k + 1]);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if value(mid) >= level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some((0.5 * (lo + hi)).exp())
}

/// `x` where `|sin(πx)/(πx)| = 1/√2`.
pub(super) const SINC_HALF_POWER: f64 = 0.442_946_470_689_452_3;

/// Corner of the boxcar response `|sinc(f T)|` fitted to `points` by least squares over `T`
/// (golden-section search on the residual between the nominal and twice the nominal corner's
/// period range), `f_3dB = 0.442 946 / T`.
pub fn boxcar_corner(points: &[(f64, f64)]) -> Option<f64> {
    let usable: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(f, a)| *f > 0.0 && a.is_finite())
        .collect();
    if usable.len() < 2 {
        return None;
    }
    let cost = |t: f64| -> f64 {
        usable
            .iter()
            .map(|(f, a)| {
                let x = PI * f * t;
                let model = if x.abs() < 1e-12 {
                    1.0
                } else {
                    (x.sin() / x).abs()
                };
                (model - a).powi(2)
            })
            .sum()
    };
    // Search T between the periods whose first sinc zero lies beyond every point and at
    // the lowest point: the main lobe only.
    let f_max = usable.iter().map(|p| p.0).fold(0.0, f64::max);
    let (mut lo, mut hi) = (1e-6, 1.0 / f_max);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let a = hi - ratio * (hi - lo);
        let b = lo + ratio * (hi - lo);
        if cost(a) < cost(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    let t = 0.5 * (lo + hi);
    Some(SINC_HALF_POWER / t)
}
