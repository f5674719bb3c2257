//! Throughput of the linear calibration (fit of Φ and B^or, decomposition, residuals and block
//! statistics) on one 30-minute LIN file of 18 000 samples, on one core.
//!
//! `cargo bench --bench linear_fit` prints the time per file and the throughput in samples
//! per second (criterion's `thrpt`, in Melem/s). Target: ≥ 50 million samples/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fluxcamp::engine::{LinearOptions, calibrate_linear};
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;

fn bench_linear_fit(c: &mut Criterion) {
    let mut program = common::lin_program(24.0);
    program.push((48.0, Vector3::zeros()));
    let r_nom = Matrix3::identity();
    let samples = common::simulate(
        &program,
        &common::mascot_like_phi(),
        &r_nom,
        |t| common::quadratic_b_or(t, 1800.0),
        1,
    );
    assert_eq!(samples.len(), 18_000);
    let options = LinearOptions::default();
    let mut group = c.benchmark_group("linear_fit");
    group.throughput(Throughput::Elements(samples.len() as u64));
    group.bench_function("18000_samples_trend_2", |b| {
        b.iter(|| calibrate_linear(black_box(&samples), &r_nom, &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_linear_fit);
criterion_main!(benches);
