//! The `instrument` block: rate, conversion, channels, sensors, ranges, modes and the
//! declared noise.

use super::cursor::{Cursor, each_setting, set_once};
use super::header::lower_phases;
use super::keywords;
use super::position::{lower_rotation, lower_turn};
use crate::diagnostic::Diagnostic;
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::AtomKind;
use crate::syntax::tree::Block;
use crate::syntax::units::{Dimension, Quantity};

pub(super) fn lower_instrument(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Instrument> {
    let block = cur.expect_block("instrument")?;
    let mut i = Instrument {
        phase: None,
        sample_rate: None,
        conversion: None,
        channels: Vec::new(),
        noise: None,
        sensors: Vec::new(),
        ranges: Vec::new(),
        modes: Vec::new(),
        spice_frame: None,
        span,
    };
    each_setting(
        block,
        cur.diags,
        keywords::INSTRUMENT,
        "in an `instrument` block",
        |c, key, kspan| match key {
            "phase" => {
                if let Some(p) = lower_phases(c, kspan) {
                    if i.phase.is_some() {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::syntax::duplicate_setting",
                                "`phase` is set twice",
                            )
                            .label(kspan, "set again here")
                            .help("give all three axes in one `phase x .. y .. z ..`"),
                        );
                    } else {
                        i.phase = Some(p);
                    }
                }
            }
            "sample_rate" => {
                let v = c.expect_quantity(key, Dimension::Frequency);
                set_once(&mut i.sample_rate, v, key, kspan, c.diags)
            }
            "conversion" => {
                let v = c.expect_quantity(key, Dimension::Conversion);
                set_once(&mut i.conversion, v, key, kspan, c.diags)
            }
            "channel" => {
                let Some(name) = c.expect_name(key, "a channel name") else {
                    return;
                };
                let Some(role) = c.expect_choice(key, &["sensor", "coil", "housekeeping"]) else {
                    return;
                };
                let r = match role.value {
                    "sensor" => ChannelRole::Sensor,
                    "coil" => ChannelRole::Coil,
                    _ => ChannelRole::Housekeeping,
                };
                let column = match c.peek().and_then(super::cursor::word_of) {
                    Some("column") => {
                        c.bump();
                        c.expect_name("column", "the channel's column in the files")
                    }
                    _ => None,
                };
                let thermometer = match c.peek().and_then(super::cursor::word_of) {
                    Some("thermometer") => {
                        c.bump();
                        // A 1σ, a difference of temperatures: 0.5 K is 0.5 °C.
                        let v = c.expect_difference("thermometer", Dimension::Temperature);
                        non_negative(v, "thermometer", c.diags)
                    }
                    _ => None,
                };
                i.channels.push(Channel {
                    name,
                    role: Spanned::new(r, role.span),
                    column,
                    thermometer,
                });
            }
            "sensor" => {
                if let Some(s) = lower_sensor(c, kspan) {
                    i.sensors.push(s);
                }
            }
            "range" => {
                let Some(name) = c.expect_name(key, "a range name") else {
                    return;
                };
                let conversion = match c.peek().and_then(super::cursor::word_of) {
                    Some("conversion") => {
                        c.bump();
                        lower_axis_conversion(c, "conversion", kspan)
                    }
                    _ => None,
                };
                let end = conversion.as_ref().map_or(name.span, |q| q.span);
                i.ranges.push(RangeDeclaration {
                    name,
                    conversion,
                    span: kspan.to(end),
                });
            }
            "mode" => {
                let Some(name) = c.expect_name(key, "a mode name") else {
                    return;
                };
                let Some(sample_rate) = c.expect_quantity(key, Dimension::Frequency) else {
                    return;
                };
                let span = kspan.to(sample_rate.span);
                i.modes.push(ModeDeclaration {
                    name,
                    sample_rate,
                    span,
                });
            }
            "spice_frame" => {
                let v = lower_spice_frame(c, kspan);
                set_once(&mut i.spice_frame, v, key, kspan, c.diags)
            }
            "noise" => {
                let Some(block) = c.expect_block(key) else {
                    return;
                };
                let noise = lower_noise(block, Span::new(kspan.start, block.span.end), c.diags);
                if let Some(first) = &i.noise {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::duplicate_setting",
                            "`noise` is set twice",
                        )
                        .label(kspan, "set again here")
                        .label(first.span, "first set here")
                        .help("give every part of the noise in one `noise { … }`"),
                    );
                } else {
                    i.noise = Some(noise);
                }
            }
            _ => {}
        },
    );
    Some(i)
}

