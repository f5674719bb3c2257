//! The interpreter: the plan of a checked campaign, executed against a [`DataSource`], gives a
//! [`Run`]: the results, the figures drawn, and the report as Markdown and HTML. Nothing here
//! parses arguments or prints; the command line (and any other client, such as a test or a
//! service) chooses the source, shows progress through [`Progress`] and writes the outputs
//! with [`mod@write`].
//!
//! Measurement steps run in parallel, each on its own file, and a failed step becomes a
//! `failures` entry without touching the others; the thermal fits then use the inputs that
//! succeeded. The results do not depend on the number of workers.

pub mod analyse;
pub mod apply;
mod atomic;
mod housekeeping;
mod leak;
mod measure;
pub mod pdf;
pub mod prediction;
pub mod simulate;
pub mod source;
mod spill;
mod uncertainty;
pub mod write;

use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

use crate::data::DataSource;
use crate::engine::thermal::{
    FrequencyStepSummary, thermal_frequency, thermal_linear_at, thermal_offset_at,
};
use crate::plan::part::Housekeeping;
use crate::plan::{Plan, PlannedKind};
use crate::report::figure::{Figure, render_svg};
use crate::report::figures::{
    ChannelNames, TemperatureTrace, complete_temperature_profile, thermal_figures,
};
use crate::results::finite::first_non_finite;
use crate::results::{
    CampaignInfo, Failure, FrequencyResult, LinearResult, OffsetResult, Results, ThermalResult,
};
use crate::syntax::ThermalKind;

use crate::data::twin::TwinTruth;
use measure::{Measured, Outcome, measure};
pub use source::{SourceChoice, SourceProblem, open_source, read_twin, twin_contradiction};

/// Time spent per phase of a run \[s\]; data and analysis are summed over the steps, which run
/// in parallel, and the wall time of the parallel part is given beside them.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Timings {
    /// Reading and checking the campaign (filled by the caller, which does it).
    pub check_s: f64,
    /// Lowering it to a plan (filled by the caller).
    pub plan_s: f64,
    /// Reading or simulating the measurements, summed over steps.
    pub data_s: f64,
    /// Analysing them, summed over steps.
    pub analysis_s: f64,
    /// Wall time of the parallel measurement steps (and the prediction beside them).
    pub measurement_wall_s: f64,
    /// The thermal fits and every result's uncertainty parts.
    pub thermal_s: f64,
    /// Predicting every step's statistical part (beside the measurement steps, on the same
    /// workers), or reading it from the cache.
    pub prediction_s: f64,
    /// Whether the prediction was read from the cache.
    pub prediction_cached: bool,
    /// Filling the figures' data.
    pub figures_s: f64,
    /// Drawing the figures as SVG.
    pub render_s: f64,
    /// Rendering the report (Markdown and HTML).
    pub report_s: f64,
    /// Writing the outputs (filled by [`write::write_outputs`]'s caller).
    pub write_s: f64,
}

/// What a run reports while it works, for a progress bar or a log. Called from the workers,
/// so it must be `Sync`.
pub trait Progress: Sync {
    /// The measurement steps are about to run; `steps` of them.
    fn started(&self, _steps: usize) {}
    /// One measurement step has been computed (or has failed).
    fn step_done(&self, _id: &str) {}
    /// Every measurement step is done.
    fn finished(&self) {}
}

/// A [`Progress`] that reports nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl Progress for Silent {}

/// A figure of the report and its SVG, or why it could not be drawn.
#[derive(Debug, Clone)]
pub struct DrawnFigure {
    /// What the figure shows.
    pub figure: Figure,
    /// The SVG text, or why drawing failed.
    pub svg: Result<String, String>,
}

