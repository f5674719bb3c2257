//! The sine fit of one axis of one segment: a phasor at a fixed frequency, the grid search
//! for the frequency and its Gauss-Newton refinement, with an SVD fallback where the normal
//! equations are ill-conditioned.

use super::{AxisFit, Exclusion};
use crate::engine::limits::{SegmentLimit, segment_limit};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// The normal equations of a design are solved where the condition number of its normal
/// matrix, scaled to a unit diagonal, is below this: a design condition below 100, so the
/// solution keeps twelve correct digits of the sixteen. A worse design (a segment of a fraction
/// of a cycle, a frequency near a multiple of the rate) is solved by SVD instead.
pub(super) const MAX_SCALED_NORMAL_CONDITION: f64 = 1e4;

/// Solves the normal equations `G x = g` of a well-conditioned design by Cholesky after
/// scaling `G` to a unit diagonal; `None` where the scaled matrix's condition number in the
/// 1-norm (never below the 2-norm's, so the test is if anything stricter) exceeds
/// [`MAX_SCALED_NORMAL_CONDITION`]. Also returns `G⁻¹`.
pub(super) fn solve_normal<const P: usize>(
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
pub(super) const PHASOR_ANCHOR: usize = 32;

/// `(sin, cos)` of the phase `2πμ(k − middle)` of samples `k = 0, 1, …` of a segment, phase
/// counted from the segment's middle so that the phase columns are orthogonal to the
/// frequency column: a rotation by the phase step each sample, anchored to an exact `sin_cos`
/// every [`PHASOR_ANCHOR`] samples.
pub(super) struct Phasor {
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
        if k.is_multiple_of(PHASOR_ANCHOR) {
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
pub(super) fn fit_fixed(values: &[f64], mu: f64) -> Option<(f64, f64, f64, f64)> {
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
pub(super) fn fit_fixed_svd(values: &[f64], mu: f64) -> Option<(f64, f64, f64, f64)> {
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
    let svd = crate::engine::bounded_svd(a.clone())?;
    let x = svd.solve(&y, 1e-12).ok()?;
    let r = y - a * &x;
    Some((x[0], x[1], x[2], r.norm_squared()))
}

/// The Gauss–Newton system of the four-parameter sinusoid at (μ, a, b, c): `JᵀJ`, `Jᵀr` and
/// the residual sum of squares, in one pass over the segment.
pub(super) fn gauss_newton_system(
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
pub(super) type Refined = (Option<f64>, f64, f64, f64);

/// Gauss–Newton steps from `start`, each found by `step` at the current parameters, until the
/// step in `μ` is below 10⁻¹⁴ of `μ`.
pub(super) fn gauss_newton(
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
pub(super) fn refine(values: &[f64], mu0: f64) -> Option<(f64, f64, f64, f64)> {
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
pub(super) fn refine_svd(values: &[f64], mu0: f64) -> Option<(f64, f64, f64, f64)> {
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
        let step = crate::engine::bounded_svd(j)?
            .solve(&residual, 1e-14)
            .ok()?;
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
pub(super) fn refined(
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
pub(super) const POWER_LANES: usize = 4;

/// Power of the mean-removed samples at each `μ` of `mus` cycles per sample (periodogram), by
/// Goertzel's recurrence (one multiplication a sample and candidate): ranks the candidates of
/// the grid search. Unused lanes (where `mus` is shorter) are left at zero power.
pub(super) fn powers(values: &[f64], mean: f64, mus: &[f64]) -> [f64; POWER_LANES] {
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
pub(super) fn grid_search(values: &[f64], centre: f64, half_width: f64) -> f64 {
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

/// Fits one segment of one axis: the frequency where it can be trusted, the amplitude always.
pub(super) fn fit_axis(
    values: &[f64],
    f_hz: f64,
    rate_hz: f64,
    relative_uncertainty: f64,
    min_snr: f64,
) -> AxisFit {
    let n = values.len();
    let predicted = f_hz / rate_hz;
    let amplitude_at = |mu: f64| fit_fixed(values, mu).map_or(0.0, |(a, b, _, _)| a.hypot(b));
    let excluded = |reason: Exclusion, mu: f64| AxisFit {
        amplitude_ent: amplitude_at(mu),
        cycles_per_sample: None,
        sample_rate_hz: None,
        sample_rate_std_hz: None,
        excluded: Some(reason),
        delay_s: None,
    };
    match segment_limit(f_hz, rate_hz, n) {
        Some(SegmentLimit::TooFewSamples(n)) => {
            return AxisFit {
                amplitude_ent: if n >= 4 { amplitude_at(predicted) } else { 0.0 },
                cycles_per_sample: None,
                sample_rate_hz: None,
                sample_rate_std_hz: None,
                excluded: Some(Exclusion::TooFewSamples(n)),
                delay_s: None,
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
        delay_s: None,
    };
    if snr < min_snr {
        fit.excluded = Some(Exclusion::AmplitudeTooSmall { snr });
    } else if (mu - predicted).abs() > half_width * 1.5 {
        // Wandered off to another peak: not the applied field.
        fit.excluded = Some(Exclusion::NotConverged);
    }
    fit
}
