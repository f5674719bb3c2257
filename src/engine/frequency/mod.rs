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
mod delay;
mod phasor;
pub use analysis::{
    AxisFit, CornerMethod, Exclusion, FrequencyAnalysis, FrequencyOptions, Normalisation,
    PLATEAU_FREQUENCIES, RateMean, Segment, design_exclusion,
};

pub use corner::{boxcar_corner, crossing};
pub use delay::{DELAY_MAX_FRACTION_OF_RATE, combined_delay};
use phasor::fit_axis;

/// Analyses the AC segments of one measurement.
pub fn analyse_frequency(
    samples: &Samples,
    options: &FrequencyOptions,
) -> Result<FrequencyAnalysis, EngineError> {
    samples.validate()?;
    if !(options.min_snr.is_finite() && options.min_snr >= 0.0) {
        return Err(EngineError::InvalidArgument(format!(
            "the amplitude threshold {} must be a non-negative ratio",
            options.min_snr
        )));
    }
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
            fit_axis(&values, f, rate, relative_uncertainty, options.min_snr)
        });
        // The output's lag behind the applied field: against the coil component that carries
        // it, at each axis' own fitted frequency.
        let field: Vec<f64> = {
            let spread = |a: usize| {
                let v = samples.field_nt[used.clone()].iter().map(|x| x[a]);
                let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(x), h.max(x))
                });
                hi - lo
            };
            let carrying = (0..3)
                .max_by(|a, b| spread(*a).total_cmp(&spread(*b)))
                .unwrap_or(0);
            samples.field_nt[used.clone()]
                .iter()
                .map(|x| x[carrying])
                .collect()
        };
        let mut axes = axes;
        for (axis, fit) in axes.iter_mut().enumerate() {
            if let (Some(mu), None) = (fit.cycles_per_sample, &fit.excluded) {
                let values: Vec<f64> = samples.raw_ent[used.clone()]
                    .iter()
                    .map(|v| v[axis])
                    .collect();
                fit.delay_s = delay::segment_delay(&values, &field, mu, f);
            }
        }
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

    let mut fs_hz = [None; 3];
    let mut fs_std_hz = [None; 3];
    // Per axis: the variance of its mean from its own scatter, and from the fits' 1σ.
    let mut scatter_variance = [None; 3];
    let mut fit_variance = [None; 3];
    for axis in 0..3 {
        let usable = || {
            segments
                .iter()
                .filter(move |s| s.axes[axis].excluded.is_none())
                .filter(move |s| s.axes[axis].sample_rate_hz.is_some())
        };
        let rates: Vec<f64> = usable()
            .filter_map(|s| s.axes[axis].sample_rate_hz)
            .collect();
        let information: f64 = usable()
            .filter_map(|s| s.axes[axis].sample_rate_std_hz)
            .filter(|sd| *sd > 0.0)
            .map(|sd| 1.0 / (sd * sd))
            .sum();
        if information > 0.0 && information.is_finite() {
            fit_variance[axis] = Some(1.0 / information);
        }
        // An axis no segment gives a rate on does not see the field (a field along one coil
        // axis, a sensor aligned to it): it has no f_s and no response of its own.
        if rates.is_empty() {
            continue;
        }
        let (m, sd) = mean_std(&rates);
        fs_hz[axis] = Some(m);
        fs_std_hz[axis] = Some(sd);
        if rates.len() >= 2 && sd > 0.0 {
            scatter_variance[axis] = Some(sd * sd / rates.len() as f64);
        }
    }
    let seeing: Vec<usize> = (0..3).filter(|a| fs_hz[*a].is_some()).collect();
    if seeing.is_empty() {
        return Err(EngineError::InvalidArgument(
            "no axis sees the field: no segment gives the sampling frequency on any axis (every one is below the amplitude threshold or excluded)".into(),
        ));
    }
    let rates: Vec<f64> = seeing.iter().filter_map(|a| fs_hz[*a]).collect();
    let (fs_mean_hz, fs_mean_std_hz) = match options.rate_mean {
        // One axis alone has no spread between axes: its mean's own 1σ stands in.
        RateMean::Unweighted if seeing.len() == 1 => {
            let a = seeing[0];
            let variance = scatter_variance[a].or(fit_variance[a]).unwrap_or(0.0);
            (rates[0], variance.sqrt())
        }
        RateMean::Unweighted => mean_std(&rates),
        RateMean::Weighted => {
            let of = |v: [Option<f64>; 3]| -> Option<Vec<f64>> {
                seeing.iter().map(|a| v[*a]).collect()
            };
            match of(scatter_variance).or_else(|| of(fit_variance)) {
                Some(v) => weighted_mean(&rates, &v),
                None => mean_std(&rates),
            }
        }
    };

    // The response: amplitudes normalised to the plateau the options name.
    let mut by_frequency: Vec<&Segment> = segments.iter().collect();
    by_frequency.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    let plateau: Vec<&Segment> = match options.normalisation {
        Normalisation::Lowest(n) => by_frequency.iter().take(n.max(1)).copied().collect(),
        Normalisation::At(f) => {
            let at: Vec<&Segment> = by_frequency
                .iter()
                .filter(|s| (s.freq_hz - f).abs() <= 1e-6 * f.abs())
                .copied()
                .collect();
            if at.is_empty() {
                return Err(EngineError::InvalidArgument(format!(
                    "the response is to be normalised at {f} Hz, but the file plays no field at {f} Hz: name one of its frequencies"
                )));
            }
            at
        }
    };
    // Above Nyquist a recorder's response has fallen far (a boxcar's to below 64 %): a
    // normalisation there has no plateau, and a corner from it no meaning.
    let nyquist_hz = nominal_rate_hz / 2.0;
    if let Some(above) = plateau.iter().find(|s| s.freq_hz >= nyquist_hz) {
        return Err(EngineError::InvalidArgument(format!(
            "the response is normalised to {}, but {} Hz lies above Nyquist ({nyquist_hz} Hz), where the response has fallen: play frequencies well below the corner",
            normalisation_text(options.normalisation),
            above.freq_hz
        )));
    }
    let plateau_ent = [0, 1, 2].map(|axis| {
        plateau
            .iter()
            .map(|s| s.axes[axis].amplitude_ent)
            .sum::<f64>()
            / plateau.len() as f64
    });
    let mut notes = Vec::new();
    if seeing.len() < 3 {
        let names = |axes: &[usize]| -> String {
            axes.iter()
                .map(|a| ['x', 'y', 'z'][*a].to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let blind: Vec<usize> = (0..3).filter(|a| !seeing.contains(a)).collect();
        let (these, give) = if blind.len() == 1 {
            ("axis", "gives")
        } else {
            ("axes", "give")
        };
        let (seen, see) = if seeing.len() == 1 {
            ("axis", "sees")
        } else {
            ("axes", "see")
        };
        notes.push(format!(
            "only {seen} {} {see} the field: {these} {} {give} no sampling frequency and no response (every segment below the amplitude threshold), so f_s is of the axes that see it",
            names(&seeing),
            names(&blind)
        ));
    }
    let mut f3db_hz = [None; 3];
    for &axis in &seeing {
        let fs_axis_hz = fs_hz[axis].unwrap_or(fs_mean_hz);
        let points: Vec<(f64, f64)> = by_frequency
            .iter()
            .filter(|s| s.axes[axis].excluded.is_none() && s.freq_hz < fs_axis_hz)
            .map(|s| (s.freq_hz, s.axes[axis].amplitude_ent / plateau_ent[axis]))
            .collect();
        let lowest = points.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
        let never_falls = lowest.is_some_and(|(_, a)| a >= std::f64::consts::FRAC_1_SQRT_2);
        let corner_hz = match options.corner {
            CornerMethod::Crossing => crossing(&points),
            CornerMethod::Fit => boxcar_corner(&points),
        }
        .ok_or_else(|| {
            EngineError::InvalidArgument(format!(
                "the response of axis {} never falls to −3 dB below the sampling frequency{}",
                ['x', 'y', 'z'][axis],
                match lowest {
                    Some((f, a)) if never_falls => format!(
                        " (its lowest is {:.1} dB at {f} Hz): play higher frequencies, or write `corner fit` to extrapolate the corner from the boxcar response",
                        20.0 * a.log10()
                    ),
                    _ => String::new(),
                }
            ))
        })?;
        f3db_hz[axis] = Some(corner_hz);
        if let (Some((f, a)), true) = (lowest, never_falls) {
            notes.push(format!(
                "axis {}: the response never falls to −3 dB within the sweep (its lowest is {:.2} dB at {f} Hz), so f_3dB = {:.3} Hz is extrapolated from the fitted boxcar response beyond the highest frequency used",
                ['x', 'y', 'z'][axis],
                20.0 * a.log10(),
                corner_hz
            ));
        }
    }
    // The frequencies the corner was read from, on the axis that sees the field most.
    let strongest = seeing
        .iter()
        .copied()
        .max_by(|a, b| plateau_ent[*a].total_cmp(&plateau_ent[*b]))
        .unwrap_or(0);
    let used_hz: Vec<f64> = by_frequency
        .iter()
        .filter(|s| {
            s.axes[strongest].excluded.is_none()
                && s.freq_hz < fs_hz[strongest].unwrap_or(fs_mean_hz)
        })
        .map(|s| s.freq_hz)
        .collect();
    notes.extend(plateau_note(
        &plateau.iter().map(|s| s.freq_hz).collect::<Vec<_>>(),
        &used_hz,
        &f3db_hz.iter().flatten().copied().collect::<Vec<_>>(),
        options.corner,
    ));
    let delay_s = [0, 1, 2].map(|axis| {
        let low: Vec<(f64, f64)> = segments
            .iter()
            .filter(|s| s.freq_hz <= DELAY_MAX_FRACTION_OF_RATE * nominal_rate_hz)
            .filter_map(|s| s.axes[axis].delay_s)
            .collect();
        delay::combined_delay(&low)
    });
    Ok(FrequencyAnalysis {
        delay_s,
        nominal_rate_hz,
        segments,
        fs_hz,
        fs_std_hz,
        fs_mean_hz,
        fs_mean_std_hz,
        f3db_hz,
        corner: options.corner,
        plateau_ent,
        normalisation: options.normalisation,
        notes,
        rate_mean: options.rate_mean,
        mean_sensor_temperature_c: samples.mean_sensor_temperature_c(),
    })
}

/// The normalisation in words: "its 3 lowest frequencies", "1 Hz".
pub fn normalisation_text(normalisation: Normalisation) -> String {
    match normalisation {
        Normalisation::Lowest(n) => format!("its {n} lowest frequencies"),
        Normalisation::At(f) => format!("{f} Hz"),
    }
}

/// A boxcar recorder's −3 dB corner per unit of its sample rate: `x` where
/// `|sin(πx)/(πx)| = 1/√2`.
pub const BOXCAR_CORNER_PER_RATE: f64 = corner::SINC_HALF_POWER;

/// The relative fall of a boxcar response with corner `corner_hz` at `f_hz`.
pub fn boxcar_fall(f_hz: f64, corner_hz: f64) -> f64 {
    let x = std::f64::consts::PI * f_hz * corner::SINC_HALF_POWER / corner_hz;
    if x.abs() < 1e-12 {
        0.0
    } else {
        1.0 - (x.sin() / x).abs()
    }
}

/// Smallest fall of the plateau worth a note: 0.1 % of the amplitude, which moves a boxcar's
/// corner by about 0.07 %.
pub const PLATEAU_FALL_NOTED: f64 = 1e-3;

/// A note where the plateau frequencies lie so close to the corner that a boxcar response
/// with that corner has fallen there by more than [`PLATEAU_FALL_NOTED`]: the normalised
/// response is then too high and its corner too late. The bias is the one `corner` reads from
/// a boxcar response sampled at the sweep's frequencies `used_hz` and normalised the same way,
/// for the boxcar whose biased corner is the one read.
fn plateau_note(
    plateau_hz: &[f64],
    used_hz: &[f64],
    f3db_hz: &[f64],
    corner: CornerMethod,
) -> Option<String> {
    let read_hz = f3db_hz.iter().sum::<f64>() / f3db_hz.len().max(1) as f64;
    if !(read_hz.is_finite() && read_hz > 0.0) || plateau_hz.is_empty() {
        return None;
    }
    if plateau_fall(plateau_hz, read_hz) <= PLATEAU_FALL_NOTED {
        return None;
    }
    let bias_at = |corner_hz: f64| -> Option<f64> {
        let fall = plateau_fall(plateau_hz, corner_hz);
        let points: Vec<(f64, f64)> = used_hz
            .iter()
            .map(|f| (*f, (1.0 - boxcar_fall(*f, corner_hz)) / (1.0 - fall)))
            .collect();
        let read = match corner {
            CornerMethod::Crossing => crossing(&points),
            CornerMethod::Fit => boxcar_corner(&points),
        }?;
        Some(read / corner_hz - 1.0)
    };
    // The corner read is itself too high: find the boxcar corner that reads as `read_hz` (a
    // fixed point, reached in a few steps).
    let mut corner_hz = read_hz;
    let mut bias = 0.0;
    for _ in 0..30 {
        bias = bias_at(corner_hz)?;
        corner_hz = read_hz / (1.0 + bias);
    }
    let fall = plateau_fall(plateau_hz, corner_hz);
    if fall <= PLATEAU_FALL_NOTED {
        return None;
    }
    let list: Vec<String> = plateau_hz.iter().map(|f| format!("{f}")).collect();
    Some(format!(
        "the response is normalised at {} Hz, where a boxcar response with a {corner_hz:.3} Hz corner has already fallen by {:.2} %: f_3dB reads about {:.2} % high; normalise at a lower frequency (`normalise at F Hz`) or start the sweep lower",
        list.join(", "),
        100.0 * fall,
        100.0 * bias
    ))
}

/// The mean fall of a boxcar response with corner `corner_hz` at the plateau frequencies.
fn plateau_fall(plateau_hz: &[f64], corner_hz: f64) -> f64 {
    plateau_hz
        .iter()
        .map(|f| boxcar_fall(*f, corner_hz))
        .sum::<f64>()
        / plateau_hz.len() as f64
}

/// Inverse-variance weighted mean of `values` and its 1σ, widened by the Birge ratio
/// `√(χ²/(n − 1))` where the values scatter more than their variances say.
fn weighted_mean(values: &[f64], variances: &[f64]) -> (f64, f64) {
    let weights: Vec<f64> = variances.iter().map(|v| 1.0 / v).collect();
    let total: f64 = weights.iter().sum();
    let mean = values.iter().zip(&weights).map(|(x, w)| w * x).sum::<f64>() / total;
    let chi2: f64 = values
        .iter()
        .zip(&weights)
        .map(|(x, w)| w * (x - mean).powi(2))
        .sum();
    let birge = if values.len() > 1 {
        (chi2 / (values.len() as f64 - 1.0)).sqrt().max(1.0)
    } else {
        1.0
    };
    (mean, birge / total.sqrt())
}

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
