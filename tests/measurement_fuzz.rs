//! Property test: mutated measurement files (a field replaced by an extreme or broken value,
//! lines deleted, repeated, swapped or cut, bytes inserted) through every kind of `analyse`
//! and through a whole run on a data root. Nothing panics, nothing hangs, and every number
//! that comes out is finite: a file the engine cannot trust is a failure that says why.
//!
//! The files are those of a short campaign (a linearity, an offset and a frequency run at
//! 10 Hz) written by the MASCOT twin. 300 cases under `cargo test --release`, 30 in a debug
//! build; `PROPTEST_CASES` overrides both.

use fluxcamp::check::check;
use fluxcamp::data::DataRoot;
use fluxcamp::engine::frequency::FrequencyOptions;
use fluxcamp::engine::{AxisMapping, LinearOptions, OffsetOptions, OffsetPair};
use fluxcamp::interpret::analyse;
use fluxcamp::interpret::{Silent, execute};
use fluxcamp::results::finite::first_non_finite;
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const CAMPAIGN: &str = r#"campaign "fuzz" { source twin 'TWIN' }
instrument { sample_rate 10 Hz; conversion 1.0 nT/count; channel T59 sensor; channel T29 coil }
position 1 "Standard" { X_m = X_c, Y_m = Y_c, Z_m = Z_c }
position 2 "Turned" { X_m = -X_c, Y_m = -Y_c, Z_m = Z_c }
position 3 "Normal Z" { X_m = -Z_c, Y_m = -Y_c, Z_m = -X_c }
position 4 "Turned Z" { X_m = -Z_c, Y_m = Y_c, Z_m = X_c }
program LIN.MAG linearity { axes X_c Y_c Z_c; levels ±2000 nT to ±10000 nT step 4000 nT; dwell 6 s, zero between }
program OFF.MAG offset { visit 1, 2, 3, 4; dwell 15 s }
program FREQ.MAG frequency { axis Y_c; peak_to_peak 10000 nT; dwell 8 s; frequencies [3 Hz, 2 Hz, 1 Hz, 0.5 Hz, 0.25 Hz] }
day 2014-01-10 {
    position 1
    data {
        '14-01-10\10-00-00.CCR'  LIN.MAG
        '14-01-10\11-00-00.CCR'  OFF.MAG
        '14-01-10\12-00-00.CCR'  FREQ.MAG
    }
}
linear lin "Linear" { file '14-01-10\10-00-00.CCR'; offset_trend order 2; settle 1 s }
offset off "Offset" { file '14-01-10\11-00-00.CCR'; pairs x 1/2, y 1/2, z 3/4 }
frequency ac "Frequency" { file '14-01-10\12-00-00.CCR'; elevation 45 deg azimuth 126 deg field Y_c; corner fit }
"#;

const FILES: [&str; 3] = [
    "14-01-10/10-00-00.CCR.csv",
    "14-01-10/11-00-00.CCR.csv",
    "14-01-10/12-00-00.CCR.csv",
];

/// The campaign, its plan, and the pristine files, made once.
struct Fixture {
    text: String,
    plan: fluxcamp::plan::Plan,
    files: [String; 3],
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let twin = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_m1_fm.twin.toml");
        let text = CAMPAIGN.replace("TWIN", &twin.display().to_string());
        let checked = check(text.as_bytes());
        assert!(!checked.has_errors(), "{:?}", checked.diagnostics);
        let plan = fluxcamp::plan::lower(&checked.campaign.unwrap()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let truth =
            fluxcamp::data::twin::TwinTruth::from_toml(&std::fs::read_to_string(&twin).unwrap())
                .unwrap();
        let planned = fluxcamp::interpret::simulate::setups_to_simulate(&plan, &truth, false);
        let root = DataRoot::new(dir.path());
        let written = fluxcamp::interpret::simulate::simulate_files(
            &truth,
            &planned.setups,
            1,
            &root,
            &Silent,
        );
        assert!(written.iter().all(Result::is_ok), "{written:?}");
        let files = FILES.map(|f| std::fs::read_to_string(dir.path().join(f)).unwrap());
        Fixture { text, plan, files }
    })
}

/// Values a broken or hostile recorder could write in a field.
const VALUES: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-320",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "",
    "x",
    "0",
    "-0",
    "1e9",
    "-1e9",
    "99999999999999999999",
    "-273.16",
    "1e5",
    "0x10",
    "1,5",
    " 7 ",
    "1e",
    "--1",
    "+5",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// A field of a data row replaced.
    Field(Index, Index, usize),
    /// A line deleted.
    Delete(Index),
    /// A line repeated.
    Repeat(Index),
    /// Two lines swapped.
    Swap(Index, Index),
    /// The file cut.
    Truncate(Index),
    /// Bytes inserted.
    Insert(Index, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        6 => (any::<Index>(), any::<Index>(), 0..VALUES.len()).prop_map(|(r, c, v)| Mutation::Field(r, c, v)),
        2 => any::<Index>().prop_map(Mutation::Delete),
        2 => any::<Index>().prop_map(Mutation::Repeat),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        1 => (any::<Index>(), prop::collection::vec(any::<u8>(), 1..6)).prop_map(|(i, b)| Mutation::Insert(i, b)),
    ]
}

