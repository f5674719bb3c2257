//! Frequency analysis of one measurement (sections 6.4.1 and 7.3.1 of the report): the
//! instrument's true sampling frequency, its amplitude response and the −3 dB corner.
//!
//! The recorder stamps samples on its nominal clock; the instrument samples at its true rate
//! `f_s`. In sample-index time a field of frequency `f` is a sinusoid of `μ = f / f_s` cycles per
//! sample (aliased to `|μ − round μ|` when `f` is above Nyquist, which does not change the
//! samples), so fitting `μ` in every segment gives `f_s = f / μ`. Segments are fitted in
//! increasing frequency: the low, unaliased ones pin `f_s` first, which then places the aliases
//! of the high ones to a small fraction of a cycle before each is fitted.

use std::ops::Range;

use super::EngineError;
use super::samples::{Samples, runs, settled};

pub use super::limits::{MIN_AMPLITUDE_SNR, MIN_CYCLES, MIN_NYQUIST_BEATS, MIN_SEGMENT_SAMPLES};

mod analysis;
mod corner;
mod phasor;
pub use analysis::{
    AxisFit, CornerMethod, Exclusion, FrequencyAnalysis, FrequencyOptions, Segment,
    design_exclusion,
};

pub use corner::{boxcar_corner, crossing};
use phasor::fit_axis;

