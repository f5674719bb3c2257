//! The frequency analysis of one FREQ run (41 frequencies for 60 s each, 41 minutes, made by
//! the twin), on one core. `cargo bench --bench frequency` prints the time per file; target
//! ≤ 50 ms for a 45-minute file.

use criterion::{Criterion, criterion_group, criterion_main};
use fluxcamp::data::twin::{FieldProgram, MeasurementSetup, Orientation, TwinTruth, simulate};
use fluxcamp::engine::CoilAxis;
use fluxcamp::engine::frequency::{FrequencyOptions, analyse_frequency};
use fluxcamp::plan::setups::box_rotation;
use std::collections::BTreeMap;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let truth = TwinTruth::from_toml(include_str!("../campaigns/mascot_m1_fm.twin.toml")).unwrap();
    let frequencies: Vec<f64> = [
        1000.0, 794.0, 631.0, 501.0, 398.0, 316.0, 251.0, 199.0, 158.0, 126.0, 100.0, 79.4, 63.1,
        50.1, 39.8, 31.6, 25.1, 19.9, 15.8, 12.6, 10.0, 7.9, 6.31, 5.01, 3.98, 3.16, 2.51, 1.99,
        1.58, 1.26, 1.0, 0.79, 0.631, 0.501, 0.398, 0.316, 0.251, 0.199, 0.158, 0.126, 0.1,
    ]
    .to_vec();
    // 41 frequencies for 66 s each: 45 minutes.
    let setup = MeasurementSetup {
        file: "14-01-14\\10-32-56.CCR".into(),
        program: FieldProgram::Frequency {
            axis: CoilAxis::Y,
            amplitude_nt: 5000.0,
            frequencies_hz: frequencies,
            dwell_s: 66.0,
        },
        orientation: Orientation {
            position: None,
            coil_to_sensor: box_rotation(45.0, 126.0),
        },
        positions: BTreeMap::new(),
        start_s: 0.0,
        sensor_temperature_c: (40.0, 40.0),
        coil_temperature_c: None,
    };
    let samples = simulate(&truth, &setup, 1).unwrap();
    let options = FrequencyOptions::default();
    c.bench_function(
        &format!("frequency_analysis_{}_samples_45_min", samples.len()),
        |b| b.iter(|| analyse_frequency(black_box(&samples), &options).unwrap()),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
