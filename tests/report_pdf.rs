//! `run --pdf`: the report printed by a headless Chromium, with a running header, page numbers
//! and the mark of simulated data on every page; without a browser the other outputs are
//! written and a warning says why there is no PDF.

use std::path::Path;
use std::process::Command;

fn run(out: &Path, chromium: Option<&str>) -> (i32, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_fluxcamp"));
    command
        .args(["run", "campaigns/tern_2026.camp", "--pdf", "--out"])
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if let Some(c) = chromium {
        command.env("FLUXCAMP_CHROMIUM", c);
    }
    let o = command.output().expect("fluxcamp runs");
    (
        o.status.code().expect("exit code"),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn without_a_browser_the_run_writes_everything_but_the_pdf_and_says_why() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("out");
    let (status, err) = run(&out, Some("/nonexistent/chromium"));
    assert_eq!(status, 0, "{err}");
    assert!(
        err.contains("warning: report.pdf not written: cannot start /nonexistent/chromium"),
        "{err}"
    );
    assert!(out.join("report.html").is_file() && out.join("calibration.toml").is_file());
    assert!(!out.join("report.pdf").exists());
    // The page carries its print style whatever prints it.
    let html = std::fs::read_to_string(out.join("report.html")).expect("the page");
    assert!(html.contains("@page{size:A4"));
    assert!(html.contains("@bottom-right{content:\"Page \" counter(page) \" of \" counter(pages)"));
    assert!(
        html.contains("@top-left{content:\"TERN-MAG-CAL-0002 · reproduced by fluxcamp\""),
        "the document id heads every page"
    );
    assert!(html.contains("@top-right{content:\"SIMULATED DATA\""));
    assert!(
        html.contains("p:has(+table)"),
        "a table's caption stays with it"
    );
    assert!(
        html.contains("code{white-space:nowrap}"),
        "file names are not broken"
    );
}

/// Needs Chromium, which a bare machine lacks: `.ci/run` installs it and runs the ignored
/// tests, where a missing Chromium fails instead of passing untested.
#[test]
#[ignore = "needs Chromium (apt-get install -y chromium); .ci/run installs it and runs this"]
fn with_chromium_the_report_is_printed_to_pages() {
    let chromium = fluxcamp::interpret::pdf::find_chromium()
        .expect("no Chromium on PATH: install Debian's package (apt-get install -y chromium)");
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("out");
    let (status, err) = run(&out, chromium.to_str());
    assert_eq!(status, 0, "{err}");
    let pdf = std::fs::read(out.join("report.pdf")).expect("report.pdf");
    assert!(pdf.starts_with(b"%PDF"));
    let pages = fluxcamp::interpret::pdf::page_count(&pdf);
    assert!(pages >= 10, "{pages} pages");
    assert!(
        err.contains(&format!("printed report.pdf: {pages} pages")),
        "{err}"
    );
}
