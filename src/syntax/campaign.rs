//! The typed syntax tree of a campaign: every construct of the language, each with the span
//! it was written at. Produced by [`super::lower`]; read by the checks and the planner.
//!
//! The tree records what was written, not what it implies: a position keeps its three axis
//! equations, and `R_nom` is derived from them by [`crate::engine::frame::AxisMapping`] when
//! needed, never stored.

use super::naming::{FileNaming, Stamp};
use super::span::{Span, Spanned};
use super::tree::{Date, TimeOfDay};
use super::units::Quantity;
use crate::engine::frame::{CoilAxis, SensorAxis, SignedAxis};

pub use super::instrument::*;
pub use super::steps::*;

/// A whole `.camp` file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Campaign {
    /// The `campaign` block: document and campaign metadata.
    pub header: Option<Header>,
    /// The `instrument` block.
    pub instrument: Option<Instrument>,
    /// The `facility_uncertainty` block: the facility's own errors.
    pub facility_uncertainty: Option<FacilityUncertainty>,
    /// Top-level statements whose keyword is unknown: each may be a misspelt declaration
    /// (`positon 1 { … }`), so the checks that relate statements wait until they are
    /// corrected, as they do for a syntax error.
    pub unknown_statements: Vec<Span>,
    /// `position` declarations, in source order.
    pub positions: Vec<Position>,
    /// `program` declarations (the facility's .MAG files), in source order.
    pub programs: Vec<Program>,
    /// `defaults linear { ... }`: settings every linear step inherits.
    pub linear_defaults: Option<LinearSettings>,
    /// `day` blocks, in source order.
    pub days: Vec<Day>,
    /// Analysis steps (`linear`, `offset`, `frequency`, `thermal`), in source order.
    pub steps: Vec<Step>,
}

impl Position {
    /// The nominal rotation `R_nom` (coil → sensor): the rotation written out or the axis
    /// mapping's, then every `turn` in order; `None` where neither resolves to a rotation.
    pub fn r_nom(&self) -> Option<nalgebra::Matrix3<f64>> {
        let r = match &self.rotation {
            Some(m) => nalgebra::Matrix3::from_row_slice(&m.value),
            None => self.mapping()?.r_nom().ok()?,
        };
        Some(apply_turns(r, &self.turns))
    }

    /// The axis mapping the three equations describe, if each sensor axis has one; whether it
    /// is a rotation is for [`AxisMapping::r_nom`](crate::engine::frame::AxisMapping::r_nom) to say.
    pub fn mapping(&self) -> Option<crate::engine::frame::AxisMapping> {
        let mut axes = [None; 3];
        for e in &self.equations {
            axes[e.sensor.value.index()] = Some(e.coil.value);
        }
        match axes {
            [Some(x), Some(y), Some(z)] => Some(crate::engine::frame::AxisMapping::new(x, y, z)),
            _ => None,
        }
    }
}

impl Campaign {
    /// Fills in the written text of every printed value of the `reported` blocks, from the
    /// `source` the campaign was lowered from.
    pub fn attach_reported_text(&mut self, source: &str) {
        for step in &mut self.steps {
            for line in &mut step.reported {
                for p in line.values.iter_mut().chain(line.at_hz.as_mut()) {
                    if let Some(text) = source.get(p.span.start..p.span.end) {
                        p.text = text.to_owned();
                    }
                }
            }
        }
    }

    /// The program that played the measurement file `file`: the one its data-table row names.
    pub fn program_of_file(&self, file: &str) -> Option<&Program> {
        self.days
            .iter()
            .flat_map(|d| &d.rows)
            .find(|r| r.file.value == file)
            .and_then(|r| self.program(&r.program.value))
    }

    /// The program a data row names, written with or without its `.MAG`.
    pub fn program(&self, name: &str) -> Option<&Program> {
        self.programs.iter().find(|p| {
            p.name.value == name
                || p.name.value.strip_suffix(".MAG") == Some(name)
                || name.strip_suffix(".MAG") == Some(p.name.value.as_str())
        })
    }

    /// The position declared as `name`.
    pub fn position(&self, name: &str) -> Option<&Position> {
        self.positions.iter().find(|p| p.name.value == name)
    }

