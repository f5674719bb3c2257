//! `fluxcamp plan CAMPAIGN`: the steps a run would compute, with every input resolved and the
//! dependencies explicit. Nothing is read or computed.
//!
//! Exit status: 0 printed, 1 the campaign does not check, 2 a usage or I/O error.

use std::io::Write;
use std::path::PathBuf;

/// Output format of `fluxcamp plan`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanFormat {
    /// A readable tree.
    Text,
    /// One JSON object with the list of steps.
    Json,
}

/// Arguments of `fluxcamp plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// The campaign (`.camp`); `-` for standard input (its sources are named relative to the
    /// current folder).
    #[arg(value_name = "CAMPAIGN")]
    pub campaign: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = PlanFormat::Text)]
    pub format: PlanFormat,
    /// Predict each step's statistical 1σ from its design and the noise model (the twin
    /// truth's, changed by `--noise`), before anything is measured.
    #[arg(long)]
    pub predict: bool,
    /// "What if" for `--predict`: noise-model values that replace the default's, as TOML
    /// (`--noise 'white_ent = 0.01'`) or a TOML file of them. Keys: white_ent, pink_corner_hz,
    /// field_ent, field_reference_nt, field_exponent, field_correlation_s, drift_nt,
    /// turn_disturbance_ent, turn_disturbance_s, phase_wander_rad, phase_wander_correlation_s,
    /// run_scatter_sigma, run_scatter_misalignment_deg.
    #[arg(long, value_name = "TOML", requires = "predict")]
    pub noise: Option<String>,
}

/// The prediction of `plan` for `fluxcamp plan --predict`, or the message why there is none.
fn prediction(
    args: &PlanArgs,
    plan: &crate::plan::Plan,
) -> Result<
    (
        crate::plan::predict::Prediction,
        Option<crate::data::twin::TwinTruth>,
    ),
    String,
> {
    let truth = match &plan.twin {
        Some(twin) => {
            let path = args
                .campaign
                .parent()
                .unwrap_or(std::path::Path::new("."))
                .join(twin);
            Some(
                crate::interpret::source::read_twin(&path)
                    .map_err(|e| format!("{e}: its noise model is the prediction's default"))?,
            )
        }
        None => None,
    };
    let change = args
        .noise
        .as_deref()
        .map(crate::plan::noise::NoiseChange::read)
        .transpose()?;
    let (noise, source) = crate::plan::noise::noise_for(plan, truth.as_ref(), change.as_ref())?;
    let prediction = crate::plan::predict::predict(plan, truth.as_ref(), noise, source);
    Ok((prediction, truth))
}

