//! Reading and simulating measurement files, on one core.
//!
//! `cargo bench --bench measurement_io` prints the reader's throughput in bytes per second
//! (criterion's `thrpt`, MiB/s or GiB/s) for one 30-minute LIN file of 18 000 rows written by
//! the twin, the time the twin takes to simulate that file, and the time of the whole
//! `simulate --only-analysed` of the MASCOT campaign. Targets: reading ≥ 200 MB/s, the
//! campaign ≤ 2 s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fluxcamp::data::twin::{FieldProgram, MeasurementSetup, Orientation, TwinTruth, simulate};
use fluxcamp::data::{Measurement, read_measurement_sized, write_measurement};
use fluxcamp::engine::CoilAxis;
use nalgebra::Matrix3;
use std::collections::BTreeMap;
use std::hint::black_box;

fn lin_setup() -> MeasurementSetup {
    MeasurementSetup {
        file: "14-01-10\\17-37-32.CCR".into(),
        program: FieldProgram::Linearity {
            axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
            levels_nt: (0..6).map(|j| 1000.0 + 2000.0 * j as f64).collect(),
            both_signs: true,
            dwell_s: 24.66,
            zero_between: true,
        },
        orientation: Orientation {
            position: Some("1".into()),
            coil_to_sensor: Matrix3::identity(),
        },
        positions: BTreeMap::new(),
        start_s: 0.0,
        sensor_temperature_c: (16.6, 16.6),
        coil_temperature_c: None,
    }
}

fn bench(c: &mut Criterion) {
    let truth = TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    let setup = lin_setup();
    let samples = simulate(&truth, &setup, 1).unwrap();
    let measurement = Measurement {
        metadata: vec![("program".into(), "LIN11000XYZ.MAG".into())],
        samples,
        ignored_columns: vec![],
    };
    let mut bytes = Vec::new();
    write_measurement(&measurement, &mut bytes).unwrap();
    let rows = measurement.samples.len();

    let mut group = c.benchmark_group("measurement_io");
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.bench_function(format!("read_{rows}_rows"), |b| {
        // As a file is read: its size known, so the samples are given their room at once.
        let options = fluxcamp::data::ReadOptions::default();
        let size = Some(bytes.len() as u64);
        b.iter(|| {
            read_measurement_sized(black_box(bytes.as_slice()), "bench.csv", &options, size)
                .unwrap()
        })
    });
    group.bench_function(format!("write_{rows}_rows"), |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(bytes.len());
            write_measurement(black_box(&measurement), &mut out).unwrap();
            out
        })
    });
    group.finish();

    let mut group = c.benchmark_group("twin");
    group.throughput(Throughput::Elements(rows as u64));
    group.bench_function("simulate_lin_file", |b| {
        b.iter(|| simulate(black_box(&truth), &setup, 1).unwrap())
    });
    group.finish();

    // The whole `fluxcamp simulate campaigns/mascot_2014.camp --only-analysed`: check the
    // campaign, set up, simulate and write the 33 files (target ≤ 2 s).
    let out = tempfile::tempdir().unwrap();
    let args = fluxcamp::cli::simulate::SimulateArgs {
        campaign: "campaigns/mascot_2014.camp".into(),
        twin: None,
        out: out.path().to_path_buf(),
        seed: 2014,
        only_analysed: true,
        // Every iteration writes the same files again.
        force: true,
        format: fluxcamp::data::measurement::MeasurementFormat::Csv,
    };
    let mut group = c.benchmark_group("simulate_command");
    group.sample_size(10);
    group.bench_function("mascot_2014_only_analysed", |b| {
        b.iter(|| {
            let mut log = Vec::new();
            assert_eq!(fluxcamp::cli::simulate::run_to(&args, &mut log), 0);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