    /// The position each data-table row was recorded in, by file name: the row's own, else
    /// the day's latest `position`, carried over from earlier days.
    pub fn row_positions(&self) -> std::collections::BTreeMap<&str, String> {
        let mut out = std::collections::BTreeMap::new();
        let mut current: Option<&str> = None;
        for day in &self.days {
            for event in &day.events {
                if let EventKind::Position(p) = &event.kind {
                    current = Some(&p.value);
                }
            }
            for row in &day.rows {
                if let Some(p) = row.position.as_ref().map(|p| p.value.as_str()).or(current) {
                    out.insert(row.file.value.as_str(), p.to_string());
                }
            }
        }
        out
    }

    /// How the names of `row`'s table carry their date and time: the table's own naming, the
    /// campaign's `file_names`, or the facility's `YY-MM-DD\\hh-mm-ss*`.
    pub fn naming_of<'a>(&'a self, row: &'a Row) -> &'a FileNaming {
        static FACILITY: std::sync::OnceLock<FileNaming> = std::sync::OnceLock::new();
        match self.declared_naming_of(row) {
            Some(n) => &n.value,
            None => FACILITY.get_or_init(FileNaming::facility),
        }
    }

    /// The naming `row`'s table or the campaign declares, where one does.
    pub fn declared_naming_of<'a>(&'a self, row: &'a Row) -> Option<&'a Spanned<FileNaming>> {
        row.naming
            .as_ref()
            .or(self.header.as_ref().and_then(|h| h.file_naming.as_ref()))
    }

    /// When the recording of `row` (listed under `day`) started: the row's `at` on that day, or
    /// what its name carries under its table's naming; `None` where neither says.
    pub fn row_stamp(&self, day: &Day, row: &Row) -> Option<Stamp> {
        match &row.at {
            Some(at) => Some(Stamp {
                date: day.date.value,
                time_of_day_s: at.value.seconds(),
            }),
            None => self.naming_of(row).stamp(&row.file.value, day.date.value),
        }
    }

    /// When the recording of the file `name` started, from the first row that lists it.
    pub fn stamp_of_file(&self, name: &str) -> Option<Stamp> {
        self.days.iter().find_map(|day| {
            let row = day.rows.iter().find(|r| r.file.value == name)?;
            self.row_stamp(day, row)
        })
    }

    /// When each data-table row started [s since midnight of the first day]; rows whose start
    /// nothing says are absent.
    pub fn row_start_s(&self) -> std::collections::BTreeMap<&str, f64> {
        let Some(first) = self.days.first() else {
            return Default::default();
        };
        let epoch = first.date.value.days_since_1970();
        self.days
            .iter()
            .flat_map(|day| {
                day.rows.iter().filter_map(move |row| {
                    let stamp = self.row_stamp(day, row)?;
                    Some((
                        row.file.value.as_str(),
                        (stamp.date.days_since_1970() - epoch) as f64 * 86_400.0
                            + f64::from(stamp.time_of_day_s),
                    ))
                })
            })
            .collect()
    }

    /// The timed temperature set-points in time order [s since midnight of the first day]:
    /// `Some(target °C)`, or `None` where the control was switched off.
    pub fn set_points(&self) -> Vec<(f64, Option<f64>)> {
        let Some(first) = self.days.first() else {
            return Vec::new();
        };
        let epoch = first.date.value.days_since_1970();
        let mut out: Vec<(f64, Option<f64>)> = self
            .days
            .iter()
            .flat_map(|day| {
                let day_start_s = (day.date.value.days_since_1970() - epoch) as f64 * 86_400.0;
                day.events.iter().filter_map(move |event| {
                    let at_s = day_start_s + f64::from(event.time.as_ref()?.value.seconds());
                    match &event.kind {
                        EventKind::Target(q) => Some((at_s, Some(q.value.value))),
                        EventKind::TargetOff(_) => Some((at_s, None)),
                        _ => None,
                    }
                })
            })
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// The name of the sensor temperature channel (`channel T59 sensor`).
    pub fn sensor_channel(&self) -> Option<&str> {
        self.instrument.as_ref().and_then(|i| {
            i.channels
                .iter()
                .find(|c| c.role.value == ChannelRole::Sensor)
                .map(|c| c.name.value.as_str())
        })
    }
}

/// `document "ID" issue 1 revision 1 date 2014-01-16`.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// Document identifier.
    pub id: Spanned<String>,
    /// Issue number.
    pub issue: Option<Spanned<i64>>,
    /// Revision number.
    pub revision: Option<Spanned<i64>>,
    /// Date of the document.
    pub date: Option<Spanned<Date>>,
}

