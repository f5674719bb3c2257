//! `fluxcamp run CAMPAIGN`: check, plan and compute a campaign on its data (files under a data
//! root or the digital twin), and write `results.json` and one parameter file per step.
//!
//! Exit status: 0 every step computed, 3 some failed (the others are written, and the
//! failures listed), 1 the campaign does not check (or the twin given contradicts its
//! instrument), 2 a usage or I/O error.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::interpret::write::{WriteOptions, check_output_folder, replaceable, write_outputs_with};
use crate::interpret::{ExecuteOptions, SourceChoice, SourceProblem, execute_with, open_source};

/// Arguments of `fluxcamp run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The campaign (`.camp`); `-` for standard input (its sources are named relative to the
    /// current folder, its outputs go to `out/stdin` unless `--out` says where).
    #[arg(value_name = "CAMPAIGN")]
    pub campaign: PathBuf,
    /// Read measurement files under this data root instead of the campaign's source.
    #[arg(long, value_name = "DIR", conflicts_with = "twin")]
    pub data: Option<PathBuf>,
    /// Simulate with this twin truth instead of the campaign's source.
    #[arg(long, value_name = "TWIN")]
    pub twin: Option<PathBuf>,
    /// Seed of the twin.
    #[arg(long, default_value_t = 2014)]
    pub seed: u64,
    /// Output directory; default `out/<campaign file stem>/`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (results are identical for every number).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print the time spent in each phase (parse and check, plan, data, analysis, write).
    #[arg(long)]
    pub timings: bool,
    /// Also print the report to `report.pdf` with a headless Chromium (`chromium` on PATH,
    /// or the command in FLUXCAMP_CHROMIUM); without one, the other outputs are written and a
    /// warning says why there is no PDF.
    #[arg(long)]
    pub pdf: bool,
    /// `json`: also print a summary object on stdout (steps computed and failed, the data's
    /// provenance, the files written), for scripts.
    #[arg(long, value_enum, default_value_t = RunFormat::Text)]
    pub format: RunFormat,
    /// Predict every step's statistical part afresh, neither reading nor writing the cache
    /// (FLUXCAMP_CACHE_DIR, else `$XDG_CACHE_HOME/fluxcamp`, else `~/.cache/fluxcamp`);
    /// the results are the same bytes either way.
    #[arg(long)]
    pub no_cache: bool,
}

/// What `fluxcamp run` prints besides its messages on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RunFormat {
    /// Messages on stderr only.
    Text,
    /// Messages on stderr and one JSON summary object on stdout.
    Json,
}

