//! Property test: random byte mutations of `campaigns/mascot_2014.camp`,
//! `campaigns/tern_2026.camp` and `campaigns/helix_2026.camp` (deletions, insertions, swaps,
//! truncations). `check` never panics, every span it reports lies inside the file, an erroneous file has at least one
//! error, rendering never panics, and a file that checks without errors always has a plan:
//! what `check` accepts, the planner does not refuse. Mutations are of bytes and of whole
//! tokens (replaced by keywords and values at the edges of the grammar), and every diagnostic
//! is rendered for people and as JSON, at the same line and column.
//!
//! 10 000 cases under `cargo test --release` (what CI runs), 1 000 in a debug build, split
//! over two tests that run in parallel; `PROPTEST_CASES` overrides both.

use fluxcamp::check::{Severity, check};
use fluxcamp::diagnostic::render::{Renderer, Style};
use proptest::prelude::*;
use proptest::sample::Index;

const MASCOT: &[u8] = include_bytes!("../campaigns/mascot_2014.camp");
const TERN: &[u8] = include_bytes!("../campaigns/tern_2026.camp");
const HELIX: &[u8] = include_bytes!("../campaigns/helix_2026.camp");

/// The campaign a case mutates: MASCOT, TERN or HELIX (two sensors, four ranges, modes).
fn campaign(which: u8) -> &'static [u8] {
    match which % 3 {
        0 => MASCOT,
        1 => TERN,
        _ => HELIX,
    }
}

/// Bytes that matter to the grammar, inserted more often than random ones.
const SPECIAL: &[u8] = b"{}[]\"'#;,=/\\-+:. \n\r\t0123456789abcXYZ_";

/// Words the grammar gives meaning to, and values at the edges of what they may be: a token
/// of a campaign is replaced by one of these.
const TOKENS: &[&str] = &[
    "1e308",
    "-1e308",
    "0",
    "-0",
    "1e-320",
    "99999999999999999999",
    "nan",
    "inf",
    "-1",
    "1.5",
    "1e308 Hz",
    "0 Hz",
    "-1 s",
    "0 s",
    "1e9 s",
    "-300 °C",
    "1e308 nT",
    "±0 nT",
    "order",
    "position",
    "file",
    "'..\\x.CCR'",
    "'.'",
    "''",
    "\"\"",
    "{",
    "}",
    "[",
    "]",
    ",",
    ";",
    "X_c",
    "-Z_c",
    "X_m",
    "=",
    "1/2",
    "9/9",
    "2014-02-30",
    "25:61",
    "linear",
    "offset",
    "frequency",
    "thermal",
    "day",
    "data",
    "program",
    "campaign",
    "instrument",
    "source",
    "twin",
    "target",
    "off",
    "T59",
    "T29",
    "sensor",
    "range",
    "mode",
    "columns",
    "inboard",
    "R3",
    "burst",
    "crossing",
    "fit",
    "order 9",
    "\u{0}",
    "é",
    "\r",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// A whole token (a run of non-space characters) replaced by one of [`TOKENS`].
    Token(Index, usize),
    Delete(Index, usize),
    Insert(Index, Vec<u8>),
    Swap(Index, Index),
    Truncate(Index),
}

fn byte() -> impl Strategy<Value = u8> {
    prop_oneof![3 => prop::sample::select(SPECIAL), 1 => any::<u8>()]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<Index>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::Token(i, t)),
        4 => (any::<Index>(), 1usize..8).prop_map(|(i, n)| Mutation::Delete(i, n)),
        4 => (any::<Index>(), prop::collection::vec(byte(), 1..4)).prop_map(|(i, b)| Mutation::Insert(i, b)),
        3 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
    ]
}

