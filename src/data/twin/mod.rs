//! The digital twin of an instrument in the coil facility: it turns a field program and the
//! truth of the instrument ([`TwinTruth`]) into the samples a recorder would have written, so a
//! campaign runs end to end without the facility and can be rehearsed before anyone goes there.
//!
//! Every effect is switchable ([`Effects`]) and described in `docs/twin.md`. The same truth,
//! setup and seed give the same samples, bit for bit, on every machine and thread count: the
//! random stream of a measurement is seeded from the campaign seed and the file name alone.

pub mod noise;
pub mod thermal;
pub mod truth;

use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;
use std::collections::BTreeMap;
use std::f64::consts::PI;

use crate::engine::{CoilAxis, EngineError, Samples};
pub use thermal::{ThermalEvent, ThermalTimeline, setups};
pub use truth::{
    Effects, MeasurementTruth, NoiseTruth, ResponseTruth, RunDeviation, TruthError, TwinTruth,
};

/// A field program (a facility `.MAG` file) as the twin plays it.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldProgram {
    /// Steps of every level (with both signs where the program says `±`) on each axis in turn,
    /// each held for `dwell_s`, optionally with zero field between steps; the program starts
    /// and ends at zero field.
    Linearity {
        /// Axes stepped, in order.
        axes: Vec<CoilAxis>,
        /// Step magnitudes \[nT\].
        levels_nt: Vec<f64>,
        /// Whether each level is applied with both signs, `+` first.
        both_signs: bool,
        /// Duration of each step \[s\].
        dwell_s: f64,
        /// Whether a zero-field step follows every step.
        zero_between: bool,
    },
    /// Zero field in each listed position in turn (the box is turned between them).
    Offset {
        /// Position ids in the order visited.
        visits: Vec<i64>,
        /// Time in each position \[s\].
        dwell_s: f64,
    },
    /// Zero field throughout.
    ZeroField {
        /// Length of the recording \[s\].
        duration_s: f64,
    },
    /// A sinusoid on one axis at each frequency in turn.
    Frequency {
        /// The axis carrying the field.
        axis: CoilAxis,
        /// Peak amplitude \[nT\].
        amplitude_nt: f64,
        /// Frequencies in the order applied \[Hz\].
        frequencies_hz: Vec<f64>,
        /// Time at each frequency \[s\].
        dwell_s: f64,
    },
}

/// One stretch of a program: a constant DC field or one sinusoid, in one position.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Length \[s\].
    pub duration_s: f64,
    /// DC field, coil coordinates \[nT\].
    pub field_nt: Vector3<f64>,
    /// An AC field: axis, peak amplitude \[nT\] and frequency \[Hz\].
    pub ac: Option<(CoilAxis, f64, f64)>,
    /// Position id, where the program moves the box.
    pub position: Option<i64>,
}

impl FieldProgram {
    /// The program as a sequence of segments.
    pub fn segments(&self) -> Vec<Segment> {
        let dc = |duration_s: f64, field_nt: Vector3<f64>| Segment {
            duration_s,
            field_nt,
            ac: None,
            position: None,
        };
        match self {
            FieldProgram::Linearity {
                axes,
                levels_nt,
                both_signs,
                dwell_s,
                zero_between,
            } => {
                let mut out = vec![dc(*dwell_s, Vector3::zeros())];
                let signs: &[f64] = if *both_signs { &[1.0, -1.0] } else { &[1.0] };
                for axis in axes {
                    for level in levels_nt {
                        for sign in signs {
                            let mut field = Vector3::zeros();
                            field[axis.index()] = sign * level;
                            out.push(dc(*dwell_s, field));
                            if *zero_between {
                                out.push(dc(*dwell_s, Vector3::zeros()));
                            }
                        }
                    }
                }
                if !zero_between {
                    out.push(dc(*dwell_s, Vector3::zeros()));
                }
                out
            }
            FieldProgram::Offset { visits, dwell_s } => visits
                .iter()
                .map(|p| Segment {
                    position: Some(*p),
                    ..dc(*dwell_s, Vector3::zeros())
                })
                .collect(),
            FieldProgram::ZeroField { duration_s } => vec![dc(*duration_s, Vector3::zeros())],
            FieldProgram::Frequency {
                axis,
                amplitude_nt,
                frequencies_hz,
                dwell_s,
            } => frequencies_hz
                .iter()
                .map(|f| Segment {
                    ac: Some((*axis, *amplitude_nt, *f)),
                    ..dc(*dwell_s, Vector3::zeros())
                })
                .collect(),
        }
    }
}

