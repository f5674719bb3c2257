//! Campaign text cannot script or restyle the report: every probe of an HTML injection goes
//! into every text field a campaign has, the campaign is run on the MASCOT twin through the
//! library, and `report.html` is tokenised as a browser would (html5gum, WHATWG): no script,
//! frame, object, embed, form or extra style element, no event-handler attribute, no link or
//! source with a scheme other than https, http or mailto, and the probe's characters shown
//! as text. The Markdown report keeps whole tables whatever the text holds.

mod common;

use fluxcamp::check::{SourceContext, check_with_sources};
use fluxcamp::interpret::{Silent, SourceChoice, execute, open_source};
use html5gum::{Token, Tokenizer};
use std::path::Path;

/// What an attacker would write into a text field.
const PROBES: &[&str] = &[
    "<script>alert(1)</script>",
    "<img src=x onerror=alert(1)>",
    "[x](javascript:alert(1))",
    "<iframe src=\"https://evil.example\"></iframe>",
    "<svg onload=alert(1)>",
    "<javascript:alert(1)>",
    "![x](javascript:alert(1))",
    "[x](JaVaScRiPt:alert(1))",
    "<a href=\"javascript:alert(1)\">x</a>",
    "[x](data:text/html;base64,PHNjcmlwdD4=)",
    "[x](jav&#x09;ascript:alert(1))",
    "<style>body{display:none}</style>",
    "<object data=x></object><embed src=x>",
    "<form action=\"https://evil.example\"><input name=x></form>",
    "| a | b | c |",
    "`code` ``x`` ` ",
];

/// The probe as the inside of a campaign's double-quoted text.
fn quoted(probe: &str) -> String {
    probe.replace('\\', "\\\\").replace('"', "\\\"")
}

/// A small complete campaign with `probe` in every free text it has: the document, the people,
/// the facility, the notes, positions, days, sections, data-table remarks, steps' sections and
/// texts, program notes and metadata.
fn campaign(probe: &str, twin: &Path) -> String {
    let p = quoted(probe);
    format!(
        r#"campaign "{p}" {{
    document "{p}" issue 1 revision 1 date 2014-01-16
    author "{p}"
    institute "{p}"
    facility "{p}" report "{p}"
    sensor "{p}"
    electronics "{p}"
    person "{p}" role "{p}"
    note "{p}"
    meta egse_ip "{p}"
    source twin '{twin}'
}}
instrument {{
    sample_rate 10 Hz
    conversion 1.0 nT/count
    channel T59 sensor
    channel T29 coil
}}
position 1 "{p}" {{
    X_m = X_c, Y_m = Y_c, Z_m = Z_c
    note "{p}"
}}
program LIN11000XYZ.MAG linearity {{
    axes X_c Y_c Z_c
    levels ±1000 nT to ±11000 nT step 2000 nT
    dwell 25 s, zero between
    note "{p}"
}}
program NULL.MAG zero_field
day 2014-01-10 {{
    note "{p}"
    position 1
    at 15:30 thermistors T59 16.6 °C
    at 15:40 note "{p}"
    section "2.2 {p}" "{p}" "{p}"
    data {{
        '14-01-10\16-35-17.CCR'  NULL.MAG  no_data "{p}"
        '14-01-10\17-37-32.CCR'  LIN11000XYZ.MAG  "{p}"
        '14-01-10\18-08-03.CCR'  LIN11000XYZ.MAG  assumed "{p}"
    }}
}}
linear lin "2.3 {p}" {{
    text "{p}" "{p}"
    file '14-01-10\17-37-32.CCR'
    offset_trend order 2
    settle 2 s
}}
linear lin2 "{p}" {{
    file '14-01-10\18-08-03.CCR'
    offset_trend order 2
    settle 2 s
}}
thermal linear th "{p}" {{
    text "{p}"
    inputs [lin, lin2]
    order 0
    sensor T59
    coil T29
}}
"#,
        twin = twin.display()
    )
}