/// `calibration "TERN-MAG-CAL" version 3 valid_from 2026-03-04 valid_to 2027-03-04`: the
/// calibration the run's files issue, for ground software that loads the highest version
/// valid at a sample's time.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationRelease {
    /// The calibration's identifier.
    pub id: Spanned<String>,
    /// Its version: every new issue of the calibration a higher one.
    pub version: Option<Spanned<i64>>,
    /// The first day of data it calibrates.
    pub valid_from: Option<Spanned<Date>>,
    /// The last day of data it calibrates; open without one.
    pub valid_to: Option<Spanned<Date>>,
}

/// `person "Name" role "what they did"`.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// Name.
    pub name: Spanned<String>,
    /// Role during the campaign.
    pub role: Option<Spanned<String>>,
}

/// `supply +5 V +0.0678 A`: one power-supply reading.
#[derive(Debug, Clone, PartialEq)]
pub struct Supply {
    /// Voltage.
    pub voltage: Spanned<Quantity>,
    /// Current drawn.
    pub current: Option<Spanned<Quantity>>,
}

/// A value of a free setting: the metadata the language records but does not interpret.
#[derive(Debug, Clone, PartialEq)]
pub enum FreeValue {
    /// Free text.
    Text(String),
    /// A word (`manual`, `on`).
    Word(String),
    /// A quantity.
    Quantity(Quantity),
}

/// `meta KEY "value"` or one setting of a `tempctrl` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The key.
    pub key: Spanned<String>,
    /// The value.
    pub value: Spanned<FreeValue>,
}

/// `tempctrl heating { ... }`: parameters of the facility's temperature controller.
#[derive(Debug, Clone, PartialEq)]
pub struct TempCtrl {
    /// `heating` or `cooling`.
    pub mode: Spanned<String>,
    /// The parameters, verbatim.
    pub settings: Vec<Setting>,
}

/// Where the measurements come from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Source {
    /// `source data 'dir'`: a directory holding the facility's files.
    pub data: Option<Spanned<String>>,
    /// `source twin 'file.twin.toml'`: a twin truth file to simulate the files with.
    pub twin: Option<Spanned<String>>,
}

/// The `campaign "title" { ... }` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Title of the campaign.
    pub title: Spanned<String>,
    /// The report the campaign transcribes.
    pub document: Option<Document>,
    /// Authors.
    pub authors: Vec<Spanned<String>>,
    /// Institute, with its address as free text.
    pub institute: Vec<Spanned<String>>,
    /// Facility name.
    pub facility: Option<Spanned<String>>,
    /// The facility's own calibration report.
    pub facility_report: Option<Spanned<String>>,
    /// Sensor identification (`M1`).
    pub sensor: Option<Spanned<String>>,
    /// Electronics identification (`FM`).
    pub electronics: Option<Spanned<String>>,
    /// First and last day of the campaign.
    pub period: Option<(Spanned<Date>, Spanned<Date>)>,
    /// Key personnel.
    pub personnel: Vec<Person>,
    /// Power-supply readings.
    pub supplies: Vec<Supply>,
    /// Free metadata (EGSE addresses, terminal software).
    pub meta: Vec<Setting>,
    /// Temperature-controller parameters.
    pub tempctrl: Vec<TempCtrl>,
    /// Free notes (the general setup).
    pub notes: Vec<Spanned<String>>,
    /// Data source.
    pub source: Source,
    /// `file_names 'mag_YYYYMMDD_hhmmss*'`: how the data tables' file names carry their date
    /// and time, where a table declares none of its own.
    pub file_naming: Option<Spanned<FileNaming>>,
    /// Whether `file_names` was written but could not be read (its error says why; the rows
    /// it would name are not reported again).
    pub file_naming_unreadable: bool,
    /// `wording magnetsrode`: the report's words, where not the plain default.
    pub wording: Option<Spanned<Wording>>,
    /// `calibration "ID" version N …`: the calibration the files issue.
    pub calibration: Option<CalibrationRelease>,
    /// The whole block.
    pub span: Span,
}

