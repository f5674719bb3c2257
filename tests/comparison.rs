//! The comparison with the printed report is a test, not a description: its tolerance is the
//! printed digit and the reproduction's statistical and reproducibility 1σ, an explanation
//! covers only the difference its bound claims, and each entry says what it owes to the print.
//! Held here over seeds of MASCOT's twin, against a print every value of which is 1 % off, and
//! on data the run reads as recorded.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use fluxcamp::check::check;
use fluxcamp::data::twin::TwinTruth;
use fluxcamp::results::comparison::{Outcome, Provenance, compare, counts};
use serde_json::Value;

const MASCOT: &str = "campaigns/mascot_2014.camp";
const MASCOT_TWIN: &str = "campaigns/mascot_m1_fm.twin.toml";

/// `results.json` of a run of `campaign` with `args`, and the run's exit status.
fn run(campaign: &str, args: &[&str], out: &Path) -> (Value, i32) {
    let status = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .arg("run")
        .arg(campaign)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let results = std::fs::read_to_string(out.join("results.json"))
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&status.stderr)));
    (
        serde_json::from_str(&results).unwrap(),
        status.status.code().unwrap(),
    )
}

fn outcome_of(e: &Value) -> &str {
    e["outcome"].as_str().unwrap()
}

/// Eight seeds of MASCOT's twin leave no more unexplained entries than chance gives at 3σ: an
/// entry whose tolerance has a 1σ part lies outside it with probability 0.27 % when the 1σ is
/// right, and every other entry outside its tolerance must lie within its explanation's
/// bound. The limit is the count that a Poisson law of the expected misses exceeds with
/// probability below 10⁻³.
#[test]
fn eight_seeds_leave_no_more_unexplained_values_than_chance() {
    let dir = tempfile::tempdir().unwrap();
    let mut unexplained = Vec::new();
    let mut with_sigma = 0usize;
    for seed in 1..=8 {
        let out = dir.path().join(format!("s{seed}"));
        let (results, code) = run(MASCOT, &["--seed", &seed.to_string()], &out);
        assert_eq!(code, 0, "seed {seed}");
        for e in results["comparison"].as_array().unwrap() {
            with_sigma += usize::from(e.get("sigma").is_some());
            if outcome_of(e) == "unexplained" {
                unexplained.push(format!("seed {seed}: {} {}", e["step"], e["quantity"]));
            }
        }
    }
    let expected = with_sigma as f64 * 0.0027;
    // The smallest n with P(N > n) < 1e-3 for N ~ Poisson(expected).
    let mut limit = 0usize;
    let (mut term, mut cumulative) = ((-expected).exp(), (-expected).exp());
    while 1.0 - cumulative >= 1e-3 {
        limit += 1;
        term *= expected / limit as f64;
        cumulative += term;
    }
    assert!(
        unexplained.len() <= limit,
        "{} unexplained over 8 seeds, chance gives {expected:.1} (at most {limit}): {unexplained:#?}",
        unexplained.len()
    );
}

/// Every printed value multiplied by 1.01 (angles too) against the same reproduction: the
/// values the twin imposes to their 1σ (Φ, σ) leave their tolerance, no explanation covers a
/// transfer matrix, an angle or an offset 1 % off, and what an explanation still covers is
/// a noise statistic or a value the print contradicts.
///
/// Measured at seed 2014: 49 of 646 values (7.6 %) stay explained, under the limit of 10 %:
/// the quietest blocks' std, which the twin draws from one floor where the print's runs range
/// over a factor 5 (11), the mean and loudest blocks' std and the model error's extremes where
/// the twin's differ from the print's by more than the campaign's runs scatter (17), the
/// spreads of f_s (6), the corners the print contradicts (12) and a few thermal values. The
/// noise statistics' tolerance holds their scatter over the campaign's runs, their only
/// run-to-run 1σ (docs/uncertainty.md).
#[test]
fn a_print_one_percent_off_is_not_explained() {
    let dir = tempfile::tempdir().unwrap();
    let (results, code) = run(MASCOT, &[], dir.path());
    assert_eq!(code, 0);
    let campaign = check(&std::fs::read(MASCOT).unwrap()).campaign.unwrap();
    let mut plan = fluxcamp::plan::lower(&campaign).unwrap();
    let truth = TwinTruth::from_toml(&std::fs::read_to_string(MASCOT_TWIN).unwrap()).unwrap();
    let as_printed = compare(&plan.steps, &results, Some(&truth));
    assert_eq!(
        serde_json::to_value(&as_printed).unwrap(),
        results["comparison"],
        "the run's comparison is the library's"
    );
    for step in &mut plan.steps {
        for line in &mut step.reported {
            for printed in &mut line.values {
                printed.value *= 1.01;
            }
        }
    }
    let shifted = compare(&plan.steps, &results, Some(&truth));
    let all = counts(&shifted).all;
    let explained: Vec<_> = shifted
        .iter()
        .filter(|e| e.outcome == Outcome::Explained)
        .collect();
    assert_eq!(all.compared, 646);
    assert!(
        explained.len() * 10 <= all.compared,
        "{} of {} explained, more than 10 %",
        explained.len(),
        all.compared
    );
    for e in &explained {
        let head = e.quantity.split('.').next().unwrap();
        assert!(
            !matches!(
                head,
                "phi" | "sigma" | "rho" | "misalignment_deg" | "rotation_angles_deg" | "offset_ent"
            ),
            "{} {} is explained 1 % off",
            e.step,
            e.quantity
        );
    }
    // The imposed transfer matrices and sensitivities all leave their tolerance. (An offset of
    // 20 enT moves by 0.2 enT, within 3 × its 0.15 enT statistical 1σ: a real run could not
    // tell the two prints apart either.)
    for e in shifted.iter().filter(|e| {
        e.provenance == Provenance::Imposed
            && ["phi.", "sigma."].iter().any(|p| e.quantity.starts_with(p))
            && e.printed.abs() > 0.5
    }) {
        assert_eq!(e.outcome, Outcome::Unexplained, "{} {}", e.step, e.quantity);
    }
}

