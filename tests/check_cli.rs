//! `fluxcamp check` as a user runs it: exit codes, human and JSON output.

use fluxcamp::cli::check::{CheckArgs, Deny, Format, run_to};
use std::path::PathBuf;

fn root(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn run(files: &[PathBuf], format: Format) -> (u8, String, String) {
    run_with(files, format, None, false)
}

fn run_with(
    files: &[PathBuf],
    format: Format,
    deny: Option<Deny>,
    quiet: bool,
) -> (u8, String, String) {
    let args = CheckArgs {
        files: files.to_vec(),
        format,
        width: 80,
        deny,
        quiet,
    };
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let status = run_to(&args, false, &mut out, &mut err);
    (
        status,
        String::from_utf8(out).expect("utf-8"),
        String::from_utf8(err).expect("utf-8"),
    )
}

#[test]
fn the_mascot_campaign_passes_with_what_it_allows() {
    let (status, out, err) = run(&[root("campaigns/mascot_2014.camp")], Format::Human);
    assert_eq!(status, 0, "{err}");
    assert!(out.is_empty());
    // Its accepted warnings are allowed in the file, with reasons: only the summary is left.
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.ends_with("ok: 0 errors, 0 warnings, 0 notes\n"),
        "{err}"
    );
}

#[test]
fn an_error_in_any_file_exits_1() {
    let files = [
        root("campaigns/mascot_2014.camp"),
        root("tests/ui/position_axis_reused.camp"),
    ];
    let (status, _, err) = run(&files, Format::Human);
    assert_eq!(status, 1);
    assert!(
        err.contains("position_axis_reused.camp: failed: 1 error, 0 warnings, 0 notes"),
        "{err}"
    );
}

#[test]
fn an_unreadable_file_exits_2() {
    let (status, _, err) = run(&[root("campaigns/does_not_exist.camp")], Format::Human);
    assert_eq!(status, 2);
    assert!(err.starts_with("error: cannot read"), "{err}");
}

