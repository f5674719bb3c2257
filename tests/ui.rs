//! One small campaign per diagnostic in `tests/ui/`, each with its source and its rendered
//! diagnostics in one insta snapshot. Adding a case is adding a `.camp` file.
//!
//! Rendering is fixed: 80 columns, no colour, no links, so snapshots are the same on every
//! machine. CI runs with `CI=true`, which makes a changed or pending snapshot fail.

use fluxcamp::check::{Severity, SourceContext, check_with_sources};
use fluxcamp::diagnostic::render::{self, Style};

/// The diagnostics of one case, its sources resolved in `tests/ui/` (named relative to the
/// crate, so that the paths the snapshots show are the same on every machine).
fn render_case(name: &str, bytes: &[u8]) -> String {
    let checked = check_with_sources(bytes, &SourceContext::all(std::path::Path::new("tests/ui")));
    let text = String::from_utf8_lossy(bytes).into_owned();
    let source = miette::NamedSource::new(name, text.clone());
    let mut out = String::new();
    out.push_str("--- source\n");
    out.push_str(&text);
    if !text.ends_with('\n') {
        out.push('\n');
    }
    out.push_str("--- diagnostics\n");
    for d in &checked.diagnostics {
        out.push_str(&render::human(d, &source, Style::default()));
        out.push('\n');
    }
    out.push_str(&format!(
        "--- {} errors, {} warnings, {} notes\n",
        checked.count(Severity::Error),
        checked.count(Severity::Warning),
        checked.count(Severity::Note)
    ));
    out
}

#[test]
fn ui() {
    insta::glob!("ui/*.camp", |path| {
        let bytes = std::fs::read(path).expect("read case");
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("case.camp");
        let rendered = render_case(name, &bytes);
        insta::with_settings!({ prepend_module_to_snapshot => false, omit_expression => true }, {
            insta::assert_snapshot!(rendered);
        });
    });
}

/// Every case is there for a diagnostic: each one reports at least one.
#[test]
fn every_case_reports_something() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ui");
    let mut cases = 0;
    for entry in std::fs::read_dir(dir).expect("tests/ui") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "camp") {
            cases += 1;
            let checked = check_with_sources(
                &std::fs::read(&path).expect("read"),
                &SourceContext::all(std::path::Path::new("tests/ui")),
            );
            assert!(
                !checked.diagnostics.is_empty(),
                "{} reports nothing",
                path.display()
            );
        }
    }
    assert!(cases >= 25, "only {cases} ui cases");
}

/// Every diagnostic code the front end can emit appears in at least one snapshot.
#[test]
fn every_diagnostic_code_has_a_case() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut emitted = std::collections::BTreeSet::new();
    // Every source file of the front end, in its folders too.
    let mut folders = vec![root.join("src/syntax"), root.join("src/check")];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("source dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                folders.push(path);
                continue;
            }
            let text = std::fs::read_to_string(&path).expect("source");
            for (i, _) in text.match_indices("\"camp::") {
                let code: String = text[i + 1..].chars().take_while(|c| *c != '"').collect();
                emitted.insert(code);
            }
        }
    }
    let mut shown = String::new();
    for entry in std::fs::read_dir(root.join("tests/snapshots")).expect("snapshots") {
        shown.push_str(&std::fs::read_to_string(entry.expect("entry").path()).expect("snapshot"));
    }
    // The prediction's own codes are named in the registry (so that they can be allowed), and
    // raised by `plan --predict` only: tests/predict_cli.rs shows them.
    let missing: Vec<&String> = emitted
        .iter()
        .filter(|c| !fluxcamp::check::codes::RAISED_BY_PREDICTION.contains(&c.as_str()))
        .filter(|c| !shown.contains(c.as_str()))
        .collect();
    assert!(missing.is_empty(), "codes without a ui case: {missing:?}");
}
