//! Mountings as any rotation: a position is an axis mapping, a rotation written out, or either
//! turned by angles about named axes; the twin simulates the sensor so mounted and the analysis
//! takes the same rotation, so a tilted bracket calibrates as a straight one does.

mod common;

use fluxcamp::check::{Severity, check_str};

/// TERN's campaign with every position's bracket tilted by `turn`.
fn tern_tilted(dir: &std::path::Path, turn: &str) -> std::path::PathBuf {
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let mut out = String::new();
    for line in text.lines() {
        out.push_str(line);
        out.push('\n');
        // The line after a position's opening holds its axis mapping.
        if line.trim_start().starts_with("X_m =") {
            out.push_str(&format!("    {turn}\n"));
        }
    }
    assert_eq!(out.matches(turn).count(), 4, "{out}");
    let file = dir.join("tern.camp");
    std::fs::write(&file, out).unwrap();
    file
}

/// A value of a step of `kind` and its 1σ of a difference of two runs: √2 × (statistical ⊕
/// reproducibility), each run drawing its own noise.
fn pairs_of(
    a: &serde_json::Value,
    b: &serde_json::Value,
    kind: &str,
    key: &str,
    std_key: &str,
) -> Vec<(String, usize, f64, f64, f64)> {
    let mut out = Vec::new();
    for (x, y) in a[kind]
        .as_array()
        .unwrap()
        .iter()
        .zip(b[kind].as_array().unwrap())
    {
        for axis in 0..3 {
            let stat = y["statistical"][std_key][axis].as_f64().unwrap_or(0.0);
            let repro = y["reproducibility"][std_key][axis].as_f64().unwrap_or(0.0);
            out.push((
                y["id"].as_str().unwrap().to_owned(),
                axis,
                x[key][axis].as_f64().unwrap(),
                y[key][axis].as_f64().unwrap(),
                std::f64::consts::SQRT_2 * stat.hypot(repro),
            ));
        }
    }
    out
}

