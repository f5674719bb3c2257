//! `fluxcamp diff A B`: what changed between two runs (output folders or their
//! `results.json`) or two calibration files (`calibration.toml`): each quantity's change in
//! its unit and in σ of the change.
//!
//! Exit status: 0 compared (and, with `--threshold`, no change beyond it), 1 a change beyond
//! what `--threshold` σ means over all the quantities compared, or a step computed by one run
//! only, 2 a usage error or a file that cannot be read or is not a fluxcamp run's results.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::results::diff::{Comparison, calibration_as_results, compare, family_threshold};

/// Output format of `fluxcamp diff`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DiffFormat {
    /// A table of the changes, the largest in σ first.
    Text,
    /// One JSON object with every change.
    Json,
}

/// Arguments of `fluxcamp diff`.
#[derive(Debug, Clone, clap::Args)]
pub struct DiffArgs {
    /// The first run: its output folder or its `results.json`; or a `calibration.toml`; `-`
    /// for standard input (results JSON or calibration TOML, told apart by their content).
    #[arg(value_name = "A")]
    pub a: PathBuf,
    /// The second run, or calibration file; `-` for standard input.
    #[arg(value_name = "B")]
    pub b: PathBuf,
    /// Exit 1 when a change is as rare as one quantity changing by this many σ, over all the
    /// quantities compared with a 1σ (4.7σ for 3 over a thousand), or a step was computed by
    /// one run only.
    #[arg(long, value_name = "SIGMA")]
    pub threshold: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = DiffFormat::Text)]
    pub format: DiffFormat,
    /// Rows of the text table (the largest changes); all in JSON.
    #[arg(long, default_value_t = 30)]
    pub rows: usize,
}

/// The results of a run at `path` (a folder or the file, or standard input for `-`), or a
/// calibration file's numbers as the results of the steps they come from.
fn load(path: &Path) -> Result<serde_json::Value, String> {
    let standard_input = super::common::is_standard_stream(path);
    let file = if !standard_input && path.is_dir() {
        path.join("results.json")
    } else {
        path.to_path_buf()
    };
    let name = super::common::input_name(&file);
    let bytes = super::common::read_input(&file).map_err(|e| format!("cannot read {name}: {e}"))?;
    let text = String::from_utf8(bytes).map_err(|_| format!("{name} is not UTF-8 text"))?;
    // A file says what it is by its extension; standard input by its first character (a
    // results file is one JSON object, a calibration file TOML).
    let toml = if standard_input {
        !text.trim_start().starts_with('{')
    } else {
        file.extension().is_some_and(|e| e == "toml")
    };
    if toml {
        let calibration = crate::results::instrument::from_toml(&text)
            .map_err(|e| format!("{name} is not a fluxcamp calibration file: {e}"))?;
        return Ok(calibration_as_results(&calibration));
    }
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{name} is not JSON: {e}"))?;
    match value["format"].as_str() {
        Some(f) if f.starts_with("fluxcamp-results/") => Ok(value),
        _ => Err(format!(
            "{name} is not a fluxcamp run's results (no `format: fluxcamp-results/…`)"
        )),
    }
}

/// Runs `fluxcamp diff`, printing to `out` and problems to `err`; returns the exit status.
pub fn run_to(args: &DiffArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    if let Some(t) = args.threshold.filter(|t| !(t.is_finite() && *t >= 0.0)) {
        let _ = writeln!(err, "error: --threshold must be a number of σ ≥ 0, not {t}");
        return 2;
    }
    if super::common::is_standard_stream(&args.a) && super::common::is_standard_stream(&args.b) {
        let _ = writeln!(
            err,
            "error: A and B are both standard input; give at most one of them as `-`"
        );
        return 2;
    }
    let (a, b) = match (load(&args.a), load(&args.b)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            let _ = writeln!(err, "error: {e}");
            return 2;
        }
    };
    let calibration = |v: &serde_json::Value| v["format"] == "fluxcamp-results/calibration";
    if calibration(&a) != calibration(&b) {
        let _ = writeln!(
            err,
            "error: one of the two is a calibration file and the other a run's results; give two of a kind"
        );
        return 2;
    }
    let comparison = compare(&a, &b);
    let over_all = args
        .threshold
        .map(|t| family_threshold(t, comparison.with_sigma));
    let exceeded = over_all.is_some_and(|t| {
        comparison.max_change_sigma > t
            || !comparison.only_in_a.is_empty()
            || !comparison.only_in_b.is_empty()
    });
    let written = match args.format {
        DiffFormat::Json => {
            let value = serde_json::json!({
                "a": super::common::input_name(&args.a),
                "b": super::common::input_name(&args.b),
                "threshold": args.threshold,
                "threshold_over_all": over_all,
                "exceeded": exceeded,
                "comparison": comparison,
            });
            writeln!(out, "{value}")
        }
        DiffFormat::Text => text(&comparison, args, over_all, out),
    };
    if let Err(e) = written.and_then(|()| out.flush())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        let _ = writeln!(err, "error: cannot write the comparison: {e}");
        return 2;
    }
    u8::from(exceeded)
}

fn text(
    c: &Comparison,
    args: &DiffArgs,
    over_all: Option<f64>,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{} quantities compared: {} changed ({} with a 1σ), largest change {:.2}σ{}",
        c.compared,
        c.changed,
        c.with_sigma,
        c.max_change_sigma,
        if c.same_campaign {
            ""
        } else {
            "; the campaign files differ"
        }
    )?;
    writeln!(out, "1σ of a change: {}", c.sigma_basis)?;
    if let (Some(t), Some(over)) = (args.threshold, over_all) {
        writeln!(
            out,
            "threshold: {t}σ of one quantity is {over:.2}σ over the {} compared with a 1σ",
            c.with_sigma
        )?;
    }
    for (which, steps) in [("A", &c.only_in_a), ("B", &c.only_in_b)] {
        if !steps.is_empty() {
            writeln!(out, "computed in {which} only: {}", steps.join(", "))?;
        }
    }
    if c.changes.is_empty() {
        return Ok(());
    }
    writeln!(
        out,
        "\n{:<10} {:<20} {:<34} {:>16} {:>16} {:>12} {:>8}",
        "kind", "step", "quantity", "A", "B", "change", "σ"
    )?;
    for change in c.changes.iter().take(args.rows) {
        let unit = change
            .unit
            .as_deref()
            .map(|u| format!(" {u}"))
            .unwrap_or_default();
        writeln!(
            out,
            "{:<10} {:<20} {:<34} {:>16.9} {:>16.9} {:>12.3e} {:>8}",
            change.kind,
            change.step,
            format!("{}{unit}", change.quantity),
            change.a,
            change.b,
            change.change,
            change
                .change_sigma
                .map_or_else(|| "–".to_owned(), |s| format!("{s:+.2}"))
        )?;
    }
    if c.changes.len() > args.rows {
        writeln!(
            out,
            "… and {} more (--rows N, or --format json for all)",
            c.changes.len() - args.rows
        )?;
    }
    Ok(())
}
