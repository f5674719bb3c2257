//! Declarations beyond MASCOT's: units in any spelling, mountings as any rotation, and field
//! programs with lists of levels.

mod common;

mod units {
    //! Units beyond the ones a campaign usually writes (µT, μT, pT, K) mean the same quantity as
    //! their nT and °C spellings: a campaign rewritten in them plans and predicts the same numbers.

    use std::process::Command;

    fn plan_json(dir: &std::path::Path, campaign: &str) -> (Option<i32>, String, String) {
        let file = dir.join("campaign.camp");
        std::fs::write(&file, campaign).unwrap();
        super::common::plan_predict(&file)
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
}

mod mountings {
    //! Mountings as any rotation: a position is an axis mapping, a rotation written out, or either
    //! turned by angles about named axes; the twin simulates the sensor so mounted and the analysis
    //! takes the same rotation, so a tilted bracket calibrates as a straight one does.

    use super::common;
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
}

mod programs {
    //! Field programs beyond a range of levels: a list of levels, each as written and in the order
    //! played, some with both signs, runs on the twin and calibrates.

    use super::common;
    use fluxcamp::check::{Severity, check_str};

    /// TERN's campaign in `dir`, with `from` in its text written as `to`.
    fn tern_with(dir: &std::path::Path, from: &str, to: &str) -> std::path::PathBuf {
        let twin = "tern_fgm.twin.toml";
        std::fs::copy(format!("campaigns/{twin}"), dir.join(twin)).unwrap();
        let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
        assert!(text.contains(from));
        let file = dir.join("tern.camp");
        std::fs::write(&file, text.replace(from, to)).unwrap();
        file
    }

    /// TERN's campaign with its linearity program's levels written as `levels`.
    fn tern_with_levels(dir: &std::path::Path, levels: &str) -> std::path::PathBuf {
        tern_with(dir, "levels ±5000 nT to ±45000 nT step 10000 nT", levels)
    }

    /// The range written out as its list plays the very same program: every linear result is the
    /// same to the last bit.
    #[test]
    fn a_list_of_the_ranges_levels_is_the_range() {
        let dir = tempfile::tempdir().unwrap();
        let file = tern_with_levels(
            dir.path(),
            "levels [±5000 nT, ±15000 nT, ±25000 nT, ±35000 nT, ±45000 nT]",
        );
        let listed = common::run_ok(&file, &dir.path().join("out"));
        let ranged = common::run_ok(
            std::path::Path::new("campaigns/tern_2026.camp"),
            &dir.path().join("tern"),
        );
        assert_eq!(listed["linear"], ranged["linear"]);
        assert_eq!(listed["thermal"], ranged["thermal"]);
    }

    /// TERN's campaign with its linearity program's axes and levels written as `fields`.
    fn tern_with_fields(dir: &std::path::Path, fields: &str) -> std::path::PathBuf {
        let stepped = "axes X_c Y_c Z_c\n    levels ±5000 nT to ±45000 nT step 10000 nT";
        tern_with(dir, stepped, fields)
    }

    /// Each `σ` and `ξ` of `listed`'s linear runs within 5 of its 1σ of a difference from
    /// `ranged`'s (√2 × statistical ⊕ reproducibility).
    fn assert_linear_agree(listed: &serde_json::Value, ranged: &serde_json::Value) {
        let (a, b) = (
            listed["linear"].as_array().unwrap(),
            ranged["linear"].as_array().unwrap(),
        );
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            for (key, std) in [
                ("sigma", "sigma_std"),
                ("misalignment_deg", "misalignment_std_deg"),
            ] {
                for axis in 0..3 {
                    let value = |v: &serde_json::Value| match &v[key] {
                        serde_json::Value::Object(m) => {
                            m.values().nth(axis).and_then(|v| v.as_f64()).unwrap()
                        }
                        other => other[axis].as_f64().unwrap(),
                    };
                    let stat = x["statistical"][std][axis].as_f64().unwrap();
                    let repro = y["reproducibility"][std][axis].as_f64().unwrap();
                    let bound = 5.0 * std::f64::consts::SQRT_2 * stat.hypot(repro);
                    let (s, t) = (value(x), value(y));
                    assert!(
                        (s - t).abs() < bound,
                        "{} {key}[{axis}]: {s} against {t} (bound {bound:e})",
                        y["id"]
                    );
                }
            }
        }
    }

