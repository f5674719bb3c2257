//! `fluxcamp run CAMPAIGN`: check, plan and compute a campaign on its data (files under a data
//! root or the digital twin), and write `results.json` and one parameter file per step.
//!
//! Exit status: 0 every step computed, 3 some failed (the others are written, and the
//! failures listed), 1 the campaign does not check, 2 a usage or I/O error.

use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::data::twin::campaign::campaign_setups;
use crate::data::twin::{TwinSource, TwinTruth};
use crate::data::{DataRoot, DataSource};
use crate::engine::frequency::{FrequencyAnalysis, analyse_frequency};
use crate::engine::thermal::{
    FrequencyStepSummary, thermal_frequency, thermal_linear, thermal_offset,
};
use crate::engine::{LinearCalibration, OffsetCalibration, calibrate_linear, calibrate_offset};
use crate::plan::{Plan, PlannedKind, PlannedStep};
use crate::report::figure::{Figure, render_svg};
use crate::report::figures::{
    TemperatureTrace, complete_temperature_profile, frequency_figures, linear_figures,
    offset_figures, thermal_figures,
};
use crate::report::results::{
    CampaignInfo, Failure, FrequencyResult, LinearResult, OffsetResult, Results, ThermalResult,
};
use crate::syntax::Campaign;
use crate::syntax::ThermalKind;

/// Arguments of `fluxcamp run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The campaign (`.camp`).
    #[arg(value_name = "CAMPAIGN")]
    pub campaign: PathBuf,
    /// Read measurement files under this data root instead of the campaign's source.
    #[arg(long, value_name = "DIR", conflicts_with = "twin")]
    pub data: Option<PathBuf>,
    /// Simulate with this twin truth instead of the campaign's source.
    #[arg(long, value_name = "TWIN")]
    pub twin: Option<PathBuf>,
    /// Seed of the twin.
    #[arg(long, default_value_t = 2014)]
    pub seed: u64,
    /// Output directory; default `out/<campaign file stem>/`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (results are identical for every number).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print the time spent in each phase (parse and check, plan, data, analysis, write).
    #[arg(long)]
    pub timings: bool,
}

/// Time spent per phase of a run \[s\]; data and analysis are summed over the steps, which run
/// in parallel, and the wall time of the parallel part is given beside them.
#[derive(Debug, Default, Clone, Copy)]
struct Timings {
    check_s: f64,
    plan_s: f64,
    data_s: f64,
    analysis_s: f64,
    measurement_wall_s: f64,
    thermal_s: f64,
    figures_s: f64,
    render_s: f64,
    write_s: f64,
}

/// One measurement step computed: its outcome, the fingerprint of its file, and the time
/// spent reading and analysing it \[s\].
struct Measured {
    index: usize,
    outcome: Result<Outcome, String>,
    digest: Option<String>,
    /// The step's figures (steps with a section of their own) and its temperature trace.
    figures: Vec<Figure>,
    trace: Option<TemperatureTrace>,
    data_s: f64,
    analysis_s: f64,
    figures_s: f64,
}

/// The result of one measurement step.
enum Outcome {
    Linear(Box<LinearCalibration>, String),
    Offset(Box<OffsetCalibration>),
    Frequency(Box<FrequencyAnalysis>),
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let temporary = path.with_extension("partial");
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// A JSON value as TOML: nulls are dropped from tables and written as "" in arrays.
fn json_to_toml(value: &serde_json::Value) -> Option<toml::Value> {
    use serde_json::Value as J;
    Some(match value {
        J::Null => return None,
        J::Bool(b) => toml::Value::Boolean(*b),
        J::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(0.0)),
        },
        J::String(s) => toml::Value::String(s.clone()),
        J::Array(items) => toml::Value::Array(
            items
                .iter()
                .map(|v| json_to_toml(v).unwrap_or_else(|| toml::Value::String(String::new())))
                .collect(),
        ),
        J::Object(map) => toml::Value::Table(
            map.iter()
                .filter_map(|(k, v)| Some((k.clone(), json_to_toml(v)?)))
                .collect(),
        ),
    })
}

