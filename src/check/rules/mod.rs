//! The semantic checks: everything that is wrong with a campaign that parsed.
//!
//! Each check appends diagnostics; none stops the others, so a file's problems are all
//! reported in one run. The caller sorts them into source order.

use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::suggest;
use crate::engine::frame::{AxisMapping, MappingError, SensorAxis};
use crate::engine::limits::{MAX_THERMAL_ORDER, thermal_min_inputs};
use crate::plan::document::Layout;
use crate::syntax::{
    Campaign, ChannelRole, Day, EventKind, PhaseChange, ProgramKind, Row, Span, Spanned, StepKind,
    ThermalKind,
};
use std::collections::{HashMap, HashSet};

mod days;
mod facility;
mod instrument;
pub mod spice;
mod steps;

/// Runs every check on a lowered campaign.
pub fn check_campaign(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let mut cx = Context::new(c, diags);
    cx.header();
    cx.instrument();
    cx.names();
    cx.positions();
    cx.programs();
    cx.days();
    cx.steps();
    cx.sections();
    cx.never_analysed();
    super::thermal::mixed_positions(c, diags);
    facility::check_facility(c, diags);
}

struct Context<'c, 'd> {
    c: &'c Campaign,
    diags: &'d mut Vec<Diagnostic>,
    /// Valid mappings of the positions, by name.
    mappings: HashMap<&'c str, AxisMapping>,
    /// Every data row by file name (first occurrence), with the position it was recorded in.
    rows: HashMap<&'c str, (&'c Row, Option<&'c Spanned<String>>)>,
    /// Every step by name (first declaration).
    steps: HashMap<&'c str, &'c crate::syntax::Step>,
}

fn unknown(what: &str, name: &Spanned<String>, known: Vec<&str>) -> Diagnostic {
    let hint = suggest(&name.value, known.iter().copied());
    let help = match hint {
        Some(s) => format!("did you mean `{s}`?"),
        None if known.is_empty() => format!("declare the {what} first"),
        None => format!(
            "declare the {what}, or use one of the {} declared",
            known.len()
        ),
    };
    let d = Diagnostic::error(
        "camp::name::unknown",
        format!("no {what} is named `{}`", name.value),
    )
    .label(name.span, format!("unknown {what}"))
    .help(help);
    match hint {
        Some(s) => d.fix(name.span, s),
        None => d,
    }
}

fn duplicates<'a>(
    what: &str,
    names: impl Iterator<Item = &'a Spanned<String>>,
    diags: &mut Vec<Diagnostic>,
) {
    let mut seen: HashMap<&str, Span> = HashMap::new();
    for n in names {
        if let Some(first) = seen.get(n.value.as_str()) {
            diags.push(
                Diagnostic::error(
                    "camp::name::duplicate",
                    format!("the {what} `{}` is declared twice", n.value),
                )
                .label(n.span, "declared again here")
                .label(*first, "first declared here")
                .help(format!(
                    "rename one of them; every {what} needs its own name"
                )),
            );
        } else {
            seen.insert(&n.value, n.span);
        }
    }
}

/// How far a written rotation's `R Rᵀ` may depart from the identity: direction cosines
/// written to six places.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-6;

/// The date a facility file name such as `14-01-10\17-37-32.CCR` was recorded on, and the
/// time of day in seconds, when the name follows that pattern.
pub fn file_stamp(name: &str) -> Option<((u16, u8, u8), u32)> {
    let b = name.as_bytes();
    if b.len() < 17 {
        return None;
    }
    let num = |r: std::ops::Range<usize>| -> Option<u32> {
        let s = name.get(r)?;
        if s.bytes().all(|c| c.is_ascii_digit()) {
            s.parse().ok()
        } else {
            None
        }
    };
    if b[2] != b'-'
        || b[5] != b'-'
        || (b[8] != b'\\' && b[8] != b'/')
        || b[11] != b'-'
        || b[14] != b'-'
    {
        return None;
    }
    let (y, m, d) = (num(0..2)?, num(3..5)?, num(6..8)?);
    let (hh, mm, ss) = (num(9..11)?, num(12..14)?, num(15..17)?);
    Some((
        (2000 + y as u16, m as u8, d as u8),
        hh * 3600 + mm * 60 + ss,
    ))
}

