//! `fluxcamp simulate CAMPAIGN --out DIR`: write the measurement files the campaign's data
//! tables list, made by the digital twin, so a campaign can be rehearsed or run without the
//! facility.
//!
//! Exit status: 0 every file written, 1 the campaign does not check (or the twin given
//! contradicts its instrument), 2 a usage or I/O error (any file that could not be written, or
//! recordings that would be written over without `--force`)
//! (unreadable campaign or twin, output not writable), 3 some files could not be simulated
//! (the others are written).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::data::DataRoot;
use crate::interpret::simulate::{
    Sensors, SimulateError, existing_files, setups_to_simulate, simulate_sensors,
};
use crate::interpret::{read_twin, twin_contradiction};

/// Arguments of `fluxcamp simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The campaign (`.camp`); `-` for standard input (its sources are named relative to the
    /// current folder).
    #[arg(value_name = "CAMPAIGN")]
    pub campaign: PathBuf,
    /// Twin truth (TOML); defaults to the twin the campaign names.
    #[arg(long, value_name = "TWIN")]
    pub twin: Option<PathBuf>,
    /// Directory to write the measurement files into (as a data root).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of the twin's random streams.
    #[arg(long, default_value_t = 2014)]
    pub seed: u64,
    /// Only the files an analysis step reads.
    #[arg(long)]
    pub only_analysed: bool,
    /// Write over existing files, and into the campaign's own data root.
    #[arg(long)]
    pub force: bool,
    /// The files' format: the CSV of docs/measurement-format.md, or CDF with the same columns.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: crate::data::measurement::MeasurementFormat,
}

/// Runs `fluxcamp simulate`, reporting to `err`; returns the exit status.
pub fn run_to(args: &SimulateArgs, err: &mut dyn Write) -> u8 {
    let name = super::common::input_name(&args.campaign);
    let uses = super::common::UsesSources {
        data: false,
        twin: args.twin.is_none(),
    };
    let loaded = match super::common::load_checked_campaign(
        &args.campaign,
        uses,
        "nothing simulated",
        err,
    ) {
        Ok(l) => l,
        Err(status) => return status,
    };
    let campaign = &loaded.campaign;
    let twin_path = match (
        &args.twin,
        campaign
            .header
            .as_ref()
            .and_then(|h| h.source.twin.as_ref()),
    ) {
        (Some(path), _) => path.clone(),
        (None, Some(named)) => args
            .campaign
            .parent()
            .unwrap_or(Path::new("."))
            .join(&named.value),
        (None, None) => {
            let _ = writeln!(
                err,
                "error: {name} names no twin (`source twin '…'`); give one with --twin"
            );
            return 2;
        }
    };
    let truth = match read_twin(&twin_path) {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return 2;
        }
    };

    if let Some(reason) = twin_contradiction(&truth, &crate::plan::InstrumentPlan::of(campaign)) {
        let _ = writeln!(err, "error: twin {}: {reason}", twin_path.display());
        return 1;
    }
    let plan = match super::common::plan_or_report(campaign, err) {
        Ok(p) => p,
        Err(status) => return status,
    };
    let planned = setups_to_simulate(&plan, &truth, args.only_analysed);
    for w in &planned.warnings {
        let _ = writeln!(err, "warning: {w}");
    }
    for s in &planned.skipped {
        let _ = writeln!(err, "skipped {}: {}", s.file, s.reason);
    }
    let root = DataRoot::new(&args.out);
    // Recordings are not simulated over: the campaign's own data root, and any file there
    // already, need --force.
    if !args.force {
        let base = args.campaign.parent().unwrap_or(Path::new("."));
        let data_root = campaign
            .header
            .as_ref()
            .and_then(|h| h.source.data.as_ref())
            .map(|d| base.join(&d.value));
        if let Some(data_root) = data_root.filter(|d| {
            crate::interpret::write::is_within(&args.out, d)
                || crate::interpret::write::is_within(d, &args.out)
        }) {
            let _ = writeln!(
                err,
                "error: {} is the data root {name} reads its recordings from ({}); simulate elsewhere, or give --force to write over it",
                args.out.display(),
                data_root.display()
            );
            return 2;
        }
        let existing = existing_files(&planned.setups, &root);
        if let Some(first) = existing.first() {
            let _ = writeln!(
                err,
                "error: {} of the files to simulate exist already ({} first); nothing was written; give --force to write over them",
                existing.len(),
                first.display()
            );
            return 2;
        }
    }
    let bar = super::common::Bar(super::common::progress_bar(0));
    let sensors = Sensors::of(&plan);
    let results = simulate_sensors(
        &truth,
        &planned.setups,
        &sensors,
        args.seed,
        (&root, args.format),
        &bar,
    );

    let mut failed = 0;
    let mut write_failed = false;
    for r in &results {
        if let Err(e) = r {
            let _ = writeln!(err, "error: {e}");
            failed += 1;
            write_failed |= matches!(e, SimulateError::Write(_));
        }
    }
    let written = results.len() - failed;
    let _ = writeln!(
        err,
        "simulated {written} file{} into {} with the twin \"{}\" (seed {}){}",
        if written == 1 { "" } else { "s" },
        args.out.display(),
        truth.name,
        args.seed,
        if planned.skipped.is_empty() {
            String::new()
        } else {
            format!("; {} row(s) skipped", planned.skipped.len())
        }
    );
    match (write_failed, failed) {
        (true, _) => 2,
        (false, 0) => 0,
        (false, _) => 3,
    }
}
