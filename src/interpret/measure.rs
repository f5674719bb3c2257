//! One measurement step: its files read, checked against the declared rate, analysed, and its
//! figures drawn while the samples are in memory. A linear step over several files fits one
//! `Φ` to all its runs, each with an offset trend of its own.

use std::collections::BTreeMap;
use std::time::Instant;

use super::housekeeping;
use crate::data::DataSource;
use crate::engine::frequency::{FrequencyAnalysis, analyse_frequency};
use crate::engine::samples::check_rate;
use crate::engine::{
    LinearCalibration, OffsetCalibration, Samples, calibrate_linear, calibrate_linear_runs,
    calibrate_offset,
};
use crate::plan::{PlannedKind, PlannedStep};
use crate::report::figure::Figure;
use crate::report::figures::{
    ChannelNames, TemperatureTrace, frequency_figures, linear_figures, linear_runs_figures,
    offset_figures,
};
use crate::results::finite::first_non_finite;
use crate::results::{FrequencyResult, LinearResult, LinearRun, OffsetResult, OffsetTrend};

/// One measurement step computed: its outcome, the fingerprints of its files, and the time
/// spent reading and analysing it \[s\].
pub(super) struct Measured {
    pub(super) index: usize,
    pub(super) outcome: Result<Outcome, String>,
    /// Each file read and its SHA-256, where the source gives one.
    pub(super) digests: Vec<(String, String)>,
    /// The means of the housekeeping channels its thermal fits are against.
    pub(super) housekeeping: housekeeping::Means,
    /// The step's figures (steps with a section of their own).
    pub(super) figures: Vec<Figure>,
    /// Each file's temperature trace, in the order the step reads them.
    pub(super) traces: Vec<TemperatureTrace>,
    pub(super) data_s: f64,
    pub(super) analysis_s: f64,
    pub(super) figures_s: f64,
}

/// The result of one measurement step.
pub(super) enum Outcome {
    /// The calibration, its position, and each run where it has several.
    Linear(Box<LinearCalibration>, String, Vec<LinearRun>),
    Offset(Box<OffsetCalibration>),
    Frequency(Box<FrequencyAnalysis>),
}

impl Outcome {
    /// Where the entry this outcome gives in `results.json` holds a number that is not
    /// finite, if anywhere.
    fn non_finite(&self, id: &str, file: &str) -> Option<String> {
        match self {
            Outcome::Linear(fit, _, runs) => first_non_finite(&LinearResult {
                runs: runs.clone(),
                ..LinearResult::new(id, file, None, fit)
            }),
            Outcome::Offset(fit) => first_non_finite(&OffsetResult::new(id, file, fit)),
            Outcome::Frequency(fit) => first_non_finite(&FrequencyResult::new(id, file, fit)),
        }
    }
}

impl Measured {
    /// A step that failed before it had samples.
    pub(super) fn failed(index: usize, error: String) -> Self {
        Measured {
            index,
            outcome: Err(error),
            digests: Vec::new(),
            housekeeping: Default::default(),
            figures: Vec::new(),
            traces: Vec::new(),
            data_s: 0.0,
            analysis_s: 0.0,
            figures_s: 0.0,
        }
    }
}

/// `fit` with the offset trend of one of its runs: the shared `Φ`, that run's `B^or(t)`.
fn with_run_trend(fit: &LinearCalibration, run: &crate::engine::RunTrend) -> LinearCalibration {
    LinearCalibration {
        b_or_scaled_coefficients: run.b_or_scaled_coefficients.clone(),
        time_centre_s: run.time_centre_s,
        time_half_span_s: run.time_half_span_s,
        b_or_mean_ent: run.b_or_mean_ent,
        ..fit.clone()
    }
}

