//! Every example in `docs/language.md` and `README.md` is valid syntax: no syntax, unit or
//! value errors.
//! (Examples are fragments, so names they use may be declared elsewhere.)

use fluxcamp::check::{Severity, check};

#[test]
fn every_language_example_parses_and_lowers() {
    assert!(examples_are_valid(include_str!("../docs/language.md")) >= 8);
}

#[test]
fn the_readme_example_parses_and_lowers() {
    assert!(examples_are_valid(include_str!("../README.md")) >= 1);
}

fn examples_are_valid(doc: &str) -> usize {
    let mut examples = 0;
    let mut rest = doc;
    while let Some(start) = rest.find("```camp\n") {
        let body = &rest[start + 8..];
        let end = body.find("```").expect("closed code block");
        let example = &body[..end];
        examples += 1;
        let checked = check(example.as_bytes());
        let bad: Vec<String> = checked
            .diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .filter(|d| {
                ["camp::syntax::", "camp::unit::", "camp::value::"]
                    .iter()
                    .any(|p| d.code.starts_with(p))
            })
            .map(|d| format!("{d}"))
            .collect();
        assert!(bad.is_empty(), "example {examples}:\n{example}\n{bad:#?}");
        rest = &body[end + 3..];
    }
    examples
}