/// `sensor NAME { columns …; temperature …; conversion …; rotation […]; turn … }`.
fn lower_sensor(c: &mut Cursor<'_, '_>, kspan: Span) -> Option<SensorDeclaration> {
    let name = c.expect_name("sensor", "a sensor name")?;
    let block = c.expect_block("sensor")?;
    let mut s = SensorDeclaration {
        name,
        columns: None,
        temperature: None,
        conversion: None,
        rotation: None,
        turns: Vec::new(),
        spice_frame: None,
        span: kspan.to(block.span),
    };
    each_setting(
        block,
        c.diags,
        keywords::SENSOR,
        "in a `sensor` block",
        |c, key, kspan| match key {
            "columns" => {
                let names: Option<Vec<_>> = (0..3)
                    .map(|_| c.expect_name(key, "the raw x, y and z columns"))
                    .collect();
                let v = names.map(|n| {
                    let span = kspan.to(n[2].span);
                    Spanned::new([n[0].clone(), n[1].clone(), n[2].clone()], span)
                });
                set_once(&mut s.columns, v, key, kspan, c.diags)
            }
            "temperature" => {
                let v = c.expect_name(key, "a temperature channel");
                set_once(&mut s.temperature, v, key, kspan, c.diags)
            }
            "conversion" => {
                let v = lower_axis_conversion(c, key, kspan);
                set_once(&mut s.conversion, v, key, kspan, c.diags)
            }
            "rotation" => {
                let v = lower_rotation(c, key, kspan);
                set_once(&mut s.rotation, v, key, kspan, c.diags)
            }
            "turn" => s.turns.extend(lower_turn(c, key)),
            "spice_frame" => {
                let v = lower_spice_frame(c, kspan);
                set_once(&mut s.spice_frame, v, key, kspan, c.diags)
            }
            _ => {}
        },
    );
    Some(s)
}

/// `spice_frame "NAME" id N relative "REF" [center C]`.
fn lower_spice_frame(c: &mut Cursor<'_, '_>, kspan: Span) -> Option<Spanned<SpiceFrame>> {
    let example = "spice_frame \"HELIX_MAG_OB\" id -999101 relative \"HELIX_MAG_OB_MOUNT\"";
    let name = c.expect_text("spice_frame")?;
    c.expect_literal("spice_frame", "id")?;
    let id = c.expect_integer("id", example)?;
    c.expect_literal("spice_frame", "relative")?;
    let relative = c.expect_text("relative")?;
    let center = match c.peek().and_then(super::cursor::word_of) {
        Some("center") => {
            c.bump();
            Some(c.expect_integer("center", "center -999")?)
        }
        _ => None,
    };
    let end = center.as_ref().map_or(relative.span, |c| c.span);
    let frame = SpiceFrame {
        name,
        id,
        relative,
        center,
    };
    Some(Spanned::new(frame, kspan.to(end)))
}

/// `conversion 0.25 nT/count` for all three axes, or three values for x, y and z.
fn lower_axis_conversion(c: &mut Cursor<'_, '_>, key: &str, kspan: Span) -> Option<AxisConversion> {
    let x = c.expect_quantity(key, Dimension::Conversion);
    let another = matches!(
        c.peek().map(|a| &a.kind),
        Some(AtomKind::Quantity(..) | AtomKind::Number(_))
    );
    if !another {
        let x = x?;
        let span = kspan.to(x.span);
        return Some(Spanned::new([x.value; 3], span));
    }
    // All three read before any is judged, so that one bad value is the only error.
    let y = c.expect_quantity(key, Dimension::Conversion);
    let z = c.expect_quantity(key, Dimension::Conversion);
    let (x, y, z) = (x?, y?, z?);
    Some(Spanned::new([x.value, y.value, z.value], kspan.to(z.span)))
}

/// A value of the noise model that must not be negative, or an error on it.
pub(super) fn non_negative(
    q: Option<Spanned<Quantity>>,
    key: &str,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<Quantity>> {
    let q = q?;
    if q.value.value < 0.0 {
        diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!("`{key}` cannot be negative"),
            )
            .label(q.span, "an rms, a frequency or a time, all at least 0")
            .help("write 0 for a part the instrument does not have"),
        );
        return None;
    }
    Some(q)
}

pub(super) fn lower_noise(
    block: &Block,
    span: Span,
    diags: &mut Vec<Diagnostic>,
) -> NoiseDeclaration {
    let mut n = NoiseDeclaration {
        white: None,
        pink_corner: None,
        field: None,
        field_exponent: None,
        field_correlation: None,
        span,
    };
    each_setting(
        block,
        diags,
        keywords::NOISE,
        "in a `noise` block",
        |c, key, kspan| match key {
            "white" => {
                let v = c.expect_quantity(key, Dimension::Field);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.white, v, key, kspan, c.diags)
            }
            "pink_corner" => {
                let v = c.expect_quantity(key, Dimension::Frequency);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.pink_corner, v, key, kspan, c.diags)
            }
            "field_correlation" => {
                let v = c.expect_quantity(key, Dimension::Time);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.field_correlation, v, key, kspan, c.diags)
            }
            "field_exponent" => {
                let v = c.expect_ratio(key, "field_exponent 0.5");
                set_once(&mut n.field_exponent, v, key, kspan, c.diags)
            }
            "field" => {
                let mut axes = Vec::new();
                for _ in 0..3 {
                    match non_negative(c.expect_quantity(key, Dimension::Field), key, c.diags) {
                        Some(q) => axes.push(q),
                        None => return,
                    }
                }
                if c.expect_literal(key, "at").is_none() {
                    return;
                }
                let Some(reference) = c.expect_quantity(key, Dimension::Field) else {
                    return;
                };
                if reference.value.value <= 0.0 {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::value::out_of_range",
                            "the field the field-dependent noise is given at must be above 0",
                        )
                        .label(reference.span, "at this field")
                        .help("give the rms at a field the instrument sees, like `at 11000 nT`"),
                    );
                    return;
                }
                let v = Spanned::new(
                    (
                        [axes[0].value, axes[1].value, axes[2].value],
                        reference.value,
                    ),
                    Span::new(axes[0].span.start, reference.span.end),
                );
                set_once(&mut n.field, Some(v), key, kspan, c.diags)
            }
            _ => {}
        },
    );
    n
}
