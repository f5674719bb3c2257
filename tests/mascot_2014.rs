//! The twin run of `campaigns/mascot_2014.camp` with a fixed seed, as snapshots: a change in
//! any number the report or the results print shows up as a snapshot diff to review.

mod common;

use std::process::Command;

#[test]
fn the_mascot_report_and_results_are_stable() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "run",
            "campaigns/mascot_2014.camp",
            "--seed",
            "2014",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    common::assert_tables_are_whole(&report);
    let results = std::fs::read_to_string(dir.path().join("results.json")).unwrap();
    insta::assert_snapshot!("mascot_2014_report_md", report);
    // The HTML page is the same report, self-contained.
    let page = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(page.contains("<h4 id=\"s-2.2.1\">2.2.1 Calibration on 3 Linear Axes"));
    assert!(page.contains("<a href=\"#s-2.2.1\">2.2.1 Calibration on 3 Linear Axes</a>"));
    // Every Markdown table (one header rule each) is an HTML table.
    let tables = report
        .lines()
        .filter(|l| l.starts_with('|') && l.chars().all(|c| "|-: ".contains(c)))
        .count();
    assert!(tables >= 30, "{tables} tables");
    assert_eq!(page.matches("<table>").count(), tables);
    assert!(!page.contains("src=\"http") && !page.contains("href=\"http"));
    // No markup shows as text: the summary's line breaks are breaks.
    let literal_tag = page.match_indices("&lt;").find(|(i, _)| {
        page[i + 4..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '/')
    });
    assert!(
        literal_tag.is_none(),
        "literal markup in report.html: {}",
        literal_tag.map_or(String::new(), |(i, _)| page[i..].chars().take(40).collect())
    );
    insta::assert_snapshot!("mascot_2014_results_json", results);
    the_printed_values_are_compared(&serde_json::from_str(&results).unwrap());
}

