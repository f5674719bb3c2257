//! Linear-axis calibration of one measurement: the fit of `Φ` and of the offset-plus-residual
//! trend `B^or(t)` such that `B^c ≈ Φ (B^r − B^or(t))` (sections 2.2.1 and 9 of the report).

use nalgebra::Matrix3;

mod factor;
mod stream;

pub use stream::{
    DEFAULT_PIECE_SAMPLES, DEFAULT_RETAINED_SAMPLES, LinearStream, ResidualStream, UsedSampleSpill,
    UsedSamples,
};

use crate::engine::EngineError;
use crate::engine::samples::{Samples, mean};
use factor::block_qr;

pub use crate::engine::limits::MAX_TREND_ORDER;
use crate::engine::limits::linear_min_samples;

mod blocks;
mod model;
mod solve;
pub use blocks::field_blocks;
use blocks::field_dwell_s;
pub use model::{
    LinearCalibration, LinearOptions, MAX_CONDITION_NUMBER, MAX_EXCITATION_CONDITION, ModelError,
    Stats3,
};
use solve::{Excitation, Gathered, StatsAccumulator, check_options, solve};

mod passes;
mod runs;
use passes::{push_excitation, push_residuals, run_trend, select_blocks};
pub use runs::{RunsCalibration, calibrate_linear_runs};
pub use solve::RunTrend;

/// Fits `Φ` and `B^or(t)` to one measurement taken in a position with nominal rotation
/// `r_nom`, and decomposes `Φ`.
pub fn calibrate_linear(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    options: &LinearOptions,
) -> Result<LinearCalibration, EngineError> {
    check_options(options)?;
    let n_poly = options.trend_order + 1;
    let needed = linear_min_samples(options.trend_order);
    let selected = select_blocks(samples, options, needed)?;
    let used = &selected.used;
    let mut excitation = Excitation::new(samples.field_nt[used[0].range.start]);
    push_excitation(samples, used, &mut excitation);
    excitation.check()?;

    let trend = run_trend(samples, &selected, needed)?;
    let (r, block_std) = block_qr(samples, r_nom, used, &trend.time, n_poly);
    let mut raw_std = StatsAccumulator::default();
    block_std.iter().for_each(|s| raw_std.push(s));
    let gathered = Gathered {
        r,
        trends: vec![trend],
        n_used: selected.n_used,
        blocks_used: used.len(),
        raw_std_ent: raw_std.stats(),
        dwell_s: field_dwell_s(samples, &selected.blocks, options.step_tolerance_nt),
        mean_sensor_temperature_c: mean(&samples.t_sensor_c),
    };
    let mut fitted = solve(gathered, r_nom, options)?;
    push_residuals(samples, used, r_nom, &mut fitted.extremes);
    fitted.complete()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A run at 10 Hz of `levels` on coil `axes` (each level ±, zero between, 10 s each), of a
    /// sensor `raw = Φ⁻¹ B^c + B^or(t)` with an offset drifting linearly from `offset` at
    /// `drift_per_s`, and a small deterministic wiggle standing for noise.
    fn run(
        phi: &Matrix3<f64>,
        axes: &[usize],
        offset: Vector3<f64>,
        drift_per_s: Vector3<f64>,
        wiggle: f64,
    ) -> Samples {
        let inverse = phi.try_inverse().unwrap();
        let mut fields = vec![Vector3::zeros()];
        for &axis in axes {
            for level in [2000.0, 6000.0, 10000.0] {
                for sign in [1.0, -1.0] {
                    let mut f = Vector3::zeros();
                    f[axis] = sign * level;
                    fields.push(f);
                    fields.push(Vector3::zeros());
                }
            }
        }
        let mut s = Samples::default();
        let mut k = 0usize;
        for field in fields {
            for _ in 0..100 {
                let t = k as f64 * 0.1;
                let noise = wiggle * ((k as f64 * 0.7).sin() + (k as f64 * 1.3).cos());
                s.t_s.push(t);
                s.field_nt.push(field);
                s.raw_ent
                    .push(inverse * field + offset + drift_per_s * t + Vector3::repeat(noise));
                s.t_sensor_c.push(20.0);
                s.t_coil_c.push(20.0);
                k += 1;
            }
        }
        s
    }

    fn truth() -> Matrix3<f64> {
        Matrix3::new(
            0.9931, -0.0078, -0.0052, 0.0061, 1.0042, -0.0026, 0.0064, 0.0019, 0.9978,
        )
    }

    fn options() -> LinearOptions {
        LinearOptions {
            trend_order: 1,
            settle_s: 1.0,
            ..LinearOptions::default()
        }
    }

    #[test]
    fn three_single_axis_runs_give_the_phi_no_one_of_them_can() {
        let phi = truth();
        let runs: Vec<Samples> = (0..3)
            .map(|axis| {
                run(
                    &phi,
                    &[axis],
                    Vector3::new(-4.2 + axis as f64, 2.9, 7.5 - axis as f64),
                    Vector3::new(1e-4, -2e-4, 3e-4) * (axis as f64 + 1.0),
                    0.0,
                )
            })
            .collect();
        // Each alone leaves two axes without field.
        assert!(calibrate_linear(&runs[0], &Matrix3::identity(), &options()).is_err());
        let refs: Vec<&Samples> = runs.iter().collect();
        let fit = calibrate_linear_runs(&refs, &Matrix3::identity(), &options()).unwrap();
        let error = (fit.calibration.decomposition.phi - phi).amax();
        // Noiseless and exactly in the model: the solve's rounding only.
        assert!(error < 1e-12, "Φ off by {error:e}");
        // Each run's trend is its own: B^or at its centre is its offset there.
        assert_eq!(fit.runs.len(), 3);
        for (axis, trend) in fit.runs.iter().enumerate() {
            let centre = trend.time_centre_s;
            let want = Vector3::new(-4.2 + axis as f64, 2.9, 7.5 - axis as f64)
                + Vector3::new(1e-4, -2e-4, 3e-4) * (axis as f64 + 1.0) * centre;
            let got = trend.b_or_scaled_coefficients[0];
            assert!(
                (got - want).amax() < 1e-9,
                "run {axis}: {got} against {want}"
            );
        }
        assert_eq!(fit.calibration.samples_used, 3 * 13 * 90);
        assert!(fit.calibration.model_error_nt.std.amax() < 1e-9);
    }

    #[test]
    fn one_run_is_the_single_file_fit_to_the_bit() {
        let samples = run(
            &truth(),
            &[0, 1, 2],
            Vector3::new(-4.2, 2.9, 7.5),
            Vector3::new(1e-4, -2e-4, 3e-4),
            0.01,
        );
        let one = calibrate_linear(&samples, &Matrix3::identity(), &options()).unwrap();
        let runs = calibrate_linear_runs(&[&samples], &Matrix3::identity(), &options()).unwrap();
        assert_eq!(runs.calibration, one);
        assert_eq!(runs.runs.len(), 1);
        assert_eq!(runs.runs[0].b_or_mean_ent, one.b_or_mean_ent);
    }

    #[test]
    fn runs_that_together_leave_an_axis_without_field_are_refused() {
        let phi = truth();
        let runs: Vec<Samples> = (0..2)
            .map(|axis| run(&phi, &[axis], Vector3::zeros(), Vector3::zeros(), 0.01))
            .collect();
        let refs: Vec<&Samples> = runs.iter().collect();
        assert!(calibrate_linear_runs(&refs, &Matrix3::identity(), &options()).is_err());
    }
}
