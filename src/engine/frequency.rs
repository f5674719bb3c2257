//! Frequency analysis of one measurement (sections 6.4.1 and 7.3.1 of the report): the
//! instrument's true sampling frequency, its amplitude response and the −3 dB corner.
//!
//! The recorder stamps samples on its nominal clock; the instrument samples at its true rate
//! `f_s`. In sample-index time a field of frequency `f` is a sinusoid of `μ = f / f_s` cycles per
//! sample (aliased to `|μ − round μ|` when `f` is above Nyquist, which does not change the
//! samples), so fitting `μ` in every segment gives `f_s = f / μ`. Segments are fitted in
//! increasing frequency: the low, unaliased ones pin `f_s` first, which then places the aliases
//! of the high ones to a small fraction of a cycle before each is fitted.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::ops::Range;

use super::EngineError;
use super::samples::{Samples, runs, settled};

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
}

impl Default for FrequencyOptions {
    fn default() -> Self {
        FrequencyOptions {
            nominal_rate_hz: None,
            settle_s: FREQUENCY_SETTLE_S,
            corner: CornerMethod::Crossing,
            max_rate_deviation: 2e-3,
        }
    }
}

use super::limits::{FREQUENCY_SETTLE_S, SegmentLimit, segment_limit};
pub use super::limits::{MIN_AMPLITUDE_SNR, MIN_CYCLES, MIN_NYQUIST_BEATS, MIN_SEGMENT_SAMPLES};

/// Why a segment was not used for the sampling frequency or the corner.
#[derive(Debug, Clone, PartialEq)]
pub enum Exclusion {
    /// Fewer than [`MIN_SEGMENT_SAMPLES`] samples after the settle time.
    TooFewSamples(usize),
    /// The alias makes fewer than [`MIN_CYCLES`] cycles: too close to a multiple of `f_s`.
    NearMultipleOfRate {
        /// Cycles in the segment.
        cycles: f64,
    },
    /// The alias is within [`MIN_NYQUIST_BEATS`] beat cycles of Nyquist.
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
    /// Mean sampling frequency per axis over usable segments \[Hz\].
    pub fs_hz: [f64; 3],
    /// Standard deviation of the per-segment sampling frequencies per axis \[Hz\].
    pub fs_std_hz: [f64; 3],
    /// Mean over the three axes \[Hz\].
    pub fs_mean_hz: f64,
    /// Standard deviation of the three axis means \[Hz\].
    pub fs_mean_std_hz: f64,
    /// Corner frequency per axis \[Hz\].
    pub f3db_hz: [f64; 3],
    /// The method that found it.
    pub corner: CornerMethod,
    /// Low-frequency plateau per axis \[enT\], the normalisation of the response.
    pub plateau_ent: [f64; 3],
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
}

/// The normal equations of a design are solved where the condition number of its normal
/// matrix, scaled to a unit diagonal, is below this: a design condition below 100, so the
/// solution keeps twelve correct digits of the sixteen. A worse design (a segment of a fraction
/// of a cycle, a frequency near a multiple of the rate) is solved by SVD instead.
const MAX_SCALED_NORMAL_CONDITION: f64 = 1e4;

/// Solves the normal equations `G x = g` of a well-conditioned design by Cholesky after
/// scaling `G` to a unit diagonal; `None` where the scaled matrix's condition number in the
/// 1-norm (never below the 2-norm's, so the test is if anything stricter) exceeds
/// [`MAX_SCALED_NORMAL_CONDITION`]. Also returns `G⁻¹`.
fn solve_normal<const P: usize>(
    gram: &nalgebra::SMatrix<f64, P, P>,
    rhs: &nalgebra::SVector<f64, P>,
) -> Option<(nalgebra::SVector<f64, P>, nalgebra::SMatrix<f64, P, P>)> {
    let scale = nalgebra::SVector::<f64, P>::from_fn(|i, _| gram[(i, i)].sqrt());
    if scale.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return None;
    }
    let scaled =
        nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| gram[(i, j)] / (scale[i] * scale[j]));
    let cholesky = scaled.cholesky()?;
    let inverse = cholesky.inverse();
    let norm_1 = |m: &nalgebra::SMatrix<f64, P, P>| {
        m.column_iter()
            .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let condition = norm_1(&scaled) * norm_1(&inverse);
    if !(condition.is_finite() && condition <= MAX_SCALED_NORMAL_CONDITION) {
        return None;
    }
    let x = cholesky
        .solve(&rhs.component_div(&scale))
        .component_div(&scale);
    let inverse =
        nalgebra::SMatrix::<f64, P, P>::from_fn(|i, j| inverse[(i, j)] / (scale[i] * scale[j]));
    Some((x, inverse))
}

