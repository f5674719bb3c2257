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
    insta::assert_snapshot!("mascot_2014_results_json", results);
}
