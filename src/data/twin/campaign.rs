//! From a campaign to the setups the twin plays: for every data-table row, its field program,
//! where the sensor sat, when it was recorded and how warm the sensor was.
//!
//! The sensor temperature follows the day's set-points through a first-order model of the
//! thermal box (`[thermal]` of the twin): the sensor approaches the latest set-point with the
//! box's time constant, starting from the hall temperature, and every thermistor reading of the
//! sensor channel resets it to the reading. Set-points without a time cannot be placed and are
//! reported, not guessed.

use nalgebra::Matrix3;
use std::collections::BTreeMap;

use super::{FieldProgram, MeasurementSetup, Orientation, TwinTruth};
use crate::engine::CoilAxis;
use crate::syntax::{Campaign, Date, EventKind, ProgramKind, StepKind, file_time_of_day_s};

/// A row the twin cannot simulate, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Skipped {
    /// The file.
    pub file: String,
    /// Why.
    pub reason: String,
}

/// The setups of a campaign's measurements, and what could not be set up.
#[derive(Debug, Clone, Default)]
pub struct CampaignSetups {
    /// One setup per simulable row, in table order.
    pub setups: Vec<MeasurementSetup>,
    /// Rows without data or with an incomplete description.
    pub skipped: Vec<Skipped>,
    /// Things the twin had to ignore (set-points without a time).
    pub warnings: Vec<String>,
}

/// Longest zero-field recording the twin writes \[s\]: the facility ran them all night, but
/// nothing analyses them and half an hour shows what they hold.
pub const MAX_ZERO_FIELD_S: f64 = 1800.0;

/// Rotation from coil to sensor coordinates for a box at `elevation_deg` and `azimuth_deg`, in
/// the convention of the report's positions: azimuth 180° and elevation 0° is the standard
/// alignment, azimuth 0° turns the box about the vertical, elevation 90° tips it so that
/// `X_m = −Z_c` (positions 1 to 4 of the MASCOT report come out exactly).
pub fn box_rotation(elevation_deg: f64, azimuth_deg: f64) -> Matrix3<f64> {
    let (se, ce) = (-elevation_deg).to_radians().sin_cos();
    let (sa, ca) = (azimuth_deg - 180.0).to_radians().sin_cos();
    let tilt = Matrix3::new(ce, 0.0, se, 0.0, 1.0, 0.0, -se, 0.0, ce);
    let turn = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
    tilt * turn
}

fn orientation(campaign: &Campaign, name: &str) -> Option<Orientation> {
    let position = campaign.position(name)?;
    let r_nom = position.mapping()?.r_nom().ok()?;
    Some(Orientation {
        position: Some(name.to_string()),
        coil_to_sensor: r_nom,
    })
}

/// What happens to the thermal box at a moment of the campaign.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ThermalEvent {
    /// The control drives the sensor to this temperature [°C].
    SetPoint(f64),
    /// The control is off: the box drifts to the hall.
    Off,
    /// A thermistor reading of the sensor [°C]: where the sensor really is.
    Reading(f64),
}

/// The first-order thermal box: set-points, control off and readings on one time axis.
struct ThermalTimeline {
    /// Events sorted by time \[s\].
    events: Vec<(f64, ThermalEvent)>,
    ambient_c: f64,
    active_time_constant_s: f64,
    passive_time_constant_s: f64,
}

impl ThermalTimeline {
    /// Sensor temperature at `t_s`.
    fn at(&self, t_s: f64) -> f64 {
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
                ThermalEvent::Reading(c) => temperature = c,
            }
        }
        relax(temperature, drive, t_s - now)
    }
}

fn relax(from: f64, (to, time_constant_s): (f64, f64), dt: f64) -> f64 {
    if !dt.is_finite() {
        return from;
    }
    to + (from - to) * (-dt.max(0.0) / time_constant_s).exp()
}

