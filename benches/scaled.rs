//! The MASCOT campaign with 1×, 10× and 100× its data, so that growth in time and memory shows.
//!
//! Each scale `k` is the same campaign and twin with every sample rate multiplied by `k` (the
//! instrument's declared 10 Hz, the twin's nominal and true clock, and its per-run rates): every
//! file spans the same time and holds `k` times the samples, so each analysis does `k` times the
//! work on the same field programs. The bench writes the twin's files with `fluxcamp simulate`
//! (not timed), then times `fluxcamp run --data` as its own process under `/usr/bin/time` and
//! prints, per scale: the data [GB], wall time [s], time per GB, peak resident memory [MB], and
//! both against the 1× run. The data of a scale are removed before the next one (100× is about
//! 14 GB on disk).
//!
//! `cargo bench --bench scaled` runs 1×, 10× and 100× (about 5 minutes on 2 cores);
//! `FLUXCAMP_BENCH_SCALES=1,10` chooses others. Without `--bench` (as `cargo test --benches`
//! runs it) it checks that the 1× campaign simulates and runs, as a smoke test.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The campaign's one declaration of the instrument's rate, scaled by the bench.
const DECLARED_RATE: &str = "sample_rate 10 Hz";

fn campaigns() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns")
}

/// Multiplies a TOML number (float or integer) by `k`.
fn scaled(value: &toml::Value, k: f64) -> toml::Value {
    match value {
        toml::Value::Float(x) => toml::Value::Float(x * k),
        toml::Value::Integer(n) => toml::Value::Float(*n as f64 * k),
        other => panic!("a rate that is not a number: {other}"),
    }
}

/// Writes the campaign and its twin with every rate multiplied by `k` into `dir`, and returns the
/// campaign's path. Panics where a rate it knows of is missing, rather than bench the wrong thing.
fn scaled_campaign(dir: &Path, k: u32) -> PathBuf {
    let k_f = f64::from(k);
    let campaign = std::fs::read_to_string(campaigns().join("mascot_2014.camp")).unwrap();
    assert_eq!(
        campaign.matches(DECLARED_RATE).count(),
        1,
        "mascot_2014.camp must declare `{DECLARED_RATE}` once"
    );
    let campaign = campaign.replace(DECLARED_RATE, &format!("sample_rate {} Hz", 10 * k));

    let twin_text = std::fs::read_to_string(campaigns().join("mascot_m1_fm.twin.toml")).unwrap();
    let mut twin: toml::Table = twin_text.parse().expect("the twin truth is TOML");
    let recorder = twin["recorder"].as_table_mut().expect("[recorder]");
    recorder["nominal_rate_hz"] = scaled(&recorder["nominal_rate_hz"], k_f);
    let clock = twin["clock"].as_table_mut().expect("[clock]");
    // A polynomial in temperature: every coefficient scales with the rate.
    let rate = clock["true_rate_hz"].as_array_mut().expect("true_rate_hz");
    for c in rate.iter_mut() {
        *c = scaled(c, k_f);
    }
    if let Some(runs) = twin.get_mut("measurement").and_then(|m| m.as_array_mut()) {
        for run in runs.iter_mut().filter_map(|r| r.as_table_mut()) {
            if let Some(rate) = run.get("sample_rate_hz").cloned() {
                run.insert("sample_rate_hz".into(), scaled(&rate, k_f));
            }
        }
    }
    std::fs::write(
        dir.join("mascot_m1_fm.twin.toml"),
        toml::to_string(&twin).unwrap(),
    )
    .unwrap();
    let path = dir.join("mascot_2014.camp");
    std::fs::write(&path, campaign).unwrap();
    path
}

/// Bytes of every file under `dir`.
fn bytes_under(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            let kind = e.file_type().unwrap();
            if kind.is_dir() {
                bytes_under(&e.path())
            } else {
                e.metadata().unwrap().len()
            }
        })
        .sum()
}

fn fluxcamp() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
}

