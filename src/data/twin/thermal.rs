//! The temperatures the twin records: the sensor's from a first-order model of the thermal box
//! driven by the campaign's set-points, and the coil system's from the campaign's readings of
//! its channel. The campaign's events arrive as [`ThermalEvent`]s on one time axis (the plan
//! places them); the model's constants are the twin truth's `[thermal]` and `[coil]`.

use super::{FieldProgram, MeasurementSetup, Recording, TwinTruth};

/// What happens to the thermal box at a moment of the campaign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThermalEvent {
    /// The control drives the sensor to this temperature [°C].
    SetPoint(f64),
    /// The control is off: the box drifts to the hall.
    Off,
    /// A thermistor reading of the sensor channel [°C]: where the sensor really is.
    SensorReading(f64),
    /// A thermistor reading of the coil-system channel [°C].
    CoilReading(f64),
}

/// The first-order thermal box: set-points, control off and readings on one time axis.
#[derive(Debug, Clone)]
pub struct ThermalTimeline {
    /// Events sorted by time \[s\].
    events: Vec<(f64, ThermalEvent)>,
    ambient_c: f64,
    active_time_constant_s: f64,
    passive_time_constant_s: f64,
    coil_default_c: f64,
}

impl ThermalTimeline {
    /// The timeline of `events` (seconds since the campaign's first day began) in the box and
    /// coil system of `truth`.
    pub fn new(events: &[(f64, ThermalEvent)], truth: &TwinTruth) -> Self {
        let mut events = events.to_vec();
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        ThermalTimeline {
            events,
            ambient_c: truth.thermal.ambient_c,
            active_time_constant_s: truth.thermal.time_constant_min * 60.0,
            passive_time_constant_s: truth.thermal.passive_time_constant_h * 3600.0,
            coil_default_c: truth.coil.temperature_c,
        }
    }

    /// Sensor temperature at `t_s` [°C].
    pub fn sensor_at(&self, t_s: f64) -> f64 {
        let mut temperature = self.ambient_c;
        // (target, time constant) in force; the campaign starts with the control off.
        let mut drive = (self.ambient_c, self.passive_time_constant_s);
        let mut now = f64::NEG_INFINITY;
        for &(time, event) in &self.events {
            if time > t_s {
                break;
            }
            temperature = relax(temperature, drive, time - now);
            now = time;
            match event {
                ThermalEvent::SetPoint(c) => drive = (c, self.active_time_constant_s),
                ThermalEvent::Off => drive = (self.ambient_c, self.passive_time_constant_s),
                ThermalEvent::SensorReading(c) => temperature = c,
                ThermalEvent::CoilReading(_) => {}
            }
        }
        relax(temperature, drive, t_s - now)
    }

    /// Coil-system temperature at `t_s` [°C]: linear between the campaign's readings of the
    /// coil channel, the nearest reading before the first and after the last, and the truth's
    /// `coil.temperature_c` where the campaign has none.
    pub fn coil_at(&self, t_s: f64) -> f64 {
        let readings: Vec<(f64, f64)> = self
            .events
            .iter()
            .filter_map(|&(time, e)| match e {
                ThermalEvent::CoilReading(c) => Some((time, c)),
                _ => None,
            })
            .collect();
        let (Some(first), Some(last)) = (readings.first(), readings.last()) else {
            return self.coil_default_c;
        };
        if t_s <= first.0 {
            return first.1;
        }
        if t_s >= last.0 {
            return last.1;
        }
        let i = readings.partition_point(|(time, _)| *time <= t_s);
        let ((t0, c0), (t1, c1)) = (readings[i - 1], readings[i]);
        if t1 > t0 {
            c0 + (c1 - c0) * (t_s - t0) / (t1 - t0)
        } else {
            c1
        }
    }
}

fn relax(from: f64, (to, time_constant_s): (f64, f64), dt: f64) -> f64 {
    if !dt.is_finite() {
        return from;
    }
    to + (from - to) * (-dt.max(0.0) / time_constant_s).exp()
}

/// The setups of `recordings` as `truth` plays them: each recording's temperatures from the
/// timeline of `events`, and a zero-field run cut to the truth's `recorder.max_zero_field_s`.
pub fn setups(
    truth: &TwinTruth,
    recordings: &[Recording],
    events: &[(f64, ThermalEvent)],
) -> Vec<MeasurementSetup> {
    let timeline = ThermalTimeline::new(events, truth);
    recordings
        .iter()
        .map(|r| {
            let program = match &r.program {
                FieldProgram::ZeroField { duration_s } => FieldProgram::ZeroField {
                    duration_s: duration_s.min(truth.recorder.max_zero_field_s),
                },
                other => other.clone(),
            };
            let duration_s: f64 = program.segments().iter().map(|s| s.duration_s).sum();
            let end_s = r.start_s + duration_s;
            MeasurementSetup {
                file: r.file.clone(),
                program,
                orientation: r.orientation.clone(),
                positions: r.positions.clone(),
                start_s: r.start_s,
                sensor_temperature_c: (timeline.sensor_at(r.start_s), timeline.sensor_at(end_s)),
                coil_temperature_c: Some((timeline.coil_at(r.start_s), timeline.coil_at(end_s))),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timeline(events: Vec<(f64, ThermalEvent)>) -> ThermalTimeline {
        ThermalTimeline {
            events,
            ambient_c: 16.0,
            active_time_constant_s: 2400.0,
            passive_time_constant_s: 36_000.0,
            coil_default_c: 18.0,
        }
    }

    #[test]
    fn the_box_relaxes_to_its_set_point_and_readings_reset_it() {
        let timeline = timeline(vec![
            (0.0, ThermalEvent::SensorReading(16.0)),
            (100.0, ThermalEvent::SetPoint(-10.0)),
            (10_000.0, ThermalEvent::SensorReading(0.0)),
            (20_000.0, ThermalEvent::Off),
        ]);
        assert_eq!(timeline.sensor_at(50.0), 16.0);
        let t = timeline.sensor_at(100.0 + 2400.0);
        assert!((t - (-10.0 + 26.0 * (-1.0f64).exp())).abs() < 1e-9, "{t}");
        assert_eq!(timeline.sensor_at(10_000.0), 0.0);
        let before_off = timeline.sensor_at(20_000.0);
        let later = timeline.sensor_at(20_000.0 + 36_000.0);
        assert!((later - (16.0 + (before_off - 16.0) * (-1.0f64).exp())).abs() < 1e-9);
    }

    #[test]
    fn the_coil_follows_its_readings_and_the_truth_without_them() {
        assert_eq!(timeline(vec![]).coil_at(123.0), 18.0);
        let readings = timeline(vec![
            (1000.0, ThermalEvent::CoilReading(20.0)),
            (3000.0, ThermalEvent::CoilReading(22.0)),
            (2000.0, ThermalEvent::SetPoint(-10.0)),
        ]);
        assert_eq!(readings.coil_at(0.0), 20.0);
        assert!((readings.coil_at(2000.0) - 21.0).abs() < 1e-12);
        assert_eq!(readings.coil_at(9000.0), 22.0);
    }
}