/// Samples between exact evaluations of the phasor: the rotation's rounding grows by about
/// one unit in the last place a step, so 32 steps stay within 10⁻¹⁴.
const PHASOR_ANCHOR: usize = 32;

/// `(sin, cos)` of the phase `2πμ(k − middle)` of samples `k = 0, 1, …` of a segment, phase
/// counted from the segment's middle so that the phase columns are orthogonal to the
/// frequency column: a rotation by the phase step each sample, anchored to an exact `sin_cos`
/// every [`PHASOR_ANCHOR`] samples.
struct Phasor {
    mu: f64,
    middle: f64,
    step: (f64, f64),
    k: usize,
    current: (f64, f64),
}

impl Phasor {
    fn new(mu: f64, n: usize) -> Self {
        Phasor {
            mu,
            middle: (n as f64 - 1.0) / 2.0,
            step: (2.0 * PI * mu).sin_cos(),
            k: 0,
            current: (0.0, 1.0),
        }
    }
}

impl Iterator for Phasor {
    type Item = (f64, f64);

    #[inline]
    fn next(&mut self) -> Option<(f64, f64)> {
        let k = self.k;
        self.k += 1;
        if k % PHASOR_ANCHOR == 0 {
            self.current = (2.0 * PI * self.mu * (k as f64 - self.middle)).sin_cos();
        } else {
            let ((s, c), (ss, sc)) = (self.current, self.step);
            self.current = (s * sc + c * ss, c * sc - s * ss);
        }
        Some(self.current)
    }
}

/// Linear least-squares fit of `a sin(2πμn) + b cos(2πμn) + c` with `μ` fixed, `n` counted
/// from the segment's middle; returns (a, b, c, residual sum of squares). The normal
/// equations of the three columns, which are nearly orthogonal over a segment of a cycle or
/// more; an SVD of the design where they are not.
fn fit_fixed(values: &[f64], mu: f64) -> Option<(f64, f64, f64, f64)> {
    // The data relative to their mean, so a large offset costs no digits of the sinusoid.
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let (mut ss, mut sc, mut s1, mut cc, mut c1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut ys, mut yc, mut y1) = (0.0, 0.0, 0.0);
    for (y, (s, c)) in values.iter().zip(Phasor::new(mu, values.len())) {
        let y = y - mean;
        ss += s * s;
        sc += s * c;
        s1 += s;
        cc += c * c;
        c1 += c;
        ys += y * s;
        yc += y * c;
        y1 += y;
    }
    let n = values.len() as f64;
    let gram = nalgebra::Matrix3::new(ss, sc, s1, sc, cc, c1, s1, c1, n);
    let rhs = nalgebra::Vector3::new(ys, yc, y1);
    let Some((x, _)) = solve_normal(&gram, &rhs) else {
        return fit_fixed_svd(values, mu);
    };
    let rss = values
        .iter()
        .zip(Phasor::new(mu, values.len()))
        .map(|(y, (s, c))| (y - mean - (x[0] * s + x[1] * c + x[2])).powi(2))
        .sum();
    Some((x[0], x[1], x[2] + mean, rss))
}

