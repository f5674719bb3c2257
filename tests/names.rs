//! Names beyond ASCII and names against the file system: a campaign whose steps are named in
//! another script runs and writes its files under those names, no output file of a step is
//! longer than the bound `check` holds step names to, and a step with neither a section nor a
//! thermal fit to show it still has its section in the report, under its name.

mod common;

use fluxcamp::plan::{FILE_NAME_MAX_BYTES, LONGEST_STEP_FILE_SUFFIX};

/// TERN's campaign with a linear and a thermal step renamed in letters beyond ASCII runs with
/// exit 0, writes `parameters/<name>.toml` and figures under the names, and every file a step
/// writes adds at most `LONGEST_STEP_FILE_SUFFIX` to its name (so `check`'s bound on a step
/// name's length holds for every file the run writes).
#[test]
fn steps_named_in_any_script_run_and_their_files_fit_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.path().join(twin)).unwrap();
    let campaign = std::fs::read_to_string("campaigns/tern_2026.camp")
        .unwrap()
        .replace("lin_m20", "größe_m20")
        .replace("th_lin", "wärme_θ")
        + "linear zweiter_blick { file '26-03-03\\08-40-00.CCR' }\n";
    let file = dir.path().join("tern.camp");
    std::fs::write(&file, campaign).unwrap();
    let out = dir.path().join("out");
    let results = common::run_ok(&file, &out);
    for written in ["parameters/größe_m20.toml", "parameters/wärme_θ.toml"] {
        assert!(out.join(written).is_file(), "{written}");
    }
    let ids: Vec<String> = ["linear", "offset", "frequency", "thermal"]
        .iter()
        .flat_map(|kind| results[kind].as_array().cloned().unwrap_or_default())
        .filter_map(|r| r["id"].as_str().map(str::to_owned))
        .collect();
    assert!(
        ids.contains(&"größe_m20".to_owned()) && ids.contains(&"wärme_θ".to_owned()),
        "{ids:?}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("größe_m20") || report.contains("wärme_θ"));
    // The step no section and no thermal fit shows gets a section titled by its name, with
    // its figures.
    let heading = report
        .lines()
        .find(|l| l.starts_with("###") && l.contains(" zweiter_blick"));
    assert!(heading.is_some(), "no section for `zweiter_blick`");
    assert!(
        out.join("figures/zweiter_blick-measured-data.svg")
            .is_file()
    );
    let mut files_of_steps = 0;
    for folder in ["figures", "parameters"] {
        for entry in std::fs::read_dir(out.join(folder)).unwrap() {
            let name = entry.unwrap().file_name().into_string().unwrap();
            // The longest id a file name starts with is the step it belongs to.
            let Some(id) = ids
                .iter()
                .filter(|id| name.starts_with(id.as_str()))
                .max_by_key(|id| id.len())
            else {
                continue;
            };
            files_of_steps += 1;
            assert!(
                name.len() - id.len() <= LONGEST_STEP_FILE_SUFFIX.len(),
                "{name} adds more than {LONGEST_STEP_FILE_SUFFIX:?} to `{id}`"
            );
            assert!(name.len() <= FILE_NAME_MAX_BYTES);
        }
    }
    assert!(files_of_steps > 20, "{files_of_steps} files of steps");
}
