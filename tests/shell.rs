//! `fluxcamp completions` and `fluxcamp man`: generated from the arguments the binary parses,
//! so every command and option is in them.

use std::process::Command;

fn fluxcamp(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("fluxcamp runs");
    (
        out.status.code().expect("exit code"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const COMMANDS: [&str; 12] = [
    "apply",
    "diff",
    "check",
    "plan",
    "run",
    "simulate",
    "explain",
    "fmt",
    "lsp",
    "completions",
    "man",
    "analyse",
];

#[test]
fn completion_scripts_name_every_command_and_option() {
    for (shell, opening) in [
        ("bash", "_fluxcamp() {"),
        ("zsh", "#compdef fluxcamp"),
        ("fish", "complete -c fluxcamp"),
        ("elvish", "edit:completion:arg-completer[fluxcamp]"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let (status, script, err) = fluxcamp(&["completions", shell]);
        assert_eq!((status, err.as_str()), (0, ""), "{shell}");
        assert!(
            script.contains(opening),
            "{shell}: {}",
            &script[..200.min(script.len())]
        );
        for command in COMMANDS {
            assert!(script.contains(command), "{shell} lacks {command}");
        }
        for option in ["deny", "check", "format", "jobs"] {
            let written = if shell == "fish" {
                format!("-l {option}")
            } else {
                format!("--{option}")
            };
            assert!(script.contains(&written), "{shell} lacks {written}");
        }
    }
    let (status, _, err) = fluxcamp(&["completions", "tcsh"]);
    assert_eq!(status, 2, "{err}");
    assert!(err.contains("possible values"), "{err}");
}

#[test]
fn the_man_pages_cover_every_command() {
    let (status, page, err) = fluxcamp(&["man"]);
    assert_eq!((status, err.as_str()), (0, ""));
    assert!(page.contains(".TH fluxcamp 1"), "{page}");
    assert!(page.contains(".SH SUBCOMMANDS"));
    for command in COMMANDS {
        assert!(
            page.contains(&format!("fluxcamp\\-{command}(1)")),
            "{command}"
        );
        let (status, sub, err) = fluxcamp(&["man", command]);
        assert_eq!((status, err.as_str()), (0, ""), "{command}");
        assert!(
            sub.contains(&format!(".TH fluxcamp\\-{command} 1"))
                || sub.contains(&format!(".TH fluxcamp-{command} 1")),
            "{sub}"
        );
        assert!(
            sub.contains(&format!("\\fBfluxcamp {command}\\fR")),
            "{command}: {sub}"
        );
    }
    let (_, check, _) = fluxcamp(&["man", "check"]);
    assert!(
        check.contains("\\-\\-deny") && check.contains("warnings: Warnings fail the check"),
        "{check}"
    );

    let (status, out, err) = fluxcamp(&["man", "chek"]);
    assert_eq!((status, out.as_str()), (2, ""));
    assert!(
        err.contains("`chek` is not a command") && err.contains("check, plan"),
        "{err}"
    );
}
