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
    /// The campaign (`.camp`).
    #[arg(value_name = "CAMPAIGN")]
    pub campaign: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = PlanFormat::Text)]
    pub format: PlanFormat,
}

/// Runs `fluxcamp plan`, printing to `out` and problems to `err`; returns the exit status.
pub fn run_to(args: &PlanArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    // A plan reads nothing, so its sources need not exist yet.
    let uses = super::UsesSources {
        data: false,
        twin: false,
    };
    let loaded = match super::load_checked_campaign(&args.campaign, uses, "no plan", err) {
        Ok(l) => l,
        Err(status) => return status,
    };
    let campaign = &loaded.campaign;
    let plan = match super::plan_or_report(campaign, err) {
        Ok(p) => p,
        Err(status) => return status,
    };
    let source = match (&plan.data, &plan.twin) {
        (Some(d), _) => format!("data root {d}"),
        (None, Some(t)) => format!("twin {t}"),
        (None, None) => "no data source".to_string(),
    };
    let written = match args.format {
        PlanFormat::Json => {
            let mut value = serde_json::json!({
                "campaign": plan.name,
                "document": plan.document,
                "source": source,
                "steps": plan.steps.iter().map(|s| s.view()).collect::<Vec<_>>(),
            });
            value["timeline"] = serde_json::json!(crate::plan::timeline::timeline(&plan));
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
