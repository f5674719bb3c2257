//! The semantic checks: everything that is wrong with a campaign that parsed.
//!
//! Each check appends diagnostics; none stops the others, so a file's problems are all
//! reported in one run. The caller sorts them into source order.

use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::suggest;
use crate::engine::frame::{AxisMapping, MappingError, SensorAxis};
use crate::engine::limits::{MAX_THERMAL_ORDER, thermal_min_inputs};
use crate::plan::document::automatic_headings;
use crate::syntax::{
    Campaign, ChannelRole, Day, EventKind, PhaseChange, ProgramKind, Row, Span, Spanned, StepKind,
    ThermalKind,
};
use std::collections::{HashMap, HashSet};

/// Runs every check on a lowered campaign.
pub fn check_campaign(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let mut cx = Context::new(c, diags);
    cx.header();
    cx.names();
    cx.positions();
    cx.programs();
    cx.days();
    cx.steps();
    cx.sections();
    cx.never_analysed();
    super::thermal::mixed_positions(c, diags);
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
    Diagnostic::error(
        "camp::name::unknown",
        format!("no {what} is named `{}`", name.value),
    )
    .label(name.span, format!("unknown {what}"))
    .help(help)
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
            if let Some(prev) = last {
                if d.date.value < prev.value {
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
            }
            last = Some(&d.date);
        }
    }

    fn positions(&mut self) {
        for p in &self.c.positions {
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
                    if !quiet && p.levels.is_none() {
                        self.diags.push(missing("levels").help("give the field levels, like `levels ±1000 nT to ±11000 nT step 2000 nT`"));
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
        let automatic = automatic_headings(self.c.days.len(), thermal);
        let day_sections = self.c.days.iter().flat_map(|d| &d.events).filter_map(|e| {
            let EventKind::Section(section) = &e.kind else {
                return None;
            };
            let (number, title) = crate::syntax::section_number(&section.heading.value)?;
            (!title.is_empty()).then_some((number, section.heading.span))
        });
        for (number, span) in titled_steps.iter().copied().chain(day_sections) {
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

    fn days(&mut self) {
        let default_phase: [Option<i64>; 3] = self
            .c
            .instrument
            .as_ref()
            .and_then(|i| i.phase.as_ref())
            .map_or([None; 3], |p| {
                [0, 1, 2].map(|k| p.values[k].as_ref().map(|v| v.value))
            });
        let mut phase = default_phase;
        for day in &self.c.days {
            self.day(day, default_phase, &mut phase);
        }
    }

    fn day(&mut self, day: &'c Day, default_phase: [Option<i64>; 3], phase: &mut [Option<i64>; 3]) {
        let mut last_time: Option<&Spanned<crate::syntax::TimeOfDay>> = None;
        for e in &day.events {
            if let Some(t) = &e.time {
                if let Some(prev) = last_time {
                    if t.value < prev.value {
                        self.diags.push(
                            Diagnostic::warning(
                                "camp::day::time_order",
                                format!("{} is earlier than the event before it", t.value),
                            )
                            .label(t.span, "earlier")
                            .label(prev.span, "previous event")
                            .help("write a day's events in the order they happened"),
                        );
                    }
                }
                last_time = Some(t);
            }
            match &e.kind {
                EventKind::Readings(rs) => {
                    for r in rs {
                        self.channel_known(&r.channel);
                    }
                }
                EventKind::Position(p) => {
                    self.position_known(p);
                }
                EventKind::Phase(PhaseChange::Set(p)) => {
                    let changes = [0, 1, 2].iter().any(|&k| {
                        p.values[k]
                            .as_ref()
                            .is_some_and(|v| Some(v.value) != phase[k])
                    });
                    if !changes {
                        self.diags.push(
                            Diagnostic::warning(
                                "camp::phase::unchanged",
                                "this phase change sets the values already set",
                            )
                            .label(
                                p.span,
                                format!(
                                    "phases are already x {} y {} z {}",
                                    show(phase[0]),
                                    show(phase[1]),
                                    show(phase[2])
                                ),
                            )
                            .help("remove it, or write the phase values that were actually used"),
                        );
                    }
                    for (slot, v) in phase.iter_mut().zip(p.values.iter()) {
                        if let Some(v) = v {
                            *slot = Some(v.value);
                        }
                    }
                }
                EventKind::Phase(PhaseChange::Default(span)) => {
                    if *phase == default_phase {
                        self.diags.push(
                            Diagnostic::warning("camp::phase::unchanged", "the phases are reset to their defaults, but they already have them")
                                .label(*span, "changes nothing")
                                .help("remove it, or the phase change before it that changed nothing"),
                        );
                    }
                    *phase = default_phase;
                }
                EventKind::Note(_)
                | EventKind::Target(_)
                | EventKind::TargetOff(_)
                | EventKind::Section(_) => {}
            }
        }
        let empty: Vec<&Row> = day.rows.iter().filter(|r| r.no_data.is_some()).collect();
        if let Some(first) = empty.first() {
            let n = empty.len();
            let mut d = Diagnostic::warning(
                "camp::data::no_data",
                format!(
                    "{n} file{} of {} {} listed without magnetometer data",
                    if n == 1 { "" } else { "s" },
                    day.date.value,
                    if n == 1 { "is" } else { "are" }
                ),
            );
            for r in &empty {
                d = d.label(r.file.span, "");
            }
            if let Some(reason) = &first.no_data {
                d = d.label(reason.span, "reason given");
            }
            self.diags.push(d.help(
                "the campaign marks them `no_data`: they can be neither analysed nor simulated",
            ));
        }
        let mut last: Option<(&Row, u32)> = None;
        for r in &day.rows {
            if self.program_of(r).is_none() {
                let known: Vec<&str> = self
                    .c
                    .programs
                    .iter()
                    .map(|p| p.name.value.as_str())
                    .collect();
                self.diags.push(unknown("program", &r.program, known));
            }
            if let Some(p) = &r.position {
                self.position_known(p);
            }
            if let Some(a) = &r.assumed {
                self.diags.push(
                    Diagnostic::warning("camp::data::assumed_row", format!("'{}' is not in the report's data table", r.file.value))
                        .label(r.file.span, "supplied by this campaign")
                        .label(a.span, "reason given")
                        .help("an assumed row is not a measurement the report lists; confirm it with the facility log"),
                );
            }
            let Some(((y, m, d), t)) = file_stamp(&r.file.value) else {
                continue;
            };
            let dd = day.date.value;
            if (y, m, d) != (dd.year, dd.month, dd.day) {
                self.diags.push(
                    Diagnostic::error(
                        "camp::data::wrong_day",
                        format!(
                            "'{}' was recorded on {y:04}-{m:02}-{d:02}, not on {dd}",
                            r.file.value
                        ),
                    )
                    .label(
                        r.file.span,
                        format!("this file's name dates it {y:04}-{m:02}-{d:02}"),
                    )
                    .label(day.date.span, "listed under this day")
                    .help("move the row to the day it was recorded on, or correct the file name"),
                );
            }
            if let Some((prev, pt)) = last {
                if t < pt {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::data::out_of_order",
                            format!("'{}' was recorded before the row above it", r.file.value),
                        )
                        .label(r.file.span, "earlier")
                        .label(prev.file.span, "than this")
                        .help("list a day's files in the order they were recorded"),
                    );
                }
            }
            last = Some((r, t));
        }
    }

    fn steps(&mut self) {
        let c = self.c;
        let defaults = c.linear_defaults.as_ref();
        // A settle time inherited from `defaults linear` is reported once, not once per step.
        let mut default_settle_reported = false;
        for s in &c.steps {
            let expected = match &s.kind {
                StepKind::Linear(_) => Some(ProgramKind::Linearity),
                StepKind::Offset(_) => Some(ProgramKind::Offset),
                StepKind::Frequency(_) => Some(ProgramKind::Frequency),
                StepKind::Thermal(_) => None,
            };
            let quiet = self.reported_within(s.span);
            let mut recorded_position: Option<&Spanned<String>> = None;
            let mut program: Option<&crate::syntax::Program> = None;
            let listed = s
                .kind
                .file()
                .is_some_and(|f| self.rows.contains_key(f.value.as_str()));
            if let Some(kind) = expected {
                match s.kind.file() {
                    None if quiet => {}
                    None => self.diags.push(
                        Diagnostic::error(
                            "camp::step::missing_file",
                            format!(
                                "the {} step `{}` names no file",
                                s.kind.keyword(),
                                s.name.value
                            ),
                        )
                        .label(s.name.span, "no `file`")
                        .help(
                            "add the measurement it analyses, like `file '14-01-10\\17-37-32.CCR'`",
                        ),
                    ),
                    Some(f) => match self.rows.get(f.value.as_str()).copied() {
                        None => {
                            // A misspelt facility name keeps its day (`14-01-10\`): look among
                            // that day's files only, so a large campaign stays fast.
                            let day = f.value.get(..9).unwrap_or(&f.value);
                            let mut known: Vec<&str> = self
                                .rows
                                .keys()
                                .copied()
                                .filter(|k| k.starts_with(day))
                                .collect();
                            known.sort_unstable();
                            // A file name written with `/` where the table has the
                            // facility's `\`.
                            let backslashed = f.value.replace('/', "\\");
                            let help = if backslashed != f.value
                                && self.rows.contains_key(backslashed.as_str())
                            {
                                format!(
                                    "write it with `\\` as the data table does: '{backslashed}'"
                                )
                            } else {
                                match suggest(&f.value, known.iter().copied()) {
                                    Some(h) => format!("did you mean '{h}'?"),
                                    None => "add the row to the data table of the day it was recorded on".to_owned(),
                                }
                            };
                            self.diags.push(
                                Diagnostic::error(
                                    "camp::step::file_not_listed",
                                    format!("'{}' is in no day's data table", f.value),
                                )
                                .label(f.span, "not listed in any `data` block")
                                .help(help),
                            );
                        }
                        Some((row, pos)) => {
                            if let Some(reason) = &row.no_data {
                                self.diags.push(
                                    Diagnostic::error(
                                        "camp::step::no_data",
                                        format!("'{}' holds no magnetometer data to analyse", f.value),
                                    )
                                    .label(f.span, "analysed here")
                                    .label(reason.span, "marked `no_data` here")
                                    .help("analyse another measurement, or remove `no_data` from the row if the data exist"),
                                );
                            }
                            recorded_position = pos;
                            program = self.program_of(row);
                            if let Some(p) = program {
                                if p.kind.value != kind {
                                    self.diags.push(
                                        Diagnostic::error(
                                            "camp::step::wrong_program",
                                            format!("a {} analysis needs a {} measurement, but this file was recorded with {}", s.kind.keyword(), kind.keyword(), p.name.value),
                                        )
                                        .label(f.span, format!("a {} measurement", p.kind.value.keyword()))
                                        .label(row.program.span, format!("recorded with {}", row.program.value))
                                        .help(format!("analyse a file recorded with a {} program", kind.keyword())),
                                    );
                                }
                            }
                        }
                    },
                }
            }
            if let (Some(pf), Some(f)) = (&s.parameter_file, s.kind.file()) {
                if let (Some(a), Some(b)) = (parameter_stamp(&pf.value), file_stamp(&f.value)) {
                    if a != b {
                        self.diags.push(
                            Diagnostic::warning(
                                "camp::step::parameter_file_mismatch",
                                "the parameter file is named after another measurement",
                            )
                            .label(pf.span, "named after a different date and time")
                            .label(f.span, "the measurement analysed")
                            .help("the facility names a parameter file after the measurement it comes from; check both names"),
                        );
                    }
                }
            }
            match &s.kind {
                StepKind::Linear(own) => {
                    let l = own.merged(defaults);
                    match (&own.position, recorded_position) {
                        (Some(p), rec) if self.position_known(p) => {
                            if let Some(rec) = rec.filter(|rec| rec.value != p.value) {
                                {
                                    self.diags.push(
                                            Diagnostic::error("camp::step::position_mismatch", format!("the file was recorded in position `{}`, not `{}`", rec.value, p.value))
                                                .label(p.span, "position given here")
                                                .label(rec.span, "position when the file was recorded")
                                                .help("remove `position` to use the recorded one, or correct the day's `position`"),
                                        );
                                }
                            }
                        }
                        (None, None) if l.position.is_none() && listed && !quiet => self
                            .diags
                            .push(
                            Diagnostic::error(
                                "camp::step::no_position",
                                format!("the linear step `{}` has no position", s.name.value),
                            )
                            .label(
                                s.name.span,
                                "no position here or in the day its file was recorded on",
                            )
                            .help(
                                "add `position NAME` to the step, or a `position` event to the day",
                            ),
                        ),
                        _ => {}
                    }
                    if let (Some(settle), Some(dwell)) =
                        (&l.settle, program.and_then(|p| p.dwell.as_ref()))
                    {
                        let from_defaults = own.settle.is_none();
                        if settle.value.value >= dwell.value.value
                            && !(from_defaults && default_settle_reported)
                        {
                            default_settle_reported |= from_defaults;
                            self.diags.push(
                                Diagnostic::error(
                                    "camp::step::settle_too_long",
                                    format!(
                                        "settling for {} s leaves nothing of a {} s dwell",
                                        settle.value.value, dwell.value.value
                                    ),
                                )
                                .label(settle.span, "time discarded at the start of each step")
                                .label(dwell.span, "the program's dwell per step")
                                .help("the settle time must be shorter than the dwell; the report settles for 1 or 2 s of 25 s"),
                            );
                        }
                    }
                    if l.trend_order.is_none() && !quiet {
                        self.diags.push(
                            Diagnostic::error(
                                "camp::step::incomplete",
                                format!(
                                    "the linear step `{}` has no offset trend order",
                                    s.name.value
                                ),
                            )
                            .label(s.name.span, "`offset_trend` missing")
                            .help("add `offset_trend order 2` to the step or to `defaults linear`"),
                        );
                    }
                }
                StepKind::Offset(o) => self.offset_step(s, o, program, quiet),
                StepKind::Frequency(f) => {
                    if let (Some(axis), Some(p)) = (&f.field, program) {
                        if let Some(pa) = &p.axis {
                            if pa.value != axis.value {
                                self.diags.push(
                                    Diagnostic::error("camp::frequency::axis_mismatch", format!("{} applies its field on {}, not {}", p.name.value, pa.value, axis.value))
                                        .label(axis.span, "field axis given here")
                                        .label(pa.span, "the program's axis")
                                        .help("the analysis must use the axis the program applied the field on"),
                                );
                            }
                        }
                    }
                }
                StepKind::Thermal(t) => self.thermal_step(s, t, quiet),
            }
        }
    }

    fn offset_step(
        &mut self,
        s: &crate::syntax::Step,
        o: &crate::syntax::OffsetSettings,
        program: Option<&crate::syntax::Program>,
        quiet: bool,
    ) {
        for axis in SensorAxis::ALL {
            if !quiet && !o.pairs.iter().any(|p| p.axis.value == axis) {
                self.diags.push(
                    Diagnostic::error(
                        "camp::offset::missing_pair",
                        format!("the offset step `{}` has no pair for {axis}", s.name.value),
                    )
                    .label(
                        s.name.span,
                        format!("no normal/turned pair for {}", axis.letter()),
                    )
                    .help("give a pair for every axis, like `pairs x 1/2 y 1/2 z 3/4`"),
                );
            }
        }
        for pair in &o.pairs {
            let a = self.position_known(&pair.normal);
            let b = self.position_known(&pair.turned);
            if !(a && b) {
                continue;
            }
            if let Some(p) = program {
                for side in [&pair.normal, &pair.turned] {
                    if !p.visits.is_empty() && !p.visits.iter().any(|v| v.value == side.value) {
                        self.diags.push(
                            Diagnostic::error(
                                "camp::offset::not_visited",
                                format!("{} never visits position `{}`", p.name.value, side.value),
                            )
                            .label(side.span, "not visited by the program")
                            .label(p.name.span, "the program")
                            .help("pair positions the offset program visits"),
                        );
                    }
                }
            }
            let (Some(n), Some(t)) = (
                self.mappings.get(pair.normal.value.as_str()),
                self.mappings.get(pair.turned.value.as_str()),
            ) else {
                continue;
            };
            let axis = pair.axis.value;
            if !n.flips(t, axis) {
                self.diags.push(
                    Diagnostic::error(
                        "camp::offset::no_flip",
                        format!(
                            "{axis} does not flip between positions `{}` and `{}`",
                            pair.normal.value, pair.turned.value
                        ),
                    )
                    .label(
                        pair.span,
                        format!(
                            "{axis} sees {} in `{}` and {} in `{}`",
                            n.get(axis),
                            pair.normal.value,
                            t.get(axis),
                            pair.turned.value
                        ),
                    )
                    .help(format!(
                        "an offset pair needs {axis} on the same coil axis with opposite signs"
                    )),
                );
            }
        }
    }

    fn thermal_step(
        &mut self,
        s: &crate::syntax::Step,
        t: &crate::syntax::ThermalSettings,
        quiet: bool,
    ) {
        let want = match t.kind.value {
            ThermalKind::Linear => "linear",
            ThermalKind::Offset => "offset",
            ThermalKind::Frequency => "frequency",
        };
        let mut seen: HashSet<&str> = HashSet::new();
        for input in &t.inputs {
            if !seen.insert(input.value.as_str()) {
                self.diags.push(
                    Diagnostic::warning(
                        "camp::thermal::duplicate_input",
                        format!("`{}` is an input twice", input.value),
                    )
                    .label(input.span, "listed again")
                    .help("each step's result enters a thermal fit once"),
                );
                continue;
            }
            match self.steps.get(input.value.as_str()).copied() {
                None => {
                    let known = self
                        .c
                        .steps
                        .iter()
                        .filter(|x| x.kind.keyword() == want)
                        .map(|x| x.name.value.as_str())
                        .collect();
                    self.diags.push(unknown("step", input, known));
                }
                Some(x) if x.kind.keyword() != want => self.diags.push(
                    Diagnostic::error(
                        "camp::thermal::wrong_input",
                        format!(
                            "a thermal {want} fit takes {want} steps, but `{}` is a {} step",
                            input.value,
                            x.kind.keyword()
                        ),
                    )
                    .label(input.span, format!("a {} step", x.kind.keyword()))
                    .label(x.name.span, "declared here")
                    .help(format!("list only {want} steps in `inputs`")),
                ),
                Some(_) => {}
            }
        }
        match &t.order {
            None if quiet => {}
            None => self.diags.push(
                Diagnostic::error(
                    "camp::thermal::no_order",
                    format!("the thermal fit `{}` has no polynomial order", s.name.value),
                )
                .label(s.name.span, "`order` missing")
                .help("add `order 1` for a linear temperature dependence"),
            ),
            Some(o) if o.value < 0 || o.value > MAX_THERMAL_ORDER as i64 => self.diags.push(
                Diagnostic::error(
                    "camp::value::out_of_range",
                    format!("a thermal fit has order 0 to {MAX_THERMAL_ORDER}"),
                )
                .label(o.span, "out of range")
                .help(format!(
                    "the report's tables have room for coefficients of order 0 to {MAX_THERMAL_ORDER}"
                )),
            ),
            Some(o) if thermal_min_inputs(o.value as usize) > seen.len() && !seen.is_empty() => {
                let mut d = Diagnostic::error(
                    "camp::thermal::order_too_high",
                    format!(
                        "a fit of order {} needs at least {} inputs, `{}` has {}",
                        o.value,
                        o.value + 1,
                        s.name.value,
                        seen.len()
                    ),
                )
                .label(o.span, format!("order {}", o.value));
                if let Some(sp) = t.inputs_span {
                    d = d.label(
                        sp,
                        format!(
                            "{} input{}",
                            seen.len(),
                            if seen.len() == 1 { "" } else { "s" }
                        ),
                    );
                }
                self.diags.push(d.help(format!(
                    "lower the order below {}, or add inputs",
                    seen.len()
                )));
            }
            Some(_) => {}
        }
        if t.inputs.is_empty() && !quiet {
            self.diags.push(
                Diagnostic::error(
                    "camp::thermal::no_inputs",
                    format!("the thermal fit `{}` has no inputs", s.name.value),
                )
                .label(s.name.span, "`inputs` missing")
                .help("list the steps whose results are fitted, like `inputs [a, b, c]`"),
            );
        }
        for (ch, role, what) in [
            (&t.sensor_channel, ChannelRole::Sensor, "sensor"),
            (&t.coil_channel, ChannelRole::Coil, "coil"),
        ] {
            if let Some(ch) = ch {
                if let Some(r) = self.channel_known(ch) {
                    if r != role {
                        self.diags.push(
                            Diagnostic::error(
                                "camp::thermal::channel_role",
                                format!("`{}` is not a {what} channel", ch.value),
                            )
                            .label(ch.span, format!("used as the {what} channel"))
                            .help(format!(
                                "use a channel declared `channel NAME {what}` in the instrument"
                            )),
                        );
                    }
                }
            }
        }
    }

    fn never_analysed(&mut self) {
        let used: HashSet<&str> = self
            .c
            .steps
            .iter()
            .filter_map(|s| s.kind.file())
            .map(|f| f.value.as_str())
            .collect();
        for day in &self.c.days {
            let idle: Vec<&Row> = day
                .rows
                .iter()
                .filter(|r| !used.contains(r.file.value.as_str()) && r.no_data.is_none())
                .filter(|r| {
                    self.program_of(r)
                        .is_some_and(|p| p.kind.value != ProgramKind::ZeroField)
                })
                .collect();
            if idle.is_empty() {
                continue;
            }
            let n = idle.len();
            let files: Vec<String> = idle
                .iter()
                .map(|r| match file_stamp(&r.file.value) {
                    Some((_, t)) => format!("{:02}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60),
                    None => format!("'{}'", r.file.value),
                })
                .collect();
            self.diags.push(
                Diagnostic::note(
                    "camp::data::never_analysed",
                    format!(
                        "{n} measurement{} of {} {} analysed by no step",
                        if n == 1 { "" } else { "s" },
                        day.date.value,
                        if n == 1 { "is" } else { "are" }
                    ),
                )
                .label(day.date.span, "recorded on this day")
                .help(format!(
                    "the files of {}; analyse them with a step, or ignore this note",
                    files.join(", ")
                )),
            );
        }
    }
}

fn show(v: Option<i64>) -> String {
    v.map_or_else(|| "?".to_owned(), |v| v.to_string())
}
