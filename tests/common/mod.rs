//! Synthetic measurements with known truth, made in the tests themselves.
#![allow(dead_code)]

use fluxcamp::engine::{AxisMapping, OffsetPair, Samples};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Sample period of the recorder [s].
pub const DT_S: f64 = 0.1;
/// White noise of the raw output [enT rms].
pub const NOISE_ENT: f64 = 0.05;
/// Time constant of the step transient [s]: after the 2 s settle time a 22 000 nT step has
/// decayed to 22 000 · e⁻²⁰ ≈ 5·10⁻⁵ nT.
pub const TRANSIENT_TAU_S: f64 = 0.1;

/// The field program LIN11000XYZ: on each coil axis steps of ±1000 … ±11000 nT in 2000 nT
/// increments, each held for `dwell_s`, with zero field between steps.
pub fn lin_program(dwell_s: f64) -> Vec<(f64, Vector3<f64>)> {
    let mut steps = vec![(dwell_s, Vector3::zeros())];
    for axis in 0..3 {
        for level in (1000..=11000).step_by(2000) {
            for sign in [1.0, -1.0] {
                let mut field = Vector3::zeros();
                field[axis] = sign * level as f64;
                steps.push((dwell_s, field));
                steps.push((dwell_s, Vector3::zeros()));
            }
        }
    }
    steps
}

/// A sensor with MASCOT-like parameters: σ ≈ 0.9985, ξ ≈ 89.7°, a rotation of ≈ 1.7°.
pub fn mascot_like_phi() -> Matrix3<f64> {
    let rotation = *Rotation3::from_euler_angles(0.0052, 0.0290, -0.0083).matrix();
    let omega = Matrix3::new(
        1.0, 0.0, 0.0, -0.005522, 1.000015, 0.0, -0.005107, 0.002085, 1.000015,
    );
    let sigma = Matrix3::from_diagonal(&Vector3::new(0.998496, 0.999127, 0.999074));
    rotation * omega * sigma
}

/// Offset plus residual field over a file, quadratic in time [enT].
pub fn quadratic_b_or(t_s: f64, duration_s: f64) -> Vector3<f64> {
    let tau = 2.0 * t_s / duration_s - 1.0;
    Vector3::new(21.089, 11.377, -4.858)
        + Vector3::new(0.40, -0.25, 0.30) * tau
        + Vector3::new(-0.30, 0.20, 0.15) * tau * tau
}

/// Simulates a field program on a sensor with transfer matrix `phi` (`B^c = Φ B^m`) in a
/// position with nominal rotation `r_nom`: `B^r = Φ⁻¹ R_nom B^FLD + B^or(t) + noise`, with a
/// first-order transient after every step.
pub fn simulate(
    program: &[(f64, Vector3<f64>)],
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    b_or: impl Fn(f64) -> Vector3<f64>,
    seed: u64,
) -> Samples {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, NOISE_ENT).unwrap();
    let phi_inv = phi.try_inverse().unwrap();
    let mut s = Samples::default();
    let mut previous = Vector3::zeros();
    let mut index = 0usize;
    for (dwell_s, field) in program {
        let n = (dwell_s / DT_S).round() as usize;
        let step_start = index as f64 * DT_S;
        for _ in 0..n {
            let t = index as f64 * DT_S;
            let settle = (-(t - step_start) / TRANSIENT_TAU_S).exp();
            let seen = field - (field - previous) * settle;
            let clean = phi_inv * (r_nom * seen) + b_or(t);
            let raw = clean + Vector3::from_fn(|_, _| noise.sample(&mut rng));
            s.t_s.push(t);
            s.field_nt.push(*field);
            s.raw_ent.push(raw);
            s.t_sensor_c.push(16.6 + 0.001 * t / 60.0);
            s.t_coil_c.push(18.0);
            index += 1;
        }
        previous = *field;
    }
    s
}

/// One LIN11000XYZ run (24 s a step) of the MASCOT-like sensor in a position with `r_nom`,
/// with the quadratic offset trend over the run.
pub fn simulate_lin(r_nom: &Matrix3<f64>, seed: u64) -> Samples {
    let program = lin_program(24.0);
    let duration_s: f64 = program.iter().map(|(d, _)| d).sum();
    simulate(
        &program,
        &mascot_like_phi(),
        r_nom,
        |t| quadratic_b_or(t, duration_s),
        seed,
    )
}

/// The normal/turned pairs of the report's offset calculations (2.2.2, 7.4.2): x 1/2, y 1/2,
/// z 3/4.
pub const REPORT_PAIRS: [OffsetPair; 3] = [
    OffsetPair {
        normal: 1,
        turned: 2,
    },
    OffsetPair {
        normal: 1,
        turned: 2,
    },
    OffsetPair {
        normal: 3,
        turned: 4,
    },
];