/// How the sensor sits in the coil system during a measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Orientation {
    /// The mounting position's name, for the twin's per-position mounting truth.
    pub position: Option<String>,
    /// Rotation from coil coordinates to the ideal sensor frame (`R_nom` for a mounting
    /// position; a general rotation for a setup given by elevation and azimuth).
    pub coil_to_sensor: Matrix3<f64>,
}

/// One recording as the campaign plans it: which program played where and when. The twin
/// turns it into a [`MeasurementSetup`] by adding the temperatures of its model
/// ([`thermal::setups`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file, as the campaign writes it.
    pub file: String,
    /// The program played; a zero-field run lasts until the next recording (unbounded for the
    /// last one) and the twin cuts it to its truth's longest zero-field recording.
    pub program: FieldProgram,
    /// The orientation for programs that do not move the box.
    pub orientation: Orientation,
    /// Orientations by position id, for programs that visit positions.
    pub positions: BTreeMap<i64, Orientation>,
    /// Start of the recording, seconds since the campaign's first day began.
    pub start_s: f64,
}

/// Everything the twin needs to know about one measurement besides its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementSetup {
    /// The file, as the campaign writes it (also the seed of its random stream).
    pub file: String,
    /// The program played.
    pub program: FieldProgram,
    /// The orientation for programs that do not move the box.
    pub orientation: Orientation,
    /// Orientations by position id, for programs that visit positions.
    pub positions: BTreeMap<i64, Orientation>,
    /// Start of the recording, seconds since the campaign's first day began (for the drift).
    pub start_s: f64,
    /// Sensor temperature at the start and at the end of the recording [°C].
    pub sensor_temperature_c: (f64, f64),
    /// Coil-system temperature at the start and at the end [°C]; `None` takes the truth's
    /// `coil.temperature_c` throughout.
    pub coil_temperature_c: Option<(f64, f64)>,
}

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

/// A stable 64-bit hash (FNV-1a) of the file name, so each measurement's random stream depends
/// on the seed and its name only, never on the order in which files are simulated.
fn stream_seed(seed: u64, file: &str) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325 ^ seed;
    for byte in file.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// The deviation of `σ` and `ξ` from their polynomials in the run of `file`: drawn from its own
/// stream (the seed and the file name), so it is the same whatever else the twin simulates, and
/// none where the truth prints the run's `Φ`.
pub fn run_deviation(truth: &TwinTruth, file: &str, seed: u64) -> RunDeviation {
    let printed = truth.measurement(file).and_then(|m| m.phi).is_some();
    let scatter = (
        truth.sensor.run_scatter_sigma,
        truth.sensor.run_scatter_misalignment_deg,
    );
    let off = !truth.effects.run_scatter || scatter.0.iter().chain(&scatter.1).all(|s| *s == 0.0);
    if printed || off {
        return RunDeviation::default();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(seed ^ 0x7275_6e5f_7363_6174, file));
    let mut draw = |rms: f64| rms * noise::normal(&mut rng);
    RunDeviation {
        sigma: scatter.0.map(&mut draw),
        misalignment_deg: scatter.1.map(&mut draw),
    }
}

/// The transfer matrix the twin gives the run of `setup` in `position` (`None`: the setup's
/// own), so that a test knows what a fit of its samples should give back.
pub fn true_phi(
    truth: &TwinTruth,
    setup: &MeasurementSetup,
    seed: u64,
    position: Option<&str>,
) -> Result<Matrix3<f64>, EngineError> {
    let (t_start_c, t_end_c) = setup.sensor_temperature_c;
    let t_c = truth
        .measurement(&setup.file)
        .and_then(|o| o.mean_sensor_temperature_c)
        .unwrap_or(0.5 * (t_start_c + t_end_c));
    let position = position.or(setup.orientation.position.as_deref());
    truth.phi_deviating(t_c, position, &run_deviation(truth, &setup.file, seed))
}

