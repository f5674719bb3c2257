//! One `Φ` from several runs in one position, each with an offset trend of its own: three
//! single-axis runs, none of which determines `Φ` alone, form one calibration.
//!
//! Every run's blocks are factored as a single file's are ([`super::factor::block_qr`], in
//! the run's own time scale) and placed in the columns of the whole design
//! `[B^r, τ⁰ … τⁿ of run 1, …, τ⁰ … τⁿ of run F | B^c]`: `Φ` is shared, each trend is its
//! run's, and the stacked factors' `R` is that of the whole design, so the solve, the
//! covariance and the residuals are those of one least-squares problem.

use nalgebra::{DMatrix, Matrix3};

use super::blocks::field_dwell_s;
use super::factor::{FactorStack, block_qr};
use super::model::{LinearCalibration, LinearOptions};
use super::passes::{push_excitation, push_residuals, run_trend, select_blocks};
use super::solve::{Excitation, Gathered, RunTrend, StatsAccumulator, Trend, check_options, solve};
use crate::engine::EngineError;
use crate::engine::limits::linear_min_samples;
use crate::engine::samples::Samples;

/// A calibration over several runs: `Φ` and everything derived from it (its `B^or` fields
/// those of the first run, its mean `B^or` over all runs weighted by their samples), and each
/// run's own trend.
#[derive(Debug, Clone, PartialEq)]
pub struct RunsCalibration {
    /// The shared fit.
    pub calibration: LinearCalibration,
    /// Each run's offset trend, in the order given.
    pub runs: Vec<RunTrend>,
}

/// Fits one `Φ` to `runs` taken in one position of nominal rotation `r_nom`, each with an
/// offset trend of `options.trend_order` of its own (each in its file's time). A run that
/// leaves a coil axis without field is fine where the others drive it; the runs together
/// must excite all three.
pub fn calibrate_linear_runs(
    runs: &[&Samples],
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<RunsCalibration, EngineError> {
    check_options(options)?;
    if runs.is_empty() {
        return Err(EngineError::InvalidArgument(
            "a calibration over runs needs at least one run".into(),
        ));
    }
    let n_poly = options.trend_order + 1;
    let needed = linear_min_samples(options.trend_order);
    let selected = runs
        .iter()
        .map(|s| select_blocks(s, options, needed))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &selected[0].used[0];
    let mut excitation = Excitation::new(runs[0].field_nt[first.range.start]);
    for (samples, s) in runs.iter().zip(&selected) {
        push_excitation(samples, &s.used, &mut excitation);
    }
    excitation.check()?;

    let groups = runs.len();
    let n_cols = 3 + groups * n_poly + 3;
    let mut stack = FactorStack::new(n_cols, None);
    let mut raw_std = StatsAccumulator::default();
    let mut trends: Vec<Trend> = Vec::with_capacity(groups);
    for (g, (samples, s)) in runs.iter().zip(&selected).enumerate() {
        let trend = run_trend(samples, s, needed)?;
        let (r, block_std) = block_qr(samples, r_nom, &s.used, &trend.time, n_poly);
        block_std.iter().for_each(|b| raw_std.push(b));
        // The run's factor in the whole design's columns: B^r, its own trend, B^c.
        let mut z = DMatrix::zeros(r.nrows(), n_cols);
        z.columns_mut(0, 3).copy_from(&r.columns(0, 3));
        z.columns_mut(3 + g * n_poly, n_poly)
            .copy_from(&r.columns(3, n_poly));
        z.columns_mut(n_cols - 3, 3)
            .copy_from(&r.columns(3 + n_poly, 3));
        stack.push(&z);
        trends.push(trend);
    }
    let n_used = selected.iter().map(|s| s.n_used).sum();
    let all_samples: usize = runs.iter().map(|s| s.len()).sum();
    let temperature_sum: f64 = runs.iter().flat_map(|s| s.t_sensor_c.iter()).sum::<f64>();
    let gathered = Gathered {
        r: stack.finish(),
        trends,
        n_used,
        blocks_used: selected.iter().map(|s| s.used.len()).sum(),
        raw_std_ent: raw_std.stats(),
        dwell_s: field_dwell_s(runs[0], &selected[0].blocks, options.step_tolerance_nt),
        mean_sensor_temperature_c: temperature_sum / all_samples as f64,
    };
    let mut fitted = solve(gathered, r_nom, options)?;
    // Each run's residuals against its own trend.
    for (g, (samples, s)) in runs.iter().zip(&selected).enumerate() {
        let mut extremes = fitted.extremes_of(g);
        push_residuals(samples, &s.used, r_nom, &mut extremes);
        if g == 0 {
            fitted.extremes = extremes;
        } else {
            fitted.extremes.merge(&extremes);
        }
    }
    let runs = fitted.trends.clone();
    Ok(RunsCalibration {
        calibration: fitted.complete()?,
        runs,
    })
}
