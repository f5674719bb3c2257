//! Conventions every command keeps: the exit status and environment at the end of every
//! `--help` and man page, and `--color` before or after the command.

use std::path::Path;
use std::process::{Command, Output};

fn fluxcamp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .env_remove("NO_COLOR")
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_help_and_man_page_ends_with_the_exit_status_and_the_environment() {
    let commands: &[&[&str]] = &[
        &[],
        &["check"],
        &["plan"],
        &["run"],
        &["simulate"],
        &["apply"],
        &["diff"],
        &["explain"],
        &["fmt"],
        &["lsp"],
        &["completions"],
        &["man"],
        &["analyse"],
        &["analyse", "linear"],
    ];
    for command in commands {
        let mut args = command.to_vec();
        args.push("--help");
        let help = fluxcamp(&args);
        assert_eq!(help.status.code(), Some(0), "{args:?}: {}", stderr(&help));
        let text = stdout(&help);
        for expected in ["Exit status:", "  3  `run`: some steps failed", "NO_COLOR"] {
            assert!(
                text.contains(expected),
                "{args:?} --help lacks {expected:?}:\n{text}"
            );
        }
    }
    for page in [&["man"][..], &["man", "run"]] {
        let man = fluxcamp(page);
        assert_eq!(man.status.code(), Some(0), "{}", stderr(&man));
        let roff = stdout(&man);
        assert!(roff.contains("Exit status:"), "{page:?}");
        assert!(roff.contains("NO_COLOR"), "{page:?}");
    }
}