/// Everything one execution of a plan produced, in memory: nothing has been written.
#[derive(Debug, Clone)]
pub struct Run {
    /// The results, shaped like `results.json`.
    pub results: Results,
    /// The report's figures, in the order the report places them.
    pub figures: Vec<DrawnFigure>,
    /// The report as Markdown, figures referenced as `figures/<name>.svg`.
    pub report_md: String,
    /// The same report as one self-contained HTML page.
    pub report_html: String,
    /// Where the time went.
    pub timings: Timings,
    /// Whether the data were simulated rather than measured: by the twin as the run went, or
    /// read from files the twin wrote.
    pub simulated: bool,
}

impl Run {
    /// The figures that could be drawn, with their SVG.
    pub fn drawn(&self) -> impl Iterator<Item = (&Figure, &str)> {
        self.figures
            .iter()
            .filter_map(|f| f.svg.as_deref().ok().map(|svg| (&f.figure, svg)))
    }

    /// Number of steps computed without failure.
    pub fn computed(&self) -> usize {
        let r = &self.results;
        r.linear.len() + r.offset.len() + r.frequency.len() + r.thermal.len()
    }
}

/// The message of a step that panicked: a defect of fluxcamp, not of the data.
fn internal_error(panic: &(dyn std::any::Any + Send)) -> String {
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into());
    format!("internal error ({what}); this is a defect of fluxcamp, please report it with the data")
}

/// How a plan is executed, beyond its source.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExecuteOptions {
    /// Where predictions are cached ([`prediction`]); `None` predicts every time.
    pub prediction_cache: Option<std::path::PathBuf>,
}

/// Executes `plan` (lowered from the campaign whose file held `campaign_bytes`) against
/// `source`: every measurement step, the thermal fits, the figures and the report. `twin` is
/// the truth the source simulates from, where it does: its noise model gives every result its
/// predicted statistical part.
pub fn execute(
    plan: &Plan,
    campaign_bytes: &[u8],
    source: &dyn DataSource,
    twin: Option<&TwinTruth>,
    progress: &dyn Progress,
) -> Run {
    execute_with(
        plan,
        campaign_bytes,
        source,
        twin,
        progress,
        &ExecuteOptions::default(),
    )
}

