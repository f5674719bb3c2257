//! The random processes of the twin: the raw output's noise (white, 1/f, field-dependent) and
//! the wanders of the sample clock's rate and of the applied field's phase. Each is drawn from the measurement's own random stream, so
//! the samples depend on the seed and the file name alone.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

use crate::engine::predict::pink_lorentzians;

/// Euler's constant γ.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

use super::truth::NoiseTruth;

/// A stable 64-bit hash (FNV-1a) of the file name, so each measurement's random stream depends
/// on the seed and its name only, never on the order in which files are simulated.
pub(super) fn stream_seed(seed: u64, file: &str) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325 ^ seed;
    for byte in file.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// One first-order (Ornstein–Uhlenbeck) term: `x ← a x + drive · n`, stationary variance
/// `drive² / (1 − a²)`.
#[derive(Debug, Clone, Copy)]
struct FirstOrder {
    decay: f64,
    drive: f64,
}

impl FirstOrder {
    /// A term with corner `corner_hz`, sampled every `step_s`, of stationary variance
    /// `variance`.
    fn new(corner_hz: f64, step_s: f64, variance: f64) -> Self {
        let decay = (-2.0 * PI * corner_hz * step_s).exp();
        FirstOrder {
            decay,
            drive: (variance * (1.0 - decay * decay)).sqrt(),
        }
    }

    fn stationary_std(&self) -> f64 {
        let keep = 1.0 - self.decay * self.decay;
        if keep > 0.0 {
            self.drive / keep.sqrt()
        } else {
            0.0
        }
    }
}

/// The noise of the raw output, one independent process per axis.
///
/// The 1/f part is a sum of first-order terms with corners spaced evenly in log frequency
/// from 10⁻⁴ Hz (longer than any recording) to the Nyquist frequency, each of variance `S_w f_c ln r` (`S_w` the
/// white part's one-sided density, `f_c` the corner, `r` the spacing): a Lorentzian per term
/// sums to the density `S_w f_c / f` between them.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    white_ent: f64,
    field_ent: [f64; 3],
    field_reference_nt: f64,
    field_exponent: f64,
    /// The field part's unit-variance process, white for a correlation time of 0.
    field_process: FirstOrder,
    field_state: [f64; 3],
    pink: Vec<FirstOrder>,
    /// Every how many samples each 1/f term moves: the slow ones move rarely (at least 20 times
    /// a correlation time), so a sample costs a few draws, not one per term.
    pink_every: Vec<usize>,
    state: Vec<[f64; 3]>,
    /// Samples drawn so far.
    count: usize,
}

impl NoiseSource {
    /// The noise of `truth` at a sample interval of `step_s`, its 1/f terms started from
    /// their stationary distribution with draws from `rng`. `None` for no noise.
    pub fn new(truth: &NoiseTruth, step_s: f64, rng: &mut impl Rng) -> Option<Self> {
        let (pink, pink_every): (Vec<FirstOrder>, Vec<usize>) =
            pink_terms(truth, step_s).into_iter().unzip();
        let state = pink
            .iter()
            .map(|term| {
                let std = term.stationary_std();
                [0; 3].map(|_| std * normal(rng))
            })
            .collect();
        let field_process = if truth.field_correlation_s > 0.0 {
            FirstOrder::new(1.0 / (2.0 * PI * truth.field_correlation_s), step_s, 1.0)
        } else {
            FirstOrder {
                decay: 0.0,
                drive: 1.0,
            }
        };
        let field_state = if truth.field_ent.iter().any(|f| *f > 0.0) {
            [0; 3].map(|_| normal(rng))
        } else {
            [0.0; 3]
        };
        let source = NoiseSource {
            white_ent: truth.white_ent,
            field_ent: truth.field_ent,
            field_reference_nt: truth.field_reference_nt,
            field_exponent: truth.field_exponent,
            field_process,
            field_state,
            pink,
            pink_every,
            state,
            count: 0,
        };
        (source.white_ent > 0.0
            || source.field_ent.iter().any(|f| *f > 0.0)
            || !source.pink.is_empty())
        .then_some(source)
    }

