//! Field programs beyond a range of levels: a list of levels, each as written and in the order
//! played, some with both signs, runs on the twin and calibrates.

mod common;

use fluxcamp::check::{Severity, check_str};

/// TERN's campaign with its linearity program's levels written as `levels`.
fn tern_with_levels(dir: &std::path::Path, levels: &str) -> std::path::PathBuf {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
    let range = "levels ±5000 nT to ±45000 nT step 10000 nT";
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    assert!(text.contains(range));
    let file = dir.join("tern.camp");
    std::fs::write(&file, text.replace(range, levels)).unwrap();
    file
}

/// The range written out as its list plays the very same program: every linear result is the
/// same to the last bit.
#[test]
fn a_list_of_the_ranges_levels_is_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let file = tern_with_levels(
        dir.path(),
        "levels [±5000 nT, ±15000 nT, ±25000 nT, ±35000 nT, ±45000 nT]",
    );
    let listed = common::run_ok(&file, &dir.path().join("out"));
    let ranged = common::run_ok(
        std::path::Path::new("campaigns/tern_2026.camp"),
        &dir.path().join("tern"),
    );
    assert_eq!(listed["linear"], ranged["linear"]);
    assert_eq!(listed["thermal"], ranged["thermal"]);
}

/// Asymmetric levels in any order (one sign only for some, both for others): the run
/// calibrates, each σ within 5 of its 1σ of a difference from TERN's (√2 × statistical ⊕
/// reproducibility; fewer and smaller levels than TERN's widen the statistical part, which the
/// bound of TERN's own 1σ does not include, so it is the stricter test).
#[test]
fn asymmetric_levels_in_any_order_calibrate() {
    let dir = tempfile::tempdir().unwrap();
    let file = tern_with_levels(
        dir.path(),
        "levels [2500 nT, -4000 nT, ±8000 nT, 16000 nT, ±30000 nT, -45000 nT, 45000 nT]",
    );
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(common::check_errors(&text), Vec::<String>::new());
    let listed = common::run_ok(&file, &dir.path().join("out"));
    let ranged = common::run_ok(
        std::path::Path::new("campaigns/tern_2026.camp"),
        &dir.path().join("tern"),
    );
    assert_eq!(listed["failures"], serde_json::json!([]));
    let (a, b) = (
        listed["linear"].as_array().unwrap(),
        ranged["linear"].as_array().unwrap(),
    );
    assert_eq!(a.len(), 4);
    for (x, y) in a.iter().zip(b) {
        for axis in 0..3 {
            let stat = x["statistical"]["sigma_std"][axis].as_f64().unwrap();
            let repro = y["reproducibility"]["sigma_std"][axis].as_f64().unwrap();
            let bound = 5.0 * std::f64::consts::SQRT_2 * stat.hypot(repro);
            let (s, t) = (
                x["sigma"][axis].as_f64().unwrap(),
                y["sigma"][axis].as_f64().unwrap(),
            );
            assert!(
                (s - t).abs() < bound,
                "{} σ[{axis}]: {s} against {t} (bound {bound:e})",
                y["id"]
            );
        }
    }
}

/// A list of levels that holds no field, or more than a program plays, is refused.
#[test]
fn a_bad_list_of_levels_is_refused() {
    let base = "campaign \"c\" { source twin 't.twin.toml' }\nprogram L.MAG linearity { LEVELS; dwell 10 s }\n";
    for (levels, what) in [
        ("levels []", "camp::syntax::expected_value"),
        ("levels [1000 Hz]", "camp::unit"),
        ("levels [1000 nT, x]", "camp::syntax::unexpected_value"),
    ] {
        let codes: Vec<String> = check_str(&base.replace("LEVELS", levels))
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .map(|d| d.code.to_string())
            .collect();
        assert!(
            codes.iter().any(|c| c.starts_with(what)),
            "{levels}: {codes:?}"
        );
    }
}
