//! What a frequency analysis is asked and what it gives: its options, the segments of one
//! applied frequency, each axis's fit, the exclusions and the analysis with its corner.

use crate::engine::limits::{FREQUENCY_SETTLE_S, SegmentLimit, segment_limit};
use std::ops::Range;

/// How the −3 dB corner frequency is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CornerMethod {
    /// The −3 dB crossing of the amplitude normalised to its low-frequency plateau, on a
    /// monotone cubic (PCHIP) interpolant in log frequency.
    #[default]
    Crossing,
    /// The corner of the boxcar response `|sinc(f T)|` fitted to the normalised amplitudes by
    /// least squares: `f_3dB = 0.442 946 / T`.
    Fit,
}

/// How the three axes' sampling frequencies combine into the instrument's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RateMean {
    /// Inverse-variance weighted: each axis by the variance of its mean (its per-segment
    /// scatter over the segments it used), so an axis that sees the field weakly (cross-talk)
    /// counts as little as it knows. Its spread is the weighted mean's 1σ, widened by the
    /// Birge ratio where the axes disagree beyond their scatter.
    #[default]
    Weighted,
    /// The plain mean of the axis values, its spread their standard deviation: the
    /// Magnetsrode report's rule.
    Unweighted,
}

/// How many of the lowest frequencies make the low-frequency plateau the response is
/// normalised to, unless a step says otherwise.
pub const PLATEAU_FREQUENCIES: usize = 3;

/// What the amplitude response is normalised to before the corner is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalisation {
    /// The mean amplitude of the `n` lowest applied frequencies (the report's rule, with 3).
    Lowest(usize),
    /// The amplitude at one applied frequency \[Hz\].
    At(f64),
}

impl Default for Normalisation {
    fn default() -> Self {
        Normalisation::Lowest(PLATEAU_FREQUENCIES)
    }
}

/// Settings of a frequency analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyOptions {
    /// The recorder's nominal sample rate \[Hz\]; `None` takes 1 / median Δt.
    pub nominal_rate_hz: Option<f64>,
    /// Seconds dropped at the start of every segment (switching transients).
    pub settle_s: f64,
    /// Corner-frequency method.
    pub corner: CornerMethod,
    /// Largest relative deviation of the true rate from the nominal one searched for.
    pub max_rate_deviation: f64,
    /// How the axes' sampling frequencies combine.
    pub rate_mean: RateMean,
    /// What the response is normalised to.
    pub normalisation: Normalisation,
    /// The smallest amplitude over its residual scatter a segment's frequency is fitted at,
    /// on each axis; below it the axis's fit of that segment is left out of `f_s`.
    pub min_snr: f64,
}

impl Default for FrequencyOptions {
    fn default() -> Self {
        FrequencyOptions {
            nominal_rate_hz: None,
            settle_s: FREQUENCY_SETTLE_S,
            corner: CornerMethod::Crossing,
            max_rate_deviation: 2e-3,
            rate_mean: RateMean::default(),
            normalisation: Normalisation::default(),
            min_snr: crate::engine::limits::MIN_AMPLITUDE_SNR,
        }
    }
}

/// Why a segment was not used for the sampling frequency or the corner.
#[derive(Debug, Clone, PartialEq)]
pub enum Exclusion {
    /// Fewer than [`MIN_SEGMENT_SAMPLES`](crate::engine::limits::MIN_SEGMENT_SAMPLES) samples after the settle time.
    TooFewSamples(usize),
    /// The alias makes fewer than [`MIN_CYCLES`](crate::engine::limits::MIN_CYCLES) cycles: too close to a multiple of `f_s`.
    NearMultipleOfRate {
        /// Cycles in the segment.
        cycles: f64,
    },
    /// The alias is within [`MIN_NYQUIST_BEATS`](crate::engine::limits::MIN_NYQUIST_BEATS) beat cycles of Nyquist.
    NearNyquist {
        /// Beat cycles in the segment.
        beats: f64,
    },
    /// The amplitude is too small against the scatter to fit a frequency.
    AmplitudeTooSmall {
        /// Amplitude over residual standard deviation.
        snr: f64,
    },
    /// The fit did not converge.
    NotConverged,
}

