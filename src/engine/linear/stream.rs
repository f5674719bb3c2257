//! A linear calibration of samples that arrive in chunks, for files too long to hold: a first
//! pass ([`LinearStream`]) gathers the triangular factor of the design block by block, a
//! second ([`ResidualStream`]) finds the residual extremes with the solved model. Memory is
//! that of one block of constant field and one chunk, whatever the length of the file.
//!
//! The first pass cannot know the fit's time scale (the centre and half span of the used
//! samples) until it has seen the last one, so it works in provisional time, seconds since the
//! first used sample; the factor is carried over exactly to the fit's scale at the end:
//! `τ = a τ_p + b` makes each power `τ^k = Σ_j C(k, j) a^j b^(k−j) τ_p^j` a combination of
//! lower ones, an upper triangular change of basis `T`, and `A_τ = A_p T` gives
//! `R_τ = R_p T`. The results agree with [`calibrate_linear`](super::calibrate_linear) on the
//! same samples to rounding (`tests/linear_stream.rs`: 1e-12 relative).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::factor::{FactorStack, binomial, block_factor};
use super::{
    Excitation, Fitted, Gathered, LinearCalibration, LinearOptions, MAX_TREND_ORDER,
    StatsAccumulator, TimeScale, check_options, fit_time_scale, median, solve,
};
use crate::engine::EngineError;
use crate::engine::limits::linear_min_samples;
use crate::engine::samples::Samples;

/// Stacked factor rows kept before the stack is folded into its own triangular factor, in
/// units of the factor's width: 64 blocks' worth.
const FOLD_BLOCKS: usize = 64;

/// Where the blocks of constant field begin and which samples of them are settled: the same
/// rule as the in-memory scan, one sample at a time.
#[derive(Debug, Clone)]
struct BlockScanner {
    tolerance_nt: f64,
    settle_s: f64,
    open: Option<OpenBlock>,
}

/// The block the scanner is in.
#[derive(Debug, Clone, Copy)]
struct OpenBlock {
    first_field: Vector3<f64>,
    /// Every sample so far carries exactly the first sample's field.
    exact: bool,
    t_start: f64,
    t_last: f64,
    len: usize,
}

/// A block the scanner has left.
#[derive(Debug, Clone, Copy)]
struct ClosedBlock {
    block: OpenBlock,
    /// The first sample of the next block, `None` for the last block of the file.
    next_t: Option<f64>,
}

impl ClosedBlock {
    /// From the first sample to the next block's first sample (the last block: to its last
    /// sample plus one of its own sample periods), as in the in-memory fit.
    fn duration_s(&self) -> f64 {
        let b = &self.block;
        let end = match self.next_t {
            Some(next) => next,
            None if b.len > 1 => b.t_last + (b.t_last - b.t_start) / (b.len - 1) as f64,
            None => b.t_last,
        };
        end - b.t_start
    }
}

impl BlockScanner {
    fn new(options: &LinearOptions) -> Self {
        BlockScanner {
            tolerance_nt: options.step_tolerance_nt,
            settle_s: options.settle_s,
            open: None,
        }
    }

    /// Takes the next sample: the block it closes, if it starts a new one, and whether it is
    /// settled (at least the settle time after its block's first sample).
    #[inline]
    fn step(&mut self, t_s: f64, field: &Vector3<f64>) -> (Option<ClosedBlock>, bool) {
        let mut closed = None;
        match self.open.as_mut() {
            Some(open) if *field == open.first_field => {
                open.t_last = t_s;
                open.len += 1;
            }
            Some(open) if (field - open.first_field).amax() <= self.tolerance_nt => {
                open.exact = false;
                open.t_last = t_s;
                open.len += 1;
            }
            _ => {
                closed = self.open.take().map(|block| ClosedBlock {
                    block,
                    next_t: Some(t_s),
                });
                self.open = Some(OpenBlock {
                    first_field: *field,
                    exact: true,
                    t_start: t_s,
                    t_last: t_s,
                    len: 1,
                });
            }
        }
        let t_start = self.open.as_ref().map_or(t_s, |b| b.t_start);
        (closed, t_s >= t_start + self.settle_s)
    }

    /// The last block, at the end of the file.
    fn finish(&mut self) -> Option<ClosedBlock> {
        self.open.take().map(|block| ClosedBlock {
            block,
            next_t: None,
        })
    }
}

/// Checks a chunk and that it continues the previous one in time.
fn check_chunk(chunk: &Samples, previous_t: f64) -> Result<(), EngineError> {
    chunk.validate()?;
    match chunk.t_s.first() {
        Some(&t) if t <= previous_t => Err(EngineError::InvalidArgument(format!(
            "time does not increase between chunks: t = {t} s follows t = {previous_t} s"
        ))),
        _ => Ok(()),
    }
}

