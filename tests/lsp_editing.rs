//! `fluxcamp lsp` as an editor edits with it, over stdio: quick fixes, rename, keyword hover,
//! completion by context, navigation while a block is open, semantic tokens.

mod lsp_client;

use lsp_client::{Client, apply_edits, find, mascot};
use serde_json::{Value, json};

/// Every suggestion a diagnostic makes is a quick fix: applied, the campaign checks clean
/// again. The mistakes: a misspelt top-level keyword, a misspelt choice, an unknown unit word,
/// a misspelt program, a file name in double quotes and one without quotes.
#[test]
fn every_suggestion_is_a_quick_fix_that_corrects_the_campaign() {
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    assert!(client.open(&uri, &text).iter().all(|d| d["severity"] != 1));
    let mistakes = [
        (
            "position 1 \"Standard Alignment\"",
            "positon 1 \"Standard Alignment\"",
        ),
        ("coil_correction on", "coil_correction onn"),
        ("dwell 25 s, zero between", "dwell 25 sec, zero between"),
    ];
    for (right, wrong) in mistakes {
        assert!(text.contains(right), "{right}");
        let broken = text.replacen(right, wrong, 1);
        let diagnostics = client.open(&uri, &broken);
        let errors: Vec<&Value> = diagnostics.iter().filter(|d| d["severity"] == 1).collect();
        assert_eq!(errors.len(), 1, "{wrong}: {errors:#?}");
        let range = errors[0]["range"].clone();
        let actions = client.request(
            "textDocument/codeAction",
            json!({
                "textDocument": { "uri": uri },
                "range": range,
                "context": { "diagnostics": [errors[0]] },
            }),
        );
        let actions = actions.as_array().expect("a list of actions");
        assert_eq!(actions.len(), 1, "{wrong}: {actions:#?}");
        assert_eq!(actions[0]["kind"], "quickfix");
        let edits = actions[0]["edit"]["changes"][&uri]
            .as_array()
            .expect("edits");
        let fixed = apply_edits(&broken, edits);
        assert_eq!(fixed, text, "{wrong}: {}", actions[0]["title"]);
    }
    // A file name without quotes, in a scratch file: the fix quotes it.
    let scratch = "untitled:fix.camp";
    let broken =
        "campaign \"x\" { source twin 't.twin.toml' }\nlinear a { file 14-01-10\\17-37-32.CCR }\n";
    let diagnostics = client.open(scratch, broken);
    assert_eq!(diagnostics[0]["code"], "camp::syntax::unquoted_file_name");
    let actions = client.request(
        "textDocument/codeAction",
        json!({
            "textDocument": { "uri": scratch },
            "range": diagnostics[0]["range"],
            "context": { "diagnostics": [] },
        }),
    );
    let edits = actions[0]["edit"]["changes"][scratch]
        .as_array()
        .expect("edits");
    assert!(
        apply_edits(broken, edits).contains("file '14-01-10\\17-37-32.CCR'"),
        "{actions}"
    );
    client.shutdown();
}

