//! Rules on the instrument's parts: sensors, ranges, modes and channels named once and known,
//! every sensor after the first with its own columns, every measurement step naming the sensor
//! and range it calibrates where there are several, and every thermal fit over one of them.

use super::*;
use crate::syntax::{Instrument, ResolvedPart};

impl Context<'_, '_> {
    pub(super) fn instrument(&mut self) {
        let Some(instrument) = self.c.instrument.as_ref() else {
            self.parts_without_instrument();
            return;
        };
        duplicates(
            "sensor",
            instrument.sensors.iter().map(|s| &s.name),
            self.diags,
        );
        duplicates(
            "range",
            instrument.ranges.iter().map(|r| &r.name),
            self.diags,
        );
        duplicates("mode", instrument.modes.iter().map(|m| &m.name), self.diags);
        let channels: Vec<&str> = instrument
            .channels
            .iter()
            .map(|c| c.name.value.as_str())
            .collect();
        for (index, sensor) in instrument.sensors.iter().enumerate() {
            if let Some(channel) = &sensor.temperature {
                match instrument.channel(&channel.value) {
                    None => {
                        self.diags
                            .push(unknown("temperature channel", channel, channels.clone()))
                    }
                    // Read from the files: the format's t_sensor, or a column it names.
                    Some(c) if c.column.is_none() && c.role.value != ChannelRole::Sensor => {
                        self.diags.push(
                            Diagnostic::error(
                                "camp::instrument::no_columns",
                                format!(
                                    "sensor `{}` reads its temperature from channel `{}`, which names no column of the files",
                                    sensor.name.value, channel.value
                                ),
                            )
                            .label(channel.span, "a channel without a column")
                            .label(c.name.span, "declared here")
                            .help(format!(
                                "say where it is in the files: `channel {} {} column {}`",
                                c.name.value,
                                match c.role.value {
                                    ChannelRole::Coil => "coil",
                                    _ => "housekeeping",
                                },
                                c.name.value.to_lowercase()
                            )),
                        );
                    }
                    Some(_) => {}
                }
            }
            if index > 0 && sensor.columns.is_none() {
                self.diags.push(
                    Diagnostic::error(
                        "camp::instrument::no_columns",
                        format!(
                            "sensor `{}` does not say which columns of the files are its own",
                            sensor.name.value
                        ),
                    )
                    .label(sensor.name.span, "a second sensor without columns")
                    .help("the format's raw_x, raw_y, raw_z are the first sensor's: write `columns raw_ib_x raw_ib_y raw_ib_z` in its block"),
                );
            }
            if let Some(m) = &sensor.rotation {
                self.written_rotation_of(&format!("sensor `{}`", sensor.name.value), m);
            }
        }
        for step in &self.c.steps {
            if matches!(step.kind, StepKind::Thermal(_)) {
                continue;
            }
            self.step_part(instrument, step);
        }
        self.thermal_parts(instrument);
        self.thermal_temperatures(instrument);
        self.spice_frames(instrument);
    }

    /// A step that names a sensor, range or mode of an instrument the campaign never declares.
    fn parts_without_instrument(&mut self) {
        for step in &self.c.steps {
            let p = &step.part;
            for (what, name) in [
                ("sensor", &p.sensor),
                ("range", &p.range),
                ("mode", &p.mode),
            ] {
                if let Some(name) = name {
                    self.diags.push(unknown(what, name, Vec::new()));
                }
            }
        }
    }

    /// The sensor, range and mode of one measurement step: known, and named where the
    /// instrument has several.
    fn step_part(&mut self, instrument: &Instrument, step: &crate::syntax::Step) {
        let p = &step.part;
        if let Some(name) = &p.sensor
            && instrument.sensor(&name.value).is_none()
        {
            let known = names(instrument.sensors.iter().map(|s| &s.name).collect());
            self.diags.push(unknown("sensor", name, known));
        }
        if let Some(name) = &p.range
            && instrument.range(&name.value).is_none()
        {
            let known = names(instrument.ranges.iter().map(|r| &r.name).collect());
            self.diags.push(unknown("range", name, known));
        }
        if let Some(name) = &p.mode
            && instrument.mode(&name.value).is_none()
        {
            let known = names(instrument.modes.iter().map(|m| &m.name).collect());
            self.diags.push(unknown("mode", name, known));
        }
        for (what, named, declared) in [
            (
                "sensor",
                p.sensor.is_some(),
                names(instrument.sensors.iter().map(|s| &s.name).collect()),
            ),
            (
                "range",
                p.range.is_some(),
                names(instrument.ranges.iter().map(|r| &r.name).collect()),
            ),
        ] {
            if !named && declared.len() > 1 {
                self.diags.push(
                    Diagnostic::error(
                        "camp::instrument::which_part",
                        format!(
                            "step `{}` does not say which {what} it calibrates; the instrument has {}",
                            step.name.value,
                            declared.len()
                        ),
                    )
                    .label(step.name.span, format!("no `{what}` in this step"))
                    .help(format!(
                        "every {what} is calibrated on its own: write `{what} {}` (or another of {}) in the step",
                        declared[0],
                        declared.join(", ")
                    )),
                );
            }
        }
    }

