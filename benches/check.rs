//! Benchmarks of the campaign front end.
//!
//! - `check/mascot_2014`: the whole check of `campaigns/mascot_2014.camp`, in process.
//! - `parse/generated_10MB`, `check/generated_10MB`: a generated campaign of about 10 MB, with
//!   throughput; the parse rate is also printed in MB/s (target ≥ 20 MB/s).
//! - `process/fluxcamp_check_mascot`: the whole `fluxcamp check campaigns/mascot_2014.camp`
//!   process, spawned (target ≤ 20 ms). Skipped with a message if the binary has no `check`.
//! - `render/20000_diagnostics`: a campaign with 20 000 diagnostics rendered for people and as
//!   JSON; the wall time of each is printed (target < 1 s).
//!
//! Run with `cargo bench --bench check`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const MASCOT: &str = include_str!("../campaigns/mascot_2014.camp");

/// A valid campaign of at least `bytes` bytes: one day per calendar day from 2000-01-01, each
/// with 96 linear runs and one analysis step.
fn generated_campaign(bytes: usize) -> String {
    let mut s = String::with_capacity(bytes + 4096);
    s.push_str(
        "campaign \"generated\" { source twin 'generated.twin.toml' }\n\
         instrument { phase x 104 y 107 z 109; channel T59 sensor }\n\
         position 1 \"Standard Alignment\" { X_m = X_c, Y_m = Y_c, Z_m = Z_c; elevation 0 deg azimuth 180 deg }\n\
         program LIN11000XYZ.MAG linearity { axes X_c Y_c Z_c; levels ±1000 nT to ±11000 nT step 2000 nT; dwell 25 s, zero between }\n\
         defaults linear { offset_trend order 2; settle 1 s; field_source SOLARTRON; coil_correction on; earthfield dynamic }\n",
    );
    let (mut y, mut m, mut d) = (2000u32, 1u32, 1u32);
    let mut n = 0usize;
    while s.len() < bytes {
        let yy = y % 100;
        s.push_str(&format!("day {y:04}-{m:02}-{d:02} {{\n    position 1\n    at 07:40 thermistors T59 20.5 °C\n    data {{\n"));
        for k in 0..96u32 {
            let (hh, mm) = (k / 4, (k % 4) * 15);
            s.push_str(&format!(
                "        '{yy:02}-{m:02}-{d:02}\\{hh:02}-{mm:02}-00.CCR'  LIN11000XYZ.MAG  \"run {k}\"\n"
            ));
        }
        s.push_str("    }\n}\n");
        s.push_str(&format!(
            "linear dc_{n} \"generated\" {{ file '{yy:02}-{m:02}-{d:02}\\12-00-00.CCR' }}\n"
        ));
        n += 1;
        d += 1;
        if d > 28 {
            d = 1;
            m += 1;
            if m > 12 {
                m = 1;
                y += 1;
            }
        }
    }
    s
}

fn mascot(c: &mut Criterion) {
    c.bench_function("check/mascot_2014", |b| {
        b.iter(|| fluxcamp::check::check(black_box(MASCOT.as_bytes())))
    });
}

fn generated(c: &mut Criterion) {
    let text = generated_campaign(10 * 1024 * 1024);
    let checked = fluxcamp::check::check(text.as_bytes());
    assert!(!checked.has_errors(), "{:?}", checked.diagnostics.first());

    // The best of several runs: the figure a quiet machine gives, robust to other load.
    let best = (0..7)
        .map(|_| {
            let start = Instant::now();
            black_box(
                fluxcamp::syntax::parse::parse(black_box(&text))
                    .map(|s| s.len())
                    .unwrap_or(0),
            );
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    let mb = text.len() as f64 / 1e6;
    println!(
        "parse of a generated {mb:.1} MB campaign: {:.1} ms, {:.1} MB/s (best of 7; target >= 20 MB/s)",
        best * 1e3,
        mb / best
    );

    let mut group = c.benchmark_group("generated_10MB");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(12));
    group.bench_function("parse", |b| {
        b.iter(|| fluxcamp::syntax::parse::parse(black_box(&text)))
    });
    group.bench_function("check", |b| {
        b.iter(|| fluxcamp::check::check(black_box(text.as_bytes())))
    });
    group.finish();
}

fn process(c: &mut Criterion) {
    let exe = env!("CARGO_BIN_EXE_fluxcamp");
    let camp = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/mascot_2014.camp");
    let run = || Command::new(exe).arg("check").arg(&camp).output();
    let works = run().is_ok_and(|o| {
        o.status.code() == Some(0) && String::from_utf8_lossy(&o.stderr).contains(": ok: ")
    });
    if !works {
        println!(
            "process/fluxcamp_check_mascot: skipped, `{exe} check` is not wired to the command line yet"
        );
        return;
    }
    let runs = 50;
    let start = Instant::now();
    for _ in 0..runs {
        let _ = black_box(run().map(|o| o.status));
    }
    let per = start.elapsed().as_secs_f64() / f64::from(runs);
    println!(
        "fluxcamp check campaigns/mascot_2014.camp: {:.1} ms per process (target <= 20 ms)",
        per * 1e3
    );
    c.bench_function("process/fluxcamp_check_mascot", |b| {
        b.iter(|| black_box(run()))
    });
}

/// A campaign of one day whose data table lists `rows` files of the next day: one
/// `camp::data::wrong_day` diagnostic per row.
fn many_diagnostics(rows: usize) -> String {
    let mut s = String::from(
        "campaign \"many\" { source twin 't.twin.toml' }\nprogram NULL.MAG zero_field\nday 2014-01-10 {\n    data {\n",
    );
    for k in 0..rows {
        let (h, m, sec) = (k / 3600 % 24, k / 60 % 60, k % 60);
        s.push_str(&format!(
            "        '14-01-11\\{h:02}-{m:02}-{sec:02}.CCR'  NULL.MAG  \"row {k}\"\n"
        ));
    }
    s.push_str("    }\n}\n");
    s
}

fn render(c: &mut Criterion) {
    use fluxcamp::diagnostic::render::{Renderer, Style};
    let text = many_diagnostics(20_000);
    let checked = fluxcamp::check::check(text.as_bytes());
    let n = checked.diagnostics.len();
    assert!(n >= 20_000, "{n} diagnostics");
    let time = |f: &dyn Fn() -> usize| {
        (0..3)
            .map(|_| {
                let start = Instant::now();
                black_box(f());
                start.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let human = time(&|| {
        let renderer = Renderer::new("many.camp", &text);
        checked
            .diagnostics
            .iter()
            .map(|d| renderer.human(d, Style::default()).len())
            .sum()
    });
    let json = time(&|| {
        let renderer = Renderer::new("many.camp", &text);
        checked
            .diagnostics
            .iter()
            .map(|d| renderer.json(d).to_string().len())
            .sum()
    });
    println!(
        "render of {n} diagnostics: human {:.0} ms, JSON {:.0} ms (best of 3; target < 1 s each)",
        human * 1e3,
        json * 1e3
    );
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.bench_function("20000_diagnostics_json", |b| {
        b.iter(|| {
            let renderer = Renderer::new("many.camp", &text);
            checked
                .diagnostics
                .iter()
                .map(|d| renderer.json(d).to_string().len())
                .sum::<usize>()
        })
    });
    group.finish();
}

criterion_group!(benches, mascot, generated, process, render);
criterion_main!(benches);
