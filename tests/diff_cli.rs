//! `fluxcamp diff A B`: a run compared with itself has no change; with another seed of the
//! twin, every change lies within its run-to-run 1σ (statistical and reproducibility), so
//! `--threshold 3` passes, while a real change of the instrument beyond the run scatter fails
//! it; a step one run lacks fails any threshold; unreadable input is exit 2.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn fluxcamp(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("fluxcamp runs");
    (
        out.status.code().expect("exit code"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn run(seed: &str, out: &Path) -> String {
    let out = out.to_str().expect("utf-8").to_owned();
    let (status, _, err) = fluxcamp(&[
        "run",
        "campaigns/mascot_2014.camp",
        "--seed",
        seed,
        "--out",
        &out,
    ]);
    assert_eq!(status, 0, "{err}");
    out
}

fn comparison(a: &str, b: &str) -> Value {
    let (status, out, err) = fluxcamp(&["diff", a, b, "--format", "json"]);
    assert_eq!(status, 0, "{err}");
    let value: Value = serde_json::from_str(&out).expect("JSON");
    value["comparison"].clone()
}

#[test]
fn a_run_against_itself_and_against_another_seed() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let one = run("2014", &dir.path().join("one"));
    let again = run("2014", &dir.path().join("again"));
    let other = run("2015", &dir.path().join("other"));

    // The same inputs give the same numbers: nothing changed, even at a threshold of 0 σ.
    let same = comparison(&one, &again);
    assert!(same["compared"].as_u64().expect("a count") > 2000, "{same}");
    assert_eq!(same["changed"], 0);
    assert_eq!(same["same_campaign"], true);
    let (status, out, _) = fluxcamp(&[
        "diff",
        &one,
        &format!("{again}/results.json"),
        "--threshold",
        "0",
    ]);
    assert_eq!(status, 0);
    assert!(
        out.starts_with(&format!(
            "{} quantities compared: 0 changed",
            same["compared"]
        )),
        "{out}"
    );

    // Another seed: every quantity moves, by its run-to-run 1σ: each run's statistical and
    // reproducibility parts, the facility's being the same draw in both. The thermal fits'
    // coefficients move within 4σ (their 1σ is predicted, not fitted: a Gaussian passes 4σ
    // one time in 16 000).
    let seeds = comparison(&one, &other);
    let changes = seeds["changes"].as_array().expect("changes");
    assert!(seeds["changed"].as_u64().expect("a count") > 1000);
    let thermal: Vec<&Value> = changes.iter().filter(|c| c["kind"] == "thermal").collect();
    let with_sigma = |initial: bool| {
        thermal
            .iter()
            .filter(|c| c["change_sigma"].is_number())
            .filter(|c| c["quantity"].as_str().unwrap().starts_with("initial") == initial)
            .count()
    };
    assert_eq!(
        with_sigma(false),
        18 + 6 + 6,
        "every coefficient has its 1σ"
    );
    // The initial rotation (ρ, its angles and determinant) has its first input's 1σ.
    assert_eq!(
        with_sigma(true),
        9 + 3 + 1,
        "the initial rotation has its 1σ"
    );
    for c in &thermal {
        let Some(s) = c["change_sigma"].as_f64() else {
            continue;
        };
        assert!(s.abs() < 4.0, "{c}");
    }
    // A coefficient's unit says its power of temperature.
    let slope = thermal
        .iter()
        .find(|c| c["quantity"] == "sigma.x.c1")
        .expect("the slope of σ_x");
    assert_eq!(slope["unit"], "1/°C");
    // The changes are sorted, the largest in σ first; over 1800 of them, chance alone gives
    // several past 3σ, which --threshold 3 does not call a change: it takes what is as rare
    // over all of them as 3σ of one (4.8σ), and a threshold below the largest fails.
    let first = changes[0]["change_sigma"].as_f64().expect("a 1σ").abs();
    assert!((first - seeds["max_change_sigma"].as_f64().expect("max")).abs() < 1e-9);
    assert!(first < 4.8, "{first}σ between two seeds");
    // Every quantity has a σ but B^or's trend coefficients, the mounting rotation's angles
    // (no Gaussian spread near 0), the amplitudes the analysis excludes and a few diagnostics.
    assert!(
        seeds["with_sigma"].as_u64().expect("a count") > 1800,
        "{seeds}"
    );
    let (status, out, _) = fluxcamp(&["diff", &one, &other, "--threshold", "3"]);
    assert_eq!(status, 0, "{out}");
    assert!(
        out.contains("systematic part is one draw for every run"),
        "{out}"
    );
    let with_sigma = seeds["with_sigma"].as_u64().expect("a count") as usize;
    let over_all = fluxcamp::results::diff::family_threshold(3.0, with_sigma);
    assert!((4.7..4.9).contains(&over_all), "{over_all}");
    assert!(
        out.contains(&format!(
            "threshold: 3σ of one quantity is {over_all:.2}σ over the {with_sigma} compared"
        )),
        "{out}"
    );
    assert_eq!(fluxcamp(&["diff", &one, &other, "--threshold", "0"]).0, 1);

    // A step that one run lacks is a change no threshold passes.
    let mut results: Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(&again).join("results.json")).expect("results"),
    )
    .expect("JSON");
    results["linear"].as_array_mut().expect("linear").remove(0);
    let fewer = dir.path().join("fewer.json");
    std::fs::write(&fewer, results.to_string()).expect("written");
    let fewer = fewer.to_str().expect("utf-8");
    let (status, out, _) = fluxcamp(&["diff", &one, fewer, "--threshold", "1000"]);
    assert_eq!(status, 1);
    assert!(
        out.contains("computed in A only: linear dc_env_0110"),
        "{out}"
    );
    assert_eq!(
        fluxcamp(&["diff", &one, fewer]).0,
        0,
        "without a threshold it only reports"
    );
}

