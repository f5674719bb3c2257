//! Sample columns of one measurement, as the engine sees them: no file format, no names.

use nalgebra::Vector3;
use std::ops::Range;

use super::EngineError;

/// The samples of one measurement (one CCR file), column by column.
///
/// Vectors are `[x, y, z]`: the applied field in coil coordinates, the raw output in sensor
/// coordinates. Every column has one entry per sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    /// Recorder time stamps since the start of the file \[s\], strictly increasing.
    pub t_s: Vec<f64>,
    /// Applied reference field `B^FLD` in coil coordinates \[nT\].
    pub field_nt: Vec<Vector3<f64>>,
    /// Raw magnetometer output `B^r` \[enT\].
    pub raw_ent: Vec<Vector3<f64>>,
    /// Sensor temperature channel (T59) [°C].
    pub t_sensor_c: Vec<f64>,
    /// Coil-system temperature channel (T29) [°C].
    pub t_coil_c: Vec<f64>,
    /// Mounting position of each sample, where the file records it.
    pub position: Option<Vec<i64>>,
    /// Frequency of the applied AC field \[Hz\], 0 for DC samples, where the file records it.
    pub freq_hz: Option<Vec<f64>>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Appends every sample of `other`, each optional column where both have it.
    pub fn append(&mut self, other: &Samples) {
        self.t_s.extend_from_slice(&other.t_s);
        self.field_nt.extend_from_slice(&other.field_nt);
        self.raw_ent.extend_from_slice(&other.raw_ent);
        self.t_sensor_c.extend_from_slice(&other.t_sensor_c);
        self.t_coil_c.extend_from_slice(&other.t_coil_c);
        if let (Some(to), Some(from)) = (self.position.as_mut(), other.position.as_ref()) {
            to.extend_from_slice(from);
        }
        if let (Some(to), Some(from)) = (self.freq_hz.as_mut(), other.freq_hz.as_ref()) {
            to.extend_from_slice(from);
        }
    }

    /// Room for `additional` more samples in every column, so a reader that knows about how
    /// many are coming fills them without growing them step by step.
    pub fn reserve(&mut self, additional: usize) {
        self.t_s.reserve(additional);
        self.field_nt.reserve(additional);
        self.raw_ent.reserve(additional);
        self.t_sensor_c.reserve(additional);
        self.t_coil_c.reserve(additional);
        if let Some(p) = self.position.as_mut() {
            p.reserve(additional);
        }
        if let Some(f) = self.freq_hz.as_mut() {
            f.reserve(additional);
        }
    }

    /// Removes every sample and keeps the room, and which optional columns there are: a chunk
    /// of a streamed file is read into the same samples again and again.
    pub fn clear(&mut self) {
        self.t_s.clear();
        self.field_nt.clear();
        self.raw_ent.clear();
        self.t_sensor_c.clear();
        self.t_coil_c.clear();
        self.position.iter_mut().for_each(Vec::clear);
        self.freq_hz.iter_mut().for_each(Vec::clear);
    }

    /// Checks that the columns agree in length and hold only finite numbers, and that time
    /// increases strictly.
    pub fn validate(&self) -> Result<(), EngineError> {
        let n = self.t_s.len();
        let lengths = [
            ("field", self.field_nt.len()),
            ("raw", self.raw_ent.len()),
            ("t_sensor", self.t_sensor_c.len()),
            ("t_coil", self.t_coil_c.len()),
            ("position", self.position.as_ref().map_or(n, Vec::len)),
            ("freq_hz", self.freq_hz.as_ref().map_or(n, Vec::len)),
        ];
        if let Some((name, len)) = lengths.iter().find(|(_, len)| *len != n) {
            return Err(EngineError::ColumnLengths(format!(
                "t has {n} samples, {name} has {len}"
            )));
        }
        let finite = |name: &str, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(EngineError::NonFinite(format!("column {name}")))
            }
        };
        finite("t", all_finite(&self.t_s))?;
        finite("fld", all_finite_3(&self.field_nt))?;
        finite("raw", all_finite_3(&self.raw_ent))?;
        finite("t_sensor", all_finite(&self.t_sensor_c))?;
        finite("t_coil", all_finite(&self.t_coil_c))?;
        if let Some(f) = &self.freq_hz {
            finite("freq_hz", all_finite(f))?;
        }
        // Finite but impossible values would overflow the sums of squares of a fit.
        use super::limits::{MAX_FIELD_NT, MAX_FREQUENCY_HZ, MAX_TEMPERATURE_C, MAX_TIME_S};
        let within = |name: &str, ok: bool, limit: String| {
            if ok {
                Ok(())
            } else {
                Err(EngineError::InvalidArgument(format!(
                    "column {name} holds a value beyond what an instrument records ({limit})"
                )))
            }
        };
        let max3 = |v: &[Vector3<f64>]| v.iter().map(|x| x.amax()).fold(0.0, f64::max);
        let in_range = |v: &[f64], lo: f64, hi: f64| v.iter().all(|x| (lo..=hi).contains(x));
        within(
            "t",
            in_range(&self.t_s, -MAX_TIME_S, MAX_TIME_S),
            format!("|t| ≤ {MAX_TIME_S:e} s"),
        )?;
        within(
            "fld",
            max3(&self.field_nt) <= MAX_FIELD_NT,
            format!("|B| ≤ {MAX_FIELD_NT:e} nT"),
        )?;
        within(
            "raw",
            max3(&self.raw_ent) <= MAX_FIELD_NT,
            format!("|B^r| ≤ {MAX_FIELD_NT:e} enT"),
        )?;
        for (name, column) in [("t_sensor", &self.t_sensor_c), ("t_coil", &self.t_coil_c)] {
            within(
                name,
                in_range(column, -273.15, MAX_TEMPERATURE_C),
                format!("−273.15 to {MAX_TEMPERATURE_C} °C"),
            )?;
        }
        if let Some(f) = &self.freq_hz {
            within(
                "freq_hz",
                in_range(f, 0.0, MAX_FREQUENCY_HZ),
                format!("0 to {MAX_FREQUENCY_HZ:e} Hz"),
            )?;
        }
        // Count first, branch-free; look for the place only when there is one.
        let not_increasing = self
            .t_s
            .windows(2)
            .fold(0usize, |n, w| n + usize::from(w[1] <= w[0]));
        if not_increasing > 0
            && let Some(i) = self.t_s.windows(2).position(|w| w[1] <= w[0])
        {
            return Err(EngineError::InvalidArgument(format!(
                "time does not increase at sample {}: t = {} s follows t = {} s",
                i + 1,
                self.t_s[i + 1],
                self.t_s[i]
            )));
        }
        Ok(())
    }

    /// Median spacing of the time stamps \[s\]: the recorder's nominal sample period.
    pub fn median_dt_s(&self) -> Option<f64> {
        let mut dt: Vec<f64> = self.t_s.windows(2).map(|w| w[1] - w[0]).collect();
        if dt.is_empty() {
            return None;
        }
        let mid = dt.len() / 2;
        let (_, m, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
        Some(*m)
    }

    /// Checks that the recorder's time stamps are at `declared_hz`, within
    /// [`MAX_RATE_DEVIATION`](super::limits::MAX_RATE_DEVIATION).
    pub fn check_rate(&self, declared_hz: f64) -> Result<(), EngineError> {
        let Some(recorded_hz) = self.median_dt_s().filter(|dt| *dt > 0.0).map(|dt| 1.0 / dt) else {
            return Ok(());
        };
        check_rate(
            declared_hz,
            recorded_hz,
            "from the median step of the time stamps",
        )
    }

    /// Mean of the sensor temperature over the whole file [°C].
    pub fn mean_sensor_temperature_c(&self) -> f64 {
        mean(&self.t_sensor_c)
    }
}

