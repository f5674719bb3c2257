//! `fluxcamp lsp`, driven over stdio as an editor drives it: framed JSON-RPC in, diagnostics,
//! definitions, references, hover, completion, symbols and formatting out.

mod lsp_client;

use lsp_client::{Client, find, mascot};
use serde_json::{Value, json};

#[test]
fn a_unit_error_is_published_on_its_line_in_utf16_columns() {
    let (uri, text) = mascot();
    let mut client = Client::start(&["utf-16"]);
    assert_eq!(
        client.open(&uri, &text),
        Vec::<Value>::new(),
        "MASCOT checks clean"
    );

    let line_has = "at 15:30 thermistors T59 16.6 °C";
    let broken = text.replace("T_SENS 20.44 °C", "T_SENS 20.44");
    let (line, column) = find(&broken, line_has, "20.44");
    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": uri, "version": 2 }, "contentChanges": [{ "text": broken }] }),
    );
    let diagnostics = client.diagnostics(&uri);
    let unit: Vec<&Value> = diagnostics
        .iter()
        .filter(|d| d["code"] == "camp::unit::missing")
        .collect();
    assert_eq!(unit.len(), 1, "{diagnostics:#?}");
    let d = unit[0];
    assert_eq!(d["severity"], 1, "an error");
    assert_eq!(
        d["range"]["start"],
        json!({ "line": line, "character": column }),
        "{d}"
    );
    assert!(
        d["message"].as_str().expect("text").contains("help:"),
        "{d}"
    );
    // Two `°` before it on the line: one UTF-16 unit each, two bytes each.
    let byte_column = broken
        .lines()
        .nth(line)
        .expect("line")
        .find("20.44")
        .expect("found");
    assert_eq!(byte_column, column + 2);

    client.notify(
        "textDocument/didClose",
        json!({ "textDocument": { "uri": uri } }),
    );
    assert_eq!(
        client.diagnostics(&uri),
        Vec::<Value>::new(),
        "closing clears"
    );
    client.shutdown();
}

#[test]
fn utf8_positions_are_used_when_the_client_offers_them() {
    let (uri, text) = mascot();
    let broken = text.replace("T_SENS 20.44 °C", "T_SENS 20.44");
    let mut client = Client::start(&["utf-8", "utf-16"]);
    let diagnostics = client.open(&uri, &broken);
    let d = diagnostics
        .iter()
        .find(|d| d["code"] == "camp::unit::missing")
        .expect("the unit error");
    let (line, _) = find(&broken, "at 15:30 thermistors", "20.44");
    let byte_column = broken
        .lines()
        .nth(line)
        .expect("line")
        .find("20.44")
        .expect("found");
    assert_eq!(
        d["range"]["start"],
        json!({ "line": line, "character": byte_column })
    );
    client.shutdown();
}

