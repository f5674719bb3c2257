//! The digital twin's truth: what the instrument and the facility really are, read from a TOML
//! file (`campaigns/mascot_m1_fm.twin.toml`). Every number the twin uses to make samples is in
//! that file; nothing is hidden in code.

mod derived;
mod model;
mod validate;

pub use derived::{FacilityDraw, orthonormalise};
pub use model::{
    ClockTruth, CoilTruth, DriftComponent, Effects, HousekeepingTruth, MeasurementTruth,
    MountingTruth, NoiseTruth, Poly3, PositionMounting, RecorderSetting, RecorderTruth,
    ResponseTruth, RunDeviation, SensorTruth, ThermalTruth, TwinTruth, polynomial,
};
pub use validate::{Disagreement, TruthError};

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn the_response_is_its_parts_closed_forms() {
        let boxcar = ResponseTruth::boxcar();
        // The continuous boxcar: 1 at DC, zeros at multiples of f_s, 2/π at f_s/2.
        assert_eq!(boxcar.gain(0.0, 10.0), 1.0);
        assert!(boxcar.gain(20.0, 10.0).abs() < 1e-15);
        assert!((boxcar.gain(5.0, 10.0) - 2.0 / std::f64::consts::PI).abs() < 1e-15);
        let averaged = ResponseTruth {
            samples_averaged: 10,
            ..ResponseTruth::boxcar()
        };
        // Ten samples averaged: the same zeros at multiples of f_s, but the full gain back at
        // multiples of the internal rate 10 f_s, and close to the boxcar far below f_s.
        assert!(averaged.gain(30.0, 10.0).abs() < 1e-12);
        assert!((averaged.gain(100.0, 10.0).abs() - 1.0).abs() < 1e-12);
        assert!((averaged.gain(1.0, 10.0) / boxcar.gain(1.0, 10.0) - 1.0).abs() < 2e-3);
        // sin(π/2) / (10 sin(π/20)) at f_s / 2.
        let half = 1.0 / (10.0 * (std::f64::consts::PI / 20.0).sin());
        assert!((averaged.gain(5.0, 10.0) - half).abs() < 1e-14);
        // The window's first zero at 1/τ; the pole alone 1/√2 at its frequency, the zero √2.
        let window = ResponseTruth {
            integration_window_s: 0.004,
            ..ResponseTruth::boxcar()
        };
        assert!((window.gain(250.0, 1e9) - 0.0).abs() < 1e-12);
        let pole = ResponseTruth {
            pole_hz: 60.0,
            ..ResponseTruth::boxcar()
        };
        let zero = ResponseTruth {
            zero_hz: 60.0,
            ..ResponseTruth::boxcar()
        };
        let at_60 = boxcar.gain(60.0, 1e6);
        assert!((pole.gain(60.0, 1e6) / at_60 - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((zero.gain(60.0, 1e6) / at_60 - 2.0f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn polynomials_ascend_in_temperature() {
        assert_eq!(polynomial(&[1.0, 2.0, 3.0], 2.0), 1.0 + 4.0 + 12.0);
        assert_eq!(polynomial(&[5.0], 100.0), 5.0);
    }

    #[test]
    fn a_printed_rotation_becomes_an_exact_one() {
        let printed = Matrix3::new(
            0.999545, 0.008266, 0.029000, -0.008118, 0.999953, -0.005231, -0.029042, 0.004994,
            0.999566,
        );
        let r = orthonormalise(&printed);
        assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-14);
        assert!((r - printed).amax() < 2e-6);
    }

    /// HELIX's truth: parts keyed `sensor/range`, the inboard sensor 1.5 °C warmer.
    fn helix() -> TwinTruth {
        TwinTruth::from_toml(include_str!("../../../../campaigns/helix_mag.twin.toml")).unwrap()
    }

    #[test]
    fn a_part_is_found_by_sensor_and_range_then_by_either_and_never_for_an_unknown_sensor() {
        let mut truth = helix();
        let r1 = truth.parts["outboard/R1"].clone();
        // A part keyed by its range alone is the first sensor's in that range.
        truth.parts.remove("outboard/R1");
        truth.parts.insert("R1".into(), r1.clone());
        let by_range = truth.for_part(Some((0, "outboard")), Some("R1")).unwrap();
        assert_eq!(by_range.sensor, r1.sensor);
        let unnamed = truth.for_part(None, Some("R1")).unwrap();
        assert_eq!(unnamed.sensor, r1.sensor);
        // ... but not another sensor's: the inboard one in a range it has no part for fails,
        // rather than take the outboard's parameters as its own.
        truth.parts.remove("inboard/R1");
        assert!(truth.for_part(Some((1, "inboard")), Some("R1")).is_none());
        // The first sensor with no part of its own in a range is the file's `[sensor]`.
        let first = truth.for_part(Some((0, "outboard")), Some("R9")).unwrap();
        assert_eq!(first.sensor, truth.sensor);
        assert!(first.parts.is_empty());
        // A sensor after the first carries its temperature offset; the first none.
        let inboard = truth.for_part(Some((1, "inboard")), Some("R2")).unwrap();
        assert_eq!(inboard.temperature_offset_c, 1.5);
        assert_eq!(first.temperature_offset_c, 0.0);
    }

    #[test]
    fn a_mode_divides_one_oscillator_down() {
        let mut truth = helix();
        truth.clock.wander_hz = 2.0e-6;
        let burst = truth.in_mode(64.0);
        // Four times the rate: every clock coefficient and the wander scale alike.
        assert_eq!(burst.recorder.nominal_rate_hz, 64.0);
        for (fast, slow) in burst
            .clock
            .true_rate_hz
            .iter()
            .zip(&truth.clock.true_rate_hz)
        {
            assert!((fast / slow - 4.0).abs() < 1e-15, "{fast} against {slow}");
        }
        assert!((burst.clock.wander_hz - 8.0e-6).abs() < 1e-18);
        assert!((burst.true_rate_at(20.0) / truth.true_rate_at(20.0) - 4.0).abs() < 1e-15);
    }
}
