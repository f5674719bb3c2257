//! Bad input gets a clear error, never a panic, a NaN or a silently meaningless matrix.

mod common;

use common::*;
use fluxcamp::engine::*;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

fn lin_samples() -> Samples {
    simulate(
        &lin_program(24.0),
        &mascot_like_phi(),
        &Matrix3::identity(),
        |_| Vector3::zeros(),
        11,
    )
}

#[test]
fn too_few_samples_is_an_error() {
    let mut s = lin_samples();
    for column in [&mut s.t_s, &mut s.t_sensor_c, &mut s.t_coil_c] {
        column.truncate(5);
    }
    s.field_nt.truncate(5);
    s.raw_ent.truncate(5);
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(
        matches!(err, EngineError::TooFewSamples { got: 5, .. }),
        "{err}"
    );
}

#[test]
fn no_block_longer_than_the_settle_time_is_an_error() {
    let s = simulate(
        &lin_program(1.5),
        &mascot_like_phi(),
        &Matrix3::identity(),
        |_| Vector3::zeros(),
        1,
    );
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(matches!(err, EngineError::NoSettledBlock { .. }), "{err}");
    assert!(err.to_string().contains("lower the settle time"), "{err}");
}

#[test]
fn an_axis_never_excited_is_named() {
    let program: Vec<_> = lin_program(24.0)
        .into_iter()
        .filter(|(_, field)| field.z == 0.0)
        .collect();
    let s = simulate(
        &program,
        &mascot_like_phi(),
        &Matrix3::identity(),
        |_| Vector3::zeros(),
        2,
    );
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            EngineError::AxisNotExcited {
                axis: CoilAxis::Z,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("axis Z_c was never excited: Φ is undetermined"),
        "{err}"
    );
}

#[test]
fn a_singular_transfer_matrix_is_an_error() {
    let phi = Matrix3::new(1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0);
    let err = decompose(&phi, &Matrix3::identity()).unwrap_err();
    assert!(matches!(err, EngineError::SingularTransfer(_)), "{err}");
}

#[test]
fn a_sensor_with_two_identical_outputs_is_not_fitted() {
    // Z_m copies X_m: the raw columns are collinear and Φ would be garbage.
    let mut s = lin_samples();
    for v in s.raw_ent.iter_mut() {
        v.z = v.x;
    }
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(matches!(err, EngineError::IllConditioned { .. }), "{err}");
}

#[test]
fn non_finite_input_is_an_error() {
    let mut s = lin_samples();
    s.raw_ent[100].y = f64::NAN;
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(
        matches!(err, EngineError::NonFinite(ref what) if what.contains("raw")),
        "{err}"
    );
}

#[test]
fn non_increasing_time_is_an_error() {
    let mut s = lin_samples();
    s.t_s[50] = s.t_s[49];
    let err = calibrate_linear(&s, &Matrix3::identity(), &LinearOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .contains("time does not increase at sample 50"),
        "{err}"
    );
}

#[test]
fn an_unsupported_trend_order_is_an_error() {
    let options = LinearOptions {
        trend_order: 4,
        ..LinearOptions::default()
    };
    let err = calibrate_linear(&lin_samples(), &Matrix3::identity(), &options).unwrap_err();
    assert!(matches!(err, EngineError::InvalidArgument(_)), "{err}");
}

fn offset_samples(positions: &[i64]) -> Samples {
    let mut s = Samples::default();
    let mut t = 0.0;
    for &p in positions {
        for _ in 0..300 {
            s.t_s.push(t);
            s.field_nt.push(Vector3::zeros());
            s.raw_ent.push(Vector3::new(20.0, 13.0, 7.0));
            s.t_sensor_c.push(16.0);
            s.t_coil_c.push(18.0);
            t += 0.1;
        }
        s.position
            .get_or_insert_with(Vec::new)
            .extend(std::iter::repeat_n(p, 300));
    }
    s
}

const PAIRS: [OffsetPair; 3] = REPORT_PAIRS;

#[test]
fn an_offset_pair_that_does_not_flip_names_both_positions() {
    let same = AxisMapping::IDENTITY.r_nom().unwrap();
    let mappings = BTreeMap::from([(1, same), (2, same), (3, same), (4, same)]);
    let err = calibrate_offset(
        &offset_samples(&[1, 2, 3, 4]),
        &PAIRS,
        &mappings,
        &OffsetOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            EngineError::PairDoesNotFlip {
                axis: SensorAxis::X,
                normal: 1,
                turned: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("positions 1 (X_m = X_c) and 2 (X_m = X_c)"),
        "{err}"
    );
}

#[test]
fn an_offset_position_never_visited_is_an_error() {
    let err = calibrate_offset(
        &offset_samples(&[1, 2, 3]),
        &PAIRS,
        &BTreeMap::new(),
        &OffsetOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            EngineError::PositionMissing {
                position: 4,
                axis: SensorAxis::Z,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn an_offset_file_without_positions_is_an_error() {
    let mut s = offset_samples(&[1, 2, 3, 4]);
    s.position = None;
    let err =
        calibrate_offset(&s, &PAIRS, &BTreeMap::new(), &OffsetOptions::default()).unwrap_err();
    assert_eq!(err, EngineError::NoPositions);
}
