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
                _ => p.notes.extend(c.expect_text(key)),
            },
        );
    }
    Some(p)
}