/// Runs `fluxcamp run`, reporting to `err`; returns the exit status.
pub fn run_to(args: &RunArgs, err: &mut dyn Write) -> u8 {
    let started = Instant::now();
    let mut timings = Timings::default();
    let name = args.campaign.display().to_string();
    let loaded = match super::load_checked_campaign(&args.campaign, "nothing computed", err) {
        Ok(l) => l,
        Err(status) => return status,
    };
    timings.check_s = started.elapsed().as_secs_f64();
    let (bytes, campaign) = (&loaded.bytes, &loaded.campaign);
    let phase = Instant::now();
    let plan = match super::plan_or_report(campaign, err) {
        Ok(p) => p,
        Err(status) => return status,
    };
    timings.plan_s = phase.elapsed().as_secs_f64();
    let base = args.campaign.parent().unwrap_or(Path::new("."));
    let declared: BTreeSet<i64> = campaign
        .positions
        .iter()
        .filter_map(|p| p.name.value.parse().ok())
        .collect();
    let source: Box<dyn DataSource> = match (&args.data, &args.twin, &plan.data, &plan.twin) {
        (Some(dir), _, _, _) => Box::new(DataRoot::new(dir).with_declared_positions(declared)),
        (None, twin, data, named_twin)
            if twin.is_some() || (data.is_none() && named_twin.is_some()) =>
        {
            let path = twin
                .clone()
                .unwrap_or_else(|| base.join(named_twin.as_deref().unwrap_or_default()));
            let truth = match std::fs::read_to_string(&path)
                .map_err(|e| e.to_string())
                .and_then(|t| TwinTruth::from_toml(&t).map_err(|e| e.to_string()))
            {
                Ok(t) => t,
                Err(e) => {
                    let _ = writeln!(err, "error: twin {}: {e}", path.display());
                    return 2;
                }
            };
            let setups = campaign_setups(campaign, &truth).setups;
            Box::new(TwinSource::new(truth, args.seed, setups))
        }
        (None, _, Some(data), _) => {
            Box::new(DataRoot::new(base.join(data)).with_declared_positions(declared))
        }
        _ => {
            let _ = writeln!(
                err,
                "error: {name} names no data source; give --data DIR or --twin TWIN"
            );
            return 2;
        }
    };
    let out_dir = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .campaign
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "campaign".into());
        PathBuf::from("out").join(stem)
    });
    // Outputs never go into the folders the run reads: the data root, and the campaign's
    // folder unless that is the working directory itself.
    let data_root = match (&args.data, &args.twin, &plan.data) {
        (Some(dir), _, _) => Some(dir.clone()),
        (None, None, Some(dir)) => Some(base.join(dir)),
        _ => None,
    };
    if let Some(dir) = data_root.as_ref().filter(|d| !d.is_dir()) {
        let _ = writeln!(
            err,
            "error: the data root {} is not a folder; give --data the folder that holds the measurement files",
            dir.display()
        );
        return 2;
    }
    let campaign_dir = (!base.as_os_str().is_empty()).then(|| base.to_path_buf());
    for (what, dir) in [
        ("data root", data_root),
        ("campaign's folder", campaign_dir),
    ] {
        let Some(dir) = dir else { continue };
        if is_within(&out_dir, &dir)
            && !(what == "campaign's folder" && is_within(Path::new("."), &dir))
        {
            let _ = writeln!(
                err,
                "error: the output folder {} is inside the {what} {}; give --out a folder outside it",
                out_dir.display(),
                dir.display()
            );
            return 2;
        }
    }

    let computed = match args.jobs {
        Some(jobs) => match rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
        {
            Ok(pool) => {
                pool.install(|| compute(campaign, &plan, source.as_ref(), bytes, &mut timings))
            }
            Err(e) => {
                let _ = writeln!(err, "error: cannot start {jobs} workers: {e}");
                return 2;
            }
        },
        None => compute(campaign, &plan, source.as_ref(), bytes, &mut timings),
    };
    let Computed { results, figures } = computed;
    let phase = Instant::now();

    // Outputs, each written atomically: results.json, the figures, report.md, report.html and
    // one parameter file per step.
    let json = match serde_json::to_string_pretty(&results) {
        Ok(j) => j + "\n",
        Err(e) => {
            let _ = writeln!(err, "error: cannot serialise the results: {e}");
            return 2;
        }
    };
    let write =
        |path: PathBuf, bytes: &[u8], err: &mut dyn Write| match write_atomically(&path, bytes) {
            Ok(()) => true,
            Err(e) => {
                let _ = writeln!(err, "error: cannot write {}: {e}", path.display());
                false
            }
        };
    if !write(out_dir.join("results.json"), json.as_bytes(), err) {
        return 2;
    }
    let figures_dir = out_dir.join("figures");
    let mut drawn: Vec<(&Figure, &str)> = Vec::new();
    for (figure, svg) in &figures {
        match svg {
            Ok(svg) => {
                if !write(
                    figures_dir.join(format!("{}.svg", figure.name)),
                    svg.as_bytes(),
                    err,
                ) {
                    return 2;
                }
                drawn.push((figure, svg));
            }
            Err(e) => {
                let _ = writeln!(
                    err,
                    "warning: figure {} could not be drawn: {e}",
                    figure.name
                );
            }
        }
    }
    remove_stale_figures(&figures_dir, &drawn, err);
    let index: Vec<(&str, &str)> = drawn
        .iter()
        .map(|(f, _)| (f.name.as_str(), f.caption.as_str()))
        .collect();
    let report = crate::report::markdown::render_markdown(campaign, &plan, &results, &index);
    if !write(out_dir.join("report.md"), report.as_bytes(), err) {
        return 2;
    }
    let svgs: BTreeMap<String, &str> = drawn
        .iter()
        .map(|(f, svg)| (format!("figures/{}.svg", f.name), *svg))
        .collect();
    let page = crate::report::html::render_html(&plan.name, &report, &svgs);
    if !write(out_dir.join("report.html"), page.as_bytes(), err) {
        return 2;
    }
    let mut parameter_files = 0;
    let entries: Vec<(String, serde_json::Value)> = results
        .linear
        .iter()
        .map(|r| (r.id.clone(), serde_json::to_value(r)))
        .chain(
            results
                .offset
                .iter()
                .map(|r| (r.id.clone(), serde_json::to_value(r))),
        )
        .chain(
            results
                .frequency
                .iter()
                .map(|r| (r.id.clone(), serde_json::to_value(r))),
        )
        .chain(
            results
                .thermal
                .iter()
                .map(|r| (r.id.clone(), serde_json::to_value(r))),
        )
        .filter_map(|(id, v)| Some((id, v.ok()?)))
        .collect();
    for (id, value) in entries {
        let step = plan.steps.iter().find(|s| s.id == id);
        let file_name = step
            .and_then(|s| s.parameter_file.as_deref())
            .map(|p| Path::new(p).with_extension("toml"))
            .unwrap_or_else(|| PathBuf::from(format!("{id}.toml")));
        let Some(table) = json_to_toml(&value) else {
            continue;
        };
        let text = format!(
            "# fluxcamp calibration parameters of step `{id}`{}\n# Vectors are [x, y, z] in sensor coordinates; matrices row-major; polynomials ascending in T [°C].\n{}",
            step.and_then(|s| s.section.as_deref())
                .map(|s| format!(" (report section {s})"))
                .unwrap_or_default(),
            toml::to_string(&table).unwrap_or_default()
        );
        if !write(
            out_dir.join("parameters").join(&file_name),
            text.as_bytes(),
            err,
        ) {
            return 2;
        }
        parameter_files += 1;
    }
    timings.write_s = phase.elapsed().as_secs_f64();
    if args.timings {
        let ms = |s: f64| format!("{:.1} ms", s * 1e3);
        let workers = args.jobs.unwrap_or_else(rayon::current_num_threads);
        let _ = writeln!(
            err,
            "timings: parse and check {}, plan {}, {} {} and analysis {} (summed over steps; \
             {} wall on {workers} workers), thermal fits {}, figures: data {} and render {} \
             ({} figures), write {}, total {}",
            ms(timings.check_s),
            ms(timings.plan_s),
            if source.simulates() {
                "simulate"
            } else {
                "read"
            },
            ms(timings.data_s),
            ms(timings.analysis_s),
            ms(timings.measurement_wall_s),
            ms(timings.thermal_s),
            ms(timings.figures_s),
            ms(timings.render_s),
            drawn.len(),
            ms(timings.write_s),
            ms(started.elapsed().as_secs_f64())
        );
    }
    for f in &results.failures {
        let _ = writeln!(
            err,
            "failed {}{}: {}",
            f.step,
            f.file
                .as_deref()
                .map(|x| format!(" ({x})"))
                .unwrap_or_default(),
            f.error
        );
    }
    let computed = results.linear.len()
        + results.offset.len()
        + results.frequency.len()
        + results.thermal.len();
    let _ = writeln!(
        err,
        "computed {computed} of {} steps from {}; wrote {}, report.md, report.html, {} figures and {parameter_files} parameter files",
        plan.steps.len(),
        results.campaign.data_source,
        out_dir.join("results.json").display(),
        drawn.len()
    );
    if results.failures.is_empty() { 0 } else { 3 }
}