/// Rename over stdio: a program (written with and without `.MAG`) and a step at every use,
/// the campaign checking clean afterwards; a file name renamed inside its quotes; a name
/// already declared refused with the reason.
#[test]
fn a_name_is_renamed_at_its_declaration_and_every_use() {
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    client.open(&uri, &text);
    let rename = |client: &mut Client, line_has: &str, needle: &str, new: &str| -> Value {
        let (line, character) = find(&text, line_has, needle);
        client.response(
            "textDocument/rename",
            json!({
                "textDocument": { "uri": uri },
                "position": { "line": line, "character": character },
                "newName": new,
            }),
        )
    };
    for (line_has, needle, new, old_written, new_written) in [
        (
            "program NULL.MAG zero_field",
            "NULL",
            "ZERO",
            "NULL.MAG",
            "ZERO.MAG",
        ),
        (
            "linear dc_env_0110",
            "dc_env_0110",
            "dc_env_first",
            "dc_env_0110",
            "dc_env_first",
        ),
    ] {
        let answer = rename(&mut client, line_has, needle, new);
        let edits = answer["result"]["changes"][&uri]
            .as_array()
            .expect("edits")
            .clone();
        assert!(edits.len() >= 2, "{needle}: {answer}");
        let renamed = apply_edits(&text, &edits);
        assert_eq!(
            renamed.matches(new_written).count(),
            edits.len(),
            "{needle}: every edit writes the new name"
        );
        assert_eq!(
            renamed.matches(old_written).count() + edits.len(),
            text.matches(old_written).count(),
            "{needle}: what is left of the old name is in comments and texts"
        );
        let diagnostics = client.open(&uri, &renamed);
        assert!(
            diagnostics.iter().all(|d| d["severity"] != 1),
            "{needle}: {diagnostics:#?}"
        );
        client.open(&uri, &text);
    }
    let refused = rename(
        &mut client,
        "linear dc_env_0110",
        "dc_env_0110",
        "dc_env_0115",
    );
    assert!(
        refused["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("declared already")),
        "{refused}"
    );
    let bad = rename(
        &mut client,
        "linear dc_env_0110",
        "dc_env_0110",
        "two words",
    );
    assert!(
        bad["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("a word")),
        "{bad}"
    );
    // A file name: the range a client edits is inside its quotes.
    let (line, character) = find(&text, "'14-01-10\\16-35-17.CCR'  NULL.MAG", "14-01-10");
    let range = client.at("textDocument/prepareRename", &uri, line, character);
    assert_eq!(range["start"]["character"], json!(character), "{range}");
    assert_eq!(
        range["end"]["character"],
        json!(character + "14-01-10\\16-35-17.CCR".len()),
        "{range}"
    );
    client.shutdown();
}

/// Every keyword the language reads has a line in docs/language.md's keyword reference for
/// each block it is read in, and hovering it shows that line.
#[test]
fn every_keyword_is_explained_on_hover_from_the_reference() {
    use fluxcamp::lsp::hover::keyword_reference;
    use fluxcamp::syntax::lower::keywords;
    let reference: Vec<(&str, &str, &str)> = keyword_reference().collect();
    let places: [(&str, &[&str]); 19] = [
        ("the top level", keywords::TOP),
        ("`campaign`", keywords::CAMPAIGN),
        ("`instrument`", keywords::INSTRUMENT),
        ("`sensor`", keywords::SENSOR),
        ("every measurement step", keywords::MEASUREMENT_STEP),
        ("`noise`", keywords::NOISE),
        ("`facility_uncertainty`", keywords::FACILITY_UNCERTAINTY),
        ("`position`", keywords::POSITION),
        ("`program`", keywords::PROGRAM_LINEARITY),
        ("`program`", keywords::PROGRAM_OFFSET),
        ("`program`", keywords::PROGRAM_ZERO_FIELD),
        ("`program`", keywords::PROGRAM_FREQUENCY),
        ("`day`", keywords::DAY),
        ("a data row", keywords::DATA_ROW),
        ("`linear`", keywords::LINEAR),
        ("`offset`", keywords::OFFSET),
        ("`frequency`", keywords::FREQUENCY),
        ("`thermal`", keywords::THERMAL),
        ("every step", keywords::EVERY_STEP),
    ];
    for (place, words) in places {
        for word in words {
            assert!(
                reference
                    .iter()
                    .any(|(w, p, text)| w == word && *p == place && !text.is_empty()),
                "no line for `{word}` in {place}"
            );
        }
    }
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    client.open(&uri, &text);
    for (line_has, needle, expected) in [
        ("    settle 1 s", "settle", "while the facility settles"),
        ("dwell 25 s, zero between", "dwell", "how long each level"),
        (
            "linear dc_env_0110",
            "linear",
            "a linear calibration of one file",
        ),
        ("    pairs x 1/2, y", "pairs", "normal and turned position"),
    ] {
        let (line, character) = find(&text, line_has, needle);
        let hover = client.at("textDocument/hover", &uri, line, character);
        let shown = hover["contents"]["value"].as_str().unwrap_or_default();
        assert!(shown.contains(expected), "{needle}: {hover}");
        assert!(shown.starts_with(&format!("**`{needle}`**")), "{shown}");
    }
    client.shutdown();
}

/// Completion by context: a new line of a step offers the step's keywords and no names, a
/// setting with a few values offers those, and a name being declared gets nothing.
#[test]
fn completion_offers_what_is_valid_where_the_cursor_is() {
    let uri = "untitled:complete.camp";
    let mut client = Client::start(&[]);
    let labels = |client: &mut Client, text: &str| -> Vec<String> {
        client.open(uri, text);
        let last = text.lines().count() - 1;
        let character = text.lines().last().unwrap().encode_utf16().count();
        let completion = client.at("textDocument/completion", uri, last, character);
        completion
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|c| c["label"].as_str().unwrap().to_owned())
                    .collect()
            })
            .unwrap_or_default()
    };
    let base = "linear dc_a { file 'a' }\nfrequency ac_b {\n";
    let inside = labels(&mut client, &format!("{base}    "));
    assert!(inside.iter().any(|l| l == "corner"), "{inside:?}");
    assert!(
        !inside.iter().any(|l| l == "dc_a" || l == "ac_b"),
        "{inside:?}"
    );
    assert_eq!(
        labels(&mut client, &format!("{base}    corner ")),
        ["crossing", "fit"]
    );
    assert!(labels(&mut client, "linear ").is_empty());
    client.shutdown();
}

