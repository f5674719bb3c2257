//! Units beyond the ones a campaign usually writes (µT, μT, pT, K) mean the same quantity as
//! their nT and °C spellings: a campaign rewritten in them plans and predicts the same numbers.

use std::process::Command;

fn plan_json(dir: &std::path::Path, campaign: &str) -> (Option<i32>, String, String) {
    let file = dir.join("campaign.camp");
    std::fs::write(&file, campaign).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args([
            "plan",
            file.to_str().unwrap(),
            "--predict",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// TERN's campaign with its levels in µT (and μT, the Greek letter) and pT, its set points and
/// thermistor readings in K and its thermometer's 1σ in K (a difference: 0.1 K is 0.1 °C)
/// plans and predicts as written in nT and °C: the same numbers to 1e-12 relative (253.15 K
/// is not a binary fraction: −20 °C comes out 3e-14 °C off, which moves nothing further).
#[test]
fn micro_and_pico_tesla_and_kelvin_plan_as_nt_and_celsius() {
    let dir = tempfile::tempdir().unwrap();
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.path().join(twin)).unwrap();
    let original = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let rewritten = original
        .replace(
            "levels ±5000 nT to ±45000 nT step 10000 nT",
            "levels ±5 µT to ±45 μT step 10000000 pT",
        )
        .replace("peak_to_peak 4000 nT", "peak_to_peak 4 µT")
        .replace("thermometer 0.1 °C", "thermometer 0.1 K")
        .replace("target -20 °C", "target 253.15 K")
        .replace("target 40 °C", "target 313.15 K")
        .replace("TS_SENS 21.0 °C", "TS_SENS 294.15 K");
    assert_eq!(
        rewritten.matches(" K").count() - original.matches(" K").count(),
        4
    );
    assert!(rewritten.contains("µT") && rewritten.contains("μT") && rewritten.contains("pT"));
    let (a_status, a, a_err) = plan_json(dir.path(), &original);
    let (b_status, b, b_err) = plan_json(dir.path(), &rewritten);
    assert_eq!(a_status, Some(0), "{a_err}");
    assert_eq!(b_status, Some(0), "{b_err}");
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    let mut compared = 0;
    same_numbers(&a, &b, "", &mut compared);
    assert!(compared > 1000, "{compared} numbers compared");
}

/// Asserts that `a` and `b` have the same shape, strings and booleans, and numbers equal to
/// 1e-12 relative (1e-12 absolute near zero); counts the numbers compared.
fn same_numbers(a: &serde_json::Value, b: &serde_json::Value, at: &str, compared: &mut usize) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1.0),
                "{at}: {x} against {y}"
            );
            *compared += 1;
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                same_numbers(x, y, &format!("{at}[{i}]"), compared);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, x) in x {
                same_numbers(x, &y[k], &format!("{at}.{k}"), compared);
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// A temperature in K below 0 K is below absolute zero, said in the unit it was written in.
#[test]
fn kelvin_below_zero_is_below_absolute_zero() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy("tests/ui/t.twin.toml", dir.path().join("t.twin.toml")).unwrap();
    let campaign = "campaign \"u\" { source twin 't.twin.toml' }\nday 2014-01-10 {\n    at 08:00 target -5 K\n}\n";
    let file = dir.path().join("c.camp");
    std::fs::write(&file, campaign).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap() + &String::from_utf8(out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("-5 K is below absolute zero"), "{err}");
}