/// Checks a rate found in the data, `recorded_hz` (found as `how` says), against the declared
/// one: more than [`MAX_RATE_DEVIATION`](super::limits::MAX_RATE_DEVIATION) apart is an error
/// that names both.
pub fn check_rate(
    declared_hz: f64,
    recorded_hz: f64,
    how: &'static str,
) -> Result<(), EngineError> {
    let max_deviation = super::limits::MAX_RATE_DEVIATION;
    if (recorded_hz - declared_hz).abs() <= max_deviation * declared_hz.abs() {
        return Ok(());
    }
    // Six significant digits: enough to tell 9.9992 Hz from 10 Hz, never a float's tail.
    let rounded = format!("{recorded_hz:.5e}").parse().unwrap_or(recorded_hz);
    Err(EngineError::SampleRateMismatch {
        declared_hz,
        recorded_hz: rounded,
        how,
        max_deviation,
    })
}

/// Whether every value is finite. `x · 0` is 0 for a finite `x` and NaN otherwise, and NaN
/// sticks in a sum; four independent sums let the compiler vectorise the loop (a single
/// float sum or a short-circuiting `all` would not).
fn all_finite(values: &[f64]) -> bool {
    let chunks = values.chunks_exact(4);
    let tail_ok = chunks.remainder().iter().all(|v| v.is_finite());
    let mut lanes = [0.0f64; 4];
    for chunk in chunks {
        for (lane, v) in lanes.iter_mut().zip(chunk) {
            *lane += v * 0.0;
        }
    }
    tail_ok && lanes.iter().all(|lane| *lane == 0.0)
}

