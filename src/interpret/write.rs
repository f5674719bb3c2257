//! Writing a [`Run`] to its output folder: `results.json`, the figures, `report.md`,
//! `report.html` and one parameter file per step, each written atomically (a temporary file
//! beside it, then a rename), and the folder kept apart from the folders the run reads.

use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::Run;
use crate::plan::Plan;

/// The sha256 of `bytes` as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let temporary = path.with_extension("partial");
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// A JSON value as TOML: nulls are dropped from tables and written as "" in arrays.
pub fn json_to_toml(value: &serde_json::Value) -> Option<toml::Value> {
    use serde_json::Value as J;
    Some(match value {
        J::Null => return None,
        J::Bool(b) => toml::Value::Boolean(*b),
        J::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(0.0)),
        },
        J::String(s) => toml::Value::String(s.clone()),
        J::Array(items) => toml::Value::Array(
            items
                .iter()
                .map(|v| json_to_toml(v).unwrap_or_else(|| toml::Value::String(String::new())))
                .collect(),
        ),
        J::Object(map) => toml::Value::Table(
            map.iter()
                .filter_map(|(k, v)| Some((k.clone(), json_to_toml(v)?)))
                .collect(),
        ),
    })
}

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

/// Refuses an output folder inside the folders a run reads: the data root, and the
/// campaign's folder unless that is the working directory itself. The message says which.
pub fn check_output_folder(
    out_dir: &Path,
    data_root: Option<&Path>,
    campaign_dir: Option<&Path>,
) -> Result<(), String> {
    for (what, dir) in [
        ("data root", data_root),
        ("campaign's folder", campaign_dir),
    ] {
        let Some(dir) = dir else { continue };
        if is_within(out_dir, dir)
            && !(what == "campaign's folder" && is_within(Path::new("."), dir))
        {
            return Err(format!(
                "the output folder {} is inside the {what} {}; give --out a folder outside it",
                out_dir.display(),
                dir.display()
            ));
        }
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

/// Writes every output of `run` (of `plan`) under `out_dir`, each atomically, and removes the
/// figures an older run left that this one did not draw.
pub fn write_outputs(run: &Run, plan: &Plan, out_dir: &Path) -> Result<Written, WriteError> {
    let write = |path: PathBuf, bytes: &[u8]| {
        write_atomically(&path, bytes).map_err(|source| WriteError { path, source })
    };
    let mut written = Written {
        results: out_dir.join("results.json"),
        ..Written::default()
    };
    let json = serde_json::to_string_pretty(&run.results).map_err(|e| WriteError {
        path: written.results.clone(),
        source: std::io::Error::other(e),
    })? + "\n";
    write(written.results.clone(), json.as_bytes())?;
    let figures_dir = out_dir.join("figures");
    for f in &run.figures {
        match &f.svg {
            Ok(svg) => {
                write(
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
    let current: BTreeSet<String> = run
        .drawn()
        .map(|(f, _)| format!("{}.svg", f.name))
        .collect();
    remove_stale_figures(&figures_dir, &current, &mut written.warnings);
    write(out_dir.join("report.md"), run.report_md.as_bytes())?;
    write(out_dir.join("report.html"), run.report_html.as_bytes())?;
    for (id, value) in parameter_entries(run) {
        let step = plan.steps.iter().find(|s| s.id == id);
        let file_name =
            crate::plan::parameter_output_name(&id, step.and_then(|s| s.parameter_file.as_deref()));
        if let Some(why) = crate::plan::unsafe_file_name(&file_name) {
            return Err(WriteError {
                path: out_dir.join("parameters").join(&file_name),
                source: std::io::Error::other(format!("not a single file name: {why}")),
            });
        }
        let Some(table) = json_to_toml(&value) else {
            continue;
        };
        let text = format!(
            "# fluxcamp calibration parameters of step `{id}`{}\n# Vectors are [x, y, z] in sensor coordinates; matrices row-major; polynomials ascending in T [°C].\n{}",
            step.and_then(|s| s.section.as_deref())
                .map(|s| format!(" (report section {s})"))
                .unwrap_or_default(),
            toml::to_string(&table).unwrap_or_default()
        );
        write(out_dir.join("parameters").join(&file_name), text.as_bytes())?;
        written.parameter_files += 1;
    }
    Ok(written)
}

/// Every result of a run as its step id and JSON value, in the order of `results.json`.
fn parameter_entries(run: &Run) -> Vec<(String, serde_json::Value)> {
    let r = &run.results;
    let entries = r
        .linear
        .iter()
        .map(|x| (x.id.clone(), serde_json::to_value(x)))
        .chain(
            r.offset
                .iter()
                .map(|x| (x.id.clone(), serde_json::to_value(x))),
        )
        .chain(
            r.frequency
                .iter()
                .map(|x| (x.id.clone(), serde_json::to_value(x))),
        )
        .chain(
            r.thermal
                .iter()
                .map(|x| (x.id.clone(), serde_json::to_value(x))),
        );
    entries.filter_map(|(id, v)| Some((id, v.ok()?))).collect()
}

/// Removes the SVG files under `dir` that are not `current`, so that the figures folder shows
/// this run and nothing older.
fn remove_stale_figures(dir: &Path, current: &BTreeSet<String>, warnings: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".svg") && !current.contains(&name) {
            if let Err(e) = std::fs::remove_file(entry.path()) {
                warnings.push(format!("cannot remove the old figure {name}: {e}"));
            }
        }
    }
}