/// Analyses the AC segments of one measurement.
pub fn analyse_frequency(
    samples: &Samples,
    options: &FrequencyOptions,
) -> Result<FrequencyAnalysis, EngineError> {
    samples.validate()?;
    let freq = samples.freq_hz.as_ref().ok_or_else(|| {
        EngineError::InvalidArgument(
            "the samples carry no applied frequency: a frequency analysis needs the `freq_hz` column"
                .into(),
        )
    })?;
    let nominal_rate_hz = match options.nominal_rate_hz {
        Some(r) if r.is_finite() && r > 0.0 => r,
        Some(r) => {
            return Err(EngineError::InvalidArgument(format!(
                "nominal rate {r} Hz must be a positive number"
            )));
        }
        None => samples
            .median_dt_s()
            .filter(|dt| *dt > 0.0)
            .map(|dt| 1.0 / dt)
            .ok_or(EngineError::TooFewSamples {
                analysis: "frequency analysis",
                got: samples.len(),
                needed: 2,
            })?,
    };
    let mut ranges: Vec<Range<usize>> = runs(freq, |a, b| a == b)
        .into_iter()
        .filter(|r| freq[r.start] > 0.0)
        .collect();
    if ranges.is_empty() {
        return Err(EngineError::InvalidArgument(
            "no segment with an applied frequency (freq_hz > 0)".into(),
        ));
    }
    ranges.sort_by(|a, b| freq[a.start].total_cmp(&freq[b.start]));

    // Fit segments from low to high frequency, narrowing the search as f_s becomes known.
    let mut rate = nominal_rate_hz;
    let mut relative_uncertainty = options.max_rate_deviation;
    let mut weighted = (0.0, 0.0); // Σ w f_s, Σ w
    let mut segments = Vec::with_capacity(ranges.len());
    for range in ranges {
        let f = freq[range.start];
        let used = settled(&samples.t_s, range.clone(), options.settle_s);
        let axes = [0, 1, 2].map(|axis| {
            let values: Vec<f64> = samples.raw_ent[used.clone()]
                .iter()
                .map(|v| v[axis])
                .collect();
            fit_axis(&values, f, rate, relative_uncertainty)
        });
        for fit in &axes {
            if let (Some(fs), Some(sd), None) =
                (fit.sample_rate_hz, fit.sample_rate_std_hz, &fit.excluded)
                && sd > 0.0
            {
                let w = 1.0 / (sd * sd);
                weighted.0 += w * fs;
                weighted.1 += w;
            }
        }
        if weighted.1 > 0.0 {
            rate = weighted.0 / weighted.1;
            relative_uncertainty = (1.0 / weighted.1.sqrt() / rate * 10.0).max(1e-9);
        }
        segments.push(Segment {
            freq_hz: f,
            range,
            axes,
        });
    }
    segments.sort_by_key(|s| s.range.start);

    let mut fs_hz = [0.0; 3];
    let mut fs_std_hz = [0.0; 3];
    for axis in 0..3 {
        let rates: Vec<f64> = segments
            .iter()
            .filter(|s| s.axes[axis].excluded.is_none())
            .filter_map(|s| s.axes[axis].sample_rate_hz)
            .collect();
        if rates.is_empty() {
            return Err(EngineError::InvalidArgument(format!(
                "no segment gives the sampling frequency on axis {}: every one is excluded",
                ['x', 'y', 'z'][axis]
            )));
        }
        let (m, sd) = mean_std(&rates);
        fs_hz[axis] = m;
        fs_std_hz[axis] = sd;
    }
    let (fs_mean_hz, fs_mean_std_hz) = mean_std(&fs_hz);

    // The response: amplitudes normalised to the plateau of the three lowest frequencies.
    let mut by_frequency: Vec<&Segment> = segments.iter().collect();
    by_frequency.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    // Above Nyquist a recorder's response has fallen far (a boxcar's to below 64 %): a
    // normalisation there has no plateau, and a corner from it no meaning.
    let nyquist_hz = nominal_rate_hz / 2.0;
    if let Some(above) = by_frequency
        .iter()
        .take(PLATEAU_FREQUENCIES)
        .find(|s| s.freq_hz >= nyquist_hz)
    {
        return Err(EngineError::InvalidArgument(format!(
            "the response is normalised to its {PLATEAU_FREQUENCIES} lowest frequencies, but {} Hz lies above Nyquist ({nyquist_hz} Hz), where the response has fallen: play at least {PLATEAU_FREQUENCIES} frequencies well below the corner",
            above.freq_hz
        )));
    }
    let plateau_ent = [0, 1, 2].map(|axis| {
        let low: Vec<f64> = by_frequency
            .iter()
            .take(PLATEAU_FREQUENCIES)
            .map(|s| s.axes[axis].amplitude_ent)
            .collect();
        low.iter().sum::<f64>() / low.len() as f64
    });
    let mut f3db_hz = [0.0; 3];
    for axis in 0..3 {
        let points: Vec<(f64, f64)> = by_frequency
            .iter()
            .filter(|s| s.axes[axis].excluded.is_none() && s.freq_hz < fs_hz[axis])
            .map(|s| (s.freq_hz, s.axes[axis].amplitude_ent / plateau_ent[axis]))
            .collect();
        f3db_hz[axis] = match options.corner {
            CornerMethod::Crossing => crossing(&points),
            CornerMethod::Fit => boxcar_corner(&points),
        }
        .ok_or_else(|| {
            EngineError::InvalidArgument(format!(
                "the response of axis {} never falls to −3 dB below the sampling frequency",
                ['x', 'y', 'z'][axis]
            ))
        })?;
    }
    Ok(FrequencyAnalysis {
        nominal_rate_hz,
        segments,
        fs_hz,
        fs_std_hz,
        fs_mean_hz,
        fs_mean_std_hz,
        f3db_hz,
        corner: options.corner,
        plateau_ent,
        mean_sensor_temperature_c: samples.mean_sensor_temperature_c(),
    })
}

/// How many of the lowest frequencies make the low-frequency plateau the response is
/// normalised to.
pub const PLATEAU_FREQUENCIES: usize = 3;