    /// The range's thirty steps written out as field vectors play the very same program:
    /// every linear result is the same to the last bit.
    #[test]
    fn the_range_written_as_vectors_is_the_range() {
        let dir = tempfile::tempdir().unwrap();
        let mut vectors = Vec::new();
        for axis in 0..3 {
            for level in [5000, 15000, 25000, 35000, 45000] {
                for sign in [1, -1] {
                    let mut field = [0; 3];
                    field[axis] = sign * level;
                    vectors.push(format!(
                        "vector {} nT, {} nT, {} nT",
                        field[0], field[1], field[2]
                    ));
                }
            }
        }
        let file = tern_with_fields(dir.path(), &vectors.join("\n    "));
        let text = std::fs::read_to_string(&file).unwrap();
        assert_eq!(common::check_errors(&text), Vec::<String>::new());
        let written = common::run_ok(&file, &dir.path().join("out"));
        let ranged = common::run_ok(
            std::path::Path::new("campaigns/tern_2026.camp"),
            &dir.path().join("tern"),
        );
        assert_eq!(written["linear"], ranged["linear"]);
        assert_eq!(written["thermal"], ranged["thermal"]);
    }

    /// A field of 45 000 nT turned in the three coil planes (36 directions, most of them on
    /// two axes at once) calibrates on the twin: each σ and ξ agrees with TERN's stepped runs
    /// within 5 of their 1σ of a difference, and the prediction designs it. A field turned in
    /// one plane only is refused by `check`, naming the axis it never reaches.
    #[test]
    fn a_field_turned_in_three_planes_calibrates() {
        let dir = tempfile::tempdir().unwrap();
        let file = tern_with_fields(
            dir.path(),
            "rotate 45000 nT in X_c Y_c step 30 deg\n    rotate 45000 nT in Y_c Z_c step 30 deg\n    rotate 45000 nT in Z_c X_c step 30 deg",
        );
        let text = std::fs::read_to_string(&file).unwrap();
        assert_eq!(common::check_errors(&text), Vec::<String>::new());
        let (status, _, err) = common::plan_predict(&file);
        assert_eq!(status, Some(0), "{err}");
        let turned = common::run_ok(&file, &dir.path().join("out"));
        assert_eq!(turned["failures"], serde_json::json!([]));
        let ranged = common::run_ok(
            std::path::Path::new("campaigns/tern_2026.camp"),
            &dir.path().join("tern"),
        );
        assert_linear_agree(&turned, &ranged);
        // One plane leaves Z_c without field.
        let flat = text.replace(
            "\n    rotate 45000 nT in Y_c Z_c step 30 deg\n    rotate 45000 nT in Z_c X_c step 30 deg",
            "",
        );
        let errors = common::check_errors(&flat);
        assert!(
            errors
                .iter()
                .any(|e| e.contains("Z_c never carries a field")),
            "{errors:?}"
        );
    }

    /// Asymmetric levels in any order (one sign only for some, both for others): the run
    /// calibrates, each σ and ξ within 5 of its 1σ of a difference from TERN's (√2 × statistical ⊕
    /// reproducibility; fewer and smaller levels than TERN's widen the statistical part, which the
    /// bound of TERN's own 1σ does not include, so it is the stricter test).
    #[test]
    fn asymmetric_levels_in_any_order_calibrate() {
        let dir = tempfile::tempdir().unwrap();
        let file = tern_with_levels(
            dir.path(),
            "levels [2500 nT, -4000 nT, ±8000 nT, 16000 nT, ±30000 nT, -45000 nT, 45000 nT]",
        );
        let text = std::fs::read_to_string(&file).unwrap();
        assert_eq!(common::check_errors(&text), Vec::<String>::new());
        let listed = common::run_ok(&file, &dir.path().join("out"));
        let ranged = common::run_ok(
            std::path::Path::new("campaigns/tern_2026.camp"),
            &dir.path().join("tern"),
        );
        assert_eq!(listed["failures"], serde_json::json!([]));
        assert_eq!(listed["linear"].as_array().unwrap().len(), 4);
        assert_linear_agree(&listed, &ranged);
    }

    /// A list of levels that holds no field, or more than a program plays, is refused.
    #[test]
    fn a_bad_list_of_levels_is_refused() {
        let base = "campaign \"c\" { source twin 't.twin.toml' }\nprogram L.MAG linearity { LEVELS; dwell 10 s }\n";
        for (levels, what) in [
            ("levels []", "camp::syntax::expected_value"),
            ("levels [1000 Hz]", "camp::unit"),
            ("levels [1000 nT, x]", "camp::syntax::unexpected_value"),
        ] {
            let codes: Vec<String> = check_str(&base.replace("LEVELS", levels))
                .diagnostics
                .iter()
                .filter(|d| d.severity == Severity::Error)
                .map(|d| d.code.to_string())
                .collect();
            assert!(
                codes.iter().any(|c| c.starts_with(what)),
                "{levels}: {codes:?}"
            );
        }
    }
}

