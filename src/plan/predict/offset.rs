//! An offset step's design (each position's visits) and its predicted 1σ.

use super::OffsetPredicted;
use super::runs::recording;
use crate::data::twin;
use crate::engine::predict::NoiseModel;
use crate::plan::Plan;
use nalgebra::Vector3;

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

pub(super) fn predict_offset_step(
    plan: &Plan,
    file: &str,
    pairs: &[crate::engine::OffsetPair; 3],
    options: &crate::engine::OffsetOptions,
    rate_hz: Option<f64>,
    noise: &NoiseModel,
) -> Result<OffsetPredicted, String> {
    let rate_hz = rate_hz.ok_or("the campaign declares no sample_rate in its instrument block")?;
    let recording = recording(plan, file)?;
    let design = offset_design(recording, rate_hz, options.settle_s);
    let p =
        crate::engine::predict::predict_offset(&design, pairs, noise).map_err(|e| e.to_string())?;
    let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
    Ok(OffsetPredicted {
        offset_sem_ent: v(&p.offset_sem_ent),
        residual_std_ent: v(&p.residual_std_ent),
        offset_drift: p.offset_drift,
        samples_used: p.samples_used,
        sensor_temperature_c: None,
    })
}