/// Reads and analyses the files of one measurement step, and draws its figures (where the
/// report shows them: `figures`) while its samples are in memory.
pub(super) fn measure(
    index: usize,
    step: &PlannedStep,
    figures: bool,
    channels: &ChannelNames,
    source: &dyn DataSource,
    row_start: &BTreeMap<String, f64>,
) -> Measured {
    let files = step.files();
    let several = files.len() > 1;
    let load_started = Instant::now();
    let mut runs: Vec<Samples> = Vec::with_capacity(files.len());
    let mut digests = Vec::new();
    for file in &files {
        match source.load_reading(file, &step.part.reading) {
            Ok((samples, digest)) => {
                if let Some(d) = digest {
                    digests.push((file.to_string(), d));
                }
                runs.push(samples);
            }
            Err(e) => {
                let error = if several {
                    format!("run '{file}': {e}")
                } else {
                    e.to_string()
                };
                return Measured {
                    data_s: load_started.elapsed().as_secs_f64(),
                    ..Measured::failed(index, error)
                };
            }
        }
    }
    let data_s = load_started.elapsed().as_secs_f64();
    let analysis_started = Instant::now();
    // Data at another rate than declared are another instrument's, or the wrong files: every
    // duration the analysis derives from the declaration would be wrong.
    let rate_checked = match step.part.sample_rate_hz {
        Some(declared) => files.iter().zip(&runs).try_for_each(|(file, samples)| {
            samples.check_rate(declared).map_err(|e| {
                if several {
                    format!("run '{file}': {e}")
                } else {
                    e.to_string()
                }
            })
        }),
        None => Ok(()),
    };
    let samples = &runs[0];
    // Each run with the shared Φ and its own trend, for a calibration over several.
    let mut run_fits: Vec<LinearCalibration> = Vec::new();
    let outcome = rate_checked.and_then(|()| match &step.kind {
        PlannedKind::Linear {
            position,
            r_nom,
            options,
            ..
        } if several => {
            let refs: Vec<&Samples> = runs.iter().collect();
            calibrate_linear_runs(&refs, r_nom, options)
                .map(|r| {
                    run_fits = r
                        .runs
                        .iter()
                        .map(|run| with_run_trend(&r.calibration, run))
                        .collect();
                    let listed = files
                        .iter()
                        .zip(&runs)
                        .zip(&r.runs)
                        .map(|((file, samples), run)| LinearRun {
                            file: file.to_string(),
                            b_or_mean_nt: [
                                run.b_or_mean_ent.x,
                                run.b_or_mean_ent.y,
                                run.b_or_mean_ent.z,
                            ],
                            b_or_trend: OffsetTrend {
                                time_centre_s: run.time_centre_s,
                                time_half_span_s: run.time_half_span_s,
                                coefficients_ent: run
                                    .b_or_scaled_coefficients
                                    .iter()
                                    .map(|b| [b.x, b.y, b.z])
                                    .collect(),
                            },
                            mean_sensor_temperature_c: samples.t_sensor_c.iter().sum::<f64>()
                                / samples.len().max(1) as f64,
                            file_sha256: digests
                                .iter()
                                .find(|(f, _)| f == file)
                                .map(|(_, d)| d.clone()),
                        })
                        .collect();
                    Outcome::Linear(Box::new(r.calibration), position.clone(), listed)
                })
                .map_err(|e| e.to_string())
        }
        PlannedKind::Linear {
            position,
            r_nom,
            options,
            ..
        } => calibrate_linear(samples, r_nom, options)
            .map(|r| Outcome::Linear(Box::new(r), position.clone(), Vec::new()))
            .map_err(|e| e.to_string()),
        PlannedKind::Offset {
            pairs,
            rotations,
            options,
            ..
        } => calibrate_offset(samples, pairs, rotations, options)
            .map(|r| Outcome::Offset(Box::new(r)))
            .map_err(|e| e.to_string()),
        PlannedKind::Frequency { options, .. } => analyse_frequency(samples, options)
            .and_then(|r| {
                if let Some(declared) = step.part.sample_rate_hz {
                    check_rate(declared, r.fs_mean_hz, "the fitted sampling frequency f_s")?;
                }
                Ok(Outcome::Frequency(Box::new(r)))
            })
            .map_err(|e| e.to_string()),
        PlannedKind::Thermal { .. } => Err("a thermal step reads no file".to_string()),
    });
    // A number that is not finite is never written: the step fails instead, and draws nothing.
    let outcome = outcome.and_then(|o| match o.non_finite(&step.id, files[0]) {
        Some(path) => Err(format!(
            "the analysis gave a number that is not finite ({path}); nothing of this step is written"
        )),
        None => Ok(o),
    });
    let analysis_s = analysis_started.elapsed().as_secs_f64();
    let figures_started = Instant::now();
    let traces = files
        .iter()
        .zip(&runs)
        .filter_map(|(file, samples)| {
            row_start
                .get(*file)
                .map(|start_s| TemperatureTrace::new(*start_s, samples))
        })
        .collect();
    let figures = match (&outcome, &step.kind) {
        _ if !figures => Vec::new(),
        (Ok(Outcome::Linear(..)), PlannedKind::Linear { options, .. }) if several => {
            let paired: Vec<(&Samples, LinearCalibration)> = runs.iter().zip(run_fits).collect();
            linear_runs_figures(&step.id, &paired, options, channels)
        }
        (Ok(Outcome::Linear(fit, ..)), PlannedKind::Linear { options, .. }) => {
            linear_figures(&step.id, samples, fit, options, channels)
        }
        (Ok(Outcome::Offset(_)), _) => offset_figures(&step.id, samples, channels),
        (Ok(Outcome::Frequency(fit)), _) => frequency_figures(&step.id, samples, fit, channels),
        _ => Vec::new(),
    };
    let housekeeping = if outcome.is_ok() {
        housekeeping::means(source, &files, &step.part)
    } else {
        Default::default()
    };
    Measured {
        index,
        outcome,
        digests,
        housekeeping,
        figures,
        traces,
        data_s,
        analysis_s,
        figures_s: figures_started.elapsed().as_secs_f64(),
    }
}