fn apply(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        if bytes.is_empty() {
            break;
        }
        match m {
            Mutation::Token(i, t) => {
                // The token boundaries of the current bytes: runs between spaces and newlines.
                let starts: Vec<usize> = (0..bytes.len())
                    .filter(|&k| {
                        !bytes[k].is_ascii_whitespace()
                            && (k == 0 || bytes[k - 1].is_ascii_whitespace())
                    })
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let at = starts[i.index(starts.len())];
                let end = (at..bytes.len())
                    .find(|&k| bytes[k].is_ascii_whitespace())
                    .unwrap_or(bytes.len());
                let token = TOKENS[*t].replace("\\u{0}", "\0").replace("\\r", "\r");
                bytes.splice(at..end, token.bytes());
            }
            Mutation::Delete(i, n) => {
                let at = i.index(bytes.len());
                let end = (at + n).min(bytes.len());
                bytes.drain(at..end);
            }
            Mutation::Insert(i, b) => {
                let at = i.index(bytes.len() + 1);
                bytes.splice(at..at, b.iter().copied());
            }
            Mutation::Swap(a, b) => {
                let (a, b) = (a.index(bytes.len()), b.index(bytes.len()));
                bytes.swap(a, b);
            }
            Mutation::Truncate(i) => bytes.truncate(i.index(bytes.len())),
        }
    }
    bytes
}

fn cases() -> u32 {
    if let Some(n) = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        return n;
    }
    if cfg!(debug_assertions) {
        1_000
    } else {
        10_000
    }
}

proptest! {
    // The cases are split over two tests of one body, which the test harness runs on two
    // threads: the same number of mutated files in half the time.
    #![proptest_config(ProptestConfig { cases: cases() / 2, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_campaigns_never_panic_and_every_span_is_inside_the_file(
        which in any::<u8>(),
        mutations in prop::collection::vec(mutation(), 1..6)
    ) {
        mutated_campaign_holds(campaign(which), &mutations)?;
    }

    #[test]
    fn mutated_campaigns_never_panic_and_every_span_is_inside_the_file_second_half(
        which in any::<u8>(),
        mutations in prop::collection::vec(mutation(), 1..6)
    ) {
        mutated_campaign_holds(campaign(which), &mutations)?;
    }
}

/// What holds of every mutated campaign: see the module's documentation.
fn mutated_campaign_holds(original: &[u8], mutations: &[Mutation]) -> Result<(), TestCaseError> {
    let bytes = apply(original.to_vec(), mutations);
    let checked = check(&bytes);
    if let (false, Some(campaign)) = (checked.has_errors(), &checked.campaign) {
        let planned = fluxcamp::plan::lower(campaign);
        prop_assert!(
            planned.is_ok(),
            "checks clean but does not plan: {:?}",
            planned.err()
        );
    }
    let len = bytes.len();
    for d in &checked.diagnostics {
        prop_assert!(!d.labels.is_empty(), "{} has no label", d.code);
        for l in &d.labels {
            prop_assert!(
                l.span.start <= l.span.end && l.span.end <= len,
                "{}: span {:?} outside a file of {} bytes",
                d.code,
                l.span,
                len
            );
        }
    }
    if checked.campaign.is_none() || checked.partial {
        prop_assert!(
            checked.count(Severity::Error) >= 1,
            "a file that did not parse has no error"
        );
    }
    // Formatting says the same and is a fixed point; only a syntax error refuses it.
    if let Ok(text) = std::str::from_utf8(&bytes) {
        match fluxcamp::syntax::format::format(text) {
            // A file already in its format is its own formatting: nothing to compare.
            Ok(formatted) if formatted == text => {}
            Ok(formatted) => {
                // The same diagnostics; two at one place may swap when blank lines
                // before them go.
                let said = |c: &fluxcamp::check::Checked| -> Vec<(String, String)> {
                    let mut said: Vec<_> = c
                        .diagnostics
                        .iter()
                        .map(|d| (d.code.to_string(), d.message.clone()))
                        .collect();
                    said.sort();
                    said
                };
                prop_assert_eq!(said(&check(formatted.as_bytes())), said(&checked));
                let again = fluxcamp::syntax::format::format(&formatted);
                prop_assert!(
                    again.as_ref().is_ok_and(|a| *a == formatted),
                    "not idempotent"
                );
            }
            Err(fluxcamp::syntax::format::FormatError::Syntax(_)) => {
                prop_assert!(checked.partial);
            }
            Err(e) => prop_assert!(false, "{}", e),
        }
    }
    // Every diagnostic, in both formats, at one location.
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let renderer = Renderer::new("mutated.camp", &text);
    for d in &checked.diagnostics {
        let out = renderer.human(d, Style::default());
        prop_assert!(out.contains(d.code));
        let json = renderer.json(d);
        let location = format!("[mutated.camp:{}:{}]", json["line"], json["column"]);
        prop_assert!(
            checked
                .diagnostics
                .iter()
                .filter(|o| o.primary_span() == d.primary_span())
                .count()
                > 1
                || out.contains(&location)
                || d.labels.len() > 1,
            "human and JSON disagree on where {}: {location} not in {out}",
            d.code
        );
    }
    Ok(())
}