/// TERN with its sensor tilted 5° about X_m on the bracket in every position: before, such a
/// mounting could not be written. Now the twin simulates it, the linear steps fit Φ against
/// the tilted R_nom, and the offset steps, whose pairs no longer flip Y and Z exactly, solve
/// over all four positions. Every σ and B_off is within 5 of its 1σ of a difference of two
/// runs of TERN's own results (√2 × statistical ⊕ reproducibility; the files keep their names,
/// so the twin draws the same noise, and the bound is generous). The pair formula would leak
/// sin 5° of TERN's residual field into B_off, more than that bound (asserted below), so the
/// comparison tells the two apart.
#[test]
fn a_tilted_bracket_calibrates_like_a_straight_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = tern_tilted(dir.path(), "turn 5 deg about X_m");
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(common::check_errors(&text), Vec::<String>::new());
    let tilted = common::run_ok(&file, &dir.path().join("out"));
    let straight = common::run_ok(
        std::path::Path::new("campaigns/tern_2026.camp"),
        &dir.path().join("tern"),
    );
    assert_eq!(tilted["failures"], serde_json::json!([]));
    let mut compared = 0;
    for (kind, key, std_key) in [
        ("linear", "sigma", "sigma_std"),
        ("offset", "offset_ent", "offset_sem_ent"),
    ] {
        for (id, axis, a, b, sigma) in pairs_of(&tilted, &straight, kind, key, std_key) {
            assert!(sigma > 0.0, "{id} {key}[{axis}] has no 1σ");
            assert!(
                (a - b).abs() < 5.0 * sigma,
                "{id} {key}[{axis}]: tilted {a} against {b} (1σ of the difference {sigma:e})"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 24);
    // What the pair formula would have leaked: ½ (R_normal + R_turned) B_res on Y and Z, for
    // TERN's positions tilted so.
    let truth = fluxcamp::data::twin::TwinTruth::from_toml(
        &std::fs::read_to_string("campaigns/tern_fgm.twin.toml").unwrap(),
    )
    .unwrap();
    let b_res = nalgebra::Vector3::from(truth.coil.residual_nt);
    let checked = check_str(&text);
    let positions = checked.campaign.unwrap().positions;
    let r = |k: usize| positions[k].r_nom().unwrap();
    let leak_y = (0.5 * (r(0) + r(1)) * b_res).y.abs();
    let leak_z = (0.5 * (r(2) + r(3)) * b_res).z.abs();
    let bound = pairs_of(&tilted, &straight, "offset", "offset_ent", "offset_sem_ent")
        .iter()
        .map(|p| 5.0 * p.4)
        .fold(0.0, f64::max);
    assert!(
        leak_y.max(leak_z) > bound,
        "the pair formula's leak {leak_y:.3}/{leak_z:.3} enT against the bound {bound:.3}"
    );
    // The written R_nom of a linear step is the tilted one.
    let r_nom = &tilted["linear"][0]["r_nom"];
    let (c, s) = (5f64.to_radians().cos(), 5f64.to_radians().sin());
    // Position 1 maps X_m = Y_c, Y_m = -X_c, Z_m = Z_c; turned about X_m: Y_m and Z_m mix.
    let expected = [[0.0, 1.0, 0.0], [-c, 0.0, s], [s, 0.0, c]];
    for (row, want) in expected.iter().enumerate() {
        for (col, w) in want.iter().enumerate() {
            let got = r_nom[row][col].as_f64().unwrap();
            assert!(
                (got - w).abs() < 1e-12,
                "R_nom[{row}][{col}] {got} against {w}"
            );
        }
    }
}

/// A turn and the rotation it makes, written out, are one mounting: the plan's R_nom is the
/// same to 1e-12.
#[test]
fn a_written_rotation_and_a_turn_agree() {
    let base = "campaign \"c\" { source twin 't.twin.toml' }\nposition 1 { POSE }\n";
    let turned = base.replace(
        "POSE",
        "X_m = X_c, Y_m = Y_c, Z_m = Z_c; turn 5 deg about Z_c",
    );
    let (c, s) = (5f64.to_radians().cos(), 5f64.to_radians().sin());
    // Turned about Z_c by +5°: X_m now points along cos X_c + sin Y_c.
    let written = base.replace(
        "POSE",
        &format!(
            "rotation [{c:.15}, {s:.15}, 0, {:.15}, {c:.15}, 0, 0, 0, 1]",
            -s
        ),
    );
    let r = |text: &str| {
        let checked = check_str(text);
        assert!(
            !checked
                .diagnostics
                .iter()
                .any(|d| d.severity == Severity::Error),
            "{:?}",
            checked.diagnostics
        );
        checked.campaign.unwrap().positions[0].r_nom().unwrap()
    };
    assert!((r(&turned) - r(&written)).amax() < 1e-12);
}

/// A rotation that is not one is refused: rows not orthonormal, a mirror, the wrong count,
/// beside an axis mapping.
#[test]
fn a_rotation_that_is_none_is_refused() {
    let base = "campaign \"c\" { source twin 't.twin.toml' }\nposition 1 { POSE }\n";
    for (pose, code) in [
        ("rotation [1, 0, 0, 0, 1, 0, 0, 0.01, 1]", "not_orthonormal"),
        ("rotation [1, 0, 0, 0, 1, 0, 0, 0, -1]", "not_orthonormal"),
        ("rotation [1, 0, 0, 0, 1, 0]", "bad_rotation"),
        (
            "X_m = X_c, Y_m = Y_c, Z_m = Z_c; rotation [1, 0, 0, 0, 1, 0, 0, 0, 1]",
            "rotation_and_mapping",
        ),
        (
            "X_m = X_c, Y_m = Y_c, Z_m = Z_c; turn 3 deg about Q_m",
            "unknown_axis",
        ),
    ] {
        let e = common::check_errors(&base.replace("POSE", pose));
        assert!(
            e.iter()
                .any(|e| e.starts_with(&format!("camp::position::{code}"))),
            "{pose}: {e:?}"
        );
    }
}