/// Reads and analyses the file of one measurement step, and draws its figures while its
/// samples are in memory.
fn measure(
    index: usize,
    step: &PlannedStep,
    source: &dyn DataSource,
    row_start: &BTreeMap<&str, f64>,
) -> Measured {
    let file = step.file().unwrap_or_default();
    let load_started = Instant::now();
    let loaded = source.load_with_fingerprint(file);
    let data_s = load_started.elapsed().as_secs_f64();
    let (samples, digest) = match loaded {
        Ok(l) => l,
        Err(e) => {
            return Measured {
                index,
                outcome: Err(e.to_string()),
                digest: None,
                figures: Vec::new(),
                trace: None,
                data_s,
                analysis_s: 0.0,
                figures_s: 0.0,
            };
        }
    };
    let analysis_started = Instant::now();
    let outcome = match &step.kind {
        PlannedKind::Linear {
            position,
            r_nom,
            options,
            ..
        } => calibrate_linear(&samples, r_nom, options)
            .map(|r| Outcome::Linear(Box::new(r), position.clone())),
        PlannedKind::Offset {
            pairs,
            mappings,
            options,
            ..
        } => calibrate_offset(&samples, pairs, mappings, options)
            .map(|r| Outcome::Offset(Box::new(r))),
        PlannedKind::Frequency { options, .. } => {
            analyse_frequency(&samples, options).map(|r| Outcome::Frequency(Box::new(r)))
        }
        PlannedKind::Thermal { .. } => unreachable_thermal(),
    }
    .map_err(|e| e.to_string());
    let analysis_s = analysis_started.elapsed().as_secs_f64();
    let figures_started = Instant::now();
    let trace = row_start
        .get(file)
        .map(|start_s| TemperatureTrace::new(*start_s, &samples));
    let figures = match (&outcome, &step.kind) {
        _ if !step.has_own_section() => Vec::new(),
        (Ok(Outcome::Linear(fit, _)), PlannedKind::Linear { options, .. }) => {
            linear_figures(&step.id, &samples, fit, options)
        }
        (Ok(Outcome::Offset(_)), _) => offset_figures(&step.id, &samples),
        (Ok(Outcome::Frequency(fit)), _) => frequency_figures(&step.id, &samples, fit),
        _ => Vec::new(),
    };
    Measured {
        index,
        outcome,
        digest,
        figures,
        trace,
        data_s,
        analysis_s,
        figures_s: figures_started.elapsed().as_secs_f64(),
    }
}

