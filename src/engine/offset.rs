//! Sensor offsets and the coil system's residual field from normal/turned position pairs
//! (sections 2.2.2 and 7.4.2 of the report).
//!
//! In the normal position a sensor axis sees `B_off + B_res`, in the turned one (the same coil
//! axis with the opposite sign) `B_off − B_res`, so `B_off = (B_normal + B_turned)/2` and
//! `B_res = (B_normal − B_turned)/2`. The residual field is in the sensor coordinates of the
//! normal position, not in coil coordinates.
//!
//! A mounting that is not a signed axis permutation (a bracket tilted by a few degrees) turns
//! no axis exactly onto its opposite: the pair would leak the tilt's share of the residual
//! field into the offset. There every visited position's mean is one equation of
//! `B_p = B_off + R_p B_res^c` (`R_p` the position's nominal rotation, `B_res^c` the residual
//! field in coil coordinates), solved by weighted least squares over all of them.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::collections::BTreeMap;

use super::EngineError;
use super::frame::SensorAxis;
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
    /// How the offsets were solved: from the pairs, or by least squares over every visited
    /// position where the positions' rotations turn no axis exactly onto its opposite.
    pub method: OffsetMethod,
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
const EXACT_FLIP: f64 = 1e-9;

/// Smallest cosine between an axis's direction in the normal position and its opposite in the
/// turned one for the two to be a pair at all (within 25°).
const NEAR_FLIP_COSINE: f64 = 0.9;

/// The row of `r` for `axis` as the report writes a mapping line: `X_m = -Z_c`, or the direction
/// cosines where it is not a coil axis.
fn row_text(r: &Matrix3<f64>, axis: SensorAxis) -> String {
    let row = r.row(axis.index());
    let names = ["X_c", "Y_c", "Z_c"];
    if let Some(k) = (0..3).find(|&k| (row[k].abs() - 1.0).abs() < EXACT_FLIP) {
        let sign = if row[k] < 0.0 { "-" } else { "" };
        return format!("{axis} = {sign}{}", names[k]);
    }
    let terms: Vec<String> = (0..3)
        .filter(|&k| row[k].abs() > 1e-12)
        .map(|k| format!("{:+.4} {}", row[k], names[k]))
        .collect();
    format!("{axis} = {}", terms.join(" "))
}

/// Computes offsets and residual field from `samples`, with one normal/turned pair per sensor
/// axis (`pairs[0]` for x). `rotations` holds the positions' nominal rotations (coil → sensor);
/// where it knows both positions of a pair, the axis must flip between them (to within 25°).
/// Where every pair flips exactly (or `rotations` is empty) the report's pair formula gives the
/// offsets; otherwise the least squares over every visited position, which then needs every
/// visited position's rotation.
pub fn calibrate_offset(
    samples: &Samples,
    pairs: &[OffsetPair; 3],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
    options: &OffsetOptions,
) -> Result<OffsetCalibration, EngineError> {
    if !(options.settle_s.is_finite() && options.settle_s >= 0.0) {
        return Err(EngineError::InvalidArgument(format!(
            "settle time {} s must be a non-negative number of seconds",
            options.settle_s
        )));
    }
    let mut exact = true;
    for (axis, pair) in SensorAxis::ALL.iter().zip(pairs) {
        let (Some(normal), Some(turned)) =
            (rotations.get(&pair.normal), rotations.get(&pair.turned))
        else {
            continue;
        };
        let (n, t) = (normal.row(axis.index()), turned.row(axis.index()));
        if -n.dot(&t) < NEAR_FLIP_COSINE {
            return Err(EngineError::PairDoesNotFlip {
                axis: *axis,
                normal: pair.normal,
                normal_mapping: row_text(normal, *axis),
                turned: pair.turned,
                turned_mapping: row_text(turned, *axis),
            });
        }
        exact &= (n + t).amax() <= EXACT_FLIP;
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
    let method = if exact {
        OffsetMethod::Pairs
    } else {
        OffsetMethod::LeastSquares
    };
    for (axis, pair) in SensorAxis::ALL.iter().zip(pairs) {
        let (mean_n, std_n, n_n) = stats(pair.normal, *axis)?;
        let (mean_t, std_t, n_t) = stats(pair.turned, *axis)?;
        let i = axis.index();
        offset_ent[i] = 0.5 * (mean_n + mean_t);
        residual_ent[i] = 0.5 * (mean_n - mean_t);
        offset_std_ent[i] = 0.5 * (std_n * std_n + std_t * std_t).sqrt();
        offset_sem_ent[i] = 0.5 * (std_n * std_n / n_n as f64 + std_t * std_t / n_t as f64).sqrt();
    }
    if method == OffsetMethod::LeastSquares {
        let solved = least_squares(&per_position, pairs, rotations)?;
        offset_ent = solved.0;
        offset_sem_ent = solved.1;
        residual_ent = solved.2;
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
        method,
    })
}

