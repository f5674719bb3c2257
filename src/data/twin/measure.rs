//! One measurement simulated: the samples a recorder writes while a program plays on the
//! instrument, with every effect of the truth, from a random stream seeded by the file name.

use super::noise::stream_seed;
use super::response::{MeasuredResponse, Nonlinearity};
use super::{MeasurementSetup, Orientation, TwinTruth, noise, run_deviation};
use crate::engine::{EngineError, Samples};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Why the twin cannot simulate a measurement.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    /// The program visits a position the setup does not describe.
    #[error("program of {file} visits position {position}, which the setup does not describe")]
    UnknownPosition {
        /// The measurement.
        file: String,
        /// The position.
        position: i64,
    },
    /// The program has no duration.
    #[error("program of {0} is empty: nothing to record")]
    EmptyProgram(String),
    /// The program lasts longer than any recording.
    #[error(
        "program of {file} lasts {duration_s} s, longer than any recording (at most {} s)",
        crate::engine::limits::MAX_PROGRAM_DURATION_S
    )]
    TooLong {
        /// The measurement.
        file: String,
        /// How long it would last \[s\].
        duration_s: f64,
    },
    /// The truth cannot be composed into a transfer matrix.
    #[error("{file}: {source}")]
    Engine {
        /// The measurement.
        file: String,
        /// Why.
        source: EngineError,
    },
}

