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

use super::MAX_TREND_ORDER;
use super::blocks::median;
use super::factor::{FactorStack, binomial, block_factor};
use super::model::{LinearCalibration, LinearOptions, TimeScale};
use super::solve::{
    Excitation, Fitted, Gathered, ResidualExtremes, StatsAccumulator, Trend, check_options,
    fit_time_scale, solve,
};
use crate::engine::EngineError;
use crate::engine::limits::linear_min_samples;
use crate::engine::samples::Samples;

/// Stacked factor rows kept before the stack is folded into its own triangular factor, in
/// units of the factor's width: 64 blocks' worth.
const FOLD_BLOCKS: usize = 64;

/// Settled samples of one block held before they are factored as a piece of it: 2¹⁷ samples
/// (7 MiB; 3.6 hours at 10 Hz, 17 minutes at 128 Hz), so a file that is one long block is
/// read in bounded memory too. A block of the report's programs is a few hundred samples.
pub const DEFAULT_PIECE_SAMPLES: usize = 1 << 17;

/// Used samples kept in memory for the residual pass by default: 2¹⁹ (28 MiB), so a file of
/// up to about half a million samples is read once; past it, the used samples go to the
/// fit's [`UsedSampleSpill`] where it has one, else the file is read a second time.
pub const DEFAULT_RETAINED_SAMPLES: usize = 1 << 19;

/// Where a streamed linear fit keeps its used samples past the in-memory budget, so that the
/// residual pass reads them back rather than parsing the file again (a scratch file, say: the
/// engine does no I/O, the caller gives one). A failure to keep or read them is no error of
/// the fit: it falls back to a second reading of the file.
pub trait UsedSampleSpill: Send {
    /// Appends used samples, in order.
    fn append(&mut self, samples: UsedSamples<'_>) -> Result<(), String>;

    /// Every appended sample again, in order, a run at a time; the bits as appended.
    fn replay(&mut self, each: &mut dyn FnMut(UsedSamples<'_>)) -> Result<(), String>;
}

/// A run of used samples of a linear fit, the three slices of one length.
#[derive(Debug, Clone, Copy)]
pub struct UsedSamples<'a> {
    /// Time of each \[s\].
    pub t_s: &'a [f64],
    /// Raw output of each \[enT\].
    pub raw_ent: &'a [Vector3<f64>],
    /// Applied field of each, coil coordinates \[nT\].
    pub field_nt: &'a [Vector3<f64>],
}

/// Where the used samples of the fit are for its residual pass.
enum Kept {
    /// In memory, while within the budget.
    Memory(Retained),
    /// In the spill, past the budget.
    Spilled(Box<dyn UsedSampleSpill>),
    /// Nowhere: the residual pass needs the samples again.
    Dropped,
}

/// The used samples of the fit, kept while there are no more than a budget of them, so the
/// residual pass needs no second reading.
#[derive(Debug, Clone, Default)]
struct Retained {
    t_s: Vec<f64>,
    raw_ent: Vec<Vector3<f64>>,
    field_nt: Vec<Vector3<f64>>,
}

impl Retained {
    /// The samples kept, as a run.
    fn used(&self) -> UsedSamples<'_> {
        UsedSamples {
            t_s: &self.t_s,
            raw_ent: &self.raw_ent,
            field_nt: &self.field_nt,
        }
    }
}

/// The samples of `samples` a linear fit uses, as a run.
fn used_of(samples: &Samples) -> UsedSamples<'_> {
    UsedSamples {
        t_s: &samples.t_s,
        raw_ent: &samples.raw_ent,
        field_nt: &samples.field_nt,
    }
}

/// Count, mean and sum of squared deviations of the raw output over the pieces of one block,
/// merged piece by piece, for the block's standard deviation.
#[derive(Debug, Clone, Copy)]
struct BlockRaw {
    pieces: usize,
    n: usize,
    mean: Vector3<f64>,
    m2: Vector3<f64>,
    /// The standard deviation of the only piece, where there is one: as the in-memory fit
    /// computes it, bit for bit.
    single_std: Vector3<f64>,
}

