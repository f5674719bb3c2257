//! The timing delay per axis, from the phase of each frequency step's output against the
//! applied field, against the twin's truth: the twin's recorder averages each sample over its
//! interval (a boxcar), whose phase is a delay of half a sample, `1/(2 f_s)`. On TERN (128 Hz)
//! and MASCOT (10 Hz) every step's delay on every axis lies within 4 of its 1σ of half its own
//! fitted sample interval, the 1σ is a fraction of the delay (not a bound that holds anything),
//! and calibration.toml carries the combined delay of the frequency fit's steps with its unit.

mod common;

use std::path::Path;

/// Every frequency step's (id, axis, delay, 1σ, half a sample of its own f_s) of a run.
fn delays(results: &serde_json::Value) -> Vec<(String, usize, f64, f64, f64)> {
    let mut out = Vec::new();
    for f in results["frequency"].as_array().expect("frequency steps") {
        for axis in 0..3 {
            let (Some(delay), Some(std), Some(fs)) = (
                f["delay_s"][axis].as_f64(),
                f["delay_std_s"][axis].as_f64(),
                f["fs_hz"][axis].as_f64(),
            ) else {
                continue;
            };
            let id = f["id"].as_str().unwrap_or("?").to_owned();
            out.push((id, axis, delay, std, 0.5 / fs));
        }
    }
    out
}

fn holds_half_a_sample(campaign: &str, steps: usize) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let results = common::run_ok(Path::new(campaign), &out);
    let found = delays(&results);
    assert_eq!(found.len(), 3 * steps, "{campaign}: {found:?}");
    for (id, axis, delay, std, truth) in &found {
        let z = (delay - truth) / std;
        assert!(
            z.abs() < 4.0,
            "{campaign} {id} axis {axis}: delay {delay:e} s, truth {truth:e} s, 1σ {std:e} s ({z:.1}σ)"
        );
        assert!(
            *std > 0.0 && *std < 1e-3 * truth,
            "{campaign} {id} axis {axis}: 1σ {std:e} s of a delay of {truth:e} s"
        );
    }
    let calibration = std::fs::read_to_string(out.join("calibration.toml")).unwrap();
    let parsed: toml::Value = toml::from_str(&calibration).unwrap();
    let combined = &parsed["timing_delay"];
    let truth = found.iter().map(|f| f.4).sum::<f64>() / found.len() as f64;
    for axis in 0..3 {
        let (delay, std) = (
            combined["delay_s"][axis]
                .as_float()
                .expect("a delay per axis"),
            combined["delay_std_s"][axis].as_float().expect("its 1σ"),
        );
        // The steps' sample rates differ with temperature by parts in 10⁵: their mean half
        // interval is the truth of the combination to far below its 1σ.
        assert!(
            ((delay - truth) / std).abs() < 4.0,
            "{campaign} axis {axis}: combined {delay:e} ± {std:e} s, truth {truth:e} s"
        );
    }
    assert_eq!(parsed["units"]["timing_delay.delay_s"].as_str(), Some("s"));
    results
}

#[test]
fn tern_s_delay_is_half_a_sample_of_its_128_hz_recorder() {
    holds_half_a_sample("campaigns/tern_2026.camp", 3);
}

#[test]
fn mascot_s_delay_is_half_a_sample_of_its_10_hz_recorder() {
    holds_half_a_sample("campaigns/mascot_2014.camp", 5);
}
