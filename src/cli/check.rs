//! `fluxcamp check FILE...`: check campaign files and report every problem.
//!
//! Exit status: 0 when no file has an error (warnings and notes allowed, unless `--deny` makes
//! them count as errors), 1 when any file has an error, 2 on a usage or I/O error (a file that
//! cannot be read). In JSON, a last line `{"summary": …}` gives the counts per file and in all,
//! so that a clean run prints something too.

use crate::check::{SourceContext, check_with_sources};
use crate::diagnostic::Severity;
use crate::diagnostic::render::{Renderer, Style};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format of `fluxcamp check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A report for people on stderr: each diagnostic with its excerpt, then a summary line.
    Human,
    /// One JSON object per diagnostic and line on stdout, then one summary object, for editors
    /// and CI.
    Json,
}

/// Which diagnostics fail `fluxcamp check` besides errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Deny {
    /// Warnings fail the check, as errors do (for CI).
    Warnings,
    /// Warnings and notes fail the check.
    Notes,
}

impl Deny {
    /// Whether a diagnostic of `severity` fails the check under this level.
    fn denies(self, severity: Severity) -> bool {
        match self {
            Deny::Warnings => severity == Severity::Warning,
            Deny::Notes => severity != Severity::Error,
        }
    }
}

/// Arguments of `fluxcamp check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// Campaign files (`.camp`) to check; `-` for standard input (its sources are named
    /// relative to the current folder).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Width of human output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
    /// Fail on warnings (or on warnings and notes) as on errors.
    #[arg(long, value_enum, value_name = "LEVEL")]
    pub deny: Option<Deny>,
    /// Show errors (and what `--deny` fails on) only; the summary still counts everything.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `fluxcamp check` on the process's stdout and stderr and returns its exit status.
pub fn run(args: &CheckArgs) -> ExitCode {
    let stderr = std::io::stderr();
    let colour = args.format == Format::Human && super::colour::use_colour(stderr.is_terminal());
    let stdout = std::io::stdout();
    let status = run_to(args, colour, &mut stdout.lock(), &mut stderr.lock());
    ExitCode::from(status)
}

/// Runs `fluxcamp check`, writing JSON lines to `out` and human output to `err`; returns the
/// exit status (0 ok, 1 errors found, 2 a file could not be read).
pub fn run_to(args: &CheckArgs, colour: bool, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    let style = Style {
        width: args.width.max(40),
        colour,
    };
    let mut status = 0u8;
    let mut summary: Vec<serde_json::Value> = Vec::new();
    let mut totals = [0usize; 3];
    let fails = |severity: Severity| {
        severity == Severity::Error || args.deny.is_some_and(|d| d.denies(severity))
    };
    for path in &args.files {
        let name = super::common::input_name(path);
        let bytes = match super::common::read_input(path) {
            Ok(b) => b,
            Err(e) => {
                let _ = writeln!(err, "error: cannot read {name}: {e}");
                summary.push(serde_json::json!({
                    "file": path.display().to_string(),
                    "unreadable": e.to_string(),
                }));
                status = 2;
                continue;
            }
        };
        let base = path.parent().unwrap_or(std::path::Path::new("."));
        let checked = check_with_sources(&bytes, &SourceContext::all(base));
        let text = String::from_utf8_lossy(&bytes).into_owned();
        // JSON escapes what it must itself, and a tool needs the path as it is.
        let renderer = match args.format {
            Format::Json => Renderer::new(&path.display().to_string(), &text),
            Format::Human => Renderer::new(&name, &text),
        };
        let shown = checked
            .diagnostics
            .iter()
            .filter(|d| !args.quiet || fails(d.severity));
        let (e, w, n) = (
            checked.count(Severity::Error),
            checked.count(Severity::Warning),
            checked.count(Severity::Note),
        );
        let failed = checked.diagnostics.iter().any(|d| fails(d.severity));
        totals = [totals[0] + e, totals[1] + w, totals[2] + n];
        summary.push(serde_json::json!({
            "file": path.display().to_string(),
            "errors": e,
            "warnings": w,
            "notes": n,
            "ok": !failed,
        }));
        let written = match args.format {
            Format::Json => shown
                .into_iter()
                .try_for_each(|d| writeln!(out, "{}", renderer.json(d)))
                .and_then(|()| out.flush()),
            Format::Human => (|| {
                for d in shown {
                    writeln!(err, "{}", renderer.human(d, style))?;
                }
                let verdict = match (failed, e) {
                    (false, _) => "ok",
                    (true, 0) => "failed (denied)",
                    (true, _) => "failed",
                };
                writeln!(
                    err,
                    "{}: {verdict}: {}, {}, {}",
                    name,
                    plural(e, "error"),
                    plural(w, "warning"),
                    plural(n, "note")
                )
            })(),
        };
        // Output that could not be written (a full disk, a closed pipe) is an I/O error: a
        // script must not take a silent `check` for a clean one.
        if let Err(e) = written {
            let _ = writeln!(err, "error: cannot write the diagnostics of {name}: {e}");
            return 2;
        }
        if failed && status == 0 {
            status = 1;
        }
    }
    if args.format == Format::Json {
        let line = serde_json::json!({
            "summary": {
                "files": summary,
                "errors": totals[0],
                "warnings": totals[1],
                "notes": totals[2],
                "ok": status == 0,
            }
        });
        if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
            let _ = writeln!(err, "error: cannot write the summary: {e}");
            return 2;
        }
    }
    status
}

fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}
