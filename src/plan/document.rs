//! What the report says besides the results, lowered from the campaign: the document's
//! identity, the introduction, the mounting positions and every day with its events, its own
//! sections and its data table. The report renders this model and the results; it never reads
//! the campaign.
//!
//! The report's automatic headings (each day's "N.1 Data", the thermal analysis, the profile,
//! the mathematics, the nomenclature) are numbered here, by [`Layout`]: in the Magnetsrode
//! reports' words they keep the printed report's numbers, and `check` warns of a campaign
//! section that takes one of them; in plain words they take the numbers after the
//! campaign's, so that none is reserved.

use crate::syntax::{Campaign, EventKind, section_number};

/// The document the campaign reproduces, as its title block gives it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DocumentId {
    /// Its identifier (`MASCOT-MAG-TR-0008`).
    pub id: String,
    /// Issue.
    pub issue: Option<i64>,
    /// Revision.
    pub revision: Option<i64>,
    /// Date of issue, as written.
    pub date: Option<String>,
}

/// The calibration a campaign's files issue, as it declares it (`calibration "ID" version N
/// valid_from … valid_to …`), dates as written.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationDoc {
    /// Its identifier.
    pub id: String,
    /// Its version (1 where not given).
    pub version: u32,
    /// The first day of data it calibrates.
    pub valid_from: Option<String>,
    /// The last day; open without one.
    pub valid_to: Option<String>,
}

/// A mounting position as the introduction lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionDoc {
    /// Its name (the report numbers them).
    pub name: String,
    /// Its description.
    pub title: Option<String>,
    /// The axis mapping as written: `X_m = -Z_c, Y_m = Y_c, Z_m = X_c`.
    pub mapping: String,
    /// Elevation and azimuth of the box \[deg\], where given.
    pub elevation_azimuth_deg: Option<(f64, f64)>,
}

/// What happened at one moment of a day, as the report's narrative lists it.
#[derive(Debug, Clone, PartialEq)]
pub enum DayEvent {
    /// Free text.
    Note(String),
    /// Thermistor readings: channel and temperature [°C].
    Readings(Vec<(String, f64)>),
    /// A temperature set-point [°C].
    Target(f64),
    /// Heating and cooling switched off.
    TargetOff,
    /// The sensor rotated to a position.
    Position(String),
    /// A change of phase settings.
    Phase,
}

/// A section of the report the campaign writes on a day.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionDoc {
    /// Its number (`5.2`).
    pub number: String,
    /// Its title.
    pub title: String,
    /// Its paragraphs.
    pub paragraphs: Vec<String>,
}

/// One row of a day's data table.
#[derive(Debug, Clone, PartialEq)]
pub struct RowDoc {
    /// The facility's file name.
    pub file: String,
    /// The program it was recorded with.
    pub program: String,
    /// The report's remark.
    pub remark: Option<String>,
    /// Why the file holds no data, where it holds none.
    pub no_data: Option<String>,
    /// Why the row is supplied although the report does not list it.
    pub assumed: Option<String>,
}

/// One day of the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct DayDoc {
    /// The date, as written (`2014-01-10`).
    pub date: String,
    /// Its events in order, with their time of day where given (`07:42`).
    pub events: Vec<(Option<String>, DayEvent)>,
    /// Its own report sections, in the order written.
    pub sections: Vec<SectionDoc>,
    /// Its data table.
    pub rows: Vec<RowDoc>,
}

/// Everything the report says that is not a result.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Document {
    /// The document reproduced.
    pub id: Option<DocumentId>,
    /// Authors.
    pub authors: Vec<String>,
    /// Institute lines.
    pub institute: Vec<String>,
    /// Facility, and the report of its own calibration.
    pub facility: Option<(String, Option<String>)>,
    /// Sensor and electronics identification.
    pub parts: Option<(String, String)>,
    /// Key personnel and their roles.
    pub personnel: Vec<(String, Option<String>)>,
    /// Notes of the general setup.
    pub notes: Vec<String>,
    /// The mounting positions.
    pub positions: Vec<PositionDoc>,
    /// The days, in order.
    pub days: Vec<DayDoc>,
    /// The words the report is written in.
    pub wording: crate::syntax::Wording,
    /// The calibration the files issue, where the campaign declares one.
    pub calibration: Option<CalibrationDoc>,
}

