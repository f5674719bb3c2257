//! What each data-table row recorded, as part of the plan: its field program from the row's
//! `.MAG` declaration, where the sensor sat, when the recording started, and the thermal events
//! of the campaign (set-points, the control switched off, thermistor readings) on the same time
//! axis. The twin consumes these; it never reads the campaign.
//!
//! Set-points and readings without a time cannot be placed and are reported, not guessed.

use nalgebra::Matrix3;
use std::collections::BTreeMap;

use crate::data::twin::{FieldProgram, Orientation, Recording, ThermalEvent};
use crate::engine::CoilAxis;
use crate::syntax::{Campaign, Date, EventKind, ProgramKind, StepKind};

/// A row that cannot be recorded, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Skipped {
    /// The file.
    pub file: String,
    /// Why.
    pub reason: String,
}

/// The recordings of a campaign, what could not be set up, and the thermal events.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recordings {
    /// One recording per row with data and a complete description, in table order.
    pub recordings: Vec<Recording>,
    /// Rows without data or with an incomplete description.
    pub skipped: Vec<Skipped>,
    /// Things that had to be ignored (set-points without a time).
    pub warnings: Vec<String>,
    /// Set-points, control off and thermistor readings, seconds since the first day began.
    pub thermal_events: Vec<(f64, ThermalEvent)>,
    /// Start of every row whose file name carries a time of day, seconds since the first day
    /// began, by file (rows skipped above included).
    pub row_start_s: BTreeMap<String, f64>,
    /// The first day of the campaign [days since 1970-01-01]: the origin of every time above,
    /// which the data table's times of day are read in UTC against.
    pub first_day_since_1970: Option<i64>,
}

impl Recordings {
    /// When the file `name` started, as RFC 3339 UTC, where its row says.
    pub fn start_utc(&self, name: &str) -> Option<String> {
        let start_s = self.row_start_s.get(name)?;
        let day = self.first_day_since_1970?;
        let seconds = day
            .checked_mul(86_400)?
            .checked_add(start_s.round() as i64)?;
        Some(crate::data::time::utc_timestamp(seconds))
    }
}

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
    let r_nom = position.r_nom()?;
    Some(Orientation {
        position: Some(name.to_string()),
        coil_to_sensor: r_nom,
    })
}

/// The thermal events of `campaign`: set-points, `target off`, and the readings of its sensor
/// and coil channels, each at its time since `epoch`'s midnight.
fn thermal_events(campaign: &Campaign, epoch: i64, out: &mut Recordings) {
    let day_start = |date: &Date| (date.days_since_1970() - epoch) as f64 * 86_400.0;
    let channel = |role| {
        campaign.instrument.as_ref().and_then(|i| {
            i.channels
                .iter()
                .find(|c| c.role.value == role)
                .map(|c| c.name.value.as_str())
        })
    };
    let sensor_channel = channel(crate::syntax::ChannelRole::Sensor);
    let coil_channel = channel(crate::syntax::ChannelRole::Coil);
    for day in &campaign.days {
        let start = day_start(&day.date.value);
        for event in &day.events {
            let at = event
                .time
                .as_ref()
                .map(|t| start + f64::from(t.value.seconds()));
            match (&event.kind, at) {
                (EventKind::Target(q), Some(at)) => out
                    .thermal_events
                    .push((at, ThermalEvent::SetPoint(q.value.value))),
                (EventKind::TargetOff(_), Some(at)) => {
                    out.thermal_events.push((at, ThermalEvent::Off));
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
                (EventKind::Readings(readings), Some(at)) => {
                    for r in readings {
                        let name = Some(r.channel.value.as_str());
                        let c = r.value.value.value;
                        if name == sensor_channel {
                            out.thermal_events
                                .push((at, ThermalEvent::SensorReading(c)));
                        } else if name == coil_channel {
                            out.thermal_events.push((at, ThermalEvent::CoilReading(c)));
                        }
                    }
                }
                _ => {}
            }
        }
    }
    out.thermal_events.sort_by(|a, b| a.0.total_cmp(&b.0));
}

/// The recordings of every data-table row of `campaign`.
pub fn recordings(campaign: &Campaign) -> Recordings {
    let mut out = Recordings::default();
    let Some(first_day) = campaign.days.first() else {
        return out;
    };
    let epoch = first_day.date.value.days_since_1970();
    out.first_day_since_1970 = Some(epoch);
    let day_start = |date: &Date| (date.days_since_1970() - epoch) as f64 * 86_400.0;
    thermal_events(campaign, epoch, &mut out);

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
            let start = campaign
                .row_stamp(day, row)
                .map(|s| day_start(&s.date) + f64::from(s.time_of_day_s));
            if let Some(start_s) = start {
                out.row_start_s.insert(row.file.value.clone(), start_s);
            }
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
            out.skipped.push(skip(format!(
                "the name carries no start under `{}` and the row gives no `at`",
                campaign.naming_of(row).text()
            )));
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
        let zero_field_s = next_start.map_or(f64::INFINITY, |next| (next - start_s).max(1.0));
        let field_program =
            match field_program(program, |id| positions.contains_key(&id), zero_field_s) {
                Ok(p) => p,
                Err(reason) => {
                    out.skipped.push(skip(reason));
                    continue;
                }
            };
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
        out.recordings.push(Recording {
            file,
            program: field_program,
            orientation,
            positions: positions.clone(),
            start_s,
        });
    }
    out
}

