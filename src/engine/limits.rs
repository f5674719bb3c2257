//! Every limit the engine sets on what a campaign may ask of it, stated once. The engine
//! refuses a request beyond one of them at run time; `check` reads the same numbers and reports
//! the declaration that breaks one, on its span, before any data are read. [`Limit::ALL`]
//! lists them so that a test can hold each to its diagnostic.

/// Highest order of the linear calibration's polynomial offset trend `B^or(t)`.
pub const MAX_TREND_ORDER: usize = 3;

/// Highest order of a thermal polynomial (the report's tables have room for orders 0 to 5).
pub const MAX_THERMAL_ORDER: usize = 5;

/// Fewest samples (after the settle time) of one AC segment from which a frequency is fitted.
pub const MIN_SEGMENT_SAMPLES: usize = 20;

/// Fewest cycles of the (aliased) sinusoid a segment needs for its frequency to be fitted.
pub const MIN_CYCLES: f64 = 2.0;

/// Fewest beat cycles between the alias and Nyquist (at Nyquist sine and phase are confounded).
pub const MIN_NYQUIST_BEATS: f64 = 2.0;

/// Smallest ratio of fitted amplitude to residual scatter for a segment's frequency to be
/// trusted. It depends on the data, not on the campaign, so `check` cannot test it.
pub const MIN_AMPLITUDE_SNR: f64 = 20.0;

/// Largest relative difference between the sample rate a campaign declares and the rate of
/// its data (their time stamps, and for frequency steps the fitted `f_s`): 1 %.
pub const MAX_RATE_DEVIATION: f64 = 0.01;

/// Seconds an offset calculation drops after every turn of the box: it is turned by hand and
/// the sensor needs a moment to come to rest. An offset program must dwell longer.
pub const OFFSET_SETTLE_S: f64 = 10.0;

/// Seconds a frequency analysis drops at the start of every segment (switching transients).
pub const FREQUENCY_SETTLE_S: f64 = 2.0;

/// The largest field a coil facility applies, or a magnetometer records, that an analysis
/// takes \[nT, enT\]: 0.1 T, a hundred times more than any calibration needs and far below
/// where sums of its squares lose precision.
pub const MAX_FIELD_NT: f64 = 1e8;

/// The largest time stamp of a recording \[s\]: about 30 years.
pub const MAX_TIME_S: f64 = 1e9;

/// The hottest temperature an instrument can record [°C]; the coldest is absolute zero.
pub const MAX_TEMPERATURE_C: f64 = 1000.0;

/// The highest applied frequency \[Hz\].
pub const MAX_FREQUENCY_HZ: f64 = 1e7;

/// The longest recording one field program may make \[s\]: a day. The facility's programs
/// last minutes (the report's longest, FREQ10000, 45 minutes); a program beyond this is a
/// typing mistake, and simulating it would take hours and gigabytes.
pub const MAX_PROGRAM_DURATION_S: f64 = 86_400.0;

/// The most samples one recording may hold: a day at about 580 Hz. A twin asked for more
/// refuses, rather than fill the memory.
pub const MAX_RECORDING_SAMPLES: usize = 50_000_000;

/// The most field steps (levels × axes × signs, visits, frequencies) one program may have.
pub const MAX_PROGRAM_STEPS: usize = 100_000;

/// Fewest samples a linear calibration with an offset trend of `trend_order` needs after the
/// settle time: one more than its parameters (three raw columns and `trend_order + 1` trend
/// coefficients per output axis).
pub fn linear_min_samples(trend_order: usize) -> usize {
    3 + trend_order + 1 + 1
}

/// Fewest inputs a thermal polynomial of `order` needs: one per coefficient.
pub fn thermal_min_inputs(order: usize) -> usize {
    order + 1
}

/// Why the design alone (frequency, rate, length) rules out fitting a frequency to a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentLimit {
    /// Fewer than [`MIN_SEGMENT_SAMPLES`] samples.
    TooFewSamples(usize),
    /// The alias makes fewer than [`MIN_CYCLES`] cycles: too close to a multiple of `f_s`.
    NearMultipleOfRate {
        /// Cycles in the segment.
        cycles: f64,
    },
    /// The alias is within [`MIN_NYQUIST_BEATS`] beat cycles of Nyquist.
    NearNyquist {
        /// Beat cycles in the segment.
        beats: f64,
    },
}

/// Whether a segment of `samples` samples of a field at `f_hz`, sampled at `rate_hz`, can give
/// the sampling frequency at all; `None` when it can.
pub fn segment_limit(f_hz: f64, rate_hz: f64, samples: usize) -> Option<SegmentLimit> {
    if samples < MIN_SEGMENT_SAMPLES {
        return Some(SegmentLimit::TooFewSamples(samples));
    }
    let mu = f_hz / rate_hz;
    let alias = (mu - mu.round()).abs();
    let cycles = alias * samples as f64;
    if cycles < MIN_CYCLES {
        return Some(SegmentLimit::NearMultipleOfRate { cycles });
    }
    let beats = (0.5 - alias) * samples as f64;
    if beats < MIN_NYQUIST_BEATS {
        return Some(SegmentLimit::NearNyquist { beats });
    }
    None
}

/// Each limit a campaign's declarations can break, for the test that holds every one to a
/// diagnostic of `check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// [`MAX_TREND_ORDER`].
    TrendOrder,
    /// [`MAX_THERMAL_ORDER`].
    ThermalOrder,
    /// [`thermal_min_inputs`].
    ThermalInputs,
    /// [`linear_min_samples`], with the program's blocks, dwell, settle time and rate.
    LinearSamples,
    /// A linear calibration needs field on all three coil axes, or `Φ` is undetermined.
    LinearExcitation,
    /// A linear step's settle time must be shorter than the program's dwell.
    LinearSettle,
    /// [`OFFSET_SETTLE_S`] against the offset program's dwell.
    OffsetSettle,
    /// [`segment_limit`]: at least one segment of a frequency program must give `f_s`.
    FrequencySegments,
    /// [`MAX_RATE_DEVIATION`]: the twin must record at the declared rate.
    TwinRate,
    /// [`MAX_PROGRAM_DURATION_S`] and [`MAX_PROGRAM_STEPS`].
    ProgramLength,
}

impl Limit {
    /// Every limit.
    pub const ALL: [Limit; 10] = [
        Limit::TrendOrder,
        Limit::ThermalOrder,
        Limit::ThermalInputs,
        Limit::LinearSamples,
        Limit::LinearExcitation,
        Limit::LinearSettle,
        Limit::OffsetSettle,
        Limit::FrequencySegments,
        Limit::TwinRate,
        Limit::ProgramLength,
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_near_a_multiple_of_the_rate_or_nyquist_give_no_frequency() {
        // 58 s of 10 Hz data: 1 Hz is fine, 10 Hz aliases to DC, 5 Hz sits on Nyquist.
        assert_eq!(segment_limit(1.0, 10.0, 580), None);
        assert!(matches!(
            segment_limit(10.0, 10.0, 580),
            Some(SegmentLimit::NearMultipleOfRate { .. })
        ));
        assert!(matches!(
            segment_limit(5.0, 10.0, 580),
            Some(SegmentLimit::NearNyquist { .. })
        ));
        assert_eq!(
            segment_limit(1.0, 10.0, 19),
            Some(SegmentLimit::TooFewSamples(19))
        );
    }
}
