//! The MASCOT 2014 transcription checks clean: no errors, and exactly the warnings that
//! document where the report contradicts itself.

use fluxcamp::check::{Severity, check};
use fluxcamp::diagnostic::render::{self, Style};

const PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns/mascot_2014.camp");

#[test]
fn mascot_2014_checks_clean_and_allows_what_it_accepts_with_reasons() {
    let bytes = std::fs::read(PATH).expect("campaign file");
    let checked = check(&bytes);
    let text = String::from_utf8(bytes).expect("utf-8");
    let source = miette::NamedSource::new("campaigns/mascot_2014.camp", text.clone());
    let rendered: String = checked
        .diagnostics
        .iter()
        .map(|d| render::human(d, &source, Style::default()))
        .collect();
    // No diagnostic at all: the warnings that mark where the report contradicts itself are
    // allowed where the transcription accepts them, and every allow is used (an unused one
    // would be a note).
    assert!(checked.diagnostics.is_empty(), "{rendered}");
    assert!(!checked.has_errors());
    // Each accepted code is allowed, with a reason after the directive.
    for code in [
        "data::assumed_row",
        "data::no_data",
        "data::never_analysed",
        "data::overlapping",
        "phase::unchanged",
        "thermal::mixed_positions",
    ] {
        let directive = text
            .lines()
            .find(|l| l.contains("# camp: allow") && l.contains(code))
            .unwrap_or_else(|| panic!("no allow of {code}"));
        let reason = directive.split(')').nth(1).unwrap_or("").trim();
        assert!(
            reason.len() > 20,
            "the allow of {code} gives no reason: {directive}"
        );
    }
    // Without its directives the same file warns as before: the allows hide nothing else.
    let bare: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("# camp: allow"))
        .map(|l| format!("{l}\n"))
        .collect();
    let unallowed = check(bare.as_bytes());
    let mut warnings: Vec<&str> = unallowed
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Warning)
        .map(|d| d.code)
        .collect();
    warnings.sort_unstable();
    assert_eq!(
        warnings,
        [
            "camp::data::assumed_row",
            "camp::data::no_data",
            "camp::data::no_data",
            "camp::data::no_data",
        ]
        .into_iter()
        // Nine recordings start while the one above them still plays: six offset runs held
        // their positions for less than the 200 s the program's name gives, and three
        // linearity runs were stopped or abandoned (14-01-14 07:27, 14-01-15 08:34 and 08:36).
        .chain(["camp::data::overlapping"; 9])
        .chain([
            "camp::phase::unchanged",
            "camp::phase::unchanged",
            "camp::thermal::mixed_positions",
        ])
        .collect::<Vec<_>>()
    );
}

#[test]
fn mascot_2014_transcribes_every_table_row_and_analysis() {
    let checked = check(&std::fs::read(PATH).expect("campaign file"));
    let c = checked.campaign.expect("parses");
    let rows: usize = c.days.iter().map(|d| d.rows.len()).sum();
    // 15 + 2 + 2 + 35 + 43 + 8 rows in the report's tables, plus the assumed 15:43:38 file.
    assert_eq!(rows, 105 + 1);
    assert_eq!(c.days.len(), 6);
    assert_eq!(c.positions.len(), 4);
    assert_eq!(c.programs.len(), 4);
    let count = |k: &str| c.steps.iter().filter(|s| s.kind.keyword() == k).count();
    assert_eq!(count("linear"), 19);
    assert_eq!(count("offset"), 9);
    assert_eq!(count("frequency"), 5);
    assert_eq!(count("thermal"), 3);
}

#[test]
fn plus_minus_is_the_ascii_spelling_of_the_plus_minus_sign() {
    let text = std::fs::read_to_string(PATH).expect("campaign file");
    assert!(text.contains("±1000 nT"));
    let ascii = text.replace('±', "+-");
    let (a, b) = (check(text.as_bytes()), check(ascii.as_bytes()));
    assert!(b.diagnostics.is_empty(), "{:?}", b.diagnostics.first());
    let plan = |c: &fluxcamp::check::Checked| {
        fluxcamp::plan::lower(c.campaign.as_ref().expect("parses")).expect("plans")
    };
    // The same programs, so the same recordings: every level with both signs, where writing
    // the levels without a sign would give positive ones only.
    let recordings = |c: &fluxcamp::check::Checked| format!("{:?}", plan(c).recordings);
    assert_eq!(recordings(&a), recordings(&b));
    assert!(recordings(&a).contains("both_signs: true"));
    let unsigned = check(text.replace('±', "").as_bytes());
    assert_ne!(recordings(&a), recordings(&unsigned));
}
