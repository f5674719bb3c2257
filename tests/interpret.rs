//! The interpreter as a library: a campaign checked, planned and executed against its twin
//! without the command line, and its outputs written by the library's writer.

use fluxcamp::check::check;
use fluxcamp::interpret::write::write_outputs;
use fluxcamp::interpret::{Silent, SourceChoice, execute, open_source};
use std::path::Path;

#[test]
fn a_campaign_runs_end_to_end_through_the_library() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/minimal.camp");
    let bytes = std::fs::read(&path).unwrap();
    let checked = check(&bytes);
    assert!(!checked.has_errors(), "{:?}", checked.diagnostics);
    let campaign = checked.campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let choice = SourceChoice {
        seed: 2014,
        ..SourceChoice::default()
    };
    let opened = open_source(&plan, path.parent().unwrap(), &choice).unwrap();
    let run = execute(
        &plan,
        &bytes,
        opened.source.as_ref(),
        opened.twin.as_ref(),
        &Silent,
    );

    assert!(
        run.results.failures.is_empty(),
        "{:?}",
        run.results.failures
    );
    assert_eq!(run.computed(), 1);
    assert!(run.simulated);
    // The file is the one of section 2.2.1, whose printed Φ is the twin's truth for it: its
    // sensitivities come back within the print's rounding plus the noise (2·10⁻⁵).
    let sigma = run.results.linear[0].sigma;
    for (got, printed) in sigma.iter().zip([0.998496, 0.999127, 0.999074]) {
        assert!((got - printed).abs() < 2e-5, "σ {sigma:?}");
    }
    assert!(run.report_md.contains("Calibration on 3 Linear Axes"));
    assert!(run.report_html.starts_with("<!DOCTYPE html>"));
    assert_eq!(run.drawn().count(), 9, "the minimal run draws nine figures");

    let out = tempfile::tempdir().unwrap();
    let written = write_outputs(&run, &plan, out.path()).unwrap();
    assert_eq!(written.parameter_files, 1);
    assert_eq!(written.figures, 9);
    let on_disk: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("results.json")).unwrap()).unwrap();
    assert_eq!(on_disk, serde_json::to_value(&run.results).unwrap());
}
