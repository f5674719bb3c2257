//! The predicted 1σ of a frequency step's f_s, each amplitude, the response and the corner.

use super::{
    NoiseModel, PINK_WINDOW_CONSTANT, Process, least_squares_covariance, noise_gram,
    pink_lorentzians,
};
use crate::engine::EngineError;
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// One segment of a frequency program as the design plans it.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencySegmentDesign {
    /// The applied frequency \[Hz\].
    pub freq_hz: f64,
    /// Index of its first used sample in the recording.
    pub first_sample: usize,
    /// Its used samples (after the settle time).
    pub samples: usize,
    /// The amplitude each sensor axis sees \[enT\].
    pub amplitude_ent: [f64; 3],
    /// The applied field's peak \[nT\], for the field-dependent noise.
    pub field_peak_nt: f64,
    /// The phase of the sinusoid the output sees at the segment's first used sample \[rad\]:
    /// which of the fit's sine and cosine carries the amplitude, where the segment is too
    /// short for the two to be alike.
    pub output_phase_rad: f64,
    /// The phase of the applied field at that sample \[rad\], for the field-dependent noise.
    pub field_phase_rad: f64,
    /// The 1σ of the amplitude on each axis from the run's own `Φ` (its departure of `σ` and
    /// `ξ`), common to the segments of a run \[enT\].
    pub amplitude_run_std_ent: [f64; 3],
}

/// The predicted statistical 1σ of a frequency analysis's sampling frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyPrediction {
    /// 1σ of each axis's `f_s` (the mean over its segments) \[Hz\]; `None` for an axis no
    /// segment will give it on (one that does not see the field).
    pub fs_error_std_hz: [Option<f64>; 3],
    /// The expected spread of the segments' `f_s` about their mean, which `results.json`
    /// calls `fs_std_hz` \[Hz\].
    pub fs_std_hz: [Option<f64>; 3],
    /// Segments each axis will use.
    pub segments_used: [usize; 3],
    /// 1σ of each segment's amplitude per axis, in the order of the design's segments
    /// \[enT\]: the noise's part and the run's own departure of `σ` and `ξ`, which is common
    /// to the segments of a run. `None` where the analysis fits no frequency to the segment (its
    /// amplitude then follows the rate the others give) or too few samples determine it.
    pub amplitude_std_ent: Vec<Option<[f64; 3]>>,
    /// The noise's part alone of `amplitude_std_ent` \[enT\]: what the normalised response
    /// and the corner see, since a common factor cancels in them.
    pub amplitude_noise_std_ent: Vec<Option<[f64; 3]>>,
    /// 1σ of each segment's amplitude normalised to the plateau (the response), per axis.
    pub response_std: Vec<Option<[f64; 3]>>,
    /// The corner the design's amplitudes give \[Hz\], where they cross −3 dB, on each axis
    /// that sees the field.
    pub f3db_expected_hz: Option<[Option<f64>; 3]>,
    /// 1σ of the corner per axis \[Hz\], where it is found.
    pub f3db_std_hz: Option<[Option<f64>; 3]>,
}