/// Amplitude gain of the instrument's boxcar average over one sample period at frequency
/// `f_hz`: `sinc(f / f_s) = sin(π f/f_s) / (π f/f_s)`.
pub fn boxcar_gain(f_hz: f64, sample_rate_hz: f64) -> f64 {
    ResponseTruth::boxcar().gain(f_hz, sample_rate_hz)
}

/// The sensor's nonlinearity: a response quadratic and cubic in the normalised field
/// `u = B / full scale`, less the part a linear calibration absorbs. For every segment of the
/// program and axis `i`, each of `u_i²` (even), `Σ_{j≠i} u_j²` (cross: the other axes' field)
/// and `u_i³` (odd) less its least-squares projection onto `[u_x, u_y, u_z, 1, τ, τ²]`, with
/// `τ` the scaled time of the report's order-2 offset trend and every segment weighted by its
/// duration. So the
/// nonlinearity adds model residuals of a known size and biases neither `Φ` nor `B^or` (see
/// `docs/twin.md`).
#[derive(Debug, Clone)]
struct Nonlinearity {
    /// The even `h` per segment and axis.
    even: Vec<[f64; 3]>,
    /// The cross `h` per segment and axis.
    cross: Vec<[f64; 3]>,
    /// The odd `h` per segment and axis.
    odd: Vec<[f64; 3]>,
    /// Segment durations over the program's, the weights of the rms.
    weights: Vec<f64>,
}

impl Nonlinearity {
    fn for_program(
        segments: &[Segment],
        coil_to_sensor: &Matrix3<f64>,
        full_scale_nt: f64,
    ) -> Self {
        let n = segments.len();
        let total_s: f64 = segments.iter().map(|s| s.duration_s).sum();
        let none = Nonlinearity {
            even: vec![[0.0; 3]; n],
            cross: vec![[0.0; 3]; n],
            odd: vec![[0.0; 3]; n],
            weights: vec![0.0; n],
        };
        if n < 7 || total_s <= 0.0 {
            return none;
        }
        let mut design = nalgebra::DMatrix::<f64>::zeros(n, 6);
        let mut powers = nalgebra::DMatrix::<f64>::zeros(n, 9);
        let mut start = 0.0;
        for (row, s) in segments.iter().enumerate() {
            let w = (s.duration_s / total_s).sqrt();
            let u = coil_to_sensor * s.field_nt / full_scale_nt;
            let tau = 2.0 * (start + 0.5 * s.duration_s) / total_s - 1.0;
            let columns = [u.x, u.y, u.z, 1.0, tau, tau * tau];
            for (c, v) in columns.iter().enumerate() {
                design[(row, c)] = w * v;
            }
            let total = u.norm_squared();
            for a in 0..3 {
                powers[(row, a)] = w * u[a] * u[a];
                powers[(row, 3 + a)] = w * (total - u[a] * u[a]);
                powers[(row, 6 + a)] = w * u[a] * u[a] * u[a];
            }
            start += s.duration_s;
        }
        // Least squares by SVD: the design may be rank-deficient (a program that never
        // excites an axis), and then the projection is still well defined.
        let Some(svd) = crate::engine::bounded_svd(design.clone()) else {
            return none;
        };
        let Ok(coefficients) = svd.solve(&powers, 1e-12) else {
            return none;
        };
        let residual = &powers - &design * coefficients;
        let mut even = vec![[0.0; 3]; n];
        let mut cross = vec![[0.0; 3]; n];
        let mut odd = vec![[0.0; 3]; n];
        let mut weights = vec![0.0; n];
        for (row, s) in segments.iter().enumerate() {
            let w = (s.duration_s / total_s).sqrt();
            weights[row] = w * w;
            for a in 0..3 {
                if w > 0.0 {
                    even[row][a] = residual[(row, a)] / w;
                    cross[row][a] = residual[(row, 3 + a)] / w;
                    odd[row][a] = residual[(row, 6 + a)] / w;
                }
            }
        }
        Nonlinearity {
            even,
            cross,
            odd,
            weights,
        }
    }