/// Runs `fluxcamp plan`, printing to `out` and problems to `err`; returns the exit status.
pub fn run_to(args: &PlanArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    // A plan reads nothing, so its sources need not exist yet.
    let uses = super::common::UsesSources {
        data: false,
        twin: false,
    };
    let loaded = match super::common::load_checked_campaign(&args.campaign, uses, "no plan", err) {
        Ok(l) => l,
        Err(status) => return status,
    };
    let campaign = &loaded.campaign;
    let plan = match super::common::plan_or_report(campaign, err) {
        Ok(p) => p,
        Err(status) => return status,
    };
    let source = match (&plan.data, &plan.twin) {
        (Some(d), _) => format!("data root {d}"),
        (None, Some(t)) => format!("twin {t}"),
        (None, None) => "no data source".to_string(),
    };
    let (prediction, truth) = match args.predict.then(|| prediction(args, &plan)).transpose() {
        Ok(Some((p, t))) => (Some(p), t),
        Ok(None) => (None, None),
        Err(message) => {
            let _ = writeln!(err, "error: {message}");
            return 2;
        }
    };
    // What only a prediction can say about the design: on stderr as warnings, in the JSON
    // as `design`.
    let text = String::from_utf8_lossy(&loaded.bytes).into_owned();
    let design = prediction.as_ref().map_or_else(Vec::new, |p| {
        crate::check::design::prediction_diagnostics(&text, campaign, &plan, p, truth.as_ref())
    });
    if args.format == PlanFormat::Text && !design.is_empty() {
        let name = super::common::input_name(&args.campaign);
        let renderer = crate::diagnostic::render::Renderer::new(&name, &text);
        let style = crate::diagnostic::render::Style {
            width: 100,
            colour: super::colour::stderr_colour(),
        };
        for d in &design {
            let _ = writeln!(err, "{}", renderer.human(d, style));
        }
    }
    let written = match args.format {
        PlanFormat::Json => {
            let mut value = serde_json::json!({
                "campaign": plan.name,
                "document": plan.document,
                "source": source,
                "steps": plan.steps.iter().map(|s| s.view()).collect::<Vec<_>>(),
            });
            value["timeline"] = serde_json::json!(crate::plan::timeline::timeline(&plan));
            if let Some(prediction) = &prediction {
                value["noise"] = serde_json::json!({
                    "model": prediction.noise,
                    "from": prediction.noise_source,
                });
                value["design"] = serde_json::json!(
                    design
                        .iter()
                        .map(|d| serde_json::json!({
                            "code": d.code,
                            "severity": d.severity.as_str(),
                            "message": d.message,
                            "labels": d.labels.iter().map(|l| l.text.clone()).collect::<Vec<_>>(),
                            "help": d.help,
                        }))
                        .collect::<Vec<_>>()
                );
                if let Some(steps) = value["steps"].as_array_mut() {
                    for (step, predicted) in steps.iter_mut().zip(&prediction.steps) {
                        match (&predicted.predicted, &predicted.not_predicted) {
                            (Some(p), _) => {
                                step["predicted"] = serde_json::json!(p);
                                let parts = &predicted.parts;
                                if let Some(r) = &parts.reproducibility {
                                    step["reproducibility"] = r.clone();
                                }
                                if let Some(s) = &parts.systematic {
                                    step["systematic"] = s.clone();
                                    step["systematic_components"] =
                                        serde_json::json!(parts.systematic_components);
                                }
                                if let Some(t) = &predicted.total {
                                    step["total"] = t.clone();
                                }
                            }
                            (None, Some(why)) => step["not_predicted"] = serde_json::json!(why),
                            (None, None) => {}
                        }
                    }
                }
            }
            if let Some((linear, offset)) = plan.instrument_calibration_fits() {
                value["instrument_calibration"] = serde_json::json!({
                    "writes": crate::interpret::write::INSTRUMENT_CALIBRATION,
                    "from": [linear, offset],
                });
            }
            serde_json::to_writer_pretty(&mut *out, &value)
                .map_err(std::io::Error::other)
                .and_then(|_| writeln!(out))
        }
        PlanFormat::Text => (|| {
            writeln!(
                out,
                "campaign \"{}\"{}, {source}: {} steps",
                plan.name,
                plan.document
                    .as_deref()
                    .map(|d| format!(" ({d})"))
                    .unwrap_or_default(),
                plan.steps.len()
            )?;
            for (i, step) in plan.steps.iter().enumerate() {
                let last = i + 1 == plan.steps.len();
                let (branch, stem) = if last {
                    ("└─", "   ")
                } else {
                    ("├─", "│  ")
                };
                let view = step.view();
                writeln!(
                    out,
                    "{branch} {} {}{}{}",
                    view.kind,
                    step.id,
                    step.section
                        .as_deref()
                        .map(|s| format!("  [{s}]"))
                        .unwrap_or_default(),
                    match step.parameter_file.as_deref() {
                        Some(p) => format!("  → {} (reproduces {p})", step.parameter_output()),
                        None => format!("  → {}", step.parameter_output()),
                    }
                )?;
                let mut details: Vec<String> = Vec::new();
                match step.files().as_slice() {
                    [] => {}
                    [file] => details.push(format!("file '{file}'")),
                    runs => details.push(format!(
                        "files {}",
                        runs.iter()
                            .map(|f| format!("'{f}'"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                }
                details.extend(
                    view.settings
                        .iter()
                        .filter(|(k, _)| **k != "files")
                        .map(|(k, v)| format!("{k} {}", crate::plan::setting_text(v))),
                );
                writeln!(out, "{stem}  {}", details.join(", "))?;
                if !step.depends_on().is_empty() {
                    writeln!(out, "{stem}  ← {}", step.depends_on().join(", "))?;
                }
            }
            let timeline = crate::plan::timeline::timeline(&plan);
            use crate::plan::timeline::hours_minutes;
            writeln!(
                out,
                "timeline: {} of programmed fields over {} days",
                hours_minutes(timeline.programmed_s),
                timeline.days.len()
            )?;
            for day in &timeline.days {
                writeln!(
                    out,
                    "  {}: {} programmed recording{}, {}{}",
                    day.date,
                    day.programmed,
                    if day.programmed == 1 { "" } else { "s" },
                    hours_minutes(day.programmed_s),
                    match day.zero_field {
                        0 => String::new(),
                        1 => ", and a zero-field run as long as it was left".to_owned(),
                        n => format!(", and {n} zero-field runs as long as they were left"),
                    }
                )?;
            }
            if let Some((linear, offset)) = plan.instrument_calibration_fits() {
                writeln!(
                    out,
                    "→ {} (the instrument calibration, from {linear} and {offset})",
                    crate::interpret::write::INSTRUMENT_CALIBRATION
                )?;
            }
            if let Some(prediction) = &prediction {
                crate::report::prediction_text::write_prediction(out, prediction)?;
            }
            Ok(())
        })(),
    };
    match written {
        Ok(()) => 0,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            2
        }
    }
}
