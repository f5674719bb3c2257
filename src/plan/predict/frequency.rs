//! A frequency step's design (each segment's samples) and its predicted f_s, amplitudes,
//! response and corner, with the run's own Φ carried into the amplitudes.

use super::runs::{recording, run_temperature_c};
use super::{AmplitudeStd, FrequencyPredicted};
use crate::data::twin::{self, TwinTruth};
use crate::engine::predict::NoiseModel;
use crate::plan::Plan;
use nalgebra::{Matrix3, Vector3};

pub(super) fn predict_frequency_step(
    plan: &Plan,
    file: &str,
    options: &crate::engine::frequency::FrequencyOptions,
    rate_hz: Option<f64>,
    twin: Option<(&TwinTruth, &[twin::MeasurementSetup])>,
    noise: &NoiseModel,
) -> Result<FrequencyPredicted, String> {
    let nominal_hz = options
        .nominal_rate_hz
        .or(rate_hz)
        .ok_or("the campaign declares no sample_rate in its instrument block")?;
    let recording = recording(plan, file)?;
    // The instrument samples at its true rate, which the twin knows.
    let rate_hz = match twin {
        Some((truth, setups)) if truth.effects.true_clock => truth
            .measurement(file)
            .and_then(|m| m.sample_rate_hz)
            .or_else(|| Some(truth.true_rate_at(run_temperature_c(truth, setups, file)?)))
            .unwrap_or(nominal_hz),
        _ => nominal_hz,
    };
    let gain = |f_hz: f64| match twin {
        Some((truth, _)) if truth.effects.frequency_response => truth.response.gain(f_hz, rate_hz),
        Some(_) => 1.0,
        None => twin::boxcar_gain(f_hz, rate_hz),
    };
    // The output lags the field by half a sample where it averages over one (the boxcar).
    let averages = twin.is_none_or(|(truth, _)| truth.effects.frequency_response);
    let transfer = AmplitudeTransfer::new(recording, file, twin, noise)?;
    let mut segments = Vec::new();
    let mut t = 0.0;
    for segment in recording.program.segments() {
        let end = t + segment.duration_s;
        if let Some((axis, amplitude_nt, f_hz)) = segment.ac {
            let first = (t * rate_hz).ceil() as usize;
            let last = (end * rate_hz).ceil() as usize;
            let settled = (((t + options.settle_s) * rate_hz).ceil() as usize).max(first);
            if last > settled {
                let g = gain(f_hz).abs();
                let unit = transfer.per_nt[axis.index()];
                let run_per_nt = transfer.run_std_per_nt[axis.index()];
                let field_phase_rad =
                    2.0 * std::f64::consts::PI * (f_hz * settled as f64 / rate_hz).fract();
                let delay_rad = if averages {
                    std::f64::consts::PI * f_hz / rate_hz
                } else {
                    0.0
                };
                // A run whose measured response the twin holds has those amplitudes.
                let measured =
                    twin.and_then(|(truth, _)| twin::measured_amplitude_ent(truth, file, f_hz));
                let amplitude_ent =
                    measured.unwrap_or_else(|| [0, 1, 2].map(|a| amplitude_nt * unit[a] * g));
                // The run's Φ scales what the response gives each axis.
                let amplitude_run_std_ent = [0, 1, 2].map(|a| {
                    let gain = if unit[a] > 0.0 {
                        amplitude_ent[a] / (amplitude_nt * unit[a])
                    } else {
                        g
                    };
                    amplitude_nt * gain * run_per_nt[a]
                });
                segments.push(crate::engine::predict::FrequencySegmentDesign {
                    freq_hz: f_hz,
                    first_sample: settled,
                    samples: last - settled,
                    amplitude_ent,
                    amplitude_run_std_ent,
                    field_peak_nt: amplitude_nt,
                    output_phase_rad: field_phase_rad - delay_rad,
                    field_phase_rad,
                });
            }
        }
        t = end;
    }
    let p = crate::engine::predict::predict_frequency(
        &segments,
        rate_hz,
        options.corner,
        options.min_snr,
        noise,
    )
    .map_err(|e| e.to_string())?;
    let amplitudes_std = segments
        .iter()
        .enumerate()
        .map(|(k, s)| AmplitudeStd {
            freq_hz: s.freq_hz,
            not_predicted: crate::engine::frequency::design_exclusion(s.freq_hz, rate_hz, s.samples)
                .map(|why| {
                    format!(
                        "{why}; the analysis fits no frequency here, so the amplitude follows the rate the other segments give"
                    )
                }),
            ent: p.amplitude_std_ent[k],
            noise_ent: p.amplitude_noise_std_ent[k],
            response: p.response_std.get(k).copied().flatten(),
        })
        .collect();
    Ok(FrequencyPredicted {
        fs_error_std_hz: p.fs_error_std_hz,
        fs_std_hz: p.fs_std_hz,
        segments_used: p.segments_used,
        rate_hz,
        amplitudes_std,
        f3db_expected_hz: p.f3db_expected_hz,
        f3db_std_hz: p.f3db_std_hz,
        sensor_temperature_c: twin
            .and_then(|(truth, setups)| run_temperature_c(truth, setups, file)),
    })
}