/// [`execute`] with `options`: the same results, bytes for bytes, whatever they are.
pub fn execute_with(
    plan: &Plan,
    campaign_bytes: &[u8],
    source: &dyn DataSource,
    twin: Option<&TwinTruth>,
    progress: &dyn Progress,
    options: &ExecuteOptions,
) -> Run {
    let mut timings = Timings::default();
    let row_start = &plan.recordings.row_start_s;
    let channels = &ChannelNames::of(plan);
    let wall = Instant::now();
    progress.started(plan.steps.iter().filter(|s| s.file().is_some()).count());
    // The prediction needs the plan and the twin only: it runs beside the measurements.
    let (prediction, mut measured) = rayon::join(
        || {
            let started = Instant::now();
            let cache = options.prediction_cache.as_deref();
            (
                prediction::predicted_parts(plan, twin, cache),
                started.elapsed().as_secs_f64(),
            )
        },
        || -> Vec<Measured> {
            plan.steps
                .par_iter()
                .enumerate()
                .filter(|(_, s)| s.file().is_some())
                .map(|(i, step)| {
                    // A panic is a defect, but it fails its own step only: the others are
                    // written.
                    let measured = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        let figures = plan.reports_separately(step);
                        measure(i, step, figures, channels, source, row_start)
                    }))
                    .unwrap_or_else(|panic| Measured::failed(i, internal_error(panic.as_ref())));
                    progress.step_done(&step.id);
                    measured
                })
                .collect()
        },
    );
    let (prediction, prediction_s) = prediction;
    timings.prediction_s = prediction_s;
    timings.prediction_cached = prediction.cached;
    progress.finished();
    timings.measurement_wall_s = wall.elapsed().as_secs_f64();
    timings.data_s = measured.iter().map(|m| m.data_s).sum();
    timings.analysis_s = measured.iter().map(|m| m.analysis_s).sum();
    timings.figures_s = measured.iter().map(|m| m.figures_s).sum();
    let thermal_started = Instant::now();

    let mut results = Results {
        format: crate::results::run::RESULTS_FORMAT.into(),
        campaign: CampaignInfo {
            name: plan.name.clone(),
            document: plan.document.clone(),
            source_sha256: crate::data::fingerprint::sha256_hex(campaign_bytes),
            data_source: source.describe(),
            data_sha256: BTreeMap::new(),
            data: Some(source.provenance()),
            fluxcamp_version: env!("CARGO_PKG_VERSION").to_owned(),
        },
        linear: vec![],
        offset: vec![],
        frequency: vec![],
        thermal: vec![],
        failures: vec![],
        comparison: vec![],
        comparison_counts: None,
        noise_model: None,
        parts: plan
            .steps
            .iter()
            .filter(|s| s.part.sensor.is_some() || s.part.range.is_some() || s.part.mode.is_some())
            .map(|s| {
                let part = crate::results::PartResult {
                    sensor: s.part.sensor.clone(),
                    range: s.part.range.clone(),
                    mode: s.part.mode.clone(),
                    columns: s.part.reading.columns.clone(),
                    conversion_nt_per_count: s.part.reading.conversion_nt_per_count,
                };
                (s.id.clone(), part)
            })
            .collect(),
    };
    // The figures and traces move out of the steps; the outcomes stay for the thermal fits.
    let mut figures: Vec<Figure> = Vec::new();
    let mut traces: BTreeMap<String, TemperatureTrace> = BTreeMap::new();
    for m in &mut measured {
        figures.append(&mut m.figures);
        // A calibration over several runs: the first run under the step's id (the fits that
        // take it read that), every run in the campaign's temperature profile.
        let id = &plan.steps[m.index].id;
        for (k, t) in std::mem::take(&mut m.traces).into_iter().enumerate() {
            let key = if k == 0 {
                id.clone()
            } else {
                format!("{id} run {}", k + 1)
            };
            traces.insert(key, t);
        }
    }
    let mut by_id: BTreeMap<&str, &Result<Outcome, String>> = BTreeMap::new();
    let mut means: BTreeMap<&str, &housekeeping::Means> = BTreeMap::new();
    for Measured {
        index,
        outcome,
        digests,
        housekeeping: step_means,
        ..
    } in &measured
    {
        let step = &plan.steps[*index];
        let file = step.file().unwrap_or_default();
        for (file, d) in digests {
            results.campaign.data_sha256.insert(file.clone(), d.clone());
        }
        by_id.insert(step.id.as_str(), outcome);
        means.insert(step.id.as_str(), step_means);
        let read = housekeeping::read(step_means);
        match outcome {
            Ok(Outcome::Linear(fit, position, runs)) => results.linear.push(LinearResult {
                housekeeping_temperature_c: read,
                runs: runs.clone(),
                ..LinearResult::new(
                    &step.id,
                    file,
                    Some(
                        position
                            .parse::<i64>()
                            .map_or_else(|_| serde_json::json!(position), |p| serde_json::json!(p)),
                    ),
                    fit,
                )
            }),
            Ok(Outcome::Offset(fit)) => results.offset.push(OffsetResult {
                housekeeping_temperature_c: read,
                ..OffsetResult::new(&step.id, file, fit)
            }),
            Ok(Outcome::Frequency(fit)) => results.frequency.push(FrequencyResult {
                housekeeping_temperature_c: read,
                ..FrequencyResult::new(&step.id, file, fit)
            }),
            Err(e) => results.failures.push(Failure {
                step: step.id.clone(),
                file: Some(file.to_string()),
                error: e.clone(),
            }),
        }
    }
    for step in &plan.steps {
        let PlannedKind::Thermal {
            kind,
            inputs,
            order,
            against,
        } = &step.kind
        else {
            continue;
        };
        let temperatures = against
            .as_ref()
            .map(|h| (h, housekeeping::temperatures(inputs, h, &means)));
        let fitted = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let against = temperatures.as_ref().map(|(h, t)| (*h, t));
            fit_thermal(&step.id, *kind, inputs, *order, &by_id, against)
        }))
        .unwrap_or_else(|panic| Err(internal_error(panic.as_ref())))
        .and_then(|r| match first_non_finite(&r) {
            Some(path) => Err(format!(
                "the fit gave a number that is not finite ({path}); nothing of this step is written"
            )),
            None => Ok(r),
        });
        match fitted {
            Ok(r) => results.thermal.push(r),
            Err(e) => results.failures.push(Failure {
                step: step.id.clone(),
                file: None,
                error: e,
            }),
        }
    }
    uncertainty::attach(plan, twin, prediction.parts.as_ref(), &mut results);
    timings.thermal_s = thermal_started.elapsed().as_secs_f64();
    match serde_json::to_value(&results) {
        Ok(json) => {
            results.comparison = crate::results::comparison::compare(&plan.steps, &json, twin);
            results.comparison_counts = (!results.comparison.is_empty())
                .then(|| crate::results::comparison::counts(&results.comparison));
        }
        Err(e) => results.failures.push(Failure {
            step: "comparison".into(),
            file: None,
            error: format!("the results could not be compared with the printed values: {e}"),
        }),
    }
    let figures_started = Instant::now();
    for thermal in &results.thermal {
        figures.extend(thermal_figures(plan, thermal, &results, &traces));
    }
    if !traces.is_empty() {
        figures.push(complete_temperature_profile(plan, &traces));
    }
    timings.figures_s += figures_started.elapsed().as_secs_f64();
    let render_started = Instant::now();
    let figures: Vec<DrawnFigure> = figures
        .into_par_iter()
        .map(|figure| {
            let svg =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| render_svg(&figure)))
                    .unwrap_or_else(|panic| Err(internal_error(panic.as_ref())));
            DrawnFigure { figure, svg }
        })
        .collect();
    timings.render_s = render_started.elapsed().as_secs_f64();

    let report_started = Instant::now();
    let index: Vec<(&str, &str)> = figures
        .iter()
        .filter(|f| f.svg.is_ok())
        .map(|f| (f.figure.name.as_str(), f.figure.caption.as_str()))
        .collect();
    let report_md = crate::report::markdown::render_markdown(plan, &results, &index);
    let svgs: BTreeMap<String, &str> = figures
        .iter()
        .filter_map(|f| {
            let svg = f.svg.as_deref().ok()?;
            Some((format!("figures/{}.svg", f.figure.name), svg))
        })
        .collect();
    // Simulated by the source (twin), or read from files the twin wrote.
    let results_simulated = results
        .campaign
        .data
        .as_ref()
        .is_some_and(crate::data::Provenance::is_simulated);
    let banner = match &results.campaign.data {
        Some(crate::data::source::Provenance::Twin { seed, .. }) => Some(format!(
            "SIMULATED DATA: digital twin, seed {seed}; this report calibrates no instrument"
        )),
        Some(p @ crate::data::source::Provenance::SimulatedFiles { .. }) => Some(format!(
            "SIMULATED DATA: files written by the {}; this report calibrates no instrument",
            p.simulated_by().unwrap_or_default()
        )),
        _ => None,
    };
    let running_header = format!(
        "{} · reproduced by fluxcamp",
        plan.document.as_deref().unwrap_or(&plan.name)
    );
    let report_html = crate::report::html::render_html(
        &plan.name,
        &report_md,
        &svgs,
        banner.as_deref(),
        &running_header,
    );
    timings.report_s = report_started.elapsed().as_secs_f64();
    Run {
        results,
        figures,
        report_md,
        report_html,
        timings,
        simulated: results_simulated,
    }
}

