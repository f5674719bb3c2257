//! `fluxcamp check FILE...`: check campaign files and report every problem.
//!
//! Exit status: 0 when no file has an error (warnings and notes allowed), 1 when any file has
//! an error, 2 on a usage or I/O error (a file that cannot be read).

use crate::check::{SourceContext, check_with_sources};
use crate::diagnostic::Severity;
use crate::diagnostic::render::{Renderer, Style};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format of `fluxcamp check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// miette's graphical report on stderr, with a summary line.
    Human,
    /// One JSON object per diagnostic and line on stdout, for editors and CI.
    Json,
}

/// Arguments of `fluxcamp check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// Campaign files (`.camp`) to check.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Width of human output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
}

/// Runs `fluxcamp check` on the process's stdout and stderr and returns its exit status.
pub fn run(args: &CheckArgs) -> ExitCode {
    let stderr = std::io::stderr();
    let colour = args.format == Format::Human
        && stderr.is_terminal()
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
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
    for path in &args.files {
        let name = super::shown_name(&path.display().to_string());
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => {
                let _ = writeln!(err, "error: cannot read {name}: {e}");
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
        let written = match args.format {
            Format::Json => checked
                .diagnostics
                .iter()
                .try_for_each(|d| writeln!(out, "{}", renderer.json(d)))
                .and_then(|()| out.flush()),
            Format::Human => (|| {
                for d in &checked.diagnostics {
                    writeln!(err, "{}", renderer.human(d, style))?;
                }
                let (e, w, n) = (
                    checked.count(Severity::Error),
                    checked.count(Severity::Warning),
                    checked.count(Severity::Note),
                );
                let verdict = if e == 0 { "ok" } else { "failed" };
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
        if checked.has_errors() && status == 0 {
            status = 1;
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
