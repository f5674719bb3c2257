//! `fluxcamp apply` on a mission-sized file, against the scripts a scientist would write.
//!
//! The bench runs MASCOT on the twin for its calibration files, then writes one long
//! measurement file from the twin's 30-minute LIN file: its rows repeated with time running
//! on, and a sensor temperature that changes once a second (a 1 Hz housekeeping channel at
//! the 10 Hz field rate) along a triangle from −40 to 60 °C, every value another (all its
//! digits), so the combined calibration meets a new temperature every ten samples. It then times whole processes under `/usr/bin/time`
//! (median of `FLUXCAMP_BENCH_REPEATS`, default 3, and the highest peak memory):
//!
//! - `apply` of a step's file, and of `calibration.toml`, to CSV; and of the step's file to CDF;
//! - the peers of `scripts/peers/apply_peer.py` where Python has polars and numpy: one polars
//!   lazy query streamed to CSV (`linear-lazy`), and numpy on the combined calibration
//!   (`instrument`, run once: it is slow);
//! - `apply calibration.toml` on a tenth of the file with a new temperature at every sample,
//!   the case where nothing can be reused from one sample to the next.
//!
//! `cargo bench --bench apply` writes a file of `FLUXCAMP_BENCH_APPLY_MB` MB (default 1000)
//! and prints MB/s of input, peak memory and the ratios to the peers. Without `--bench` (as
//! `cargo test --benches` runs it) it checks on 2 MB that both applications run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use fluxcamp::data::decimal::push_shortest;

fn fluxcamp() -> &'static str {
    env!("CARGO_BIN_EXE_fluxcamp")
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

/// Writes the long file to `path` with about `bytes` bytes; a new temperature every
/// `samples_per_temperature` samples. Returns the bytes written.
fn long_file(lin: &Path, path: &Path, bytes: u64, samples_per_temperature: u64) -> u64 {
    let measurement = fluxcamp::data::read_measurement_file(lin).expect("the twin's LIN file");
    let s = &measurement.samples;
    let mut out = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path).unwrap());
    let mut row = Vec::with_capacity(256);
    writeln!(out, "# start_utc: 2014-01-10T17:37:32Z").unwrap();
    writeln!(out, "t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil").unwrap();
    let mut written = 0u64;
    let mut j = 0u64;
    // The triangle's period, in samples: about five of them over the file.
    let period = (bytes / 80 / 5).max(2) as f64;
    let mut temperature_c = 0.0;
    while written < bytes {
        let i = (j % s.len() as u64) as usize;
        if j.is_multiple_of(samples_per_temperature) {
            let phase = (j as f64 / period).fract();
            let triangle = 1.0 - (2.0 * phase - 1.0).abs();
            temperature_c = -40.0 + 100.0 * triangle;
        }
        row.clear();
        push_shortest(&mut row, j as f64 / 10.0);
        for v in s.field_nt[i].iter().chain(s.raw_ent[i].iter()) {
            row.push(b',');
            push_shortest(&mut row, *v);
        }
        for v in [temperature_c, s.t_coil_c[i]] {
            row.push(b',');
            push_shortest(&mut row, v);
        }
        row.push(b'\n');
        out.write_all(&row).unwrap();
        written += row.len() as u64;
        j += 1;
    }
    out.flush().unwrap();
    written
}

/// One timed process: wall time \[s\] and peak resident memory \[MiB\].
#[derive(Clone, Copy)]
struct Timing {
    wall_s: f64,
    peak_mib: f64,
}

/// Runs `program args` under `/usr/bin/time` `repeats` times (removing `out` before each),
/// and returns the median wall time and the highest peak.
fn timed(program: &str, args: &[&str], out: &Path, repeats: usize) -> Timing {
    let mut walls = Vec::new();
    let mut peak_kb = 0u64;
    for _ in 0..repeats {
        let _ = std::fs::remove_file(out);
        let output = checked(
            Command::new("/usr/bin/time")
                .args(["-f", "%e %M", program])
                .args(args),
            program,
        );
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap();
        let mut fields = last.split_whitespace();
        walls.push(fields.next().unwrap().parse::<f64>().unwrap());
        peak_kb = peak_kb.max(fields.next().unwrap().parse().unwrap());
    }
    walls.sort_by(f64::total_cmp);
    Timing {
        wall_s: walls[walls.len() / 2],
        peak_mib: peak_kb as f64 / 1024.0,
    }
}

