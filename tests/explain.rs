//! `fluxcamp explain CODE`: every code of the table in `docs/language.md` is explained with an
//! example that `check` gives it for, and an unknown code exits 2 with the nearest known one.

use fluxcamp::check::codes::{RAISED_BY_PREDICTION, registry};
use fluxcamp::cli::explain::{ExplainArgs, run_to};

fn explain(code: &str) -> (u8, String, String) {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let status = run_to(
        &ExplainArgs {
            code: code.to_string(),
        },
        &mut out,
        &mut err,
    );
    (
        status,
        String::from_utf8(out).unwrap(),
        String::from_utf8(err).unwrap(),
    )
}

#[test]
fn every_code_is_explained_with_an_example_that_gets_it() {
    let mut without_check = Vec::new();
    for (code, info) in registry() {
        let (status, out, err) = explain(code);
        assert_eq!(status, 0, "{code}: {err}");
        assert!(out.starts_with(code.as_str()), "{code}: {out}");
        assert!(out.contains(&info.meaning), "{code}");
        // The prediction's own codes need a noise model, which no ui case has: they point to
        // the command that raises them and the campaigns that show them.
        if RAISED_BY_PREDICTION.contains(&code.as_str()) {
            assert!(out.contains("plan CAMPAIGN --predict"), "{code}:\n{out}");
            assert!(out.contains("docs/prediction.md"), "{code}:\n{out}");
            assert!(
                out.contains(&format!("allow({})", &code["camp::".len()..])),
                "{code}"
            );
            continue;
        }
        assert!(
            out.contains("Example (tests/ui/"),
            "{code} has no example:\n{out}"
        );
        if out.contains("What `fluxcamp check` says of it") {
            // The example's own diagnostic, with its fix.
            assert!(out.contains(&format!("\n{code}\n")), "{code}:\n{out}");
            assert!(out.contains("help:"), "{code}:\n{out}");
        } else {
            without_check.push(code.clone());
        }
    }
    // Only the codes about the sources a campaign names need those sources next to it.
    assert!(
        without_check
            .iter()
            .all(|c| c.starts_with("camp::source::")),
        "{without_check:?}"
    );
}

#[test]
fn a_code_may_be_written_without_camp_and_warnings_say_how_to_allow_them() {
    let (status, out, _) = explain("phase::unchanged");
    assert_eq!(status, 0);
    assert!(out.contains("# camp: allow(phase::unchanged) why"), "{out}");
    let (_, out, _) = explain("camp::position::axis_reused");
    assert!(!out.contains("allow("), "errors cannot be allowed:\n{out}");
}

#[test]
fn an_unknown_code_exits_2_with_the_nearest_known_one() {
    let (status, out, err) = explain("phase::unchangd");
    assert_eq!(status, 2);
    assert!(out.is_empty());
    assert!(
        err.contains("did you mean `camp::phase::unchanged`?"),
        "{err}"
    );
}