/// The words a report is written in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Wording {
    /// Plain words: measurement file and field program, enT, sensor coordinates, and each
    /// day's data table unnumbered, so every section number is the campaign's.
    #[default]
    Plain,
    /// The Magnetsrode reports' own: CCD file and configuration file, eng nT, DUT and CoC, and
    /// each day's data table numbered N.1.
    Magnetsrode,
}

/// `facility_uncertainty { coil_constant 100 ppm; coil_orthogonality 10 arcsec; alignment
/// 30 arcsec; thermometer 0.1 °C; timing 1 ppm }`: the 1σ of the facility's own errors, each
/// the same for every run of the campaign, with where each comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct FacilityUncertainty {
    /// Relative error of each coil axis's field per current (`X_c, Y_c, Z_c`).
    pub coil_constant: Option<Spanned<Declared<[Quantity; 3]>>>,
    /// Each pair of coil axes' departure from 90° (`xy, xz, yz`).
    pub coil_orthogonality: Option<Spanned<Declared<[Quantity; 3]>>>,
    /// The alignment reference behind `ρ` (cube, theodolite), about each coil axis.
    pub alignment: Option<Spanned<Declared<[Quantity; 3]>>>,
    /// The sensor temperature's.
    pub thermometer: Option<Spanned<Declared<Quantity>>>,
    /// The relative error of the facility's time and frequency base.
    pub timing: Option<Spanned<Declared<Quantity>>>,
    /// The whole block.
    pub span: Span,
}

/// One declared value and where it comes from: `source "text"` for a figure the facility
/// states, `assumed "text"` for one taken from elsewhere (a facility of its class).
#[derive(Debug, Clone, PartialEq)]
pub struct Declared<T> {
    /// The value (for three axes, one per axis; one value written stands for all three).
    pub value: Spanned<T>,
    /// Where it comes from.
    pub source: Option<Spanned<String>>,
    /// Whether it is assumed rather than stated for this facility.
    pub assumed: bool,
}

/// `X_m = -Z_c`: one line of a position's axis mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct Equation {
    /// The sensor axis on the left.
    pub sensor: Spanned<SensorAxis>,
    /// The signed coil axis on the right.
    pub coil: Spanned<SignedAxis>,
    /// The whole equation.
    pub span: Span,
}

/// `position 1 "Standard Alignment" { X_m = X_c, ...; elevation 0 deg azimuth 180 deg }`.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// Name (the report numbers them).
    pub name: Spanned<String>,
    /// Description.
    pub title: Option<Spanned<String>>,
    /// The axis equations as written.
    pub equations: Vec<Equation>,
    /// `rotation [r11, r12, r13, r21, …, r33]`: the nominal rotation coil → sensor written
    /// out, row by row (each row a sensor axis in coil coordinates), for a mounting that is
    /// no axis permutation; instead of the equations.
    pub rotation: Option<Spanned<[f64; 9]>>,
    /// `turn 2.5 deg about X_m`: turns applied after the equations or the rotation, in the
    /// order written: a bracket tilted against the axes it is named by.
    pub turns: Vec<Turn>,
    /// Elevation of the thermal box.
    pub elevation: Option<Spanned<Quantity>>,
    /// Azimuth of the thermal box.
    pub azimuth: Option<Spanned<Quantity>>,
    /// Free notes.
    pub notes: Vec<Spanned<String>>,
    /// The whole declaration.
    pub span: Span,
}

/// What a field program does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgramKind {
    /// Field steps on the axes (LIN11000XYZ).
    Linearity,
    /// Zero field while the sensor visits positions (OFFSET_200).
    Offset,
    /// Zero field (NULL).
    ZeroField,
    /// Sine fields at a list of frequencies (FREQ10000).
    Frequency,
}

impl ProgramKind {
    /// The keyword of the kind.
    pub fn keyword(self) -> &'static str {
        match self {
            ProgramKind::Linearity => "linearity",
            ProgramKind::Offset => "offset",
            ProgramKind::ZeroField => "zero_field",
            ProgramKind::Frequency => "frequency",
        }
    }
}

