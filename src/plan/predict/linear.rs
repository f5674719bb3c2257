//! A linear step's design sample by sample and its predicted 1σ.

use super::runs::{recording, run_temperature_c};
use super::{DerivedStd, LinearPredicted};
use crate::data::twin::{self, FieldProgram, TwinTruth};
use crate::engine::predict::{LinearDesign, NoiseModel, predict_linear_runs};
use crate::plan::Plan;
use nalgebra::{Matrix3, Vector3};

/// The used samples of a linear fit of `program` recorded at `rate_hz` from `start_s`:
/// stretches of one field (within `tolerance_nt`) each less its first `settle_s`, as
/// [`crate::engine::calibrate_linear`] finds them in the data.
pub fn linear_design(
    program: &FieldProgram,
    rate_hz: f64,
    settle_s: f64,
    tolerance_nt: f64,
    start_s: f64,
) -> LinearDesign {
    let segments = program.segments();
    // Block boundaries, adjacent segments of one field merged.
    let mut blocks: Vec<(f64, f64, Vector3<f64>)> = Vec::new();
    let mut t = 0.0;
    for segment in &segments {
        let end = t + segment.duration_s;
        match blocks.last_mut() {
            Some(last) if (last.2 - segment.field_nt).amax() <= tolerance_nt => last.1 = end,
            _ => blocks.push((t, end, segment.field_nt)),
        }
        t = end;
    }
    // A recording beyond what the engine reads has no design: its step fails its limits.
    let samples = (t * rate_hz).floor();
    let n = if samples.is_finite() && samples <= crate::engine::limits::MAX_RECORDING_SAMPLES as f64
    {
        samples.max(0.0) as usize
    } else {
        0
    };
    let mut design = LinearDesign {
        t_s: Vec::new(),
        field_nt: Vec::new(),
        start_s,
        step_s: 1.0 / rate_hz,
    };
    let mut block = 0;
    let mut block_first_s: Option<f64> = None;
    for k in 0..n {
        let time = k as f64 / rate_hz;
        while block + 1 < blocks.len() && time >= blocks[block].1 {
            block += 1;
            block_first_s = None;
        }
        let first = *block_first_s.get_or_insert(time);
        if time >= first + settle_s {
            design.t_s.push(time);
            design.field_nt.push(blocks[block].2);
        }
    }
    design
}

/// The predicted 1σ of a linear step over `files` (one, or each run of one calibration), and
/// the `Φ` it was predicted for: the twin's at the runs' mean temperature, weighted by the
/// samples each uses, or `R_nom` without a twin.
#[allow(clippy::too_many_arguments)]
pub(super) fn predict_linear_step(
    plan: &Plan,
    files: &[String],
    position: &str,
    r_nom: &Matrix3<f64>,
    options: &crate::engine::LinearOptions,
    rate_hz: Option<f64>,
    twin: Option<(&TwinTruth, &[twin::MeasurementSetup])>,
    noise: &NoiseModel,
) -> Result<(LinearPredicted, Matrix3<f64>), String> {
    let rate_hz = rate_hz.ok_or("the campaign declares no sample_rate in its instrument block")?;
    let designs = files
        .iter()
        .map(|file| {
            let recording = recording(plan, file)?;
            Ok(linear_design(
                &recording.program,
                rate_hz,
                options.settle_s,
                options.step_tolerance_nt,
                recording.start_s,
            ))
        })
        .collect::<Result<Vec<LinearDesign>, String>>()?;
    let (phi, temperature_c) = match twin {
        Some((truth, setups)) => {
            let temperatures_c = files
                .iter()
                .map(|file| {
                    run_temperature_c(truth, setups, file).ok_or_else(|| {
                        format!("the twin has no temperature for '{file}', at which to take its Φ")
                    })
                })
                .collect::<Result<Vec<f64>, String>>()?;
            let t_c = match temperatures_c.as_slice() {
                [one] => *one,
                several => {
                    let samples: Vec<f64> = designs.iter().map(|d| d.t_s.len() as f64).collect();
                    several
                        .iter()
                        .zip(&samples)
                        .map(|(t, n)| t * n)
                        .sum::<f64>()
                        / samples.iter().sum::<f64>().max(1.0)
                }
            };
            let phi = truth
                .phi_at(t_c, Some(position))
                .map_err(|e| format!("the twin's Φ: {e}"))?;
            (phi, Some(t_c))
        }
        None => (*r_nom, None),
    };
    let p = predict_linear_runs(&designs, &phi, r_nom, options.trend_order, noise)
        .map_err(|e| e.to_string())?;
    let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
    let m = |x: &Matrix3<f64>| [0, 1, 2].map(|r| [0, 1, 2].map(|c| x[(r, c)]));
    Ok((
        LinearPredicted {
            phi_std: [0, 1, 2].map(|r| [0, 1, 2].map(|c| p.phi_std[(r, c)])),
            sigma_std: v(&p.uncertainty.sigma),
            misalignment_std_deg: v(&p.uncertainty.misalignment_deg),
            rotation_angles_std_deg: p
                .rotation_predicted
                .then(|| v(&p.uncertainty.rotation_angles_deg)),
            derived_std: Box::new(DerivedStd {
                rho_std: m(&p.uncertainty.derived.rho),
                omega_std: m(&p.uncertainty.derived.omega),
                phi_reduced_std: m(&p.uncertainty.derived.phi_reduced),
                mounting_rotation_std: m(&p.uncertainty.derived.mounting),
                rho_det_std: p.uncertainty.derived.rho_det,
            }),
            b_or_mean_std_ent: v(&p.b_or_mean_std_ent),
            b_or_drift: p.b_or_drift,
            samples_used: p.samples_used,
            sensor_temperature_c: temperature_c,
        },
        phi,
    ))
}
