//! The command line, a thin client of the library.
//!
//! Exit codes are the same for every command: 0 success (warnings allowed), 1 the input is
//! wrong in substance (a campaign with errors, data that give no result), 2 a usage error or
//! a file that cannot be read.

pub mod analyse;
pub mod apply;
pub mod check;
pub mod diff;
pub mod explain;
pub mod fmt;
pub mod plan;
pub mod run;
pub mod shell;
pub mod simulate;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use crate::check::{SourceContext, check_with_sources};
use crate::diagnostic::{Severity, render};
use crate::syntax::Campaign;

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
    let name = shown_name(&path.display().to_string());
    let bytes = std::fs::read(path).map_err(|e| {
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
                colour: false,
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

/// fluxcamp: campaigns for the ground calibration of fluxgate magnetometers.
#[derive(Debug, Parser)]
#[command(name = "fluxcamp", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands of `fluxcamp`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check campaign files and report every problem, as a compiler would.
    Check(check::CheckArgs),
    /// Show the steps a run computes, with every input resolved; nothing is read.
    Plan(plan::PlanArgs),
    /// Compute a campaign on its data and write results.json and the parameter files.
    Run(run::RunArgs),
    /// Write the campaign's measurement files as the digital twin records them.
    Simulate(simulate::SimulateArgs),
    /// Apply a step's calibration file to a measurement file: the calibrated field as CSV.
    Apply(apply::ApplyArgs),
    /// Compare two runs: each quantity's change in its unit and in σ.
    Diff(diff::DiffArgs),
    /// Explain a diagnostic code: what it means, an example, and the fix.
    Explain(explain::ExplainArgs),
    /// Give campaign files their canonical layout (indentation, spaces, blank lines).
    Fmt(fmt::FmtArgs),
    /// Serve the language server protocol on stdin and stdout, for editors.
    Lsp,
    /// Print the shell completion script for bash, zsh, fish, elvish or PowerShell.
    Completions(shell::CompletionsArgs),
    /// Print the man page (roff) of fluxcamp or of one of its commands.
    Man(shell::ManArgs),
    /// Analyse one measurement file directly, without a campaign.
    Analyse {
        /// The analysis.
        #[command(subcommand)]
        analysis: analyse::AnalyseCommand,
    },
}

/// Parses the process's arguments and runs the command; usage errors exit with 2.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match &cli.command {
        Command::Check(args) => check::run(args),
        Command::Plan(args) => ExitCode::from(plan::run_to(
            args,
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        // Not locked: the progress bar draws on stderr from the workers while messages are
        // written, and a lock held here for the whole command would block it forever.
        Command::Run(args) => ExitCode::from(run::run_to(args, &mut std::io::stderr())),
        Command::Simulate(args) => ExitCode::from(simulate::run_to(args, &mut std::io::stderr())),
        Command::Explain(args) => ExitCode::from(explain::run_to(
            args,
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Apply(args) => ExitCode::from(apply::run_to(args, &mut std::io::stderr())),
        Command::Diff(args) => ExitCode::from(diff::run_to(
            args,
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Fmt(args) => ExitCode::from(fmt::run_to(
            args,
            &mut std::io::stdin().lock(),
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Completions(args) => ExitCode::from(shell::completions_to(
            args,
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Man(args) => ExitCode::from(shell::man_to(
            args,
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Lsp => match crate::lsp::run_stdio() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                // A protocol error quotes the whole message it could not take; its start says
                // what went wrong.
                let what: String = e.to_string().chars().take(300).collect();
                eprintln!("error: the language server stopped: {what}");
                ExitCode::from(2)
            }
        },
        Command::Analyse { analysis } => {
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            ExitCode::from(analyse::run_to(
                analysis,
                &mut stdout.lock(),
                &mut stderr.lock(),
            ))
        }
    }
}