mod sensors {
    //! An instrument of two sensors in one file: each step reads its own sensor's columns at
    //! its own conversion, and the second sensor's mounting on the bracket enters its `R_nom`.

    use super::common;
    use nalgebra::{Matrix3, Rotation3, Vector3};

    /// The inboard sensor's own parameters, unlike the outboard's: σ ≈ 1.002, other angles.
    fn inboard_phi() -> Matrix3<f64> {
        let rotation = *Rotation3::from_euler_angles(-0.0110, 0.0043, 0.0171).matrix();
        let omega = Matrix3::new(
            1.0, 0.0, 0.0, 0.003491, 1.000006, 0.0, -0.002618, -0.004363, 1.000013,
        );
        let sigma = Matrix3::from_diagonal(&Vector3::new(1.002113, 0.997421, 1.001288));
        rotation * omega * sigma
    }

    /// The inboard sensor's nominal rotation coil → sensor on a bracket turned 3° about its
    /// X axis, in a position whose axes are the coil's: `Qᵀ` for the turn `Q`.
    fn inboard_r_nom() -> Matrix3<f64> {
        Rotation3::from_axis_angle(&Vector3::x_axis(), 3f64.to_radians())
            .into_inner()
            .transpose()
    }

    /// Per-axis conversion of the inboard sensor [nT/count].
    const INBOARD_CONVERSION: [f64; 3] = [0.25, 0.5, 1.0];

    const CAMPAIGN: &str = r#"campaign "two sensors" { source data 'data' }
instrument {
    sample_rate 10 Hz
    channel T_OB sensor
    channel T29 coil
    channel T_IB housekeeping column t_ib
    sensor outboard { }
    sensor inboard {
        columns raw_ib_x raw_ib_y raw_ib_z
        temperature T_IB
        conversion 0.25 nT/count 0.5 nT/count 1.0 nT/count
        turn 3 deg about X_m
    }
}
position 1 "Standard Alignment" { X_m = X_c, Y_m = Y_c, Z_m = Z_c }
program LIN11000XYZ.MAG linearity {
    axes X_c Y_c Z_c
    levels ±1000 nT to ±11000 nT step 2000 nT
    dwell 24 s, zero between
}
day 2014-01-10 {
    position 1
    data {
        '14-01-10\17-07-01.CCR'  LIN11000XYZ.MAG
    }
}
defaults linear { offset_trend order 2; settle 1 s }
linear lin_ob "Calibration of the outboard sensor" { file '14-01-10\17-07-01.CCR'; sensor outboard }
linear lin_ib "Calibration of the inboard sensor" { file '14-01-10\17-07-01.CCR'; sensor inboard }
"#;

    /// One file with both sensors' columns, each simulated from its own truth with its own
    /// noise, the inboard one in counts of its per-axis conversion.
    fn write_file(dir: &std::path::Path) {
        write_file_at(dir, 1.0);
    }

