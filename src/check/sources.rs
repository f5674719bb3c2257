//! The sources a campaign names, resolved against the campaign file's folder: a data root
//! that is not there, a twin truth that cannot be read or that contradicts the campaign's
//! instrument, is an error on the `source` line, with the path it resolved to.

use std::path::Path;

use crate::data::twin::TwinTruth;
use crate::data::twin::truth::RecorderSetting;
use crate::diagnostic::Diagnostic;
use crate::syntax::{Campaign, Spanned};

/// Where the campaign file is, and which of its sources a run will use.
#[derive(Debug, Clone, Copy)]
pub struct SourceContext<'a> {
    /// The folder of the campaign file; its sources are relative to it.
    pub base_dir: &'a Path,
    /// Check `source data` (not when the run is given another data root).
    pub data: bool,
    /// Check `source twin` (not when the run is given another twin or a data root).
    pub twin: bool,
}

impl<'a> SourceContext<'a> {
    /// Checks every source the campaign names, relative to `base_dir`.
    pub fn all(base_dir: &'a Path) -> Self {
        SourceContext {
            base_dir,
            data: true,
            twin: true,
        }
    }
}

/// The resolved path as the user can find it: the campaign's folder, as the user named the
/// campaign file, joined with the source.
fn shown(path: &Path) -> String {
    path.display().to_string()
}

/// Checks the sources of `c` in `context`.
pub fn check_sources(c: &Campaign, context: &SourceContext, diags: &mut Vec<Diagnostic>) {
    let Some(header) = &c.header else {
        return;
    };
    if context.data
        && let Some(data) = &header.source.data
    {
        let path = context.base_dir.join(&data.value);
        if !path.exists() {
            diags.push(missing("data root", data, &path).help(
                "create the folder and put the measurement files in it, or correct the path \
                 (it is relative to the campaign file)",
            ));
        } else if !path.is_dir() {
            diags.push(
                Diagnostic::error(
                    "camp::source::not_a_folder",
                    format!("the data root '{}' is not a folder", data.value),
                )
                .label(data.span, format!("resolves to {}", shown(&path)))
                .help("name the folder that holds the measurement files"),
            );
        } else {
            missing_files(c, &path, data, diags);
        }
    }
    if context.twin
        && let Some(twin) = &header.source.twin
    {
        let path = context.base_dir.join(&twin.value);
        match std::fs::read_to_string(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                diags.push(missing("twin truth", twin, &path).help(
                    "correct the path (it is relative to the campaign file), or copy the twin \
                     truth there",
                ))
            }
            Err(e) => diags.push(
                Diagnostic::error(
                    "camp::source::unreadable",
                    format!("the twin truth '{}' cannot be read: {e}", twin.value),
                )
                .label(twin.span, format!("resolves to {}", shown(&path)))
                .help("name a twin truth file that can be read"),
            ),
            Ok(text) => match TwinTruth::from_toml(&text) {
                Err(e) => diags.push(
                    Diagnostic::error(
                        "camp::source::invalid_twin",
                        format!("the twin truth '{}' is not a valid twin: {e}", twin.value),
                    )
                    .label(twin.span, format!("resolves to {}", shown(&path)))
                    .help("docs/twin.md lists every field of a twin truth"),
                ),
                Ok(truth) => {
                    contradictions(c, &truth, twin, &path, diags);
                    unsettled_steps(c, &truth, twin, diags);
                }
            },
        }
    }
}

