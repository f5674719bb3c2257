//! The predicted statistical part of every result, computed beside the measurements (it needs
//! the plan and the twin only) and kept in a cache keyed by everything it depends on, so a run
//! whose campaign, twin and noise model are unchanged does not predict them again.
//!
//! The cache holds the prediction as the results carry it (JSON, every number its shortest
//! round-trip text), so a run from the cache writes the bytes of a run without it. Its key is
//! the SHA-256 of this build's sources, the plan, the twin's truth, the noise model and where
//! that came from: a change to any of them, or to fluxcamp itself, misses. A cache that cannot
//! be read or written is passed over; it never fails a run.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::data::twin::TwinTruth;
use crate::plan::Plan;

/// The format of a cache entry; an entry of another is passed over.
const CACHE_FORMAT: &str = "fluxcamp prediction cache 1";

/// A hash of the sources this fluxcamp was built from (`build.rs`), so a cache entry of
/// another build, whose prediction may differ, is never taken.
const BUILD_SOURCES: &str = env!("FLUXCAMP_BUILD_SOURCES");

/// Every step's predicted statistical part and the noise model they come from, as the
/// results carry them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PredictedParts {
    /// `noise_model` of the results: where the model came from and its values.
    pub noise_model: serde_json::Value,
    /// Each predicted step's statistical part, by step id.
    pub steps: BTreeMap<String, serde_json::Value>,
}

/// The prediction of a run, and whether it came from the cache.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPrediction {
    /// The parts; `None` where no noise model predicts any.
    pub parts: Option<PredictedParts>,
    /// Whether they were read from the cache rather than computed.
    pub cached: bool,
}

/// One cache entry on disk.
#[derive(serde::Serialize, serde::Deserialize)]
struct Entry {
    format: String,
    key: String,
    /// SHA-256 of `parts` as serialised: an entry damaged on disk is passed over.
    parts_sha256: String,
    parts: PredictedParts,
}

/// The SHA-256 of `parts` as an entry serialises them.
fn parts_sha256(parts: &PredictedParts) -> Option<String> {
    let bytes = serde_json::to_vec(parts).ok()?;
    Some(crate::data::fingerprint::sha256_hex(&bytes))
}

/// Where fluxcamp caches predictions unless told otherwise: FLUXCAMP_CACHE_DIR, else
/// `$XDG_CACHE_HOME/fluxcamp`, else `$HOME/.cache/fluxcamp`; `None` where none is set. An
/// empty variable counts as unset, so `FLUXCAMP_CACHE_DIR=` falls through to the others.
pub fn default_cache_dir() -> Option<PathBuf> {
    let set = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    set("FLUXCAMP_CACHE_DIR")
        .map(PathBuf::from)
        .or_else(|| set("XDG_CACHE_HOME").map(|d| PathBuf::from(d).join("fluxcamp")))
        .or_else(|| set("HOME").map(|d| PathBuf::from(d).join(".cache").join("fluxcamp")))
}

/// The predicted parts of `plan` under its default noise model (the twin's, where `truth` is
/// given, changed by the instrument block), read from the cache under `cache_dir` where an
/// entry for exactly these inputs is there, else computed (and stored there).
pub fn predicted_parts(
    plan: &Plan,
    truth: Option<&TwinTruth>,
    cache_dir: Option<&Path>,
) -> RunPrediction {
    let Some((noise, source)) = crate::plan::noise::default_noise(plan, truth) else {
        return RunPrediction {
            parts: None,
            cached: false,
        };
    };
    // The entry for exactly these inputs, where there is a cache: its path and key.
    let entry = cache_dir.map(|dir| {
        let key = crate::data::fingerprint::sha256_hex(
            format!("{BUILD_SOURCES}\n{plan:?}\n{truth:?}\n{noise:?}\n{source}").as_bytes(),
        );
        (dir.join("predictions").join(format!("{key}.json")), key)
    });
    if let Some((path, key)) = &entry
        && let Some(parts) = read_entry(path, key)
    {
        return RunPrediction {
            parts: Some(parts),
            cached: true,
        };
    }
    let prediction = crate::plan::predict::predict(plan, truth, noise, source);
    let parts = PredictedParts {
        noise_model: serde_json::json!({
            "from": prediction.noise_source,
            "model": prediction.noise,
        }),
        steps: prediction
            .steps
            .iter()
            .filter_map(|s| {
                Some((
                    s.id.clone(),
                    serde_json::to_value(s.predicted.as_ref()?).ok()?,
                ))
            })
            .collect(),
    };
    if let Some((path, key)) = entry {
        write_entry(&path, key, &parts);
    }
    RunPrediction {
        parts: Some(parts),
        cached: false,
    }
}

/// The parts of the entry at `path`, if it is one of this format under `key`.
fn read_entry(path: &Path, key: &str) -> Option<PredictedParts> {
    let bytes = std::fs::read(path).ok()?;
    let entry: Entry = serde_json::from_slice(&bytes).ok()?;
    let intact = parts_sha256(&entry.parts).is_some_and(|sha| sha == entry.parts_sha256);
    (entry.format == CACHE_FORMAT && entry.key == key && intact).then_some(entry.parts)
}

/// Stores `parts` under `key` at `path`, through a file of this process's own renamed into
/// place, so two runs at once never leave half an entry; a failure is passed over.
fn write_entry(path: &Path, key: String, parts: &PredictedParts) {
    let Some(parts_sha256) = parts_sha256(parts) else {
        return;
    };
    let entry = Entry {
        format: CACHE_FORMAT.to_owned(),
        key,
        parts_sha256,
        parts: parts.clone(),
    };
    let Ok(bytes) = serde_json::to_vec(&entry) else {
        return;
    };
    let Some(dir) = path.parent() else {
        return;
    };
    if std::fs::create_dir_all(dir).is_err() {
        return;
    }
    let temporary = dir.join(format!(".{}.{}.partial", entry.key, std::process::id()));
    let written = std::fs::File::create(&temporary)
        .and_then(|mut f| f.write_all(&bytes))
        .and_then(|()| std::fs::rename(&temporary, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
}