/// What a run computed: the results, and the report's figures drawn as SVG (or why one could
/// not be drawn).
struct Computed {
    results: Results,
    figures: Vec<(Figure, Result<String, String>)>,
}

/// Computes every step of `plan`: the measurement steps in parallel (each result depends on
/// its own file only, so the order of work does not change a bit), then the thermal fits.
fn compute(
    campaign: &Campaign,
    plan: &Plan,
    source: &dyn DataSource,
    campaign_bytes: &[u8],
    timings: &mut Timings,
) -> Computed {
    let row_start = campaign.row_start_s();
    let row_start = &row_start;
    let wall = Instant::now();
    let progress = super::progress_bar(plan.steps.iter().filter(|s| s.file().is_some()).count());
    let mut measured: Vec<Measured> = plan
        .steps
        .par_iter()
        .enumerate()
        .filter(|(_, s)| s.file().is_some())
        .map(|(i, step)| {
            let measured = measure(i, step, source, row_start);
            progress.inc(1);
            measured
        })
        .collect();
    progress.finish_and_clear();
    timings.measurement_wall_s = wall.elapsed().as_secs_f64();
    timings.data_s = measured.iter().map(|m| m.data_s).sum();
    timings.analysis_s = measured.iter().map(|m| m.analysis_s).sum();
    timings.figures_s = measured.iter().map(|m| m.figures_s).sum();
    let thermal_started = Instant::now();

    let mut results = Results {
        format: "fluxcamp-results/1".into(),
        campaign: CampaignInfo {
            name: plan.name.clone(),
            document: plan.document.clone(),
            source_sha256: sha256_hex(campaign_bytes),
            data_source: source.describe(),
            data_sha256: BTreeMap::new(),
        },
        linear: vec![],
        offset: vec![],
        frequency: vec![],
        thermal: vec![],
        failures: vec![],
    };
    // The figures and traces move out of the steps; the outcomes stay for the thermal fits.
    let mut figures: Vec<Figure> = Vec::new();
    let mut traces: BTreeMap<String, TemperatureTrace> = BTreeMap::new();
    for m in &mut measured {
        figures.append(&mut m.figures);
        if let Some(t) = m.trace.take() {
            traces.insert(plan.steps[m.index].id.clone(), t);
        }
    }
    let mut by_id: BTreeMap<&str, &Result<Outcome, String>> = BTreeMap::new();
    for Measured {
        index,
        outcome,
        digest,
        ..
    } in &measured
    {
        let step = &plan.steps[*index];
        let file = step.file().unwrap_or_default();
        if let Some(d) = digest {
            results
                .campaign
                .data_sha256
                .insert(file.to_string(), d.clone());
        }
        by_id.insert(step.id.as_str(), outcome);
        match outcome {
            Ok(Outcome::Linear(fit, position)) => results.linear.push(LinearResult::new(
                &step.id,
                file,
                Some(
                    position
                        .parse::<i64>()
                        .map_or_else(|_| serde_json::json!(position), |p| serde_json::json!(p)),
                ),
                fit,
            )),
            Ok(Outcome::Offset(fit)) => results.offset.push(OffsetResult::new(&step.id, file, fit)),
            Ok(Outcome::Frequency(fit)) => results
                .frequency
                .push(FrequencyResult::new(&step.id, file, fit)),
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
        } = &step.kind
        else {
            continue;
        };
        let missing = |id: &String| format!("step {id} has no result");
        let fitted = match kind {
            ThermalKind::Linear => {
                let ins: Vec<(String, Result<&LinearCalibration, String>)> = inputs
                    .iter()
                    .map(|id| {
                        let r = match by_id.get(id.as_str()) {
                            Some(Ok(Outcome::Linear(fit, _))) => Ok(fit.as_ref()),
                            Some(Err(e)) => Err(e.clone()),
                            _ => Err(missing(id)),
                        };
                        (id.clone(), r)
                    })
                    .collect();
                thermal_linear(&ins, *order).map(|t| ThermalResult::linear(&step.id, &t))
            }
            ThermalKind::Offset => {
                let ins: Vec<(String, Result<&OffsetCalibration, String>)> = inputs
                    .iter()
                    .map(|id| {
                        let r = match by_id.get(id.as_str()) {
                            Some(Ok(Outcome::Offset(fit))) => Ok(fit.as_ref()),
                            Some(Err(e)) => Err(e.clone()),
                            _ => Err(missing(id)),
                        };
                        (id.clone(), r)
                    })
                    .collect();
                thermal_offset(&ins, *order).map(|t| ThermalResult::offset(&step.id, &t))
            }
            ThermalKind::Frequency => {
                let ins: Vec<(String, Result<FrequencyStepSummary, String>)> = inputs
                    .iter()
                    .map(|id| {
                        let r = match by_id.get(id.as_str()) {
                            Some(Ok(Outcome::Frequency(fit))) => {
                                Ok(FrequencyStepSummary::from(fit.as_ref()))
                            }
                            Some(Err(e)) => Err(e.clone()),
                            _ => Err(missing(id)),
                        };
                        (id.clone(), r)
                    })
                    .collect();
                thermal_frequency(&ins, *order).map(|t| ThermalResult::frequency(&step.id, &t))
            }
        };
        match fitted {
            Ok(r) => results.thermal.push(r),
            Err(e) => results.failures.push(Failure {
                step: step.id.clone(),
                file: None,
                error: e.to_string(),
            }),
        }
    }
    timings.thermal_s = thermal_started.elapsed().as_secs_f64();
    let figures_started = Instant::now();
    for thermal in &results.thermal {
        figures.extend(thermal_figures(campaign, thermal, &results, &traces));
    }
    if !traces.is_empty() {
        figures.push(complete_temperature_profile(campaign, &traces));
    }
    timings.figures_s += figures_started.elapsed().as_secs_f64();
    let render_started = Instant::now();
    let figures = figures
        .into_par_iter()
        .map(|figure| {
            let svg = render_svg(&figure);
            (figure, svg)
        })
        .collect();
    timings.render_s = render_started.elapsed().as_secs_f64();
    Computed { results, figures }
}

