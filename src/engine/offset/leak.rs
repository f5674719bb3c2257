//! The share of the coil's residual field that an offset calculation takes for offset.
//!
//! Both offset methods model a position's mean as `B_off + R_p B_res^c`, with `R_p` the
//! position's nominal rotation. A real sensor sees the coil field through its own axes,
//! `M_p⁻¹ R_p B_res^c` with `M_p` a linear calibration's `Φ` in that position (its rotation
//! against the bracket, its non-orthogonality and its sensitivities): an axis tilted by ε towards the axis a turn
//! leaves in place sees ε of that axis's residual field in both positions, and the pair keeps
//! it. MASCOT's normal/turned method has this error as much as any; it is what each
//! position adds beyond the model, carried through the method that solved the offsets.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::collections::BTreeMap;

use super::model::{OffsetMethod, OffsetPair, least_squares_design, offset_method};
use crate::engine::EngineError;

/// The residual field in coil coordinates \[nT\] from the `means` \[enT\] of the visited
/// positions, by the unweighted least squares of `B_p = B_off + R_p B_res^c`: a pair's normal
/// positions need not see every coil axis (MASCOT's z pair sees `Y_c` again), the positions
/// together do. `None` where they do not separate the residual field from the offsets.
pub fn residual_in_coil(
    rotations: &BTreeMap<i64, Matrix3<f64>>,
    means: &[(i64, Vector3<f64>)],
) -> Option<Vector3<f64>> {
    let ids: Vec<i64> = means.iter().map(|(id, _)| *id).collect();
    let design = least_squares_design(&ids, rotations).ok()?;
    let a = DMatrix::from_fn(design.len(), 6, |i, j| design[i][j]);
    let values = DVector::from_iterator(
        3 * means.len(),
        means.iter().flat_map(|(_, m)| [m.x, m.y, m.z]),
    );
    let svd = a.svd(true, true);
    if svd.singular_values.min() <= 1e-9 * svd.singular_values.max() {
        return None;
    }
    let x = svd.solve(&values, 1e-12).ok()?;
    Some(Vector3::new(x[3], x[4], x[5]))
}

/// The error of `B_off` \[enT\] that the residual field `residual_coil_nt` leaves through the
/// sensor's own axes: `seen` gives, per position, what the raw output sees of a coil field
/// (`M_p⁻¹ R_p`, from a linear calibration's `Φ`), `rotations` the nominal `R_p` the method
/// assumes, `visited` the positions the least squares took. The offsets as computed are high
/// by this much.
pub fn residual_field_leak(
    pairs: &[OffsetPair; 3],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
    seen: &BTreeMap<i64, Matrix3<f64>>,
    visited: &[i64],
    residual_coil_nt: &Vector3<f64>,
) -> Result<Vector3<f64>, EngineError> {
    let unknown = |id: i64| {
        EngineError::InvalidArgument(format!(
            "position {id} has no rotation or no calibrated axes to carry the residual field"
        ))
    };
    // What each position's mean holds beyond the method's model.
    let beyond = |id: i64| -> Result<Vector3<f64>, EngineError> {
        let (r, s) = (
            rotations.get(&id).ok_or_else(|| unknown(id))?,
            seen.get(&id).ok_or_else(|| unknown(id))?,
        );
        Ok((s - r) * residual_coil_nt)
    };
    match offset_method(pairs, rotations) {
        OffsetMethod::Pairs => {
            let mut leak = Vector3::zeros();
            for (axis, pair) in pairs.iter().enumerate() {
                leak[axis] = 0.5 * (beyond(pair.normal)?[axis] + beyond(pair.turned)?[axis]);
            }
            Ok(leak)
        }
        OffsetMethod::LeastSquares => {
            // The least squares over the same positions, equally weighted, of what each adds.
            let mut values = Vec::new();
            let mut ids = Vec::new();
            for id in visited {
                let b = beyond(*id)?;
                values.extend([b.x, b.y, b.z]);
                ids.push(*id);
            }
            let design = least_squares_design(&ids, rotations)?;
            let a = DMatrix::from_fn(design.len(), 6, |i, j| design[i][j]);
            let x = a
                .svd(true, true)
                .solve(&DVector::from_vec(values), 1e-12)
                .map_err(|e| EngineError::InvalidArgument(e.to_string()))?;
            Ok(Vector3::new(x[0], x[1], x[2]))
        }
    }
}
