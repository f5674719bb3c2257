//! What a campaign will achieve, before anything is measured: each step's predicted statistical
//! 1σ from its design (levels, dwell, settle, rate, trend order) and a noise model, by the
//! design's covariance ([`crate::engine::predict`]), not by simulation.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

use super::{Plan, PlannedKind};
use crate::data::twin::{self, FieldProgram, TwinTruth};
use crate::engine::predict::{LinearDesign, NoiseModel, predict_linear};

/// Where a prediction's noise model came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prediction {
    /// The noise model used.
    pub noise: NoiseModel,
    /// Where it came from, in words (the twin truth's file, and what `--noise` changed).
    pub noise_source: String,
    /// One entry per step of the plan, in its order.
    pub steps: Vec<StepPrediction>,
}

/// The prediction for one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepPrediction {
    /// The step's id.
    pub id: String,
    /// The predicted 1σ, named as `results.json` names the uncertainties.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub predicted: Option<Predicted>,
    /// Why the step has no prediction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_predicted: Option<String>,
}

/// The predicted statistical 1σ of one step, by its kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Predicted {
    /// A linear calibration.
    Linear(LinearPredicted),
    /// An offset calculation.
    Offset(OffsetPredicted),
    /// A frequency analysis.
    Frequency(FrequencyPredicted),
    /// A thermal fit.
    Thermal(ThermalPredicted),
}

/// The predicted 1σ of a thermal fit's coefficients.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThermalPredicted {
    /// Per quantity (named as `results.json` names it: `sigma`, `misalignment_deg`,
    /// `b_or_ent`, `b_off_ent`, `f3db_hz`) and axis, the 1σ of each coefficient, ascending powers of `T`.
    pub coefficient_std: BTreeMap<String, Vec<Vec<f64>>>,
    /// The inputs' temperatures \[°C\], in input order.
    pub temperatures_c: Vec<f64>,
    /// What each input's value scatters by beside its statistical 1σ: one run's departure of
    /// `σ` and `ξ` from the instrument's polynomial (the noise model's run scatter).
    pub includes_run_scatter: bool,
}

/// The predicted statistical 1σ of an offset step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OffsetPredicted {
    /// 1σ of `B_off` \[enT\].
    pub offset_sem_ent: [f64; 3],
    /// 1σ of `B_res` \[enT\].
    pub residual_std_ent: [f64; 3],
    /// How `B_off` depends on the drift, for a thermal fit's covariance between runs.
    #[serde(skip)]
    pub offset_drift: crate::engine::predict::DriftLoading,
    /// Settled samples of each axis's two positions.
    pub samples_used: [usize; 3],
    /// The run's mean sensor temperature \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}

/// The predicted statistical 1σ of a frequency step's sampling frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyPredicted {
    /// 1σ of each axis's `f_s` \[Hz\].
    pub fs_error_std_hz: [f64; 3],
    /// The expected spread of the segments' `f_s` about their mean, as `results.json`'s
    /// `fs_std_hz` \[Hz\].
    pub fs_std_hz: [f64; 3],
    /// Segments each axis will use.
    pub segments_used: [usize; 3],
    /// The sample rate the design is taken at \[Hz\]: the twin's true rate, or the declared.
    pub rate_hz: f64,
    /// Per segment of the program, in file order (as `results.json`'s `amplitudes`), the 1σ
    /// of its amplitude and of its response.
    pub amplitudes_std: Vec<AmplitudeStd>,
    /// The corner the design's response gives \[Hz\], where it crosses −3 dB below `f_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f3db_expected_hz: Option<[f64; 3]>,
    /// 1σ of the corner per axis \[Hz\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f3db_std_hz: Option<[f64; 3]>,
    /// The run's mean sensor temperature \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}

/// The predicted 1σ of one segment's amplitude, or why it is not predicted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AmplitudeStd {
    /// The applied frequency \[Hz\].
    pub freq_hz: f64,
    /// Why the amplitude is not predicted: the analysis fits no frequency to the segment, so
    /// its amplitude follows the rate the other segments give.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub not_predicted: Option<String>,
    /// 1σ of the amplitude per axis \[enT\], with the run's own departure of `σ` and `ξ`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ent: Option<[f64; 3]>,
    /// The noise's part alone \[enT\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_ent: Option<[f64; 3]>,
    /// 1σ of the amplitude over the plateau, which the corner is found from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<[f64; 3]>,
}

