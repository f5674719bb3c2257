//! The noise model a prediction propagates (white, 1/f as Lorentzians, field-dependent,
//! the coil's drift) and the covariance it gives a least-squares estimator, by its gram.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::f64::consts::{LN_10, PI};

/// Lowest corner of the 1/f part \[Hz\]: about three hours, longer than any recording, so the
/// 1/f shape holds over every file.
pub const PINK_LOWEST_HZ: f64 = 1e-4;

/// First-order terms of the 1/f part per decade: two keep its density within ±0.5 dB of 1/f.
pub const PINK_TERMS_PER_DECADE: f64 = 2.0;

/// `ln 2π + γ − 3/2`: the variance of 1/f noise about its mean over a window of `T` is
/// `S_w f_c (ln(f_N T) + this)`.
pub const PINK_WINDOW_CONSTANT: f64 = 1.837_877_066_409_345_5 + 0.577_215_664_901_532_9 - 1.5;

/// The noise of the raw output and of the facility's field, as a prediction models it: the
/// same parts, in the same units, as the digital twin's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseModel {
    /// The white part \[enT rms per sample\].
    pub white_ent: f64,
    /// Where the 1/f part's density equals the white part's \[Hz\]; 0 for none.
    pub pink_corner_hz: f64,
    /// The field-dependent part's rms per sensor axis at `field_reference_nt` \[enT\].
    pub field_ent: [f64; 3],
    /// The field at which the field-dependent part has the rms `field_ent` \[nT\].
    pub field_reference_nt: f64,
    /// `rms ∝ |B|^field_exponent`.
    pub field_exponent: f64,
    /// Correlation time of the field-dependent part \[s\]; 0 for white.
    pub field_correlation_s: f64,
    /// The facility's slow residual-field drift: sinusoids of unknown phase on every coil axis.
    pub drift: Vec<DriftTerm>,
    /// What placing the box leaves at the start of every visit of an offset program, with a
    /// sign of its own per visit and axis \[enT\].
    pub turn_disturbance_ent: f64,
    /// How fast it decays \[s\].
    pub turn_disturbance_s: f64,
    /// The applied AC field's phase wander: rms \[rad\] of a first-order process.
    pub phase_wander_rad: f64,
    /// Its correlation time \[s\].
    pub phase_wander_correlation_s: f64,
    /// How far one run's `σ` departs from the instrument's `σ(T)`, rms per axis: what the
    /// sensor does not repeat between runs, which no design averages away.
    pub run_scatter_sigma: [f64; 3],
    /// The same for `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub run_scatter_misalignment_deg: [f64; 3],
}

/// One sinusoid of the residual-field drift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriftTerm {
    /// Its period \[s\].
    pub period_s: f64,
    /// Its peak amplitude on each coil axis \[nT\].
    pub amplitude_nt: f64,
}

impl NoiseModel {
    /// A model with no part: what a declaration or `--noise` builds on where no twin gives one.
    pub fn none() -> Self {
        NoiseModel {
            white_ent: 0.0,
            pink_corner_hz: 0.0,
            field_ent: [0.0; 3],
            field_reference_nt: 1.0,
            field_exponent: 0.0,
            field_correlation_s: 0.0,
            drift: Vec::new(),
            turn_disturbance_ent: 0.0,
            turn_disturbance_s: 0.0,
            phase_wander_rad: 0.0,
            phase_wander_correlation_s: 0.0,
            run_scatter_sigma: [0.0; 3],
            run_scatter_misalignment_deg: [0.0; 3],
        }
    }

    /// The rms of the field-dependent part at `field_nt` relative to its rms at the reference.
    pub fn field_growth(&self, field_nt: f64) -> f64 {
        let ratio = field_nt.abs() / self.field_reference_nt;
        if ratio > 0.0 && self.field_reference_nt > 0.0 {
            ratio.powf(self.field_exponent)
        } else {
            0.0
        }
    }

    /// Whether every number is finite and none that must be is negative.
    pub fn is_valid(&self) -> bool {
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        non_negative(self.white_ent)
            && non_negative(self.pink_corner_hz)
            && self.field_ent.iter().all(|v| non_negative(*v))
            && self.field_reference_nt.is_finite()
            && self.field_reference_nt > 0.0
            && self.field_exponent.is_finite()
            && non_negative(self.field_correlation_s)
            && self
                .drift
                .iter()
                .all(|d| d.period_s.is_finite() && d.period_s > 0.0 && non_negative(d.amplitude_nt))
            && non_negative(self.turn_disturbance_ent)
            && non_negative(self.turn_disturbance_s)
            && non_negative(self.phase_wander_rad)
            && non_negative(self.phase_wander_correlation_s)
            && self
                .run_scatter_sigma
                .iter()
                .chain(&self.run_scatter_misalignment_deg)
                .all(|v| non_negative(*v))
    }

