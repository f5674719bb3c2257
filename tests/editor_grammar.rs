//! The TextMate grammar of `editors/vscode/`, run as an editor runs it: converted to a
//! `.sublime-syntax` (the form syntect loads; the two share their regexes and scopes) and used to
//! highlight MASCOT's campaign. The scopes of a few lines are snapshotted, every keyword the
//! language reads is highlighted as one, and every value kind gets its scope.

use fluxcamp::syntax::lower::keywords;
use serde_json::Value;
use syntect::parsing::{
    ParseState, Scope, ScopeStack, SyntaxDefinition, SyntaxSet, SyntaxSetBuilder,
};

const GRAMMAR: &str = include_str!("../editors/vscode/syntaxes/camp.tmLanguage.json");
const MASCOT: &str = include_str!("../campaigns/mascot_2014.camp");

/// A YAML scalar: a JSON string is a YAML double-quoted one.
fn scalar(s: &str) -> String {
    serde_json::to_string(s).expect("a string")
}

/// One TextMate rule as a sublime-syntax context entry, indented by `pad`.
fn rule(r: &Value, pad: &str, out: &mut String) {
    let name = r.get("name").and_then(Value::as_str);
    if let Some(include) = r.get("include").and_then(Value::as_str) {
        out.push_str(&format!(
            "{pad}- include: {}\n",
            include.trim_start_matches('#')
        ));
    } else if let Some(patterns) = r
        .get("patterns")
        .and_then(Value::as_array)
        .filter(|_| r.get("begin").is_none())
    {
        for p in patterns {
            rule(p, pad, out);
        }
    } else if let Some(m) = r.get("match").and_then(Value::as_str) {
        out.push_str(&format!("{pad}- match: {}\n", scalar(m)));
        if let Some(name) = name {
            out.push_str(&format!("{pad}  scope: {}\n", scalar(name)));
        }
        captures(r.get("captures"), &format!("{pad}  "), out);
    } else if let (Some(begin), Some(end)) = (
        r.get("begin").and_then(Value::as_str),
        r.get("end").and_then(Value::as_str),
    ) {
        out.push_str(&format!("{pad}- match: {}\n", scalar(begin)));
        captures(r.get("beginCaptures"), &format!("{pad}  "), out);
        out.push_str(&format!("{pad}  push:\n"));
        if let Some(name) = name {
            out.push_str(&format!("{pad}    - meta_scope: {}\n", scalar(name)));
        }
        out.push_str(&format!(
            "{pad}    - match: {}\n{pad}      pop: true\n",
            scalar(end)
        ));
        captures(r.get("endCaptures"), &format!("{pad}      "), out);
        for p in r
            .get("patterns")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            rule(p, &format!("{pad}    "), out);
        }
    } else {
        panic!("a rule syntect cannot take: {r}");
    }
}

/// Captures with integer keys, as sublime-syntax wants them.
fn captures(c: Option<&Value>, pad: &str, out: &mut String) {
    let Some(c) = c.and_then(Value::as_object) else {
        return;
    };
    out.push_str(&format!("{pad}captures:\n"));
    for (group, v) in c {
        let n: u32 = group.parse().expect("a numbered capture");
        let name = v["name"].as_str().expect("a capture's name");
        out.push_str(&format!("{pad}  {n}: {}\n", scalar(name)));
    }
}

/// The grammar as a `.sublime-syntax`.
fn sublime_syntax() -> String {
    let g: Value = serde_json::from_str(GRAMMAR).expect("the grammar is JSON");
    let mut out = format!(
        "%YAML 1.2\n---\nname: {}\nscope: {}\nfile_extensions: [camp]\ncontexts:\n  main:\n",
        scalar(g["name"].as_str().expect("name")),
        g["scopeName"].as_str().expect("scopeName")
    );
    for p in g["patterns"].as_array().expect("patterns") {
        rule(p, "    ", &mut out);
    }
    for (name, r) in g["repository"].as_object().expect("repository") {
        out.push_str(&format!("  {name}:\n"));
        rule(r, "    ", &mut out);
    }
    out
}

fn syntax_set() -> SyntaxSet {
    let definition = SyntaxDefinition::load_from_str(&sublime_syntax(), true, None)
        .unwrap_or_else(|e| panic!("{e}\n{}", sublime_syntax()));
    let mut builder = SyntaxSetBuilder::new();
    builder.add(definition);
    builder.build()
}