/// The predicted statistical 1σ of a linear step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearPredicted {
    /// 1σ of every element of `Φ`.
    pub phi_std: [[f64; 3]; 3],
    /// 1σ of `σ_x, σ_y, σ_z`.
    pub sigma_std: [f64; 3],
    /// 1σ of `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_std_deg: [f64; 3],
    /// 1σ of the rotation angles \[deg\]; absent where an angle is too near 0 for a Gaussian
    /// spread (the nominal `Φ` of a campaign without a twin has none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation_angles_std_deg: Option<[f64; 3]>,
    /// 1σ of the run's mean `B^or` \[enT\].
    pub b_or_mean_std_ent: [f64; 3],
    /// How the mean `B^or` depends on the drift, for a thermal fit's covariance between runs.
    #[serde(skip)]
    pub b_or_drift: crate::engine::predict::DriftLoading,
    /// Samples the fit will use.
    pub samples_used: usize,
    /// The sensor temperature the expected `Φ` is taken at \[°C\], where a twin gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_temperature_c: Option<f64>,
}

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
    let n = (t * rate_hz).floor() as usize;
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

/// Predicts every step of `plan` under `noise`, with `truth` (the campaign's twin, where it
/// names one) for the expected `Φ` at each run's temperature; without it, `Φ` is the nominal
/// `R_nom`. `noise_source` says where the noise model came from.
pub fn predict(
    plan: &Plan,
    truth: Option<&TwinTruth>,
    noise: NoiseModel,
    noise_source: String,
) -> Prediction {
    let rate_hz = plan
        .instrument
        .sample_rate_hz
        .or_else(|| truth.map(TwinTruth::recorder_rate_hz));
    let setups = truth.map(|t| {
        twin::setups(
            t,
            &plan.recordings.recordings,
            &plan.recordings.thermal_events,
        )
    });
    // The measurement steps are independent of each other: predicted side by side, each
    // the same whatever the number of threads.
    let measured: Vec<Option<Result<Predicted, String>>> = plan
        .steps
        .par_iter()
        .map(|step| {
            Some(match &step.kind {
                PlannedKind::Linear {
                    file,
                    position,
                    r_nom,
                    options,
                    ..
                } => predict_linear_step(
                    plan,
                    file,
                    position,
                    r_nom,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .map(Predicted::Linear),
                PlannedKind::Offset {
                    file,
                    pairs,
                    options,
                    ..
                } => predict_offset_step(plan, file, pairs, options, rate_hz, &noise).map(|p| {
                    Predicted::Offset(OffsetPredicted {
                        sensor_temperature_c: truth
                            .zip(setups.as_deref())
                            .and_then(|(t, s)| run_temperature_c(t, s, file)),
                        ..p
                    })
                }),
                PlannedKind::Frequency { file, options, .. } => predict_frequency_step(
                    plan,
                    file,
                    options,
                    rate_hz,
                    truth.zip(setups.as_deref()),
                    &noise,
                )
                .map(Predicted::Frequency),
                PlannedKind::Thermal { .. } => return None,
            })
        })
        .collect();
    // The thermal fits, in plan order, over the predictions before them.
    let mut done: BTreeMap<String, Predicted> = BTreeMap::new();
    let steps = plan
        .steps
        .iter()
        .zip(measured)
        .map(|(step, outcome)| {
            let outcome = match (outcome, &step.kind) {
                (Some(o), _) => o,
                (
                    None,
                    PlannedKind::Thermal {
                        kind,
                        inputs,
                        order,
                    },
                ) => predict_thermal(*kind, inputs, *order, &done, &noise).map(Predicted::Thermal),
                (None, _) => Err("not a step a prediction knows".into()),
            };
            let (predicted, not_predicted) = match outcome {
                Ok(p) => {
                    done.insert(step.id.clone(), p.clone());
                    (Some(p), None)
                }
                Err(why) => (None, Some(why)),
            };
            StepPrediction {
                id: step.id.clone(),
                predicted,
                not_predicted,
            }
        })
        .collect();
    Prediction {
        noise,
        noise_source,
        steps,
    }
}

/// The predicted 1σ of the coefficients of a thermal fit of `kind` and `order` over `inputs`,
/// from the inputs' predictions in `done`: each input scatters by its statistical 1σ and, for
/// `σ` and `ξ`, by the noise model's run scatter.
fn predict_thermal(
    kind: crate::syntax::ThermalKind,
    inputs: &[String],
    order: usize,
    done: &BTreeMap<String, Predicted>,
    noise: &NoiseModel,
) -> Result<ThermalPredicted, String> {
    use crate::syntax::ThermalKind;
    // Per input: its temperature and, per quantity, its 1σ per axis and its drift loading
    // (the drift's share of that 1σ, correlated between runs).
    let mut temperatures_c = Vec::new();
    type PerInput<'a> = Vec<([f64; 3], Option<&'a crate::engine::predict::DriftLoading>)>;
    let mut stds: BTreeMap<&'static str, PerInput> = BTreeMap::new();
    let quadrature = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|i| a[i].hypot(b[i]));
    let no_twin =
        "the inputs' temperatures come from a twin's thermal model, and the campaign names no twin";
    for id in inputs {
        let predicted = done
            .get(id)
            .ok_or_else(|| format!("input {id} has no prediction"))?;
        match (kind, predicted) {
            (ThermalKind::Linear, Predicted::Linear(p)) => {
                temperatures_c.push(p.sensor_temperature_c.ok_or(no_twin)?);
                stds.entry("sigma")
                    .or_default()
                    .push((quadrature(p.sigma_std, noise.run_scatter_sigma), None));
                stds.entry("misalignment_deg").or_default().push((
                    quadrature(p.misalignment_std_deg, noise.run_scatter_misalignment_deg),
                    None,
                ));
                stds.entry("b_or_ent")
                    .or_default()
                    .push((p.b_or_mean_std_ent, Some(&p.b_or_drift)));
            }
            (ThermalKind::Offset, Predicted::Offset(p)) => {
                temperatures_c.push(p.sensor_temperature_c.ok_or(no_twin)?);
                stds.entry("b_off_ent")
                    .or_default()
                    .push((p.offset_sem_ent, Some(&p.offset_drift)));
            }
            (ThermalKind::Frequency, Predicted::Frequency(p)) => {
                temperatures_c.push(p.sensor_temperature_c.ok_or(no_twin)?);
                let std = p.f3db_std_hz.ok_or_else(|| {
                    format!("input {id}'s corner is not predicted: its design's response never crosses −3 dB")
                })?;
                stds.entry("f3db_hz").or_default().push((std, None));
            }
            _ => return Err(format!("input {id} is not of the fit's kind")),
        }
    }
    let mut coefficient_std = BTreeMap::new();
    let n = temperatures_c.len();
    for (quantity, per_input) in stds {
        let per_axis: Option<Vec<Vec<f64>>> = (0..3)
            .map(|axis| {
                // The drift's part is shared between runs; the rest is each run's own.
                let covariance = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                    let (std_i, drift_i) = &per_input[i];
                    let (_, drift_j) = &per_input[j];
                    let shared = match (drift_i, drift_j) {
                        (Some(a), Some(b)) => a.covariance(b, axis, &noise.drift),
                        _ => 0.0,
                    };
                    if i == j {
                        std_i[axis].powi(2).max(shared)
                    } else {
                        shared
                    }
                });
                let covariance = crate::engine::predict::predict_polynomial(
                    &temperatures_c,
                    &covariance,
                    order,
                )?;
                Some(
                    (0..=order)
                        .map(|k| covariance[(k, k)].max(0.0).sqrt())
                        .collect(),
                )
            })
            .collect();
        let per_axis = per_axis.ok_or_else(|| {
            format!(
                "the inputs' temperatures ({}) do not determine a polynomial of order {order}",
                temperatures_c
                    .iter()
                    .map(|t| format!("{t:.1} °C"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        coefficient_std.insert(quantity.to_owned(), per_axis);
    }
    Ok(ThermalPredicted {
        coefficient_std,
        temperatures_c,
        includes_run_scatter: kind == ThermalKind::Linear
            && noise
                .run_scatter_sigma
                .iter()
                .chain(&noise.run_scatter_misalignment_deg)
                .any(|v| *v > 0.0),
    })
}

/// The mean sensor temperature of the run of `file` as the twin plays it \[°C\].
fn run_temperature_c(
    truth: &TwinTruth,
    setups: &[twin::MeasurementSetup],
    file: &str,
) -> Option<f64> {
    truth
        .measurement(file)
        .and_then(|m| m.mean_sensor_temperature_c)
        .or_else(|| {
            setups
                .iter()
                .find(|s| s.file == file)
                .map(|s| 0.5 * (s.sensor_temperature_c.0 + s.sensor_temperature_c.1))
        })
}

/// The recording of `file`, or why the plan has none.
fn recording<'a>(plan: &'a Plan, file: &str) -> Result<&'a twin::Recording, String> {
    plan.recordings
        .recordings
        .iter()
        .find(|r| r.file == file)
        .ok_or_else(|| format!("no data table row plays a program for '{file}'"))
}

/// The settled samples of an offset `program` recorded at `rate_hz` from `start_s`: stretches
/// of one position, each less its first `settle_s`, as [`crate::engine::calibrate_offset`]
/// finds them.
pub fn offset_design(
    recording: &twin::Recording,
    rate_hz: f64,
    settle_s: f64,
) -> crate::engine::predict::OffsetDesign {
    let mut visits: Vec<(f64, f64, i64)> = Vec::new();
    let mut t = 0.0;
    for segment in recording.program.segments() {
        let end = t + segment.duration_s;
        let id = segment.position.unwrap_or(0);
        match visits.last_mut() {
            Some(last) if last.2 == id => last.1 = end,
            _ => visits.push((t, end, id)),
        }
        t = end;
    }
    let mut design = crate::engine::predict::OffsetDesign {
        t_s: Vec::new(),
        position: Vec::new(),
        visit: Vec::new(),
        since_visit_s: Vec::new(),
        coil_to_sensor: recording
            .positions
            .iter()
            .map(|(id, o)| (*id, o.coil_to_sensor))
            .collect(),
        start_s: recording.start_s,
        step_s: 1.0 / rate_hz,
    };
    let n = (t * rate_hz).floor() as usize;
    let mut visit = 0;
    let mut first_s: Option<f64> = None;
    for k in 0..n {
        let time = k as f64 / rate_hz;
        while visit + 1 < visits.len() && time >= visits[visit].1 {
            visit += 1;
            first_s = None;
        }
        let first = *first_s.get_or_insert(time);
        if time >= first + settle_s {
            design.t_s.push(time);
            design.position.push(visits[visit].2);
            design.visit.push(visit);
            design.since_visit_s.push(time - visits[visit].0);
        }
    }
    design
}

fn predict_offset_step(
    plan: &Plan,
    file: &str,
    pairs: &[crate::engine::OffsetPair; 3],
    options: &crate::engine::OffsetOptions,
    rate_hz: Option<f64>,
    noise: &NoiseModel,
) -> Result<OffsetPredicted, String> {
    let rate_hz = rate_hz.ok_or("the campaign declares no sample_rate in its instrument block")?;
    let recording = recording(plan, file)?;
    let design = offset_design(recording, rate_hz, options.settle_s);
    let p =
        crate::engine::predict::predict_offset(&design, pairs, noise).map_err(|e| e.to_string())?;
    let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
    Ok(OffsetPredicted {
        offset_sem_ent: v(&p.offset_sem_ent),
        residual_std_ent: v(&p.residual_std_ent),
        offset_drift: p.offset_drift,
        samples_used: p.samples_used,
        sensor_temperature_c: None,
    })
}

fn predict_frequency_step(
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
    let p = crate::engine::predict::predict_frequency(&segments, rate_hz, options.corner, noise)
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
struct AmplitudeTransfer {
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

#[allow(clippy::too_many_arguments)]
fn predict_linear_step(
    plan: &Plan,
    file: &str,
    position: &str,
    r_nom: &Matrix3<f64>,
    options: &crate::engine::LinearOptions,
    rate_hz: Option<f64>,
    twin: Option<(&TwinTruth, &[twin::MeasurementSetup])>,
    noise: &NoiseModel,
) -> Result<LinearPredicted, String> {
    let rate_hz = rate_hz.ok_or("the campaign declares no sample_rate in its instrument block")?;
    let recording = recording(plan, file)?;
    let design = linear_design(
        &recording.program,
        rate_hz,
        options.settle_s,
        options.step_tolerance_nt,
        recording.start_s,
    );
    let (phi, temperature_c) = match twin {
        Some((truth, setups)) => {
            let t_c = run_temperature_c(truth, setups, file).ok_or_else(|| {
                format!("the twin has no temperature for '{file}', at which to take its Φ")
            })?;
            let phi = truth
                .phi_at(t_c, Some(position))
                .map_err(|e| format!("the twin's Φ: {e}"))?;
            (phi, Some(t_c))
        }
        None => (*r_nom, None),
    };
    let p = predict_linear(&design, &phi, r_nom, options.trend_order, noise)
        .map_err(|e| e.to_string())?;
    let v = |x: &Vector3<f64>| [x.x, x.y, x.z];
    Ok(LinearPredicted {
        phi_std: [0, 1, 2].map(|r| [0, 1, 2].map(|c| p.phi_std[(r, c)])),
        sigma_std: v(&p.uncertainty.sigma),
        misalignment_std_deg: v(&p.uncertainty.misalignment_deg),
        rotation_angles_std_deg: p
            .rotation_predicted
            .then(|| v(&p.uncertainty.rotation_angles_deg)),
        b_or_mean_std_ent: v(&p.b_or_mean_std_ent),
        b_or_drift: p.b_or_drift,
        samples_used: p.samples_used,
        sensor_temperature_c: temperature_c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CoilAxis;

    #[test]
    fn the_design_drops_each_block_s_settle_time() {
        // Zero, +1000, zero, −1000, zero on X for 2 s each at 10 Hz, 0.5 s settle: five blocks
        // of 20 samples, each less its first 5.
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X],
            levels_nt: vec![1000.0],
            both_signs: true,
            dwell_s: 2.0,
            zero_between: true,
        };
        let design = linear_design(&program, 10.0, 0.5, 1e-6, 0.0);
        assert_eq!(design.t_s.len(), 5 * 15);
        assert_eq!(design.t_s[0], 0.5);
        assert_eq!(design.field_nt[15].x, 1000.0);
        assert_eq!(design.field_nt[45].x, -1000.0);
    }
}