/// [`all_finite`] for vectors, over their components.
fn all_finite_3(values: &[Vector3<f64>]) -> bool {
    all_finite(bytemuck::cast_slice(values))
}

/// Arithmetic mean (0 for an empty slice).
pub(crate) fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// Splits samples into maximal runs in which `same(first, current)` holds, returning index
/// ranges in order. Used for blocks of constant field and for runs of constant position.
pub(crate) fn runs<T>(values: &[T], same: impl Fn(&T, &T) -> bool) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..values.len() {
        if !same(&values[start], &values[i]) {
            out.push(start..i);
            start = i;
        }
    }
    if !values.is_empty() {
        out.push(start..values.len());
    }
    out
}

/// The part of `range` whose time stamps lie at least `settle_s` after its first sample.
pub(crate) fn settled(t_s: &[f64], range: Range<usize>, settle_s: f64) -> Range<usize> {
    let t0 = t_s[range.start];
    let skip = t_s[range.clone()].partition_point(|t| *t < t0 + settle_s);
    range.start + skip..range.end
}

/// Per-axis running mean and variance from sums shifted by the first value, which keeps them
/// accurate for data far from zero (a block at 11 000 nT with 0.05 nT of noise) without a
/// division per sample.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Moments {
    n: usize,
    shift: Vector3<f64>,
    sum: Vector3<f64>,
    sum_squares: Vector3<f64>,
}

impl Moments {
    #[inline]
    pub(crate) fn push(&mut self, v: &Vector3<f64>) {
        if self.n == 0 {
            self.shift = *v;
        }
        self.n += 1;
        let d = v - self.shift;
        self.sum += d;
        self.sum_squares += d.component_mul(&d);
    }

    pub(crate) fn of(values: &[Vector3<f64>]) -> Self {
        let mut m = Moments::default();
        values.iter().for_each(|v| m.push(v));
        m
    }

    pub(crate) fn count(&self) -> usize {
        self.n
    }

    pub(crate) fn mean(&self) -> Vector3<f64> {
        if self.n == 0 {
            Vector3::zeros()
        } else {
            self.shift + self.sum / self.n as f64
        }
    }

    /// Sample standard deviation (n − 1 in the denominator); 0 for fewer than two samples.
    pub(crate) fn std(&self) -> Vector3<f64> {
        if self.n < 2 {
            return Vector3::zeros();
        }
        let n = self.n as f64;
        Vector3::from_fn(|a, _| {
            ((self.sum_squares[a] - self.sum[a] * self.sum[a] / n) / (n - 1.0))
                .max(0.0)
                .sqrt()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_split_on_change() {
        let v = [1, 1, 2, 2, 2, 1];
        assert_eq!(runs(&v, |a, b| a == b), vec![0..2, 2..5, 5..6]);
        assert!(runs::<i32>(&[], |a, b| a == b).is_empty());
    }

    #[test]
    fn settled_drops_the_first_seconds() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        assert_eq!(settled(&t, 10..50, 2.0), 30..50);
        assert_eq!(settled(&t, 10..20, 2.0), 20..20);
    }

    #[test]
    fn moments_match_two_pass() {
        let v: Vec<Vector3<f64>> = (0..10)
            .map(|i| Vector3::new(i as f64, (i * i) as f64, 1.0))
            .collect();
        let m = Moments::of(&v);
        assert!((m.mean().x - 4.5).abs() < 1e-12);
        let var: f64 = (0..10).map(|i| (i as f64 - 4.5).powi(2)).sum::<f64>() / 9.0;
        assert!((m.std().x - var.sqrt()).abs() < 1e-12);
        assert_eq!(m.std().z, 0.0);
    }
}