/// The axis mappings of the report's positions 1 to 4 (section 1).
pub fn report_position(id: i64) -> AxisMapping {
    let text = match id {
        1 => "X_m=X_c,Y_m=Y_c,Z_m=Z_c",
        2 => "X_m=-X_c,Y_m=-Y_c,Z_m=Z_c",
        3 => "X_m=-Z_c,Y_m=-Y_c,Z_m=-X_c",
        4 => "X_m=-Z_c,Y_m=Y_c,Z_m=X_c",
        _ => panic!("the report declares positions 1 to 4"),
    };
    text.parse().expect("the report's notation")
}

/// Every Markdown table of `report` is whole: each row has as many cells as its header, and no
/// row is a label followed by nothing but empty cells (a table row without its numbers).
pub fn assert_tables_are_whole(report: &str) {
    // Cells split at every `|` that is not escaped as `\|`.
    let cells = |line: &str| -> Vec<String> {
        let inner = line.trim();
        let inner = inner.strip_prefix('|').unwrap_or(inner);
        let inner = inner.strip_suffix('|').unwrap_or(inner);
        let mut out = vec![String::new()];
        let mut escaped = false;
        for c in inner.chars() {
            match c {
                '|' if !escaped => out.push(String::new()),
                _ => out.last_mut().unwrap().push(c),
            }
            escaped = c == '\\' && !escaped;
        }
        out.into_iter().map(|c| c.trim().to_string()).collect()
    };
    let mut header: Option<usize> = None;
    for (n, line) in report.lines().enumerate() {
        if !line.starts_with('|') {
            header = None;
            continue;
        }
        let row = cells(line);
        match header {
            None => header = Some(row.len()),
            Some(width) => {
                assert_eq!(row.len(), width, "line {}: {line}", n + 1);
                let is_rule = row.iter().all(|c| c.chars().all(|ch| "-: ".contains(ch)));
                if !is_rule {
                    assert!(
                        row.iter().skip(1).any(|c| !c.is_empty()),
                        "line {}: a row without values: {line}",
                        n + 1
                    );
                }
            }
        }
    }
}

/// The time [`run_ok`]'s runs say they wrote their calibration files at (`SOURCE_DATE_EPOCH`):
/// 2026-12-25T06:40:00Z, so that their files are the same bytes in every run.
pub const GENERATED_SECONDS: i64 = 1_798_180_800;

/// `fluxcamp run FILE --out OUT`, which must exit 0; its results.json.
pub fn run_ok(file: &std::path::Path, out: &std::path::Path) -> serde_json::Value {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .env("SOURCE_DATE_EPOCH", GENERATED_SECONDS.to_string())
        .arg("run")
        .arg(file)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the binary runs");
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&std::fs::read(out.join("results.json")).expect("results.json"))
        .expect("results.json is JSON")
}

/// The errors `check` gives `text`, as `code: message`.
pub fn check_errors(text: &str) -> Vec<String> {
    fluxcamp::check::check_str(text)
        .diagnostics
        .iter()
        .filter(|d| d.severity == fluxcamp::check::Severity::Error)
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect()
}

/// `fluxcamp plan FILE --predict --format json`: its exit code, standard output and error.
pub fn plan_predict(file: &std::path::Path) -> (Option<i32>, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .arg("plan")
        .arg(file)
        .args(["--predict", "--format", "json"])
        .output()
        .expect("the binary runs");
    (
        out.status.code(),
        String::from_utf8(out.stdout).expect("UTF-8 output"),
        String::from_utf8(out.stderr).expect("UTF-8 errors"),
    )
}

/// `text` of a measurement file without the lines by which the twin names itself
/// (`# recorder:`, `# twin:`, `# seed:`): the file as a recorder writes it.
pub fn without_twin_header(text: &str) -> String {
    text.split_inclusive('\n')
        .filter(|l| {
            !["# recorder:", "# twin:", "# seed:"]
                .iter()
                .any(|k| l.starts_with(k))
        })
        .collect()
}

/// `fluxcamp ARGS…`, which must exit 0 (its standard error says why not); its output.
pub fn fluxcamp_ok<I, S>(args: I) -> std::process::Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// `python3 SCRIPT ARGS…`, which must exit 0 (its output and errors say why not; `needs` names
/// the packages it imports, for the message when python3 is missing); its standard output.
pub fn python_ok(script: &str, args: &[&str], needs: &str) -> String {
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("python3 runs ({script} needs python3 with {needs}): {e}"));
    assert!(
        out.status.success(),
        "{script} {args:?}:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// Every file under `root`, by its path relative to `root` (`/` between folders), with its
/// bytes: two output folders compared whole.
pub fn read_tree(root: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let name = path.strip_prefix(root).unwrap().display().to_string();
                files.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}
