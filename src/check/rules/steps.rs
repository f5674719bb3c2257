//! The checks of the analysis steps: each step's file, program, position and settings, the
//! offset pairs and the thermal fits.

use super::*;
use crate::diagnostic::suggest::with_article;

impl<'c> Context<'c, '_> {
    pub(super) fn steps(&mut self) {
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
            // Each file's recorded position and program, in the order the step lists them.
            let mut recorded: Vec<(Option<&Spanned<String>>, Option<&crate::syntax::Program>)> =
                Vec::new();
            let files = s.kind.files();
            let listed = files
                .iter()
                .any(|f| self.rows.contains_key(f.value.as_str()));
            if let Some(kind) = expected {
                if files.is_empty() && !quiet {
                    self.diags.push(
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
                    );
                }
                for f in &files {
                    let found = self.step_file(s, f, kind);
                    recorded.push(found);
                }
                self.runs_agree(s, &files, &recorded);
            }
            let recorded_position = recorded.iter().find_map(|(position, _)| *position);
            let program = recorded.first().and_then(|(_, program)| *program);
            if let (Some(pf), Some(f)) = (&s.parameter_file, s.kind.file())
                && let (Some(((y, m, d), t)), Some(b)) =
                    (parameter_stamp(&pf.value), self.c.stamp_of_file(&f.value))
                // A parameter file's name carries a two-digit year.
                && (y % 100, m, d, t)
                    != (b.date.year % 100, b.date.month, b.date.day, b.time_of_day_s)
            {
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
            match &s.kind {
                StepKind::Linear(own) => {
                    let l = own.merged(defaults);
                    match (&own.position, recorded_position) {
                        (Some(p), _) if self.position_known(p) => {
                            for rec in recorded
                                .iter()
                                .filter_map(|(rec, _)| *rec)
                                .filter(|rec| rec.value != p.value)
                            {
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
                    // Each program the runs were recorded with, once.
                    let mut programs: Vec<&crate::syntax::Program> = Vec::new();
                    for p in recorded.iter().filter_map(|(_, p)| *p) {
                        if !programs.iter().any(|q| std::ptr::eq(*q, p)) {
                            programs.push(p);
                        }
                    }
                    for dwell in programs.iter().filter_map(|p| p.dwell.as_ref()) {
                        let Some(settle) = &l.settle else { break };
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
                    if let (Some(axis), Some(p)) = (&f.field, program)
                        && let Some(pa) = &p.axis
                        && pa.value != axis.value
                    {
                        self.diags.push(
                            Diagnostic::error(
                                "camp::frequency::axis_mismatch",
                                format!(
                                    "{} applies its field on {}, not {}",
                                    p.name.value, pa.value, axis.value
                                ),
                            )
                            .label(axis.span, "field axis given here")
                            .label(pa.span, "the program's axis")
                            .help(
                                "the analysis must use the axis the program applied the field on",
                            ),
                        );
                    }
                }
                StepKind::Thermal(t) => self.thermal_step(s, t, quiet),
            }
        }
    }

    /// Checks one file a measurement step analyses against the data tables: listed, holding
    /// data, recorded with a program of the step's kind. Gives its recorded position and
    /// program where the table has them.
    fn step_file(
        &mut self,
        s: &'c crate::syntax::Step,
        f: &'c Spanned<String>,
        kind: ProgramKind,
    ) -> (
        Option<&'c Spanned<String>>,
        Option<&'c crate::syntax::Program>,
    ) {
        match self.rows.get(f.value.as_str()).copied() {
            // The row could not be read: its own error says why.
            None if self
                .c
                .days
                .iter()
                .any(|d| d.unreadable_rows.contains(&f.value)) =>
            {
                (None, None)
            }
            // The row writes it with `/`: reported on the row.
            None if f.value.contains('\\')
                && self.rows.contains_key(f.value.replace('\\', "/").as_str()) =>
            {
                (None, None)
            }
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
                let (help, fix) =
                    if backslashed != f.value && self.rows.contains_key(backslashed.as_str()) {
                        (
                            format!("write it with `\\` as the data table does: '{backslashed}'"),
                            Some(backslashed.clone()),
                        )
                    } else {
                        match suggest(&f.value, known.iter().copied()) {
                            Some(h) => (format!("did you mean '{h}'?"), Some(h.to_owned())),
                            None => (
                                "add the row to the data table of the day it was recorded on"
                                    .to_owned(),
                                None,
                            ),
                        }
                    };
                self.diags.push(
                    Diagnostic::error(
                        "camp::step::file_not_listed",
                        format!("'{}' is in no day's data table", f.value),
                    )
                    .label(f.span, "not listed in any `data` block")
                    .help(help)
                    .maybe_fix(f.span, fix.map(|f| format!("'{f}'"))),
                );
                (None, None)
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
                let program = self.program_of(row);
                if let Some(p) = program
                    && p.kind.value != kind
                {
                    self.diags.push(
                                        Diagnostic::error(
                                            "camp::step::wrong_program",
                                            format!("{} analysis needs {} measurement, but this file was recorded with {}", with_article(s.kind.keyword()), with_article(kind.keyword()), p.name.value),
                                        )
                                        .label(f.span, format!("{} measurement", with_article(p.kind.value.keyword())))
                                        .label(row.program.span, format!("recorded with {}", row.program.value))
                                        .help(format!("analyse a file recorded with a {} program", kind.keyword())),
                                    );
                }
                (pos, program)
            }
        }
    }

    /// The runs of a linear step over several files: each file once, all in one position.
    fn runs_agree(
        &mut self,
        s: &crate::syntax::Step,
        files: &[&Spanned<String>],
        recorded: &[(Option<&Spanned<String>>, Option<&crate::syntax::Program>)],
    ) {
        for (i, f) in files.iter().enumerate() {
            if let Some(first) = files[..i].iter().find(|g| g.value == f.value) {
                self.diags.push(
                    Diagnostic::error(
                        "camp::step::repeated_run",
                        format!("`{}` lists '{}' twice", s.name.value, f.value),
                    )
                    .label(f.span, "listed again here")
                    .label(first.span, "first listed here")
                    .help("each run enters the calibration once: remove the repeat"),
                );
            }
        }
        let positions: Vec<(&Spanned<String>, &Spanned<String>)> = files
            .iter()
            .zip(recorded)
            .filter_map(|(f, (position, _))| Some((*f, (*position)?)))
            .collect();
        if let Some(((first_file, first), (file, other))) = positions.first().and_then(|a| {
            positions
                .iter()
                .find(|(_, p)| p.value != a.1.value)
                .map(|b| (*a, *b))
        }) {
            self.diags.push(
                Diagnostic::error(
                    "camp::step::runs_positions_differ",
                    format!(
                        "the runs of `{}` were recorded in positions `{}` and `{}`: one calibration takes one position",
                        s.name.value, first.value, other.value
                    ),
                )
                .label(first_file.span, format!("recorded in position `{}`", first.value))
                .label(file.span, format!("recorded in position `{}`", other.value))
                .label(first.span, "this position")
                .label(other.span, "and this one")
                .help("calibrate each position in a step of its own, or correct the day's `position`"),
            );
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
                            "a thermal {want} fit takes {want} steps, but `{}` is {} step",
                            input.value,
                            with_article(x.kind.keyword())
                        ),
                    )
                    .label(
                        input.span,
                        format!("{} step", with_article(x.kind.keyword())),
                    )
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
            // A sensor of several may have its temperature in a channel of its own.
            let a_sensors_own = role == ChannelRole::Sensor
                && ch.as_ref().is_some_and(|ch| {
                    self.c
                        .instrument
                        .as_ref()
                        .is_some_and(|i| i.reads_sensor_temperature(&ch.value))
                });
            if let Some(ch) = ch
                && let Some(r) = self.channel_known(ch)
                && r != role
                && !a_sensors_own
            {
                self.diags.push(
                    Diagnostic::error(
                        "camp::thermal::channel_role",
                        format!("`{}` is not a {what} channel", ch.value),
                    )
                    .label(ch.span, format!("used as the {what} channel"))
                    .help(format!(
                        "use a channel declared `channel NAME {what}` in the instrument, or a sensor's own `temperature` channel"
                    )),
                );
            }
        }
        if let Some(ch) = &t.temperature_channel {
            self.thermal_temperature(ch);
        }
    }

    /// The channel a thermal fit is against: one whose values are in the files, so every
    /// input can be read in it and the calibration applied with it.
    fn thermal_temperature(&mut self, ch: &Spanned<String>) {
        let Some(role) = self.channel_known(ch) else {
            return;
        };
        let channel = self
            .c
            .instrument
            .as_ref()
            .and_then(|i| i.channel(&ch.value));
        if role == ChannelRole::Coil {
            self.diags.push(
                Diagnostic::error(
                    "camp::thermal::channel_role",
                    format!("`{}` is the coil system's temperature: a fit is against the instrument's", ch.value),
                )
                .label(ch.span, "the coil-system channel")
                .help("name a `housekeeping` channel with a `column` (the electronics temperature), or leave `temperature` out for the sensor's own"),
            );
        } else if role == ChannelRole::Housekeeping && channel.is_some_and(|c| c.column.is_none()) {
            self.diags.push(
                Diagnostic::error(
                    "camp::thermal::no_column",
                    format!("the fit is against `{}`, which no column of the files holds", ch.value),
                )
                .label(ch.span, "a channel without a column")
                .help(format!(
                    "say where its values are: `channel {} housekeeping column t_elec` in the instrument",
                    ch.value
                )),
            );
        } else if let Some(c) = channel.filter(|c| {
            role == ChannelRole::Housekeeping && c.thermometer.is_none() && c.column.is_some()
        }) && self.c.facility_uncertainty.is_some()
            && !self
                .c
                .instrument
                .as_ref()
                .is_some_and(|i| i.reads_sensor_temperature(&ch.value))
        {
            // The facility's thermometer is the sensor's; the electronics' thermistor is not it.
            self.diags.push(
                Diagnostic::warning(
                    "camp::thermal::no_thermometer",
                    format!(
                        "the fit is against `{}`, whose readings declare no 1σ: its polynomials take no thermometer part",
                        ch.value
                    ),
                )
                .label(ch.span, "fitted against this channel")
                .label(c.name.span, "declared without a thermometer 1σ")
                .help(format!(
                    "the facility's thermometer certifies the sensor's temperature, not this channel's: declare its own, like `channel {} housekeeping column {} thermometer 0.5 °C`",
                    ch.value,
                    c.column.as_ref().map_or("t_elec", |col| col.value.as_str())
                )),
            );
        }
    }
}