/// Mean and sample standard deviation (0 for a single value).
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frequency::corner::SINC_HALF_POWER;
    use crate::engine::frequency::phasor::fit_fixed;
    use crate::engine::frequency::phasor::fit_fixed_svd;
    use crate::engine::frequency::phasor::grid_search;
    use crate::engine::frequency::phasor::refine;
    use crate::engine::frequency::phasor::refine_svd;
    use std::f64::consts::PI;

    #[test]
    fn pchip_crossing_of_a_straight_line_in_log_frequency_is_exact() {
        // y falls linearly in ln f from 1 at 1 Hz to 0 at e² Hz: 1/√2 at ln f = 2 (1 − 1/√2).
        let points: Vec<(f64, f64)> = (0..=4)
            .map(|k| {
                let x = k as f64 * 0.5;
                (x.exp(), 1.0 - x / 2.0)
            })
            .collect();
        let f = crossing(&points).unwrap();
        assert!((f.ln() - 2.0 * (1.0 - std::f64::consts::FRAC_1_SQRT_2)).abs() < 1e-9);
    }

    #[test]
    fn the_boxcar_corner_is_found_from_its_own_response() {
        let fs = 9.999182;
        let points: Vec<(f64, f64)> = [0.1, 0.5, 1.0, 2.0, 3.0, 4.0, 6.3, 7.9]
            .iter()
            .map(|f: &f64| {
                let x = PI * f / fs;
                (*f, (x.sin() / x).abs())
            })
            .collect();
        let f3db = boxcar_corner(&points).unwrap();
        assert!((f3db - SINC_HALF_POWER * fs).abs() < 1e-6, "{f3db}");
        let c = crossing(&points).unwrap();
        assert!((c - SINC_HALF_POWER * fs).abs() < 0.02, "{c}");
    }

    #[test]
    fn a_clean_sinusoid_gives_its_frequency() {
        let mu = 0.123_456_7;
        let values: Vec<f64> = (0..600)
            .map(|k| 3.0 * (2.0 * PI * mu * k as f64 + 0.3).sin() + 1.0)
            .collect();
        let (m, _, amplitude, _) = refine(&values, grid_search(&values, 0.1235, 0.001)).unwrap();
        assert!((m - mu).abs() < 1e-12, "{m}");
        assert!((amplitude - 3.0).abs() < 1e-9);
    }

    fn relative(a: f64, b: f64) -> f64 {
        if a == b {
            0.0
        } else {
            (a - b).abs() / a.abs().max(b.abs())
        }
    }

    /// The normal-equation fits give the SVD fits' (the fallback, as every segment was fitted
    /// before) μ, σ_μ, amplitude and residual sum of squares to 1e-9 relative on segments of every kind the analysis meets: from a
    /// fraction of a cycle to thousands, aliased frequencies, white noise from none to a
    /// tenth of the amplitude, offsets of a thousand times the amplitude.
    #[test]
    fn the_normal_equations_agree_with_the_svd_fits() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut compared = 0;
        let mut worst = [0.0f64; 4];
        for &n in &[12usize, 40, 200, 660, 2000, 6600] {
            for &mu in &[
                0.0004, 0.003, 0.0123, 0.0731, 0.1999, 0.3141, 0.4472, 0.4913,
            ] {
                for &(noise, offset) in &[(0.0f64, 0.0), (1e-3, 20.0), (0.1, 3000.0)] {
                    let normal = Normal::new(0.0, noise.max(1e-300)).unwrap();
                    let values: Vec<f64> = (0..n)
                        .map(|k| {
                            3.0 * (2.0 * PI * mu * k as f64 + 0.7).sin()
                                + offset
                                + normal.sample(&mut rng)
                        })
                        .collect();
                    let start = mu * (1.0 + 1e-4);
                    let fixed = (fit_fixed(&values, mu), fit_fixed_svd(&values, mu));
                    if let (Some(new), Some(old)) = fixed {
                        let amplitude = (new.0.hypot(new.1), old.0.hypot(old.1));
                        assert!(
                            relative(amplitude.0, amplitude.1) <= 1e-9,
                            "{n} {mu} {amplitude:?}"
                        );
                    }
                    let (new, old) = (refine(&values, start), refine_svd(&values, start));
                    match (new, old) {
                        (Some(new), Some(old)) => {
                            let pairs = [
                                (new.0, old.0),
                                (new.1, old.1),
                                (new.2, old.2),
                                (new.3, old.3),
                            ];
                            for (slot, (x, y)) in pairs.into_iter().enumerate() {
                                // σ_μ and the rss of a noiseless segment are rounding: compare
                                // them against the scale the noise would have.
                                let e = if noise == 0.0 && slot % 2 == 1 {
                                    (x - y).abs()
                                        / if slot == 1 { mu } else { 3.0 * 3.0 * n as f64 }
                                } else {
                                    relative(x, y)
                                };
                                worst[slot] = worst[slot].max(e);
                                assert!(
                                    e <= 1e-9,
                                    "n {n} μ {mu} noise {noise}: {slot} {x:e} {y:e}"
                                );
                            }
                            compared += 1;
                        }
                        (None, None) => {}
                        other => panic!("n {n} μ {mu} noise {noise}: {other:?}"),
                    }
                }
            }
        }
        assert!(compared >= 120, "{compared}");
        eprintln!("worst relative differences (μ, σ_μ, amplitude, rss): {worst:?}");
    }
}
