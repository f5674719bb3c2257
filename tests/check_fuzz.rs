//! Property test: random byte mutations of `campaigns/mascot_2014.camp` and
//! `campaigns/tern_2026.camp` (deletions, insertions, swaps, truncations). `check` never
//! panics, every span it reports lies inside the file, an erroneous file has at least one
//! error, rendering never panics, and a file that checks without errors always has a plan:
//! what `check` accepts, the planner does not refuse.
//!
//! 10 000 cases under `cargo test --release` (what CI runs), 1 000 in a debug build;
//! `PROPTEST_CASES` overrides both.

use fluxcamp::check::{Severity, check};
use fluxcamp::diagnostic::render::{self, Style};
use proptest::prelude::*;
use proptest::sample::Index;

const MASCOT: &[u8] = include_bytes!("../campaigns/mascot_2014.camp");
const TERN: &[u8] = include_bytes!("../campaigns/tern_2026.camp");

/// Bytes that matter to the grammar, inserted more often than random ones.
const SPECIAL: &[u8] = b"{}[]\"'#;,=/\\-+:. \n\r\t0123456789abcXYZ_";

#[derive(Debug, Clone)]
enum Mutation {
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
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_campaigns_never_panic_and_every_span_is_inside_the_file(
        tern in any::<bool>(),
        mutations in prop::collection::vec(mutation(), 1..6)
    ) {
        let original = if tern { TERN } else { MASCOT };
        let bytes = apply(original.to_vec(), &mutations);
        let checked = check(&bytes);
        if let (false, Some(campaign)) = (checked.has_errors(), &checked.campaign) {
            let planned = fluxcamp::plan::lower(campaign);
            prop_assert!(planned.is_ok(), "checks clean but does not plan: {:?}", planned.err());
        }
        let len = bytes.len();
        for d in &checked.diagnostics {
            prop_assert!(!d.labels.is_empty(), "{} has no label", d.code);
            for l in &d.labels {
                prop_assert!(l.span.start <= l.span.end && l.span.end <= len,
                    "{}: span {:?} outside a file of {} bytes", d.code, l.span, len);
            }
        }
        if checked.campaign.is_none() {
            prop_assert!(checked.count(Severity::Error) >= 1, "a file that did not parse has no error");
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let source = miette::NamedSource::new("mutated.camp", text.clone());
        for d in checked.diagnostics.iter().take(3) {
            let out = render::human(d, &source, Style::default());
            prop_assert!(out.contains(d.code));
            let _ = render::json(d, "mutated.camp", &text);
        }
    }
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
    assert!(!checked.has_errors(), "{:?}", checked.diagnostics.first());
}