/// The campaign carries the printed values of the report's eight fully printed sections and of
/// its thermal fits; the run sets every one beside its reproduction, and every value outside
/// its tolerance lies within the bound of the campaign's explanation. The transcription in the campaign is held against the
/// independent one in `tests/fixtures/mascot_2014_reported.toml`, value for value.
fn the_printed_values_are_compared(results: &serde_json::Value) {
    let comparison = results["comparison"].as_array().expect("a comparison");
    assert!(comparison.len() >= 150, "{} entries", comparison.len());
    let sections: std::collections::BTreeSet<&str> = comparison
        .iter()
        .filter_map(|e| e["section"].as_str()?.split(' ').next())
        .collect();
    for printed in [
        "2.2.1", "2.2.2", "6.4.1", "6.7.1", "7.2.1", "7.3.1", "7.4.1", "7.4.2",
    ] {
        assert!(sections.contains(printed), "{printed} is not compared");
    }
    for e in comparison {
        let within = e["within"].as_bool().unwrap();
        // Explained means inside the bound the explanation claims, never just a text.
        let explained = e.get("excluded").is_some()
            || e["explanation_bound"]
                .as_f64()
                .is_some_and(|b| e["difference"].as_f64().unwrap().abs() <= b);
        assert!(within || explained, "unexplained: {e}");
        assert_ne!(e["outcome"], "unexplained", "{e}");
        assert!(e["reproduced"].is_number(), "not reproduced: {e}");
        // The tolerance is what the docs say it is.
        let sigma = e.get("sigma").and_then(|s| s.as_f64()).unwrap_or(0.0);
        let tolerance = e["half_last_digit"].as_f64().unwrap() + 3.0 * sigma;
        assert!((e["tolerance"].as_f64().unwrap() - tolerance).abs() <= 1e-15 * tolerance.max(1.0));
        let difference = e["difference"].as_f64().unwrap();
        assert_eq!(within, difference.abs() <= tolerance, "{e}");
    }
    // Every printed value of the fixture, found in the comparison under its section.
    let fixture: toml::Value =
        toml::from_str(include_str!("fixtures/mascot_2014_reported.toml")).unwrap();
    let printed = |section: &str, quantity: &str| -> f64 {
        let found: Vec<&serde_json::Value> = comparison
            .iter()
            .filter(|e| {
                e["section"]
                    .as_str()
                    .is_some_and(|s| s.starts_with(section))
                    && e["quantity"] == quantity
            })
            .collect();
        assert_eq!(found.len(), 1, "{section} {quantity}");
        found[0]["printed"].as_f64().unwrap()
    };
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap();
    const AXES: [&str; 3] = ["x", "y", "z"];
    // A printed vector of the fixture against the comparison's `key.x`, `key.y`, `key.z`.
    let per_axis = |section: &str, key: &str, values: &toml::Value| -> usize {
        let values = values.as_array().unwrap();
        for (a, v) in values.iter().enumerate() {
            let q = format!("{key}.{}", AXES[a]);
            assert_eq!(printed(section, &q), number(v), "{section} {q}");
        }
        values.len()
    };
    let mut checked = 0;
    for table in fixture["linear"].as_array().unwrap() {
        let section = table["section"].as_str().unwrap();
        for key in ["rho", "phi", "phi_reduced", "omega", "r_nom"] {
            for (r, row) in table[key].as_array().unwrap().iter().enumerate() {
                for (c, v) in row.as_array().unwrap().iter().enumerate() {
                    let q = format!("{key}.{}.{}", AXES[r], AXES[c]);
                    assert_eq!(printed(section, &q), number(v), "{section} {q}");
                    checked += 1;
                }
            }
        }
        let vectors = [
            ("sigma", &table["sigma"]),
            ("b_or_mean_nt", &table["b_or_mean_nt"]),
            ("model_error_nt.std", &table["model_error_nt"]["std"]),
            ("model_error_nt.max", &table["model_error_nt"]["max"]),
            ("model_error_nt.min", &table["model_error_nt"]["min"]),
            ("raw_std_ent.min", &table["raw_std_ent"]["min"]),
            ("raw_std_ent.mean", &table["raw_std_ent"]["mean"]),
            ("raw_std_ent.max", &table["raw_std_ent"]["max"]),
        ];
        for (key, values) in vectors {
            checked += per_axis(section, key, values);
        }
        // Angles: the fixture's `+1°43'42"` strings against the campaign's `+1°43′42″`.
        let dms = |text: &str| -> f64 {
            let sign = if text.starts_with('-') { -1.0 } else { 1.0 };
            let parts: Vec<f64> = text
                .trim_start_matches(['+', '-'])
                .split(['°', '\'', '"'])
                .filter(|p| !p.is_empty())
                .map(|p| p.parse().unwrap())
                .collect();
            sign * (parts[0] + parts[1] / 60.0 + parts[2] / 3600.0)
        };
        for (a, v) in table["rotation_angles"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let q = format!("rotation_angles_deg.{}", AXES[a]);
            let want = dms(v.as_str().unwrap());
            assert!((printed(section, &q) - want).abs() < 1e-12, "{section} {q}");
            checked += 1;
        }
        for pair in ["xy", "xz", "yz"] {
            let want = dms(table["misalignment"][pair].as_str().unwrap());
            let q = format!("misalignment_deg.{pair}");
            assert!((printed(section, &q) - want).abs() < 1e-12, "{section} {q}");
            checked += 1;
        }
    }
    for table in fixture["offset"].as_array().unwrap() {
        let section = table["section"].as_str().unwrap();
        for key in ["offset_ent", "offset_std_ent", "residual_ent"] {
            checked += per_axis(section, key, &table[key]);
        }
    }
    for table in fixture["frequency"].as_array().unwrap() {
        let section = table["section"].as_str().unwrap();
        for key in ["fs_hz", "fs_std_hz", "f3db_hz"] {
            checked += per_axis(section, key, &table[key]);
        }
        for row in table["amplitudes"].as_array().unwrap() {
            let row: Vec<f64> = row.as_array().unwrap().iter().map(number).collect();
            for a in 0..3 {
                let found: Vec<&serde_json::Value> = comparison
                    .iter()
                    .filter(|e| {
                        e["section"]
                            .as_str()
                            .is_some_and(|s| s.starts_with(section))
                            && e["quantity"] == format!("amplitudes.{}", AXES[a])
                            && e["at_hz"].as_f64() == Some(row[0])
                    })
                    .collect();
                assert_eq!(found.len(), 1, "{section} {} Hz", row[0]);
                assert_eq!(found[0]["printed"].as_f64(), Some(row[a + 1]));
                checked += 1;
            }
        }
    }
    assert!(checked >= 550, "{checked} values held against the fixture");
}
