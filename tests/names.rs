//! Names: steps named in any script and against the file system, and the names of measurement
//! files, which say when each was recorded.

mod common;

mod step_names {
    //! Names beyond ASCII and names against the file system: a campaign whose steps are named in
    //! another script runs and writes its files under those names, no output file of a step is
    //! longer than the bound `check` holds step names to, and a step with neither a section nor a
    //! thermal fit to show it still has its section in the report, under its name.

    use super::common;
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
}

mod file_naming {
    //! Any file naming: a data table says how its names carry date and time (or each row gives its
    //! start), and every check and every part of a run that reads a recording's start holds under
    //! it: the twin places every file, the time order, the wrong-day check and the temperature
    //! profile are the same as under the facility's names.

    use super::common;
    use fluxcamp::check::check_str;

    /// TERN's campaign with its files renamed by `rename` (from the facility's `YY-MM-DD\hh-mm-ss`
    /// form) and `header` added to its `campaign` block, written beside its twin.
    fn tern_renamed(
        dir: &std::path::Path,
        header: &str,
        rename: impl Fn(&str, &str) -> String,
    ) -> std::path::PathBuf {
        tern_text_renamed(
            dir,
            std::fs::read_to_string("campaigns/tern_2026.camp").unwrap(),
            header,
            rename,
        )
    }

    /// [`tern_renamed`] of the campaign `text`.
    fn tern_text_renamed(
        dir: &std::path::Path,
        mut text: String,
        header: &str,
        rename: impl Fn(&str, &str) -> String,
    ) -> std::path::PathBuf {
        let twin = "tern_fgm.twin.toml";
        std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
        // Every facility name `'26-03-0D\hh-mm-ss.CCR'` in the file, rows and steps alike.
        let mut out = String::new();
        while let Some(start) = text.find("'26-03-0") {
            let end = start + "'26-03-02\\09-10-00.CCR'".len();
            let name = &text[start + 1..end - 1];
            let (date, time) = name.split_once('\\').unwrap();
            out.push_str(&text[..start]);
            out.push_str(&rename(date, time.trim_end_matches(".CCR")));
            text = text[end..].to_owned();
        }
        out.push_str(&text);
        let opening = out.find("\ncampaign \"").unwrap();
        let brace = opening + out[opening..].find("{\n").unwrap() + 2;
        let campaign = format!("{}    {header}\n{}", &out[..brace], &out[brace..]);
        let file = dir.join("tern.camp");
        std::fs::write(&file, campaign).unwrap();
        file
    }

    /// The files a run writes, by name.
    fn written(out: &std::path::Path) -> Vec<String> {
        let mut names = Vec::new();
        for folder in ["", "figures", "parameters"] {
            for entry in std::fs::read_dir(out.join(folder)).unwrap() {
                let entry = entry.unwrap();
                if entry.file_type().unwrap().is_file() {
                    names.push(format!("{folder}/{}", entry.file_name().to_string_lossy()));
                }
            }
        }
        names.sort();
        names
    }

