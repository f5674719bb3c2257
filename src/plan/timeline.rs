//! What a campaign costs in facility time: each day's recordings and how long their programs
//! play, from the programs alone (dwell × levels, visits, frequencies), before anything is
//! measured.

use serde::Serialize;

use super::Plan;
use crate::data::twin::FieldProgram;

/// One day of the campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DayTime {
    /// The date, as written.
    pub date: String,
    /// Recordings with a field program (linearity, offset, frequency).
    pub programmed: usize,
    /// How long those programs play \[s\].
    pub programmed_s: f64,
    /// Zero-field recordings, whose length the programs do not fix.
    pub zero_field: usize,
}

/// The campaign's timeline: every day, and the total.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timeline {
    /// The days in campaign order.
    pub days: Vec<DayTime>,
    /// The sum of the days' programmed time \[s\].
    pub programmed_s: f64,
}

/// How long `program` plays, or `None` for a zero-field run, which lasts as long as it is
/// left to run.
pub fn program_duration_s(program: &FieldProgram) -> Option<f64> {
    match program {
        FieldProgram::ZeroField { .. } => None,
        other => Some(other.segments().iter().map(|s| s.duration_s).sum()),
    }
}

/// A duration as people read it: `320 s (5 min 20 s)`, `25 s`; an infinite one (a zero-field
/// run) lasts "until the next file".
pub fn duration_text(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "until the next file".to_owned();
    }
    let whole = seconds.round() as u64;
    let (h, m, s) = (whole / 3600, whole / 60 % 60, whole % 60);
    let long = match (h, m, s) {
        (0, 0, _) => return format!("{seconds} s"),
        (0, m, 0) => format!("{m} min"),
        (0, m, s) => format!("{m} min {s} s"),
        (h, m, _) => format!("{h} h {m} min"),
    };
    format!("{seconds} s ({long})")
}

/// The timeline of `plan`: every recording of each day's data table that the plan can play.
pub fn timeline(plan: &Plan) -> Timeline {
    let days: Vec<DayTime> = plan
        .report
        .days
        .iter()
        .map(|day| {
            let mut time = DayTime {
                date: day.date.clone(),
                programmed: 0,
                programmed_s: 0.0,
                zero_field: 0,
            };
            for row in &day.rows {
                let Some(recording) = plan
                    .recordings
                    .recordings
                    .iter()
                    .find(|r| r.file == row.file)
                else {
                    continue;
                };
                match program_duration_s(&recording.program) {
                    Some(s) => {
                        time.programmed += 1;
                        time.programmed_s += s;
                    }
                    None => time.zero_field += 1,
                }
            }
            time
        })
        .collect();
    Timeline {
        programmed_s: days.iter().map(|d| d.programmed_s).sum(),
        days,
    }
}

/// A duration as a person reads it: `2 h 05 min`, `25 min`, `40 s`.
pub fn hours_minutes(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, s) => format!("{s} s"),
        (0, m, 0) => format!("{m} min"),
        (0, m, s) => format!("{m} min {s:02} s"),
        (h, m, _) => format!("{h} h {m:02} min"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::CoilAxis;

    #[test]
    fn a_program_lasts_its_segments() {
        // 1000 … 11000 nT in steps of 2000: 6 levels, both signs, on 3 axes, 25 s each, and the
        // zero field the program starts with.
        let linear = FieldProgram::Linearity {
            axes: CoilAxis::ALL.to_vec(),
            levels_nt: (0..6).map(|k| 1000.0 + 2000.0 * f64::from(k)).collect(),
            both_signs: true,
            dwell_s: 25.0,
            zero_between: false,
        };
        let segments = linear.segments().len() as f64;
        assert_eq!(program_duration_s(&linear), Some(25.0 * segments));
        assert!(segments >= 36.0);
        let offset = FieldProgram::Offset {
            visits: vec![1, 2, 1, 2],
            dwell_s: 200.0,
        };
        assert_eq!(program_duration_s(&offset), Some(800.0));
        assert_eq!(
            program_duration_s(&FieldProgram::ZeroField { duration_s: 60.0 }),
            None
        );
    }

    #[test]
    fn durations_read_as_hours_and_minutes() {
        assert_eq!(hours_minutes(40.0), "40 s");
        assert_eq!(hours_minutes(1500.0), "25 min");
        assert_eq!(hours_minutes(1525.0), "25 min 25 s");
        assert_eq!(hours_minutes(7500.0), "2 h 05 min");
    }
}
