//! Linear-axis calibration of one measurement: the fit of `Φ` and of the offset-plus-residual
//! trend `B^or(t)` such that `B^c ≈ Φ (B^r − B^or(t))` (sections 2.2.1 and 9 of the report).

use nalgebra::Matrix3;
use std::ops::Range;

mod factor;
mod stream;

pub use stream::{DEFAULT_PIECE_SAMPLES, DEFAULT_RETAINED_SAMPLES, LinearStream, ResidualStream};

use crate::engine::EngineError;
use crate::engine::samples::{Samples, mean, settled};
use factor::block_qr;

pub use crate::engine::limits::MAX_TREND_ORDER;
use crate::engine::limits::linear_min_samples;

mod blocks;
mod model;
mod solve;
pub use blocks::field_blocks;
use blocks::{block_duration_s, field_dwell_s, scan_blocks};
use model::UsedBlock;
pub use model::{
    LinearCalibration, LinearOptions, MAX_CONDITION_NUMBER, MAX_EXCITATION_CONDITION, ModelError,
    Stats3,
};
use solve::{Excitation, Gathered, StatsAccumulator, check_options, fit_time_scale, solve};

/// Fits `Φ` and `B^or(t)` to one measurement taken in a position with nominal rotation
/// `r_nom`, and decomposes `Φ`.
pub fn calibrate_linear(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, EngineError> {
    check_options(options)?;
    samples.validate()?;
    let n_poly = options.trend_order + 1;
    let needed = linear_min_samples(options.trend_order);
    if samples.len() < needed {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration",
            got: samples.len(),
            needed,
        });
    }

    let scanned = scan_blocks(samples, options.step_tolerance_nt);
    let used: Vec<UsedBlock> = scanned
        .iter()
        .map(|b| UsedBlock {
            range: settled(&samples.t_s, b.range.clone(), options.settle_s),
            constant_field: b.exact.then(|| samples.field_nt[b.range.start]),
        })
        .filter(|b| !b.range.is_empty())
        .collect();
    let blocks: Vec<Range<usize>> = scanned.into_iter().map(|b| b.range).collect();
    if used.is_empty() {
        let longest_s = blocks
            .iter()
            .map(|b| block_duration_s(samples, b))
            .fold(0.0, f64::max);
        return Err(EngineError::NoSettledBlock {
            settle_s: options.settle_s,
            longest_s,
        });
    }
    let n_used: usize = used.iter().map(|b| b.range.len()).sum();
    if n_used < needed {
        return Err(EngineError::TooFewSamples {
            analysis: "linear calibration after dropping the settle time",
            got: n_used,
            needed,
        });
    }

    let mut excitation = Excitation::new(samples.field_nt[used[0].range.start]);
    for block in &used {
        match block.constant_field {
            Some(f) => excitation.push_constant(&f, block.range.len()),
            None => samples.field_nt[block.range.clone()]
                .iter()
                .for_each(|f| excitation.push(f)),
        }
    }
    excitation.check()?;

    let t_first = samples.t_s[used[0].range.start];
    let t_last = samples.t_s[used[used.len() - 1].range.end - 1];
    let time = fit_time_scale(t_first, t_last, n_used, needed)?;
    let (r, block_std) = block_qr(samples, r_nom, &used, &time, n_poly);
    let mut raw_std = StatsAccumulator::default();
    block_std.iter().for_each(|s| raw_std.push(s));

    // Mean of τ^k over every sample of the file, k = 0 … 3 (all four are cheap).
    let power_sums = samples
        .t_s
        .iter()
        .fold([0.0; MAX_TREND_ORDER + 1], |acc, &t| {
            let tau = time.scaled(t);
            let tau2 = tau * tau;
            [
                acc[0] + 1.0,
                acc[1] + tau,
                acc[2] + tau2,
                acc[3] + tau2 * tau,
            ]
        });
    let n = samples.len() as f64;
    let gathered = Gathered {
        r,
        time,
        n_used,
        blocks_used: used.len(),
        raw_std_ent: raw_std.stats(),
        dwell_s: field_dwell_s(samples, &blocks, options.step_tolerance_nt),
        mean_tau_powers: power_sums.map(|m| m / n),
        mean_sensor_temperature_c: mean(&samples.t_sensor_c),
    };
    let mut fitted = solve(gathered, r_nom, options)?;

    // The extremes of the residuals B^c − Φ (B^r − B^or(t)) over the used samples.
    for block in &used {
        let range = block.range.clone();
        let times = &samples.t_s[range.clone()];
        let raws = &samples.raw_ent[range.clone()];
        match block.constant_field {
            Some(field) => {
                let bc = r_nom * field;
                for (t, raw) in times.iter().zip(raws) {
                    fitted.extremes.push(&bc, *t, raw);
                }
            }
            None => {
                let fields = &samples.field_nt[range];
                for ((t, raw), field) in times.iter().zip(raws).zip(fields) {
                    fitted.extremes.push(&(r_nom * field), *t, raw);
                }
            }
        }
    }
    fitted.complete()
}
