//! What the in-memory fits of one file and of several runs share: the used blocks of a file,
//! its applied field for the excitation check, its offset trend's time scale, and the pass
//! over its residuals.

use nalgebra::Matrix3;
use std::ops::Range;

use super::MAX_TREND_ORDER;
use super::blocks::{block_duration_s, scan_blocks};
use super::model::{LinearOptions, UsedBlock};
use super::solve::{Excitation, ResidualExtremes, Trend, fit_time_scale};
use crate::engine::EngineError;
use crate::engine::samples::{Samples, settled};

/// The blocks of constant field of one file, and the samples of each a fit uses (less the
/// settle time).
pub(super) struct SelectedBlocks {
    pub(super) used: Vec<UsedBlock>,
    pub(super) blocks: Vec<Range<usize>>,
    pub(super) n_used: usize,
}

/// The used blocks of `samples`, or why a fit cannot use them: too few samples, no block that
/// outlasts the settle time, fewer used samples than the trend order `needed`.
pub(super) fn select_blocks(
    samples: &Samples,
    options: &LinearOptions,
    needed: usize,
) -> Result<SelectedBlocks, EngineError> {
    samples.validate()?;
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
    Ok(SelectedBlocks {
        used,
        blocks,
        n_used,
    })
}

/// The applied field of every used sample, for the excitation check.
pub(super) fn push_excitation(samples: &Samples, used: &[UsedBlock], excitation: &mut Excitation) {
    for block in used {
        match block.constant_field {
            Some(f) => excitation.push_constant(&f, block.range.len()),
            None => samples.field_nt[block.range.clone()]
                .iter()
                .for_each(|f| excitation.push(f)),
        }
    }
}

/// The offset trend of one file: its time scale over the used samples and the mean of `τ^k`
/// over every sample of the file.
pub(super) fn run_trend(
    samples: &Samples,
    selected: &SelectedBlocks,
    needed: usize,
) -> Result<Trend, EngineError> {
    let used = &selected.used;
    let t_first = samples.t_s[used[0].range.start];
    let t_last = samples.t_s[used[used.len() - 1].range.end - 1];
    let time = fit_time_scale(t_first, t_last, selected.n_used, needed)?;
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
    Ok(Trend {
        time,
        mean_tau_powers: power_sums.map(|m| m / n),
        samples: samples.len(),
    })
}

/// The residuals `B^c − Φ (B^r − B^or(t))` of every used sample, into `extremes`.
pub(super) fn push_residuals(
    samples: &Samples,
    used: &[UsedBlock],
    r_nom: &Matrix3<f64>,
    extremes: &mut ResidualExtremes,
) {
    for block in used {
        let range = block.range.clone();
        let times = &samples.t_s[range.clone()];
        let raws = &samples.raw_ent[range.clone()];
        match block.constant_field {
            Some(field) => {
                let bc = r_nom * field;
                for (t, raw) in times.iter().zip(raws) {
                    extremes.push(&bc, *t, raw);
                }
            }
            None => {
                let fields = &samples.field_nt[range];
                for ((t, raw), field) in times.iter().zip(raws).zip(fields) {
                    extremes.push(&(r_nom * field), *t, raw);
                }
            }
        }
    }
}
