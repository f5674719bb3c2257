//! What a design will achieve before anything is measured: the covariance of a least-squares
//! estimate under a declared noise model, from the design alone.
//!
//! Every estimator of the engine is linear least squares, so the error of its parameters is
//! `A⁻¹ Xᵀ n` for the design `X` (`A = XᵀX`) and the noise `n`, with covariance
//! `A⁻¹ Xᵀ C X A⁻¹`. The noise model's parts have covariances whose products with the design
//! take one pass each: white (diagonal), first-order processes (`e^{−2π f_c |t−t'|}`, a forward
//! and a backward recursion) and sinusoids of unknown phase (rank two). The 1/f part is a sum of
//! first-order processes, as the digital twin draws it, so prediction and twin share one model.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::Serialize;
use std::f64::consts::{LN_10, PI};

use super::EngineError;
use super::thermal::{LinearUncertainty, propagate_phi_uncertainty};

/// Lowest corner of the 1/f part \[Hz\]: about three hours, longer than any recording, so the
/// 1/f shape holds over every file.
pub const PINK_LOWEST_HZ: f64 = 1e-4;
/// First-order terms of the 1/f part per decade: two keep its density within ±0.5 dB of 1/f.
pub const PINK_TERMS_PER_DECADE: f64 = 2.0;
/// `ln 2π + γ − 3/2`: the variance of 1/f noise about its mean over a window of `T` is
/// `S_w f_c (ln(f_N T) + this)`.
pub const PINK_WINDOW_CONSTANT: f64 = 1.837_877_066_409_345_5 + 0.577_215_664_901_532_9 - 1.5;
/// The smallest rotation angle whose 1σ a first-order propagation gives \[deg\]: `arccos` has
/// no derivative at 0, so an angle near it has no Gaussian spread to predict.
pub const MIN_PREDICTED_ROTATION_DEG: f64 = 0.05;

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
    fn field_process(&self, axis: usize) -> Process {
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
    fn zero_field_variance(&self, w: &DMatrix<f64>, times_s: &[f64], step_s: f64) -> f64 {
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
    fn density(&self, f_hz: f64, axis: usize, growth_squared: f64, step_s: f64) -> f64 {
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

/// The used samples of a linear calibration as the design plans them.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearDesign {
    /// Time of every used sample since the recording began \[s\].
    pub t_s: Vec<f64>,
    /// The applied field of every used sample, coil coordinates \[nT\].
    pub field_nt: Vec<Vector3<f64>>,
    /// Start of the recording since the campaign's first day began \[s\]: the drift's clock.
    pub start_s: f64,
    /// The sample interval \[s\], for the 1/f part's terms.
    pub step_s: f64,
}

/// The predicted statistical 1σ of a linear calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPrediction {
    /// Covariance of each row of `Φ`.
    pub phi_row_covariance: [Matrix3<f64>; 3],
    /// 1σ of every element of `Φ`.
    pub phi_std: Matrix3<f64>,
    /// 1σ of `σ` and `ξ` \[deg\], and of the rotation angles where they are far enough from 0
    /// ([`MIN_PREDICTED_ROTATION_DEG`]).
    pub uncertainty: LinearUncertainty,
    /// Whether the rotation angles' 1σ is predicted.
    pub rotation_predicted: bool,
    /// 1σ of the mean `B^or` over the run \[enT\].
    pub b_or_mean_std_ent: Vector3<f64>,
    /// How the mean `B^or` depends on the drift, for the covariance between runs.
    pub b_or_drift: DriftLoading,
    /// Samples the fit will use.
    pub samples_used: usize,
}

/// How far the offset and its trend blur each coil axis's field in a linear calibration of
/// `design` with a trend of `trend_order`: the variance inflation factor of each field column
/// against the other two and the time polynomial, whatever the noise. 1 where a field varies
/// independently of the rest; the 1σ of `Φ`'s column for that axis grows as its square root.
/// `None` where the columns do not determine the fit at all.
pub fn field_inflation(design: &LinearDesign, trend_order: usize) -> Option<[f64; 3]> {
    let n = design.t_s.len();
    let p = 3 + trend_order + 1;
    if n <= p {
        return None;
    }
    let (t0, t1) = (design.t_s[0], design.t_s[n - 1]);
    let half_span = (0.5 * (t1 - t0)).max(f64::MIN_POSITIVE);
    let x = DMatrix::from_fn(n, p, |i, j| {
        if j < 3 {
            design.field_nt[i][j]
        } else {
            ((design.t_s[i] - t0) / half_span - 1.0).powi((j - 3) as i32)
        }
    });
    let norms: Vec<f64> = (0..p).map(|j| x.column(j).norm()).collect();
    if norms.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return None;
    }
    let normal = DMatrix::from_fn(p, p, |i, j| {
        x.column(i).dot(&x.column(j)) / (norms[i] * norms[j])
    });
    let inverse = normal.cholesky()?.inverse();
    Some(std::array::from_fn(|j| {
        let column = x.column(j);
        let mean = column.sum() / n as f64;
        let centred = column.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
        (inverse[(j, j)] * centred / (norms[j] * norms[j])).max(1.0)
    }))
}