impl BlockRaw {
    const EMPTY: BlockRaw = BlockRaw {
        pieces: 0,
        n: 0,
        mean: Vector3::new(0.0, 0.0, 0.0),
        m2: Vector3::new(0.0, 0.0, 0.0),
        single_std: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Adds a piece of `n` samples with its mean and standard deviation (pairwise update).
    fn merge(&mut self, n: usize, mean: &Vector3<f64>, std: &Vector3<f64>) {
        let m2 = std.component_mul(std) * n.saturating_sub(1) as f64;
        if self.n == 0 {
            self.mean = *mean;
            self.m2 = m2;
            self.single_std = *std;
        } else {
            let total = (self.n + n) as f64;
            let delta = mean - self.mean;
            let weight = self.n as f64 * n as f64 / total;
            self.m2 += m2 + delta.component_mul(&delta) * weight;
            self.mean += delta * (n as f64 / total);
        }
        self.n += n;
        self.pieces += 1;
    }

    /// The block's standard deviation per axis.
    fn std(&self) -> Vector3<f64> {
        if self.pieces == 1 {
            self.single_std
        } else if self.n > 1 {
            (self.m2 / (self.n - 1) as f64).map(|v| v.max(0.0).sqrt())
        } else {
            Vector3::zeros()
        }
    }
}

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
    /// The most settled samples of the open block held before they are factored.
    piece_samples: usize,
    /// The raw statistics of the open block's pieces factored so far.
    block_raw: BlockRaw,
    /// Every used sample so far: in memory while within `retain_samples`, then in the spill.
    kept: Kept,
    retain_samples: usize,
    /// Where the used samples go past `retain_samples`, until they do.
    spill: Option<Box<dyn UsedSampleSpill>>,
}

impl LinearStream {
    /// A first pass for a measurement taken in a position with nominal rotation `r_nom`.
    pub fn new(r_nom: &Matrix3<f64>, options: &LinearOptions) -> Result<Self, EngineError> {
        Self::with_piece_samples(r_nom, options, DEFAULT_PIECE_SAMPLES)
    }

    /// Keeps up to `samples` used samples in memory (instead of [`DEFAULT_RETAINED_SAMPLES`])
    /// so that the residual pass needs no second reading; past them, the spill takes them
    /// ([`Self::spilling`]) or the residual pass needs the samples again.
    pub fn retaining(mut self, samples: usize) -> Self {
        self.retain_samples = samples;
        self
    }

    /// Keeps the used samples past the in-memory budget in `spill`, so the residual pass
    /// needs no second reading whatever the length of the file.
    pub fn spilling(mut self, spill: Box<dyn UsedSampleSpill>) -> Self {
        self.spill = Some(spill);
        self
    }

    /// [`Self::new`], holding at most `piece_samples` settled samples of a block before
    /// factoring them as a piece of it (memory against a last-place difference from the
    /// in-memory fit in blocks longer than that).
    pub fn with_piece_samples(
        r_nom: &Matrix3<f64>,
        options: &LinearOptions,
        piece_samples: usize,
    ) -> Result<Self, EngineError> {
        check_options(options)?;
        if piece_samples == 0 {
            return Err(EngineError::InvalidArgument(
                "a block must be factored in pieces of at least one sample".into(),
            ));
        }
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
            piece_samples,
            block_raw: BlockRaw::EMPTY,
            kept: Kept::Memory(Retained::default()),
            retain_samples: DEFAULT_RETAINED_SAMPLES,
            spill: None,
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
                if self.settled.len() >= self.piece_samples {
                    let open = self.scanner.open.expect("a settled sample is in a block");
                    self.factor_piece(open.exact.then_some(open.first_field));
                }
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
        if !self.settled.is_empty() {
            let block = &closed.block;
            self.factor_piece(block.exact.then_some(block.first_field));
        }
        if self.block_raw.pieces > 0 {
            self.raw_std.push(&self.block_raw.std());
            self.blocks_used += 1;
            self.block_raw = BlockRaw::EMPTY;
        }
    }

    /// The settled samples held of the open block enter the fit; `constant_field` is the
    /// field every one of them carries, where they all carry the same.
    fn factor_piece(&mut self, constant_field: Option<Vector3<f64>>) {
        let len = self.settled.len();
        let first_t = self.settled.t_s[0];
        let provisional = *self
            .provisional
            .get_or_insert_with(|| TimeScale::new(first_t, 1.0));
        let excitation = self
            .excitation
            .get_or_insert_with(|| Excitation::new(self.settled.field_nt[0]));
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
        self.block_raw
            .merge(len, &factor.raw_mean_ent, &factor.raw_std_ent);
        self.keep_settled();
        self.last_used_t = self.settled.t_s[len - 1];
        self.n_used += len;
        self.settled.clear();
    }