/// Predicts the 1σ of what a frequency program recorded at `rate_hz` (the instrument's
/// expected true rate) gives under `noise`: the sampling frequency, each segment's amplitude,
/// the response normalised to its plateau and the corner found by `corner`.
///
/// A segment's `f_s = f / μ` follows the slope of its phase, so its error is the slope of the
/// phase error: the applied field's phase wander (one process through the recording) and the
/// additive noise as phase noise (`2 S(f_alias) f_N / A²` per sample). An amplitude's error is
/// the noise's component in phase with the output, from the fit of sine, cosine and a
/// constant over the segment's samples: the additive noise, and the phase wander at twice
/// the field's frequency, which moves the output by `A cos θ δφ`; plus the run's own `Φ` for
/// the amplitudes themselves. The corner follows from the normalised amplitudes it is found from, by the
/// derivatives of the same corner finder at the design's response. Segments the analysis
/// will exclude (the design's limits, or an amplitude under `min_snr` times the noise, the
/// step's threshold, [`crate::engine::frequency::MIN_AMPLITUDE_SNR`] unless it says) are left out
/// of `f_s` and the corner, as the analysis leaves them.
pub fn predict_frequency(
    segments: &[FrequencySegmentDesign],
    rate_hz: f64,
    corner: crate::engine::frequency::CornerMethod,
    min_snr: f64,
    noise: &NoiseModel,
) -> Result<FrequencyPrediction, EngineError> {
    if !noise.is_valid() {
        return Err(EngineError::InvalidArgument(
            "the noise model holds a negative or non-finite number".into(),
        ));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(EngineError::InvalidArgument(format!(
            "sample rate {rate_hz} Hz must be a positive number"
        )));
    }
    let step_s = 1.0 / rate_hz;
    let nyquist_hz = 0.5 * rate_hz;
    let mut fs_error_std_hz = [None; 3];
    let mut fs_std_hz = [None; 3];
    let mut segments_used = [0; 3];
    // Per segment and axis; `None` where the analysis fits no frequency to the segment
    // (its amplitude then follows the rate the other segments give, at a fixed frequency) or
    // the samples do not determine the amplitude.
    let amplitude_noise_variance: Vec<Option<[f64; 3]>> = segments
        .iter()
        .map(|s| {
            if crate::engine::limits::segment_limit(s.freq_hz, rate_hz, s.samples).is_some() {
                return None;
            }
            amplitude_noise_variance_of(s, rate_hz, noise)
        })
        .collect();
    let mut used_by_axis: [Vec<usize>; 3] = Default::default();
    for axis in 0..3 {
        // Per used segment: its phase-slope weights (per sample), its white phase variance.
        let mut used: Vec<(&FrequencySegmentDesign, f64, f64)> = Vec::new();
        for (index, s) in segments.iter().enumerate() {
            if crate::engine::limits::segment_limit(s.freq_hz, rate_hz, s.samples).is_some() {
                continue;
            }
            let mu = s.freq_hz / rate_hz;
            let alias_hz = (mu - mu.round()).abs() * rate_hz;
            // The field part's mean square growth over a cycle of the applied field.
            let growth_squared = (0..64)
                .map(|k| {
                    let phase = 2.0 * PI * (k as f64 + 0.5) / 64.0;
                    noise.field_growth(s.field_peak_nt * phase.sin()).powi(2)
                })
                .sum::<f64>()
                / 64.0;
            let noise_variance = noise.density(alias_hz, axis, growth_squared, step_s) * nyquist_hz;
            // The scatter the analysis holds the amplitude against: every part of the noise
            // over the segment, the 1/f part from the segment's length up.
            let length_s = s.samples as f64 * step_s;
            let pink = if noise.pink_corner_hz > 0.0 && length_s * nyquist_hz > 1.0 {
                noise.white_ent.powi(2) / nyquist_hz
                    * noise.pink_corner_hz
                    * ((length_s * nyquist_hz).ln() + PINK_WINDOW_CONSTANT)
            } else {
                0.0
            };
            let scatter_variance =
                noise.white_ent.powi(2) + pink + noise.field_ent[axis].powi(2) * growth_squared;
            let amplitude = s.amplitude_ent[axis].abs();
            if !amplitude.is_finite()
                || amplitude <= 0.0
                || amplitude * amplitude < min_snr.powi(2) * scatter_variance
            {
                continue;
            }
            used.push((s, mu, 2.0 * noise_variance / (amplitude * amplitude)));
            used_by_axis[axis].push(index);
        }
        let n_used = used.len();
        segments_used[axis] = n_used;
        // An axis that does not see the field: the analysis gives it nothing.
        if n_used == 0 {
            continue;
        }
        // Per segment its weights: δf_s = −(f_s / μ) δμ, δμ = the slope of the phase error / 2π.
        // The mean over the segments is one weighted sum over all their samples; each segment's
        // own variance needs only its own samples (the columns do not overlap).
        let wander =
            (noise.phase_wander_rad > 0.0 && noise.phase_wander_correlation_s > 0.0).then(|| {
                Process::FirstOrder {
                    corner_hz: 1.0 / (2.0 * PI * noise.phase_wander_correlation_s),
                    variance: noise.phase_wander_rad.powi(2),
                }
            });
        let nf = n_used as f64;
        let mut times = Vec::new();
        let mut mean_weights = Vec::new();
        let mut sum_of_variances = 0.0;
        let mut white_of_mean = 0.0;
        for (s, mu, phase_variance) in &used {
            let m = s.samples as f64;
            let centre = 0.5 * (m - 1.0);
            let sxx = m * (m * m - 1.0) / 12.0;
            let scale = -(rate_hz / mu) / (2.0 * PI * sxx);
            let own_times: Vec<f64> = (0..s.samples)
                .map(|k| (s.first_sample + k) as f64 * step_s)
                .collect();
            let own = DMatrix::from_fn(s.samples, 1, |k, _| scale * (k as f64 - centre));
            // The white phase noise's share: Σ w² var.
            let white = scale * scale * sxx * phase_variance;
            let own_wander = wander.map_or(0.0, |p| noise_gram(&own, &own_times, p, None)[(0, 0)]);
            sum_of_variances += white + own_wander;
            white_of_mean += white / (nf * nf);
            mean_weights.extend(own.iter().map(|w| w / nf));
            times.extend(own_times);
        }
        let mean = DMatrix::from_column_slice(mean_weights.len(), 1, &mean_weights);
        let variance_of_mean =
            white_of_mean + wander.map_or(0.0, |p| noise_gram(&mean, &times, p, None)[(0, 0)]);
        fs_error_std_hz[axis] = Some(variance_of_mean.max(0.0).sqrt());
        fs_std_hz[axis] = Some(if n_used > 1 {
            ((sum_of_variances - nf * variance_of_mean) / (nf - 1.0))
                .max(0.0)
                .sqrt()
        } else {
            0.0
        });
    }
    if segments_used.iter().all(|n| *n == 0) {
        return Err(EngineError::InvalidArgument(
            "no segment will give the sampling frequency on any axis: no axis sees the field above the amplitude threshold".into(),
        ));
    }
    let amplitude_std_ent = segments
        .iter()
        .zip(&amplitude_noise_variance)
        .map(|(s, v)| {
            v.map(|v| [0, 1, 2].map(|a| (v[a] + s.amplitude_run_std_ent[a].powi(2)).sqrt()))
        })
        .collect();
    let response = predict_response(
        segments,
        &amplitude_noise_variance,
        &used_by_axis,
        rate_hz,
        corner,
    );
    Ok(FrequencyPrediction {
        fs_error_std_hz,
        fs_std_hz,
        segments_used,
        amplitude_std_ent,
        amplitude_noise_std_ent: amplitude_noise_variance
            .iter()
            .map(|v| v.map(|v| v.map(f64::sqrt)))
            .collect(),
        response_std: response.as_ref().map_or_else(Vec::new, |r| r.0.clone()),
        f3db_expected_hz: response.as_ref().and_then(|r| r.1),
        f3db_std_hz: response.and_then(|r| r.2),
    })
}