/// Predicts the statistical 1σ of a linear calibration of `design` with a trend of
/// `trend_order`, for a sensor whose transfer matrix is about `phi` in a position of nominal
/// rotation `r_nom`, under `noise`.
pub fn predict_linear(
    design: &LinearDesign,
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    trend_order: usize,
    noise: &NoiseModel,
) -> Result<LinearPrediction, EngineError> {
    let n = design.t_s.len();
    let n_poly = trend_order + 1;
    if n < 3 + n_poly + 1 {
        return Err(EngineError::TooFewSamples {
            analysis: "predicted linear calibration",
            got: n,
            needed: 3 + n_poly + 1,
        });
    }
    if !noise.is_valid() {
        return Err(EngineError::InvalidArgument(
            "the noise model holds a negative or non-finite number".into(),
        ));
    }
    let phi_inverse = phi
        .try_inverse()
        .ok_or_else(|| EngineError::SingularTransfer("the expected Φ of the prediction".into()))?;
    let (t_first, t_last) = (design.t_s[0], design.t_s[n - 1]);
    let half_span_s = 0.5 * (t_last - t_first);
    if half_span_s <= 0.0 {
        return Err(EngineError::TooFewSamples {
            analysis: "predicted offset trend (the used samples span no time)",
            got: n,
            needed: 3 + n_poly + 1,
        });
    }
    let centre_s = 0.5 * (t_first + t_last);
    let raw: Vec<Vector3<f64>> = design
        .field_nt
        .iter()
        .map(|b| phi_inverse * (r_nom * b))
        .collect();
    let x = DMatrix::from_fn(n, 3 + n_poly, |i, j| {
        if j < 3 {
            raw[i][j]
        } else {
            ((design.t_s[i] - centre_s) / half_span_s).powi((j - 3) as i32)
        }
    });

    // The parts every raw axis shares: white and 1/f.
    let mut common = noise_gram(
        &x,
        &design.t_s,
        Process::White {
            variance: noise.white_ent * noise.white_ent,
        },
        None,
    );
    for (corner_hz, variance) in
        pink_lorentzians(noise.white_ent, noise.pink_corner_hz, design.step_s)
    {
        common += noise_gram(
            &x,
            &design.t_s,
            Process::FirstOrder {
                corner_hz,
                variance,
            },
            None,
        );
    }
    // The field-dependent part, per raw axis.
    let growth: Vec<f64> = design
        .field_nt
        .iter()
        .map(|b| noise.field_growth(b.norm()))
        .collect();
    let per_axis: Vec<DMatrix<f64>> = (0..3)
        .map(|axis| &common + noise_gram(&x, &design.t_s, noise.field_process(axis), Some(&growth)))
        .collect();
    // The drift is a coil field: every output axis sees one coil axis's worth of it.
    let absolute: Vec<f64> = design.t_s.iter().map(|t| design.start_s + t).collect();
    let drift = noise
        .drift
        .iter()
        .fold(DMatrix::zeros(3 + n_poly, 3 + n_poly), |sum, term| {
            sum + noise_gram(
                &x,
                &absolute,
                Process::Sinusoid {
                    frequency_hz: 1.0 / term.period_s,
                    variance: 0.5 * term.amplitude_nt * term.amplitude_nt,
                },
                None,
            )
        });

    let singular = || EngineError::IllConditioned {
        condition: f64::INFINITY,
    };
    let mut phi_row_covariance = [Matrix3::zeros(); 3];
    let mut trend_variance = Vector3::<f64>::zeros();
    let mean_tau_powers: Vec<f64> = (0..n_poly)
        .map(|k| x.column(3 + k).sum() / n as f64)
        .collect();
    for row in 0..3 {
        // Row `row` of the fit sees the raw noise through that row of Φ.
        let mut gram = drift.clone();
        for (axis, axis_gram) in per_axis.iter().enumerate() {
            gram += axis_gram * phi[(row, axis)].powi(2);
        }
        let covariance = least_squares_covariance(&x, &gram).ok_or_else(singular)?;
        phi_row_covariance[row] = covariance.fixed_view::<3, 3>(0, 0).into_owned();
        let trend = covariance.view((3, 3), (n_poly, n_poly));
        trend_variance[row] = (0..n_poly)
            .flat_map(|a| (0..n_poly).map(move |b| (a, b)))
            .map(|(a, b)| mean_tau_powers[a] * trend[(a, b)] * mean_tau_powers[b])
            .sum::<f64>();
    }
    // B^or = −Φ⁻¹ Σ d_k τ^k, the rows' trends independent.
    let b_or_mean_std_ent = Vector3::from_fn(|a, _| {
        (0..3)
            .map(|row| phi_inverse[(a, row)].powi(2) * trend_variance[row])
            .sum::<f64>()
            .sqrt()
    });
    // The mean B^or's drift loading: B^or = Σ_c (Φ⁻¹ R_nom)[a, c] Σ_k h_k drift_c(t_k), h the
    // weights of the trend's mean over the run, the same for every row.
    let b_or_drift = {
        let normal = x.tr_mul(&x);
        let solve = normal
            .cholesky()
            .ok_or_else(singular)?
            .solve(&x.transpose());
        let h: Vec<f64> = (0..n)
            .map(|k| {
                (0..n_poly)
                    .map(|j| mean_tau_powers[j] * solve[(3 + j, k)])
                    .sum()
            })
            .collect();
        let terms: Vec<(f64, f64)> = noise
            .drift
            .iter()
            .map(|term| {
                let omega = 2.0 * PI / term.period_s;
                h.iter().zip(&absolute).fold((0.0, 0.0), |(c, s), (w, t)| {
                    (c + w * (omega * t).cos(), s + w * (omega * t).sin())
                })
            })
            .collect();
        let coupling = phi_inverse * r_nom;
        DriftLoading {
            sums: [0, 1, 2].map(|a| {
                [0, 1, 2].map(|c| {
                    terms
                        .iter()
                        .map(|(cs, sn)| (coupling[(a, c)] * cs, coupling[(a, c)] * sn))
                        .collect()
                })
            }),
        }
    };
    let phi_std = Matrix3::from_fn(|r, c| phi_row_covariance[r][(c, c)].max(0.0).sqrt());
    let mut uncertainty = propagate_phi_uncertainty(phi, r_nom, &phi_row_covariance)?;
    let angles = super::decompose(phi, r_nom)?.rotation_angles_deg;
    let rotation_predicted = angles.min() >= MIN_PREDICTED_ROTATION_DEG;
    if !rotation_predicted {
        uncertainty.rotation_angles_deg = Vector3::repeat(f64::NAN);
    }
    Ok(LinearPrediction {
        phi_row_covariance,
        phi_std,
        uncertainty,
        rotation_predicted,
        b_or_mean_std_ent,
        b_or_drift,
        samples_used: n,
    })
}