    /// [`write_file`] with its time stamps `time_scale` times the recorder's 0.1 s.
    fn write_file_at(dir: &std::path::Path, time_scale: f64) {
        let program = common::lin_program(24.0);
        let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
        let outboard = common::simulate(
            &program,
            &common::mascot_like_phi(),
            &Matrix3::identity(),
            |t| common::quadratic_b_or(t, duration_s),
            11,
        );
        let inboard = common::simulate(
            &program,
            &inboard_phi(),
            &inboard_r_nom(),
            |t| -0.5 * common::quadratic_b_or(t, duration_s),
            12,
        );
        let mut text = String::from(
            "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil,raw_ib_x,raw_ib_y,raw_ib_z,t_ib\n",
        );
        for i in 0..outboard.len() {
            let (f, o, b) = (
                outboard.field_nt[i],
                outboard.raw_ent[i],
                inboard.raw_ent[i],
            );
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                outboard.t_s[i] * time_scale,
                f.x,
                f.y,
                f.z,
                o.x,
                o.y,
                o.z,
                outboard.t_sensor_c[i],
                outboard.t_coil_c[i],
                b.x / INBOARD_CONVERSION[0],
                b.y / INBOARD_CONVERSION[1],
                b.z / INBOARD_CONVERSION[2],
                -20.0
            ));
        }
        let folder = dir.join("data/14-01-10");
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("17-07-01.CCR.csv"), text).unwrap();
    }

    fn matrix(v: &serde_json::Value) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| v[r][c].as_f64().unwrap())
    }

    /// Both sensors of one file calibrate to their own truth: every element of Φ within 5 of
    /// its 1σ (the fit's, from the simulated noise of 0.05 enT), and the inboard sensor's
    /// `R_nom` is its bracket's turn. Read with the outboard sensor's columns, the inboard step
    /// would be off by hundreds of its 1σ (asserted), so the comparison tells them apart.
    #[test]
    fn each_sensor_of_one_file_calibrates_to_its_own_truth() {
        let dir = tempfile::tempdir().unwrap();
        write_file(dir.path());
        let file = dir.path().join("two.camp");
        std::fs::write(&file, CAMPAIGN).unwrap();
        assert_eq!(common::check_errors(CAMPAIGN), Vec::<String>::new());
        let results = common::run_ok(&file, &dir.path().join("out"));
        assert_eq!(results["failures"], serde_json::json!([]));
        let step = |id: &str| {
            results["linear"]
                .as_array()
                .unwrap()
                .iter()
                .find(|l| l["id"] == id)
                .unwrap()
                .clone()
        };
        let mut apart = 0.0f64;
        for (id, truth) in [
            ("lin_ob", common::mascot_like_phi()),
            ("lin_ib", inboard_phi()),
        ] {
            let s = step(id);
            let (phi, std) = (matrix(&s["phi"]), matrix(&s["phi_std"]));
            for k in 0..9 {
                assert!(std[k] > 0.0 && std[k] < 1e-4, "{id}: Φ 1σ {}", std[k]);
                assert!(
                    (phi[k] - truth[k]).abs() < 5.0 * std[k],
                    "{id}: Φ[{k}] = {} against {} (1σ {:e})",
                    phi[k],
                    truth[k],
                    std[k]
                );
                if id == "lin_ib" {
                    apart = apart.max((common::mascot_like_phi()[k] - truth[k]).abs() / std[k]);
                }
            }
        }
        assert!(apart > 100.0, "the sensors differ by only {apart:.0}σ");
        let r_nom = matrix(&step("lin_ib")["r_nom"]);
        assert!((r_nom - inboard_r_nom()).amax() < 1e-12, "{r_nom}");
        // The inboard step's temperature is its own channel's.
        assert_eq!(step("lin_ib")["mean_sensor_temperature_c"], -20.0);
        // results.json says which sensor each step calibrated and how it was read.
        assert_eq!(results["parts"]["lin_ib"]["sensor"], "inboard");
        assert_eq!(results["parts"]["lin_ib"]["columns"]["raw"][2], "raw_ib_z");
        assert_eq!(
            results["parts"]["lin_ib"]["conversion_nt_per_count"],
            serde_json::json!(INBOARD_CONVERSION)
        );
        assert_eq!(results["parts"]["lin_ob"]["sensor"], "outboard");
    }

    /// A step recorded in a mode of another rate is held to that mode's rate: the same file at
    /// ten times the rate fails under the instrument's 10 Hz and calibrates both sensors under
    /// `mode burst 100 Hz`.
    #[test]
    fn a_step_in_burst_mode_is_held_to_the_mode_s_rate() {
        let dir = tempfile::tempdir().unwrap();
        write_file_at(dir.path(), 0.1);
        let file = dir.path().join("two.camp");
        let without = CAMPAIGN.replace("settle 1 s", "settle 0.1 s");
        std::fs::write(&file, &without).unwrap();
        let out = dir.path().join("plain");
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(!status.status.success());
        let results: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap())
                .unwrap();
        let failures = results["failures"].as_array().unwrap();
        assert_eq!(failures.len(), 2, "{failures:?}");
        assert!(
            failures[0]["error"].as_str().unwrap().contains("10 Hz"),
            "{failures:?}"
        );
        let burst = without
            .replace(
                "    sample_rate 10 Hz\n",
                "    sample_rate 10 Hz\n    mode burst 100 Hz\n",
            )
            .replace("sensor outboard }", "sensor outboard; mode burst }")
            .replace("sensor inboard }", "sensor inboard; mode burst }");
        assert_eq!(common::check_errors(&burst), Vec::<String>::new());
        std::fs::write(&file, &burst).unwrap();
        let results = common::run_ok(&file, &dir.path().join("burst"));
        assert_eq!(results["failures"], serde_json::json!([]));
        assert_eq!(results["parts"]["lin_ib"]["mode"], "burst");
    }

    /// A conversion of zero or less is refused wherever it is written: it would erase the
    /// axis or turn it round.
    #[test]
    fn a_conversion_that_is_not_positive_is_refused() {
        for (from, to) in [
            (
                "sample_rate 10 Hz",
                "sample_rate 10 Hz; conversion -1 nT/count",
            ),
            ("0.5 nT/count", "0 nT/count"),
            ("0.25 nT/count 0.5", "-0.25 nT/count 0.5"),
        ] {
            let text = CAMPAIGN.replace(from, to);
            let errors = common::check_errors(&text);
            assert!(
                errors.len() == 1 && errors[0].contains("must be a positive size of one count"),
                "{errors:?}"
            );
        }
    }
}
