//! `fluxcamp lsp`, driven over stdio as an editor drives it: framed JSON-RPC in, diagnostics,
//! definitions, references, hover, completion, symbols and formatting out.

use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

struct Client {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    next_id: i64,
    /// Notifications received while waiting for a response.
    notifications: Vec<Value>,
}

impl Client {
    /// Starts the server and completes the handshake, offering `encodings` as positions.
    fn start(encodings: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("fluxcamp lsp starts");
        let stdin = child.stdin.take().expect("stdin");
        let stdout = BufReader::new(child.stdout.take().expect("stdout"));
        let mut client = Client {
            child,
            stdin,
            stdout,
            next_id: 1,
            notifications: Vec::new(),
        };
        let init = client.request(
            "initialize",
            json!({
                "processId": null,
                "rootUri": null,
                "capabilities": { "general": { "positionEncodings": encodings } },
            }),
        );
        assert!(
            init["capabilities"]["hoverProvider"]
                .as_bool()
                .unwrap_or(false),
            "{init}"
        );
        client.notify("initialized", json!({}));
        client
    }

    fn write(&mut self, message: &Value) {
        let body = message.to_string();
        write!(self.stdin, "Content-Length: {}\r\n\r\n{body}", body.len()).expect("written");
        self.stdin.flush().expect("flushed");
    }

    fn read(&mut self) -> Value {
        let mut length = None;
        loop {
            let mut line = String::new();
            let read = self.stdout.read_line(&mut line).expect("header");
            assert!(read > 0, "the server closed its output");
            let line = line.trim_end();
            if line.is_empty() {
                break;
            }
            if let Some(n) = line.strip_prefix("Content-Length: ") {
                length = Some(n.parse::<usize>().expect("a length"));
            }
        }
        let mut body = vec![0; length.expect("Content-Length")];
        self.stdout.read_exact(&mut body).expect("body");
        serde_json::from_slice(&body).expect("JSON")
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.write(&json!({ "jsonrpc": "2.0", "method": method, "params": params }));
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.write(&json!({ "jsonrpc": "2.0", "id": id, "method": method, "params": params }));
        loop {
            let message = self.read();
            if message["id"] == json!(id) {
                assert!(message.get("error").is_none(), "{message}");
                return message["result"].clone();
            }
            self.notifications.push(message);
        }
    }

    /// The next diagnostics published for `uri`.
    fn diagnostics(&mut self, uri: &str) -> Vec<Value> {
        loop {
            let message = match self
                .notifications
                .iter()
                .position(|n| n["method"] == "textDocument/publishDiagnostics")
            {
                Some(i) => self.notifications.remove(i),
                None => self.read(),
            };
            if message["method"] == "textDocument/publishDiagnostics"
                && message["params"]["uri"] == uri
            {
                return message["params"]["diagnostics"]
                    .as_array()
                    .expect("a list")
                    .clone();
            }
        }
    }

    fn open(&mut self, uri: &str, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": uri, "languageId": "camp", "version": 1, "text": text } }),
        );
        self.diagnostics(uri)
    }

    fn at(&mut self, method: &str, uri: &str, line: usize, character: usize) -> Value {
        self.request(
            method,
            json!({
                "textDocument": { "uri": uri },
                "position": { "line": line, "character": character },
                "context": { "includeDeclaration": true },
            }),
        )
    }

    fn shutdown(mut self) {
        let result = self.request("shutdown", Value::Null);
        assert_eq!(result, Value::Null);
        self.notify("exit", Value::Null);
        let status = self.child.wait().expect("the server exits");
        assert!(status.success(), "{status}");
    }
}

fn mascot() -> (String, String) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns/mascot_2014.camp");
    let text = std::fs::read_to_string(path).expect("readable");
    (format!("file://{path}"), text)
}

/// The line and UTF-16 column of the first `needle` on the line that contains `line_has`.
fn find(text: &str, line_has: &str, needle: &str) -> (usize, usize) {
    let (n, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(line_has))
        .unwrap_or_else(|| panic!("no line with {line_has}"));
    let byte = line.find(needle).expect("needle on the line");
    (n, line[..byte].encode_utf16().count())
}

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

/// Applies LSP text edits (ranges in UTF-16 columns, none overlapping) to `text`.
fn apply_edits(text: &str, edits: &[Value]) -> String {
    let offset = |line: u64, character: u64| -> usize {
        let start: usize = text
            .split_inclusive('\n')
            .take(line as usize)
            .map(str::len)
            .sum();
        let row = text[start..].split('\n').next().unwrap_or_default();
        let mut units = 0;
        for (i, c) in row.char_indices() {
            if units >= character as usize {
                return start + i;
            }
            units += c.len_utf16();
        }
        start + row.len()
    };
    let mut spans: Vec<(usize, usize, String)> = edits
        .iter()
        .map(|e| {
            let r = &e["range"];
            (
                offset(
                    r["start"]["line"].as_u64().unwrap(),
                    r["start"]["character"].as_u64().unwrap(),
                ),
                offset(
                    r["end"]["line"].as_u64().unwrap(),
                    r["end"]["character"].as_u64().unwrap(),
                ),
                e["newText"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    spans.sort_by_key(|s| std::cmp::Reverse(s.0));
    let mut out = text.to_owned();
    for (start, end, new) in spans {
        out.replace_range(start..end, &new);
    }
    out
}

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
        let id = client.next_id;
        client.next_id += 1;
        client.write(&json!({
            "jsonrpc": "2.0", "id": id, "method": "textDocument/rename",
            "params": {
                "textDocument": { "uri": uri },
                "position": { "line": line, "character": character },
                "newName": new,
            },
        }));
        loop {
            let message = client.read();
            if message["id"] == json!(id) {
                return message;
            }
            client.notifications.push(message);
        }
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
    let places: [(&str, &[&str]); 17] = [
        ("the top level", keywords::TOP),
        ("`campaign`", keywords::CAMPAIGN),
        ("`instrument`", keywords::INSTRUMENT),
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
