//! The whole `fluxcamp run campaigns/mascot_2014.camp`: check, plan, simulate every measurement
//! file with the digital twin, analyse all 36 steps and write every output, in process through
//! `fluxcamp::cli::run::run_to` on rayon's default pool (one worker per core).
//!
//! `cargo bench --bench run` does one warm-up and then 7 timed runs predicting afresh
//! (`--no-cache`) and 7 with the prediction in a cache (a temporary FLUXCAMP_CACHE_DIR the
//! warm-up filled), and prints:
//! - the minimum, median and maximum wall time [s] of each (targets ≤ 1.5 s afresh and
//!   ≤ 0.2 s from the cache on 2 cores), and of 7 runs of the binary as its own process from
//!   the cache (start and exit included),
//! - the `timings:` line of each median run,
//! - the peak resident memory of the bench process, `VmHWM` from `/proc/self/status`,
//!   (target ≤ 300 MB; "unavailable" off Linux),
//! - the peak resident memory of the `fluxcamp` binary doing the same run as its own process,
//!   measured with `/usr/bin/time -f %M` (skipped with a message when that is missing).
//!
//! Each run writes to a fresh directory under a temporary directory and must exit 0. The targets
//! are printed beside the figures, not asserted. Arguments other than `--bench` are ignored.
//! Without `--bench` (as `cargo test --benches` runs it) it does one run as a smoke test.

use fluxcamp::cli::run::{RunArgs, run_to};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const TIMED_RUNS: usize = 7;
const TARGET_WALL_S: f64 = 1.5;
const TARGET_CACHED_WALL_S: f64 = 0.2;
const TARGET_PEAK_MB: f64 = 300.0;

fn campaign() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_2014.camp")
}

/// One in-process run into `out`, with the prediction's cache or without: its wall time [s]
/// and everything it reported.
fn run_once(out: &Path, cached: bool) -> (f64, String) {
    let args = RunArgs {
        campaign: campaign(),
        data: None,
        twin: None,
        seed: 2014,
        out: Some(out.to_path_buf()),
        jobs: None,
        timings: true,
        pdf: false,
        format: fluxcamp::cli::run::RunFormat::Text,
        no_cache: !cached,
    };
    let mut report = Vec::new();
    let started = Instant::now();
    let status = run_to(&args, &mut report);
    let wall_s = started.elapsed().as_secs_f64();
    let report = String::from_utf8_lossy(&report).into_owned();
    assert_eq!(status, 0, "fluxcamp run exited {status}:\n{report}");
    (wall_s, report)
}

/// The `VmHWM` (peak resident set) of this process [kB], if `/proc` has it.
fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Peak resident memory [kB] in MB (10^6 bytes).
fn mb(kb: u64) -> f64 {
    kb as f64 * 1024.0 / 1e6
}

fn verdict(ok: bool) -> &'static str {
    if ok { "meets" } else { "MISSES" }
}

/// The peak resident set [kB] of the binary doing the same run as its own process.
fn process_peak_rss_kb(out: &Path) -> Result<u64, String> {
    let time = Path::new("/usr/bin/time");
    if !time.exists() {
        return Err("/usr/bin/time is missing (Debian package `time`)".into());
    }
    let output = Command::new(time)
        .args(["-f", "%M", env!("CARGO_BIN_EXE_fluxcamp"), "run"])
        .arg(campaign())
        .arg("--out")
        .arg(out)
        .output()
        .map_err(|e| format!("cannot start /usr/bin/time: {e}"))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        return Err(format!("fluxcamp run exited {}:\n{stderr}", output.status));
    }
    let last = stderr.lines().rev().find(|l| !l.trim().is_empty());
    last.and_then(|l| l.trim().parse().ok())
        .ok_or_else(|| format!("no peak figure at the end of /usr/bin/time's output:\n{stderr}"))
}

fn main() {
    let benchmarking = std::env::args().skip(1).any(|a| a == "--bench");
    let dir = tempfile::tempdir().expect("temporary directory");
    if !benchmarking {
        let (wall_s, _) = run_once(&dir.path().join("smoke"), false);
        println!("run/mascot_2014: one run (smoke test, no --bench) in {wall_s:.3} s: ok");
        return;
    }

    let workers = rayon::current_num_threads();
    println!(
        "run/mascot_2014: the whole campaign in process, {workers} workers, 1 warm-up + {TIMED_RUNS} timed runs"
    );
    // SAFETY: no other thread runs yet (rayon's pool starts with the first run).
    unsafe { std::env::set_var("FLUXCAMP_CACHE_DIR", dir.path().join("cache")) };
    run_once(&dir.path().join("warm-up"), true);
    for (cached, target) in [(false, TARGET_WALL_S), (true, TARGET_CACHED_WALL_S)] {
        let mut runs: Vec<(f64, String)> = (0..TIMED_RUNS)
            .map(|i| run_once(&dir.path().join(format!("run-{cached}-{i}")), cached))
            .collect();
        runs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (min, max) = (runs[0].0, runs[runs.len() - 1].0);
        let (median, median_report) = &runs[runs.len() / 2];
        let what = if cached {
            "prediction from the cache"
        } else {
            "predicted afresh"
        };
        println!(
            "  wall, {what}: min {min:.3} s, median {median:.3} s, max {max:.3} s (target ≤ {target} s on 2 cores: median {})",
            verdict(*median <= target)
        );
        match median_report.lines().find(|l| l.starts_with("timings:")) {
            Some(line) => println!("    median run {line}"),
            None => println!("    median run printed no timings: line"),
        }
    }
    let mut process: Vec<f64> = (0..TIMED_RUNS)
        .map(|i| {
            let started = Instant::now();
            let status = Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
                .arg("run")
                .arg(campaign())
                .arg("--out")
                .arg(dir.path().join(format!("process-{i}")))
                .stderr(std::process::Stdio::null())
                .status()
                .expect("start fluxcamp");
            assert!(status.success(), "fluxcamp run exited {status}");
            started.elapsed().as_secs_f64()
        })
        .collect();
    process.sort_by(f64::total_cmp);
    println!(
        "  wall of `fluxcamp run` as its own process, prediction from the cache: min {:.3} s, median {:.3} s, max {:.3} s (target ≤ {TARGET_CACHED_WALL_S} s: median {})",
        process[0],
        process[TIMED_RUNS / 2],
        process[TIMED_RUNS - 1],
        verdict(process[TIMED_RUNS / 2] <= TARGET_CACHED_WALL_S)
    );
    match peak_rss_kb() {
        Some(kb) => println!(
            "  peak resident memory of the bench process (VmHWM): {:.1} MB ({kb} kB) (target ≤ {TARGET_PEAK_MB} MB: {})",
            mb(kb),
            verdict(mb(kb) <= TARGET_PEAK_MB)
        ),
        None => println!("  peak resident memory of the bench process (VmHWM): unavailable"),
    }
    match process_peak_rss_kb(&dir.path().join("process")) {
        Ok(kb) => println!(
            "  peak resident memory of `fluxcamp run` as its own process (/usr/bin/time %M): {:.1} MB ({kb} kB) (target ≤ {TARGET_PEAK_MB} MB: {})",
            mb(kb),
            verdict(mb(kb) <= TARGET_PEAK_MB)
        ),
        Err(why) => {
            println!("  peak resident memory of `fluxcamp run` as its own process: skipped: {why}")
        }
    }
}