/// The date and time a facility parameter file is named after
/// (`PARAMETER_LIN__14-01-10_17-37-32.CPF`, `OFF_PARAMETER__14-01-10-16-25-52.OPF`): the first
/// `YY-MM-DD?HH-MM-SS` in the name, in the form [`file_stamp`] returns.
pub fn parameter_stamp(name: &str) -> Option<((u16, u8, u8), u32)> {
    let b = name.as_bytes();
    (0..b.len().saturating_sub(16)).find_map(|i| {
        let window = name.get(i..i + 17)?;
        let w = window.as_bytes();
        if !matches!(w[8], b'_' | b'-') {
            return None;
        }
        let mut normal = window.to_owned().into_bytes();
        normal[8] = b'\\';
        file_stamp(std::str::from_utf8(&normal).ok()?)
    })
}

impl<'c, 'd> Context<'c, 'd> {
    fn new(c: &'c Campaign, diags: &'d mut Vec<Diagnostic>) -> Self {
        let mut rows = HashMap::new();
        let mut position: Option<&Spanned<String>> = None;
        for day in &c.days {
            for e in &day.events {
                if let EventKind::Position(p) = &e.kind {
                    position = Some(p);
                }
            }
            for r in &day.rows {
                rows.entry(r.file.value.as_str())
                    .or_insert((r, r.position.as_ref().or(position)));
            }
        }
        let mut steps = HashMap::new();
        for s in &c.steps {
            steps.entry(s.name.value.as_str()).or_insert(s);
        }
        Context {
            c,
            diags,
            mappings: HashMap::new(),
            rows,
            steps,
        }
    }