/// The settled samples of an offset program as the design plans them.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetDesign {
    /// Time of every settled sample since the recording began \[s\].
    pub t_s: Vec<f64>,
    /// Its position id.
    pub position: Vec<i64>,
    /// Its visit: the index of the stretch of one position it belongs to.
    pub visit: Vec<usize>,
    /// Its time since its visit began \[s\].
    pub since_visit_s: Vec<f64>,
    /// Rotation from coil to sensor coordinates of each position, by id.
    pub coil_to_sensor: std::collections::BTreeMap<i64, Matrix3<f64>>,
    /// Start of the recording since the campaign's first day began \[s\].
    pub start_s: f64,
    /// The sample interval \[s\].
    pub step_s: f64,
}

/// The predicted statistical 1σ of an offset calculation.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetPrediction {
    /// 1σ of `B_off` \[enT\].
    pub offset_sem_ent: Vector3<f64>,
    /// 1σ of `B_res` \[enT\].
    pub residual_std_ent: Vector3<f64>,
    /// How `B_off` depends on the drift, for the covariance between runs.
    pub offset_drift: DriftLoading,
    /// Settled samples per position pair (normal + turned), per axis.
    pub samples_used: [usize; 3],
}

/// Predicts the statistical 1σ of the offsets and residual field of `design` with the
/// normal/turned `pairs` under `noise`: `B_off` and `B_res` are half the sum and half the
/// difference of two positions' means, so each is a weighted sum of samples, whose variance
/// takes the 1/f part, each visit's turn disturbance and the drift as the positions see it.
pub fn predict_offset(
    design: &OffsetDesign,
    pairs: &[super::OffsetPair; 3],
    noise: &NoiseModel,
) -> Result<OffsetPrediction, EngineError> {
    if !noise.is_valid() {
        return Err(EngineError::InvalidArgument(
            "the noise model holds a negative or non-finite number".into(),
        ));
    }
    let n = design.t_s.len();
    let absolute: Vec<f64> = design.t_s.iter().map(|t| design.start_s + t).collect();
    let visits = design.visit.iter().max().map_or(0, |v| v + 1);
    let mut offset = Vector3::zeros();
    let mut residual = Vector3::zeros();
    let mut samples_used = [0; 3];
    let mut offset_drift = DriftLoading::default();
    for (axis, pair) in pairs.iter().enumerate() {
        let count = |id: i64| design.position.iter().filter(|p| **p == id).count();
        let (n_normal, n_turned) = (count(pair.normal), count(pair.turned));
        if n_normal < 2 || n_turned < 2 {
            let missing = if n_normal < 2 {
                pair.normal
            } else {
                pair.turned
            };
            return Err(EngineError::PositionMissing {
                position: missing,
                axis: super::SensorAxis::ALL[axis],
                settle_s: 0.0,
            });
        }
        samples_used[axis] = n_normal + n_turned;
        for (turned_sign, out) in [(1.0, &mut offset), (-1.0, &mut residual)] {
            let w = DMatrix::from_fn(n, 1, |k, _| {
                let p = design.position[k];
                if p == pair.normal {
                    0.5 / n_normal as f64
                } else if p == pair.turned {
                    turned_sign * 0.5 / n_turned as f64
                } else {
                    0.0
                }
            });
            let mut variance = noise.zero_field_variance(&w, &design.t_s, design.step_s);
            // Each visit's disturbance: a decaying shape with a sign of its own.
            if noise.turn_disturbance_ent > 0.0 && noise.turn_disturbance_s > 0.0 {
                let mut per_visit = vec![0.0; visits];
                for k in 0..n {
                    per_visit[design.visit[k]] += w[(k, 0)]
                        * noise.turn_disturbance_ent
                        * (-design.since_visit_s[k] / noise.turn_disturbance_s).exp();
                }
                variance += per_visit.iter().map(|v| v * v).sum::<f64>();
            }
            // The drift of every coil axis, as each position turns it onto this axis.
            let mut loading = DriftLoading::default();
            for coil in 0..3 {
                loading.sums[axis][coil] = noise
                    .drift
                    .iter()
                    .map(|term| {
                        let omega = 2.0 * PI / term.period_s;
                        (0..n).fold((0.0, 0.0), |(c, s), k| {
                            let r = design
                                .coil_to_sensor
                                .get(&design.position[k])
                                .map_or(0.0, |r| r[(axis, coil)]);
                            let u = w[(k, 0)] * r;
                            (
                                c + u * (omega * absolute[k]).cos(),
                                s + u * (omega * absolute[k]).sin(),
                            )
                        })
                    })
                    .collect();
            }
            variance += loading.covariance(&loading, axis, &noise.drift);
            if turned_sign > 0.0 {
                for coil in 0..3 {
                    offset_drift.sums[axis][coil] = std::mem::take(&mut loading.sums[axis][coil]);
                }
            }
            out[axis] = variance.max(0.0).sqrt();
        }
    }
    Ok(OffsetPrediction {
        offset_sem_ent: offset,
        residual_std_ent: residual,
        offset_drift,
        samples_used,
    })
}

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
    /// 1σ of each axis's `f_s` (the mean over its segments) \[Hz\].
    pub fs_error_std_hz: [f64; 3],
    /// The expected spread of the segments' `f_s` about their mean, which `results.json`
    /// calls `fs_std_hz` \[Hz\].
    pub fs_std_hz: [f64; 3],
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
    /// The corner the design's amplitudes give \[Hz\], where they cross −3 dB.
    pub f3db_expected_hz: Option<[f64; 3]>,
    /// 1σ of the corner per axis \[Hz\], where it is found.
    pub f3db_std_hz: Option<[f64; 3]>,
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
/// will exclude (the design's limits, or an amplitude under
/// [`super::frequency::MIN_AMPLITUDE_SNR`] times the noise) are left out of `f_s` and the
/// corner, as the analysis leaves them.
pub fn predict_frequency(
    segments: &[FrequencySegmentDesign],
    rate_hz: f64,
    corner: super::frequency::CornerMethod,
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
    let mut fs_error_std_hz = [0.0; 3];
    let mut fs_std_hz = [0.0; 3];
    let mut segments_used = [0; 3];
    // Per segment and axis; `None` where the analysis fits no frequency to the segment
    // (its amplitude then follows the rate the other segments give, at a fixed frequency) or
    // the samples do not determine the amplitude.
    let amplitude_noise_variance: Vec<Option<[f64; 3]>> = segments
        .iter()
        .map(|s| {
            if super::limits::segment_limit(s.freq_hz, rate_hz, s.samples).is_some() {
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
            if super::limits::segment_limit(s.freq_hz, rate_hz, s.samples).is_some() {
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
                || amplitude * amplitude
                    < super::frequency::MIN_AMPLITUDE_SNR.powi(2) * scatter_variance
            {
                continue;
            }
            used.push((s, mu, 2.0 * noise_variance / (amplitude * amplitude)));
            used_by_axis[axis].push(index);
        }
        let n_used = used.len();
        segments_used[axis] = n_used;
        if n_used == 0 {
            return Err(EngineError::InvalidArgument(format!(
                "no segment will give the sampling frequency on axis {}",
                ['x', 'y', 'z'][axis]
            )));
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
        fs_error_std_hz[axis] = variance_of_mean.max(0.0).sqrt();
        fs_std_hz[axis] = if n_used > 1 {
            ((sum_of_variances - nf * variance_of_mean) / (nf - 1.0))
                .max(0.0)
                .sqrt()
        } else {
            0.0
        };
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
fn amplitude_noise_variance_of(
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
fn predict_response(
    segments: &[FrequencySegmentDesign],
    amplitude_variance: &[Option<[f64; 3]>],
    used_by_axis: &[Vec<usize>; 3],
    rate_hz: f64,
    corner: super::frequency::CornerMethod,
) -> Option<(Vec<Option<[f64; 3]>>, Option<[f64; 3]>, Option<[f64; 3]>)> {
    use super::frequency::{CornerMethod, boxcar_corner, crossing};
    let mut by_frequency: Vec<usize> = (0..segments.len()).collect();
    by_frequency.sort_by(|a, b| segments[*a].freq_hz.total_cmp(&segments[*b].freq_hz));
    let plateau_set: Vec<usize> = by_frequency.iter().copied().take(3).collect();
    if plateau_set.is_empty() {
        return None;
    }
    let third = 1.0 / plateau_set.len() as f64;
    let mut response_std = vec![Some([0.0; 3]); segments.len()];
    let mut f3db = [0.0; 3];
    let mut f3db_std = Some([0.0; 3]);
    let mut corner_found = true;
    for axis in 0..3 {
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
        f3db[axis] = expected;
        f3db_std = match (f3db_std, response_variance(&derivative)) {
            (Some(mut std), Some(v)) => {
                std[axis] = v.sqrt();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The full covariance matrix of `process` at `times_s`, for checking the recursions.
    fn dense(times_s: &[f64], process: Process, scale: &[f64]) -> DMatrix<f64> {
        let n = times_s.len();
        DMatrix::from_fn(n, n, |i, j| {
            let dt = times_s[i] - times_s[j];
            let c = match process {
                Process::White { variance } => {
                    if i == j {
                        variance
                    } else {
                        0.0
                    }
                }
                Process::FirstOrder {
                    corner_hz,
                    variance,
                } => variance * (-2.0 * PI * corner_hz * dt.abs()).exp(),
                Process::Sinusoid {
                    frequency_hz,
                    variance,
                } => variance * (2.0 * PI * frequency_hz * dt).cos(),
            };
            c * scale[i] * scale[j]
        })
    }

    #[test]
    fn the_recursions_give_the_dense_products() {
        // Irregular times with a gap, three columns, a scale per sample.
        let times: Vec<f64> = (0..60)
            .map(|i| i as f64 * 0.1 + if i >= 30 { 2.5 } else { 0.0 })
            .collect();
        let x = DMatrix::from_fn(60, 3, |i, j| ((i * (j + 2)) as f64 * 0.37).sin() + j as f64);
        let scale: Vec<f64> = (0..60).map(|i| 1.0 + 0.01 * i as f64).collect();
        for process in [
            Process::White { variance: 0.7 },
            Process::FirstOrder {
                corner_hz: 0.3,
                variance: 1.3,
            },
            Process::Sinusoid {
                frequency_hz: 0.05,
                variance: 2.0,
            },
        ] {
            let fast = noise_gram(&x, &times, process, Some(&scale));
            let slow = x.transpose() * dense(&times, process, &scale) * &x;
            assert!(
                (&fast - &slow).amax() < 1e-10 * slow.amax(),
                "{process:?}: {fast} vs {slow}"
            );
        }
    }

    #[test]
    fn a_straight_line_through_two_temperatures_has_the_textbook_slope_error() {
        // Two inputs at 0 and 40 °C, each of 1σ 2: slope 1σ = 2√2 / 40, intercept 1σ = 2.
        let c = predict_polynomial(&[0.0, 40.0], &DMatrix::from_diagonal_element(2, 2, 4.0), 1)
            .unwrap();
        assert!((c[(0, 0)].sqrt() - 2.0).abs() < 1e-12, "{c}");
        assert!(
            (c[(1, 1)].sqrt() - 2.0 * 2f64.sqrt() / 40.0).abs() < 1e-12,
            "{c}"
        );
    }

    /// A field that steps independently of the time has no inflation; one that rises through
    /// the run like the trend has a large one.
    #[test]
    fn a_field_that_follows_the_trend_is_inflated() {
        let design = |field: &dyn Fn(usize) -> [f64; 3]| LinearDesign {
            t_s: (0..600).map(|k| k as f64).collect(),
            field_nt: (0..600).map(|k| Vector3::from(field(k))).collect(),
            start_s: 0.0,
            step_s: 1.0,
        };
        // ±1000 nT on each axis in turn, the signs alternating every 10 s: balanced in time.
        let sign = |k: usize| if (k / 10) % 2 == 0 { 1000.0 } else { -1000.0 };
        let balanced = design(&|k| {
            let mut f = [0.0; 3];
            f[k / 200] = sign(k);
            f
        });
        let inflation = field_inflation(&balanced, 1).unwrap();
        assert!(
            inflation.iter().all(|v| (1.0..1.05).contains(v)),
            "{inflation:?}"
        );
        // X rises with the time (with a little of its own to step about), Y and Z balanced.
        let ramp = design(&|k| [10.0 * (k + k % 7) as f64, sign(k), sign(k + 5)]);
        let inflation = field_inflation(&ramp, 1).unwrap();
        assert!(inflation[0] > 1e3, "{inflation:?}");
        assert!(inflation[1] < 1.1 && inflation[2] < 1.1, "{inflation:?}");
    }

    /// White noise alone: an amplitude fitted over N samples has the textbook 1σ
    /// `σ √(2/N)`, whatever the phase, and the run's own Φ adds in quadrature.
    #[test]
    fn white_noise_gives_an_amplitude_the_textbook_error() {
        let mut noise = NoiseModel::none();
        noise.white_ent = 0.1;
        let segment = |freq_hz: f64, first_sample: usize, phase: f64| FrequencySegmentDesign {
            freq_hz,
            first_sample,
            samples: 2000,
            amplitude_ent: [100.0, 50.0, 20.0],
            field_peak_nt: 100.0,
            output_phase_rad: phase,
            field_phase_rad: phase,
            amplitude_run_std_ent: [0.0, 0.0, 0.003],
        };
        let design = [segment(1.0, 0, 0.3), segment(2.0, 2000, 1.9)];
        let p = predict_frequency(
            &design,
            100.0,
            super::super::frequency::CornerMethod::Crossing,
            &noise,
        )
        .unwrap();
        let textbook = 0.1 * (2.0f64 / 2000.0).sqrt();
        for k in 0..2 {
            let noise_std = p.amplitude_noise_std_ent[k].unwrap();
            assert!(
                noise_std.iter().all(|v| (v / textbook - 1.0).abs() < 1e-9),
                "{noise_std:?}"
            );
            let with_run = p.amplitude_std_ent[k].unwrap();
            assert!(
                (with_run[2] - textbook.hypot(0.003)).abs() < 1e-12,
                "{with_run:?}"
            );
        }
    }

    #[test]
    fn white_noise_gives_the_textbook_covariance() {
        // A mean of 100 samples of white noise of variance 4: 1σ = 2/√100.
        let x = DMatrix::from_element(100, 1, 1.0);
        let times: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let gram = noise_gram(&x, &times, Process::White { variance: 4.0 }, None);
        let covariance = least_squares_covariance(&x, &gram).unwrap();
        assert!((covariance[(0, 0)].sqrt() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_1_over_f_terms_hold_the_density_they_stand_for() {
        // Σ variance_j over the terms is ∫ S_w f_c / f df from the lowest corner to Nyquist,
        // to within the half-spacing at either end: S_w f_c ln(f_N / 10⁻⁴).
        let (white, corner, step) = (0.003, 14.0, 0.1);
        let total: f64 = pink_lorentzians(white, corner, step)
            .iter()
            .map(|(_, v)| v)
            .sum();
        let nyquist = 0.5 / step;
        let expected = white * white / nyquist * corner * (nyquist / PINK_LOWEST_HZ).ln();
        assert!((total / expected - 1.0).abs() < 1e-12, "{total} {expected}");
    }
}