/// `B_off` \[enT\], its 1σ and `B_res` in the sensor coordinates of each axis's normal position.
type Solved = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// `B_off`, its 1σ and `B_res` (in the sensor coordinates of each axis's normal position) by
/// weighted least squares of `B_p = B_off + R_p B_res^c` over every visited position `p`, each
/// axis's mean weighted by the inverse of its variance (`s²/n`).
fn least_squares(
    per_position: &BTreeMap<i64, Moments>,
    pairs: &[OffsetPair; 3],
    rotations: &BTreeMap<i64, Matrix3<f64>>,
) -> Result<Solved, EngineError> {
    let visited: Vec<(i64, &Moments)> = per_position
        .iter()
        .filter(|(_, m)| m.count() >= 2)
        .map(|(id, m)| (*id, m))
        .collect();
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for (id, m) in &visited {
        let r = rotations.get(id).ok_or_else(|| {
            EngineError::InvalidArgument(format!(
                "position {id} is visited but its rotation is unknown: a tilted mounting's offsets are solved over every visited position, each with its rotation"
            ))
        })?;
        let (mean, std) = (m.mean(), m.std());
        for axis in 0..3 {
            // A position's mean of an axis with no scatter (a quantised constant) is weighted
            // as if its scatter were one count in a million.
            let sem = (std[axis] / (m.count() as f64).sqrt()).max(1e-6);
            let mut row = [0.0; 6];
            row[axis] = 1.0;
            for k in 0..3 {
                row[3 + k] = r[(axis, k)];
            }
            rows.push(row.map(|v| v / sem));
            values.push(mean[axis] / sem);
        }
    }
    let a = DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j]);
    let b = DVector::from_vec(values);
    let svd = a.clone().svd(true, true);
    let largest = svd.singular_values.max();
    let smallest = svd.singular_values.min();
    if smallest.is_nan() || smallest <= 1e-9 * largest {
        return Err(EngineError::InvalidArgument(
            "the visited positions do not separate the offsets from the residual field: each sensor axis needs positions in which it sees the residual field along different directions (a normal and a turned position per axis)".into(),
        ));
    }
    let x = svd
        .solve(&b, 1e-12 * largest)
        .map_err(|e| EngineError::InvalidArgument(e.to_string()))?;
    let covariance = (a.transpose() * &a)
        .try_inverse()
        .ok_or_else(|| EngineError::InvalidArgument("singular offset design".into()))?;
    let offset = Vector3::new(x[0], x[1], x[2]);
    let sem = Vector3::from_fn(|i, _| covariance[(i, i)].max(0.0).sqrt());
    let residual_coil = Vector3::new(x[3], x[4], x[5]);
    let residual = Vector3::from_fn(|i, _| {
        rotations
            .get(&pairs[i].normal)
            .map_or(f64::NAN, |r| (r * residual_coil)[i])
    });
    Ok((offset, sem, residual))
}
