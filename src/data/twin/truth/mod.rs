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
}
