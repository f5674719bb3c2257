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

mod leak;
mod model;
pub use leak::{residual_field_leak, residual_in_coil};
use model::{EXACT_FLIP, least_squares_design};
pub use model::{OffsetMethod, OffsetPair, offset_method};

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
    let method = offset_method(pairs, rotations);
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
    let ids: Vec<i64> = visited.iter().map(|(id, _)| *id).collect();
    let mut rows = least_squares_design(&ids, rotations)?;
    let mut values = Vec::new();
    for (k, (_, m)) in visited.iter().enumerate() {
        let (mean, std) = (m.mean(), m.std());
        for axis in 0..3 {
            // A position's mean of an axis with no scatter (a quantised constant) is weighted
            // as if its scatter were one count in a million.
            let sem = (std[axis] / (m.count() as f64).sqrt()).max(1e-6);
            let row = &mut rows[3 * k + axis];
            *row = row.map(|v| v / sem);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Nominal (identity), turned 180° about Z (x and y flip), tipped 180° about Y (x and z).
    fn rotations() -> BTreeMap<i64, Matrix3<f64>> {
        BTreeMap::from([
            (1, Matrix3::identity()),
            (2, Matrix3::from_diagonal(&Vector3::new(-1.0, -1.0, 1.0))),
            (3, Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0))),
        ])
    }

    fn pairs() -> [OffsetPair; 3] {
        [
            OffsetPair {
                normal: 1,
                turned: 2,
            },
            OffsetPair {
                normal: 1,
                turned: 2,
            },
            OffsetPair {
                normal: 1,
                turned: 3,
            },
        ]
    }

    /// Noiseless means of a sensor of intrinsic matrix `m` (`raw = B_off + m⁻¹ R_p b`) in
    /// each of `rotations`, as samples an offset calculation reads.
    fn samples(
        m: &Matrix3<f64>,
        offset: Vector3<f64>,
        b: Vector3<f64>,
        rotations: &BTreeMap<i64, Matrix3<f64>>,
    ) -> Samples {
        let mut s = Samples {
            position: Some(Vec::new()),
            ..Samples::default()
        };
        let inverse = m.try_inverse().unwrap();
        for (k, (id, r)) in rotations.iter().enumerate() {
            for j in 0..40 {
                s.t_s.push((k * 40 + j) as f64);
                // A small alternating scatter keeps every axis's standard deviation finite.
                let wiggle = if j % 2 == 0 { 1e-6 } else { -1e-6 };
                s.raw_ent
                    .push(offset + inverse * (r * b) + Vector3::repeat(wiggle));
                s.field_nt.push(Vector3::zeros());
                s.t_sensor_c.push(20.0);
                s.t_coil_c.push(20.0);
                s.position.as_mut().unwrap().push(*id);
            }
        }
        s
    }

    #[test]
    fn the_leak_is_the_error_the_pair_formula_makes_with_tilted_axes() {
        // A sensor whose axes are turned 0.5° about Y and 0.3° about Z against its bracket,
        // with sensitivities off 1: the pair formula takes part of the residual field for offset.
        let tilt =
            nalgebra::Rotation3::from_euler_angles(0.0, 0.5f64.to_radians(), 0.3f64.to_radians());
        let m = tilt.matrix() * Matrix3::from_diagonal(&Vector3::new(0.99, 1.01, 1.002));
        let (offset, b) = (Vector3::new(-4.2, 2.9, 7.5), Vector3::new(1.2, -1.6, 0.7));
        let rotations = rotations();
        let options = OffsetOptions { settle_s: 0.0 };
        let fit = calibrate_offset(
            &samples(&m, offset, b, &rotations),
            &pairs(),
            &rotations,
            &options,
        )
        .unwrap();
        assert_eq!(fit.method, OffsetMethod::Pairs);
        let error = fit.offset_ent - offset;
        assert!(error.amax() > 1e-3, "the tilt leaks: {error}");
        let inverse = m.try_inverse().unwrap();
        let seen: BTreeMap<i64, Matrix3<f64>> =
            rotations.iter().map(|(id, r)| (*id, inverse * r)).collect();
        let leak = residual_field_leak(&pairs(), &rotations, &seen, &[1, 2, 3], &b).unwrap();
        // The means are noiseless: the leak is the error, to rounding.
        assert!(
            (leak - error).amax() < 1e-9,
            "leak {leak} against error {error}"
        );
        // The residual field back in coil coordinates from the positions' means, to the first
        // order of the tilt (the means hold the sensor's view of it).
        let means: Vec<(i64, Vector3<f64>)> = fit
            .positions
            .iter()
            .map(|p| (p.position, p.mean_ent))
            .collect();
        let back = residual_in_coil(&rotations, &means).unwrap();
        assert!((back - b).amax() < 0.03, "{back} against {b}");
    }

    #[test]
    fn an_ideal_sensor_leaks_nothing_and_a_tilted_mounting_solves_by_least_squares() {
        let rotations = rotations();
        let seen = rotations.clone();
        let b = Vector3::new(1.2, -1.6, 0.7);
        let leak = residual_field_leak(&pairs(), &rotations, &seen, &[1, 2, 3], &b).unwrap();
        assert_eq!(leak, Vector3::zeros());
        // A bracket tilted 2° about Y: no pair flips exactly, and the least squares's error
        // from a tilted sensor is its leak.
        let bracket = *nalgebra::Rotation3::from_euler_angles(0.0, 2f64.to_radians(), 0.0).matrix();
        let tilted: BTreeMap<i64, Matrix3<f64>> =
            rotations.iter().map(|(id, r)| (*id, bracket * r)).collect();
        assert_eq!(offset_method(&pairs(), &tilted), OffsetMethod::LeastSquares);
        let m = *nalgebra::Rotation3::from_euler_angles(0.004, 0.0, 0.006).matrix();
        let offset = Vector3::new(-1.2, 0.9, 9.0);
        let options = OffsetOptions { settle_s: 0.0 };
        let fit = calibrate_offset(
            &samples(&m, offset, b, &tilted),
            &pairs(),
            &tilted,
            &options,
        )
        .unwrap();
        let inverse = m.try_inverse().unwrap();
        let seen: BTreeMap<i64, Matrix3<f64>> =
            tilted.iter().map(|(id, r)| (*id, inverse * r)).collect();
        let leak = residual_field_leak(&pairs(), &tilted, &seen, &[1, 2, 3], &b).unwrap();
        let error = fit.offset_ent - offset;
        assert!(error.amax() > 1e-3, "the tilt leaks: {error}");
        assert!(
            (leak - error).amax() < 1e-6,
            "leak {leak} against error {error}"
        );
    }
}
