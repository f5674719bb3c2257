//! Rules on the SPICE frames a campaign names for its sensors: names SPICE reads as written,
//! negative NAIF ids that no two frames share, and one frame per sensor where there are
//! several.

use super::*;
use crate::syntax::{Instrument, MAX_FRAME_NAME, SpiceFrame, bad_frame_name};

impl Context<'_, '_> {
    pub(super) fn spice_frames(&mut self, instrument: &Instrument) {
        if let Some(frame) = &instrument.spice_frame
            && !instrument.sensors.is_empty()
        {
            self.diags.push(
                Diagnostic::error(
                    "camp::spice::which_sensor",
                    "the instrument declares its sensors, and this SPICE frame belongs to none of them",
                )
                .label(frame.span, "a frame of the instrument")
                .help("give each sensor its frame in its own block: `sensor outboard { spice_frame \"…\" id … relative \"…\" }`"),
            );
        }
        let frames: Vec<&Spanned<SpiceFrame>> = instrument
            .spice_frame
            .iter()
            .chain(
                instrument
                    .sensors
                    .iter()
                    .filter_map(|s| s.spice_frame.as_ref()),
            )
            .collect();
        for frame in &frames {
            for name in [&frame.value.name, &frame.value.relative] {
                if let Some(why) = bad_frame_name(&name.value) {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::spice::name",
                            format!("`{}` is not a SPICE frame name: {why}", name.value),
                        )
                        .label(name.span, "as SPICE cannot read it")
                        .help(format!(
                            "write it in capitals, digits and `_`, at most {MAX_FRAME_NAME} characters: `{}`",
                            suggested_name(&name.value)
                        )),
                    );
                }
            }
            if frame.value.name.value == frame.value.relative.value {
                self.diags.push(
                    Diagnostic::error(
                        "camp::spice::name",
                        format!(
                            "SPICE frame `{}` is given relative to itself",
                            frame.value.name.value
                        ),
                    )
                    .label(frame.value.relative.span, "its own name")
                    .help("`relative` names the frame of the sensor's nominal mounting, which the mission's kernels define"),
                );
            }
            let ids = [Some(&frame.value.id), frame.value.center.as_ref()];
            for id in ids.into_iter().flatten() {
                if id.value >= 0 || id.value < i64::from(i32::MIN) {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::spice::id",
                            format!("{} is not the NAIF id of a spacecraft or its instrument", id.value),
                        )
                        .label(id.span, "not a negative 32-bit integer")
                        .help("spacecraft have negative NAIF ids and their instruments the spacecraft's times 1000 less a number: `id -999101` on spacecraft -999"),
                    );
                }
            }
        }
        duplicates(
            "SPICE frame",
            frames.iter().map(|f| &f.value.name),
            self.diags,
        );
        let mut seen: HashMap<i64, Span> = HashMap::new();
        for frame in &frames {
            let id = &frame.value.id;
            match seen.get(&id.value) {
                Some(first) => self.diags.push(
                    Diagnostic::error(
                        "camp::spice::id",
                        format!("two SPICE frames have the id {}", id.value),
                    )
                    .label(id.span, "given again here")
                    .label(*first, "first given here")
                    .help("every frame needs its own NAIF id: number the sensors' frames -999101, -999102, …"),
                ),
                None => {
                    seen.insert(id.value, id.span);
                }
            }
        }
    }
}

/// `name` as a frame name: capitals, `_` for anything else, cut at the length SPICE keeps.
fn suggested_name(name: &str) -> String {
    let upper: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .take(MAX_FRAME_NAME)
        .collect();
    if upper.starts_with(|c: char| c.is_ascii_uppercase()) {
        upper
    } else {
        format!("F{}", &upper[..upper.len().min(MAX_FRAME_NAME - 1)])
    }
}