/// Simulates one measurement: the samples the recorder writes while `setup.program` plays
/// on the instrument described by `truth`.
pub fn simulate(
    truth: &TwinTruth,
    setup: &MeasurementSetup,
    seed: u64,
) -> Result<Samples, TwinError> {
    let engine_error = |source| TwinError::Engine {
        file: setup.file.clone(),
        source,
    };
    let effects = &truth.effects;
    let overrides = truth.measurement(&setup.file);
    let segments = setup.program.segments();
    let duration_s: f64 = segments.iter().map(|s| s.duration_s).sum();
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(TwinError::EmptyProgram(setup.file.clone()));
    }
    if duration_s > crate::engine::limits::MAX_PROGRAM_DURATION_S {
        return Err(TwinError::TooLong {
            file: setup.file.clone(),
            duration_s,
        });
    }
    // A sensor after the first sits at its own temperature, the first's plus its offset.
    let (t_start_c, t_end_c) = (
        setup.sensor_temperature_c.0 + truth.temperature_offset_c,
        setup.sensor_temperature_c.1 + truth.temperature_offset_c,
    );
    let (coil_start_c, coil_end_c) = setup
        .coil_temperature_c
        .unwrap_or((truth.coil.temperature_c, truth.coil.temperature_c));
    let mean_temperature_c = overrides
        .and_then(|o| o.mean_sensor_temperature_c)
        .unwrap_or(0.5 * (t_start_c + t_end_c));
    // Keep the requested mean when an override moves it.
    let temperature_shift = mean_temperature_c - 0.5 * (t_start_c + t_end_c);

    // This run's own deviation of σ and ξ from the polynomials.
    let deviation = run_deviation(truth, &setup.file, seed);
    // The facility's errors of this seed: the applied field off the set one, the
    // thermometer off the sensor, the time base off the set frequencies.
    let facility = truth.facility_draw(seed);
    let applied = facility.map_or(Matrix3::identity(), |f| f.field_matrix);
    let thermometer_c = facility.map_or(0.0, |f| f.thermometer_c);
    let frequency_factor = 1.0 + facility.map_or(0.0, |f| f.timing);
    // Orientation and transfer matrix of every position the program uses.
    let mut inverse_phi: BTreeMap<Option<i64>, (Matrix3<f64>, Matrix3<f64>)> = BTreeMap::new();
    let mut orientation_of =
        |position: Option<i64>| -> Result<(Matrix3<f64>, Matrix3<f64>), TwinError> {
            if let Some(found) = inverse_phi.get(&position) {
                return Ok(*found);
            }
            let orientation = match position {
                None => &setup.orientation,
                Some(id) => setup.positions.get(&id).ok_or(TwinError::UnknownPosition {
                    file: setup.file.clone(),
                    position: id,
                })?,
            };
            let phi = match overrides.and_then(|o| o.phi) {
                Some(rows) if position.is_none() => Matrix3::from_fn(|r, c| rows[r][c]),
                _ => truth
                    .phi_deviating(
                        mean_temperature_c,
                        orientation.position.as_deref(),
                        &deviation,
                    )
                    .map_err(engine_error)?,
            };
            let inverse = phi.try_inverse().ok_or_else(|| {
                engine_error(EngineError::SingularTransfer("the twin's Φ".into()))
            })?;
            let entry = (inverse, orientation.coil_to_sensor);
            inverse_phi.insert(position, entry);
            Ok(entry)
        };

    let true_rate = overrides
        .and_then(|o| o.sample_rate_hz)
        .unwrap_or_else(|| truth.true_rate_at(mean_temperature_c));
    let nominal_rate = truth.recorder.nominal_rate_hz;
    let sampling_rate = if effects.true_clock {
        true_rate
    } else {
        nominal_rate
    };
    let n_samples = (duration_s * sampling_rate).floor() as usize;
    if n_samples > crate::engine::limits::MAX_RECORDING_SAMPLES {
        return Err(TwinError::TooLong {
            file: setup.file.clone(),
            duration_s,
        });
    }

    // Nonlinearity amplitudes: from the truth, or scaled to the printed model residual.
    let nonlinearity = Nonlinearity::for_program(
        &segments,
        &setup.orientation.coil_to_sensor,
        truth.sensor.nonlinearity_full_scale_nt,
    );
    // What the noise leaves in the model residuals: the fit follows each run's slow trend
    // and nothing faster, so the 1/f part counts from the run's length up.
    let step_s = 1.0 / sampling_rate;
    let noise_variance: [f64; 3] = if effects.noise {
        segments.iter().fold([0.0; 3], |sum, s| {
            let v = noise::variance_over(&truth.noise, step_s, duration_s, s.field_nt.norm());
            [0, 1, 2].map(|a| sum[a] + s.duration_s * v[a] / duration_s)
        })
    } else {
        [0.0; 3]
    };
    let nonlinearity_amplitude: [[f64; 3]; 3] = [0, 1, 2].map(|a| {
        if !effects.nonlinearity {
            return [0.0; 3];
        }
        let sensor = &truth.sensor;
        let amplitudes = [
            sensor.nonlinearity_even_nt[a],
            sensor.nonlinearity_cross_nt[a],
            sensor.nonlinearity_odd_nt[a],
        ];
        let rms = nonlinearity.rms(a, amplitudes);
        match overrides.and_then(|o| o.model_error_std_nt) {
            Some(std) if rms > 0.0 => {
                let scale = (std[a] * std[a] - noise_variance[a]).max(0.0).sqrt() / rms;
                amplitudes.map(|x| x * scale)
            }
            _ => amplitudes,
        }
    });
    let response = overrides
        .and_then(|o| o.response.as_deref())
        .and_then(MeasuredResponse::new);

    // Residual field: static plus a slow drift of two sinusoids with seeded phases.
    let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(seed, &setup.file));
    let mut phase_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_d41f_7000_0001);
    let drift_components = &truth.coil.drift_components;
    let drift_phases: Vec<[f64; 3]> = {
        let uniform = rand_distr::Uniform::new(0.0, 2.0 * PI).expect("a valid range");
        // Drawn axis by axis, component by component, as the first twins did.
        let drawn: Vec<Vec<f64>> = (0..3)
            .map(|_| {
                (0..drift_components.len())
                    .map(|_| uniform.sample(&mut phase_rng))
                    .collect()
            })
            .collect();
        (0..drift_components.len())
            .map(|j| [drawn[0][j], drawn[1][j], drawn[2][j]])
            .collect()
    };
    let drift_at = |absolute_s: f64| -> Vector3<f64> {
        if !effects.drift || truth.coil.drift_nt == 0.0 {
            return Vector3::zeros();
        }
        Vector3::from_fn(|axis, _| {
            drift_components
                .iter()
                .zip(&drift_phases)
                .map(|(c, phases)| {
                    c.weight * (2.0 * PI * absolute_s / (c.period_min * 60.0) + phases[axis]).sin()
                })
                .sum::<f64>()
                * truth.coil.drift_nt
        })
    };
    let residual_coil = Vector3::from(truth.coil.residual_nt);
    let mut noise = if effects.noise {
        noise::NoiseSource::new(&truth.noise, step_s, &mut rng)
    } else {
        None
    };
    let mut wander = if effects.true_clock {
        noise::Wander::new(
            truth.clock.wander_hz,
            truth.clock.wander_correlation_s,
            step_s,
            &mut rng,
        )
    } else {
        None
    };
    // How far the wandering clock's sample instants are from the steady rate's [s].
    let mut clock_offset_s = 0.0;
    // The applied field's phase wander, advanced on the samples of AC segments only.
    let has_ac = segments.iter().any(|s| s.ac.is_some());
    let mut phase_wander = if effects.true_clock && has_ac {
        noise::Wander::new(
            truth.coil.phase_wander_rad,
            truth.coil.phase_wander_correlation_s,
            step_s,
            &mut rng,
        )
    } else {
        None
    };

    // Offset-plus-residual overrides.
    let b_or_override = overrides.and_then(|o| o.b_or_ent).map(Vector3::from);
    let offset_override = overrides.and_then(|o| o.offset_ent).map(Vector3::from);
    let residual_override = overrides.and_then(|o| o.residual_ent).map(Vector3::from);
    // The mean drift over the file, removed where an override fixes the mean B^or.
    let mean_drift = {
        let n = 200;
        (0..n)
            .map(|k| drift_at(setup.start_s + duration_s * (k as f64 + 0.5) / n as f64))
            .sum::<Vector3<f64>>()
            / n as f64
    };

    let has_positions = segments.iter().any(|s| s.position.is_some());
    let mut samples = Samples {
        t_s: Vec::with_capacity(n_samples),
        field_nt: Vec::with_capacity(n_samples),
        raw_ent: Vec::with_capacity(n_samples),
        t_sensor_c: Vec::with_capacity(n_samples),
        t_coil_c: Vec::with_capacity(n_samples),
        position: has_positions.then(|| Vec::with_capacity(n_samples)),
        freq_hz: has_ac.then(|| Vec::with_capacity(n_samples)),
    };

    let true_period = 1.0 / true_rate;
    // The response to each segment's frequency (per axis from a printed table, else the
    // model's, the same on every axis): constant within a segment, so found once.
    let segment_gain: Vec<Option<[f64; 3]>> = segments
        .iter()
        .map(|segment| {
            let (_, _, f_hz) = segment.ac?;
            match &response {
                Some(r) => Some(r.gain(f_hz)),
                None if effects.frequency_response => {
                    Some([truth.response.gain(f_hz, true_rate); 3])
                }
                None => None,
            }
        })
        .collect();
    let mut segment_index = 0;
    let mut segment_start = 0.0;
    let mut previous_field = Vector3::zeros();
    let mut previous_position: Option<i64> = None;
    let mut turned_at: Option<f64> = None;
    // The disturbance after a turn: its sign on each axis is the turn's own (handling the box
    // has no preferred direction). Where a printed offset run fixes each position's mean,
    // the disturbance's mean over the settled position is taken off, so only its scatter is
    // added.
    let mut turn_signs = Vector3::repeat(1.0);
    let fixed_position_means = offset_override.is_some() && residual_override.is_some();
    let turn_decay_s = truth.coil.turn_disturbance_s;
    // Its mean over the part of a visit the offset analysis uses, after its settle time.
    let settle_s = crate::engine::limits::OFFSET_SETTLE_S;
    let mean_disturbance = |dwell_s: f64| -> f64 {
        let used_s = dwell_s - settle_s;
        if used_s > 0.0 && turn_decay_s > 0.0 {
            turn_decay_s / used_s
                * ((-settle_s / turn_decay_s).exp() - (-dwell_s / turn_decay_s).exp())
        } else {
            0.0
        }
    };
    for k in 0..n_samples {
        if let Some(w) = wander.as_mut()
            && k > 0
        {
            clock_offset_s += 1.0 / (sampling_rate + w.next(&mut rng)) - step_s;
        }
        let time = k as f64 / sampling_rate + clock_offset_s;
        while segment_index + 1 < segments.len()
            && time >= segment_start + segments[segment_index].duration_s
        {
            previous_field = segments[segment_index].field_nt;
            segment_start += segments[segment_index].duration_s;
            segment_index += 1;
        }
        let segment = &segments[segment_index];
        if segment.position != previous_position {
            // Every visit of a program that moves the box begins with the box just placed,
            // the first one included.
            if segment.position.is_some() {
                turned_at = Some(segment_start);
                if effects.transients {
                    turn_signs = Vector3::from_fn(|_, _| {
                        if rand::RngExt::random_bool(&mut rng, 0.5) {
                            1.0
                        } else {
                            -1.0
                        }
                    });
                }
            }
            previous_position = segment.position;
        }
        let (phi_inverse, coil_to_sensor) = orientation_of(segment.position)?;
        let since_step = time - segment_start;
        let fraction = time / duration_s;
        let t_sensor = t_start_c + (t_end_c - t_start_c) * fraction + temperature_shift;
        let t_coil = coil_start_c + (coil_end_c - coil_start_c) * fraction;

        // The field the sensor sees (coil coordinates) and the recorded reference.
        let settling = if effects.transients && truth.coil.step_settling_s > 0.0 {
            (-since_step / truth.coil.step_settling_s).exp()
        } else {
            0.0
        };
        let dc_seen = segment.field_nt - (segment.field_nt - previous_field) * settling;
        let mut recorded = segment.field_nt;
        let mut sensor_field = phi_inverse * (coil_to_sensor * (applied * dc_seen));
        if let Some((axis, amplitude, f_hz)) = segment.ac {
            let phase_error = phase_wander.as_mut().map_or(0.0, |w| w.next(&mut rng));
            // The facility records the field it sets; its time base applies another frequency.
            let set_phase = 2.0 * PI * f_hz * time + phase_error;
            recorded[axis.index()] += amplitude * set_phase.sin();
            let f_hz = f_hz * frequency_factor;
            let phase = 2.0 * PI * f_hz * time + phase_error;
            let mut direction = Vector3::zeros();
            direction[axis.index()] = amplitude;
            let mut seen = phi_inverse * (coil_to_sensor * (applied * direction));
            let delayed = if effects.frequency_response {
                (phase - PI * f_hz * true_period).sin()
            } else {
                phase.sin()
            };
            match (&response, segment_gain[segment_index]) {
                (Some(r), Some(gain)) => {
                    for a in 0..3 {
                        seen[a] = seen[a].signum() * r.plateau[a] * gain[a];
                    }
                }
                (None, Some(gain)) => seen *= gain[0],
                _ => {}
            }
            sensor_field += seen * delayed;
        }

        // Offset plus residual field, as the raw output sees it.
        let absolute_s = setup.start_s + time;
        let b_or = match (offset_override, residual_override, segment.position) {
            (Some(offset), Some(residual), Some(id)) => {
                // Each pair sees exactly the printed residual (ideal axes, no drift: whatever
                // drifted during the run is in its printed values), see docs/twin.md.
                offset + pair_residual(&residual, id, &setup.positions)
            }
            _ => match b_or_override {
                Some(b_or) => {
                    b_or + phi_inverse * (coil_to_sensor * (drift_at(absolute_s) - mean_drift))
                }
                None => {
                    truth.offset_at(t_sensor)
                        + phi_inverse * (coil_to_sensor * (residual_coil + drift_at(absolute_s)))
                }
            },
        };
        let mut raw = sensor_field + b_or;
        for (a, amplitudes) in nonlinearity_amplitude.iter().enumerate() {
            raw[a] += nonlinearity.at(segment_index, a, *amplitudes);
        }
        if let Some(t0) = turned_at
            && effects.transients
        {
            let mut shape = (-(time - t0) / turn_decay_s).exp();
            if fixed_position_means {
                shape -= mean_disturbance(segment.duration_s);
            }
            raw += turn_signs * (truth.coil.turn_disturbance_ent * shape);
        }
        if let Some(n) = noise.as_mut() {
            raw += n.next(recorded.norm(), &mut rng);
        }

        samples.t_s.push(k as f64 / nominal_rate);
        samples.field_nt.push(recorded);
        samples.raw_ent.push(raw);
        samples.t_sensor_c.push(t_sensor + thermometer_c);
        samples.t_coil_c.push(t_coil);
        if let Some(p) = samples.position.as_mut() {
            p.push(segment.position.unwrap_or(0));
        }
        if let Some(f) = samples.freq_hz.as_mut() {
            f.push(segment.ac.map_or(0.0, |(_, _, f)| f));
        }
    }
    Ok(samples)
}

/// The residual field seen in position `id` when an offset measurement's printed residual is
/// imposed: in the position's sensor frame, the component of every axis whose normal position
/// this is gets `+residual`, whose turned position this is gets `−residual`, found by the
/// sign with which the axis sees its coil axis relative to the first position that sees it.
pub(super) fn pair_residual(
    residual: &Vector3<f64>,
    id: i64,
    positions: &BTreeMap<i64, Orientation>,
) -> Vector3<f64> {
    let Some(here) = positions.get(&id) else {
        return Vector3::zeros();
    };
    Vector3::from_fn(|axis, _| {
        // The coil axis this sensor axis sees here, and the first position (by id) seeing it.
        let row = here.coil_to_sensor.row(axis);
        let (coil_axis, sign_here) = row
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(c, v)| (c, v.signum()))
            .unwrap_or((axis, 1.0));
        let first = positions
            .values()
            .find(|o| o.coil_to_sensor[(axis, coil_axis)].abs() > 0.5);
        let sign_first = first.map_or(1.0, |o| o.coil_to_sensor[(axis, coil_axis)].signum());
        residual[axis] * sign_here * sign_first
    })
}
