//! `fluxcamp diff A B`: a run compared with itself has no change; with another seed of the
//! twin, the thermal fits change within their 1σ; `--threshold` fails on larger changes and on
//! steps one run lacks; unreadable input is exit 2.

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

    // Another seed: every quantity moves. The thermal fits average over the runs, so their
    // coefficients move within their 1σ: the change's 1σ is √(σ_a² + σ_b²) of the two fits'
    // coefficient 1σ, and the bound is 4σ (17 and 7 degrees of freedom for th_lin and th_off)
    // or 5σ (th_ac: 5 inputs, 3 degrees of freedom, where a t-variable passes 4 one time in 35).
    let seeds = comparison(&one, &other);
    let changes = seeds["changes"].as_array().expect("changes");
    assert!(seeds["changed"].as_u64().expect("a count") > 1000);
    let thermal: Vec<&Value> = changes.iter().filter(|c| c["kind"] == "thermal").collect();
    let with_sigma = thermal
        .iter()
        .filter(|c| c["change_sigma"].is_number())
        .count();
    assert_eq!(with_sigma, 18 + 6 + 6, "every coefficient has its 1σ");
    for c in &thermal {
        let Some(s) = c["change_sigma"].as_f64() else {
            continue;
        };
        let bound = if c["step"] == "th_ac" { 5.0 } else { 4.0 };
        assert!(s.abs() < bound, "{c}");
    }
    // A coefficient's unit says its power of temperature.
    let slope = thermal
        .iter()
        .find(|c| c["quantity"] == "sigma.x.c1")
        .expect("the slope of σ_x");
    assert_eq!(slope["unit"], "1/°C");
    // The changes are sorted, the largest in σ first, and --threshold fails on them.
    let first = changes[0]["change_sigma"].as_f64().expect("a 1σ").abs();
    assert!((first - seeds["max_change_sigma"].as_f64().expect("max")).abs() < 1e-9);
    assert_eq!(fluxcamp(&["diff", &one, &other, "--threshold", "3"]).0, 1);
    let beyond = format!("{}", first.ceil() + 1.0);
    assert_eq!(
        fluxcamp(&["diff", &one, &other, "--threshold", &beyond]).0,
        0
    );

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