    /// The noise of the next sample, with `field_nt` the magnitude of the applied field.
    pub fn next(&mut self, field_nt: f64, rng: &mut impl Rng) -> Vector3<f64> {
        let mut noise = Vector3::zeros();
        let white = self.white_ent;
        let growth = field_growth(field_nt, self.field_reference_nt, self.field_exponent);
        for axis in 0..3 {
            let field = self.field_ent[axis] * growth;
            let mut value = 0.0;
            if white > 0.0 {
                value += white * normal(rng);
            }
            if self.field_ent[axis] > 0.0 {
                let state = &mut self.field_state[axis];
                *state = self.field_process.decay * *state + self.field_process.drive * normal(rng);
                value += field * *state;
            }
            for ((term, every), state) in self
                .pink
                .iter()
                .zip(&self.pink_every)
                .zip(self.state.iter_mut())
            {
                // `every` is a power of two.
                if self.count & (every - 1) == 0 {
                    state[axis] = term.decay * state[axis] + term.drive * normal(rng);
                }
                value += state[axis];
            }
            noise[axis] = value;
        }
        self.count += 1;
        noise
    }
}

/// The field-dependent part's rms at `field_nt` relative to its rms at `reference_nt`.
fn field_growth(field_nt: f64, reference_nt: f64, exponent: f64) -> f64 {
    let ratio = field_nt.abs() / reference_nt;
    if ratio > 0.0 {
        ratio.powf(exponent)
    } else {
        0.0
    }
}

