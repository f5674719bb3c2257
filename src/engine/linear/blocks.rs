//! Blocks of constant applied field: where each starts and ends, and how long the field
//! dwells.

use crate::engine::samples::Samples;
use std::ops::Range;

/// Blocks of constant applied field, as index ranges into the samples.
pub fn field_blocks(samples: &Samples, tolerance_nt: f64) -> Vec<Range<usize>> {
    scan_blocks(samples, tolerance_nt)
        .into_iter()
        .map(|b| b.range)
        .collect()
}

/// A block of constant field and whether every sample in it carries exactly the first
/// sample's field (the usual case: the facility records the set value of each step).
pub(super) struct FieldBlock {
    pub(super) range: Range<usize>,
    pub(super) exact: bool,
}

pub(super) fn scan_blocks(samples: &Samples, tolerance_nt: f64) -> Vec<FieldBlock> {
    let field = &samples.field_nt;
    let mut blocks = Vec::new();
    let mut start = 0;
    let mut exact = true;
    for i in 1..field.len() {
        if field[i] == field[start] {
            continue;
        }
        if (field[i] - field[start]).amax() <= tolerance_nt {
            exact = false;
            continue;
        }
        blocks.push(FieldBlock {
            range: start..i,
            exact,
        });
        start = i;
        exact = true;
    }
    if !field.is_empty() {
        blocks.push(FieldBlock {
            range: start..field.len(),
            exact,
        });
    }
    blocks
}

/// Duration of a block: from its first sample to the next block's first sample (the last
/// block: to its last sample plus one of its own sample periods).
pub(super) fn block_duration_s(samples: &Samples, block: &Range<usize>) -> f64 {
    let t = &samples.t_s;
    let end = match t.get(block.end) {
        Some(next) => *next,
        None if block.len() > 1 => {
            t[block.end - 1] + (t[block.end - 1] - t[block.start]) / (block.len() - 1) as f64
        }
        None => t[block.end - 1],
    };
    end - t[block.start]
}

/// Median duration of the blocks with a non-zero field.
pub(super) fn field_dwell_s(
    samples: &Samples,
    blocks: &[Range<usize>],
    tolerance_nt: f64,
) -> Option<f64> {
    let mut durations: Vec<f64> = blocks
        .iter()
        .filter(|b| samples.field_nt[b.start].amax() > tolerance_nt)
        .map(|b| block_duration_s(samples, b))
        .collect();
    median(&mut durations)
}

/// The median (the upper one of an even count); `None` for no values.
pub(super) fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}
