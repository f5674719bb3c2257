//! The predicted 1σ of an offset step's B_off and B_res from its visits.

use super::{DriftLoading, NoiseModel};
use crate::engine::EngineError;
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::f64::consts::PI;

/// The settled samples of an offset program as the design plans them.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetDesign {
    /// Time of every settled sample since the recording began \[s\].
    pub t_s: Vec<f64>,
    /// Its position id.
    pub position: Vec<i64>,
    /// Its visit: the index of the stretch of one position it belongs to.
    pub visit: Vec<usize>,
    /// Its time since its visit began \[s\].
    pub since_visit_s: Vec<f64>,
    /// Rotation from coil to sensor coordinates of each position, by id.
    pub coil_to_sensor: std::collections::BTreeMap<i64, Matrix3<f64>>,
    /// Start of the recording since the campaign's first day began \[s\].
    pub start_s: f64,
    /// The sample interval \[s\].
    pub step_s: f64,
}

/// The predicted statistical 1σ of an offset calculation.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetPrediction {
    /// 1σ of `B_off` \[enT\].
    pub offset_sem_ent: Vector3<f64>,
    /// 1σ of `B_res` \[enT\].
    pub residual_std_ent: Vector3<f64>,
    /// How `B_off` depends on the drift, for the covariance between runs.
    pub offset_drift: DriftLoading,
    /// Settled samples per position pair (normal + turned), per axis.
    pub samples_used: [usize; 3],
}

/// Predicts the statistical 1σ of the offsets and residual field of `design` with the
/// normal/turned `pairs` under `noise`: `B_off` and `B_res` are half the sum and half the
/// difference of two positions' means, so each is a weighted sum of samples, whose variance
/// takes the 1/f part, each visit's turn disturbance and the drift as the positions see it.
pub fn predict_offset(
    design: &OffsetDesign,
    pairs: &[crate::engine::OffsetPair; 3],
    noise: &NoiseModel,
) -> Result<OffsetPrediction, EngineError> {
    if !noise.is_valid() {
        return Err(EngineError::InvalidArgument(
            "the noise model holds a negative or non-finite number".into(),
        ));
    }
    let n = design.t_s.len();
    let absolute: Vec<f64> = design.t_s.iter().map(|t| design.start_s + t).collect();
    let visits = design.visit.iter().max().map_or(0, |v| v + 1);
    let mut offset = Vector3::zeros();
    let mut residual = Vector3::zeros();
    let mut samples_used = [0; 3];
    let mut offset_drift = DriftLoading::default();
    for (axis, pair) in pairs.iter().enumerate() {
        let count = |id: i64| design.position.iter().filter(|p| **p == id).count();
        let (n_normal, n_turned) = (count(pair.normal), count(pair.turned));
        if n_normal < 2 || n_turned < 2 {
            let missing = if n_normal < 2 {
                pair.normal
            } else {
                pair.turned
            };
            return Err(EngineError::PositionMissing {
                position: missing,
                axis: crate::engine::SensorAxis::ALL[axis],
                settle_s: 0.0,
            });
        }
        samples_used[axis] = n_normal + n_turned;
        for (turned_sign, out) in [(1.0, &mut offset), (-1.0, &mut residual)] {
            let w = DMatrix::from_fn(n, 1, |k, _| {
                let p = design.position[k];
                if p == pair.normal {
                    0.5 / n_normal as f64
                } else if p == pair.turned {
                    turned_sign * 0.5 / n_turned as f64
                } else {
                    0.0
                }
            });
            let mut variance = noise.zero_field_variance(&w, &design.t_s, design.step_s);
            // Each visit's disturbance: a decaying shape with a sign of its own.
            if noise.turn_disturbance_ent > 0.0 && noise.turn_disturbance_s > 0.0 {
                let mut per_visit = vec![0.0; visits];
                for k in 0..n {
                    per_visit[design.visit[k]] += w[(k, 0)]
                        * noise.turn_disturbance_ent
                        * (-design.since_visit_s[k] / noise.turn_disturbance_s).exp();
                }
                variance += per_visit.iter().map(|v| v * v).sum::<f64>();
            }
            // The drift of every coil axis, as each position turns it onto this axis.
            let mut loading = DriftLoading::default();
            for coil in 0..3 {
                loading.sums[axis][coil] = noise
                    .drift
                    .iter()
                    .map(|term| {
                        let omega = 2.0 * PI / term.period_s;
                        (0..n).fold((0.0, 0.0), |(c, s), k| {
                            let r = design
                                .coil_to_sensor
                                .get(&design.position[k])
                                .map_or(0.0, |r| r[(axis, coil)]);
                            let u = w[(k, 0)] * r;
                            (
                                c + u * (omega * absolute[k]).cos(),
                                s + u * (omega * absolute[k]).sin(),
                            )
                        })
                    })
                    .collect();
            }
            variance += loading.covariance(&loading, axis, &noise.drift);
            if turned_sign > 0.0 {
                for coil in 0..3 {
                    offset_drift.sums[axis][coil] = std::mem::take(&mut loading.sums[axis][coil]);
                }
            }
            out[axis] = variance.max(0.0).sqrt();
        }
    }
    Ok(OffsetPrediction {
        offset_sem_ent: offset,
        residual_std_ent: residual,
        offset_drift,
        samples_used,
    })
}