#[test]
fn definition_references_hover_completion_symbols_and_formatting() {
    let (uri, text) = mascot();
    let mut client = Client::start(&[]);
    client.open(&uri, &text);

    // The definition of a thermal input is its step's name.
    let (line, column) = find(
        &text,
        "tl_0110_1707, dc_env_0110, tl_0110_2141,",
        "dc_env_0110",
    );
    let definition = client.at("textDocument/definition", &uri, line, column + 3);
    let (def_line, def_column) = find(&text, "linear dc_env_0110 ", "dc_env_0110");
    assert_eq!(definition["uri"], uri.as_str());
    assert_eq!(
        definition["range"]["start"],
        json!({ "line": def_line, "character": def_column }),
        "{definition}"
    );
    assert_eq!(
        definition["range"]["end"]["character"],
        def_column + "dc_env_0110".len()
    );

    // Its references: the declaration and its uses as an input.
    let references = client.at("textDocument/references", &uri, def_line, def_column);
    let lines: Vec<u64> = references
        .as_array()
        .expect("a list")
        .iter()
        .map(|r| r["range"]["start"]["line"].as_u64().expect("a line"))
        .collect();
    assert!(
        lines.contains(&(def_line as u64)) && lines.contains(&(line as u64)),
        "{lines:?}"
    );

    // Hover on a program in a data row describes it.
    let (line, column) = find(&text, "'14-01-10\\16-36-30.CCR'", "LIN11000XYZ.MAG");
    let hover = client.at("textDocument/hover", &uri, line, column + 2);
    let shown = hover["contents"]["value"].as_str().expect("markdown");
    assert!(
        shown.contains("**program LIN11000XYZ.MAG** (linearity)"),
        "{shown}"
    );
    assert!(
        shown.contains("levels") && shown.contains("lasts") && shown.contains("dwell"),
        "{shown}"
    );

    // Hover on a position shows its mapping and R_nom.
    let (line, column) = find(&text, "position 3 \"Normal Position", "3");
    let hover = client.at("textDocument/hover", &uri, line, column);
    let shown = hover["contents"]["value"].as_str().expect("markdown");
    assert!(
        shown.contains("X_m = -Z_c, Y_m = -Y_c, Z_m = -X_c"),
        "{shown}"
    );
    assert!(
        shown.contains("R_nom") && shown.contains("[ 0  0 -1 ]"),
        "{shown}"
    );

    // Hover on a step shows its plan; on a quantity, its unit.
    let hover = client.at("textDocument/hover", &uri, def_line, def_column);
    let shown = hover["contents"]["value"].as_str().expect("markdown");
    assert!(
        shown.contains("plan:") && shown.contains("r_nom") && shown.contains("input of th_lin"),
        "{shown}"
    );
    let (line, column) = find(&text, "    dwell 200 s", "200 s");
    let hover = client.at("textDocument/hover", &uri, line, column);
    let shown = hover["contents"]["value"].as_str().expect("markdown");
    assert!(shown.contains("duration"), "{shown}");

    // Completion in a thermal fit's inputs offers the step names.
    let (line, column) = find(&text, "inputs [ac_0110_assumed, ac_0114_40", "ac_0114_40");
    let completion = client.at("textDocument/completion", &uri, line, column);
    let labels: Vec<&str> = completion
        .as_array()
        .expect("a list")
        .iter()
        .map(|c| c["label"].as_str().expect("label"))
        .collect();
    assert!(
        labels.contains(&"ac_0114_40") && labels.contains(&"dc_env_0110"),
        "{labels:?}"
    );
    assert!(
        !labels.contains(&"LIN11000XYZ.MAG"),
        "only steps: {labels:?}"
    );

    // The outline: positions, programs, days with their files, steps.
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({ "textDocument": { "uri": uri } }),
    );
    let names: Vec<&str> = symbols
        .as_array()
        .expect("a list")
        .iter()
        .map(|s| s["name"].as_str().expect("name"))
        .collect();
    for expected in [
        "position 1",
        "LIN11000XYZ.MAG",
        "day 2014-01-10",
        "dc_env_0110",
        "th_lin",
    ] {
        assert!(names.contains(&expected), "{expected} in {names:?}");
    }

    // Formatting answers: nothing to do for the formatted campaign, one edit for a messy one.
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": uri }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert_eq!(edits, json!([]));
    let messy = text.replace("\n    dwell 200 s\n", "\n  dwell   200 s\n");
    assert_ne!(messy, text);
    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": uri, "version": 3 }, "contentChanges": [{ "text": messy }] }),
    );
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": uri }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    assert_eq!(edits.as_array().map(Vec::len), Some(1), "{edits}");
    assert_eq!(edits[0]["newText"], text.as_str());
    assert_eq!(
        edits[0]["range"]["start"],
        json!({ "line": 0, "character": 0 })
    );
    client.shutdown();
}

#[test]
fn a_half_typed_line_keeps_the_server_answering() {
    let uri = "untitled:scratch.camp";
    let mut client = Client::start(&[]);
    let diagnostics = client.open(uri, "instrument {\n    sample_rate 10 H\n}\n");
    assert!(!diagnostics.is_empty());
    let completion = client.at("textDocument/completion", uri, 1, 4);
    let labels: Vec<&str> = completion
        .as_array()
        .expect("a list")
        .iter()
        .map(|c| c["label"].as_str().expect("label"))
        .collect();
    assert!(
        labels.contains(&"sample_rate") && labels.contains(&"conversion"),
        "{labels:?}"
    );

    // A syntax error in one statement of MASCOT: it is reported, and the rest still answers.
    let (uri, text) = mascot();
    let typing = text.replace(
        "program NULL.MAG zero_field\n",
        "program NULL.MAG zero_field\nprogram X.MAG offset { visit 1, ( }\n",
    );
    let diagnostics = client.open(&uri, &typing);
    let codes: Vec<&str> = diagnostics
        .iter()
        .map(|d| d["code"].as_str().expect("code"))
        .collect();
    assert_eq!(codes, ["camp::syntax::unexpected"], "{diagnostics:#?}");
    let (line, column) = find(&typing, "'14-01-10\\16-36-30.CCR'", "LIN11000XYZ.MAG");
    let hover = client.at("textDocument/hover", &uri, line, column);
    assert!(
        hover["contents"]["value"]
            .as_str()
            .expect("markdown")
            .contains("lasts"),
        "{hover}"
    );
    let (line, column) = find(&typing, "inputs [ac_0110_assumed", "ac_0114_40");
    let definition = client.at("textDocument/definition", &uri, line, column);
    let (def_line, _) = find(&typing, "frequency ac_0114_40 ", "ac_0114_40");
    assert_eq!(definition["range"]["start"]["line"], def_line);
    client.shutdown();
}