/// The variance of the amplitude of segment `s` on each axis from the noise (white, 1/f, the
/// field-dependent part at the field each sample sees, and the applied field's phase wander
/// as the output's change with phase): the covariance of the least-squares sine, cosine and
/// constant over its used samples, projected on the phase of the output's sinusoid. The
/// design and the white and 1/f parts are the same on every axis, so they are found once.
/// `None` where the segment does not determine them.
pub(super) fn amplitude_noise_variance_of(
    s: &FrequencySegmentDesign,
    rate_hz: f64,
    noise: &NoiseModel,
) -> Option<[f64; 3]> {
    let m = s.samples;
    if m < 4 {
        return None;
    }
    let step_s = 1.0 / rate_hz;
    let mu = s.freq_hz / rate_hz;
    // The analysis's columns: phase counted from the segment's middle.
    let middle = (m as f64 - 1.0) / 2.0;
    let mut design = DMatrix::zeros(m, 3);
    for k in 0..m {
        let (sin, cos) = (2.0 * PI * mu * (k as f64 - middle)).sin_cos();
        design[(k, 0)] = sin;
        design[(k, 1)] = cos;
        design[(k, 2)] = 1.0;
    }
    let times: Vec<f64> = (0..m).map(|k| k as f64 * step_s).collect();
    let mut common = noise_gram(
        &design,
        &times,
        Process::White {
            variance: noise.white_ent.powi(2),
        },
        None,
    );
    for (corner_hz, variance) in pink_lorentzians(noise.white_ent, noise.pink_corner_hz, step_s) {
        common += noise_gram(
            &design,
            &times,
            Process::FirstOrder {
                corner_hz,
                variance,
            },
            None,
        );
    }
    // The output is A sin(2πμ(k − middle) + φ): sine's coefficient A cos φ, cosine's A sin φ.
    let (sin_phi, cos_phi) = (s.output_phase_rad + 2.0 * PI * mu * middle).sin_cos();
    let per_axis = |axis: usize| -> Option<f64> {
        let mut gram = common.clone();
        // The applied field's phase wander moves the output by `A cos θ · δφ`: the part of
        // the wander at twice the field's frequency, which neither the fitted phase nor the
        // fitted frequency takes up, lands in the amplitude.
        if noise.phase_wander_rad > 0.0 && noise.phase_wander_correlation_s > 0.0 {
            let amplitude = s.amplitude_ent[axis];
            let slope: Vec<f64> = (0..m)
                .map(|k| amplitude * (s.output_phase_rad + 2.0 * PI * mu * k as f64).cos())
                .collect();
            gram += noise_gram(
                &design,
                &times,
                Process::FirstOrder {
                    corner_hz: 1.0 / (2.0 * PI * noise.phase_wander_correlation_s),
                    variance: noise.phase_wander_rad.powi(2),
                },
                Some(&slope),
            );
        }
        if noise.field_ent[axis] > 0.0 {
            let growth: Vec<f64> = (0..m)
                .map(|k| {
                    let phase = s.field_phase_rad + 2.0 * PI * mu * k as f64;
                    noise.field_growth(s.field_peak_nt * phase.sin())
                })
                .collect();
            gram += noise_gram(&design, &times, noise.field_process(axis), Some(&growth));
        }
        let covariance = least_squares_covariance(&design, &gram)?;
        let variance = cos_phi * cos_phi * covariance[(0, 0)]
            + 2.0 * cos_phi * sin_phi * covariance[(0, 1)]
            + sin_phi * sin_phi * covariance[(1, 1)];
        (variance.is_finite() && variance >= 0.0).then_some(variance)
    };
    Some([per_axis(0)?, per_axis(1)?, per_axis(2)?])
}