    /// The renamed run agrees with TERN's own step by step: σ of every linear step within five
    /// times the 1σ of a difference of two runs (√2 × statistical ⊕ reproducibility; the twin draws
    /// a file's noise and run-to-run deviation from its name, so the names change the draw, and
    /// nothing else).
    fn agrees_with_tern(renamed: &serde_json::Value, tern: &serde_json::Value) {
        for kind in ["linear", "offset", "frequency", "thermal"] {
            let ids = |r: &serde_json::Value| -> Vec<String> {
                r[kind]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|s| s["id"].as_str().unwrap().to_owned())
                    .collect()
            };
            assert_eq!(ids(renamed), ids(tern), "{kind} steps");
        }
        assert_eq!(renamed["failures"], serde_json::json!([]));
        for (a, b) in renamed["linear"]
            .as_array()
            .unwrap()
            .iter()
            .zip(tern["linear"].as_array().unwrap())
        {
            for axis in 0..3 {
                let value = |r: &serde_json::Value| r["sigma"][axis].as_f64().unwrap();
                let stat = b["statistical"]["sigma_std"][axis].as_f64().unwrap();
                let repro = b["reproducibility"]["sigma_std"][axis].as_f64().unwrap();
                let bound = 5.0 * std::f64::consts::SQRT_2 * stat.hypot(repro);
                let difference = (value(a) - value(b)).abs();
                assert!(
                    difference < bound,
                    "{} σ[{axis}]: {} against {} ({difference:e} > {bound:e})",
                    b["id"],
                    value(a),
                    value(b)
                );
            }
        }
    }

    /// Files named `tern_YYYYMMDD_hhmmss.csv` under a campaign-wide `file_names`: before, `check`
    /// passed them, then the twin skipped every file and the run failed every step; now the run
    /// writes every file TERN's does (the temperature profile among them).
    #[test]
    fn a_campaign_wide_naming_runs_like_the_facility_names() {
        let dir = tempfile::tempdir().unwrap();
        let file = tern_renamed(
            dir.path(),
            "file_names 'tern_YYYYMMDD_hhmmss.csv'",
            |d, t| format!("'tern_20{}_{}.csv'", d.replace('-', ""), t.replace('-', "")),
        );
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.contains("'tern_20260302_091000.csv'"));
        assert_eq!(common::check_errors(&text), Vec::<String>::new());
        let tern_out = dir.path().join("tern_out");
        let tern = common::run_ok(std::path::Path::new("campaigns/tern_2026.camp"), &tern_out);
        let out = dir.path().join("out");
        let renamed = common::run_ok(&file, &out);
        agrees_with_tern(&renamed, &tern);
        assert_eq!(written(&out), written(&tern_out));
    }

    /// Names that carry no time at all, each row giving its start with `at`: the same run.
    #[test]
    fn rows_may_give_their_start() {
        let dir = tempfile::tempdir().unwrap();
        // Each row of a data table (`'26-03-02\09-10-00.CCR'  LIN45K.MAG`) gains `at 09:10:00`.
        let text: String = std::fs::read_to_string("campaigns/tern_2026.camp")
            .unwrap()
            .lines()
            .map(|line| match line.trim_start().strip_prefix("'26-03-0") {
                Some(rest) => format!("{line} at {}\n", rest[2..10].replace('-', ":")),
                None => format!("{line}\n"),
            })
            .collect();
        let file = tern_text_renamed(dir.path(), text, "", |d, t| {
            format!("'run_{}{}.dat'", &d[6..], t.replace('-', ""))
        });
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            text.contains("'run_02091000.dat'  LIN45K.MAG at 09:10:00"),
            "{text}"
        );
        assert_eq!(common::check_errors(&text), Vec::<String>::new());
        let out = dir.path().join("out");
        let renamed = common::run_ok(&file, &out);
        let tern_out = dir.path().join("tern_out");
        let tern = common::run_ok(std::path::Path::new("campaigns/tern_2026.camp"), &tern_out);
        agrees_with_tern(&renamed, &tern);
        assert_eq!(written(&out), written(&tern_out));
    }

    /// Names that follow no naming and give no start are an error of `check` (before, they passed
    /// and the run failed every step that reads them); the help says both ways to fix it.
    #[test]
    fn a_name_without_a_start_is_an_error() {
        let text = "campaign \"c\" { source twin 't.twin.toml' }\nprogram NULL.MAG zero_field { dwell 10 s }\nday 2026-03-02 {\n    data {\n        'run_1.dat' NULL.MAG\n    }\n}\n";
        let checked = check_str(text);
        let d = checked
            .diagnostics
            .iter()
            .find(|d| d.code == "camp::data::no_time")
            .expect("no_time");
        let help = d.help.as_deref().unwrap_or_default();
        assert!(
            help.contains("at 09:10:00") && help.contains("data names"),
            "{help}"
        );
        // Either way of saying it clears the error.
        let with_at = text.replace("NULL.MAG\n    }", "NULL.MAG at 08:05\n    }");
        assert!(
            !common::check_errors(&with_at)
                .iter()
                .any(|e| e.contains("no_time"))
        );
        let with_names = text.replace("data {", "data names 'run_*.dat' {");
        // `run_*.dat` carries no time of day: the pattern itself is refused.
        assert!(
            common::check_errors(&with_names)
                .iter()
                .any(|e| e.starts_with("camp::data::bad_naming")),
            "{:?}",
            common::check_errors(&with_names)
        );
        let with_names = text
            .replace("data {", "data names 'run_*_hhmm.dat' {")
            .replace("'run_1.dat'", "'run_1_0805.dat'");
        assert_eq!(common::check_errors(&with_names), Vec::<String>::new());
    }

    /// A two-digit year is read in the century of the day it is listed under: `99-04-12` under
    /// `day 1999-04-12` is that day (before, it was read as 2099 and called a wrong day), and a
    /// name dated to another day under a four-digit naming is still caught.
    #[test]
    fn two_digit_years_and_wrong_days() {
        let text = "campaign \"c\" { source twin 't.twin.toml' }\nprogram NULL.MAG zero_field { dwell 10 s }\nday 1999-04-12 {\n    data {\n        '99-04-12\\08-00-00.CCR' NULL.MAG\n    }\n}\n";
        assert_eq!(common::check_errors(text), Vec::<String>::new());
        let other = text
            .replace("data {", "data names 'YYYYMMDDhhmm.dat' {")
            .replace("'99-04-12\\08-00-00.CCR'", "'199904130800.dat'");
        let e = common::check_errors(&other);
        assert!(
            e.iter()
                .any(|e| e.starts_with("camp::data::wrong_day") && e.contains("1999-04-13")),
            "{e:?}"
        );
    }

    /// Rows out of time order are caught under any naming, as under the facility's.
    #[test]
    fn time_order_holds_under_any_naming() {
        let text = "campaign \"c\" { source twin 't.twin.toml'; file_names 'r_hhmmss.dat' }\nprogram NULL.MAG zero_field { dwell 10 s }\nday 2026-03-02 {\n    data {\n        'r_090000.dat' NULL.MAG\n        'r_080000.dat' NULL.MAG\n    }\n}\n";
        let e = common::check_errors(text);
        assert!(
            e.iter().any(|e| e.starts_with("camp::data::out_of_order")),
            "{e:?}"
        );
    }
}
