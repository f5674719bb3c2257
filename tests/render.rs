//! Diagnostics are located the same way for people and for tools: lines end at `\n`, `\r\n`
//! or a lone `\r`, columns count characters, and no line is too long to show.

use fluxcamp::check::check;
use fluxcamp::diagnostic::render::{Renderer, Style};

/// The `[file:line:column]` header of each snippet miette draws for the first diagnostic.
fn human_location(text: &str) -> (String, serde_json::Value) {
    let checked = check(text.as_bytes());
    let d = checked.diagnostics.first().expect("a diagnostic");
    let renderer = Renderer::new("x.camp", text);
    (renderer.human(d, Style::default()), renderer.json(d))
}

fn header(human: &str) -> String {
    let start = human.find("[x.camp:").expect("a header") + "[x.camp:".len();
    human[start..].split(']').next().unwrap().to_string()
}

#[test]
fn human_and_json_agree_on_every_line_ending_and_on_characters() {
    let body = "campaign \"x\" { source twin 't' }\nposition 1 \"é ü ±\" { X_m = X_c, Y_m = X_c, Z_m = Z_c }\n";
    for ending in ["\n", "\r\n", "\r"] {
        let text = body.replace('\n', ending);
        let (human, json) = human_location(&text);
        let expected = format!("{}:{}", json["line"], json["column"]);
        assert_eq!(header(&human), expected, "{ending:?}: {human}");
        assert_eq!(json["line"], 2, "{ending:?}");
    }
}

#[test]
fn a_diagnostic_past_column_65536_is_shown_cut_to_its_window() {
    let text = format!(
        "campaign \"x\" {{ source twin 't' }}\n#{}\n{}program X.MAG bogus\n",
        "a".repeat(70_000),
        " ".repeat(66_000)
    );
    let checked = check(text.as_bytes());
    assert!(!checked.diagnostics.is_empty());
    let renderer = Renderer::new("x.camp", &text);
    assert!(
        checked
            .diagnostics
            .iter()
            .any(|d| renderer.json(d)["line"] == 3),
        "a diagnostic on the long line"
    );
    for d in &checked.diagnostics {
        let human = renderer.human(d, Style::default());
        assert!(human.len() < 20_000, "a window, not the whole line");
        let json = renderer.json(d);
        if json["line"] == 3 {
            assert_eq!(header(&human), format!("3:{}", json["column"]));
            assert!(json["column"].as_u64().unwrap() > 65_536);
            assert!(human.contains('…'), "{human}");
        }
    }
}

#[test]
fn a_label_at_the_end_of_a_long_line_is_shown_where_it_is() {
    // MASCOT's campaign with one `section` keyword of a 290-character line typed as `data`: the
    // missing block is pointed at past the line's last character, which the shown window must
    // hold (found by tests/check_fuzz.rs).
    let campaign = include_str!("../campaigns/mascot_2014.camp");
    let text = campaign.replacen(
        "    section \"6.9 DC-Analysis",
        "    data \"6.9 DC-Analysis",
        1,
    );
    assert_ne!(text, campaign);
    let checked = check(text.as_bytes());
    let renderer = Renderer::new("x.camp", &text);
    let d = checked
        .diagnostics
        .iter()
        .find(|d| d.code == "camp::syntax::missing_block")
        .expect("the missing block");
    let json = renderer.json(d);
    assert!(json["column"].as_u64().unwrap() > 240, "{json}");
    let human = renderer.human(d, Style::default());
    assert_eq!(
        header(&human),
        format!("{}:{}", json["line"], json["column"]),
        "{human}"
    );
}