/// Why a link target or source is unsafe, if it is.
fn unsafe_target(value: &str) -> bool {
    let cleaned: String = value
        .chars()
        .filter(|c| !c.is_whitespace() && !c.is_control())
        .collect::<String>()
        .to_ascii_lowercase();
    match cleaned.find(':') {
        Some(i) if !cleaned[..i].contains(['/', '?', '#']) => {
            !matches!(&cleaned[..i], "https" | "http" | "mailto")
        }
        _ => false,
    }
}

/// Every way `page` could run or load something it should not.
fn dangers(page: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut styles = 0;
    for token in Tokenizer::new(page).flatten() {
        let Token::StartTag(tag) = token else {
            continue;
        };
        let name = String::from_utf8_lossy(&tag.name).to_ascii_lowercase();
        if matches!(
            name.as_str(),
            "script"
                | "iframe"
                | "frame"
                | "object"
                | "embed"
                | "form"
                | "input"
                | "base"
                | "link"
                | "meta"
                | "foreignobject"
        ) && !(name == "meta" && tag.attributes.keys().any(|k| &***k == b"charset"))
        {
            found.push(format!("a <{name}> element"));
        }
        if name == "style" {
            styles += 1;
        }
        for (key, value) in &tag.attributes {
            let key = String::from_utf8_lossy(key).to_ascii_lowercase();
            let value = String::from_utf8_lossy(&value.value).into_owned();
            if key.starts_with("on") {
                found.push(format!("<{name} {key}=…>"));
            }
            if matches!(
                key.as_str(),
                "href" | "src" | "xlink:href" | "action" | "data"
            ) && unsafe_target(&value)
            {
                found.push(format!("<{name} {key}=\"{value}\">"));
            }
        }
    }
    if styles != 1 {
        found.push(format!("{styles} style elements"));
    }
    found
}

#[test]
fn no_campaign_text_reaches_the_page_as_markup() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let twin = root.join("campaigns/mascot_m1_fm.twin.toml");
    let dir = tempfile::tempdir().unwrap();
    for probe in PROBES {
        let text = campaign(probe, &twin);
        let checked = check_with_sources(text.as_bytes(), &SourceContext::all(dir.path()));
        assert!(
            !checked.has_errors(),
            "{probe}: {:?}",
            checked.diagnostics.first()
        );
        let campaign = checked.campaign.unwrap();
        let plan = fluxcamp::plan::lower(&campaign).unwrap();
        let choice = SourceChoice {
            seed: 1,
            ..SourceChoice::default()
        };
        let opened = open_source(&plan, dir.path(), &choice).unwrap();
        let run = execute(
            &plan,
            text.as_bytes(),
            opened.source.as_ref(),
            opened.twin.as_ref(),
            &Silent,
        );
        assert!(
            run.results.failures.is_empty(),
            "{:?}",
            run.results.failures
        );
        let found = dangers(&run.report_html);
        assert!(found.is_empty(), "{probe}: {found:?}");
        common::assert_tables_are_whole(&run.report_md);
        if probe.starts_with("<script") {
            assert!(
                run.report_html
                    .contains("&lt;script&gt;alert(1)&lt;/script&gt;"),
                "the probe is shown as text"
            );
        }
    }
}

/// The harness sees what it must: the same tokenising finds each danger in a page that has it.
#[test]
fn the_tokeniser_finds_what_it_looks_for() {
    let page = |body: &str| format!("<html><head><style></style></head><body>{body}</body></html>");
    assert!(dangers(&page("<p>fine</p><a href=\"#s-1\">1</a>")).is_empty());
    for bad in [
        "<script>x</script>",
        "<img src=x onerror=y>",
        "<a href=\" JavaScript:x\">x</a>",
        "<iframe></iframe>",
        "<style></style>",
    ] {
        assert!(!dangers(&page(bad)).is_empty(), "{bad}");
    }
}