#[test]
fn deeply_nested_braces_are_rejected_without_recursion() {
    let mut text = String::from("campaign \"x\" ");
    text.push_str(&"{".repeat(100_000));
    let checked = check(text.as_bytes());
    assert_eq!(checked.diagnostics.len(), 1);
    assert_eq!(checked.diagnostics[0].code, "camp::syntax::too_deep");
}

#[test]
fn a_long_list_does_not_overflow_the_stack() {
    let items = vec!["1 Hz"; 200_000].join(", ");
    let text = format!(
        "campaign \"x\" {{ source twin 't' }}\nprogram F.MAG frequency {{ axis Y_c; dwell 1 s; frequencies [{items}] }}\n"
    );
    let checked = check(text.as_bytes());
    // It parses and lowers; its only error is that 200 000 frequencies are too many to play.
    assert!(
        checked
            .diagnostics
            .iter()
            .all(|d| d.code == "camp::program::too_long"),
        "{:?}",
        checked.diagnostics.first()
    );
}

/// The minimal example, its twin named by an absolute path so that a mutated copy still finds
/// it.
fn minimal() -> Vec<u8> {
    let twin =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_m1_fm.twin.toml");
    include_str!("../examples/minimal.camp")
        .replace(
            "'../campaigns/mascot_m1_fm.twin.toml'",
            &format!("'{}'", twin.display()),
        )
        .into_bytes()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases() / 30, failure_persistence: None, ..ProptestConfig::default() })]

    /// A mutated minimal campaign that checks clean runs on the twin to the end: no panic, and
    /// every number written is finite (a step the engine cannot compute is a failure).
    #[test]
    fn a_mutated_campaign_that_checks_clean_runs_without_a_non_finite_number(
        mutations in prop::collection::vec(mutation(), 1..4)
    ) {
        let bytes = apply(minimal(), &mutations);
        let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let checked = fluxcamp::check::check_with_sources(
            &bytes,
            &fluxcamp::check::SourceContext::all(&base),
        );
        if let (false, Some(campaign)) = (checked.has_errors(), &checked.campaign) {
            let plan = fluxcamp::plan::lower(campaign).unwrap();
            let choice = fluxcamp::interpret::SourceChoice { seed: 1, ..Default::default() };
            if let Ok(opened) = fluxcamp::interpret::open_source(&plan, &base, &choice) {
                let run = fluxcamp::interpret::execute(
                    &plan,
                    &bytes,
                    opened.source.as_ref(),
                    opened.twin.as_ref(),
                    &fluxcamp::interpret::Silent,
                );
                prop_assert_eq!(fluxcamp::results::finite::first_non_finite(&run.results), None);
                prop_assert!(!run.report_html.is_empty());
            }
        }
    }
}