    /// A thermal fit whose inputs calibrate different sensors or ranges: each has its own
    /// parameters, so one polynomial through them fits none.
    fn thermal_parts(&mut self, instrument: &Instrument) {
        /// A step's sensor and range, by name.
        type Part = (Option<String>, Option<String>);
        let label = |r: ResolvedPart<'_>| -> Part {
            (
                r.sensor.map(|(_, s)| s.name.value.clone()),
                r.range.map(|r| r.name.value.clone()),
            )
        };
        for step in &self.c.steps {
            let StepKind::Thermal(t) = &step.kind else {
                continue;
            };
            let mut first: Option<(&Spanned<String>, Part)> = None;
            for input in &t.inputs {
                let Some(s) = self.steps.get(input.value.as_str()) else {
                    continue;
                };
                let part = label(instrument.resolve(&s.part));
                match &first {
                    None => first = Some((input, part)),
                    Some((at, seen)) if *seen != part => {
                        let say = |(sensor, range): &(Option<String>, Option<String>)| match (
                            sensor, range,
                        ) {
                            (Some(s), Some(r)) => format!("sensor `{s}`, range `{r}`"),
                            (Some(s), None) => format!("sensor `{s}`"),
                            (None, Some(r)) => format!("range `{r}`"),
                            (None, None) => "no sensor or range".to_owned(),
                        };
                        self.diags.push(
                            Diagnostic::error(
                                "camp::thermal::mixed_parts",
                                format!(
                                    "thermal fit `{}` mixes steps of {} and {}",
                                    step.name.value,
                                    say(seen),
                                    say(&part)
                                ),
                            )
                            .label(input.span, say(&part))
                            .label(at.span, say(seen))
                            .help("every sensor and range has its own parameters: fit each in a thermal step of its own"),
                        );
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }

    /// Thermal fits of one sensor and range against different temperatures: its calibration
    /// evaluates every polynomial at one temperature per sample, so all must be in one channel.
    fn thermal_temperatures(&mut self, instrument: &Instrument) {
        // The channel each fit is against: `None` for the sensor's own temperature.
        fn against<'t>(
            instrument: &Instrument,
            t: &'t crate::syntax::ThermalSettings,
        ) -> Option<&'t Spanned<String>> {
            t.temperature_channel
                .as_ref()
                .filter(|ch| !instrument.reads_sensor_temperature(&ch.value))
        }
        type Part = (Option<String>, Option<String>);
        let mut seen: std::collections::BTreeMap<
            Part,
            (&Spanned<String>, Option<&Spanned<String>>),
        > = std::collections::BTreeMap::new();
        for step in &self.c.steps {
            let StepKind::Thermal(t) = &step.kind else {
                continue;
            };
            let Some(first) = t
                .inputs
                .iter()
                .find_map(|i| self.steps.get(i.value.as_str()))
            else {
                continue;
            };
            let r = instrument.resolve(&first.part);
            let part: Part = (
                r.sensor.map(|(_, s)| s.name.value.clone()),
                r.range.map(|r| r.name.value.clone()),
            );
            let channel = against(instrument, t);
            match seen.get(&part) {
                None => {
                    seen.insert(part, (&step.name, channel));
                }
                // A coil channel is refused on its own (`channel_role`).
                _ if channel.is_some_and(|c| {
                    instrument
                        .channel(&c.value)
                        .is_some_and(|c| c.role.value == crate::syntax::ChannelRole::Coil)
                }) => {}
                Some((other, theirs)) if theirs.map(|c| &c.value) != channel.map(|c| &c.value) => {
                    let say = |c: Option<&Spanned<String>>| {
                        c.map_or_else(
                            || "the sensor's own temperature".to_owned(),
                            |c| format!("`{}`", c.value),
                        )
                    };
                    let at = channel.map_or(step.name.span, |c| c.span);
                    self.diags.push(
                        Diagnostic::error(
                            "camp::thermal::mixed_temperatures",
                            format!(
                                "thermal fit `{}` is against {}, but `{}` of the same sensor and range against {}",
                                step.name.value,
                                say(channel),
                                other.value,
                                say(*theirs)
                            ),
                        )
                        .label(at, say(channel))
                        .label(theirs.map_or(other.span, |c| c.span), say(*theirs))
                        .help("a calibration evaluates all its polynomials at one temperature: fit them all against one channel"),
                    );
                }
                Some(_) => {}
            }
        }
    }
}

/// The names of `list`, for the help of an unknown or missing one.
fn names(list: Vec<&Spanned<String>>) -> Vec<&str> {
    list.into_iter().map(|n| n.value.as_str()).collect()
}