/// `levels ±1000 nT to ±11000 nT step 2000 nT`.
#[derive(Debug, Clone, PartialEq)]
pub struct Levels {
    /// A range or a list.
    pub kind: LevelsKind,
    /// Written with `±` before the range: each level is applied with both signs.
    pub both_signs: bool,
    /// The whole setting.
    pub span: Span,
}

/// How a program's levels are written.
#[derive(Debug, Clone, PartialEq)]
pub enum LevelsKind {
    /// `levels ±1000 nT to ±11000 nT step 2000 nT`.
    Range {
        /// Smallest magnitude.
        from: Spanned<Quantity>,
        /// Largest magnitude.
        to: Spanned<Quantity>,
        /// Increment.
        step: Spanned<Quantity>,
    },
    /// `levels [±1000 nT, 2500 nT, -4000 nT, ±8000 nT]`: each as written and in that order,
    /// a `±` one with both signs (first +, then −).
    List(Vec<Spanned<(Quantity, bool)>>),
}

impl Levels {
    /// The levels played \[nT\] and whether each is played with both signs, in the order
    /// played; `None` for a range with no levels (a step that is not positive, an end below
    /// its start) or with more than any program plays
    /// ([`MAX_PROGRAM_STEPS`](crate::engine::limits::MAX_PROGRAM_STEPS)). A list's `±` levels
    /// are given twice, + then −, and never "both signs".
    pub fn played_nt(&self) -> Option<(Vec<f64>, bool)> {
        match &self.kind {
            LevelsKind::Range { from, step, .. } => {
                let (from, step) = (from.value.value, step.value.value);
                let signs = if self.both_signs { 2 } else { 1 };
                let count = self.count()? / signs;
                if count > crate::engine::limits::MAX_PROGRAM_STEPS {
                    return None;
                }
                Some((
                    (0..count).map(|k| from + step * k as f64).collect(),
                    self.both_signs,
                ))
            }
            LevelsKind::List(items) => Some((
                items
                    .iter()
                    .flat_map(|l| {
                        let (q, both) = l.value;
                        if both {
                            vec![q.value, -q.value]
                        } else {
                            vec![q.value]
                        }
                    })
                    .collect(),
                false,
            )),
        }
    }

    /// How many levels are played on each axis, counting both signs: without building them.
    pub fn count(&self) -> Option<usize> {
        match &self.kind {
            LevelsKind::Range { from, to, step } => {
                let (from, to, step) = (from.value.value, to.value.value, step.value.value);
                if !(step > 0.0 && to >= from) {
                    return None;
                }
                let count = ((to - from) / step + 1e-9).floor().min(1e12) as usize + 1;
                Some(count.saturating_mul(if self.both_signs { 2 } else { 1 }))
            }
            LevelsKind::List(items) => {
                Some(items.iter().map(|l| if l.value.1 { 2 } else { 1 }).sum())
            }
        }
    }
}

/// `program NAME.MAG kind { ... }`: one of the facility's field programs.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// The configuration file name (`LIN11000XYZ.MAG`); data rows refer to it with or without
    /// the `.MAG`.
    pub name: Spanned<String>,
    /// What the program does.
    pub kind: Spanned<ProgramKind>,
    /// Axes stepped (linearity).
    pub axes: Vec<Spanned<CoilAxis>>,
    /// Field levels (linearity).
    pub levels: Option<Levels>,
    /// Dwell per step, position or frequency.
    pub dwell: Option<Spanned<Quantity>>,
    /// Zero field between steps (linearity).
    pub zero_between: Option<Span>,
    /// Field vectors in coil coordinates \[nT\], in the order played (linearity, instead of
    /// axes and levels): each `vector` as written, each `rotate` as the directions it turns
    /// through, each with the span of its setting.
    pub vectors: Vec<Spanned<[f64; 3]>>,
    /// Positions visited (offset).
    pub visits: Vec<Spanned<String>>,
    /// Field axis (frequency).
    pub axis: Option<Spanned<CoilAxis>>,
    /// Peak-to-peak amplitude (frequency).
    pub peak_to_peak: Option<Spanned<Quantity>>,
    /// Frequencies applied, in order (frequency).
    pub frequencies: Vec<Spanned<Quantity>>,
    /// Free notes.
    pub notes: Vec<Spanned<String>>,
    /// The whole declaration.
    pub span: Span,
}

