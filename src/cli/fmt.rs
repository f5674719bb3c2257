//! `fluxcamp fmt FILE...`: give campaign files their canonical layout.
//!
//! Files are rewritten in place (atomically, and only when they change); `-` reads standard
//! input and writes the formatted text to standard output. With `--check` nothing is written:
//! each file that would change is shown as a diff on stdout.
//!
//! Exit status: 0 when every file is formatted (or, with `--check`, already was), 1 when a file
//! would change under `--check` or has a syntax error (it is left as it is), 2 when a file
//! cannot be read or written.

use crate::diagnostic::render::{Renderer, Style};
use crate::syntax::format::{FormatError, format};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Arguments of `fluxcamp fmt`.
#[derive(Debug, Clone, clap::Args)]
pub struct FmtArgs {
    /// Campaign files (`.camp`) to format; `-` for standard input to standard output.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Write nothing; show a diff of each file that would change and exit 1 if any would.
    #[arg(long)]
    pub check: bool,
}

/// Runs `fluxcamp fmt`, reading `-` from `input`, writing diffs and formatted standard input to
/// `out` and messages to `err`; returns the exit status.
pub fn run_to(
    args: &FmtArgs,
    input: &mut dyn Read,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> u8 {
    let mut status = 0u8;
    for path in &args.files {
        let stdin = path.as_os_str() == "-";
        let name = if stdin {
            "<stdin>".to_owned()
        } else {
            super::common::shown_name(&path.display().to_string())
        };
        let read = if stdin {
            let mut bytes = Vec::new();
            input.read_to_end(&mut bytes).map(|_| bytes)
        } else {
            std::fs::read(path)
        };
        let bytes = match read {
            Ok(b) => b,
            Err(e) => {
                let _ = writeln!(err, "error: cannot read {name}: {e}");
                status = 2;
                continue;
            }
        };
        let Ok(text) = String::from_utf8(bytes) else {
            let _ = writeln!(
                err,
                "error: {name} is not valid UTF-8, so it is left as it is (see `fluxcamp check {name}`)"
            );
            status = status.max(1);
            continue;
        };
        let formatted = match format(&text) {
            Ok(f) => f,
            Err(FormatError::Syntax(d)) => {
                let renderer = Renderer::new(&name, &text);
                let style = Style {
                    width: 100,
                    colour: super::colour::stderr_colour(),
                };
                let _ = writeln!(err, "{}", renderer.human(&d, style));
                let _ = writeln!(
                    err,
                    "error: {name} has a syntax error, so it is left as it is"
                );
                status = status.max(1);
                continue;
            }
            Err(e) => {
                let _ = writeln!(err, "error: {name}: {e}");
                status = status.max(1);
                continue;
            }
        };
        let result = if args.check {
            if formatted != text {
                status = status.max(1);
                write!(out, "{}", diff(&name, &text, &formatted))
            } else {
                Ok(())
            }
        } else if stdin {
            out.write_all(formatted.as_bytes())
        } else if formatted != text {
            rewrite(path, &formatted)
        } else {
            Ok(())
        };
        if let Err(e) = result {
            let _ = writeln!(err, "error: cannot write {name}: {e}");
            status = 2;
        }
    }
    if let Err(e) = out.flush() {
        let _ = writeln!(err, "error: cannot write the output: {e}");
        status = 2;
    }
    status
}

/// Replaces the file at `path` by `text`, atomically, keeping its permissions.
fn rewrite(path: &Path, text: &str) -> std::io::Result<()> {
    let permissions = std::fs::metadata(path)?.permissions();
    crate::interpret::write::write_atomically(path, text.as_bytes())?;
    std::fs::set_permissions(path, permissions)
}

/// A unified diff from `old` to `new`, with three lines of context.
fn diff(name: &str, old: &str, new: &str) -> String {
    similar::TextDiff::from_lines(old, new)
        .unified_diff()
        .context_radius(3)
        .header(name, &format!("{name} (formatted)"))
        .to_string()
}