/// The field program a `program` declaration plays: its segments and their durations. Offset
/// programs may visit only positions `known` to the plan; a zero-field program lasts
/// `zero_field_s` (until the next file). The error says why it cannot be played.
pub fn field_program(
    program: &crate::syntax::Program,
    known: impl Fn(i64) -> bool,
    zero_field_s: f64,
) -> Result<FieldProgram, String> {
    let dwell = program.dwell.as_ref().map(|d| d.value.value);
    Ok(match program.kind.value {
        ProgramKind::Linearity if !program.vectors.is_empty() => {
            let Some(dwell_s) = dwell else {
                return Err(format!("program {} needs a dwell", program.name.value));
            };
            FieldProgram::Vectors {
                fields_nt: program
                    .vectors
                    .iter()
                    .map(|v| nalgebra::Vector3::from(v.value))
                    .collect(),
                dwell_s,
                zero_between: program.zero_between.is_some(),
            }
        }
        ProgramKind::Linearity => {
            let (Some(levels), Some(dwell_s)) = (&program.levels, dwell) else {
                return Err(format!(
                    "program {} needs levels and a dwell",
                    program.name.value
                ));
            };
            let Some(count) = levels.count() else {
                return Err(format!("program {} has no levels", program.name.value));
            };
            if count > crate::engine::limits::MAX_PROGRAM_STEPS {
                return Err(format!(
                    "program {} has {count} levels, more than any program plays",
                    program.name.value
                ));
            }
            let Some((levels_nt, both_signs)) = levels.played_nt() else {
                return Err(format!("program {} has no levels", program.name.value));
            };
            let axes: Vec<CoilAxis> = if program.axes.is_empty() {
                CoilAxis::ALL.to_vec()
            } else {
                program.axes.iter().map(|a| a.value).collect()
            };
            FieldProgram::Linearity {
                axes,
                levels_nt,
                both_signs,
                dwell_s,
                zero_between: program.zero_between.is_some(),
            }
        }
        ProgramKind::Offset => {
            let Some(dwell_s) = dwell else {
                return Err(format!("program {} needs a dwell", program.name.value));
            };
            let visits: Option<Vec<i64>> = program
                .visits
                .iter()
                .map(|v| v.value.parse().ok())
                .collect();
            let Some(visits) = visits.filter(|v| v.iter().all(|&id| known(id))) else {
                return Err(
                    "the offset program visits a position without a numeric id and an axis mapping"
                        .into(),
                );
            };
            FieldProgram::Offset { visits, dwell_s }
        }
        // Until the next file; the last of the campaign has no end the plan can know.
        ProgramKind::ZeroField => FieldProgram::ZeroField {
            duration_s: zero_field_s,
        },
        ProgramKind::Frequency => {
            let (Some(axis), Some(pp), Some(dwell_s)) =
                (&program.axis, &program.peak_to_peak, dwell)
            else {
                return Err(format!(
                    "program {} needs an axis, an amplitude and a dwell",
                    program.name.value
                ));
            };
            FieldProgram::Frequency {
                axis: axis.value,
                amplitude_nt: 0.5 * pp.value.value,
                frequencies_hz: program.frequencies.iter().map(|f| f.value.value).collect(),
                dwell_s,
            }
        }
    })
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
}
