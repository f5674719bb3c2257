//! The residual field an offset result took for offset, from the run's own calibrations: each
//! visited position's axes from the linear calibration of the same sensor and range (in that
//! position where the campaign has one, else the one nearest in temperature), the residual
//! field from the offset result itself.

use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

use crate::plan::{Plan, PlannedKind, PlannedStep};
use crate::results::{LinearResult, OffsetResult, matrix3};

/// The leak \[enT\] of `offset` (see [`crate::engine::offset::residual_field_leak`]); `None`
/// where the campaign calibrates the step's sensor and range in no linear step, or a position's
/// axes or the residual field cannot be had.
pub(super) fn offset_leak(
    plan: &Plan,
    linear: &[LinearResult],
    offset: &OffsetResult,
) -> Option<[f64; 3]> {
    let step = plan.steps.iter().find(|s| s.id == offset.id)?;
    let PlannedKind::Offset {
        pairs, rotations, ..
    } = &step.kind
    else {
        return None;
    };
    let same_part = |other: &PlannedStep| {
        other.part.sensor == step.part.sensor && other.part.range == step.part.range
    };
    // Each linear calibration of the part: its position and its `Φ`, which takes the raw
    // output to the field in the position's nominal sensor frame, so `Φ⁻¹ R_p` is what the
    // raw output sees of a coil field in position `p`.
    let calibrated: Vec<(Option<i64>, f64, Matrix3<f64>)> = plan
        .steps
        .iter()
        .filter(|s| same_part(s))
        .filter_map(|s| {
            let PlannedKind::Linear { position, .. } = &s.kind else {
                return None;
            };
            let r = linear.iter().find(|r| r.id == s.id)?;
            Some((
                position.parse().ok(),
                r.mean_sensor_temperature_c,
                matrix3(&r.phi),
            ))
        })
        .collect();
    let nearest = |candidates: &mut dyn Iterator<Item = &(Option<i64>, f64, Matrix3<f64>)>| {
        candidates
            .min_by(|a, b| {
                let da = (a.1 - offset.mean_sensor_temperature_c).abs();
                let db = (b.1 - offset.mean_sensor_temperature_c).abs();
                da.total_cmp(&db)
            })
            .map(|c| c.2)
    };
    let mut seen = BTreeMap::new();
    for (id, r) in rotations {
        let m = nearest(&mut calibrated.iter().filter(|c| c.0 == Some(*id)))
            .or_else(|| nearest(&mut calibrated.iter()))?;
        seen.insert(*id, m.try_inverse()? * r);
    }
    let visited: Vec<i64> = offset.positions.iter().map(|p| p.position).collect();
    let means: Vec<(i64, Vector3<f64>)> = offset
        .positions
        .iter()
        .map(|p| (p.position, Vector3::from(p.mean_ent)))
        .collect();
    let residual = crate::engine::offset::residual_in_coil(rotations, &means)?;
    let leak =
        crate::engine::offset::residual_field_leak(pairs, rotations, &seen, &visited, &residual)
            .ok()?;
    Some([leak.x, leak.y, leak.z])
}
