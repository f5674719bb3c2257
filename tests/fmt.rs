//! `fluxcamp fmt`: the canonical layout is a fixed point, keeps every comment, brings a
//! scrambled copy back to the same bytes, and never changes what `check` reports.

use fluxcamp::check::{SourceContext, check_with_sources};
use fluxcamp::syntax::format::{FormatError, format};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::{Command, Stdio};

const CAMPAIGNS: [&str; 2] = ["campaigns/mascot_2014.camp", "campaigns/tern_2026.camp"];

fn read(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("readable")
}

fn fmt(src: &str) -> String {
    format(src).unwrap_or_else(|e| panic!("{e}"))
}

/// What `check` reports of `text` as a file in `campaigns/`: every code and message, in order,
/// first as written and then with its allow directives turned into plain comments (so that what
/// they silence is compared too).
fn codes(text: &str) -> Vec<(String, String)> {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let unallowed = text.replace("# camp: allow", "# (camp) allow");
    [text, unallowed.as_str()]
        .into_iter()
        .flat_map(|t| check_with_sources(t.as_bytes(), &SourceContext::all(&base)).diagnostics)
        .map(|d| (d.code.to_string(), d.message))
        .collect()
}

/// The comments of a file, in order, without the spaces that end their lines; a `#` inside
/// quotes is not a comment.
fn comments(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for line in text.lines() {
        let mut quote = None;
        let mut escaped = false;
        for (i, c) in line.char_indices() {
            match (quote, c) {
                (Some('"'), '\\') if !escaped => {
                    escaped = true;
                    continue;
                }
                (Some(q), c) if c == q && !escaped => quote = None,
                (None, '"' | '\'') => quote = Some(c),
                (None, '#') => {
                    found.push(line[i..].trim_end().to_owned());
                    break;
                }
                _ => {}
            }
            escaped = false;
        }
    }
    found
}

/// A copy of `text` as a careless editor leaves it: random indentation (spaces and tabs),
/// every space between words widened, spaces before `,` and `;`, spaces after `{` and before
/// `}` dropped or added, blank lines doubled or tripled, spaces at line ends. Quotes and
/// comments are left alone.
fn scramble(text: &str, seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = String::new();
    for line in text.lines() {
        let body = line.trim_start();
        if body.is_empty() {
            for _ in 0..rng.random_range(1..=3) {
                out.push_str(&" ".repeat(rng.random_range(0..3)));
                out.push('\n');
            }
            continue;
        }
        for _ in 0..rng.random_range(0..6) {
            out.push(if rng.random_bool(0.3) { '\t' } else { ' ' });
        }
        let mut quote = None;
        let mut escaped = false;
        let mut chars = body.chars().peekable();
        while let Some(c) = chars.next() {
            if let Some(q) = quote {
                out.push(c);
                if c == q && !escaped {
                    quote = None;
                }
                escaped = q == '"' && c == '\\' && !escaped;
                continue;
            }
            match c {
                '#' => {
                    out.push(c);
                    out.extend(chars.by_ref());
                    break;
                }
                '"' | '\'' => {
                    quote = Some(c);
                    out.push(c);
                }
                ' ' => {
                    let next = chars.peek().copied();
                    let droppable = matches!(next, Some('}' | '{'));
                    if !(droppable && rng.random_bool(0.5)) {
                        for _ in 0..rng.random_range(1..4) {
                            out.push(if rng.random_bool(0.2) { '\t' } else { ' ' });
                        }
                    }
                }
                ',' | ';' => {
                    out.push_str(&" ".repeat(rng.random_range(0..3)));
                    out.push(c);
                }
                _ => out.push(c),
            }
        }
        out.push_str(&" ".repeat(rng.random_range(0..3)));
        out.push('\n');
    }
    out
}

#[test]
fn the_campaigns_are_formatted_and_formatting_is_idempotent() {
    for path in CAMPAIGNS {
        let text = read(path);
        let once = fmt(&text);
        assert_eq!(
            once, text,
            "{path} is not in its canonical layout (run `fluxcamp fmt {path}`)"
        );
        assert_eq!(fmt(&once), once, "{path}: formatting twice changes it");
    }
}

