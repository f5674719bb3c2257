//! The shape of an offset calculation: which positions pair for each axis, how the offsets
//! are solved, and the rows of the least squares over every visited position.

use nalgebra::Matrix3;
use std::collections::BTreeMap;

use crate::engine::EngineError;

/// The normal and the turned position of one sensor axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OffsetPair {
    /// Position in which the axis sees `+B_res`.
    pub normal: i64,
    /// Position in which the same axis sees `−B_res`.
    pub turned: i64,
}

/// How an offset calculation solved for `B_off` and `B_res`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OffsetMethod {
    /// `B_off = (B_normal + B_turned)/2` per axis (the report's).
    #[default]
    Pairs,
    /// Weighted least squares of `B_p = B_off + R_p B_res^c` over every visited position.
    LeastSquares,
}

/// How far from exactly opposite the rows of a pair's rotations may be and still be a pair
/// the report's formula takes: rounding, not a tilt.
pub(super) const EXACT_FLIP: f64 = 1e-9;

/// How the offsets of `pairs` are solved for positions of nominal `rotations` (coil → sensor):
/// by the report's pair formula where every pair's axis flips exactly (or a rotation is
/// unknown), else by least squares over every visited position.
pub fn offset_method(
    pairs: &[OffsetPair; 3],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
) -> OffsetMethod {
    let exact = pairs.iter().enumerate().all(|(axis, pair)| {
        match (rotations.get(&pair.normal), rotations.get(&pair.turned)) {
            (Some(n), Some(t)) => (n.row(axis) + t.row(axis)).amax() <= EXACT_FLIP,
            _ => true,
        }
    });
    if exact {
        OffsetMethod::Pairs
    } else {
        OffsetMethod::LeastSquares
    }
}

/// The rows of `B_p = B_off + R_p B_res^c` for the positions `ids`, three per position (one per
/// sensor axis), each over the unknowns `B_off` and `B_res^c`, unweighted.
pub(super) fn least_squares_design(
    ids: &[i64],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
) -> Result<Vec<[f64; 6]>, EngineError> {
    let mut rows = Vec::with_capacity(3 * ids.len());
    for id in ids {
        let r = rotations.get(id).ok_or_else(|| {
            EngineError::InvalidArgument(format!(
                "position {id} is visited but its rotation is unknown: a tilted mounting's offsets are solved over every visited position, each with its rotation"
            ))
        })?;
        for axis in 0..3 {
            let mut row = [0.0; 6];
            row[axis] = 1.0;
            for k in 0..3 {
                row[3 + k] = r[(axis, k)];
            }
            rows.push(row);
        }
    }
    Ok(rows)
}