/// A draw of the standard normal distribution.
pub(super) fn normal(rng: &mut impl Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// The first-order terms of the 1/f part of `truth` at a sample interval of `step_s`
/// ([`pink_lorentzians`], which the prediction shares), each with the number of samples between
/// its moves (a power of two, at least 20 moves a correlation time).
fn pink_terms(truth: &NoiseTruth, step_s: f64) -> Vec<(FirstOrder, usize)> {
    pink_lorentzians(truth.white_ent, truth.pink_corner_hz, step_s)
        .into_iter()
        .map(|(corner_hz, variance)| {
            let per_move = 1.0 / (20.0 * 2.0 * PI * corner_hz * step_s);
            let every = if per_move >= 2.0 {
                1usize << (per_move.log2().floor() as u32).min(20)
            } else {
                1
            };
            (
                FirstOrder::new(corner_hz, step_s * every as f64, variance),
                every,
            )
        })
        .collect()
}

/// The variance of the noise about its mean over a stretch of `duration_s` at a sample interval
/// of `step_s` in a field of `field_nt`: what a fit that follows the stretch's mean, and
/// nothing faster, leaves of the noise, per axis \[enT²\].
pub fn variance_over(truth: &NoiseTruth, step_s: f64, duration_s: f64, field_nt: f64) -> [f64; 3] {
    let nyquist_hz = 0.5 / step_s;
    let white = truth.white_ent * truth.white_ent;
    // ∫ S_w f_c / f · (1 − sinc²(f T)) df up to f_N is S_w f_c (ln(f_N T) + ln 2π + γ − 3/2).
    let window_constant = (2.0 * PI).ln() + EULER_GAMMA - 1.5;
    let pink = if truth.pink_corner_hz > 0.0 && duration_s * nyquist_hz > 1.0 {
        white / nyquist_hz
            * truth.pink_corner_hz
            * ((duration_s * nyquist_hz).ln() + window_constant)
    } else {
        0.0
    };
    let growth = field_growth(field_nt, truth.field_reference_nt, truth.field_exponent);
    truth
        .field_ent
        .map(|rms| white + pink + (rms * growth).powi(2))
}

/// A first-order process of rms `rms` and correlation time `correlation_s`, advanced once
/// per sample of interval `step_s`: the wander of the clock's rate, or of the applied field's
/// phase.
#[derive(Debug, Clone)]
pub struct Wander {
    term: FirstOrder,
    state: f64,
}

impl Wander {
    /// The process, started from its stationary distribution; `None` where it is still.
    pub fn new(rms: f64, correlation_s: f64, step_s: f64, rng: &mut impl Rng) -> Option<Self> {
        if !(rms > 0.0 && correlation_s > 0.0) {
            return None;
        }
        let corner_hz = 1.0 / (2.0 * PI * correlation_s);
        let term = FirstOrder::new(corner_hz, step_s, rms * rms);
        Some(Wander {
            term,
            state: rms * normal(rng),
        })
    }

    /// The next sample's value.
    pub fn next(&mut self, rng: &mut impl Rng) -> f64 {
        self.state = self.term.decay * self.state + self.term.drive * normal(rng);
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::twin::truth::ClockTruth;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn std_about_mean(values: &[f64]) -> f64 {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    }

    #[test]
    fn the_1_over_f_part_grows_with_the_window_as_its_density_says() {
        // 1/f throughout the band: the variance about the mean of a window of T seconds is
        // S_w f_c (ln(f_N T) + ln 2π + γ − 3/2). Measured over 400 windows of 24 s and 50 of 192 s; the spread of
        // a mean of 50 variance estimates is below 10 %, so 15 % is the bound.
        let truth = NoiseTruth {
            white_ent: 0.003,
            pink_corner_hz: 14.0,
            field_ent: [0.0; 3],
            field_reference_nt: 1.0,
            field_exponent: 1.0,
            field_correlation_s: 0.0,
        };
        let step_s = 0.1;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut source = NoiseSource::new(&truth, step_s, &mut rng).unwrap();
        let samples: Vec<f64> = (0..96_000).map(|_| source.next(0.0, &mut rng).x).collect();
        for window in [240usize, 1920] {
            let measured: f64 = samples
                .chunks_exact(window)
                .map(|w| std_about_mean(w).powi(2))
                .sum::<f64>()
                / (samples.len() / window) as f64;
            let expected = variance_over(&truth, step_s, window as f64 * step_s, 0.0)[0];
            let ratio = measured / expected;
            assert!(
                (0.85..1.15).contains(&ratio),
                "{window}: {measured} vs {expected}"
            );
        }
    }

    #[test]
    fn the_field_part_scales_with_the_field() {
        let truth = NoiseTruth {
            white_ent: 0.0,
            pink_corner_hz: 0.0,
            field_ent: [0.1; 3],
            field_reference_nt: 10_000.0,
            field_exponent: 1.0,
            field_correlation_s: 0.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut source = NoiseSource::new(&truth, 0.1, &mut rng).unwrap();
        let at_10000: Vec<f64> = (0..20_000)
            .map(|_| source.next(10_000.0, &mut rng).y)
            .collect();
        // 0.1 enT at 10 000 nT; 20 000 samples estimate it within 1.5 %.
        let std = std_about_mean(&at_10000);
        assert!((std - 0.1).abs() < 0.0015, "{std}");
        assert!(source.next(0.0, &mut rng).amax() == 0.0);
    }

    #[test]
    fn the_clock_wanders_with_its_rms() {
        let clock = ClockTruth {
            true_rate_hz: vec![10.0],
            wander_hz: 4e-4,
            wander_correlation_s: 30.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut wander =
            Wander::new(clock.wander_hz, clock.wander_correlation_s, 0.1, &mut rng).unwrap();
        let values: Vec<f64> = (0..2_000_000).map(|_| wander.next(&mut rng)).collect();
        // 2e5 s of a process correlated over 30 s: about 3 000 independent stretches, so the
        // rms is known within 2 %; 5 % is the bound.
        let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
        assert!((rms / 4e-4 - 1.0).abs() < 0.05, "{rms}");
    }
}