/// The first pass of a streamed linear calibration.
pub struct LinearStream {
    r_nom: Matrix3<f64>,
    options: LinearOptions,
    n_poly: usize,
    scanner: BlockScanner,
    /// The settled samples of the open block (time, raw output and field only).
    settled: Samples,
    n_all: usize,
    previous_t: f64,
    /// The first sample's time, origin of [`Self::power_sums`].
    t0: Option<f64>,
    /// Σ (t − t0)^k over every sample, k = 0 … 3.
    power_sums: [f64; MAX_TREND_ORDER + 1],
    sensor_temperature_sum: f64,
    /// Durations of the blocks with a non-zero field \[s\].
    field_durations_s: Vec<f64>,
    longest_block_s: f64,
    n_used: usize,
    blocks_used: usize,
    /// Provisional time: seconds since the first used sample.
    provisional: Option<TimeScale>,
    last_used_t: f64,
    excitation: Option<Excitation>,
    raw_std: StatsAccumulator,
    stack: FactorStack,
}

impl LinearStream {
    /// A first pass for a measurement taken in a position with nominal rotation `r_nom`.
    pub fn new(r_nom: &Matrix3<f64>, options: &LinearOptions) -> Result<Self, EngineError> {
        check_options(options)?;
        let n_poly = options.trend_order + 1;
        let n_cols = 3 + n_poly + 3;
        Ok(LinearStream {
            r_nom: *r_nom,
            options: *options,
            n_poly,
            scanner: BlockScanner::new(options),
            settled: Samples::default(),
            n_all: 0,
            previous_t: f64::NEG_INFINITY,
            t0: None,
            power_sums: [0.0; MAX_TREND_ORDER + 1],
            sensor_temperature_sum: 0.0,
            field_durations_s: Vec::new(),
            longest_block_s: 0.0,
            n_used: 0,
            blocks_used: 0,
            provisional: None,
            last_used_t: f64::NEG_INFINITY,
            excitation: None,
            raw_std: StatsAccumulator::default(),
            stack: FactorStack::new(n_cols, Some(FOLD_BLOCKS * n_cols)),
        })
    }

    /// The next samples of the file, in order.
    pub fn push(&mut self, chunk: &Samples) -> Result<(), EngineError> {
        check_chunk(chunk, self.previous_t)?;
        let Some(&t_last) = chunk.t_s.last() else {
            return Ok(());
        };
        self.previous_t = t_last;
        let t0 = *self.t0.get_or_insert(chunk.t_s[0]);
        for i in 0..chunk.len() {
            let t = chunk.t_s[i];
            let field = chunk.field_nt[i];
            let (closed, settled) = self.scanner.step(t, &field);
            if let Some(closed) = closed {
                self.close(&closed);
            }
            if settled {
                self.settled.t_s.push(t);
                self.settled.raw_ent.push(chunk.raw_ent[i]);
                self.settled.field_nt.push(field);
            }
            let dt = t - t0;
            let dt2 = dt * dt;
            let sums = &mut self.power_sums;
            sums[0] += 1.0;
            sums[1] += dt;
            sums[2] += dt2;
            sums[3] += dt2 * dt;
        }
        self.sensor_temperature_sum = chunk
            .t_sensor_c
            .iter()
            .fold(self.sensor_temperature_sum, |sum, t| sum + t);
        self.n_all += chunk.len();
        Ok(())
    }

    /// A block has ended: its duration is noted and its settled samples enter the fit.
    fn close(&mut self, closed: &ClosedBlock) {
        let duration_s = closed.duration_s();
        self.longest_block_s = self.longest_block_s.max(duration_s);
        if closed.block.first_field.amax() > self.options.step_tolerance_nt {
            self.field_durations_s.push(duration_s);
        }
        let len = self.settled.len();
        if len == 0 {
            return;
        }
        let first_t = self.settled.t_s[0];
        let provisional = *self
            .provisional
            .get_or_insert_with(|| TimeScale::new(first_t, 1.0));
        let excitation = self
            .excitation
            .get_or_insert_with(|| Excitation::new(self.settled.field_nt[0]));
        let constant_field = closed.block.exact.then_some(closed.block.first_field);
        match constant_field {
            Some(f) => excitation.push_constant(&f, len),
            None => self
                .settled
                .field_nt
                .iter()
                .for_each(|f| excitation.push(f)),
        }
        let factor = block_factor(
            &self.settled,
            &(0..len),
            constant_field,
            &self.r_nom,
            &provisional,
            self.n_poly,
        );
        self.stack.push(&factor.z);
        self.raw_std.push(&factor.raw_std_ent);
        self.last_used_t = self.settled.t_s[len - 1];
        self.n_used += len;
        self.blocks_used += 1;
        self.settled.clear();
    }