/// A change of phase settings during a day.
#[derive(Debug, Clone, PartialEq)]
pub enum PhaseChange {
    /// `phase x 104 y 107 z 109`.
    Set(Phases),
    /// `phase default`: back to the instrument's settings.
    Default(Span),
}

/// `T59 16.6 °C`: one thermistor reading.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The channel.
    pub channel: Spanned<String>,
    /// The temperature read.
    pub value: Spanned<Quantity>,
}

/// What happened at one moment of a day.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// `note "..."`.
    Note(Spanned<String>),
    /// `thermistors T59 16.6 °C, ...`.
    Readings(Vec<Reading>),
    /// `target -10 °C`: a temperature set-point.
    Target(Spanned<Quantity>),
    /// `target off`: heating and cooling switched off; the box drifts back to the hall's
    /// temperature.
    TargetOff(Span),
    /// `phase ...`.
    Phase(PhaseChange),
    /// `position 4`: the sensor is rotated to a position.
    Position(Spanned<String>),
    /// `section "5.2 DC-Analysis at Moderate Low Temperature" "Linearity and …"`: a section
    /// of the report that belongs to this day, with its text.
    Section(ReportSection),
}

/// A section of the report written on a day: its heading (number and title, as a step's
/// section is written) and its paragraphs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSection {
    /// `"5.2 DC-Analysis at Moderate Low Temperature"`.
    pub heading: Spanned<String>,
    /// The section's text, one paragraph per string.
    pub paragraphs: Vec<Spanned<String>>,
}

/// The number and the title of a section heading (`"2.2.1 Calibration on 3 Linear Axes"` →
/// `("2.2.1", "Calibration on 3 Linear Axes")`), if it starts with a section number: digits
/// separated by single dots.
pub fn section_number(heading: &str) -> Option<(&str, &str)> {
    let heading = heading.trim();
    let (number, title) = heading
        .split_once(char::is_whitespace)
        .unwrap_or((heading, ""));
    let well_formed = !number.is_empty()
        && number
            .split('.')
            .all(|part| !part.is_empty() && part.chars().all(|c| c.is_ascii_digit()));
    well_formed.then_some((number, title.trim()))
}

/// One event of a day, optionally timed with `at 07:42`.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// When, if the report says.
    pub time: Option<Spanned<TimeOfDay>>,
    /// What.
    pub kind: EventKind,
    /// The statement.
    pub span: Span,
}

/// One row of a day's data table: `'14-01-10\17-37-32.CCR' LIN11000XYZ.MAG "remark"`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The facility's file name, verbatim.
    pub file: Spanned<String>,
    /// The configuration (program) file it was recorded with.
    pub program: Spanned<String>,
    /// The report's remark.
    pub remark: Option<Spanned<String>>,
    /// The position the sensor was in, when it differs from the day's.
    pub position: Option<Spanned<String>>,
    /// `assumed "why"`: the row is not in the report and is supplied by the campaign.
    pub assumed: Option<Spanned<String>>,
    /// `no_data "why"`: the report lists the file but says it holds no magnetometer data
    /// (the EGSE was down); it can be neither analysed nor simulated.
    pub no_data: Option<Spanned<String>>,
    /// `at 09:10:00`: when the recording started, for a name that does not say.
    pub at: Option<Spanned<TimeOfDay>>,
    /// `data names '…' { … }`: the naming of the table the row is in, where it declares one.
    pub naming: Option<Spanned<FileNaming>>,
    /// Whether its table's `names` was written but could not be read.
    pub naming_unreadable: bool,
    /// The whole row.
    pub span: Span,
}

/// `day 2014-01-10 { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct Day {
    /// The date.
    pub date: Spanned<Date>,
    /// Events in source order.
    pub events: Vec<Event>,
    /// The data table, in source order (possibly from several `data` blocks).
    pub rows: Vec<Row>,
    /// The file names of rows that could not be read whole (a row without its program): a
    /// step that analyses one is not told its file is missing, the row's error says why.
    pub unreadable_rows: Vec<String>,
    /// The whole block.
    pub span: Span,
}