/// Per segment the response's 1σ, and the corner the design's response gives with its 1σ,
/// per axis: the response of a segment is its amplitude over the plateau (the mean of the
/// three lowest frequencies' amplitudes), the corner is found by `corner` over the segments
/// the analysis uses below the sampling frequency, and its 1σ follows from the derivatives of
/// the corner finder with respect to each amplitude. `None` where an axis has no plateau.
#[allow(clippy::type_complexity)]
pub(super) fn predict_response(
    segments: &[FrequencySegmentDesign],
    amplitude_variance: &[Option<[f64; 3]>],
    used_by_axis: &[Vec<usize>; 3],
    rate_hz: f64,
    corner: crate::engine::frequency::CornerMethod,
) -> Option<(
    Vec<Option<[f64; 3]>>,
    Option<[Option<f64>; 3]>,
    Option<[Option<f64>; 3]>,
)> {
    use crate::engine::frequency::{CornerMethod, boxcar_corner, crossing};
    let mut by_frequency: Vec<usize> = (0..segments.len()).collect();
    by_frequency.sort_by(|a, b| segments[*a].freq_hz.total_cmp(&segments[*b].freq_hz));
    let plateau_set: Vec<usize> = by_frequency.iter().copied().take(3).collect();
    if plateau_set.is_empty() {
        return None;
    }
    let third = 1.0 / plateau_set.len() as f64;
    let mut response_std = vec![Some([0.0; 3]); segments.len()];
    let mut f3db = [None; 3];
    let mut f3db_std = Some([None; 3]);
    let mut corner_found = true;
    for axis in 0..3 {
        // An axis that does not see the field has no response: no value, no 1σ.
        if used_by_axis[axis].is_empty() {
            for std in response_std.iter_mut().flatten() {
                std[axis] = f64::NAN;
            }
            continue;
        }
        let amplitude = |k: usize| segments[k].amplitude_ent[axis].abs();
        let plateau = plateau_set.iter().map(|k| amplitude(*k)).sum::<f64>() * third;
        if !(plateau.is_finite() && plateau > 0.0) {
            return None;
        }
        // None where an amplitude it depends on is not determined.
        let response_variance = |derivative: &dyn Fn(usize) -> f64| -> Option<f64> {
            (0..segments.len())
                .map(|j| {
                    let d = derivative(j);
                    if d == 0.0 {
                        Some(0.0)
                    } else {
                        Some(d * d * amplitude_variance[j]?[axis])
                    }
                })
                .sum()
        };
        // ∂y_k/∂A_j of the response y_k = A_k / P.
        let response_slope = |k: usize, j: usize| {
            let own = if j == k { 1.0 / plateau } else { 0.0 };
            let through_plateau = if plateau_set.contains(&j) {
                amplitude(k) / plateau * third / plateau
            } else {
                0.0
            };
            own - through_plateau
        };
        for (k, std) in response_std.iter_mut().enumerate() {
            *std = match (*std, response_variance(&|j| response_slope(k, j))) {
                (Some(mut std), Some(v)) => {
                    std[axis] = v.sqrt();
                    Some(std)
                }
                _ => None,
            };
        }
        let points_of: Vec<usize> = by_frequency
            .iter()
            .copied()
            .filter(|k| used_by_axis[axis].contains(k) && segments[*k].freq_hz < rate_hz)
            .collect();
        let find = |values: &[f64]| -> Option<f64> {
            let points: Vec<(f64, f64)> = points_of
                .iter()
                .zip(values)
                .map(|(k, y)| (segments[*k].freq_hz, *y))
                .collect();
            match corner {
                CornerMethod::Crossing => crossing(&points),
                CornerMethod::Fit => boxcar_corner(&points),
            }
        };
        let values: Vec<f64> = points_of.iter().map(|k| amplitude(*k) / plateau).collect();
        let Some(expected) = find(&values) else {
            corner_found = false;
            continue;
        };
        // ∂F/∂y_i by central differences of a ten-thousandth of each value: the finders are
        // smooth where the response crosses, and exact to far below such a step.
        let mut slope_by_point = Vec::with_capacity(values.len());
        for i in 0..values.len() {
            let h = 1e-4 * values[i].abs().max(1e-6);
            let mut up = values.clone();
            up[i] += h;
            let mut down = values.clone();
            down[i] -= h;
            match (find(&up), find(&down)) {
                (Some(a), Some(b)) => slope_by_point.push((a - b) / (2.0 * h)),
                _ => slope_by_point.push(0.0),
            }
        }
        let derivative = |j: usize| -> f64 {
            points_of
                .iter()
                .zip(&slope_by_point)
                .map(|(k, slope)| slope * response_slope(*k, j))
                .sum()
        };
        f3db[axis] = Some(expected);
        f3db_std = match (f3db_std, response_variance(&derivative)) {
            (Some(mut std), Some(v)) => {
                std[axis] = Some(v.sqrt());
                Some(std)
            }
            _ => None,
        };
    }
    Some((
        response_std,
        corner_found.then_some(f3db),
        f3db_std.filter(|_| corner_found),
    ))
}
