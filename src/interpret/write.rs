//! Writing a [`Run`] to its output folder: `results.json`, the figures, `report.md`,
//! `report.html` and one parameter file per step, the folder built whole beside the old one
//! and put in its place, and kept apart from the folders the run reads.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::Run;
use crate::plan::Plan;

pub use super::atomic::write_atomically;

/// `path` with every existing leading part resolved (symbolic links, `.` and `..`), so that two
/// spellings of one folder compare equal even before the last parts exist.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(real) = existing.canonicalize() {
            let mut out = real;
            for part in rest.iter().rev() {
                out.push(part);
            }
            return out;
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// Whether `path` is `dir` or lies inside it.
pub fn is_within(path: &Path, dir: &Path) -> bool {
    resolved(path).starts_with(resolved(dir))
}

/// Refuses an output folder that would mix a run's outputs with what it reads, whatever the
/// working directory: one inside the data root or holding it (its files would be taken for
/// measurements, or replaced with the folder), and one that holds the campaign's own folder
/// (a run replaces its output folder). A folder inside the campaign's folder is a project's
/// `out/` beside its campaign, and allowed. The message says which.
pub fn check_output_folder(
    out_dir: &Path,
    data_root: Option<&Path>,
    campaign_dir: Option<&Path>,
) -> Result<(), String> {
    let shown = |p: &Path| {
        if p.as_os_str().is_empty() {
            ".".to_owned()
        } else {
            p.display().to_string()
        }
    };
    if let Some(root) = data_root {
        if is_within(out_dir, root) {
            return Err(format!(
                "the output folder {} is inside the data root {}; give --out a folder outside it",
                shown(out_dir),
                shown(root)
            ));
        }
        if is_within(root, out_dir) {
            return Err(format!(
                "the output folder {} holds the data root {}; give --out a folder beside it",
                shown(out_dir),
                shown(root)
            ));
        }
    }
    let campaign_dir = campaign_dir.unwrap_or(Path::new("."));
    if is_within(campaign_dir, out_dir) {
        return Err(format!(
            "the output folder {} holds the campaign's folder {}, which a run would replace; give --out a folder inside or beside it",
            shown(out_dir),
            shown(campaign_dir)
        ));
    }
    Ok(())
}

/// What [`write_outputs`] wrote, and what it could not.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Written {
    /// Path of `results.json`.
    pub results: PathBuf,
    /// Figures written.
    pub figures: usize,
    /// Parameter files written.
    pub parameter_files: usize,
    /// Whether the combined instrument calibration, `calibration.toml`, was written.
    pub instrument_calibration: bool,
    /// Whether the SPICE frames kernel of the campaign's sensor frames was written.
    pub frames_kernel: bool,
    /// The pages of `report.pdf`, where it was printed.
    pub pdf_pages: Option<usize>,
    /// Problems that did not stop the writing (a figure not drawn, an old one not removed).
    pub warnings: Vec<String>,
}

/// Why the outputs could not all be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// The file that marks a folder as a fluxcamp output folder, which a later run may replace.
pub const OUTPUT_MARKER: &str = ".fluxcamp-output";

/// Whether `dir` may be replaced by a run's outputs: it does not exist, is empty, or holds
/// the outputs of an earlier run (the marker, or a `results.json` of fluxcamp's format).
pub fn replaceable(dir: &Path) -> Result<(), String> {
    let Ok(mut entries) = std::fs::read_dir(dir) else {
        return if dir.exists() {
            Err(format!("{} is not a folder", dir.display()))
        } else {
            Ok(())
        };
    };
    if entries.next().is_none() || dir.join(OUTPUT_MARKER).is_file() {
        return Ok(());
    }
    let earlier = std::fs::read_to_string(dir.join("results.json"))
        .is_ok_and(|text| text.contains("\"fluxcamp-results/"));
    if earlier {
        return Ok(());
    }
    Err(format!(
        "{} holds files that are not a fluxcamp run's outputs; a run replaces its output folder \
         as a whole, so give --out a new or empty folder, or one an earlier run wrote",
        dir.display()
    ))
}

/// The folders beside `out_dir` in which a run builds its outputs and parks the old ones:
/// `.<name>.staging-<pid>` and `.<name>.old-<pid>`.
fn sibling(out_dir: &Path, what: &str) -> PathBuf {
    let name = out_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    out_dir.with_file_name(format!(".{name}.{what}-{}", std::process::id()))
}