/// The words of a report in one wording: each set once, so the report speaks one language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Words {
    /// The data table's columns.
    pub data_columns: &'static str,
    /// The unit of raw output.
    pub raw_unit: &'static str,
    /// The sensor's frame, in `B_? = R_nom B_c`.
    pub sensor_frame: &'static str,
    /// The sensor's coordinates, in words.
    pub sensor_coordinates: &'static str,
    /// Whether each day's data table is numbered N.1.
    pub data_numbered: bool,
}

impl Default for Words {
    /// The plain words.
    fn default() -> Self {
        crate::syntax::Wording::Plain.words()
    }
}

impl crate::syntax::Wording {
    /// Its words.
    pub fn words(self) -> Words {
        match self {
            crate::syntax::Wording::Magnetsrode => Words {
                data_columns: "| CCD File | Configuration File | Remark |",
                raw_unit: "eng nT",
                sensor_frame: "B_DUT",
                sensor_coordinates: "actual DUT coordinates",
                data_numbered: true,
            },
            crate::syntax::Wording::Plain => Words {
                data_columns: "| Measurement file | Field program | Remark |",
                raw_unit: "enT",
                sensor_frame: "B_m",
                sensor_coordinates: "sensor coordinates",
                data_numbered: false,
            },
        }
    }
}

impl Document {
    /// The document of `campaign`.
    pub fn of(campaign: &Campaign) -> Self {
        let header = campaign.header.as_ref();
        let text = |s: &crate::syntax::Spanned<String>| s.value.clone();
        Document {
            id: header
                .and_then(|h| h.document.as_ref())
                .map(|d| DocumentId {
                    id: d.id.value.clone(),
                    issue: d.issue.as_ref().map(|v| v.value),
                    revision: d.revision.as_ref().map(|v| v.value),
                    date: d.date.as_ref().map(|v| v.value.to_string()),
                }),
            authors: header.map_or_else(Vec::new, |h| h.authors.iter().map(text).collect()),
            institute: header.map_or_else(Vec::new, |h| h.institute.iter().map(text).collect()),
            facility: header.and_then(|h| {
                Some((
                    h.facility.as_ref()?.value.clone(),
                    h.facility_report.as_ref().map(text),
                ))
            }),
            parts: header.and_then(|h| {
                Some((
                    h.sensor.as_ref()?.value.clone(),
                    h.electronics.as_ref()?.value.clone(),
                ))
            }),
            personnel: header.map_or_else(Vec::new, |h| {
                h.personnel
                    .iter()
                    .map(|p| (p.name.value.clone(), p.role.as_ref().map(text)))
                    .collect()
            }),
            notes: header.map_or_else(Vec::new, |h| h.notes.iter().map(text).collect()),
            wording: header
                .and_then(|h| h.wording.as_ref())
                .map_or_else(Default::default, |w| w.value),
            calibration: header
                .and_then(|h| h.calibration.as_ref())
                .map(|c| CalibrationDoc {
                    id: c.id.value.clone(),
                    version: c
                        .version
                        .as_ref()
                        .map_or(1, |v| v.value.clamp(1, u32::MAX as i64) as u32),
                    valid_from: c.valid_from.as_ref().map(|d| d.value.to_string()),
                    valid_to: c.valid_to.as_ref().map(|d| d.value.to_string()),
                }),
            positions: campaign
                .positions
                .iter()
                .map(|p| PositionDoc {
                    name: p.name.value.clone(),
                    title: p.title.as_ref().map(text),
                    mapping: p
                        .equations
                        .iter()
                        .map(|e| format!("{} = {}", e.sensor.value, e.coil.value))
                        .collect::<Vec<_>>()
                        .join(", "),
                    elevation_azimuth_deg: match (&p.elevation, &p.azimuth) {
                        (Some(e), Some(a)) => Some((e.value.value, a.value.value)),
                        _ => None,
                    },
                })
                .collect(),
            days: campaign.days.iter().map(day).collect(),
        }
    }

