//! A calibration issued again under its version: `run` into a folder whose calibration.toml
//! issued the same calibration and version with other numbers warns that a new issue needs a
//! higher version (and that a lower version than the one replaced would never be loaded); the
//! same numbers again, or a higher version, are no warning. On TERN with a declared calibration.

mod common;

use std::path::Path;
use std::process::Command;

/// TERN with `calibration "TERN-MAG-CAL" version N` declared, in `dir`.
fn tern_issuing(dir: &Path, version: u32) -> std::path::PathBuf {
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let at = "    source twin 'tern_fgm.twin.toml'";
    assert!(text.contains(at), "TERN names its twin");
    let issued = text.replacen(
        at,
        &format!("{at}\n    calibration \"TERN-MAG-CAL\" version {version} valid_from 2026-03-05"),
        1,
    );
    let campaign = dir.join(format!("tern_v{version}.camp"));
    std::fs::write(&campaign, issued).unwrap();
    std::fs::copy(
        "campaigns/tern_fgm.twin.toml",
        dir.join("tern_fgm.twin.toml"),
    )
    .unwrap();
    campaign
}

/// `fluxcamp run CAMPAIGN --out OUT --seed SEED`, which must exit 0; its standard error.
fn run(campaign: &Path, out: &Path, seed: u64) -> String {
    let ran = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .env("SOURCE_DATE_EPOCH", common::GENERATED_SECONDS.to_string())
        .arg("run")
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .args(["--seed", &seed.to_string()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&ran.stderr).into_owned();
    assert!(ran.status.success(), "{stderr}");
    stderr
}

#[test]
fn other_numbers_under_the_same_version_are_warned_of_and_a_higher_version_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let (v1, v2) = (tern_issuing(dir.path(), 1), tern_issuing(dir.path(), 2));
    let out = dir.path().join("out");
    let warned = |stderr: &str| stderr.contains("calibration.toml replaces the earlier one here");
    assert!(!warned(&run(&v1, &out, 2014)), "a first issue");
    // The same numbers again: the same issue, written again.
    assert!(!warned(&run(&v1, &out, 2014)));
    // Other data (another seed of the twin) under version 1 again.
    let stderr = run(&v1, &out, 7);
    assert!(warned(&stderr), "{stderr}");
    assert!(
        stderr.contains("version 2"),
        "it says what to declare: {stderr}"
    );
    // A higher version is a new issue.
    assert!(!warned(&run(&v2, &out, 2014)));
    // Back to version 1 after version 2: ground software would keep loading version 2.
    let stderr = run(&v1, &out, 2014);
    assert!(
        warned(&stderr) && stderr.contains("lower than the version 2"),
        "{stderr}"
    );
}
