//! `fluxcamp simulate CAMPAIGN --out DIR`: write the measurement files the campaign's data
//! tables list, made by the digital twin, so a campaign can be rehearsed or run without the
//! facility.
//!
//! Exit status: 0 every file written, 1 the campaign does not check, 2 a usage or I/O error
//! (unreadable campaign or twin, output not writable), 3 some files could not be simulated
//! (the others are written).

use rayon::prelude::*;
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::data::twin::campaign::campaign_setups;
use crate::data::twin::{MeasurementSetup, TwinTruth, simulate};
use crate::data::{DataRoot, Measurement, write_measurement};

/// Arguments of `fluxcamp simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The campaign (`.camp`).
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
}

/// Runs `fluxcamp simulate`, reporting to `err`; returns the exit status.
pub fn run_to(args: &SimulateArgs, err: &mut dyn Write) -> u8 {
    let name = args.campaign.display().to_string();
    let loaded = match super::load_checked_campaign(&args.campaign, "nothing simulated", err) {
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
    let truth = match std::fs::read_to_string(&twin_path)
        .map_err(|e| e.to_string())
        .and_then(|text| TwinTruth::from_toml(&text).map_err(|e| e.to_string()))
    {
        Ok(t) => t,
        Err(e) => {
            let _ = writeln!(err, "error: twin {}: {e}", twin_path.display());
            return 2;
        }
    };

    let mut planned = campaign_setups(campaign, &truth);
    for w in &planned.warnings {
        let _ = writeln!(err, "warning: {w}");
    }
    if args.only_analysed {
        let analysed: BTreeSet<&str> = campaign
            .steps
            .iter()
            .filter_map(|s| s.kind.file().map(|f| f.value.as_str()))
            .collect();
        planned
            .setups
            .retain(|s| analysed.contains(s.file.as_str()));
        planned
            .skipped
            .retain(|s| analysed.contains(s.file.as_str()));
    }
    for s in &planned.skipped {
        let _ = writeln!(err, "skipped {}: {}", s.file, s.reason);
    }

    let root = DataRoot::new(&args.out);
    let progress = super::progress_bar(planned.setups.len());
    // One file in memory per worker; each file's random stream depends on the seed and its
    // name only, so the bytes do not depend on the number of threads.
    let results: Vec<Result<PathBuf, String>> = planned
        .setups
        .par_iter()
        .map(|setup| {
            let result = write_one(&truth, setup, args.seed, &root);
            progress.inc(1);
            result.map_err(|e| format!("{}: {e}", setup.file))
        })
        .collect();
    progress.finish_and_clear();

    let mut failed = 0;
    for r in &results {
        if let Err(e) = r {
            let _ = writeln!(err, "error: {e}");
            failed += 1;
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
    if failed > 0 { 3 } else { 0 }
}

/// Simulates one measurement and writes it atomically: to a temporary file beside the target,
/// then renamed, so a reader never sees half a file.
fn write_one(
    truth: &TwinTruth,
    setup: &MeasurementSetup,
    seed: u64,
    root: &DataRoot,
) -> Result<PathBuf, String> {
    let path = root.resolve(&setup.file).map_err(|e| e.to_string())?;
    let samples = simulate(truth, setup, seed).map_err(|e| e.to_string())?;
    let measurement = Measurement {
        metadata: vec![
            ("recorder".into(), "fluxcamp digital twin".into()),
            ("twin".into(), truth.name.clone()),
            ("seed".into(), seed.to_string()),
            ("file".into(), setup.file.clone()),
        ],
        samples,
        ignored_columns: vec![],
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let temporary = path.with_extension("csv.partial");
    let write = || -> std::io::Result<()> {
        let file = std::fs::File::create(&temporary)?;
        let mut buffered = std::io::BufWriter::new(file);
        write_measurement(&measurement, &mut buffered)?;
        buffered.flush()?;
        buffered.get_ref().sync_all()?;
        drop(buffered);
        std::fs::rename(&temporary, &path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        format!("cannot write {}: {e}", path.display())
    })?;
    Ok(path)
}