#[test]
fn json_gives_one_object_per_diagnostic_with_position_and_labels() {
    let file = root("tests/ui/step_wrong_program.camp");
    let (status, out, err) = run(std::slice::from_ref(&file), Format::Json);
    assert_eq!(status, 1);
    assert!(err.is_empty(), "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("json line"))
        .collect();
    // The diagnostic, then the summary.
    assert_eq!(lines.len(), 2);
    let summary = &lines[1]["summary"];
    assert_eq!(summary["errors"], 1);
    assert_eq!(summary["ok"], false);
    assert_eq!(summary["files"][0]["file"], file.display().to_string());
    let d = &lines[0];
    assert_eq!(d["code"], "camp::step::wrong_program");
    assert_eq!(d["severity"], "error");
    assert_eq!(d["file"], file.display().to_string());
    assert_eq!(d["line"], 12);
    assert_eq!(d["column"], 10);
    assert_eq!(d["length"], "'14-01-10\\16-35-17.CCR'".len());
    let text = std::fs::read_to_string(&file).expect("read");
    let offset = d["offset"].as_u64().expect("offset") as usize;
    assert!(text[offset..].starts_with("'14-01-10\\16-35-17.CCR'"));
    assert_eq!(d["labels"].as_array().map(Vec::len), Some(2));
    assert_eq!(d["labels"][1]["line"], 8);
    assert!(d["help"].as_str().is_some_and(|h| h.contains("linearity")));
}

#[test]
fn a_file_that_is_not_utf8_gets_a_diagnostic_not_a_crash() {
    let dir = std::env::temp_dir().join(format!("fluxcamp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("latin1.camp");
    std::fs::write(&file, b"campaign \"Universit\xe4t\" { source twin 't' }\n").expect("write");
    let (status, _, err) = run(std::slice::from_ref(&file), Format::Human);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(status, 1);
    assert!(err.contains("camp::syntax::not_utf8"), "{err}");
}

/// The real binary, as a user runs it.
mod process {
    use super::root;
    use std::process::Command;

    fn fluxcamp(args: &[&str]) -> (Option<i32>, String, String) {
        let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .args(args)
            .env("NO_COLOR", "1")
            .output()
            .expect("run fluxcamp");
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    #[test]
    fn check_mascot_exits_0() {
        let camp = root("campaigns/mascot_2014.camp");
        let (code, _, err) = fluxcamp(&["check", camp.to_str().expect("path")]);
        assert_eq!(code, Some(0), "{err}");
        assert!(err.contains("ok: 0 errors, 0 warnings, 0 notes"), "{err}");
    }

    #[test]
    fn check_with_errors_exits_1_and_json_goes_to_stdout() {
        let camp = root("tests/ui/offset_no_flip.camp");
        let (code, out, _) = fluxcamp(&["check", "--format", "json", camp.to_str().expect("path")]);
        assert_eq!(code, Some(1));
        let first: serde_json::Value =
            serde_json::from_str(out.lines().next().expect("a line")).expect("json");
        assert_eq!(first["code"], "camp::offset::no_flip");
    }

    /// The minimal example names its twin relative to itself: copied elsewhere, `check` and
    /// `run` both say so on the `source` line, before anything is computed.
    #[test]
    fn a_campaign_whose_twin_is_not_there_does_not_check() {
        let dir = tempfile::tempdir().expect("temp dir");
        let copy = dir.path().join("minimal.camp");
        std::fs::copy(root("examples/minimal.camp"), &copy).expect("copy");
        let copy = copy.to_str().expect("path");
        let (code, _, err) = fluxcamp(&["check", copy]);
        assert_eq!(code, Some(1), "{err}");
        assert!(err.contains("camp::source::missing"), "{err}");
        assert!(
            err.contains("the twin truth '../campaigns/mascot_m1_fm.twin.toml' does not exist"),
            "{err}"
        );
        assert!(
            err.contains("minimal.camp:7:17"),
            "on the source line: {err}"
        );
        assert!(err.contains("resolves to"), "{err}");
        let out = dir.path().join("out");
        let (code, _, err) = fluxcamp(&["run", copy, "--out", out.to_str().expect("path")]);
        assert_eq!(code, Some(1), "{err}");
        assert!(err.contains("camp::source::missing"), "{err}");
        assert!(!out.exists(), "nothing is written");

        let (code, out, _) = fluxcamp(&["check", "--format", "json", copy]);
        assert_eq!(code, Some(1));
        let first: serde_json::Value =
            serde_json::from_str(out.lines().next().expect("a line")).expect("json");
        assert_eq!(first["code"], "camp::source::missing");
        assert_eq!(
            (first["line"].as_u64(), first["column"].as_u64()),
            (Some(7), Some(17))
        );
    }

    /// A trend order the engine would refuse is refused by `check`, on its span.
    #[test]
    fn an_offset_trend_the_engine_cannot_fit_does_not_check() {
        let camp = root("tests/ui/limit_trend_order.camp");
        let (code, out, _) = fluxcamp(&["check", "--format", "json", camp.to_str().expect("path")]);
        assert_eq!(code, Some(1));
        let first: serde_json::Value =
            serde_json::from_str(out.lines().next().expect("a line")).expect("json");
        assert_eq!(first["code"], "camp::value::out_of_range");
        assert_eq!(first["message"], "an offset trend has order 0 to 3");
        assert_eq!(
            (first["line"].as_u64(), first["column"].as_u64()),
            (Some(13), Some(24))
        );
    }

    #[test]
    fn usage_errors_and_missing_files_exit_2() {
        assert_eq!(fluxcamp(&["check"]).0, Some(2));
        assert_eq!(fluxcamp(&["check", "--format", "xml", "x.camp"]).0, Some(2));
        assert_eq!(fluxcamp(&["check", "no/such/file.camp"]).0, Some(2));
    }
}

#[test]
fn a_clean_file_prints_a_json_summary_too() {
    let file = root("examples/minimal.camp");
    let (status, out, _) = run(std::slice::from_ref(&file), Format::Json);
    assert_eq!(status, 0);
    let last: serde_json::Value =
        serde_json::from_str(out.lines().last().expect("a summary line")).expect("json");
    let summary = &last["summary"];
    assert_eq!(summary["ok"], true);
    assert_eq!(summary["errors"], 0);
    assert_eq!(summary["files"].as_array().map(Vec::len), Some(1));
}

#[test]
fn deny_warnings_fails_on_warnings_and_quiet_shows_only_what_fails() {
    let warned = root("tests/ui/phase_unchanged.camp");
    let noted = root("tests/ui/data_never_analysed.camp");
    // Warnings pass by default and fail when denied.
    assert_eq!(run(std::slice::from_ref(&warned), Format::Human).0, 0);
    let (status, _, err) = run_with(
        std::slice::from_ref(&warned),
        Format::Human,
        Some(Deny::Warnings),
        false,
    );
    assert_eq!(status, 1, "{err}");
    assert!(
        err.contains("failed (denied): 0 errors, 2 warnings"),
        "{err}"
    );
    // A note passes `--deny warnings` and fails `--deny notes`.
    let notes = std::slice::from_ref(&noted);
    assert_eq!(
        run_with(notes, Format::Human, Some(Deny::Warnings), false).0,
        0
    );
    assert_eq!(
        run_with(notes, Format::Human, Some(Deny::Notes), false).0,
        1
    );
    // Quiet: the note is not shown unless it fails; the summary counts it either way.
    let (status, _, err) = run_with(notes, Format::Human, None, true);
    assert_eq!(status, 0);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("1 note"), "{err}");
    let (_, out, _) = run_with(notes, Format::Json, Some(Deny::Notes), true);
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert_eq!(lines[0]["code"], "camp::data::never_analysed");
    assert_eq!(lines[1]["summary"]["ok"], false);
    // MASCOT allows what it accepts on purpose: it passes even with notes denied.
    let mascot = root("campaigns/mascot_2014.camp");
    let (status, _, err) = run_with(
        std::slice::from_ref(&mascot),
        Format::Human,
        Some(Deny::Notes),
        false,
    );
    assert_eq!(status, 0, "{err}");
}

/// The JSON of a diagnostic carries the fixes it is sure of, as spans a script can apply: the
/// misspelt declaration's fix, applied at its offset, gives a campaign with no error.
#[test]
fn json_diagnostics_carry_their_fixes_and_applying_them_mends_the_file() {
    let file = root("tests/ui/syntax_misspelt_declaration.camp");
    let (status, out, _) = run(std::slice::from_ref(&file), Format::Json);
    assert_eq!(status, 1);
    let diagnostics: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .filter(|v: &serde_json::Value| v.get("code").is_some())
        .collect();
    let fixes: Vec<&serde_json::Value> = diagnostics
        .iter()
        .flat_map(|d| d["fixes"].as_array().expect("every diagnostic has `fixes`"))
        .collect();
    assert_eq!(fixes.len(), 1, "{diagnostics:?}");
    let fix = fixes[0];
    assert_eq!(fix["replacement"], "position");
    assert_eq!(
        (fix["line"].as_u64(), fix["column"].as_u64()),
        (Some(4), Some(1))
    );
    let mut text = std::fs::read_to_string(&file).unwrap();
    let offset = fix["offset"].as_u64().unwrap() as usize;
    let length = fix["length"].as_u64().unwrap() as usize;
    assert_eq!(&text[offset..offset + length], "positon");
    text.replace_range(offset..offset + length, "position");
    let dir = tempfile::tempdir().unwrap();
    let mended = dir.path().join("mended.camp");
    std::fs::write(&mended, text).unwrap();
    std::fs::copy(root("tests/ui/t.twin.toml"), dir.path().join("t.twin.toml")).unwrap();
    let (_, out, _) = run(&[mended], Format::Json);
    let errors: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("\"severity\":\"error\""))
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
}
