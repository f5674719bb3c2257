//! `fluxcamp explain CODE`: what a diagnostic code means, an example campaign that gets it,
//! and what `check` says of that example (its help is the fix).
//!
//! Exit status: 0 for a known code, 2 for an unknown one (with the nearest known code).

use std::io::Write;

use crate::check::codes::{examples, full_code, nearest, registry};
use crate::diagnostic::Severity;
use crate::diagnostic::render::{Renderer, Style};

/// Arguments of `fluxcamp explain`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExplainArgs {
    /// The code, as `check` prints it (`camp::phase::unchanged`), or without its `camp::`.
    #[arg(value_name = "CODE")]
    pub code: String,
}

/// Runs `fluxcamp explain`, writing the explanation to `out` and problems to `err`; returns the
/// exit status.
pub fn run_to(args: &ExplainArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    let wanted = args.code.trim();
    let code = full_code(wanted);
    let Some(info) = registry().get(&code) else {
        let hint = match nearest(&code) {
            Some(s) => format!("; did you mean `{s}`?"),
            None => "; `fluxcamp check` prints each diagnostic's code above it".to_string(),
        };
        let _ = writeln!(
            err,
            "error: `{}` is no diagnostic code{hint}",
            super::common::shown_name(wanted)
        );
        return 2;
    };
    let severity = match info.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Note => "note",
    };
    let mut text = format!("{code} ({severity})\n\n{}\n", info.meaning);
    if info.severity != Severity::Error {
        let short = code.trim_start_matches("camp::");
        text.push_str(&format!(
            "\nA campaign that accepts it on purpose says so where it does, with the reason:\n    \
             # camp: allow({short}) why\n"
        ));
    }
    // The prediction's own codes need a noise model, which no example campaign has.
    let predicted = crate::check::codes::RAISED_BY_PREDICTION.contains(&code.as_str());
    if predicted {
        text.push_str(
            "\n`fluxcamp plan CAMPAIGN --predict` raises it, from the design and the noise model \
             (the twin truth's, the instrument block's, or --noise); `check` never does. \
             docs/prediction.md shows it on MASCOT and TERN, with the numbers.\n",
        );
    }
    match (!predicted).then(|| example_for(&code)).flatten() {
        Some((stem, bytes, shown)) => {
            let source = String::from_utf8_lossy(bytes);
            text.push_str(&format!("\nExample (tests/ui/{stem}.camp):\n\n"));
            for line in source.lines() {
                text.push_str(&format!("    {line}\n"));
            }
            if shown.is_empty() {
                text.push_str(
                    "\n`check` gives it only with the sources the example names, next to it.\n",
                );
            } else {
                text.push_str("\nWhat `fluxcamp check` says of it (its help is the fix):\n\n");
                let renderer = Renderer::new(&format!("{stem}.camp"), &source);
                let style = Style {
                    width: 100,
                    colour: false,
                };
                for d in shown {
                    text.push_str(&renderer.human(&d, style));
                    text.push('\n');
                }
            }
        }
        None if predicted => {}
        None => text.push_str("\nNo example campaign has this code yet.\n"),
    }
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => 0,
        Err(e) => {
            let _ = writeln!(err, "error: cannot write the explanation: {e}");
            2
        }
    }
}

/// The example for `code`: the case named after it (`camp::a::b` is `a_b.camp`), else the
/// first whose check gives the code; with the diagnostics of that code `check` gives it
/// (without its sources, which are not at hand here).
fn example_for(
    code: &str,
) -> Option<(
    &'static str,
    &'static [u8],
    Vec<crate::diagnostic::Diagnostic>,
)> {
    let named = code.trim_start_matches("camp::").replace("::", "_");
    let of_code = |bytes: &[u8]| -> Vec<crate::diagnostic::Diagnostic> {
        crate::check::check(bytes)
            .diagnostics
            .into_iter()
            .filter(|d| d.code == code)
            .collect()
    };
    if let Some((stem, bytes)) = examples().iter().find(|(stem, _)| *stem == named) {
        return Some((stem, bytes, of_code(bytes)));
    }
    examples().iter().find_map(|(stem, bytes)| {
        let shown = of_code(bytes);
        (!shown.is_empty()).then_some((*stem, *bytes, shown))
    })
}