    /// The number of the combined chapter, after the introduction and one chapter per day.
    pub fn combined_chapter(&self) -> u32 {
        self.days.len() as u32 + 2
    }
}

fn day(d: &crate::syntax::Day) -> DayDoc {
    let mut events = Vec::new();
    let mut sections = Vec::new();
    for e in &d.events {
        let time = e.time.as_ref().map(|t| t.value.to_string());
        let event = match &e.kind {
            EventKind::Note(n) => DayEvent::Note(n.value.clone()),
            EventKind::Readings(r) => DayEvent::Readings(
                r.iter()
                    .map(|x| (x.channel.value.clone(), x.value.value.value))
                    .collect(),
            ),
            EventKind::Target(q) => DayEvent::Target(q.value.value),
            EventKind::TargetOff(_) => DayEvent::TargetOff,
            EventKind::Position(p) => DayEvent::Position(p.value.clone()),
            EventKind::Phase(_) => DayEvent::Phase,
            EventKind::Section(s) => {
                let (number, title) =
                    section_number(&s.heading.value).unwrap_or((s.heading.value.trim(), ""));
                sections.push(SectionDoc {
                    number: number.to_string(),
                    title: title.to_string(),
                    paragraphs: s.paragraphs.iter().map(|p| p.value.clone()).collect(),
                });
                continue;
            }
        };
        events.push((time, event));
    }
    DayDoc {
        date: d.date.value.to_string(),
        events,
        sections,
        rows: d
            .rows
            .iter()
            .map(|r| RowDoc {
                file: r.file.value.clone(),
                program: r.program.value.clone(),
                remark: r.remark.as_ref().map(|x| x.value.clone()),
                no_data: r.no_data.as_ref().map(|x| x.value.clone()),
                assumed: r.assumed.as_ref().map(|x| x.value.clone()),
            })
            .collect(),
    }
}

/// The numbers of the headings the report writes itself: each day's data table where the
/// wording numbers it, the thermal analysis above the thermal fits (Magnetsrode words), the
/// complete temperature profile, and the closing chapters.
///
/// In the Magnetsrode reports' words they are the printed report's, fixed by the number of
/// days. In plain words none is reserved: the thermal fits are sections of the combined
/// chapter themselves, the profile is numbered after every section the chapter holds, and
/// the closing chapters after every chapter the campaign numbers, so that any number a
/// campaign writes is its own.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The combined chapter's number.
    pub combined: u32,
    /// Whether each day's data table is numbered N.1.
    pub data_numbered: bool,
    /// The thermal analysis heading above the thermal fits, where the wording has one.
    pub thermal_analysis: Option<String>,
    /// The complete temperature profile.
    pub profile: String,
    /// The mathematical description of the calibration.
    pub mathematics: String,
    /// The nomenclature.
    pub nomenclature: String,
    /// The first chapter number after the nomenclature (the comparison, the parts of the
    /// uncertainty).
    pub next_chapter: u32,
}

