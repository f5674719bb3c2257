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
                if let Some(file) = step.file() {
                    details.push(format!("file '{file}'"));
                }
                details.extend(
                    view.settings
                        .iter()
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
                write_prediction(out, prediction)?;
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

/// The 1σ under `part` of the quantities a line shows, as `σ 1.2e-6 … ξ … deg`.
fn quantities_of(part: &serde_json::Value) -> String {
    const SHOWN: &[(&str, &str, &str)] = &[
        ("sigma_std", "σ", ""),
        ("misalignment_std_deg", "ξ", " deg"),
        ("rotation_angles_std_deg", "λμν", " deg"),
        ("offset_sem_ent", "B_off", " enT"),
        ("fs_error_std_hz", "f_s", " Hz"),
        ("f3db_std_hz", "f_3dB", " Hz"),
        ("mean_sensor_temperature_std_c", "T", " °C"),
    ];
    let three = |v: &serde_json::Value| -> Option<String> {
        let items = v.as_array()?;
        let numbers: Option<Vec<String>> = items
            .iter()
            .map(|x| x.as_f64().map(|x| format!("{x:.1e}")))
            .collect();
        Some(numbers?.join(" "))
    };
    let mut shown: Vec<String> = Vec::new();
    for (key, symbol, unit) in SHOWN {
        let Some(value) = part.get(*key) else {
            continue;
        };
        if let Some(t) = three(value) {
            shown.push(format!("{symbol} {t}{unit}"));
        } else if let Some(x) = value.as_f64() {
            shown.push(format!("{symbol} {x:.1e}{unit}"));
        }
    }
    if let Some(polynomials) = part.get("coefficient_std").and_then(|c| c.as_object()) {
        for (quantity, axes) in polynomials {
            let slopes: Vec<String> = axes
                .as_array()
                .into_iter()
                .flatten()
                .map(|c| {
                    c.get(1)
                        .and_then(serde_json::Value::as_f64)
                        .map_or("–".into(), |s| format!("{s:.1e}"))
                })
                .collect();
            shown.push(format!("{quantity} slope {}", slopes.join(" ")));
        }
    }
    shown.join("  ")
}

/// A predicted step's reproducibility and systematic parts and its total, a line each.
fn write_parts(
    out: &mut dyn Write,
    step: &crate::plan::predict::StepPrediction,
) -> std::io::Result<()> {
    let parts = [
        ("reproducibility", step.parts.reproducibility.as_ref()),
        ("systematic", step.parts.systematic.as_ref()),
        ("total", step.total.as_ref()),
    ];
    if step.parts.reproducibility.is_none() && step.parts.systematic.is_none() {
        return Ok(());
    }
    for (name, part) in parts {
        if let Some(part) = part {
            let shown = quantities_of(part);
            if !shown.is_empty() {
                writeln!(out, "  {:<22}   {name:<15} {shown}", "")?;
            }
        }
    }
    Ok(())
}

/// The prediction as text: the noise model, then one line per step with its predicted
/// statistical 1σ, its reproducibility and systematic parts and the total beneath, and the
/// steps that have none, with why.
fn write_prediction(
    out: &mut dyn Write,
    prediction: &crate::plan::predict::Prediction,
) -> std::io::Result<()> {
    use crate::plan::predict::Predicted;
    let noise = &prediction.noise;
    writeln!(
        out,
        "predicted statistical 1σ (noise model from {}):",
        prediction.noise_source
    )?;
    writeln!(
        out,
        "  white {} enT, 1/f corner {} Hz, field-dependent [{}] enT at {} nT (∝ |B|^{}, over {} s), drift {}",
        noise.white_ent,
        noise.pink_corner_hz,
        noise.field_ent.map(|v| v.to_string()).join(", "),
        noise.field_reference_nt,
        noise.field_exponent,
        noise.field_correlation_s,
        if noise.drift.is_empty() {
            "none".to_owned()
        } else {
            noise
                .drift
                .iter()
                .map(|d| format!("{:.3} nT over {:.0} min", d.amplitude_nt, d.period_s / 60.0))
                .collect::<Vec<_>>()
                .join(" + ")
        }
    )?;
    let e = |v: &[f64; 3]| v.map(|x| format!("{x:.1e}")).join(" ");
    let mut skipped: Vec<(&str, &str)> = Vec::new();
    for step in &prediction.steps {
        match (&step.predicted, &step.not_predicted) {
            (Some(Predicted::Linear(p)), _) => {
                writeln!(
                    out,
                    "  {:<22} σ {}  ξ {} deg{}  B^or {} enT  ({} samples{})",
                    step.id,
                    e(&p.sigma_std),
                    e(&p.misalignment_std_deg),
                    p.rotation_angles_std_deg
                        .map(|r| format!("  λμν {} deg", e(&r)))
                        .unwrap_or_default(),
                    e(&p.b_or_mean_std_ent),
                    p.samples_used,
                    p.sensor_temperature_c
                        .map(|t| format!(
                            ", Φ of the twin at {:.1} °C",
                            (t * 10.0).round() / 10.0 + 0.0
                        ))
                        .unwrap_or_default()
                )?;
            }
            (Some(Predicted::Offset(p)), _) => {
                writeln!(
                    out,
                    "  {:<22} B_off {} enT  B_res {} enT  ({} samples per pair)",
                    step.id,
                    e(&p.offset_sem_ent),
                    e(&p.residual_std_ent),
                    p.samples_used.map(|n| n.to_string()).join("/")
                )?;
            }
            (Some(Predicted::Frequency(p)), _) => {
                // The amplitudes' largest 1σ per axis, over the segments predicted.
                let predicted: Vec<[f64; 3]> =
                    p.amplitudes_std.iter().filter_map(|a| a.ent).collect();
                let largest = [0, 1, 2].map(|a| predicted.iter().map(|v| v[a]).fold(0.0, f64::max));
                writeln!(
                    out,
                    "  {:<22} f_s {} Hz, segments spread by {} Hz{}  amplitudes to {} enT  ({} segments, {} of {} amplitudes, at {:.6} Hz)",
                    step.id,
                    e(&p.fs_error_std_hz),
                    e(&p.fs_std_hz),
                    p.f3db_std_hz
                        .map(|f| format!("  f_3dB {} Hz", e(&f)))
                        .unwrap_or_default(),
                    e(&largest),
                    p.segments_used.map(|n| n.to_string()).join("/"),
                    predicted.len(),
                    p.amplitudes_std.len(),
                    p.rate_hz
                )?;
            }
            (Some(Predicted::Thermal(p)), _) => {
                let parts: Vec<String> = p
                    .coefficient_std
                    .iter()
                    .map(|(quantity, axes)| {
                        let slopes: Vec<String> = axes
                            .iter()
                            .map(|c| format!("{:.1e}", c.get(1).copied().unwrap_or(f64::NAN)))
                            .collect();
                        format!("{quantity} {}", slopes.join(" "))
                    })
                    .collect();
                writeln!(
                    out,
                    "  {:<22} slope per °C: {}  ({} inputs, {:.1} to {:.1} °C{})",
                    step.id,
                    parts.join("  "),
                    p.temperatures_c.len(),
                    p.temperatures_c
                        .iter()
                        .copied()
                        .fold(f64::INFINITY, f64::min),
                    p.temperatures_c
                        .iter()
                        .copied()
                        .fold(f64::NEG_INFINITY, f64::max),
                    if step.parts.reproducibility.is_some() {
                        ", the run scatter apart"
                    } else {
                        ""
                    }
                )?;
            }
            (None, Some(why)) => skipped.push((&step.id, why)),
            (None, None) => {}
        }
        write_parts(out, step)?;
    }
    let mut reasons: Vec<&str> = Vec::new();
    for (_, why) in &skipped {
        if !reasons.contains(why) {
            reasons.push(why);
        }
    }
    for reason in reasons {
        let ids: Vec<&str> = skipped
            .iter()
            .filter(|(_, why)| *why == reason)
            .map(|(id, _)| *id)
            .collect();
        writeln!(out, "  {} ({}): {reason}", ids.len(), ids.join(", "))?;
    }
    Ok(())
}