fn apply(text: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header = lines.iter().position(|l| !l.starts_with('#')).unwrap_or(0);
    let mut tail: Vec<u8> = Vec::new();
    for m in mutations {
        if lines.len() <= header + 1 {
            break;
        }
        let rows = header + 1..lines.len();
        match m {
            Mutation::Field(r, c, v) => {
                let row = rows.start + r.index(rows.len());
                let mut fields: Vec<String> = lines[row].split(',').map(str::to_string).collect();
                let k = c.index(fields.len());
                fields[k] = VALUES[*v].to_string();
                lines[row] = fields.join(",");
            }
            Mutation::Delete(i) => {
                lines.remove(i.index(lines.len()));
            }
            Mutation::Repeat(i) => {
                let at = i.index(lines.len());
                let line = lines[at].clone();
                lines.insert(at, line);
            }
            Mutation::Swap(a, b) => {
                let (a, b) = (a.index(lines.len()), b.index(lines.len()));
                lines.swap(a, b);
            }
            Mutation::Truncate(i) => lines.truncate(header + 1 + i.index(rows.len())),
            Mutation::Insert(i, bytes) => {
                let at = i.index(lines.len());
                lines[at] = format!("{}{}", lines[at], String::from_utf8_lossy(bytes));
                tail = bytes.clone();
            }
        }
    }
    let mut out = lines.join("\n").into_bytes();
    out.push(b'\n');
    out.extend(tail.iter().filter(|b| **b == 0xff));
    out
}

fn cases() -> u32 {
    if let Some(n) = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        return n;
    }
    if cfg!(debug_assertions) { 30 } else { 300 }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_files_fail_cleanly_and_never_give_a_non_finite_number(
        which in 0..3usize,
        mutations in prop::collection::vec(mutation(), 1..5)
    ) {
        let fixture = fixture();
        let dir = tempfile::tempdir().unwrap();
        for (k, file) in FILES.iter().enumerate() {
            let path: PathBuf = dir.path().join(file);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            let bytes = if k == which {
                apply(&fixture.files[k], &mutations)
            } else {
                fixture.files[k].clone().into_bytes()
            };
            std::fs::write(&path, bytes).unwrap();
        }
        let started = Instant::now();
        let path = dir.path().join(FILES[which]);
        let mapping: AxisMapping = "X_m=X_c,Y_m=Y_c,Z_m=Z_c".parse().unwrap();
        // Each analysis gives a result or an error; a result must hold finite numbers only.
        use fluxcamp::results::{FrequencyResult, LinearResult, OffsetResult};
        let bad: Option<String> = match which {
            0 => analyse::linear(&path, 1.0, &mapping.r_nom().unwrap(), &LinearOptions::default())
                .ok()
                .and_then(|fit| first_non_finite(&LinearResult::new("l", "f", None, &fit))),
            1 => {
                let mappings: BTreeMap<i64, nalgebra::Matrix3<f64>> = [
                    "X_m=X_c,Y_m=Y_c,Z_m=Z_c",
                    "X_m=-X_c,Y_m=-Y_c,Z_m=Z_c",
                    "X_m=-Z_c,Y_m=-Y_c,Z_m=-X_c",
                    "X_m=-Z_c,Y_m=Y_c,Z_m=X_c",
                ]
                .iter()
                .enumerate()
                .map(|(k, m)| {
                    let mapping: AxisMapping = m.parse().unwrap();
                    (k as i64 + 1, mapping.r_nom().unwrap())
                })
                .collect();
                let pairs = [
                    OffsetPair { normal: 1, turned: 2 },
                    OffsetPair { normal: 1, turned: 2 },
                    OffsetPair { normal: 3, turned: 4 },
                ];
                analyse::offset(&path, 1.0, &pairs, &mappings, &OffsetOptions::default())
                    .ok()
                    .and_then(|fit| first_non_finite(&OffsetResult::new("o", "f", &fit)))
            }
            _ => {
                let options = FrequencyOptions {
                    nominal_rate_hz: Some(10.0),
                    ..FrequencyOptions::default()
                };
                analyse::frequency(&path, 1.0, &options)
                    .ok()
                    .and_then(|fit| first_non_finite(&FrequencyResult::new("a", "f", &fit)))
            }
        };
        prop_assert_eq!(bad, None, "the analysis of a mutated file gave a non-finite number");
        let source = DataRoot::new(dir.path()).with_declared_positions([1, 2, 3, 4].into());
        let run = execute(&fixture.plan, fixture.text.as_bytes(), &source, None, &Silent);
        prop_assert_eq!(first_non_finite(&run.results), None, "a non-finite number in the results");
        prop_assert!(run.computed() + run.results.failures.len() >= 3);
        prop_assert!(!run.report_html.is_empty());
        prop_assert!(started.elapsed() < Duration::from_secs(20), "a case took {:?}", started.elapsed());
    }
}