/// Whether Python has what the peers need.
fn peers_available() -> bool {
    Command::new("python3")
        .args(["-c", "import polars, numpy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn peer_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/peers/apply_peer.py")
}

fn main() {
    let benchmarking = std::env::args().skip(1).any(|a| a == "--bench");
    let megabytes: u64 = match std::env::var("FLUXCAMP_BENCH_APPLY_MB") {
        Ok(v) => v
            .parse()
            .expect("FLUXCAMP_BENCH_APPLY_MB: a whole number of MB"),
        Err(_) if benchmarking => 1000,
        Err(_) => 2,
    };
    let repeats: usize = std::env::var("FLUXCAMP_BENCH_REPEATS")
        .ok()
        .map_or(if benchmarking { 3 } else { 1 }, |v| {
            v.parse().expect("FLUXCAMP_BENCH_REPEATS: a whole number")
        });
    assert!(
        Path::new("/usr/bin/time").exists(),
        "the bench measures peak memory with /usr/bin/time (Debian: apt install time)"
    );
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let campaign = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_2014.camp");
    let run = root.join("run");
    checked(
        Command::new(fluxcamp())
            .arg("run")
            .arg(&campaign)
            .arg("--out")
            .arg(&run),
        "fluxcamp run",
    );
    let data = root.join("data");
    checked(
        Command::new(fluxcamp())
            .arg("simulate")
            .arg(&campaign)
            .arg("--only-analysed")
            .arg("--out")
            .arg(&data),
        "fluxcamp simulate",
    );
    let lin = data.join("14-01-10").join("17-37-32.CCR.csv");
    let step = run.join("parameters/PARAMETER_LIN__14-01-10_17-37-32.toml");
    let combined = run.join("calibration.toml");
    let input = root.join("long.csv");
    let input_bytes = long_file(&lin, &input, megabytes * 1_000_000, 10);
    let every = root.join("every.csv");
    let every_bytes = long_file(&lin, &every, (megabytes * 100_000).max(1_000_000), 1);
    let mb = |bytes: u64| bytes as f64 / 1e6;
    println!(
        "apply/mascot_2014: {:.0} MB of input ({:.1} M samples), median of {repeats}",
        mb(input_bytes),
        input_bytes as f64 / 80.0 / 1e6
    );
    let out = root.join("out.csv");
    let cdf = root.join("out.cdf");
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let report = |what: &str, t: Timing, bytes: u64| {
        println!(
            "  {what:<44} {:>7.2} s  {:>7.0} MB/s  {:>8.1} MiB peak",
            t.wall_s,
            mb(bytes) / t.wall_s,
            t.peak_mib
        );
        t
    };
    let apply = |calibration: &Path, input: &Path, output: &Path| {
        timed(
            fluxcamp(),
            &["apply", &s(calibration), &s(input), "--out", &s(output)],
            output,
            repeats,
        )
    };
    let linear = report(
        "fluxcamp apply step file → CSV",
        apply(&step, &input, &out),
        input_bytes,
    );
    let instrument = report(
        "fluxcamp apply calibration.toml → CSV",
        apply(&combined, &input, &out),
        input_bytes,
    );
    report(
        "fluxcamp apply step file → CDF",
        apply(&step, &input, &cdf),
        input_bytes,
    );
    report(
        "fluxcamp apply calibration.toml, T every sample",
        apply(&combined, &every, &out),
        every_bytes,
    );
    if !benchmarking {
        return;
    }
    if !peers_available() {
        println!("  peers not run: python3 has no polars and numpy (pip install polars numpy)");
        return;
    }
    let peer = |kind: &str, calibration: &Path, repeats: usize| {
        timed(
            "python3",
            &[
                &s(&peer_script()),
                kind,
                &s(calibration),
                &s(&input),
                &s(&out),
            ],
            &out,
            repeats,
        )
    };
    let lazy = report(
        "peer: polars lazy query streamed (linear-lazy)",
        peer("linear-lazy", &step, repeats),
        input_bytes,
    );
    let numpy = report(
        "peer: polars + numpy (instrument), once",
        peer("instrument", &combined, 1),
        input_bytes,
    );
    println!(
        "  step file: {:.2}× the lazy polars query; calibration.toml: {:.2}× the numpy peer",
        lazy.wall_s / linear.wall_s,
        numpy.wall_s / instrument.wall_s
    );
}