    /// The field-dependent part on `axis` at the reference field, as a process: first-order
    /// over its correlation time, white without one.
    pub(crate) fn field_process(&self, axis: usize) -> Process {
        let variance = self.field_ent[axis].powi(2);
        if self.field_correlation_s > 0.0 {
            Process::FirstOrder {
                corner_hz: 1.0 / (2.0 * PI * self.field_correlation_s),
                variance,
            }
        } else {
            Process::White { variance }
        }
    }

    /// The parts a zero-mean column of weights `w` at `times_s` sees of the raw output's
    /// noise at zero field: white and 1/f, as `wᵀ C w`.
    pub(crate) fn zero_field_variance(
        &self,
        w: &DMatrix<f64>,
        times_s: &[f64],
        step_s: f64,
    ) -> f64 {
        let mut v = noise_gram(
            w,
            times_s,
            Process::White {
                variance: self.white_ent * self.white_ent,
            },
            None,
        )[(0, 0)];
        for (corner_hz, variance) in pink_lorentzians(self.white_ent, self.pink_corner_hz, step_s) {
            v += noise_gram(
                w,
                times_s,
                Process::FirstOrder {
                    corner_hz,
                    variance,
                },
                None,
            )[(0, 0)];
        }
        v
    }

    /// The one-sided density of the raw output's noise at `f_hz` on `axis` in a field whose
    /// field-dependent part has the mean square growth `growth_squared` \[enT²/Hz\], for a
    /// sample interval of `step_s`.
    pub(crate) fn density(&self, f_hz: f64, axis: usize, growth_squared: f64, step_s: f64) -> f64 {
        let nyquist_hz = 0.5 / step_s;
        let white = self.white_ent * self.white_ent / nyquist_hz;
        let pink = if f_hz > 0.0 {
            white * self.pink_corner_hz / f_hz
        } else {
            0.0
        };
        let field_variance = self.field_ent[axis].powi(2) * growth_squared;
        let field = if self.field_correlation_s > 0.0 {
            let tau = self.field_correlation_s;
            4.0 * field_variance * tau / (1.0 + (2.0 * PI * f_hz * tau).powi(2))
        } else {
            field_variance / nyquist_hz
        };
        white + pink + field
    }
}

/// The 1/f part of white noise `white_ent` with corner `pink_corner_hz`, sampled every `step_s`,
/// as first-order processes `(corner_hz, variance)`: corners spaced evenly in log frequency
/// from [`PINK_LOWEST_HZ`] to the Nyquist frequency, each of variance `S_w f_c ln r` (`S_w` the
/// white part's one-sided density, `r` the spacing), whose Lorentzians sum to `S_w f_c / f`.
pub fn pink_lorentzians(white_ent: f64, pink_corner_hz: f64, step_s: f64) -> Vec<(f64, f64)> {
    let nyquist_hz = 0.5 / step_s;
    if !(pink_corner_hz > 0.0 && white_ent > 0.0 && nyquist_hz > PINK_LOWEST_HZ) {
        return Vec::new();
    }
    let decades = (nyquist_hz / PINK_LOWEST_HZ).log10();
    let terms = (decades * PINK_TERMS_PER_DECADE).ceil().max(1.0) as usize;
    let ln_spacing = decades * LN_10 / terms as f64;
    let white_density = white_ent * white_ent / nyquist_hz;
    let variance = white_density * pink_corner_hz * ln_spacing;
    (0..terms)
        .map(|j| {
            (
                PINK_LOWEST_HZ * ((j as f64 + 0.5) * ln_spacing).exp(),
                variance,
            )
        })
        .collect()
}

/// How an estimate of one run depends on the facility's drift: per output axis, coil axis and
/// drift term, the weighted sums `(Σ w cos ωt, Σ w sin ωt)` of the run's samples at their
/// times since the campaign began. Two runs' drift-borne errors are correlated through them,
/// since the drift's phase is one for the whole campaign.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriftLoading {
    /// `sums[axis][coil][term]`.
    pub sums: [[Vec<(f64, f64)>; 3]; 3],
}