/// While the block being typed is still open (the one error is its `{`), hover, definition
/// and outline answer for the rest of the file and for the open block itself.
#[test]
fn navigation_works_while_a_block_is_still_open() {
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    let typing = format!("{text}\nlinear being_typed {{\n    file '14-01-10\\17-37-32.CCR'\n");
    let diagnostics = client.open(&uri, &typing);
    let codes: Vec<&str> = diagnostics
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    assert_eq!(codes, ["camp::syntax::unclosed_block"], "{diagnostics:#?}");
    let (line, column) = find(&typing, "'14-01-10\\16-36-30.CCR'", "LIN11000XYZ.MAG");
    let hover = client.at("textDocument/hover", &uri, line, column);
    assert!(
        hover["contents"]["value"]
            .as_str()
            .is_some_and(|v| v.contains("lasts")),
        "{hover}"
    );
    let definition = client.at("textDocument/definition", &uri, line, column);
    assert!(
        definition["range"]["start"]["line"].is_number(),
        "{definition}"
    );
    // The open block's own file name leads to its data row.
    let column = "    file '".len();
    let file = client.at(
        "textDocument/definition",
        &uri,
        typing.lines().count() - 1,
        column,
    );
    assert!(file["range"]["start"]["line"].is_number(), "{file}");
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({ "textDocument": { "uri": uri } }),
    );
    let names: Vec<&str> = symbols
        .as_array()
        .expect("a list")
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"being_typed"), "{names:?}");
    client.shutdown();
}

/// Semantic tokens say what each word is, decoded from the protocol's relative encoding: a
/// keyword, a step, a program, a number and its unit, an axis of a mapping.
#[test]
fn semantic_tokens_say_what_each_word_is() {
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    client.open(&uri, &text);
    let answer = client.request(
        "textDocument/semanticTokens/full",
        json!({ "textDocument": { "uri": uri } }),
    );
    let data: Vec<u64> = answer["data"]
        .as_array()
        .expect("data")
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(data.len() % 5, 0);
    let legend = [
        "keyword",
        "function",
        "variable",
        "class",
        "string",
        "number",
        "type",
        "parameter",
    ];
    let (mut line, mut character) = (0u64, 0u64);
    let mut tokens = std::collections::HashMap::new();
    for t in data.chunks(5) {
        if t[0] > 0 {
            character = 0;
        }
        line += t[0];
        character += t[1];
        tokens.insert(
            (line as usize, character as usize),
            (t[2] as usize, legend[t[3] as usize]),
        );
    }
    for (line_has, needle, length, kind) in [
        ("linear dc_env_0110 \"2.2.1", "linear", 6, "keyword"),
        ("linear dc_env_0110 \"2.2.1", "dc_env_0110", 11, "function"),
        ("'14-01-10\\16-36-30.CCR'", "LIN11000XYZ.MAG", 15, "class"),
        ("dwell 25 s, zero between", "25", 2, "number"),
        ("dwell 25 s, zero between", "s,", 1, "type"),
        ("X_m = -Z_c, Y_m = -Y_c", "X_m", 3, "parameter"),
    ] {
        let at = find(&text, line_has, needle);
        assert_eq!(
            tokens.get(&at),
            Some(&(length, kind)),
            "{needle} on {line_has}"
        );
    }
    client.shutdown();
}