/// Runs `fluxcamp run`, reporting to `err`; returns the exit status.
pub fn run_to(args: &RunArgs, err: &mut dyn Write) -> u8 {
    let started = Instant::now();
    let name = super::common::input_name(&args.campaign);
    // The campaign's own sources must be there unless others are given instead; a twin given
    // is still held to the campaign's instrument when the source is opened.
    let uses = super::common::UsesSources {
        data: args.data.is_none() && args.twin.is_none(),
        twin: args.data.is_none() && args.twin.is_none(),
    };
    let loaded =
        match super::common::load_checked_campaign(&args.campaign, uses, "nothing computed", err) {
            Ok(l) => l,
            Err(status) => return status,
        };
    let check_s = started.elapsed().as_secs_f64();
    let (bytes, campaign) = (&loaded.bytes, &loaded.campaign);
    let phase = Instant::now();
    let plan = match super::common::plan_or_report(campaign, err) {
        Ok(p) => p,
        Err(status) => return status,
    };
    let plan_s = phase.elapsed().as_secs_f64();
    let base = args.campaign.parent().unwrap_or(Path::new("."));
    let choice = SourceChoice {
        data: args.data.clone(),
        twin: args.twin.clone(),
        seed: args.seed,
    };
    let opened = match open_source(&plan, base, &choice) {
        Ok(o) => o,
        Err(SourceProblem::NoSource) => {
            let _ = writeln!(
                err,
                "error: {name} names no data source; give --data DIR or --twin TWIN"
            );
            return 2;
        }
        Err(SourceProblem::DataRootNotAFolder(dir)) => {
            let _ = writeln!(
                err,
                "error: the data root {} is not a folder; give --data the folder that holds the measurement files",
                dir.display()
            );
            return 2;
        }
        Err(e @ SourceProblem::TwinContradicts { .. }) => {
            let _ = writeln!(err, "error: {e}");
            return 1;
        }
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return 2;
        }
    };
    let out_dir = args.out.clone().unwrap_or_else(|| {
        let stem = if super::common::is_standard_stream(&args.campaign) {
            Some(std::ffi::OsStr::new("stdin"))
        } else {
            args.campaign.file_stem()
        };
        let stem = stem
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "campaign".into());
        PathBuf::from("out").join(stem)
    });
    // Outputs never go into the folders the run reads.
    let campaign_dir = (!base.as_os_str().is_empty()).then_some(base);
    if let Err(e) = check_output_folder(&out_dir, opened.data_root.as_deref(), campaign_dir)
        .and_then(|()| replaceable(&out_dir))
    {
        let _ = writeln!(err, "error: {e}");
        return 2;
    }

    let bar = super::common::Bar(super::common::progress_bar(0));
    let source = opened.source.as_ref();
    let twin = opened.twin.as_ref();
    let options = ExecuteOptions {
        prediction_cache: (!args.no_cache)
            .then(crate::interpret::prediction::default_cache_dir)
            .flatten(),
    };
    let mut run = match args.jobs {
        Some(jobs) => match rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
        {
            Ok(pool) => pool.install(|| execute_with(&plan, bytes, source, twin, &bar, &options)),
            Err(e) => {
                let _ = writeln!(err, "error: cannot start {jobs} workers: {e}");
                return 2;
            }
        },
        None => execute_with(&plan, bytes, source, twin, &bar, &options),
    };
    run.timings.check_s = check_s;
    run.timings.plan_s = plan_s;

    let phase = Instant::now();
    let options = WriteOptions {
        pdf: args.pdf,
        generated_utc: Some(crate::interpret::write::generated_utc_now()),
    };
    let written = match write_outputs_with(&run, &plan, &out_dir, &options) {
        Ok(w) => w,
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return 2;
        }
    };
    for w in &written.warnings {
        let _ = writeln!(err, "warning: {w}");
    }
    let comparison = crate::results::comparison::tally(&run.results.comparison);
    for e in run.results.comparison.iter().filter(|e| e.unexplained()) {
        let _ = writeln!(
            err,
            "warning: {} {}{}: printed {}, reproduced {}, outside its tolerance {:.3e} {}",
            e.step,
            e.quantity,
            e.at_hz.map(|f| format!(" at {f} Hz")).unwrap_or_default(),
            e.printed_text,
            e.reproduced.unwrap_or(f64::NAN),
            e.tolerance,
            match e.explanation_bound {
                Some(b) => format!("and outside the bound {b:.3e} its explanation claims"),
                None => "with no explanation in the campaign".to_owned(),
            }
        );
    }
    if comparison.compared > 0 {
        let _ = writeln!(
            err,
            "compared {} printed values: {} within tolerance, {} outside with an explanation, {} outside unexplained{}{}",
            comparison.compared,
            comparison.within,
            comparison.explained,
            comparison.unexplained,
            if comparison.excluded > 0 {
                format!(", {} excluded by the analysis", comparison.excluded)
            } else {
                String::new()
            },
            if comparison.not_reproduced > 0 {
                format!(", {} not reproduced", comparison.not_reproduced)
            } else {
                String::new()
            }
        );
    }
    run.timings.write_s = phase.elapsed().as_secs_f64();
    if args.timings {
        let timings = &run.timings;
        let ms = |s: f64| format!("{:.1} ms", s * 1e3);
        let workers = args.jobs.unwrap_or_else(rayon::current_num_threads);
        let _ = writeln!(
            err,
            "timings: parse and check {}, plan {}, {} {} and analysis {} (summed over steps; \
             {} wall on {workers} workers, the prediction {} beside them), thermal fits {}, figures: data {} and render {} \
             ({} figures), report {}, write {}, total {}",
            ms(timings.check_s),
            ms(timings.plan_s),
            if matches!(
                run.results.campaign.data,
                Some(crate::data::Provenance::Twin { .. })
            ) {
                "simulate"
            } else {
                "read"
            },
            ms(timings.data_s),
            ms(timings.analysis_s),
            ms(timings.measurement_wall_s),
            if timings.prediction_cached {
                format!("read from the cache in {}", ms(timings.prediction_s))
            } else {
                ms(timings.prediction_s)
            },
            ms(timings.thermal_s),
            ms(timings.figures_s),
            ms(timings.render_s),
            written.figures,
            ms(timings.report_s),
            ms(timings.write_s),
            ms(started.elapsed().as_secs_f64())
        );
    }
    for f in &run.results.failures {
        let _ = writeln!(
            err,
            "failed {}{}: {}",
            f.step,
            f.file
                .as_deref()
                .map(|x| format!(" ({x})"))
                .unwrap_or_default(),
            f.error
        );
    }
    let _ = writeln!(
        err,
        "computed {} of {} steps from {}; wrote {}, report.md, report.html, {} figures and {} parameter files{}",
        run.computed(),
        plan.steps.len(),
        run.results.campaign.data_source,
        written.results.display(),
        written.figures,
        written.parameter_files,
        match (written.instrument_calibration, written.frames_kernel) {
            (true, true) => format!(
                ", {} and {}",
                crate::interpret::write::INSTRUMENT_CALIBRATION,
                crate::interpret::write::FRAMES_KERNEL
            ),
            (true, false) => format!(", and {}", crate::interpret::write::INSTRUMENT_CALIBRATION),
            _ => String::new(),
        }
    );
    if let Some(pages) = written.pdf_pages {
        let _ = writeln!(err, "printed report.pdf: {pages} pages");
    }
    let status = if run.results.failures.is_empty() {
        0
    } else {
        3
    };
    if args.format == RunFormat::Json {
        let parameter_files: Vec<String> = plan
            .steps
            .iter()
            .filter(|s| !run.results.failures.iter().any(|f| f.step == s.id))
            .map(|s| s.parameter_output())
            .collect();
        let summary = serde_json::json!({
            "campaign": run.results.campaign.name,
            "document": run.results.campaign.document,
            "campaign_sha256": run.results.campaign.source_sha256,
            "data": run.results.campaign.data,
            "simulated": run.simulated,
            "out": out_dir.display().to_string(),
            "results": written.results.display().to_string(),
            "steps": plan.steps.len(),
            "computed": run.computed(),
            "failed": run.results.failures,
            "figures": written.figures,
            "parameter_files": parameter_files,
            "pdf_pages": written.pdf_pages,
            "instrument_calibration": written
                .instrument_calibration
                .then_some(crate::interpret::write::INSTRUMENT_CALIBRATION),
            "warnings": written.warnings,
            "comparison": comparison,
            "status": status,
        });
        let mut stdout = std::io::stdout().lock();
        if let Err(e) = writeln!(stdout, "{summary}").and_then(|()| stdout.flush()) {
            let _ = writeln!(err, "error: cannot write the summary: {e}");
            return 2;
        }
    }
    status
}