/// One thermal fit over the outcomes of its inputs; an input that failed or has no result is
/// handed to the fit as a failure, which names it among the dropped inputs.
fn fit_thermal(
    id: &str,
    kind: ThermalKind,
    inputs: &[String],
    order: usize,
    by_id: &BTreeMap<&str, &Result<Outcome, String>>,
    against: Option<(&Housekeeping, &housekeeping::Temperatures)>,
) -> Result<ThermalResult, String> {
    let missing = |input: &String| format!("step {input} has no result");
    // Against a housekeeping channel: each input at its mean there, or dropped without one.
    // `None`: the fit is against the sensor's own temperature.
    let temperature = |id: &str| -> Result<Option<f64>, String> {
        match against {
            None => Ok(None),
            Some((_, t)) => t
                .get(id)
                .cloned()
                .unwrap_or_else(|| Err("it has no reading".to_owned()))
                .map(Some),
        }
    };
    // An input without its reading was dropped above; NaN would fail the fit, never pass.
    let read = |id: &str, sensor_c: f64| match temperature(id) {
        Ok(Some(t)) => t,
        Ok(None) => sensor_c,
        Err(_) => f64::NAN,
    };
    fn with_temperature<T>(
        ins: Vec<(String, Result<T, String>)>,
        temperature: impl Fn(&str) -> Result<Option<f64>, String>,
    ) -> Vec<(String, Result<T, String>)> {
        ins.into_iter()
            .map(|(id, r)| {
                let r = r.and_then(|v| temperature(&id).map(|_| v));
                (id, r)
            })
            .collect()
    }
    /// Each input's outcome of one kind, or why it has none.
    fn gather<'a, T>(
        inputs: &[String],
        by_id: &BTreeMap<&str, &'a Result<Outcome, String>>,
        missing: impl Fn(&String) -> String,
        pick: impl Fn(&'a Outcome) -> Option<T>,
    ) -> Vec<(String, Result<T, String>)> {
        inputs
            .iter()
            .map(|input| {
                let r = match by_id.get(input.as_str()) {
                    Some(Ok(outcome)) => pick(outcome).ok_or_else(|| missing(input)),
                    Some(Err(e)) => Err(e.clone()),
                    None => Err(missing(input)),
                };
                (input.clone(), r)
            })
            .collect()
    }
    let fitted = match kind {
        ThermalKind::Linear => {
            let ins = gather(inputs, by_id, missing, |o| match o {
                Outcome::Linear(fit, ..) => Some(fit.as_ref()),
                _ => None,
            });
            let ins = with_temperature(ins, temperature);
            thermal_linear_at(&ins, order, |i, c| read(i, c.mean_sensor_temperature_c))
                .map(|t| ThermalResult::linear(id, &t))
        }
        ThermalKind::Offset => {
            let ins = gather(inputs, by_id, missing, |o| match o {
                Outcome::Offset(fit) => Some(fit.as_ref()),
                _ => None,
            });
            let ins = with_temperature(ins, temperature);
            thermal_offset_at(&ins, order, |i, c| read(i, c.mean_sensor_temperature_c))
                .map(|t| ThermalResult::offset(id, &t))
        }
        ThermalKind::Frequency => {
            let ins = gather(inputs, by_id, missing, |o| match o {
                Outcome::Frequency(fit) => Some(FrequencyStepSummary::of(fit.as_ref())),
                _ => None,
            });
            let ins = ins
                .into_iter()
                .map(|(i, r)| (i, r.and_then(|s| s)))
                .collect();
            let ins: Vec<_> = with_temperature(ins, temperature)
                .into_iter()
                .map(|(i, r)| {
                    let r = r.map(|s| FrequencyStepSummary {
                        mean_sensor_temperature_c: read(&i, s.mean_sensor_temperature_c),
                        ..s
                    });
                    (i, r)
                })
                .collect();
            thermal_frequency(&ins, order).map(|t| ThermalResult::frequency(id, &t))
        }
    };
    fitted
        .map(|mut r| {
            r.temperature_channel = against.map(|(h, _)| h.channel.clone());
            r.temperature_column = against.map(|(h, _)| h.column.clone());
            r
        })
        .map_err(|e| e.to_string())
}
