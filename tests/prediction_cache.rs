//! `fluxcamp run` keeps the predicted statistical parts in a cache keyed by the plan, the twin
//! and the noise model: a run from the cache writes the bytes of a run that predicts afresh,
//! an entry damaged on disk is passed over, a changed twin misses, and `--no-cache` neither
//! reads nor writes it. On TERN (two sensors' worth of steps, not MASCOT) and on MASCOT.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `fluxcamp run CAMPAIGN --out OUT --timings` with the cache in `cache`, the time of issue
/// fixed so that two runs can be compared byte for byte.
fn run(campaign: &Path, out: &Path, cache: &Path, extra: &[&str]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .arg("run")
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .arg("--timings")
        .args(extra)
        .env("FLUXCAMP_CACHE_DIR", cache)
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .output()
        .expect("the binary runs");
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Whether the run says it read the prediction from the cache.
fn from_cache(output: &Output) -> bool {
    String::from_utf8_lossy(&output.stderr).contains("prediction read from the cache")
}

/// The cache's entries.
fn entries(cache: &Path) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(cache.join("predictions"))
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    found.sort();
    found
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (a, b) = (common::read_tree(a), common::read_tree(b));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for ((path, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{path} differs");
    }
}

fn cached_run_is_the_fresh_one(campaign: &str) {
    let dir = tempfile::tempdir().unwrap();
    let campaign = Path::new(env!("CARGO_MANIFEST_DIR")).join(campaign);
    let cache = dir.path().join("cache");
    let fresh = dir.path().join("fresh");
    let unused = dir.path().join("unused-cache");
    let output = run(&campaign, &fresh, &unused, &["--no-cache"]);
    assert!(!from_cache(&output));
    assert!(!unused.exists(), "--no-cache wrote the cache");

    let first = run(&campaign, &dir.path().join("first"), &cache, &[]);
    assert!(!from_cache(&first), "an empty cache gave a prediction");
    assert_eq!(entries(&cache).len(), 1);
    let second = run(&campaign, &dir.path().join("second"), &cache, &[]);
    assert!(from_cache(&second), "the second run predicted again");
    assert_same_outputs(&fresh, &dir.path().join("first"));
    assert_same_outputs(&fresh, &dir.path().join("second"));

    // A damaged entry (one digit changed, so it still parses) is passed over and replaced.
    let entry = &entries(&cache)[0];
    let text = std::fs::read_to_string(entry).unwrap();
    let at = text.find("_std").expect("an entry holds 1σ values");
    let digit = text[at..]
        .find(|c: char| c.is_ascii_digit() && c != '0')
        .unwrap()
        + at;
    let mut damaged = text.clone().into_bytes();
    damaged[digit] = if damaged[digit] == b'9' { b'8' } else { b'9' };
    std::fs::write(entry, &damaged).unwrap();
    let third = run(&campaign, &dir.path().join("third"), &cache, &[]);
    assert!(!from_cache(&third), "a damaged entry was read");
    assert_same_outputs(&fresh, &dir.path().join("third"));
    assert_eq!(std::fs::read_to_string(entry).unwrap(), text);

    // Not an entry at all: passed over too.
    std::fs::write(entry, b"{ not json").unwrap();
    let fourth = run(&campaign, &dir.path().join("fourth"), &cache, &[]);
    assert!(!from_cache(&fourth));
    assert_same_outputs(&fresh, &dir.path().join("fourth"));
}

#[test]
fn tern_from_the_cache_writes_the_bytes_of_a_fresh_prediction() {
    cached_run_is_the_fresh_one("campaigns/tern_2026.camp");
}

#[test]
fn mascot_from_the_cache_writes_the_bytes_of_a_fresh_prediction() {
    cached_run_is_the_fresh_one("campaigns/mascot_2014.camp");
}

/// A twin whose noise differs is another prediction: the cache misses and keeps both.
#[test]
fn a_changed_twin_misses() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let cache = dir.path().join("cache");
    let campaign = root.join("tern_2026.camp");
    run(&campaign, &dir.path().join("a"), &cache, &[]);
    let twin = std::fs::read_to_string(root.join("tern_fgm.twin.toml")).unwrap();
    let white = regex_free_white(&twin);
    let changed = dir.path().join("changed.twin.toml");
    std::fs::write(&changed, twin.replacen(&white.0, &white.1, 1)).unwrap();
    let b = run(
        &campaign,
        &dir.path().join("b"),
        &cache,
        &["--twin", changed.to_str().unwrap()],
    );
    assert!(!from_cache(&b), "a changed twin read the old prediction");
    assert_eq!(entries(&cache).len(), 2);
    let a = std::fs::read_to_string(dir.path().join("a/results.json")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("b/results.json")).unwrap();
    let noise = |s: &str| {
        let v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["noise_model"]["model"]["white_ent"].clone()
    };
    assert_ne!(noise(&a), noise(&b));
}

/// The twin's `white_ent = X` line and the same line with X doubled.
fn regex_free_white(twin: &str) -> (String, String) {
    let line = twin
        .lines()
        .find(|l| l.trim_start().starts_with("white_ent"))
        .expect("the twin declares its white noise");
    let value: f64 = line
        .split('=')
        .nth(1)
        .and_then(|v| v.split('#').next())
        .map(|v| v.trim().parse().unwrap())
        .unwrap();
    let changed = format!("white_ent = {}", 2.0 * value);
    (line.to_owned(), changed)
}
