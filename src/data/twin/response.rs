//! The instrument model: the true transfer matrix with a run's own departure, the
//! nonlinearity, and the frequency response the sensor and its filters give an applied field.

use super::noise::stream_seed;
use super::{MeasurementSetup, ResponseTruth, RunDeviation, Segment, TwinTruth, noise};
use crate::engine::EngineError;
use nalgebra::Matrix3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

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
pub(super) struct Nonlinearity {
    /// The even `h` per segment and axis.
    pub(super) even: Vec<[f64; 3]>,
    /// The cross `h` per segment and axis.
    pub(super) cross: Vec<[f64; 3]>,
    /// The odd `h` per segment and axis.
    pub(super) odd: Vec<[f64; 3]>,
    /// Segment durations over the program's, the weights of the rms.
    weights: Vec<f64>,
}

impl Nonlinearity {
    pub(crate) fn for_program(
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
    pub(crate) fn at(&self, segment: usize, axis: usize, amplitudes: [f64; 3]) -> f64 {
        amplitudes[0] * self.even[segment][axis]
            + amplitudes[1] * self.cross[segment][axis]
            + amplitudes[2] * self.odd[segment][axis]
    }

    /// The rms over the program of axis `axis`'s nonlinearity for the amplitudes
    /// `[even, cross, odd]`.
    pub(crate) fn rms(&self, axis: usize, amplitudes: [f64; 3]) -> f64 {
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
pub(super) struct MeasuredResponse {
    frequencies_hz: Vec<f64>,
    gain: Vec<[f64; 3]>,
    pub(super) plateau: [f64; 3],
}

impl MeasuredResponse {
    pub(crate) fn new(rows: &[[f64; 4]]) -> Option<Self> {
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

    pub(crate) fn gain(&self, f_hz: f64) -> [f64; 3] {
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
/// where its truth holds that run's measured response table, as [`simulate`](super::simulate) imposes it;
/// `None` where it holds none (the response model applies).
pub fn measured_amplitude_ent(truth: &TwinTruth, file: &str, f_hz: f64) -> Option<[f64; 3]> {
    let table = truth.measurement(file)?.response.as_deref()?;
    let response = MeasuredResponse::new(table)?;
    let gain = response.gain(f_hz);
    Some([0, 1, 2].map(|a| response.plateau[a] * gain[a]))
}