    /// Keeps the settled samples just factored for the residual pass: in memory while within
    /// the budget, then (with those in memory before them) in the spill, else nowhere.
    fn keep_settled(&mut self) {
        let settled = &self.settled;
        self.kept = match std::mem::replace(&mut self.kept, Kept::Dropped) {
            Kept::Memory(mut kept) if kept.t_s.len() + settled.len() <= self.retain_samples => {
                kept.t_s.extend_from_slice(&settled.t_s);
                kept.raw_ent.extend_from_slice(&settled.raw_ent);
                kept.field_nt.extend_from_slice(&settled.field_nt);
                Kept::Memory(kept)
            }
            Kept::Memory(kept) => match self.spill.take() {
                Some(mut spill) => {
                    let appended = spill
                        .append(kept.used())
                        .and_then(|()| spill.append(used_of(settled)));
                    match appended {
                        Ok(()) => Kept::Spilled(spill),
                        Err(_) => Kept::Dropped,
                    }
                }
                None => Kept::Dropped,
            },
            Kept::Spilled(mut spill) => match spill.append(used_of(settled)) {
                Ok(()) => Kept::Spilled(spill),
                Err(_) => Kept::Dropped,
            },
            Kept::Dropped => Kept::Dropped,
        };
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
            trends: vec![Trend {
                time,
                mean_tau_powers,
                samples: self.n_all,
            }],
            n_used: self.n_used,
            blocks_used: self.blocks_used,
            raw_std_ent: self.raw_std.stats(),
            dwell_s: median(&mut self.field_durations_s),
            mean_sensor_temperature_c: self.sensor_temperature_sum / n,
        };
        let mut fitted = solve(gathered, &self.r_nom, &self.options)?;
        let r_nom = self.r_nom;
        let push = |extremes: &mut ResidualExtremes, run: UsedSamples<'_>| {
            for ((t, raw), field) in run.t_s.iter().zip(run.raw_ent).zip(run.field_nt) {
                extremes.push(&(r_nom * field), *t, raw);
            }
        };
        let complete = match std::mem::replace(&mut self.kept, Kept::Dropped) {
            Kept::Memory(kept) => {
                push(&mut fitted.extremes, kept.used());
                true
            }
            Kept::Spilled(mut spill) => {
                // Found on a copy, so that a spill failing part way leaves the extremes to
                // the second reading untouched.
                let mut extremes = fitted.extremes.clone();
                let replayed = spill.replay(&mut |run| push(&mut extremes, run));
                if replayed.is_ok() {
                    fitted.extremes = extremes;
                }
                replayed.is_ok()
            }
            Kept::Dropped => false,
        };
        Ok(ResidualStream {
            fitted,
            r_nom: self.r_nom,
            scanner: BlockScanner::new(&self.options),
            previous_t: f64::NEG_INFINITY,
            n_all: 0,
            n_all_first_pass: self.n_all,
            complete,
        })
    }
}

/// The second pass of a streamed linear calibration: the same samples again, unless the first
/// pass kept them all ([`Self::needs_samples`]).
pub struct ResidualStream {
    fitted: Fitted,
    r_nom: Matrix3<f64>,
    scanner: BlockScanner,
    previous_t: f64,
    n_all: usize,
    n_all_first_pass: usize,
    /// The first pass kept every used sample and found the extremes already.
    complete: bool,
}

impl ResidualStream {
    /// Whether the samples must be given again: false where the first pass kept every used
    /// sample (no more than its budget), and [`Self::finish`] may be called at once.
    pub fn needs_samples(&self) -> bool {
        !self.complete
    }

    /// The next samples of the file, in order, as the first pass saw them.
    pub fn push(&mut self, chunk: &Samples) -> Result<(), EngineError> {
        if self.complete {
            return Err(EngineError::InvalidArgument(
                "the first pass kept every used sample: the residual pass takes no more".into(),
            ));
        }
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
        if !self.complete && self.n_all != self.n_all_first_pass {
            return Err(EngineError::InvalidArgument(format!(
                "the second pass read {} samples where the first read {}: the data changed between the passes",
                self.n_all, self.n_all_first_pass
            )));
        }
        self.fitted.complete()
    }
}