#[test]
fn what_is_not_a_run_is_a_usage_error() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let other = dir.path().join("other.json");
    std::fs::write(&other, "{\"format\": \"something-else/1\"}").expect("written");
    let other = other.to_str().expect("utf-8");
    let (status, _, err) = fluxcamp(&["diff", other, other]);
    assert_eq!(status, 2);
    assert!(err.contains("not a fluxcamp run's results"), "{err}");
    let (status, _, err) = fluxcamp(&["diff", "no/such/run", other]);
    assert_eq!(status, 2);
    assert!(err.contains("cannot read"), "{err}");
    let (status, _, err) = fluxcamp(&["diff", other, other, "--threshold=-1"]);
    assert_eq!(status, 2);
    assert!(err.contains("--threshold"), "{err}");
}

/// A real change of the instrument, a sensitivity 2·10⁻³ higher in the twin, is flagged far
/// beyond any threshold, while another seed of the same twin is not: on TERN, and on MASCOT,
/// where the change reaches the runs whose Φ the twin does not impose and the thermal fits.
#[test]
fn a_real_change_beyond_the_run_scatter_is_flagged() {
    a_sensitivity_change_is_flagged(
        "campaigns/tern_2026.camp",
        "campaigns/tern_fgm.twin.toml",
        ("sigma = [[0.99210, 3.1e-5]", "sigma = [[0.99408, 3.1e-5]"),
    );
    a_sensitivity_change_is_flagged(
        "campaigns/mascot_2014.camp",
        "campaigns/mascot_m1_fm.twin.toml",
        ("sigma = [[9.98815e-1,", "sigma = [[1.000813e+0,"),
    );
}

fn a_sensitivity_change_is_flagged(campaign: &str, twin: &str, (from, to): (&str, &str)) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let truth = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(twin))
        .expect("the twin");
    let changed = truth.replacen(from, to, 1);
    assert_ne!(
        changed, truth,
        "the sensitivity line is where the test expects it"
    );
    let twin = dir.path().join("changed.twin.toml");
    std::fs::write(&twin, changed).expect("written");
    let run = |name: &str, extra: &[&str]| -> String {
        let out = dir.path().join(name).to_str().expect("utf-8").to_owned();
        let mut args = vec!["run", campaign, "--out", &out];
        args.extend_from_slice(extra);
        let (status, _, err) = fluxcamp(&args);
        assert_eq!(status, 0, "{err}");
        out
    };
    let base = run("base", &[]);
    let seed = run("seed", &["--seed", "7"]);
    let twin = twin.to_str().expect("utf-8");
    let higher = run("higher", &["--twin", twin]);
    assert_eq!(fluxcamp(&["diff", &base, &seed, "--threshold", "3"]).0, 0);
    let (status, out, _) = fluxcamp(&["diff", &base, &higher, "--threshold", "3"]);
    assert_eq!(status, 1, "{campaign}: {out}");
    // The calibration files the runs wrote, as a mission loads them, the same.
    let file = |run: &str| format!("{run}/calibration.toml");
    let (status, out, err) = fluxcamp(&["diff", &file(&base), &file(&seed), "--threshold", "3"]);
    assert_eq!(status, 0, "{campaign}: {out}{err}");
    assert!(out.contains("quantities compared"), "{out}");
    let (status, out, _) = fluxcamp(&["diff", &file(&base), &file(&higher), "--threshold", "3"]);
    assert_eq!(status, 1, "{campaign}: {out}");
    assert!(out.contains("sigma.x.c0"), "{campaign}: {out}");
    let (status, _, err) = fluxcamp(&["diff", &file(&base), &seed]);
    assert_eq!(status, 2, "{err}");
    assert!(err.contains("two of a kind"), "{err}");
    let changed = comparison(&base, &higher);
    let first = &changed["changes"][0];
    assert!(
        first["quantity"]
            .as_str()
            .is_some_and(|q| q.starts_with("sigma.x") || q.starts_with("phi.")),
        "{campaign}: {first}"
    );
    assert!(
        first["change_sigma"].as_f64().expect("a 1σ").abs() > 20.0,
        "{campaign}: {first}"
    );
}