impl DriftLoading {
    /// The covariance of the drift-borne errors on `axis` of this run and `other` under
    /// `drift`: `Σ_coil Σ_term A²/2 (C C' + S S')`.
    pub fn covariance(&self, other: &DriftLoading, axis: usize, drift: &[DriftTerm]) -> f64 {
        (0..3)
            .map(|coil| {
                drift
                    .iter()
                    .zip(&self.sums[axis][coil])
                    .zip(&other.sums[axis][coil])
                    .map(|((term, (c1, s1)), (c2, s2))| {
                        0.5 * term.amplitude_nt.powi(2) * (c1 * c2 + s1 * s2)
                    })
                    .sum::<f64>()
            })
            .sum()
    }
}

/// A zero-mean Gaussian process, by its covariance between two samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Process {
    /// Independent samples of variance `variance`.
    White {
        /// \[unit²\]
        variance: f64,
    },
    /// `variance · e^{−2π corner_hz |t − t'|}`.
    FirstOrder {
        /// \[Hz\]
        corner_hz: f64,
        /// \[unit²\]
        variance: f64,
    },
    /// A sinusoid of unknown phase: `variance · cos 2π f (t − t')`, `variance` half its peak
    /// amplitude squared.
    Sinusoid {
        /// \[Hz\]
        frequency_hz: f64,
        /// \[unit²\]
        variance: f64,
    },
}

/// `Xᵀ G C G X` for the design `design` (one row per sample at `times_s`), the covariance `C`
/// of `process` and `G` the per-sample rms `scale` (1 where `None`).
pub fn noise_gram(
    design: &DMatrix<f64>,
    times_s: &[f64],
    process: Process,
    scale: Option<&[f64]>,
) -> DMatrix<f64> {
    let (n, p) = design.shape();
    let weighted = match scale {
        Some(g) => DMatrix::from_fn(n, p, |i, j| design[(i, j)] * g[i]),
        None => design.clone(),
    };
    match process {
        Process::White { variance } => weighted.tr_mul(&weighted) * variance,
        Process::FirstOrder {
            corner_hz,
            variance,
        } => {
            let rate = 2.0 * PI * corner_hz;
            // decay[i]: the correlation between samples i − 1 and i.
            let decay: Vec<f64> = (0..n)
                .map(|i| {
                    if i == 0 {
                        0.0
                    } else {
                        (-rate * (times_s[i] - times_s[i - 1])).exp()
                    }
                })
                .collect();
            let mut filtered = DMatrix::zeros(n, p);
            let mut forward = vec![0.0; n];
            for j in 0..p {
                let column = weighted.column(j);
                let mut f = 0.0;
                for i in 0..n {
                    f = column[i] + decay[i] * f;
                    forward[i] = f;
                }
                let mut b = 0.0;
                for i in (0..n).rev() {
                    let next = if i + 1 < n { decay[i + 1] } else { 0.0 };
                    b = column[i] + next * b;
                    filtered[(i, j)] = forward[i] + b - column[i];
                }
            }
            weighted.tr_mul(&filtered) * variance
        }
        Process::Sinusoid {
            frequency_hz,
            variance,
        } => {
            let omega = 2.0 * PI * frequency_hz;
            let cos = DVector::from_fn(n, |i, _| (omega * times_s[i]).cos());
            let sin = DVector::from_fn(n, |i, _| (omega * times_s[i]).sin());
            let (xc, xs) = (weighted.tr_mul(&cos), weighted.tr_mul(&sin));
            (&xc * xc.transpose() + &xs * xs.transpose()) * variance
        }
    }
}

/// The covariance `A⁻¹ M A⁻¹` of the least-squares parameters of `design` whose noise has the
/// gram `M = Xᵀ C X` ([`noise_gram`]); `None` where the design does not determine them. The
/// columns are equilibrated first, so fields of 10⁴ nT beside a time polynomial of order 1
/// lose nothing.
pub fn least_squares_covariance(
    design: &DMatrix<f64>,
    gram: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let p = design.ncols();
    let norms: Vec<f64> = (0..p).map(|j| design.column(j).norm()).collect();
    if norms.iter().any(|n| !(n.is_finite() && *n > 0.0)) {
        return None;
    }
    let scale = DMatrix::from_fn(p, p, |i, j| 1.0 / (norms[i] * norms[j]));
    let normal = design.tr_mul(design).component_mul(&scale);
    let inverse = normal.cholesky()?.inverse();
    let middle = gram.component_mul(&scale);
    Some((&inverse * middle * &inverse).component_mul(&scale))
}