/// results.json counts the comparison by provenance, and the report leads with the free
/// values; a run of data it reads as recorded has only free values and settings, and, with no
/// noise model declared, every 1σ still in its parts: the statistical part from each fit's
/// residuals, the reproducibility part from the runs' scatter about their thermal fits, so
/// that a thermal fit's statistical and reproducibility parts together are the scatter-based
/// 1σ of its coefficients.
#[test]
fn the_comparison_is_counted_by_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let (results, _) = run(MASCOT, &[], &dir.path().join("twin"));
    let by: BTreeMap<String, Value> =
        serde_json::from_value(results["comparison_counts"]["by_provenance"].clone()).unwrap();
    for p in ["free", "imposed", "tuned", "setting"] {
        assert!(by[p]["compared"].as_u64().unwrap() > 0, "{p}: {by:?}");
    }
    let total: u64 = by.values().map(|t| t["compared"].as_u64().unwrap()).sum();
    assert_eq!(
        total,
        results["comparison"].as_array().unwrap().len() as u64
    );
    let report = std::fs::read_to_string(dir.path().join("twin/report.md")).unwrap();
    let table = report
        .split("What the reproduction owes to the print:")
        .nth(1)
        .expect("the provenance table");
    let first_row = table.lines().find(|l| l.starts_with("| `")).unwrap();
    assert!(first_row.starts_with("| `free` |"), "{first_row}");

    // TERN's files, written by its twin and read back as a data root.
    let data = dir.path().join("data");
    let simulated = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "simulate",
            "campaigns/tern_2026.camp",
            "--only-analysed",
            "--out",
        ])
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        simulated.status.success(),
        "{}",
        String::from_utf8_lossy(&simulated.stderr)
    );
    let (recorded, _) = run(
        "campaigns/tern_2026.camp",
        &["--data", data.to_str().unwrap()],
        &dir.path().join("recorded"),
    );
    let entries = recorded["comparison"].as_array().unwrap();
    assert!(!entries.is_empty());
    for e in entries {
        assert!(
            matches!(e["provenance"].as_str(), Some("free" | "setting")),
            "{e}"
        );
    }
    for r in recorded["linear"].as_array().unwrap() {
        assert_eq!(r["statistical"]["basis"], "residuals", "{}", r["id"]);
        assert!(r["reproducibility"]["sigma_std"].is_array(), "{}", r["id"]);
    }
    for r in recorded["offset"].as_array().unwrap() {
        assert_eq!(r["statistical"]["basis"], "residuals", "{}", r["id"]);
    }
    // The noise statistics' reproducibility is their sample std over the campaign's runs.
    let linear = recorded["linear"].as_array().unwrap();
    assert!(linear.len() >= 3);
    for (statistic, key) in [("raw_std_ent", "min"), ("model_error_nt", "std")] {
        for a in 0..3 {
            let values: Vec<f64> = linear
                .iter()
                .map(|r| r[statistic][key][a].as_f64().unwrap())
                .collect();
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            assert!(std > 0.0);
            for r in linear {
                let stated = r["reproducibility"][format!("{statistic}_std")][key][a]
                    .as_f64()
                    .unwrap();
                assert!(
                    (stated - std).abs() <= 1e-12 * std,
                    "{} {statistic}.{key}[{a}]: {stated} against {std}",
                    r["id"]
                );
            }
        }
    }
    let mut checked = 0;
    for fit in recorded["thermal"].as_array().unwrap() {
        let Some(scatter) = fit["coefficient_std"].as_object() else {
            continue;
        };
        for (quantity, axes) in scatter {
            let (Some(stat), Some(repro)) = (
                fit["statistical"]["coefficient_std"][quantity].as_array(),
                fit["reproducibility"]["coefficient_std"][quantity].as_array(),
            ) else {
                continue;
            };
            for (a, axis) in axes.as_array().unwrap().iter().enumerate() {
                for (k, s) in axis.as_array().unwrap().iter().enumerate() {
                    let s = s.as_f64().unwrap();
                    let both = stat[a][k]
                        .as_f64()
                        .unwrap()
                        .hypot(repro[a][k].as_f64().unwrap());
                    // Equal where the inputs' statistical 1σ are equal; theirs differ by a few
                    // per cent, a small part of the scatter.
                    assert!(
                        (both - s).abs() <= 0.02 * s,
                        "{} {quantity}[{a}][{k}]: {both:e} against the scatter's {s:e}",
                        fit["id"]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 12, "{checked} coefficients checked");
}
