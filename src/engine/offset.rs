//! Sensor offsets and the coil system's residual field from normal/turned position pairs
//! (sections 2.2.2 and 7.4.2 of the report).
//!
//! In the normal position a sensor axis sees `B_off + B_res`, in the turned one (the same coil
//! axis with the opposite sign) `B_off − B_res`, so `B_off = (B_normal + B_turned)/2` and
//! `B_res = (B_normal − B_turned)/2`. The residual field is in the sensor coordinates of the
//! normal position, not in coil coordinates.

use nalgebra::Vector3;
use std::collections::BTreeMap;

use super::EngineError;
use super::frame::{AxisMapping, SensorAxis};
use super::samples::{Moments, Samples, mean, runs, settled};

/// The normal and the turned position of one sensor axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OffsetPair {
    /// Position in which the axis sees `+B_res`.
    pub normal: i64,
    /// Position in which the same axis sees `−B_res`.
    pub turned: i64,
}

/// Settings of an offset calculation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetOptions {
    /// Seconds dropped after every change of position: the box is turned by hand and the
    /// sensor needs a moment to come to rest.
    pub settle_s: f64,
}

impl Default for OffsetOptions {
    fn default() -> Self {
        OffsetOptions {
            settle_s: super::limits::OFFSET_SETTLE_S,
        }
    }
}

/// Statistics of the settled samples of one position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionMean {
    /// Position id.
    pub position: i64,
    /// Mean raw output \[enT\].
    pub mean_ent: Vector3<f64>,
    /// Sample standard deviation of the raw output \[enT\].
    pub std_ent: Vector3<f64>,
    /// Number of settled samples.
    pub samples: usize,
}

/// Offsets and residual field of one offset measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetCalibration {
    /// Sensor offset `B_off` per axis \[enT\].
    pub offset_ent: Vector3<f64>,
    /// Scatter of a single-sample offset estimate: `½ √(s_normal² + s_turned²)`, with `s` the
    /// sample standard deviation of the axis in each position \[enT\]. This is the report's
    /// "standard deviation"; it describes the data, not the accuracy of the mean.
    pub offset_std_ent: Vector3<f64>,
    /// Standard error of `B_off`: `½ √(s_normal²/n_normal + s_turned²/n_turned)` \[enT\],
    /// valid for uncorrelated noise.
    pub offset_sem_ent: Vector3<f64>,
    /// Residual field of the coil system `B_res`, in the sensor coordinates of the normal
    /// positions \[enT\].
    pub residual_ent: Vector3<f64>,
    /// The pairs used, for x, y, z.
    pub pairs: [OffsetPair; 3],
    /// Mean and scatter of every position visited, in id order.
    pub positions: Vec<PositionMean>,
    /// Mean sensor temperature over the file [°C].
    pub mean_sensor_temperature_c: f64,
}

/// Computes offsets and residual field from `samples`, with one normal/turned pair per sensor
/// axis (`pairs[0]` for x). Where `mappings` knows both positions of a pair, the axis must
/// flip between them.
pub fn calibrate_offset(
    samples: &Samples,
    pairs: &[OffsetPair; 3],
    mappings: &BTreeMap<i64, AxisMapping>,
    options: &OffsetOptions,
) -> Result<OffsetCalibration, EngineError> {
    if !(options.settle_s.is_finite() && options.settle_s >= 0.0) {
        return Err(EngineError::InvalidArgument(format!(
            "settle time {} s must be a non-negative number of seconds",
            options.settle_s
        )));
    }
    for (axis, pair) in SensorAxis::ALL.iter().zip(pairs) {
        if let (Some(normal), Some(turned)) =
            (mappings.get(&pair.normal), mappings.get(&pair.turned))
            && !normal.flips(turned, *axis)
        {
            return Err(EngineError::PairDoesNotFlip {
                axis: *axis,
                normal: pair.normal,
                normal_mapping: normal.to_string(),
                turned: pair.turned,
                turned_mapping: turned.to_string(),
            });
        }
    }
    samples.validate()?;
    if samples.len() < 2 {
        return Err(EngineError::TooFewSamples {
            analysis: "offset calculation",
            got: samples.len(),
            needed: 2,
        });
    }
    let position = samples.position.as_ref().ok_or(EngineError::NoPositions)?;

    let mut per_position: BTreeMap<i64, Moments> = BTreeMap::new();
    for run in runs(position, |a, b| a == b) {
        let id = position[run.start];
        let kept = settled(&samples.t_s, run, options.settle_s);
        let m = per_position.entry(id).or_default();
        samples.raw_ent[kept].iter().for_each(|v| m.push(v));
    }
    let stats = |id: i64, axis: SensorAxis| -> Result<(f64, f64, usize), EngineError> {
        match per_position.get(&id) {
            Some(m) if m.count() >= 2 => {
                Ok((m.mean()[axis.index()], m.std()[axis.index()], m.count()))
            }
            _ => Err(EngineError::PositionMissing {
                position: id,
                axis,
                settle_s: options.settle_s,
            }),
        }
    };

    let mut offset_ent = Vector3::zeros();
    let mut offset_std_ent = Vector3::zeros();
    let mut offset_sem_ent = Vector3::zeros();
    let mut residual_ent = Vector3::zeros();
    for (axis, pair) in SensorAxis::ALL.iter().zip(pairs) {
        let (mean_n, std_n, n_n) = stats(pair.normal, *axis)?;
        let (mean_t, std_t, n_t) = stats(pair.turned, *axis)?;
        let i = axis.index();
        offset_ent[i] = 0.5 * (mean_n + mean_t);
        residual_ent[i] = 0.5 * (mean_n - mean_t);
        offset_std_ent[i] = 0.5 * (std_n * std_n + std_t * std_t).sqrt();
        offset_sem_ent[i] = 0.5 * (std_n * std_n / n_n as f64 + std_t * std_t / n_t as f64).sqrt();
    }
    let positions = per_position
        .iter()
        .filter(|(_, m)| m.count() > 0)
        .map(|(id, m)| PositionMean {
            position: *id,
            mean_ent: m.mean(),
            std_ent: m.std(),
            samples: m.count(),
        })
        .collect();
    Ok(OffsetCalibration {
        offset_ent,
        offset_std_ent,
        offset_sem_ent,
        residual_ent,
        pairs: *pairs,
        positions,
        mean_sensor_temperature_c: mean(&samples.t_sensor_c),
    })
}
