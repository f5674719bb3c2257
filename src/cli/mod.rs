//! The command line, a thin client of the library.
//!
//! Exit codes are the same for every command: 0 success (warnings allowed), 1 the input is
//! wrong in substance (a campaign with errors, data that give no result), 2 a usage error or
//! a file that cannot be read.

pub mod analyse;
pub mod check;
pub mod plan;
pub mod run;
pub mod simulate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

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
        Command::Run(args) => ExitCode::from(run::run_to(args, &mut std::io::stderr().lock())),
        Command::Simulate(args) => {
            ExitCode::from(simulate::run_to(args, &mut std::io::stderr().lock()))
        }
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