/// A campaign with an error: `--color always` colours the diagnostic even into a pipe,
/// `never` and the default (a pipe is no terminal) do not, and `NO_COLOR` leaves an explicit
/// `always` alone.
#[test]
fn color_is_chosen_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let camp = dir.path().join("bad.camp");
    std::fs::write(
        &camp,
        "campaign \"x\" { source twin 't.twin.toml' }\nprogram P.MAG zero_field { dwell 30 Hz }\n",
    )
    .unwrap();
    let camp = camp.to_str().unwrap();
    let escape = "\u{1b}[";
    for (args, coloured) in [
        (vec!["--color", "always", "check", camp], true),
        (vec!["check", camp, "--color", "always"], true),
        (vec!["check", camp, "--color", "never"], false),
        (vec!["check", camp], false),
    ] {
        let out = fluxcamp(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        assert_eq!(
            stderr(&out).contains(escape),
            coloured,
            "{args:?}:\n{}",
            stderr(&out)
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["check", camp, "--color", "always"])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert!(stderr(&out).contains(escape));
    let bad = fluxcamp(&["check", camp, "--color", "sometimes"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("possible values"), "{}", stderr(&bad));
}

fn with_stdin(args: &[&str], input: &[u8]) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

/// `-` is standard input for a campaign (`check -`, `plan -`), its sources named from the
/// current folder, for the measurement file of `apply` and `analyse` and for one side of
/// `diff`, and standard output for `apply --out -`, which writes the same bytes a file would
/// get; what comes from standard input gives the same numbers and sha256 as the file.
#[test]
fn a_dash_is_standard_input_or_output() {
    let campaign = std::fs::read("tests/ui/syntax_misspelt_declaration.camp").unwrap();
    let checked = with_stdin(&["check", "-"], &campaign);
    assert_eq!(checked.status.code(), Some(1), "{}", stderr(&checked));
    assert!(stderr(&checked).contains("<stdin>"), "{}", stderr(&checked));
    assert!(stderr(&checked).contains("did you mean `position`?"));

    let tern = std::fs::read("campaigns/tern_2026.camp").unwrap();
    let planned = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .current_dir("campaigns")
        .args(["plan", "tern_2026.camp", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(planned.status.code(), Some(0), "{}", stderr(&planned));
    let mut from_stdin = Command::new(env!("CARGO_BIN_EXE_fluxcamp"));
    from_stdin
        .current_dir("campaigns")
        .args(["plan", "-", "--format", "json"]);
    let piped = {
        use std::io::Write;
        let mut child = from_stdin
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(&tern).unwrap();
        child.wait_with_output().unwrap()
    };
    assert_eq!(piped.status.code(), Some(0), "{}", stderr(&piped));
    assert_eq!(stdout(&piped), stdout(&planned));

    // apply --out -: a TERN run's step file on its own simulated data.
    let dir = tempfile::tempdir().unwrap();
    let (out, data) = (dir.path().join("out"), dir.path().join("data"));
    for args in [
        vec![
            "run",
            "campaigns/tern_2026.camp",
            "--out",
            out.to_str().unwrap(),
        ],
        vec![
            "simulate",
            "campaigns/tern_2026.camp",
            "--only-analysed",
            "--out",
            data.to_str().unwrap(),
        ],
    ] {
        let o = fluxcamp(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    }
    let calibration = out.join("calibration.toml");
    let input = data.join("26-03-02/12-10-00.CCR.csv");
    let file = dir.path().join("file.csv");
    let to_file = fluxcamp(&[
        "apply",
        calibration.to_str().unwrap(),
        input.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(to_file.status.code(), Some(0), "{}", stderr(&to_file));
    let to_stdout = fluxcamp(&[
        "apply",
        calibration.to_str().unwrap(),
        input.to_str().unwrap(),
        "--out",
        "-",
    ]);
    assert_eq!(to_stdout.status.code(), Some(0), "{}", stderr(&to_stdout));
    assert!(stderr(&to_stdout).contains("wrote standard output"));
    assert_eq!(to_stdout.stdout, std::fs::read(&file).unwrap());
    assert!(!Path::new("-").exists(), "no file named `-`");

    // apply FILE `-`: the same CSV, the input named <stdin> with the file's sha256.
    let measurement = std::fs::read(&input).unwrap();
    let piped = with_stdin(
        &["apply", calibration.to_str().unwrap(), "-", "--out", "-"],
        &measurement,
    );
    assert_eq!(piped.status.code(), Some(0), "{}", stderr(&piped));
    let from_file = String::from_utf8(std::fs::read(&file).unwrap()).unwrap();
    assert_eq!(
        stdout(&piped),
        from_file.replace(input.to_str().unwrap(), "<stdin>")
    );
    assert!(stdout(&piped).contains("# input: <stdin>, sha256 "));
    let only_calibration = with_stdin(&["apply", "-", "x.csv", "--out", "-"], b"");
    assert_eq!(only_calibration.status.code(), Some(2));
    assert!(stderr(&only_calibration).contains("the calibration cannot be standard input"));

    // analyse: the same result from standard input as from the file.
    for kind in [
        vec!["linear", "--conversion", "0.25"],
        vec![
            "offset", "--pair", "x=1/2", "--pair", "y=1/2", "--pair", "z=3/4",
        ],
    ] {
        let file_args: Vec<&str> = std::iter::once("analyse")
            .chain(kind.iter().copied())
            .chain([input.to_str().unwrap(), "--format", "json"])
            .collect();
        let stdin_args: Vec<&str> = std::iter::once("analyse")
            .chain(kind.iter().copied())
            .chain(["-", "--format", "json"])
            .collect();
        let (a, b) = (fluxcamp(&file_args), with_stdin(&stdin_args, &measurement));
        assert_eq!(a.status.code(), b.status.code(), "{kind:?}: {}", stderr(&b));
        if a.status.success() {
            assert_eq!(
                stdout(&b),
                stdout(&a).replace(input.to_str().unwrap(), "<stdin>")
            );
        } else {
            assert_eq!(
                stderr(&b),
                stderr(&a).replace(input.to_str().unwrap(), "<stdin>")
            );
        }
    }

    // diff with one side `-`: results JSON or calibration TOML, told apart by their content.
    for (side, piped_file) in [
        (out.clone(), out.join("results.json")),
        (calibration.clone(), calibration.clone()),
    ] {
        let o = with_stdin(
            &["diff", side.to_str().unwrap(), "-", "--format", "json"],
            &std::fs::read(&piped_file).unwrap(),
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let changes: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        let same = fluxcamp(&[
            "diff",
            side.to_str().unwrap(),
            side.to_str().unwrap(),
            "--format",
            "json",
        ]);
        assert_eq!(changes["b"], "<stdin>");
        let same: serde_json::Value = serde_json::from_str(&stdout(&same)).unwrap();
        assert_eq!(changes["comparison"], same["comparison"]);
        assert!(
            changes["comparison"]["compared"].as_u64().unwrap() > 10,
            "{changes}"
        );
    }
    let both = with_stdin(&["diff", "-", "-"], b"");
    assert_eq!(both.status.code(), Some(2));
    assert!(stderr(&both).contains("both standard input"));
}