#[test]
fn a_scrambled_campaign_formats_to_the_same_bytes_with_its_comments_and_its_diagnostics() {
    for path in CAMPAIGNS {
        let clean = read(path);
        let expected_codes = codes(&clean);
        // Both carry diagnostics they allow (MASCOT's warnings and notes, TERN's 200 Hz that
        // aliases onto its 56 Hz), which the scrambled text must keep allowed.
        assert!(!expected_codes.is_empty(), "{path}");
        let expected_comments = comments(&clean);
        assert!(expected_comments.len() >= 5, "{path} has comments to keep");
        for seed in 0..3 {
            let scrambled = scramble(&clean, seed);
            assert_ne!(scrambled, clean);
            assert_eq!(
                codes(&scrambled),
                expected_codes,
                "{path} scrambled ({seed})"
            );
            let formatted = fmt(&scrambled);
            assert_eq!(formatted, clean, "{path} scrambled with seed {seed}");
            assert_eq!(comments(&formatted), expected_comments);
            assert_eq!(codes(&formatted), expected_codes);
            assert_eq!(fmt(&formatted), formatted);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn any_scramble_of_the_second_campaign_formats_back(seed in any::<u64>()) {
        let clean = read(CAMPAIGNS[1]);
        prop_assert_eq!(fmt(&scramble(&clean, seed)), clean);
    }
}

/// Every case of `tests/ui/`: a file with a syntax error is refused; any other formats to a
/// fixed point with the same diagnostics and comments.
#[test]
fn formatting_the_ui_cases_changes_no_diagnostic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ui");
    let mut formatted_cases = 0;
    let mut refused = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/ui")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "camp"))
        .collect();
    entries.sort();
    for path in entries {
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue; // the case that is not UTF-8
        };
        let check_here = |t: &str| -> Vec<(String, String)> {
            check_with_sources(t.as_bytes(), &SourceContext::all(&dir))
                .diagnostics
                .into_iter()
                .map(|d| (d.code.to_string(), d.message))
                .collect()
        };
        match format(&text) {
            Ok(formatted) => {
                formatted_cases += 1;
                assert_eq!(
                    check_here(&formatted),
                    check_here(&text),
                    "{}",
                    path.display()
                );
                assert_eq!(comments(&formatted), comments(&text), "{}", path.display());
                assert_eq!(fmt(&formatted), formatted, "{}", path.display());
            }
            Err(FormatError::Syntax(d)) => {
                refused += 1;
                assert!(d.code.starts_with("camp::syntax::"), "{}", path.display());
            }
            Err(e) => panic!("{}: {e}", path.display()),
        }
    }
    assert!(
        formatted_cases > 60 && refused >= 5,
        "{formatted_cases} formatted, {refused} refused"
    );
}

#[test]
fn the_language_examples_format_without_changing_their_diagnostics() {
    let doc = read("docs/language.md");
    let mut rest = doc.as_str();
    let mut examples = 0;
    while let Some(start) = rest.find("```camp\n") {
        let body = &rest[start + 8..];
        let end = body.find("```").expect("closed code block");
        let example = &body[..end];
        let formatted = fmt(example);
        assert_eq!(codes(&formatted), codes(example), "{example}");
        assert_eq!(comments(&formatted), comments(example));
        assert_eq!(fmt(&formatted), formatted);
        examples += 1;
        rest = &body[end + 3..];
    }
    assert!(examples >= 8);
}

fn fluxcamp(args: &[&str], stdin: &str) -> (i32, String, String) {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fluxcamp runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("stdin written");
    let out = child.wait_with_output().expect("fluxcamp ends");
    (
        out.status.code().expect("exit code"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn fmt_rewrites_in_place_and_check_shows_a_diff() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let messy = dir.path().join("messy.camp");
    let clean = dir.path().join("clean.camp");
    std::fs::write(&messy, "instrument   {\nsample_rate 10 Hz\n\n\n}\n").expect("written");
    std::fs::write(&clean, "instrument {\n    sample_rate 10 Hz\n}\n").expect("written");
    let (m, c) = (
        messy.to_str().expect("utf-8"),
        clean.to_str().expect("utf-8"),
    );

    let (status, out, _) = fluxcamp(&["fmt", "--check", m, c], "");
    assert_eq!(status, 1);
    assert!(
        out.contains(
            "-instrument   {\n-sample_rate 10 Hz\n-\n-\n+instrument {\n+    sample_rate 10 Hz\n }"
        ),
        "{out}"
    );
    assert!(
        !out.contains("clean.camp"),
        "an unchanged file shows no diff: {out}"
    );
    assert_eq!(
        std::fs::read_to_string(&messy).expect("readable"),
        "instrument   {\nsample_rate 10 Hz\n\n\n}\n",
        "--check writes nothing"
    );

    assert_eq!(fluxcamp(&["fmt", m, c], "").0, 0);
    assert_eq!(
        std::fs::read_to_string(&messy).expect("readable"),
        "instrument {\n    sample_rate 10 Hz\n}\n"
    );
    assert_eq!(
        fluxcamp(&["fmt", "--check", m, c], ""),
        (0, String::new(), String::new())
    );
}

#[test]
fn fmt_reads_standard_input_and_writes_standard_output() {
    let (status, out, err) = fluxcamp(&["fmt", "-"], "day 2014-01-10{\nposition 1  }\n");
    assert_eq!((status, err.as_str()), (0, ""));
    assert_eq!(out, "day 2014-01-10 {\n    position 1 }\n");
}

#[test]
fn a_file_with_a_syntax_error_is_left_alone_with_the_error_shown() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let broken = dir.path().join("broken.camp");
    std::fs::write(&broken, "day 2014-01-10 {\n  position 1\n").expect("written");
    let (status, out, err) = fluxcamp(&["fmt", broken.to_str().expect("utf-8")], "");
    assert_eq!(status, 1);
    assert_eq!(out, "");
    assert!(
        err.contains("camp::syntax::unclosed_block") && err.contains("left as it is"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&broken).expect("readable"),
        "day 2014-01-10 {\n  position 1\n"
    );

    let (status, _, err) = fluxcamp(&["fmt", "no/such/file.camp"], "");
    assert_eq!(status, 2, "{err}");
    assert!(err.contains("cannot read"), "{err}");
}
