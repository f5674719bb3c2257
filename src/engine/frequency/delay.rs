//! The timing delay of each axis: the phase of its output against the applied field at the
//! same frequency, at frequencies low enough that the response's phase is a delay (a
//! recorder's averaging filter and its time stamping), `τ = −Δφ / (2π f)`.

use super::phasor::fit_fixed;
use std::f64::consts::PI;

/// Segments whose frequency is at most this fraction of the nominal rate give the delay: well
/// below the corner, where a first-order or boxcar response's phase is linear in frequency.
pub const DELAY_MAX_FRACTION_OF_RATE: f64 = 0.125;

/// The delay \[s\] of `raw` behind `field` (the applied field's component that carries it, at
/// the same samples) and its 1σ from the output's scatter, both fitted at `mu` cycles per
/// sample; the applied frequency is `f_hz`. The field's sign is unknown to the fit (a sensor
/// axis may point against the coil axis), so the phase difference is taken modulo π.
pub(super) fn segment_delay(raw: &[f64], field: &[f64], mu: f64, f_hz: f64) -> Option<(f64, f64)> {
    if raw.len() != field.len() || raw.len() < 8 || f_hz.is_nan() || f_hz <= 0.0 {
        return None;
    }
    let (a_r, b_r, _, rss) = fit_fixed(raw, mu)?;
    let (a_f, b_f, _, _) = fit_fixed(field, mu)?;
    let (amplitude, field_amplitude) = (a_r.hypot(b_r), a_f.hypot(b_f));
    if !(amplitude > 0.0 && field_amplitude > 0.0) {
        return None;
    }
    // a sin θ + b cos θ = R sin(θ + φ), φ = atan2(b, a).
    let difference = b_r.atan2(a_r) - b_f.atan2(a_f);
    let wrapped = difference - PI * (difference / PI).round();
    let n = raw.len() as f64;
    let scatter = (rss / (n - 3.0)).sqrt();
    // The phase's 1σ of a sinusoid of amplitude R in white noise σ over n samples.
    let phase_std = scatter / (amplitude * (n / 2.0).sqrt());
    let per_radian = 1.0 / (2.0 * PI * f_hz);
    Some((-wrapped * per_radian, phase_std * per_radian))
}

/// The delays of several segments as one: their weighted mean, its 1σ from the fits, widened
/// by the scatter between segments where that exceeds what the fits say (√(χ²/dof) > 1).
pub fn combined_delay(delays: &[(f64, f64)]) -> Option<(f64, f64)> {
    let usable: Vec<(f64, f64)> = delays
        .iter()
        .copied()
        .filter(|(d, s)| d.is_finite() && s.is_finite() && *s > 0.0)
        .collect();
    if usable.is_empty() {
        return None;
    }
    let weight: f64 = usable.iter().map(|(_, s)| 1.0 / (s * s)).sum();
    let mean = usable.iter().map(|(d, s)| d / (s * s)).sum::<f64>() / weight;
    let mut std = 1.0 / weight.sqrt();
    if usable.len() > 1 {
        let chi2: f64 = usable.iter().map(|(d, s)| ((d - mean) / s).powi(2)).sum();
        std *= (chi2 / (usable.len() - 1) as f64).sqrt().max(1.0);
    }
    Some((mean, std))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A segment of `n` samples at `rate_hz` of a field at `f_hz`, the output `gain` times it
    /// `delay_s` later, with white noise of `noise`.
    fn segment(
        f_hz: f64,
        rate_hz: f64,
        n: usize,
        delay_s: f64,
        gain: f64,
        noise: f64,
        seed: u64,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let white = Normal::new(0.0, noise).unwrap();
        let t = |k: usize| k as f64 / rate_hz;
        let field = (0..n)
            .map(|k| 100.0 * (2.0 * PI * f_hz * t(k) + 0.3).sin())
            .collect();
        let raw = (0..n)
            .map(|k| {
                gain * 100.0 * (2.0 * PI * f_hz * (t(k) - delay_s) + 0.3).sin()
                    + 7.0
                    + white.sample(&mut rng)
            })
            .collect();
        (raw, field)
    }

    #[test]
    fn a_known_delay_is_found_within_its_one_sigma_and_the_sigma_is_the_scatter() {
        // 3.1 ms behind, an axis pointing against the field, 1 Hz at 128 Hz, noise 0.5.
        let (f, rate, n, delay) = (1.0, 128.0, 2560, 3.1e-3);
        let mut errors = Vec::new();
        let mut stds = Vec::new();
        for seed in 0..64 {
            let (raw, field) = segment(f, rate, n, delay, -0.97, 0.5, seed);
            let (d, s) = segment_delay(&raw, &field, f / rate, f).unwrap();
            errors.push(d - delay);
            stds.push(s);
        }
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let predicted = stds.iter().sum::<f64>() / stds.len() as f64;
        // 64 draws: the rms of the errors is the predicted 1σ within ±25 % (>2.5σ of the
        // spread of an rms of 64).
        assert!(
            (0.75..1.25).contains(&(rms / predicted)),
            "scatter {rms:e} s against the predicted 1σ {predicted:e} s"
        );
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        assert!(mean.abs() < 4.0 * predicted / 8.0, "bias {mean:e} s");
    }

    #[test]
    fn no_delay_reads_as_none_and_segments_combine() {
        let (raw, field) = segment(2.0, 128.0, 1280, 0.0, 1.0, 0.0, 1);
        let (d, _) = segment_delay(&raw, &field, 2.0 / 128.0, 2.0).unwrap();
        assert!(d.abs() < 1e-12, "{d:e}");
        let (m, s) = combined_delay(&[(1e-3, 1e-4), (1.2e-3, 1e-4)]).unwrap();
        assert!((m - 1.1e-3).abs() < 1e-15);
        // Two values 2σ apart: χ²/dof = 2, so the 1σ widens by √2.
        assert!(
            (s - 1e-4 / 2f64.sqrt() * 2f64.sqrt()).abs() < 1e-15,
            "{s:e}"
        );
        assert!(combined_delay(&[]).is_none());
    }
}