/// Removes what killed runs left beside `out_dir`: their staging and parked folders.
fn remove_leftovers(out_dir: &Path, warnings: &mut Vec<String>) {
    let (Some(parent), Some(name)) = (out_dir.parent(), out_dir.file_name()) else {
        return;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let prefixes = [".staging-", ".old-"].map(|w| format!(".{}{w}", name.to_string_lossy()));
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        if prefixes.iter().any(|p| file_name.starts_with(p.as_str()))
            && let Err(e) = std::fs::remove_dir_all(entry.path())
        {
            warnings.push(format!(
                "cannot remove {} left by an earlier run: {e}",
                entry.path().display()
            ));
        }
    }
}

/// Puts the folder `staging` in the place of `out_dir`, leaving the old outputs at `parked`
/// (if there were any). Where the system can exchange two folders in one step (Linux's
/// `RENAME_EXCHANGE`), a reader finds the old outputs or the new ones at every moment; else
/// the old ones step aside first, and for an instant there is no folder at all.
fn put_in_place(staging: &Path, out_dir: &Path, parked: &Path) -> std::io::Result<()> {
    if !out_dir.exists() {
        return std::fs::rename(staging, out_dir);
    }
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        if renameat_with(CWD, staging, CWD, out_dir, RenameFlags::EXCHANGE).is_ok() {
            // `staging` holds the old outputs now.
            return std::fs::rename(staging, parked);
        }
    }
    std::fs::rename(out_dir, parked)?;
    std::fs::rename(staging, out_dir).inspect_err(|_| {
        let _ = std::fs::rename(parked, out_dir);
    })
}

/// Makes the directory entries of `dir` durable.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

/// The combined instrument calibration's file name in the output folder.
pub const INSTRUMENT_CALIBRATION: &str = "calibration.toml";

pub use crate::results::spice::FRAMES_KERNEL;

/// What a run writes besides its fixed outputs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Print the report to `report.pdf` with a headless Chromium, where one is installed.
    pub pdf: bool,
    /// When the calibration files are written, UTC, as RFC 3339: the command line gives its
    /// clock (or `SOURCE_DATE_EPOCH`); without it the files say no time.
    pub generated_utc: Option<String>,
}

/// Now, UTC as RFC 3339, for [`WriteOptions::generated_utc`]: `SOURCE_DATE_EPOCH` (seconds
/// since 1970) where the environment sets it, so that a run can be repeated byte for byte,
/// else the clock.
pub fn generated_utc_now() -> String {
    let seconds = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    crate::results::parameters::utc_timestamp(seconds)
}

/// The SPICE frames kernel of `frames` from the calibration file `text` as written, so that
/// the kernel's matrices are the file's.
fn frames_kernel(
    frames: &[crate::plan::SpiceFramePlan],
    text: &str,
    generated_utc: Option<&str>,
) -> Result<String, String> {
    use crate::interpret::apply::{CalibrationFile, read_calibration};
    let file = read_calibration(text).map_err(|e| e.to_string())?;
    let parts: Vec<(&str, &crate::results::instrument::InstrumentCalibration)> = match &file {
        CalibrationFile::Instrument(c) => vec![("", c.as_ref())],
        CalibrationFile::Set(set) => set.parts.iter().map(|(p, c)| (p.as_str(), c)).collect(),
        CalibrationFile::Linear(_) => return Err("calibration.toml is a step's file".to_owned()),
    };
    let sources = crate::results::spice::frame_sources(frames, &parts)?;
    crate::results::spice::frames_kernel(&sources, generated_utc)
}

/// [`write_outputs_with`] the default options: no PDF.
pub fn write_outputs(run: &Run, plan: &Plan, out_dir: &Path) -> Result<Written, WriteError> {
    write_outputs_with(run, plan, out_dir, &WriteOptions::default())
}