/// [`fit_fixed`] by an SVD of the design, phase counted from the segment's first sample, for
/// designs the normal equations do not resolve: how every segment was fitted before.
fn fit_fixed_svd(values: &[f64], mu: f64) -> Option<(f64, f64, f64, f64)> {
    let n = values.len();
    let mut a = DMatrix::<f64>::zeros(n, 3);
    let step = 2.0 * PI * mu;
    for k in 0..n {
        let (s, c) = (step * k as f64).sin_cos();
        a[(k, 0)] = s;
        a[(k, 1)] = c;
        a[(k, 2)] = 1.0;
    }
    let y = DVector::from_column_slice(values);
    let svd = super::bounded_svd(a.clone())?;
    let x = svd.solve(&y, 1e-12).ok()?;
    let r = y - a * &x;
    Some((x[0], x[1], x[2], r.norm_squared()))
}

/// The Gauss–Newton system of the four-parameter sinusoid at (μ, a, b, c): `JᵀJ`, `Jᵀr` and
/// the residual sum of squares, in one pass over the segment.
fn gauss_newton_system(
    values: &[f64],
    (mu, a, b, c): (f64, f64, f64, f64),
) -> (nalgebra::Matrix4<f64>, nalgebra::Vector4<f64>, f64) {
    let middle = (values.len() as f64 - 1.0) / 2.0;
    // The ten distinct sums of JᵀJ (the constant column's own is the count), Jᵀr and rᵀr.
    let (mut ss, mut sc, mut s1, mut sd) = (0.0, 0.0, 0.0, 0.0);
    let (mut cc, mut c1, mut cd, mut d1, mut dd) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut rs, mut rc, mut r1, mut rd, mut rr) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let phasor = Phasor::new(mu, values.len());
    for (k, (y, (s, co))) in values.iter().zip(phasor).enumerate() {
        let d = 2.0 * PI * (k as f64 - middle) * (a * co - b * s);
        let r = y - (a * s + b * co + c);
        ss += s * s;
        sc += s * co;
        s1 += s;
        sd += s * d;
        cc += co * co;
        c1 += co;
        cd += co * d;
        d1 += d;
        dd += d * d;
        rs += r * s;
        rc += r * co;
        r1 += r;
        rd += r * d;
        rr += r * r;
    }
    let n = values.len() as f64;
    let gram = nalgebra::Matrix4::new(
        ss, sc, s1, sd, sc, cc, c1, cd, s1, c1, n, d1, sd, cd, d1, dd,
    );
    (gram, nalgebra::Vector4::new(rs, rc, r1, rd), rr)
}

/// Parameters `(μ, a, b, c)` of the sinusoid; `μ` is `None` where the refinement did not
/// converge (or a step could not be found) within 30 steps.
type Refined = (Option<f64>, f64, f64, f64);

/// Gauss–Newton steps from `start`, each found by `step` at the current parameters, until the
/// step in `μ` is below 10⁻¹⁴ of `μ`.
fn gauss_newton(
    start: (f64, f64, f64, f64),
    mut step: impl FnMut((f64, f64, f64, f64)) -> Option<nalgebra::Vector4<f64>>,
) -> Refined {
    let (mut mu, mut a, mut b, mut c) = start;
    for _ in 0..30 {
        let Some(d) = step((mu, a, b, c)) else {
            return (None, a, b, c);
        };
        a += d[0];
        b += d[1];
        c += d[2];
        mu += d[3];
        if d[3].abs() <= 1e-14 * mu.abs().max(1.0) {
            return (mu.is_finite().then_some(mu), a, b, c);
        }
    }
    (None, a, b, c)
}