/// `path` with every existing leading part resolved (symbolic links, `.` and `..`), so that two
/// spellings of one folder compare equal even before the last parts exist.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(real) = existing.canonicalize() {
            let mut out = real;
            for part in rest.iter().rev() {
                out.push(part);
            }
            return out;
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// Whether `path` is `dir` or lies inside it.
fn is_within(path: &Path, dir: &Path) -> bool {
    resolved(path).starts_with(resolved(dir))
}

/// Removes the SVG files under `dir` that this run did not draw, so that the figures folder
/// shows this run and nothing older.
fn remove_stale_figures(dir: &Path, drawn: &[(&Figure, &str)], err: &mut dyn Write) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let current: BTreeSet<String> = drawn
        .iter()
        .map(|(f, _)| format!("{}.svg", f.name))
        .collect();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".svg") && !current.contains(&name) {
            if let Err(e) = std::fs::remove_file(entry.path()) {
                let _ = writeln!(err, "warning: cannot remove the old figure {name}: {e}");
            }
        }
    }
}

/// Thermal steps read no file; the caller filters them out before this point.
fn unreachable_thermal() -> Result<Outcome, crate::engine::EngineError> {
    Err(crate::engine::EngineError::InvalidArgument(
        "a thermal step reads no file".into(),
    ))
}