/// Writes every output of `run` (of `plan`) as the folder `out_dir`: built whole in a staging
/// folder beside it, then put in the place of the old one, so that a reader sees the earlier
/// run's complete outputs or this run's, never a mix and nothing stale. What killed runs left
/// beside it is removed first. A folder that holds anything but an earlier run's outputs is
/// not replaced.
pub fn write_outputs_with(
    run: &Run,
    plan: &Plan,
    out_dir: &Path,
    options: &WriteOptions,
) -> Result<Written, WriteError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| WriteError { path, source }
    };
    replaceable(out_dir).map_err(|e| WriteError {
        path: out_dir.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    let mut warnings = Vec::new();
    remove_leftovers(out_dir, &mut warnings);
    if let Some(parent) = out_dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    let staging = sibling(out_dir, "staging");
    let built = build_outputs(run, plan, &staging, options);
    let mut written = match built {
        Ok(w) => w,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    written.warnings.splice(0..0, warnings);
    // A calibration issued again under the version it had is a new issue nobody can tell
    // from the old: said before the old one goes.
    if let (Ok(old), Ok(new)) = (
        std::fs::read_to_string(out_dir.join(INSTRUMENT_CALIBRATION)),
        std::fs::read_to_string(staging.join(INSTRUMENT_CALIBRATION)),
    ) && let Some(why) = crate::results::parameters::reissue_problem(&old, &new)
    {
        written.warnings.push(format!(
            "{INSTRUMENT_CALIBRATION} replaces the earlier one here: {why}"
        ));
    }
    // The new outputs take the old ones' place, and the old ones go.
    let parked = sibling(out_dir, "old");
    let had_old = out_dir.exists();
    if let Err(source) = put_in_place(&staging, out_dir, &parked) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(WriteError {
            path: out_dir.to_path_buf(),
            source,
        });
    }
    if let Some(parent) = out_dir.parent() {
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        sync_dir(parent).map_err(io(parent))?;
    }
    if had_old && let Err(e) = std::fs::remove_dir_all(&parked) {
        written.warnings.push(format!(
            "cannot remove the earlier outputs parked at {}: {e}",
            parked.display()
        ));
    }
    written.results = out_dir.join("results.json");
    Ok(written)
}

/// Writes every output of `run` into the new folder `dir`, each file made durable, and the
/// folder's entries too.
fn build_outputs(
    run: &Run,
    plan: &Plan,
    dir: &Path,
    options: &WriteOptions,
) -> Result<Written, WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    // The report's files and the calibration files are independent: written side by side,
    // the warnings in the order one after the other would give them.
    let (report, calibration) = rayon::join(
        || write_report_files(run, dir, options),
        || write_calibration_files(run, plan, dir, options),
    );
    let (report, calibration) = (report?, calibration?);
    let mut warnings = report.warnings;
    warnings.extend(calibration.warnings);
    let written = Written {
        figures: report.figures,
        pdf_pages: report.pdf_pages,
        warnings,
        ..calibration
    };
    write_named(
        dir.join(OUTPUT_MARKER),
        b"The outputs of one fluxcamp run; the next run into this folder replaces it whole.\n",
    )?;
    sync_files(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    for sub in ["figures", "parameters"] {
        let sub = dir.join(sub);
        if sub.is_dir() {
            sync_dir(&sub).map_err(|source| WriteError { path: sub, source })?;
        }
    }
    sync_dir(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    Ok(written)
}

/// Writes `bytes` to the new file `path`, the error naming it.
fn write_named(path: PathBuf, bytes: &[u8]) -> Result<(), WriteError> {
    write_file(&path, bytes).map_err(|source| WriteError { path, source })
}

/// Writes `results.json`, the figures, the report and its PDF into `dir`.
fn write_report_files(
    run: &Run,
    dir: &Path,
    options: &WriteOptions,
) -> Result<Written, WriteError> {
    let mut written = Written::default();
    let json = serde_json::to_string_pretty(&run.results).map_err(|e| WriteError {
        path: dir.join("results.json"),
        source: std::io::Error::other(e),
    })? + "\n";
    write_named(dir.join("results.json"), json.as_bytes())?;
    let figures_dir = dir.join("figures");
    for f in &run.figures {
        match &f.svg {
            Ok(svg) => {
                write_named(
                    figures_dir.join(format!("{}.svg", f.figure.name)),
                    svg.as_bytes(),
                )?;
                written.figures += 1;
            }
            Err(e) => written
                .warnings
                .push(format!("figure {} could not be drawn: {e}", f.figure.name)),
        }
    }
    write_named(dir.join("report.md"), run.report_md.as_bytes())?;
    write_named(dir.join("report.html"), run.report_html.as_bytes())?;
    if options.pdf {
        // Printed from the staged page, so that the PDF is of this run's report and is put in
        // place with it, or not at all.
        match super::pdf::find_chromium() {
            None => written.warnings.push(format!(
                "report.pdf not written: no Chromium found (install the `chromium` package, or name the browser in {})",
                super::pdf::CHROMIUM_VARIABLE
            )),
            Some(chromium) => {
                let pdf = dir.join("report.pdf");
                match super::pdf::print_to_pdf(&chromium, &dir.join("report.html"), &pdf) {
                    Ok(()) => {
                        written.pdf_pages = std::fs::read(&pdf)
                            .ok()
                            .map(|bytes| super::pdf::page_count(&bytes));
                    }
                    Err(why) => {
                        let _ = std::fs::remove_file(&pdf);
                        written
                            .warnings
                            .push(format!("report.pdf not written: {why}"));
                    }
                }
            }
        }
    }
    Ok(written)
}

/// Writes the parameter files, `calibration.toml` and the SPICE frames kernel into `dir`.
fn write_calibration_files(
    run: &Run,
    plan: &Plan,
    dir: &Path,
    options: &WriteOptions,
) -> Result<Written, WriteError> {
    let mut written = Written::default();
    let context = crate::results::parameters::Context {
        results: &run.results,
        parts: plan
            .report
            .parts
            .as_ref()
            .map(|(s, e)| (s.as_str(), e.as_str())),
        simulated: run.simulated,
        conversion_nt_per_count: plan.instrument.conversion_nt_per_count,
        release: crate::results::parameters::Release::new(
            options.generated_utc.clone(),
            plan.report.calibration.as_ref(),
        ),
    };
    for (id, text) in parameter_files(run, plan, &context) {
        let step = plan.steps.iter().find(|s| s.id == id);
        let file_name =
            crate::plan::parameter_output_name(&id, step.and_then(|s| s.parameter_file.as_deref()));
        let path = dir.join("parameters").join(&file_name);
        if let Some(why) = crate::plan::unsafe_file_name(&file_name) {
            return Err(WriteError {
                path,
                source: std::io::Error::other(format!("not a single file name: {why}")),
            });
        }
        if path.exists() {
            return Err(WriteError {
                path,
                source: std::io::Error::other("two steps would write this parameter file"),
            });
        }
        let text = text.map_err(|e| WriteError {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        write_named(path, text.as_bytes())?;
        written.parameter_files += 1;
    }
    // The combined calibration needs the thermal fits: a campaign without them has none to
    // write, and one whose fits failed or are ambiguous says why not.
    let has_thermal = plan
        .steps
        .iter()
        .any(|s| matches!(s.kind, crate::plan::PlannedKind::Thermal { .. }));
    let channel = crate::report::figures::ChannelNames::of(plan).sensor;
    let calibration = if crate::results::instrument::calibrated_parts(&run.results).is_empty() {
        crate::results::instrument::instrument_calibration(&context, Some(&channel))
            .and_then(with_test_vectors)
            .and_then(|c| crate::results::instrument::to_toml(&c))
    } else {
        // One calibration per sensor and range; a part without its fits is named, the others
        // are written.
        // Each part's temperature is its sensor's own channel, where it has one.
        let channel_of = |label: &str| {
            let own = plan.steps.iter().find_map(|s| {
                (s.part.label().as_deref() == Some(label))
                    .then(|| s.part.temperature_channel.clone())
                    .flatten()
            });
            Some(own.unwrap_or_else(|| channel.clone()))
        };
        let (mut set, missing) = crate::results::instrument::calibration_set(&context, &channel_of);
        let mut missing = missing;
        set.parts.retain(
            |part, calibration| match crate::interpret::apply::instrument_test_vectors(calibration)
            {
                Ok(vectors) => {
                    calibration.test_vectors = vectors;
                    true
                }
                Err(e) => {
                    missing.push((part.clone(), e.to_string()));
                    false
                }
            },
        );
        for (part, why) in missing {
            written.warnings.push(format!(
                "{INSTRUMENT_CALIBRATION} holds no calibration of {part}: {why}"
            ));
        }
        if set.parts.is_empty() {
            Err("no sensor and range has its thermal linear and offset fits".to_owned())
        } else {
            crate::results::instrument::set_to_toml(&set)
        }
    };
    match calibration {
        Ok(text) => {
            write_named(dir.join(INSTRUMENT_CALIBRATION), text.as_bytes())?;
            written.instrument_calibration = true;
            let frames = &plan.instrument.spice_frames;
            if !frames.is_empty() {
                match frames_kernel(frames, &text, options.generated_utc.as_deref()) {
                    Ok(kernel) => {
                        write_named(dir.join(FRAMES_KERNEL), kernel.as_bytes())?;
                        written.frames_kernel = true;
                    }
                    Err(why) => written
                        .warnings
                        .push(format!("{FRAMES_KERNEL} not written: {why}")),
                }
            }
        }
        Err(why) if has_thermal => written
            .warnings
            .push(format!("{INSTRUMENT_CALIBRATION} not written: {why}")),
        Err(_) => {}
    }
    Ok(written)
}

/// Writes a new file; [`sync_files`] makes it durable with the others.
fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut file = std::fs::File::create_new(path)?;
    file.write_all(bytes)
}

/// Makes every file under `dir` durable before the folder is put in place: one `syncfs` of
/// its file system on Linux (a hundred `fsync`s in a row cost a fifth of a run), else one
/// `fsync` per file.
fn sync_files(dir: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        if rustix::fs::syncfs(std::fs::File::open(dir)?).is_ok() {
            return Ok(());
        }
    }
    let mut stack = vec![dir.to_path_buf()];
    while let Some(folder) = stack.pop() {
        for entry in std::fs::read_dir(&folder)? {
            let path = entry?.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                std::fs::File::open(&path)?.sync_all()?;
            }
        }
    }
    Ok(())
}

/// `calibration` with its known answers, or why its model gives none (its angles give no
/// orthogonalisation at the edge of its validity: it is not written then).
fn with_test_vectors(
    mut calibration: crate::results::instrument::InstrumentCalibration,
) -> Result<crate::results::instrument::InstrumentCalibration, String> {
    calibration.test_vectors = crate::interpret::apply::instrument_test_vectors(&calibration)
        .map_err(|e| e.to_string())?;
    Ok(calibration)
}

/// Every step's calibration file as its step id and TOML text, in the order of `results.json`.
fn parameter_files(
    run: &Run,
    plan: &Plan,
    context: &crate::results::parameters::Context<'_>,
) -> Vec<(String, Result<String, String>)> {
    use crate::results::parameters::{parameter_file, to_toml};
    fn one<T: serde::Serialize + Clone>(
        kind: &str,
        id: &str,
        entry: &T,
        plan: &Plan,
        context: &crate::results::parameters::Context<'_>,
        test_vectors: impl Fn(
            &crate::results::parameters::ParameterFile<T>,
        ) -> Vec<crate::results::parameters::TestVector>,
    ) -> (String, Result<String, String>) {
        let step = plan.steps.iter().find(|s| s.id == id);
        let analysis = step.map_or_else(Default::default, |s| {
            s.view()
                .settings
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v))
                .collect()
        });
        let file = parameter_file(
            kind,
            entry,
            step.and_then(|s| s.section.as_deref()),
            step.and_then(|s| s.parameter_file.as_deref()),
            analysis,
            context,
        );
        let file = file.map(|mut f| {
            f.test_vectors = test_vectors(&f);
            f
        });
        (id.to_owned(), file.and_then(|f| to_toml(&f)))
    }
    // Only a linear step's file calibrates samples; the others hold no model to prove.
    let r = &run.results;
    let linear = crate::interpret::apply::linear_test_vectors;
    r.linear
        .iter()
        .map(|x| one("linear", &x.id, x, plan, context, linear))
        .chain(
            r.offset
                .iter()
                .map(|x| one("offset", &x.id, x, plan, context, |_| Vec::new())),
        )
        .chain(
            r.frequency
                .iter()
                .map(|x| one("frequency", &x.id, x, plan, context, |_| Vec::new())),
        )
        .chain(
            r.thermal
                .iter()
                .map(|x| one("thermal", &x.id, x, plan, context, |_| Vec::new())),
        )
        .collect()
}