fn checked(command: &mut Command, what: &str) -> std::process::Output {
    let output = command.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        output.status.success(),
        "{what} exited {}:\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// One scale: the data [bytes], the run's wall time [s] and its peak resident memory [kB]
/// where `/usr/bin/time` is there to measure it.
#[derive(Clone, Copy)]
struct Scale {
    k: u32,
    data_bytes: u64,
    wall_s: f64,
    peak_kb: Option<u64>,
}

fn measure(root: &Path, k: u32) -> Scale {
    let dir = root.join(format!("x{k}"));
    std::fs::create_dir_all(&dir).unwrap();
    let campaign = scaled_campaign(&dir, k);
    let data = dir.join("data");
    let simulated = Instant::now();
    checked(
        fluxcamp()
            .arg("simulate")
            .arg(&campaign)
            .arg("--out")
            .arg(&data),
        "fluxcamp simulate",
    );
    let data_bytes = bytes_under(&data);
    eprintln!(
        "  {k}×: simulated {:.2} GB in {:.1} s (not timed)",
        data_bytes as f64 / 1e9,
        simulated.elapsed().as_secs_f64()
    );
    // Outside the campaign's folder, as `run` demands.
    let out = root.join(format!("x{k}-out"));
    let time = Path::new("/usr/bin/time");
    let (wall_s, peak_kb) = if time.exists() {
        let mut command = Command::new(time);
        command
            .args(["-f", "%e %M", env!("CARGO_BIN_EXE_fluxcamp"), "run"])
            .arg(&campaign)
            .arg("--data")
            .arg(&data)
            .arg("--out")
            .arg(&out);
        let output = checked(&mut command, "fluxcamp run --data");
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap();
        let mut fields = last.split_whitespace();
        let wall_s: f64 = fields.next().unwrap().parse().unwrap();
        let peak_kb: u64 = fields.next().unwrap().parse().unwrap();
        (wall_s, Some(peak_kb))
    } else {
        let started = Instant::now();
        checked(
            fluxcamp()
                .arg("run")
                .arg(&campaign)
                .arg("--data")
                .arg(&data)
                .arg("--out")
                .arg(&out),
            "fluxcamp run --data",
        );
        (started.elapsed().as_secs_f64(), None)
    };
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    Scale {
        k,
        data_bytes,
        wall_s,
        peak_kb,
    }
}

fn scales() -> Vec<u32> {
    match std::env::var("FLUXCAMP_BENCH_SCALES") {
        Ok(list) => list
            .split(',')
            .map(|s| {
                s.trim()
                    .parse()
                    .expect("FLUXCAMP_BENCH_SCALES: whole numbers, comma separated")
            })
            .collect(),
        Err(_) => vec![1, 10, 100],
    }
}

fn main() {
    let benchmarking = std::env::args().skip(1).any(|a| a == "--bench");
    let root = tempfile::tempdir().expect("temporary directory");
    if !benchmarking {
        let one = measure(root.path(), 1);
        println!(
            "scaled/mascot_2014: 1× ({:.2} GB) simulated and run (smoke test, no --bench) in {:.2} s: ok",
            one.data_bytes as f64 / 1e9,
            one.wall_s
        );
        return;
    }
    println!("scaled/mascot_2014: `fluxcamp run --data` on the campaign with k× its sample rates");
    println!("  scale    data      wall    per GB     peak memory   wall / 1×   peak / 1×");
    let mut first: Option<Scale> = None;
    for k in scales() {
        let s = measure(root.path(), k);
        let gb = s.data_bytes as f64 / 1e9;
        let peak_mb = s.peak_kb.map(|kb| kb as f64 * 1024.0 / 1e6);
        let base = *first.get_or_insert(s);
        let peak_ratio = match (s.peak_kb, base.peak_kb) {
            (Some(p), Some(b)) => format!("{:.2}", p as f64 / b as f64),
            _ => "—".into(),
        };
        println!(
            "  {:>4}×  {gb:>6.2} GB  {:>6.2} s  {:>6.2} s/GB  {:>9}   {:>8.2}   {:>9}",
            s.k,
            s.wall_s,
            s.wall_s / gb,
            peak_mb.map_or("—".into(), |mb| format!("{mb:.1} MB")),
            s.wall_s / base.wall_s,
            peak_ratio,
        );
    }
}