impl std::fmt::Display for Exclusion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Exclusion::TooFewSamples(n) => write!(f, "only {n} samples after the settle time"),
            Exclusion::NearMultipleOfRate { cycles } => write!(
                f,
                "too close to a multiple of the sampling frequency: the alias makes {cycles:.2} cycles"
            ),
            Exclusion::NearNyquist { beats } => write!(
                f,
                "too close to Nyquist: the alias beats {beats:.2} times against it"
            ),
            Exclusion::AmplitudeTooSmall { snr } => {
                write!(f, "amplitude only {snr:.1} times the scatter")
            }
            Exclusion::NotConverged => write!(f, "the frequency fit did not converge"),
        }
    }
}

impl From<SegmentLimit> for Exclusion {
    fn from(limit: SegmentLimit) -> Self {
        match limit {
            SegmentLimit::TooFewSamples(n) => Exclusion::TooFewSamples(n),
            SegmentLimit::NearMultipleOfRate { cycles } => Exclusion::NearMultipleOfRate { cycles },
            SegmentLimit::NearNyquist { beats } => Exclusion::NearNyquist { beats },
        }
    }
}

/// Why the analysis will not fit the frequency of a segment of `samples` samples of a field at
/// `f_hz` sampled at `rate_hz`, whatever the data: the design's own limits.
pub fn design_exclusion(f_hz: f64, rate_hz: f64, samples: usize) -> Option<Exclusion> {
    segment_limit(f_hz, rate_hz, samples).map(Exclusion::from)
}

/// The fit of one segment on one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFit {
    /// Amplitude of the sinusoid \[enT\].
    pub amplitude_ent: f64,
    /// Cycles per sample of the applied field, unaliased (`f / f_s`), where fitted.
    pub cycles_per_sample: Option<f64>,
    /// Sampling frequency from this fit \[Hz\], where usable.
    pub sample_rate_hz: Option<f64>,
    /// 1σ of that sampling frequency \[Hz\].
    pub sample_rate_std_hz: Option<f64>,
    /// Why the frequency of this fit is not used, if it is not.
    pub excluded: Option<Exclusion>,
    /// How far the output lags the applied field \[s\] (its phase against the field at this
    /// frequency), and its 1σ, where the fit is used.
    pub delay_s: Option<(f64, f64)>,
}

/// One segment of constant applied frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Applied frequency \[Hz\].
    pub freq_hz: f64,
    /// Samples of the segment (before the settle time is dropped).
    pub range: Range<usize>,
    /// Fits per axis x, y, z.
    pub axes: [AxisFit; 3],
}

/// The result of a frequency analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyAnalysis {
    /// Nominal rate used \[Hz\].
    pub nominal_rate_hz: f64,
    /// Segments in file order.
    pub segments: Vec<Segment>,
    /// Mean sampling frequency per axis over usable segments \[Hz\]; `None` for an axis that
    /// does not see the field (no segment above the amplitude threshold).
    pub fs_hz: [Option<f64>; 3],
    /// Standard deviation of the per-segment sampling frequencies per axis \[Hz\].
    pub fs_std_hz: [Option<f64>; 3],
    /// The axes combined by the options' [`RateMean`] \[Hz\].
    pub fs_mean_hz: f64,
    /// Its spread: the weighted mean's 1σ, or the standard deviation of the three axis
    /// means under the report's rule \[Hz\].
    pub fs_mean_std_hz: f64,
    /// The rule that combined them.
    pub rate_mean: RateMean,
    /// Corner frequency per axis \[Hz\], of the axes that see the field.
    pub f3db_hz: [Option<f64>; 3],
    /// The method that found it.
    pub corner: CornerMethod,
    /// Low-frequency plateau per axis \[enT\], the normalisation of the response.
    pub plateau_ent: [f64; 3],
    /// What the plateau is.
    pub normalisation: Normalisation,
    /// What the engineer should know about how far the corner can be trusted: a sweep that
    /// starts where the response has already fallen, a corner extrapolated past the sweep.
    pub notes: Vec<String>,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
    /// The timing delay per axis \[s\] and its 1σ: the output's lag behind the applied field,
    /// combined over the segments at or below [`super::DELAY_MAX_FRACTION_OF_RATE`] of the
    /// nominal rate; `None` for an axis no such segment gives.
    pub delay_s: [Option<(f64, f64)>; 3],
}
