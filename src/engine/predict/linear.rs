//! The predicted 1σ of a linear step's Φ, σ, ξ, rotation angles and B^or from its design.

use super::{
    DriftLoading, NoiseModel, Process, least_squares_covariance, noise_gram, pink_lorentzians,
};
use crate::engine::EngineError;
use crate::engine::thermal::{LinearUncertainty, propagate_phi_uncertainty};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::f64::consts::PI;

/// The smallest rotation angle whose 1σ a first-order propagation gives \[deg\]: `arccos` has
/// no derivative at 0, so an angle near it has no Gaussian spread to predict.
pub const MIN_PREDICTED_ROTATION_DEG: f64 = 0.05;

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
    field_inflation_runs(std::slice::from_ref(design), trend_order)
}

/// [`field_inflation`] of one `Φ` fitted to several runs, each with a trend of its own: a run
/// that drives one axis only is judged with the others beside it.
pub fn field_inflation_runs(designs: &[LinearDesign], trend_order: usize) -> Option<[f64; 3]> {
    let n_poly = trend_order + 1;
    let n: usize = designs.iter().map(|d| d.t_s.len()).sum();
    let p = 3 + designs.len() * n_poly;
    if designs.is_empty() || n <= p {
        return None;
    }
    let mut x = DMatrix::zeros(n, p);
    let mut first_row = 0;
    for (r, design) in designs.iter().enumerate() {
        let (&t0, &t1) = design.t_s.first().zip(design.t_s.last())?;
        let half_span = (0.5 * (t1 - t0)).max(f64::MIN_POSITIVE);
        for (i, (t, b)) in design.t_s.iter().zip(&design.field_nt).enumerate() {
            for j in 0..3 {
                x[(first_row + i, j)] = b[j];
            }
            for k in 0..n_poly {
                x[(first_row + i, 3 + r * n_poly + k)] =
                    ((t - t0) / half_span - 1.0).powi(k as i32);
            }
        }
        first_row += design.t_s.len();
    }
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
    predict_linear_runs(std::slice::from_ref(design), phi, r_nom, trend_order, noise)
}

/// Predicts the statistical 1σ of one `Φ` fitted to several runs in one position, each with
/// an offset trend of `trend_order` of its own, as [`crate::engine::calibrate_linear_runs`]
/// fits them: the runs' white and 1/f noise independent, the coil's drift one field through
/// all of them. The mean `B^or` is that over every run, weighted by the samples each uses.
pub fn predict_linear_runs(
    designs: &[LinearDesign],
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    trend_order: usize,
    noise: &NoiseModel,
) -> Result<LinearPrediction, EngineError> {
    let n_poly = trend_order + 1;
    let n_trend = designs.len() * n_poly;
    let n: usize = designs.iter().map(|d| d.t_s.len()).sum();
    if designs.is_empty() || n < 3 + n_trend + 1 {
        return Err(EngineError::TooFewSamples {
            analysis: "predicted linear calibration",
            got: n,
            needed: 3 + n_trend + 1,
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
    // Each run's rows: its first row, its used samples, and its scaled time.
    let mut x = DMatrix::zeros(n, 3 + n_trend);
    let mut first_row = 0;
    let mut run_rows: Vec<(usize, usize)> = Vec::with_capacity(designs.len());
    for (r, design) in designs.iter().enumerate() {
        let n_run = design.t_s.len();
        if n_run == 0 || 0.5 * (design.t_s[n_run - 1] - design.t_s[0]) <= 0.0 {
            return Err(EngineError::TooFewSamples {
                analysis: "predicted offset trend (the used samples span no time)",
                got: n_run,
                needed: n_poly + 1,
            });
        }
        let (t_first, t_last) = (design.t_s[0], design.t_s[n_run - 1]);
        let half_span_s = 0.5 * (t_last - t_first);
        let centre_s = 0.5 * (t_first + t_last);
        for (i, (t, b)) in design.t_s.iter().zip(&design.field_nt).enumerate() {
            let raw = phi_inverse * (r_nom * b);
            let row = first_row + i;
            for j in 0..3 {
                x[(row, j)] = raw[j];
            }
            for k in 0..n_poly {
                x[(row, 3 + r * n_poly + k)] = ((t - centre_s) / half_span_s).powi(k as i32);
            }
        }
        run_rows.push((first_row, n_run));
        first_row += n_run;
    }
    // The gram of a process independent between runs: the sum of each run's own.
    let per_run = |process: &dyn Fn() -> Process, growth: Option<&[f64]>| {
        let mut sum: Option<DMatrix<f64>> = None;
        for (design, (first, rows)) in designs.iter().zip(&run_rows) {
            let block = x.rows(*first, *rows).into_owned();
            let scale = growth.map(|g| &g[*first..*first + *rows]);
            let gram = noise_gram(&block, &design.t_s, process(), scale);
            sum = Some(match sum {
                Some(s) => s + gram,
                None => gram,
            });
        }
        sum.expect("at least one run")
    };

    // The parts every raw axis shares: white and 1/f.
    let white_variance = noise.white_ent * noise.white_ent;
    let mut common = per_run(
        &|| Process::White {
            variance: white_variance,
        },
        None,
    );
    let step_s = designs[0].step_s;
    for (corner_hz, variance) in pink_lorentzians(noise.white_ent, noise.pink_corner_hz, step_s) {
        common += per_run(
            &|| Process::FirstOrder {
                corner_hz,
                variance,
            },
            None,
        );
    }
    // The field-dependent part, per raw axis.
    let growth: Vec<f64> = designs
        .iter()
        .flat_map(|d| &d.field_nt)
        .map(|b| noise.field_growth(b.norm()))
        .collect();
    let per_axis: Vec<DMatrix<f64>> = (0..3)
        .map(|axis| &common + per_run(&|| noise.field_process(axis), Some(&growth)))
        .collect();
    // The drift is a coil field: every output axis sees one coil axis's worth of it, through
    // every run on the campaign's clock.
    let absolute: Vec<f64> = designs
        .iter()
        .flat_map(|d| d.t_s.iter().map(|t| d.start_s + t))
        .collect();
    let drift = noise
        .drift
        .iter()
        .fold(DMatrix::zeros(3 + n_trend, 3 + n_trend), |sum, term| {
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
    // The mean B^or's weights on the trend coefficients: each run's mean of its τ powers, the
    // run weighted by its share of the samples (1 for a single run).
    let mean_tau_powers: Vec<f64> = run_rows
        .iter()
        .enumerate()
        .flat_map(|(r, &(first, rows))| {
            let x = &x;
            let share = if designs.len() == 1 {
                1.0
            } else {
                rows as f64 / n as f64
            };
            (0..n_poly).map(move |k| {
                share * (x.view((first, 3 + r * n_poly + k), (rows, 1)).sum() / rows as f64)
            })
        })
        .collect();
    for row in 0..3 {
        // Row `row` of the fit sees the raw noise through that row of Φ.
        let mut gram = drift.clone();
        for (axis, axis_gram) in per_axis.iter().enumerate() {
            gram += axis_gram * phi[(row, axis)].powi(2);
        }
        let covariance = least_squares_covariance(&x, &gram).ok_or_else(singular)?;
        phi_row_covariance[row] = covariance.fixed_view::<3, 3>(0, 0).into_owned();
        let trend = covariance.view((3, 3), (n_trend, n_trend));
        trend_variance[row] = (0..n_trend)
            .flat_map(|a| (0..n_trend).map(move |b| (a, b)))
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
                (0..n_trend)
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
    let angles = crate::engine::decompose(phi, r_nom)?.rotation_angles_deg;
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
