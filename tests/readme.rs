//! The README is a script that works: every command of its `sh` blocks runs, in the order the
//! README gives them, in a scratch folder holding a fresh copy of the campaigns and examples,
//! and exits 0. `cargo run --release --` is this build's `fluxcamp`; the other cargo commands
//! (the test suite, the benchmarks, the install, the library example) and the kill script are
//! what CI and `cargo test` run themselves, and are named here so that a new kind of command
//! cannot slip by untested.

use std::path::Path;
use std::process::Command;

/// The commands of the README's `sh` blocks, in order: continuation lines joined, comments
/// dropped.
fn commands(readme: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending = String::new();
    for line in readme.lines() {
        if line.starts_with("```") {
            in_block = line == "```sh";
            continue;
        }
        if !in_block {
            continue;
        }
        let code = without_comment(line);
        let code = code.trim_end();
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head);
            continue;
        }
        pending.push_str(code);
        let command = pending.trim().to_owned();
        pending.clear();
        if !command.is_empty() {
            out.push(command);
        }
    }
    out
}

/// `line` without a `#` comment that starts outside quotes after white space (or at the start).
fn without_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (None, '"' | '\'') => quote = Some(c),
            (None, '#') if previous.is_whitespace() => return &line[..i],
            _ => {}
        }
        previous = c;
    }
    line
}

/// Copies the folder `from` into `to`, whole.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn every_readme_command_runs_in_order_on_a_fresh_copy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let commands = commands(&readme);
    assert!(commands.len() >= 15, "{commands:#?}");
    let scratch = tempfile::tempdir().unwrap();
    for folder in ["campaigns", "examples"] {
        copy_tree(&root.join(folder), &scratch.path().join(folder));
    }
    let fluxcamp = env!("CARGO_BIN_EXE_fluxcamp");
    let mut ran = 0;
    for command in &commands {
        let Some(args) = command.strip_prefix("cargo run --release -- ") else {
            // What CI runs itself (.ci/run): the suite, the ignored tests, the benchmarks'
            // own harness, the install, the example `cargo test` builds, the kill script.
            assert!(
                [
                    "cargo test",
                    "cargo bench",
                    "cargo install",
                    "cargo run --release --example",
                    "scripts/kill_run.sh",
                ]
                .iter()
                .any(|known| command.starts_with(known)),
                "a README command this test does not know how to run: {command}"
            );
            continue;
        };
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!("'{fluxcamp}' {args}"))
            .current_dir(scratch.path())
            .env("NO_COLOR", "1")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command `{command}` exited {:?}:\n{}{}",
            out.status.code(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 15, "{ran} commands ran");
}

#[test]
fn comments_and_continuations_are_read_as_a_shell_reads_them() {
    let text = "```sh\n# a comment\ncargo run --release -- a \\\n    b --m \"x#y\"   # why\n```\n\n```camp\nnot a command\n```\n";
    assert_eq!(
        commands(text),
        ["cargo run --release -- a     b --m \"x#y\""]
    );
}