/// What each sensor axis sees of a unit field on each coil axis in a frequency run, and its
/// 1σ from the run's own departure of `σ` and `ξ` (the noise model's run scatter): through
/// the twin's `Φ` at the run's temperature where a twin gives it, else an ideal sensor's.
pub(super) struct AmplitudeTransfer {
    /// `|(Φ⁻¹ R)_{a,c}|` by coil axis `c`, then sensor axis `a`.
    per_nt: [[f64; 3]; 3],
    /// Its 1σ, the same way.
    run_std_per_nt: [[f64; 3]; 3],
}

impl AmplitudeTransfer {
    fn new(
        recording: &twin::Recording,
        file: &str,
        twin: Option<(&TwinTruth, &[twin::MeasurementSetup])>,
        noise: &NoiseModel,
    ) -> Result<Self, String> {
        use crate::data::twin::RunDeviation;
        let r = recording.orientation.coil_to_sensor;
        let position = recording.orientation.position.as_deref();
        let temperature_c = twin.and_then(|(truth, setups)| run_temperature_c(truth, setups, file));
        let phi = |deviation: &RunDeviation| -> Result<Matrix3<f64>, String> {
            match (twin, temperature_c) {
                (Some((truth, _)), Some(t_c)) => truth.phi_deviating(t_c, position, deviation),
                _ => crate::engine::compose(
                    &Matrix3::identity(),
                    &Matrix3::identity(),
                    &crate::engine::Misalignment {
                        xy_deg: deviation.misalignment_deg[0],
                        xz_deg: deviation.misalignment_deg[1],
                        yz_deg: deviation.misalignment_deg[2],
                    },
                    &(Vector3::repeat(1.0) + Vector3::from(deviation.sigma)),
                ),
            }
            .map_err(|e| format!("the run's Φ: {e}"))
        };
        let seen = |deviation: &RunDeviation| -> Result<Matrix3<f64>, String> {
            let phi = phi(deviation)?;
            let inverse = phi
                .try_inverse()
                .ok_or("the run's Φ is singular, so no field reaches the output")?;
            Ok(inverse * r)
        };
        let nominal = seen(&RunDeviation::default())?;
        // Each of σ_x, σ_y, σ_z, ξ_xy, ξ_xz, ξ_yz moved by its rms, one at a time: the
        // departures are independent and small, so their effects add in quadrature.
        let mut variance = Matrix3::<f64>::zeros();
        for parameter in 0..6 {
            let rms = if parameter < 3 {
                noise.run_scatter_sigma[parameter]
            } else {
                noise.run_scatter_misalignment_deg[parameter - 3]
            };
            if rms == 0.0 {
                continue;
            }
            let moved = |sign: f64| {
                let mut deviation = RunDeviation::default();
                if parameter < 3 {
                    deviation.sigma[parameter] = sign * rms;
                } else {
                    deviation.misalignment_deg[parameter - 3] = sign * rms;
                }
                seen(&deviation)
            };
            let change = (moved(1.0)? - moved(-1.0)?) * 0.5;
            variance += change.component_mul(&change);
        }
        Ok(AmplitudeTransfer {
            per_nt: [0, 1, 2].map(|c| [0, 1, 2].map(|a| nominal[(a, c)].abs())),
            run_std_per_nt: [0, 1, 2].map(|c| [0, 1, 2].map(|a| variance[(a, c)].sqrt())),
        })
    }
}