    fn header(&mut self) {
        let Some(h) = &self.c.header else {
            self.diags.push(
                Diagnostic::error(
                    "camp::campaign::missing",
                    "this file has no `campaign` block",
                )
                .label(
                    Span::point(0),
                    "expected `campaign \"title\" { ... }` in this file",
                )
                .help(
                    "start the file with a `campaign` block naming the report and the data source",
                ),
            );
            return;
        };
        if h.source.twin.is_none() && h.source.data.is_none() {
            self.diags.push(
                Diagnostic::warning("camp::campaign::no_source", "the campaign names no data source")
                    .label(Span::new(h.span.start, h.span.start + "campaign".len().min(h.span.len())), "no `source` in this block")
                    .help("add `source data 'DIR'` for measurement files or `source twin 'FILE.twin.toml'` to simulate them"),
            );
        }
        if let Some((from, to)) = &h.period {
            for d in &self.c.days {
                if d.date.value < from.value || d.date.value > to.value {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::day::outside_period",
                            format!("{} is outside the campaign's period", d.date.value),
                        )
                        .label(d.date.span, "this day")
                        .label(from.span.to(to.span), "the period")
                        .help("correct the date, or the period in the `campaign` block"),
                    );
                }
            }
        }
    }

    fn names(&mut self) {
        let c = self.c;
        duplicates("position", c.positions.iter().map(|p| &p.name), self.diags);
        duplicates("program", c.programs.iter().map(|p| &p.name), self.diags);
        duplicates("step", c.steps.iter().map(|s| &s.name), self.diags);
        if let Some(i) = &c.instrument {
            duplicates("channel", i.channels.iter().map(|ch| &ch.name), self.diags);
        }
        let mut files: HashMap<&str, Span> = HashMap::new();
        for day in &c.days {
            for r in &day.rows {
                if let Some(first) = files.get(r.file.value.as_str()) {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::data::duplicate_file",
                            format!("'{}' is listed twice", r.file.value),
                        )
                        .label(r.file.span, "listed again here")
                        .label(*first, "first listed here")
                        .help("every measurement file is recorded once; remove one of the rows"),
                    );
                } else {
                    files.insert(&r.file.value, r.file.span);
                }
            }
        }
        let mut seen: HashMap<_, Span> = HashMap::new();
        let mut last: Option<&Spanned<crate::syntax::Date>> = None;
        for d in &c.days {
            if let Some(first) = seen.get(&d.date.value) {
                self.diags.push(
                    Diagnostic::error(
                        "camp::day::duplicate",
                        format!("the day {} is declared twice", d.date.value),
                    )
                    .label(d.date.span, "declared again here")
                    .label(*first, "first declared here")
                    .help("merge the two `day` blocks"),
                );
            } else {
                seen.insert(d.date.value, d.date.span);
            }
            if let Some(prev) = last
                && d.date.value < prev.value
            {
                self.diags.push(
                    Diagnostic::error(
                        "camp::day::out_of_order",
                        format!("{} comes after {}", d.date.value, prev.value),
                    )
                    .label(d.date.span, "earlier than the day before it")
                    .label(prev.span, "previous day")
                    .help("write the days in the order they happened"),
                );
            }
            last = Some(&d.date);
        }
    }

    /// A position whose rotation is written out: not beside axis equations, and orthonormal
    /// with determinant +1 to 1e-6 (direction cosines to six places).
    fn written_rotation(&mut self, p: &crate::syntax::Position) {
        let Some(m) = &p.rotation else { return };
        if let Some(first) = p.equations.first() {
            self.diags.push(
                Diagnostic::error(
                    "camp::position::rotation_and_mapping",
                    format!("position `{}` gives both an axis mapping and a rotation", p.name.value),
                )
                .label(m.span, "the rotation")
                .label(first.span, "the axis mapping")
                .help("keep one: the axis equations for a mounting along the coil axes, `rotation [..]` for any other, or the equations and a `turn` for a bracket tilted against them"),
            );
            return;
        }
        self.written_rotation_of(&format!("position `{}`", p.name.value), m);
    }

    /// A written rotation (of a position or a sensor, `whose`) that is not one: not
    /// orthonormal, or a mirror.
    fn written_rotation_of(&mut self, whose: &str, m: &Spanned<[f64; 9]>) {
        let r = nalgebra::Matrix3::from_row_slice(&m.value);
        let departure = (r * r.transpose() - nalgebra::Matrix3::identity()).amax();
        let determinant = r.determinant();
        if departure > ORTHONORMAL_TOLERANCE || determinant < 0.0 {
            let what = if departure > ORTHONORMAL_TOLERANCE {
                format!(
                    "is not orthonormal: R Rᵀ departs from the identity by up to {departure:.2e}"
                )
            } else {
                "mirrors the sensor (determinant -1)".to_owned()
            };
            self.diags.push(
                Diagnostic::error(
                    "camp::position::not_orthonormal",
                    format!("the rotation of {whose} {what}"),
                )
                .label(m.span, "R R^T is not the identity, or det R is not +1")
                .help("each row is a sensor axis's direction cosines in coil coordinates: unit length, at right angles to the others, right-handed; write them to at least six places"),
            );
        }
    }

    fn positions(&mut self) {
        for p in &self.c.positions {
            if p.rotation.is_some() {
                self.written_rotation(p);
                continue;
            }
            let mut by_sensor: [Option<&crate::syntax::Equation>; 3] = [None, None, None];
            let mut ok = true;
            for e in &p.equations {
                let slot = &mut by_sensor[e.sensor.value.index()];
                if let Some(first) = slot {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::position::sensor_axis_repeated",
                            format!("position `{}` maps {} twice", p.name.value, e.sensor.value),
                        )
                        .label(e.span, "mapped again here")
                        .label(first.span, "first mapped here")
                        .help("each sensor axis is mapped once: `X_m = ..., Y_m = ..., Z_m = ...`"),
                    );
                    ok = false;
                } else {
                    *slot = Some(e);
                }
            }
            let missing: Vec<String> = SensorAxis::ALL
                .iter()
                .filter(|a| by_sensor[a.index()].is_none())
                .map(|a| format!("`{a}`"))
                .collect();
            if !missing.is_empty() {
                if !ok || self.reported_within(p.span) {
                    continue;
                }
                self.diags.push(
                    Diagnostic::error("camp::position::incomplete", format!("position `{}` does not map {}", p.name.value, missing.join(" and ")))
                        .label(p.name.span, "incomplete axis mapping")
                        .help("a position maps all three sensor axes, like `X_m = X_c, Y_m = Y_c, Z_m = Z_c`"),
                );
                continue;
            }
            if !ok {
                continue;
            }
            let eq = |a: SensorAxis| by_sensor[a.index()].map(|e| (e.coil.value, e.span));
            let (Some(x), Some(y), Some(z)) =
                (eq(SensorAxis::X), eq(SensorAxis::Y), eq(SensorAxis::Z))
            else {
                continue;
            };
            let mapping = AxisMapping::new(x.0, y.0, z.0);
            match mapping.r_nom() {
                Ok(_) => {
                    self.mappings.insert(&p.name.value, mapping);
                }
                Err(MappingError::AxisReused {
                    axis,
                    first,
                    second,
                }) => {
                    let s1 = by_sensor[first.index()].map_or(p.name.span, |e| e.coil.span);
                    let s2 = by_sensor[second.index()].map_or(p.name.span, |e| e.coil.span);
                    let unused: Vec<String> = crate::engine::frame::CoilAxis::ALL
                        .iter()
                        .filter(|c| ![x.0.axis, y.0.axis, z.0.axis].contains(c))
                        .map(|c| format!("`{c}`"))
                        .collect();
                    self.diags.push(
                        Diagnostic::error(
                            "camp::position::axis_reused",
                            format!("position `{}` uses {axis} twice", p.name.value),
                        )
                        .label(s2, format!("{second} uses {axis} again"))
                        .label(s1, format!("{first} already uses {axis}"))
                        .help(format!(
                            "every coil axis appears exactly once; {} is not used",
                            unused.join(" and ")
                        )),
                    );
                }
                Err(MappingError::NotRotation) => {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::position::not_rotation",
                            format!(
                                "position `{}` mirrors the sensor instead of rotating it",
                                p.name.value
                            ),
                        )
                        .label(x.1.to(y.1).to(z.1), "this mapping has determinant -1")
                        .help(
                            "a mounting is a rotation (determinant +1): flip the sign of one axis",
                        ),
                    );
                }
            }
        }
    }

    /// Whether an error was already reported inside `span`: checks for missing settings stay
    /// quiet then, because the setting was most likely written and rejected.
    fn reported_within(&self, span: Span) -> bool {
        self.diags.iter().any(|d| {
            d.severity == super::Severity::Error
                && d.primary_span().start >= span.start
                && d.primary_span().end <= span.end
        })
    }

    fn position_known(&mut self, name: &Spanned<String>) -> bool {
        if self.c.positions.iter().any(|p| p.name.value == name.value) {
            return true;
        }
        let known = self
            .c
            .positions
            .iter()
            .map(|p| p.name.value.as_str())
            .collect();
        self.diags.push(unknown("position", name, known));
        false
    }

    fn programs(&mut self) {
        for p in &self.c.programs {
            let quiet = self.reported_within(p.span);
            let missing = |what: &str| {
                Diagnostic::error(
                    "camp::program::incomplete",
                    format!(
                        "the {} program `{}` has no `{what}`",
                        p.kind.value.keyword(),
                        p.name.value
                    ),
                )
                .label(p.name.span, format!("`{what}` missing"))
            };
            match p.kind.value {
                ProgramKind::Linearity => {
                    if !quiet && p.levels.is_none() && p.vectors.is_empty() {
                        self.diags.push(missing("levels").help("give the field levels, like `levels ±1000 nT to ±11000 nT step 2000 nT`, or its field vectors, like `rotate 2000 nT in X_c Y_c step 30 deg`"));
                    }
                    if let (Some(first), false) =
                        (p.vectors.first(), p.levels.is_none() && p.axes.is_empty())
                    {
                        let mut d = Diagnostic::error(
                            "camp::program::mixed_fields",
                            format!(
                                "`{}` plays field vectors and steps axes through levels; a program does one",
                                p.name.value
                            ),
                        )
                        .label(first.span, "field vectors");
                        if let Some(levels) = &p.levels {
                            d = d.label(levels.span, "levels");
                        }
                        if let (Some(a), Some(b)) = (p.axes.first(), p.axes.last()) {
                            d = d.label(a.span.to(b.span), "axes");
                        }
                        self.diags.push(d.help("write the levels as vectors (`vector 2000 nT, 0 nT, 0 nT`), or declare a second program"));
                    }
                    if !quiet && p.dwell.is_none() {
                        self.diags.push(
                            missing("dwell").help("give the dwell per step, like `dwell 25 s`"),
                        );
                    }
                }
                ProgramKind::Offset => {
                    if !quiet && p.visits.is_empty() {
                        self.diags.push(
                            missing("visit")
                                .help("list the positions visited, like `visit 1, 2, 3, 4`"),
                        );
                    }
                    for v in &p.visits {
                        self.position_known(v);
                    }
                }
                ProgramKind::Frequency => {
                    if !quiet && p.frequencies.is_empty() {
                        self.diags
                            .push(missing("frequencies").help(
                                "list the frequencies, like `frequencies [1000 Hz, 794 Hz]`",
                            ));
                    }
                    if !quiet && p.axis.is_none() {
                        self.diags.push(
                            missing("axis").help(
                                "give the coil axis the field is applied on, like `axis Y_c`",
                            ),
                        );
                    }
                }
                ProgramKind::ZeroField => {}
            }
        }
    }

    fn program_of(&self, row: &Row) -> Option<&'c crate::syntax::Program> {
        self.c.program(&row.program.value)
    }

    fn channel_known(&mut self, name: &Spanned<String>) -> Option<ChannelRole> {
        let channels = self
            .c
            .instrument
            .as_ref()
            .map(|i| i.channels.as_slice())
            .unwrap_or(&[]);
        if let Some(ch) = channels.iter().find(|ch| ch.name.value == name.value) {
            return Some(ch.role.value);
        }
        let known = channels.iter().map(|ch| ch.name.value.as_str()).collect();
        self.diags.push(unknown("temperature channel", name, known));
        None
    }

    /// Report sections written on days: a heading that starts with a section number, in the
    /// day's chapter (the report numbers its days from chapter 2), and no number given twice
    /// among them and the steps' titled sections.
    fn sections(&mut self) {
        let mut seen: HashMap<&'c str, Span> = HashMap::new();
        let titled_steps = self.c.steps.iter().filter_map(|s| {
            let section = s.section.as_ref()?;
            let (number, title) = crate::syntax::section_number(&section.value)?;
            (!title.is_empty()).then_some((number, section.span))
        });
        let titled_steps: Vec<(&str, Span)> = titled_steps.collect();
        for &(number, span) in &titled_steps {
            seen.entry(number).or_insert(span);
        }
        // The report numbers some headings itself; a campaign section with one of their
        // numbers would print it twice.
        let thermal = self
            .c
            .steps
            .iter()
            .any(|s| matches!(s.kind, StepKind::Thermal(_)));
        let words = self
            .c
            .header
            .as_ref()
            .and_then(|h| h.wording.as_ref())
            .map_or_else(Default::default, |w| w.value)
            .words();
        let day_sections: Vec<(&str, Span)> = self
            .c
            .days
            .iter()
            .flat_map(|d| &d.events)
            .filter_map(|e| {
                let EventKind::Section(section) = &e.kind else {
                    return None;
                };
                let (number, title) = crate::syntax::section_number(&section.heading.value)?;
                (!title.is_empty()).then_some((number, section.heading.span))
            })
            .collect();
        let numbered = || titled_steps.iter().chain(&day_sections).copied();
        // In plain words the layout takes the numbers after the campaign's: none collides.
        let automatic = Layout::new(
            self.c.days.len(),
            thermal,
            words,
            numbered().map(|(n, _)| n),
        )
        .headings(self.c.days.len());
        for (number, span) in numbered() {
            if let Some((_, title)) = automatic.iter().find(|(n, _)| n == number) {
                self.diags.push(
                    Diagnostic::warning(
                        "camp::section::reserved",
                        format!("section {number} is the number of the report's own \"{title}\""),
                    )
                    .label(span, format!("the report numbers \"{title}\" {number}"))
                    .help(format!(
                        "give this section another number; otherwise the report prints \"{title}\" without one"
                    )),
                );
            }
        }
        for (index, day) in self.c.days.iter().enumerate() {
            let chapter = index + 2;
            for e in &day.events {
                let EventKind::Section(section) = &e.kind else {
                    continue;
                };
                let heading = &section.heading;
                let Some((number, _)) = crate::syntax::section_number(&heading.value)
                    .filter(|(_, title)| !title.is_empty())
                else {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::section::malformed",
                            "a section heading needs its number and its title",
                        )
                        .label(heading.span, "no `N.M Title` here")
                        .help("write it as the report does: section \"5.2 DC-Analysis at Moderate Low Temperature\" \"text\""),
                    );
                    continue;
                };
                if number
                    .split('.')
                    .next()
                    .and_then(|c| c.parse::<usize>().ok())
                    != Some(chapter)
                {
                    self.diags.push(
                        Diagnostic::warning(
                            "camp::section::wrong_chapter",
                            format!("section {number} is written on {}, whose chapter is {chapter}", day.date.value),
                        )
                        .label(heading.span, format!("not in chapter {chapter}"))
                        .help("the report gives each day a chapter, from 2 on: move the section to its day or renumber it"),
                    );
                }
                if let Some(first) = seen.get(number) {
                    self.diags.push(
                        Diagnostic::warning(
                            "camp::section::duplicate",
                            format!("section {number} is given twice"),
                        )
                        .label(heading.span, "given again here")
                        .label(*first, "first given here")
                        .help("give each section one number; a step that is only an input of another section names the bare number (`\"8.1.1\"`)"),
                    );
                } else {
                    seen.insert(number, heading.span);
                }
            }
        }
    }
}

fn show(v: Option<i64>) -> String {
    v.map_or_else(|| "?".to_owned(), |v| v.to_string())
}
