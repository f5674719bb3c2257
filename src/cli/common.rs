//! What the commands share: a path or name as the messages show it, the progress bar, and
//! loading a campaign that checks, with its sources, into its plan.

use crate::check::{SourceContext, check_with_sources};
use crate::diagnostic::{Severity, render};
use crate::syntax::Campaign;
use std::io::Write;
use std::path::Path;

/// A path as it may be printed: control characters escaped, so that a file name cannot move
/// the terminal's cursor or hide what follows it.
pub fn shown_name(name: &str) -> String {
    name.chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect()
}

/// A progress bar over `len` items on stderr when it is a terminal, hidden otherwise (so logs
/// and scripts see only the messages).
pub fn progress_bar(len: usize) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}") {
        bar.set_style(style);
    }
    bar
}

/// A progress bar fed by the interpreter's workers.
pub struct Bar(pub indicatif::ProgressBar);

impl crate::interpret::Progress for Bar {
    fn started(&self, steps: usize) {
        self.0.set_length(steps as u64);
    }
    fn step_done(&self, _id: &str) {
        self.0.inc(1);
    }
    fn finished(&self) {
        self.0.finish_and_clear();
    }
}

/// The plan of a checked campaign; what cannot be resolved is reported to `err` and is exit
/// status 1.
pub fn plan_or_report(campaign: &Campaign, err: &mut dyn Write) -> Result<crate::plan::Plan, u8> {
    crate::plan::lower(campaign).map_err(|problems| {
        for p in problems {
            let _ = writeln!(err, "error: {p}");
        }
        1
    })
}

/// Whether a path argument is `-`, standard input or output.
pub fn is_standard_stream(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The bytes of the file at `path`, or of standard input for `-`.
pub fn read_input(path: &Path) -> std::io::Result<Vec<u8>> {
    if is_standard_stream(path) {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut bytes)?;
        Ok(bytes)
    } else {
        std::fs::read(path)
    }
}

/// How an input path is named in messages: `<stdin>` for `-`.
pub fn input_name(path: &Path) -> String {
    if is_standard_stream(path) {
        "<stdin>".to_owned()
    } else {
        shown_name(&path.display().to_string())
    }
}

/// A campaign file read and checked without errors, with its bytes (for fingerprints).
pub struct LoadedCampaign {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// The campaign.
    pub campaign: Campaign,
}

/// Which of a campaign's own sources a command uses, and so must exist and agree with it.
#[derive(Debug, Clone, Copy)]
pub struct UsesSources {
    /// The campaign's data root (`source data`).
    pub data: bool,
    /// The campaign's twin truth (`source twin`).
    pub twin: bool,
}

/// Reads and checks the campaign at `path` for a command that needs a campaign without
/// errors, with the sources it `uses`: an unreadable file is exit status 2, a campaign with
/// errors 1 (its errors are rendered to `err`, with `consequence` saying what was not done).
pub fn load_checked_campaign(
    path: &Path,
    uses: UsesSources,
    consequence: &str,
    err: &mut dyn Write,
) -> Result<LoadedCampaign, u8> {
    let name = input_name(path);
    let bytes = read_input(path).map_err(|e| {
        let _ = writeln!(err, "error: cannot read {name}: {e}");
        2
    })?;
    let context = SourceContext {
        base_dir: path.parent().unwrap_or(Path::new(".")),
        data: uses.data,
        twin: uses.twin,
    };
    let checked = check_with_sources(&bytes, &context);
    match checked.campaign {
        Some(campaign)
            if !checked
                .diagnostics
                .iter()
                .any(|d| d.severity == Severity::Error) =>
        {
            Ok(LoadedCampaign { bytes, campaign })
        }
        _ => {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let renderer = render::Renderer::new(&name, &text);
            let style = render::Style {
                width: 100,
                colour: super::colour::stderr_colour(),
            };
            for d in checked
                .diagnostics
                .iter()
                .filter(|d| d.severity == Severity::Error)
            {
                let _ = writeln!(err, "{}", renderer.human(d, style));
            }
            let _ = writeln!(
                err,
                "error: {name} does not check; {consequence} (see `fluxcamp check {name}`)"
            );
            Err(1)
        }
    }
}
