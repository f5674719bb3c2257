//! The checks of each day (times in order, phases, positions, thermistors, the data table) and
//! of the measurements no step analyses.

use super::*;

impl<'c> Context<'c, '_> {
    pub(super) fn days(&mut self) {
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
                if let Some(prev) = last_time
                    && t.value < prev.value
                {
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
            self.file_name_separator(r);
            let Some(stamp) = self.c.row_stamp(day, r) else {
                let unreadable = r.naming_unreadable
                    || (r.naming.is_none()
                        && self
                            .c
                            .header
                            .as_ref()
                            .is_some_and(|h| h.file_naming_unreadable));
                if r.no_data.is_none() && !unreadable {
                    self.no_time(r);
                }
                continue;
            };
            let (dd, t) = (day.date.value, stamp.time_of_day_s);
            let crate::syntax::Date {
                year: y,
                month: m,
                day: d,
            } = stamp.date;
            if stamp.date != dd {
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
            if let Some((prev, pt)) = last
                && t >= pt
                && let Some(program) = self.program_of(prev)
                && let Ok(played) = crate::plan::setups::field_program(program, |_| true, 0.0)
                && let Some(duration_s) = crate::plan::timeline::program_duration_s(&played)
                // File names stamp whole seconds: a recording may start within the second its
                // predecessor's program ends.
                && f64::from(pt) + duration_s > f64::from(t) + 1.0
            {
                let clock = |s: f64| {
                    let s = s.round() as u64;
                    format!("{:02}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
                };
                self.diags.push(
                    Diagnostic::warning(
                        "camp::data::overlapping",
                        format!(
                            "'{}' starts at {} while the recording above it still plays {} until {}",
                            r.file.value,
                            clock(f64::from(t)),
                            prev.program.value,
                            clock(f64::from(pt) + duration_s)
                        ),
                    )
                    .label(r.file.span, "starts here")
                    .label(
                        prev.file.span,
                        format!(
                            "started at {}; {} plays {}",
                            clock(f64::from(pt)),
                            prev.program.value,
                            crate::plan::timeline::duration_text(duration_s)
                        ),
                    )
                    .help("one coil system records one file at a time: correct the time in a file name or the program a row names (its dwell and levels fix how long it plays); a run stopped early is allowed with its reason"),
                );
            }
            if let Some((prev, pt)) = last
                && t < pt
            {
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
            last = Some((r, t));
        }
    }

    /// A row whose start neither its name nor an `at` says: the twin cannot place it, and the
    /// time order, the overlaps and the temperature profile would leave it out.
    fn no_time(&mut self, r: &Row) {
        let naming = self.c.naming_of(r);
        let declared = self.c.declared_naming_of(r);
        let mut d = Diagnostic::error(
            "camp::data::no_time",
            format!(
                "'{}' does not say when it was recorded: its name does not follow `{}`",
                r.file.value,
                naming.text()
            ),
        )
        .label(r.file.span, "no date and time read from this name");
        if let Some(n) = declared {
            d = d.label(n.span, "the naming its table follows");
        }
        self.diags.push(d.help(format!(
            "give the row its start (`'{}' {} at 09:10:00`), or declare how the names carry date and time: `data names 'mag_YYYYMMDD_hhmmss*' {{ … }}` for the table, `file_names '…'` in the `campaign` block for all",
            r.file.value, r.program.value
        )));
    }

    /// A row whose file name separates with `/` where a step names the same file with the
    /// facility's `\\`: the row is the one to correct, and the step's missing file and the
    /// row's idle measurement are the same mistake, not reported again.
    fn file_name_separator(&mut self, r: &Row) {
        if !r.file.value.contains('/') {
            return;
        }
        let backslashed = r.file.value.replace('/', "\\");
        let Some((step, file)) = self.c.steps.iter().find_map(|s| {
            let file = s
                .kind
                .files()
                .into_iter()
                .find(|f| f.value == backslashed)?;
            Some((s, file))
        }) else {
            return;
        };
        self.diags.push(
            Diagnostic::error(
                "camp::data::file_name_separator",
                format!(
                    "'{}' separates its folder with `/`, but step `{}` names it '{backslashed}'",
                    r.file.value, step.name.value
                ),
            )
            .label(r.file.span, "written with `/`")
            .label(file.span, "named with `\\` here")
            .help(format!(
                "write '{backslashed}', with `\\` as the facility names its files"
            ))
            .fix(r.file.span, format!("'{backslashed}'")),
        );
    }

    pub(super) fn never_analysed(&mut self) {
        // A step's file counts for a row that writes it with `/` (reported on the row).
        let slashed: Vec<String> = self
            .c
            .steps
            .iter()
            .flat_map(|s| s.kind.files())
            .map(|f| f.value.replace('\\', "/"))
            .collect();
        let used: HashSet<&str> = self
            .c
            .steps
            .iter()
            .flat_map(|s| s.kind.files())
            .map(|f| f.value.as_str())
            .chain(slashed.iter().map(String::as_str))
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
                .map(|r| match self.c.row_stamp(day, r) {
                    Some(stamp) => stamp.clock(),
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