/// Gauss-Newton refinement of `μ` together with a, b, c; returns (μ, σ_μ, amplitude, rss),
/// or `None` without convergence. Each step solves the normal equations of the 4-column
/// Jacobian (phase counted from the segment's middle, which keeps them well conditioned);
/// a segment whose Jacobian they would not resolve is refined by SVD steps instead.
fn refine(values: &[f64], mu0: f64) -> Option<(f64, f64, f64, f64)> {
    let n = values.len();
    let start = fit_fixed(values, mu0)?;
    let mut fell_back = false;
    let (mu, a, b, c) = gauss_newton((mu0, start.0, start.1, start.2), |params| {
        let (gram, rhs, _) = gauss_newton_system(values, params);
        let step = solve_normal(&gram, &rhs).map(|(step, _)| step);
        fell_back = step.is_none();
        step
    });
    if fell_back {
        return refine_svd(values, mu0);
    }
    let mu = mu?;
    let (gram, _, rss) = gauss_newton_system(values, (mu, a, b, c));
    let normal_inverse = match solve_normal(&gram, &nalgebra::Vector4::zeros()) {
        Some((_, inverse)) => inverse,
        None => gram.try_inverse()?,
    };
    Some(refined(n, mu, a.hypot(b), rss, normal_inverse[(3, 3)]))
}

/// [`refine`] with every step an exact least-squares solution by SVD of the Jacobian, phase
/// counted from the segment's first sample, for segments whose normal equations are not
/// trusted: how every segment was refined before.
fn refine_svd(values: &[f64], mu0: f64) -> Option<(f64, f64, f64, f64)> {
    let n = values.len();
    let (a, b, c, _) = fit_fixed_svd(values, mu0)?;
    let y = DVector::from_column_slice(values);
    let jacobian = |mu: f64, a: f64, b: f64, c: f64| {
        let mut j = DMatrix::<f64>::zeros(n, 4);
        let mut residual = y.clone();
        for k in 0..n {
            let (s, co) = (2.0 * PI * mu * k as f64).sin_cos();
            j[(k, 0)] = s;
            j[(k, 1)] = co;
            j[(k, 2)] = 1.0;
            j[(k, 3)] = 2.0 * PI * k as f64 * (a * co - b * s);
            residual[k] -= a * s + b * co + c;
        }
        (j, residual)
    };
    let (mu, a, b, c) = gauss_newton((mu0, a, b, c), |(mu, a, b, c)| {
        let (j, residual) = jacobian(mu, a, b, c);
        let step = super::bounded_svd(j)?.solve(&residual, 1e-14).ok()?;
        Some(nalgebra::Vector4::new(step[0], step[1], step[2], step[3]))
    });
    let mu = mu?;
    let (j, residual) = jacobian(mu, a, b, c);
    let rss = residual.norm_squared();
    let normal_inverse = (j.transpose() * &j).try_inverse()?;
    Some(refined(n, mu, a.hypot(b), rss, normal_inverse[(3, 3)]))
}

/// (μ, σ_μ, amplitude, rss) of a converged refinement of `n` samples, σ_μ from the residual
/// variance and the `μ` element of the inverse normal matrix.
fn refined(
    n: usize,
    mu: f64,
    amplitude: f64,
    rss: f64,
    inverse_mu_mu: f64,
) -> (f64, f64, f64, f64) {
    let variance = rss / (n as f64 - 4.0).max(1.0);
    let sigma_mu = (variance * inverse_mu_mu).max(0.0).sqrt();
    (mu, sigma_mu, amplitude, rss)
}

/// Candidates whose power one pass over the samples finds together: independent
/// recurrences that the processor runs side by side.
const POWER_LANES: usize = 4;

/// Power of the mean-removed samples at each `μ` of `mus` cycles per sample (periodogram), by
/// Goertzel's recurrence (one multiplication a sample and candidate): ranks the candidates of
/// the grid search. Unused lanes (where `mus` is shorter) are left at zero power.
fn powers(values: &[f64], mean: f64, mus: &[f64]) -> [f64; POWER_LANES] {
    let mut coefficient = [0.0; POWER_LANES];
    for (c, mu) in coefficient.iter_mut().zip(mus) {
        *c = 2.0 * (2.0 * PI * mu).cos();
    }
    let mut s1 = [0.0f64; POWER_LANES];
    let mut s2 = [0.0f64; POWER_LANES];
    for v in values {
        let d = v - mean;
        for lane in 0..POWER_LANES {
            let s0 = d + coefficient[lane] * s1[lane] - s2[lane];
            s2[lane] = s1[lane];
            s1[lane] = s0;
        }
    }
    std::array::from_fn(|lane| {
        if lane < mus.len() {
            s1[lane] * s1[lane] + s2[lane] * s2[lane] - coefficient[lane] * s1[lane] * s2[lane]
        } else {
            0.0
        }
    })
}