    /// Solves the fit; the second pass over the same samples finds the residual extremes.
    pub fn finish(mut self) -> Result<ResidualStream, EngineError> {
        if let Some(closed) = self.scanner.finish() {
            self.close(&closed);
        }
        let needed = linear_min_samples(self.options.trend_order);
        if self.n_all < needed {
            return Err(EngineError::TooFewSamples {
                analysis: "linear calibration",
                got: self.n_all,
                needed,
            });
        }
        let (Some(provisional), Some(excitation)) = (self.provisional, self.excitation.as_ref())
        else {
            return Err(EngineError::NoSettledBlock {
                settle_s: self.options.settle_s,
                longest_s: self.longest_block_s,
            });
        };
        if self.n_used < needed {
            return Err(EngineError::TooFewSamples {
                analysis: "linear calibration after dropping the settle time",
                got: self.n_used,
                needed,
            });
        }
        excitation.check()?;
        let first_used_t = provisional.centre_s;
        let time = fit_time_scale(first_used_t, self.last_used_t, self.n_used, needed)?;

        // τ = a τ_p + b with τ_p = t − first_used_t.
        let a = time.inverse_half_span;
        let b = (first_used_t - time.centre_s) * time.inverse_half_span;
        let n_params = 3 + self.n_poly;
        let n_cols = n_params + 3;
        let mut change = DMatrix::<f64>::identity(n_cols, n_cols);
        for k in 0..self.n_poly {
            for j in 0..=k {
                change[(3 + j, 3 + k)] = binomial(k, j) * a.powi(j as i32) * b.powi((k - j) as i32);
            }
        }
        let r = self.stack.finish() * change;

        // Mean of τ^k over every sample: τ = (d + (t0 − c)) / H with d = t − t0.
        let t0 = self.t0.unwrap_or(0.0);
        let n = self.n_all as f64;
        let moments = self.power_sums.map(|s| s / n);
        let shift = t0 - time.centre_s;
        let mean_tau_powers: [f64; MAX_TREND_ORDER + 1] = std::array::from_fn(|k| {
            let sum: f64 = (0..=k)
                .map(|j| binomial(k, j) * shift.powi((k - j) as i32) * moments[j])
                .sum();
            sum * a.powi(k as i32)
        });

        let gathered = Gathered {
            r,
            time,
            n_used: self.n_used,
            blocks_used: self.blocks_used,
            raw_std_ent: self.raw_std.stats(),
            dwell_s: median(&mut self.field_durations_s),
            mean_tau_powers,
            mean_sensor_temperature_c: self.sensor_temperature_sum / n,
        };
        let fitted = solve(gathered, &self.r_nom, &self.options)?;
        Ok(ResidualStream {
            fitted,
            r_nom: self.r_nom,
            scanner: BlockScanner::new(&self.options),
            previous_t: f64::NEG_INFINITY,
            n_all: 0,
            n_all_first_pass: self.n_all,
        })
    }
}

/// The second pass of a streamed linear calibration: the same samples again.
pub struct ResidualStream {
    fitted: Fitted,
    r_nom: Matrix3<f64>,
    scanner: BlockScanner,
    previous_t: f64,
    n_all: usize,
    n_all_first_pass: usize,
}

impl ResidualStream {
    /// The next samples of the file, in order, as the first pass saw them.
    pub fn push(&mut self, chunk: &Samples) -> Result<(), EngineError> {
        check_chunk(chunk, self.previous_t)?;
        if let Some(&t) = chunk.t_s.last() {
            self.previous_t = t;
        }
        for ((t, field), raw) in chunk.t_s.iter().zip(&chunk.field_nt).zip(&chunk.raw_ent) {
            let (_, settled) = self.scanner.step(*t, field);
            if settled {
                self.fitted.extremes.push(&(self.r_nom * field), *t, raw);
            }
        }
        self.n_all += chunk.len();
        Ok(())
    }

    /// The calibration; an error where the second pass did not see the first pass's samples.
    pub fn finish(self) -> Result<LinearCalibration, EngineError> {
        if self.n_all != self.n_all_first_pass {
            return Err(EngineError::InvalidArgument(format!(
                "the second pass read {} samples where the first read {}: the data changed between the passes",
                self.n_all, self.n_all_first_pass
            )));
        }
        self.fitted.complete()
    }
}