/// The data-table rows whose measurement file is not under the data root at `root`: an error
/// where a step analyses the file (the run would fail that step), a warning for one only
/// listed. Rows marked `no_data` have no file to look for, and a name that would leave the root
/// is reported by the output checks.
fn missing_files(c: &Campaign, root: &Path, data: &Spanned<String>, diags: &mut Vec<Diagnostic>) {
    let data_root = crate::data::DataRoot::new(root);
    for row in c.days.iter().flat_map(|d| &d.rows) {
        if row.no_data.is_some() {
            continue;
        }
        let Ok(path) = data_root.measurement_path(&row.file.value) else {
            continue;
        };
        if path.is_file() {
            continue;
        }
        let analysing: Vec<&str> = c
            .steps
            .iter()
            .filter(|s| s.kind.files().iter().any(|f| f.value == row.file.value))
            .map(|s| s.name.value.as_str())
            .collect();
        let message = format!(
            "'{}' is not in the data root: there is no {} (nor the same name as .cdf)",
            row.file.value,
            shown(&path)
        );
        let d = if analysing.is_empty() {
            Diagnostic::warning("camp::source::listed_file_missing", message)
                .label(row.file.span, "listed here, analysed by no step")
        } else {
            Diagnostic::error("camp::source::file_missing", message).label(
                row.file.span,
                format!(
                    "analysed by {}",
                    analysing
                        .iter()
                        .map(|s| format!("`{s}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        };
        diags.push(
            d.label(data.span, format!("the data root, {}", shown(root)))
                .help("copy the file into the data root under that name (the facility's `\\` is a folder, `.csv` is added), or correct the row's file name"),
        );
    }
}

fn missing(what: &str, source: &Spanned<String>, path: &Path) -> Diagnostic {
    Diagnostic::error(
        "camp::source::missing",
        format!("the {what} '{}' does not exist", source.value),
    )
    .label(source.span, format!("resolves to {}", shown(path)))
}

/// Linear steps whose settle is shorter than the twin's coil needs: the transient after the
/// largest field step of the program, averaged over the samples the fit keeps of a dwell
/// (`A τ / T · e^(−settle/τ)` for a step of `A`, time constant `τ` and kept time `T`), above
/// the standard error of the twin's white noise over them, biases σ and the model error.
fn unsettled_steps(
    c: &Campaign,
    truth: &TwinTruth,
    twin: &Spanned<String>,
    diags: &mut Vec<Diagnostic>,
) {
    let tau_s = truth.coil.step_settling_s;
    let Some(instrument) = c.instrument.as_ref() else {
        return;
    };
    for step in &c.steps {
        let crate::syntax::StepKind::Linear(own) = &step.kind else {
            continue;
        };
        // The step's mode's rate, or the instrument's.
        let Some(rate_hz) = instrument.rate_of(&step.part) else {
            continue;
        };
        if !(tau_s > 0.0 && rate_hz > 0.0) {
            continue;
        }
        let settings = own.merged(c.linear_defaults.as_ref());
        let Some(file) = &settings.file else { continue };
        let Some(program) = c.program_of_file(&file.value) else {
            continue;
        };
        let (Some(dwell), Ok(played)) = (
            program.dwell.as_ref(),
            crate::plan::setups::field_program(program, |_| true, 0.0),
        ) else {
            continue;
        };
        let settle_s = settings
            .settle
            .as_ref()
            .map_or(crate::engine::LinearOptions::default().settle_s, |q| {
                q.value.value
            });
        let kept_s = dwell.value.value - settle_s;
        if kept_s <= 0.0 {
            continue;
        }
        let segments = played.segments();
        let largest_step_nt = segments
            .windows(2)
            .map(|w| (w[1].field_nt - w[0].field_nt).norm())
            .fold(0.0, f64::max);
        let left_nt = largest_step_nt * (-settle_s / tau_s).exp();
        let mean_left_nt = left_nt * tau_s / kept_s;
        let noise_nt = truth.noise.white_ent / (kept_s * rate_hz).sqrt();
        if mean_left_nt <= noise_nt {
            continue;
        }
        // Seconds as written, not as their binary fraction (25 s − 0.9 s is 24.1 s).
        let seconds = |s: f64| (s * 1e6).round() / 1e6;
        let mut d = Diagnostic::warning(
            "camp::source::settle_shorter_than_coil",
            format!(
                "`{}` keeps samples {} s after each field step, but the twin's coil settles with a time constant of {tau_s} s: the largest step of {}, {largest_step_nt:.0} nT, leaves {mean_left_nt:.2e} nT on average over the {} s kept, above the noise's {noise_nt:.2e} nT",
                step.name.value,
                seconds(settle_s),
                program.name.value,
                seconds(kept_s)
            ),
        )
        .label(step.name.span, "fitted with the transient in its samples");
        if let Some(settle) = &settings.settle {
            d = d.label(settle.span, "the settle");
        }
        let needed_s = tau_s * (largest_step_nt * tau_s / (kept_s * noise_nt)).ln();
        diags.push(
            d.label(twin.span, format!("the coil's time constant, {tau_s} s"))
                .help(format!(
                    "settle for at least {:.2} s, where the transient falls below the noise; it biases σ by the transient over the level and shows in the model error",
                    needed_s.max(settle_s)
                )),
        );
    }
}

/// A twin that records at another rate or conversion than the campaign declares would write
/// files the campaign then misreads.
fn contradictions(
    c: &Campaign,
    truth: &TwinTruth,
    twin: &Spanned<String>,
    path: &Path,
    diags: &mut Vec<Diagnostic>,
) {
    let Some(instrument) = &c.instrument else {
        return;
    };
    let found = truth.disagreements(
        instrument.sample_rate.as_ref().map(|q| q.value.value),
        instrument.conversion.as_ref().map(|q| q.value.value),
    );
    for disagreement in found {
        let (what, declared) = match disagreement.setting {
            RecorderSetting::SampleRate => ("sample rate", &instrument.sample_rate),
            RecorderSetting::Conversion => ("conversion", &instrument.conversion),
        };
        let Some(declared) = declared else { continue };
        diags.push(
            Diagnostic::error("camp::source::twin_contradicts", disagreement.to_string())
                .label(declared.span, format!("the campaign's {what}"))
                .label(twin.span, format!("resolves to {}", shown(path)))
                .help(format!(
                    "use a twin truth of this instrument, or correct the declared {what}"
                )),
        );
    }
}
