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

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

pub use colour::{ColorChoice, stderr_colour, use_colour};

mod colour;
mod common;

/// What every `--help` and man page ends with: the exit status scripts can rely on, and the
/// environment.
pub const EXIT_STATUS_HELP: &str = "\
Exit status:
  0  success (warnings allowed)
  1  the input is wrong in substance: a campaign with errors, data that give no result, a change
     past `diff --threshold`, files `fmt --check` would change
  2  a usage error, or a file that cannot be read or written
  3  `run`: some steps failed; the others are written and the failures listed

Environment:
  NO_COLOR  set and not empty: no colour where `--color auto` (the default) would use it";

/// fluxcamp: campaigns for the ground calibration of fluxgate magnetometers.
#[derive(Debug, Parser)]
#[command(name = "fluxcamp", version, about, long_about = None)]
pub struct Cli {
    /// When to use colour: auto (on a terminal, unless NO_COLOR is set), always or never.
    #[arg(long, value_enum, global = true, default_value_t = ColorChoice::Auto, value_name = "WHEN")]
    pub color: ColorChoice,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The command line's definition with the exit status and environment at the end of every
/// command's help: what the parser, the completions and the man pages are made from.
pub fn command() -> clap::Command {
    fn with_exit_status(cmd: clap::Command) -> clap::Command {
        cmd.after_help(EXIT_STATUS_HELP)
            .mut_subcommands(with_exit_status)
    }
    with_exit_status(Cli::command())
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
    let parsed = command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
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
    colour::choose(cli.color);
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
            command(),
            &mut std::io::stdout().lock(),
            &mut std::io::stderr().lock(),
        )),
        Command::Man(args) => ExitCode::from(shell::man_to(
            args,
            command(),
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
