//! An offset step's design (each position's visits) and its predicted 1σ.

use super::OffsetPredicted;
use super::runs::recording;
use crate::data::twin::{self, TwinTruth};
use crate::engine::predict::NoiseModel;
use crate::plan::Plan;
use nalgebra::{Matrix3, Vector3};
use std::collections::{BTreeMap, BTreeSet};

/// The settled samples of an offset `program` recorded at `rate_hz` from `start_s`: stretches
/// of one position, each less its first `settle_s`, as [`crate::engine::calibrate_offset`]
/// finds them.
pub fn offset_design(
    recording: &twin::Recording,
    rate_hz: f64,
    settle_s: f64,
) -> crate::engine::predict::OffsetDesign {
    let mut visits: Vec<(f64, f64, i64)> = Vec::new();
    let mut t = 0.0;
    for segment in recording.program.segments() {
        let end = t + segment.duration_s;
        let id = segment.position.unwrap_or(0);
        match visits.last_mut() {
            Some(last) if last.2 == id => last.1 = end,
            _ => visits.push((t, end, id)),
        }
        t = end;
    }
    let mut design = crate::engine::predict::OffsetDesign {
        t_s: Vec::new(),
        position: Vec::new(),
        visit: Vec::new(),
        since_visit_s: Vec::new(),
        coil_to_sensor: recording
            .positions
            .iter()
            .map(|(id, o)| (*id, o.coil_to_sensor))
            .collect(),
        start_s: recording.start_s,
        step_s: 1.0 / rate_hz,
    };
    let n = (t * rate_hz).floor() as usize;
    let mut visit = 0;
    let mut first_s: Option<f64> = None;
    for k in 0..n {
        let time = k as f64 / rate_hz;
        while visit + 1 < visits.len() && time >= visits[visit].1 {
            visit += 1;
            first_s = None;
        }
        let first = *first_s.get_or_insert(time);
        if time >= first + settle_s {
            design.t_s.push(time);
            design.position.push(visits[visit].2);
            design.visit.push(visit);
            design.since_visit_s.push(time - visits[visit].0);
        }
    }
    design
}

/// An offset step's predicted statistical 1σ, and where `truth` (the step's part's, at the
/// run's temperature) is known, the residual-field leak its sensor's axes give the offsets.
#[allow(clippy::too_many_arguments)]
pub(super) fn predict_offset_step(
    plan: &Plan,
    file: &str,
    pairs: &[crate::engine::OffsetPair; 3],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
    options: &crate::engine::OffsetOptions,
    rate_hz: Option<f64>,
    noise: &NoiseModel,
    truth: Option<(&TwinTruth, f64)>,
) -> Result<(OffsetPredicted, Option<[f64; 3]>), String> {
    let rate_hz = rate_hz.ok_or("the campaign declares no sample_rate in its instrument block")?;
    let recording = recording(plan, file)?;
    let design = offset_design(recording, rate_hz, options.settle_s);
    let p =
        crate::engine::predict::predict_offset(&design, pairs, noise).map_err(|e| e.to_string())?;
    let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
    let leak = truth.and_then(|(truth, t_c)| {
        let visited: BTreeSet<i64> = design.position.iter().copied().collect();
        predicted_leak(recording, rotations, pairs, &visited, truth, t_c)
    });
    Ok((
        OffsetPredicted {
            offset_sem_ent: v(&p.offset_sem_ent),
            residual_std_ent: v(&p.residual_std_ent),
            offset_drift: p.offset_drift,
            samples_used: p.samples_used,
            sensor_temperature_c: None,
        },
        leak,
    ))
}

/// The residual-field leak of the twin's sensor at `t_c`: its axes in each visited position
/// (`Φ` of the position's mounting truth) against the nominal `rotations` the offsets assume,
/// with the coil's residual field. `None` where a position's `Φ` is singular.
fn predicted_leak(
    recording: &twin::Recording,
    rotations: &BTreeMap<i64, Matrix3<f64>>,
    pairs: &[crate::engine::OffsetPair; 3],
    visited: &BTreeSet<i64>,
    truth: &TwinTruth,
    t_c: f64,
) -> Option<[f64; 3]> {
    let mut seen = BTreeMap::new();
    for (id, r) in rotations {
        let name = recording
            .positions
            .get(id)
            .and_then(|o| o.position.as_deref());
        let phi = truth.phi_at(t_c, name).ok()?;
        seen.insert(*id, phi.try_inverse()? * r);
    }
    let visited: Vec<i64> = visited.iter().copied().collect();
    let residual = Vector3::from(truth.coil.residual_nt);
    let leak =
        crate::engine::offset::residual_field_leak(pairs, rotations, &seen, &visited, &residual)
            .ok()?;
    Some([leak.x, leak.y, leak.z])
}