/// Each token of each line with the scopes it is in (without `source.camp`), whitespace left out.
fn highlight(set: &SyntaxSet, text: &str) -> Vec<Vec<(String, String)>> {
    let syntax = set
        .find_syntax_by_extension("camp")
        .expect("the camp syntax");
    let mut state = ParseState::new(syntax);
    let mut stack = ScopeStack::new();
    let root = Scope::new("source.camp").expect("a scope");
    let mut lines = Vec::new();
    for line in text.lines() {
        let line = format!("{line}\n");
        let ops = state.parse_line(&line, set).expect("parses");
        let mut tokens = Vec::new();
        let mut at = 0;
        let push =
            |stack: &ScopeStack, from: usize, to: usize, tokens: &mut Vec<(String, String)>| {
                let text = line[from..to].trim();
                if text.is_empty() {
                    return;
                }
                let scopes: Vec<String> = stack
                    .as_slice()
                    .iter()
                    .filter(|s| **s != root)
                    .map(|s| s.build_string())
                    .collect();
                tokens.push((text.to_owned(), scopes.join(" ")));
            };
        for (offset, op) in ops {
            push(&stack, at, offset, &mut tokens);
            at = offset;
            stack.apply(&op).expect("a scope operation");
        }
        push(&stack, at, line.len(), &mut tokens);
        lines.push(tokens);
    }
    lines
}

#[test]
fn mascot_highlights_as_an_editor_shows_it() {
    let set = syntax_set();
    let highlighted = highlight(&set, MASCOT);
    let wanted = [
        "# camp: allow-file(data::never_analysed)",
        "    document \"MASCOT-MAG-TR-0008\" issue 1 revision 1 date 2014-01-16",
        "    X_m = -Z_c, Y_m = -Y_c, Z_m = -X_c",
        "    levels ±1000 nT to ±11000 nT step 2000 nT",
        "    at 15:30 thermistors T59 16.6 °C, T_ELEC 21.23 °C, T_SENS 20.44 °C",
        "        '14-01-11\\22-12-51.CCR'  NULL.MAG  no_data",
        "linear tl_0110_1707 \"8.1.1\" {",
        "    pairs x 1/2, y 1/2, z 3/4",
        "    earthfield x dynamic, y dynamic, z dynamic",
    ];
    let mut shown = String::new();
    for prefix in wanted {
        let (index, line) = MASCOT
            .lines()
            .enumerate()
            .find(|(_, l)| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no line starts with {prefix}"));
        shown.push_str(&format!("{}\n", line.trim()));
        for (text, scopes) in &highlighted[index] {
            shown.push_str(&format!("    {text:<28} {scopes}\n"));
        }
    }
    insta::assert_snapshot!(shown);
}

#[test]
fn every_keyword_the_language_reads_is_highlighted_as_one() {
    let set = syntax_set();
    let lists = keywords::ALL;
    for word in lists.iter().flat_map(|l| l.iter()) {
        // At the start of a line and after a value on it.
        let text = format!("{word} 1\nx 2 {word} 3\n");
        let lines = highlight(&set, &text);
        for tokens in &lines {
            let (_, scopes) = tokens
                .iter()
                .find(|(t, _)| t == word)
                .unwrap_or_else(|| panic!("{word} is not a token of {tokens:?}"));
            assert_eq!(scopes, "keyword.other.camp", "{word}");
        }
    }
}

#[test]
fn a_word_that_contains_a_keyword_is_not_one() {
    let set = syntax_set();
    let lines = highlight(&set, "linear dwell_time data.MAG notes 12s\n");
    let scopes: Vec<(&str, &str)> = lines[0]
        .iter()
        .map(|(t, s)| (t.as_str(), s.as_str()))
        .collect();
    assert_eq!(
        scopes,
        [
            ("linear", "keyword.other.camp"),
            ("dwell_time data.MAG notes", ""),
            ("12", "constant.numeric.camp"),
            ("s", "keyword.other.unit.camp"),
        ]
    );
}

#[test]
fn the_vscode_extension_declares_the_language_its_grammar_and_the_server() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/editors/vscode");
    let manifest: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{dir}/package.json")).expect("package.json"),
    )
    .expect("package.json is JSON");
    let language = &manifest["contributes"]["languages"][0];
    assert_eq!(language["id"], "camp");
    assert_eq!(language["extensions"][0], ".camp");
    let configuration: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{dir}/language-configuration.json"))
            .expect("language-configuration.json"),
    )
    .expect("the language configuration is JSON");
    assert_eq!(configuration["comments"]["lineComment"], "#");
    let grammar = &manifest["contributes"]["grammars"][0];
    assert_eq!(grammar["scopeName"], "source.camp");
    let path = grammar["path"].as_str().expect("a path");
    let declared = std::fs::read_to_string(format!("{dir}/{path}")).expect("the grammar file");
    assert_eq!(declared, GRAMMAR);
    let main = manifest["main"].as_str().expect("main");
    let client = std::fs::read_to_string(format!("{dir}/{main}")).expect("extension.js");
    assert!(
        client.contains("args: [\"lsp\"]") && client.contains("language: \"camp\""),
        "{client}"
    );
}