    /// The nonlinearity of axis `axis` in segment `segment` for the amplitudes
    /// `[even, cross, odd]`.
    fn at(&self, segment: usize, axis: usize, amplitudes: [f64; 3]) -> f64 {
        amplitudes[0] * self.even[segment][axis]
            + amplitudes[1] * self.cross[segment][axis]
            + amplitudes[2] * self.odd[segment][axis]
    }

    /// The rms over the program of axis `axis`'s nonlinearity for the amplitudes
    /// `[even, cross, odd]`.
    fn rms(&self, axis: usize, amplitudes: [f64; 3]) -> f64 {
        self.weights
            .iter()
            .enumerate()
            .map(|(k, w)| w * self.at(k, axis, amplitudes).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

/// Normalised amplitude response per axis from a measured table, interpolated linearly in log
/// frequency and clamped at the ends.
#[derive(Debug, Clone)]
struct MeasuredResponse {
    frequencies_hz: Vec<f64>,
    gain: Vec<[f64; 3]>,
    plateau: [f64; 3],
}

impl MeasuredResponse {
    fn new(rows: &[[f64; 4]]) -> Option<Self> {
        let mut rows: Vec<[f64; 4]> = rows.iter().copied().filter(|r| r[0] > 0.0).collect();
        if rows.is_empty() {
            return None;
        }
        rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
        // The plateau: mean of the lowest-frequency rows (up to three).
        let low = &rows[..rows.len().min(3)];
        let plateau = [1, 2, 3].map(|a| low.iter().map(|r| r[a]).sum::<f64>() / low.len() as f64);
        if plateau.iter().any(|p| !(p.is_finite() && *p > 0.0)) {
            return None;
        }
        Some(MeasuredResponse {
            frequencies_hz: rows.iter().map(|r| r[0]).collect(),
            gain: rows
                .iter()
                .map(|r| [r[1] / plateau[0], r[2] / plateau[1], r[3] / plateau[2]])
                .collect(),
            plateau,
        })
    }

    fn gain(&self, f_hz: f64) -> [f64; 3] {
        let f = &self.frequencies_hz;
        let i = f.partition_point(|x| *x < f_hz);
        if i == 0 {
            return self.gain[0];
        }
        if i >= f.len() {
            return self.gain[f.len() - 1];
        }
        let w = (f_hz.ln() - f[i - 1].ln()) / (f[i].ln() - f[i - 1].ln());
        [0, 1, 2].map(|a| self.gain[i - 1][a] * (1.0 - w) + self.gain[i][a] * w)
    }
}

/// The amplitude per sensor axis \[enT\] the twin gives a field at `f_hz` in the run of `file`
/// where its truth holds that run's measured response table, as [`simulate`] imposes it;
/// `None` where it holds none (the response model applies).
pub fn measured_amplitude_ent(truth: &TwinTruth, file: &str, f_hz: f64) -> Option<[f64; 3]> {
    let table = truth.measurement(file)?.response.as_deref()?;
    let response = MeasuredResponse::new(table)?;
    let gain = response.gain(f_hz);
    Some([0, 1, 2].map(|a| response.plateau[a] * gain[a]))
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
    let (t_start_c, t_end_c) = setup.sensor_temperature_c;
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
        let mut sensor_field = phi_inverse * (coil_to_sensor * dc_seen);
        if let Some((axis, amplitude, f_hz)) = segment.ac {
            let phase_error = phase_wander.as_mut().map_or(0.0, |w| w.next(&mut rng));
            let phase = 2.0 * PI * f_hz * time + phase_error;
            recorded[axis.index()] += amplitude * phase.sin();
            let mut direction = Vector3::zeros();
            direction[axis.index()] = amplitude;
            let mut seen = phi_inverse * (coil_to_sensor * direction);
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
        samples.t_sensor_c.push(t_sensor);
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
fn pair_residual(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nonlinearity_is_orthogonal_to_the_linear_design_over_the_lin_program() {
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
            levels_nt: (0..6).map(|j| 1000.0 + 2000.0 * j as f64).collect(),
            both_signs: true,
            dwell_s: 25.0,
            zero_between: true,
        };
        let segments = program.segments();
        let h = Nonlinearity::for_program(&segments, &Matrix3::identity(), 11_000.0);
        let total: f64 = segments.iter().map(|s| s.duration_s).sum();
        for part in [&h.even, &h.cross, &h.odd] {
            let mut start = 0.0;
            let mut dots = [[0.0; 6]; 3];
            for (s, hs) in segments.iter().zip(part) {
                let tau = 2.0 * (start + 0.5 * s.duration_s) / total - 1.0;
                let columns = [
                    s.field_nt.x,
                    s.field_nt.y,
                    s.field_nt.z,
                    1.0,
                    tau,
                    tau * tau,
                ];
                for a in 0..3 {
                    for (c, v) in columns.iter().enumerate() {
                        dots[a][c] += s.duration_s * hs[a] * v;
                    }
                }
                start += s.duration_s;
            }
            assert!(dots.iter().flatten().all(|d| d.abs() < 1e-6), "{dots:?}");
        }
        // What is left of u², the other axes' u² and u³ is still a sizeable residual: 0.05 to
        // 0.3 per unit amplitude.
        for a in 0..3 {
            for amplitudes in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
                let rms = h.rms(a, amplitudes);
                assert!(rms > 0.05 && rms < 0.3, "axis {a}: {rms}");
            }
        }
    }

    #[test]
    fn the_lin_program_has_73_steps_of_which_36_carry_field() {
        let program = FieldProgram::Linearity {
            axes: vec![CoilAxis::X, CoilAxis::Y, CoilAxis::Z],
            levels_nt: vec![1000.0, 3000.0, 5000.0, 7000.0, 9000.0, 11000.0],
            both_signs: true,
            dwell_s: 24.0,
            zero_between: true,
        };
        let segments = program.segments();
        assert_eq!(segments.len(), 73);
        assert_eq!(
            segments.iter().filter(|s| s.field_nt.amax() > 0.0).count(),
            36
        );
    }

    #[test]
    fn stream_seeds_depend_on_seed_and_name_only() {
        assert_eq!(stream_seed(1, "a"), stream_seed(1, "a"));
        assert_ne!(stream_seed(1, "a"), stream_seed(2, "a"));
        assert_ne!(stream_seed(1, "a"), stream_seed(1, "b"));
    }
}

/// The twin as a [`DataSource`](crate::data::DataSource): measurements are simulated on
/// demand from their setups, one at a time, so memory does not grow with the number of files.
#[derive(Debug, Clone)]
pub struct TwinSource {
    truth: TwinTruth,
    seed: u64,
    setups: BTreeMap<String, MeasurementSetup>,
}

impl TwinSource {
    /// A twin with `truth` that knows how each of `setups` was recorded.
    pub fn new(
        truth: TwinTruth,
        seed: u64,
        setups: impl IntoIterator<Item = MeasurementSetup>,
    ) -> Self {
        TwinSource {
            truth,
            seed,
            setups: setups.into_iter().map(|s| (s.file.clone(), s)).collect(),
        }
    }

    /// The truth simulated.
    pub fn truth(&self) -> &TwinTruth {
        &self.truth
    }
}

impl crate::data::DataSource for TwinSource {
    fn describe(&self) -> String {
        format!("digital twin \"{}\", seed {}", self.truth.name, self.seed)
    }

    fn simulates(&self) -> bool {
        true
    }

    fn twin_truth(&self) -> Option<&TwinTruth> {
        Some(&self.truth)
    }

    fn provenance(&self) -> crate::data::source::Provenance {
        crate::data::source::Provenance::Twin {
            name: self.truth.name.clone(),
            seed: self.seed,
        }
    }

    fn load(&self, name: &str) -> Result<Samples, crate::data::SourceError> {
        let setup = self.setups.get(name).ok_or_else(|| {
            crate::data::SourceError::Unavailable(format!(
                "the twin has no setup for `{name}`: it is in no data table of the campaign"
            ))
        })?;
        simulate(&self.truth, setup, self.seed)
            .map_err(|e| crate::data::SourceError::Unavailable(e.to_string()))
    }
}