impl Layout {
    /// The layout of a campaign of `days` days, with or without thermal fits, in `words`,
    /// whose sections take `numbers` (`"4.1"`, `"5"`, as the campaign writes them and as the
    /// report numbers its unnumbered steps).
    pub fn new<'a>(
        days: usize,
        thermal: bool,
        words: Words,
        numbers: impl IntoIterator<Item = &'a str>,
    ) -> Self {
        let combined = days as u32 + 2;
        if words.data_numbered {
            return Layout {
                combined,
                data_numbered: true,
                thermal_analysis: thermal.then(|| format!("{combined}.1")),
                profile: format!("{combined}.{}", if thermal { 2 } else { 1 }),
                mathematics: (combined + 1).to_string(),
                nomenclature: (combined + 2).to_string(),
                next_chapter: combined + 3,
            };
        }
        let mut last_in_combined = 0;
        let mut last_chapter = combined;
        for number in numbers {
            let parts: Vec<u32> = number.split('.').filter_map(|p| p.parse().ok()).collect();
            match parts.as_slice() {
                [] => {}
                [chapter] => last_chapter = last_chapter.max(*chapter),
                [chapter, section, ..] => {
                    last_chapter = last_chapter.max(*chapter);
                    if *chapter == combined {
                        last_in_combined = last_in_combined.max(*section);
                    }
                }
            }
        }
        Layout {
            combined,
            data_numbered: false,
            thermal_analysis: None,
            profile: format!("{combined}.{}", last_in_combined + 1),
            mathematics: (last_chapter + 1).to_string(),
            nomenclature: (last_chapter + 2).to_string(),
            next_chapter: last_chapter + 3,
        }
    }

    /// Every heading it numbers, as (number, title), for a campaign of `days` days.
    pub fn headings(&self, days: usize) -> Vec<(String, &'static str)> {
        let mut out: Vec<(String, &'static str)> = (0..days)
            .filter(|_| self.data_numbered)
            .map(|k| (format!("{}.1", k + 2), "Data"))
            .collect();
        if let Some(number) = &self.thermal_analysis {
            out.push((number.clone(), "Thermal-Analysis"));
        }
        out.push((self.profile.clone(), "Complete Temperature Profile"));
        out.push((
            self.mathematics.clone(),
            "Mathematical Description of the Calibration",
        ));
        out.push((self.nomenclature.clone(), "Nomenclature"));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn magnetsrode_headings_follow_the_days_and_the_thermal_fits() {
        let numbers = |days, thermal| -> Vec<String> {
            Layout::new(
                days,
                thermal,
                crate::syntax::Wording::Magnetsrode.words(),
                [],
            )
            .headings(days)
            .into_iter()
            .map(|(n, _)| n)
            .collect()
        };
        assert_eq!(numbers(2, true), ["2.1", "3.1", "4.1", "4.2", "5", "6"]);
        assert_eq!(numbers(1, false), ["2.1", "3.1", "4", "5"]);
        // The printed report's numbers, whatever the campaign numbers.
        let fixed = Layout::new(
            2,
            true,
            crate::syntax::Wording::Magnetsrode.words(),
            ["4.3", "7"],
        );
        assert_eq!(fixed.profile, "4.2");
        assert_eq!(fixed.mathematics, "5");
    }

    /// In plain words every number the campaign writes is its own: the data tables are
    /// unnumbered, the profile follows the combined chapter's sections and the closing
    /// chapters every chapter the campaign numbers.
    #[test]
    fn plain_headings_take_the_numbers_after_the_campaigns() {
        let plain = crate::syntax::Wording::Plain.words();
        let headings = |numbers: &[&str]| -> Vec<String> {
            Layout::new(2, true, plain, numbers.iter().copied())
                .headings(2)
                .into_iter()
                .map(|(n, _)| n)
                .collect()
        };
        assert_eq!(headings(&[]), ["4.1", "5", "6"]);
        assert_eq!(headings(&["2.1", "4.1", "4.3", "3.2"]), ["4.4", "5", "6"]);
        // A campaign's own chapter 5 moves the closing chapters on.
        assert_eq!(headings(&["4.1", "5", "5.2"]), ["4.2", "6", "7"]);
        let layout = Layout::new(2, true, plain, ["4.1", "5"]);
        assert_eq!(layout.next_chapter, 8);
        assert!(layout.thermal_analysis.is_none());
    }
}
