//! Mounting positions and the axis names they map.

use super::cursor::{Cursor, each_setting, one_of, set_once};
use super::keywords;
use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::suggest;
use crate::engine::frame::{CoilAxis, SensorAxis, SignedAxis};
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{AtomKind, Block};
use crate::syntax::units::Dimension;

pub(super) fn sensor_axis(name: &str) -> Option<SensorAxis> {
    Some(match name {
        "X_m" => SensorAxis::X,
        "Y_m" => SensorAxis::Y,
        "Z_m" => SensorAxis::Z,
        _ => return None,
    })
}

pub(super) fn coil_axis(name: &str) -> Option<CoilAxis> {
    Some(match name {
        "X_c" => CoilAxis::X,
        "Y_c" => CoilAxis::Y,
        "Z_c" => CoilAxis::Z,
        _ => return None,
    })
}

pub(super) fn bad_axis(diags: &mut Vec<Diagnostic>, name: &str, span: Span, sensor: bool) {
    let (known, what): (&[&str], _) = if sensor {
        (&["X_m", "Y_m", "Z_m"], "a sensor axis")
    } else {
        (&["X_c", "Y_c", "Z_c"], "a coil axis")
    };
    let help = match suggest(name, known.iter().copied()) {
        Some(s) => format!("did you mean `{s}`?"),
        None => format!("write {}", one_of(known)),
    };
    diags.push(
        Diagnostic::error(
            "camp::position::unknown_axis",
            format!("`{name}` is not {what}"),
        )
        .label(span, format!("expected {}", one_of(known)))
        .help(help),
    );
}

pub(super) fn lower_position(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Position> {
    let name = cur.expect_name("position", "a position name or number")?;
    let title = cur.optional_text();
    let block = cur.expect_block("position")?;
    let mut p = Position {
        name,
        title,
        equations: Vec::new(),
        rotation: None,
        turns: Vec::new(),
        elevation: None,
        azimuth: None,
        notes: Vec::new(),
        span,
    };
    for st in &block.statements {
        if matches!(
            st.atoms.first().map(|a| &a.kind),
            Some(AtomKind::Equation { .. })
        ) {
            for a in &st.atoms {
                let AtomKind::Equation { lhs, negative, rhs } = &a.kind else {
                    cur.diags.push(
                        Diagnostic::error("camp::syntax::unexpected_value", format!("expected another axis equation, found {}", a.kind.describe()))
                            .label(a.span, "not an axis equation")
                            .help("write the mapping on its own line, like `X_m = -Z_c, Y_m = Y_c, Z_m = X_c`"),
                    );
                    break;
                };
                let s = sensor_axis(&lhs.0);
                let k = coil_axis(&rhs.0);
                if s.is_none() {
                    bad_axis(cur.diags, &lhs.0, lhs.1, true);
                }
                if k.is_none() {
                    bad_axis(cur.diags, &rhs.0, rhs.1, false);
                }
                if let (Some(s), Some(k)) = (s, k) {
                    p.equations.push(Equation {
                        sensor: Spanned::new(s, lhs.1),
                        coil: Spanned::new(
                            SignedAxis {
                                negative: *negative,
                                axis: k,
                            },
                            rhs.1,
                        ),
                        span: a.span,
                    });
                }
            }
            if let Some(b) = &st.block {
                cur.diags.push(
                    Diagnostic::error(
                        "camp::syntax::unexpected_block",
                        "an axis mapping takes no block",
                    )
                    .label(
                        Span::new(b.span.start, b.span.start + 1),
                        "block not expected here",
                    )
                    .help("remove the braces"),
                );
            }
            continue;
        }
        let one = Block {
            statements: vec![st.clone()],
            span: st.span,
        };
        each_setting(
            &one,
            cur.diags,
            keywords::POSITION,
            "in a `position` block",
            |c, key, kspan| match key {
                "elevation" => {
                    let v = c.expect_quantity(key, Dimension::Angle);
                    if let Some(q) = &v
                        && !(-90.0..=90.0).contains(&q.value.value)
                    {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::value::out_of_range",
                                "an elevation lies between -90° and +90°",
                            )
                            .label(q.span, "out of range")
                            .help(
                                "the elevation of the thermal box is an angle from the horizontal",
                            ),
                        );
                    }
                    set_once(&mut p.elevation, v, key, kspan, c.diags)
                }
                "azimuth" => {
                    let v = c.expect_quantity(key, Dimension::Angle);
                    set_once(&mut p.azimuth, v, key, kspan, c.diags)
                }
                "rotation" => {
                    let v = lower_rotation(c, key, kspan);
                    set_once(&mut p.rotation, v, key, kspan, c.diags)
                }
                "turn" => p.turns.extend(lower_turn(c, key)),
                _ => p.notes.extend(c.expect_text(key)),
            },
        );
    }
    Some(p)
}

/// `rotation [r11, r12, r13, r21, r22, r23, r31, r32, r33]`: nine plain numbers, row by row.
pub(super) fn lower_rotation(
    c: &mut Cursor<'_, '_>,
    key: &str,
    kspan: Span,
) -> Option<Spanned<[f64; 9]>> {
    let (items, span) = c.expect_items(key)?;
    let mut values = Vec::new();
    for a in &items {
        match &a.kind {
            AtomKind::Number(n) if n.value.is_finite() && !n.plus_minus => values.push(n.value),
            other => {
                c.diags.push(
                    Diagnostic::error(
                        "camp::syntax::unexpected_value",
                        format!("expected a number of the rotation matrix, found {}", other.describe()),
                    )
                    .label(a.span, "not a plain number")
                    .help("write the nine direction cosines row by row, each row a sensor axis in coil coordinates: `rotation [1, 0, 0, 0, 0.99863, 0.05234, 0, -0.05234, 0.99863]`"),
                );
                return None;
            }
        }
    }
    let Ok(values) = <[f64; 9]>::try_from(values.as_slice()) else {
        c.diags.push(
            Diagnostic::error(
                "camp::position::bad_rotation",
                format!("a rotation has nine numbers, this one {}", values.len()),
            )
            .label(span, "not a 3 × 3 matrix")
            .help("write the nine direction cosines row by row, each row a sensor axis in coil coordinates"),
        );
        return None;
    };
    Some(Spanned::new(values, kspan.to(span)))
}

/// `turn 2.5 deg about X_m` (or about a coil axis).
pub(super) fn lower_turn(c: &mut Cursor<'_, '_>, key: &str) -> Option<Turn> {
    let angle = c.expect_quantity(key, Dimension::Angle)?;
    c.expect_literal(key, "about")?;
    let name = c.expect_name(key, "a sensor or coil axis")?;
    let about = match (sensor_axis(&name.value), coil_axis(&name.value)) {
        (Some(s), _) => TurnAxis::Sensor(s),
        (None, Some(k)) => TurnAxis::Coil(k),
        (None, None) => {
            let known = ["X_m", "Y_m", "Z_m", "X_c", "Y_c", "Z_c"];
            let help = match suggest(&name.value, known.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("write {}", one_of(&known)),
            };
            c.diags.push(
                Diagnostic::error(
                    "camp::position::unknown_axis",
                    format!("`{}` is not a sensor or coil axis", name.value),
                )
                .label(name.span, "turned about this")
                .help(help),
            );
            return None;
        }
    };
    Some(Turn {
        angle,
        about: Spanned::new(about, name.span),
    })
}
