//! The digital twin of an instrument in the coil facility: it turns a field program and the
//! truth of the instrument ([`TwinTruth`]) into the samples a recorder would have written, so a
//! campaign runs end to end without the facility and can be rehearsed before anyone goes there.
//!
//! Every effect is switchable ([`Effects`]) and described in `docs/twin.md`. The same truth,
//! setup and seed give the same samples, bit for bit, on every machine and thread count: the
//! random stream of a measurement is seeded from the campaign seed and the file name alone.

pub mod noise;
pub mod thermal;
pub mod truth;

pub use thermal::{ThermalEvent, ThermalTimeline, setups};

pub mod measure;
pub mod program;
pub mod response;
pub mod source;
pub use measure::{TwinError, simulate};

/// What the twin writes as the `recorder` of every measurement file: a data root whose files
/// say it holds simulated data, whoever reads it.
pub const RECORDER: &str = "fluxcamp digital twin";
pub use program::{FieldProgram, MeasurementSetup, Orientation, Recording, Segment};
pub use response::{boxcar_gain, measured_amplitude_ent, run_deviation, true_phi};
pub use source::TwinSource;
pub use truth::{
    Effects, MeasurementTruth, NoiseTruth, ResponseTruth, RunDeviation, TruthError, TwinTruth,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CoilAxis;
    use nalgebra::Matrix3;
    use noise::stream_seed;
    use response::Nonlinearity;

    #[test]
    fn the_nonlinearity_is_orthogonal_to_the_linear_design_over_the_lin_program() {
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
            levels_nt: (0..6).map(|j| 1000.0 + 2000.0 * j as f64).collect(),
            both_signs: true,
            dwell_s: 25.0,
            zero_between: true,
        };
        let segments = program.segments();
        let h = Nonlinearity::for_program(&segments, &Matrix3::identity(), 11_000.0);
        let total: f64 = segments.iter().map(|s| s.duration_s).sum();
        for part in [&h.even, &h.cross, &h.odd] {
            let mut start = 0.0;
            let mut dots = [[0.0; 6]; 3];
            for (s, hs) in segments.iter().zip(part) {
                let tau = 2.0 * (start + 0.5 * s.duration_s) / total - 1.0;
                let columns = [
                    s.field_nt.x,
                    s.field_nt.y,
                    s.field_nt.z,
                    1.0,
                    tau,
                    tau * tau,
                ];
                for a in 0..3 {
                    for (c, v) in columns.iter().enumerate() {
                        dots[a][c] += s.duration_s * hs[a] * v;
                    }
                }
                start += s.duration_s;
            }
            assert!(dots.iter().flatten().all(|d| d.abs() < 1e-6), "{dots:?}");
        }
        // What is left of u², the other axes' u² and u³ is still a sizeable residual: 0.05 to
        // 0.3 per unit amplitude.
        for a in 0..3 {
            for amplitudes in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
                let rms = h.rms(a, amplitudes);
                assert!(rms > 0.05 && rms < 0.3, "axis {a}: {rms}");
            }
        }
    }

    #[test]
    fn the_lin_program_has_73_steps_of_which_36_carry_field() {
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
            levels_nt: vec![1000.0, 3000.0, 5000.0, 7000.0, 9000.0, 11000.0],
            both_signs: true,
            dwell_s: 24.0,
            zero_between: true,
        };
        let segments = program.segments();
        assert_eq!(segments.len(), 73);
        assert_eq!(
            segments.iter().filter(|s| s.field_nt.amax() > 0.0).count(),
            36
        );
    }

    #[test]
    fn stream_seeds_depend_on_seed_and_name_only() {
        assert_eq!(stream_seed(1, "a"), stream_seed(1, "a"));
        assert_ne!(stream_seed(1, "a"), stream_seed(2, "a"));
        assert_ne!(stream_seed(1, "a"), stream_seed(1, "b"));
    }
}