/// The `μ` of largest power on a grid around `centre` of half-width `half_width`.
fn grid_search(values: &[f64], centre: f64, half_width: f64) -> f64 {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let spacing = 0.1 / n;
    let points = ((2.0 * half_width / spacing).ceil() as usize).clamp(2, 20_000);
    let grid: Vec<f64> = (0..=points)
        .map(|i| centre - half_width + 2.0 * half_width * i as f64 / points as f64)
        .collect();
    let mut best = (centre, f64::NEG_INFINITY);
    for mus in grid.chunks(POWER_LANES) {
        let p = powers(values, mean, mus);
        for (mu, p) in mus.iter().zip(p) {
            if p > best.1 {
                best = (*mu, p);
            }
        }
    }
    best.0
}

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
    let plateau_ent = [0, 1, 2].map(|axis| {
        let low: Vec<f64> = by_frequency
            .iter()
            .take(3)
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

/// Fits one segment of one axis: the frequency where it can be trusted, the amplitude always.
fn fit_axis(values: &[f64], f_hz: f64, rate_hz: f64, relative_uncertainty: f64) -> AxisFit {
    let n = values.len();
    let predicted = f_hz / rate_hz;
    let amplitude_at = |mu: f64| fit_fixed(values, mu).map_or(0.0, |(a, b, _, _)| a.hypot(b));
    let excluded = |reason: Exclusion, mu: f64| AxisFit {
        amplitude_ent: amplitude_at(mu),
        cycles_per_sample: None,
        sample_rate_hz: None,
        sample_rate_std_hz: None,
        excluded: Some(reason),
    };
    match segment_limit(f_hz, rate_hz, n) {
        Some(SegmentLimit::TooFewSamples(n)) => {
            return AxisFit {
                amplitude_ent: if n >= 4 { amplitude_at(predicted) } else { 0.0 },
                cycles_per_sample: None,
                sample_rate_hz: None,
                sample_rate_std_hz: None,
                excluded: Some(Exclusion::TooFewSamples(n)),
            };
        }
        Some(limit) => return excluded(limit.into(), predicted),
        None => {}
    }
    let half_width = (predicted * relative_uncertainty * 3.0).max(0.5 / n as f64);
    let start = grid_search(values, predicted, half_width);
    let Some((mu, sigma_mu, amplitude, rss)) = refine(values, start) else {
        return excluded(Exclusion::NotConverged, predicted);
    };
    let scatter = (rss / (n as f64 - 4.0).max(1.0)).sqrt();
    let snr = if scatter > 0.0 {
        amplitude / scatter
    } else {
        f64::INFINITY
    };
    let fs = f_hz / mu;
    let fs_sigma = fs * sigma_mu / mu.abs();
    let mut fit = AxisFit {
        amplitude_ent: amplitude,
        cycles_per_sample: Some(mu),
        sample_rate_hz: Some(fs),
        sample_rate_std_hz: Some(fs_sigma),
        excluded: None,
    };
    if snr < MIN_AMPLITUDE_SNR {
        fit.excluded = Some(Exclusion::AmplitudeTooSmall { snr });
    } else if (mu - predicted).abs() > half_width * 1.5 {
        // Wandered off to another peak: not the applied field.
        fit.excluded = Some(Exclusion::NotConverged);
    }
    fit
}

/// Monotone cubic Hermite (PCHIP, Fritsch–Carlson) slopes for points sorted by x.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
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
const SINC_HALF_POWER: f64 = 0.442_946_470_689_452_3;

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

#[cfg(test)]
mod tests {
    use super::*;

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