/// The setups of every measurement of `campaign`, as the twin `truth` plays them.
pub fn campaign_setups(campaign: &Campaign, truth: &TwinTruth) -> CampaignSetups {
    let mut out = CampaignSetups::default();
    let Some(first_day) = campaign.days.first() else {
        return out;
    };
    let epoch = first_day.date.value.days_since_1970();
    let day_start = |date: &Date| (date.days_since_1970() - epoch) as f64 * 86_400.0;
    let sensor_channel = campaign.sensor_channel().unwrap_or("T59").to_string();

    // The thermal timeline over the whole campaign.
    let mut events = Vec::new();
    for day in &campaign.days {
        let start = day_start(&day.date.value);
        for event in &day.events {
            match (&event.kind, &event.time) {
                (EventKind::Target(q), Some(time)) => events.push((
                    start + f64::from(time.value.seconds()),
                    ThermalEvent::SetPoint(q.value.value),
                )),
                (EventKind::TargetOff(_), Some(time)) => {
                    events.push((start + f64::from(time.value.seconds()), ThermalEvent::Off));
                }
                (EventKind::TargetOff(_), None) => out.warnings.push(format!(
                    "{}: `target off` has no time; the twin's thermal model ignores it",
                    day.date.value
                )),
                (EventKind::Target(q), None) => out.warnings.push(format!(
                    "{}: the set-point {} °C has no time; the twin's thermal model ignores it \
                     (write `at HH:MM target …`)",
                    day.date.value, q.value.value
                )),
                (EventKind::Readings(readings), Some(time)) => {
                    for r in readings
                        .iter()
                        .filter(|r| r.channel.value == sensor_channel)
                    {
                        events.push((
                            start + f64::from(time.value.seconds()),
                            ThermalEvent::Reading(r.value.value.value),
                        ));
                    }
                }
                _ => {}
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let thermal = ThermalTimeline {
        events,
        ambient_c: truth.thermal.ambient_c,
        active_time_constant_s: truth.thermal.time_constant_min * 60.0,
        passive_time_constant_s: truth.thermal.passive_time_constant_h * 3600.0,
    };

    // Frequency setups by file, from the steps that analyse them.
    let mut frequency_setups: BTreeMap<&str, Orientation> = BTreeMap::new();
    for step in &campaign.steps {
        if let StepKind::Frequency(f) = &step.kind
            && let (Some(file), Some(elevation), Some(azimuth)) =
                (&f.file, &f.elevation, &f.azimuth)
        {
            frequency_setups.insert(
                file.value.as_str(),
                Orientation {
                    position: None,
                    coil_to_sensor: box_rotation(elevation.value.value, azimuth.value.value),
                },
            );
        }
    }

    // Every row in time order, with its start and the next row's start.
    let row_positions = campaign.row_positions();
    let mut rows = Vec::new();
    for day in &campaign.days {
        for row in &day.rows {
            let start = file_time_of_day_s(&row.file.value).map(|t| day_start(&day.date.value) + t);
            rows.push((
                row,
                start,
                row_positions.get(row.file.value.as_str()).cloned(),
            ));
        }
    }
    let positions: BTreeMap<i64, Orientation> = campaign
        .positions
        .iter()
        .filter_map(|p| {
            let id = p.name.value.parse::<i64>().ok()?;
            Some((id, orientation(campaign, &p.name.value)?))
        })
        .collect();

    for (index, (row, start, position)) in rows.iter().enumerate() {
        let file = row.file.value.clone();
        let skip = |reason: String| Skipped {
            file: file.clone(),
            reason,
        };
        if let Some(why) = &row.no_data {
            out.skipped.push(skip(format!("no data: {}", why.value)));
            continue;
        }
        let Some(start_s) = *start else {
            out.skipped.push(skip(
                "the file name carries no time of day (HH-MM-SS)".into(),
            ));
            continue;
        };
        let Some(program) = campaign.program(&row.program.value) else {
            out.skipped.push(skip(format!(
                "program `{}` is not declared",
                row.program.value
            )));
            continue;
        };
        let next_start = rows[index + 1..].iter().find_map(|(_, s, _)| *s);
        let dwell = program.dwell.as_ref().map(|d| d.value.value);
        let field_program = match program.kind.value {
            ProgramKind::Linearity => {
                let (Some(levels), Some(dwell_s)) = (&program.levels, dwell) else {
                    out.skipped.push(skip(format!(
                        "program {} needs levels and a dwell",
                        program.name.value
                    )));
                    continue;
                };
                let (from, to, step) = (
                    levels.from.value.value,
                    levels.to.value.value,
                    levels.step.value.value,
                );
                if !(step > 0.0 && to >= from) {
                    out.skipped.push(skip(format!(
                        "program {} has no levels",
                        program.name.value
                    )));
                    continue;
                }
                let count = ((to - from) / step + 1e-9).floor() as usize + 1;
                let axes: Vec<CoilAxis> = if program.axes.is_empty() {
                    CoilAxis::ALL.to_vec()
                } else {
                    program.axes.iter().map(|a| a.value).collect()
                };
                FieldProgram::Linearity {
                    axes,
                    levels_nt: (0..count).map(|k| from + step * k as f64).collect(),
                    dwell_s,
                    zero_between: program.zero_between.is_some(),
                }
            }
            ProgramKind::Offset => {
                let Some(dwell_s) = dwell else {
                    out.skipped.push(skip(format!(
                        "program {} needs a dwell",
                        program.name.value
                    )));
                    continue;
                };
                let visits: Option<Vec<i64>> = program
                    .visits
                    .iter()
                    .map(|v| v.value.parse().ok())
                    .collect();
                let Some(visits) = visits.filter(|v| v.iter().all(|id| positions.contains_key(id)))
                else {
                    out.skipped.push(skip("the offset program visits a position without a numeric id and an axis mapping".into()));
                    continue;
                };
                FieldProgram::Offset { visits, dwell_s }
            }
            ProgramKind::ZeroField => FieldProgram::ZeroField {
                duration_s: next_start.map_or(MAX_ZERO_FIELD_S, |next| {
                    (next - start_s).clamp(1.0, MAX_ZERO_FIELD_S)
                }),
            },
            ProgramKind::Frequency => {
                let (Some(axis), Some(pp), Some(dwell_s)) =
                    (&program.axis, &program.peak_to_peak, dwell)
                else {
                    out.skipped.push(skip(format!(
                        "program {} needs an axis, an amplitude and a dwell",
                        program.name.value
                    )));
                    continue;
                };
                FieldProgram::Frequency {
                    axis: axis.value,
                    amplitude_nt: 0.5 * pp.value.value,
                    frequencies_hz: program.frequencies.iter().map(|f| f.value.value).collect(),
                    dwell_s,
                }
            }
        };
        let duration_s: f64 = field_program.segments().iter().map(|s| s.duration_s).sum();
        let orientation = match frequency_setups.get(file.as_str()) {
            Some(o) => o.clone(),
            None => {
                match position.as_deref().and_then(|p| orientation(campaign, p)) {
                    Some(o) => o,
                    None => {
                        out.skipped.push(skip("the sensor's position is unknown (no `position` on the day or the row)".into()));
                        continue;
                    }
                }
            }
        };
        out.setups.push(MeasurementSetup {
            file,
            program: field_program,
            orientation,
            positions: positions.clone(),
            start_s,
            sensor_temperature_c: (thermal.at(start_s), thermal.at(start_s + duration_s)),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_positions_follow_from_elevation_and_azimuth() {
        for (elevation, azimuth, mapping) in [
            (0.0, 180.0, "X_m=X_c,Y_m=Y_c,Z_m=Z_c"),
            (0.0, 0.0, "X_m=-X_c,Y_m=-Y_c,Z_m=Z_c"),
            (90.0, 0.0, "X_m=-Z_c,Y_m=-Y_c,Z_m=-X_c"),
            (90.0, 180.0, "X_m=-Z_c,Y_m=Y_c,Z_m=X_c"),
        ] {
            let expected = mapping
                .parse::<crate::engine::AxisMapping>()
                .unwrap()
                .r_nom()
                .unwrap();
            let r = box_rotation(elevation, azimuth);
            assert!((r - expected).amax() < 1e-12, "{elevation} {azimuth}: {r}");
        }
    }

    #[test]
    fn file_names_carry_the_time_of_day() {
        assert_eq!(file_time_of_day_s("14-01-10\\17-37-32.CCR"), Some(63452.0));
        assert_eq!(file_time_of_day_s("14-01-10\\25-00-00.CCR"), None);
        assert_eq!(file_time_of_day_s("nothing"), None);
    }

    #[test]
    fn civil_days_count_from_1970() {
        let d = |year, month, day| Date { year, month, day };
        assert_eq!(d(1970, 1, 1).days_since_1970(), 0);
        assert_eq!(
            d(2014, 1, 11).days_since_1970() - d(2014, 1, 10).days_since_1970(),
            1
        );
        assert_eq!(
            d(2014, 3, 1).days_since_1970() - d(2014, 2, 28).days_since_1970(),
            1
        );
    }

    #[test]
    fn the_box_relaxes_to_its_set_point_and_readings_reset_it() {
        let timeline = ThermalTimeline {
            events: vec![
                (0.0, ThermalEvent::Reading(16.0)),
                (100.0, ThermalEvent::SetPoint(-10.0)),
                (10_000.0, ThermalEvent::Reading(0.0)),
                (20_000.0, ThermalEvent::Off),
            ],
            ambient_c: 16.0,
            active_time_constant_s: 2400.0,
            passive_time_constant_s: 36_000.0,
        };
        assert_eq!(timeline.at(50.0), 16.0);
        let t = timeline.at(100.0 + 2400.0);
        assert!((t - (-10.0 + 26.0 * (-1.0f64).exp())).abs() < 1e-9, "{t}");
        assert_eq!(timeline.at(10_000.0), 0.0);
        let before_off = timeline.at(20_000.0);
        let later = timeline.at(20_000.0 + 36_000.0);
        assert!((later - (16.0 + (before_off - 16.0) * (-1.0f64).exp())).abs() < 1e-9);
    }
}
