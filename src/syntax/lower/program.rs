//! Field programs (`.MAG`): linearity (levels on axes, or field vectors), offset, zero-field
//! and frequency programs.

use super::cursor::{
    Cursor, QuantityResult, each_setting, name_of, quantity_of, set_once, word_of,
};
use super::keywords;
use super::position::{bad_axis, coil_axis};
use crate::diagnostic::Diagnostic;
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::AtomKind;
use crate::syntax::units::Dimension;

pub(super) fn lower_program(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Program> {
    let name = cur.expect_name(
        "program",
        "the configuration file name, like `LIN11000XYZ.MAG`",
    )?;
    let kind = cur.expect_choice(
        "program",
        &["linearity", "offset", "zero_field", "frequency"],
    )?;
    let k = match kind.value {
        "linearity" => ProgramKind::Linearity,
        "offset" => ProgramKind::Offset,
        "zero_field" => ProgramKind::ZeroField,
        _ => ProgramKind::Frequency,
    };
    let mut p = Program {
        name,
        kind: Spanned::new(k, kind.span),
        axes: Vec::new(),
        levels: None,
        dwell: None,
        zero_between: None,
        vectors: Vec::new(),
        visits: Vec::new(),
        axis: None,
        peak_to_peak: None,
        frequencies: Vec::new(),
        notes: Vec::new(),
        span,
    };
    if cur.block.is_none() && k == ProgramKind::ZeroField {
        return Some(p);
    }
    let block = cur.expect_block("program")?;
    let keys: &[&str] = match k {
        ProgramKind::Linearity => keywords::PROGRAM_LINEARITY,
        ProgramKind::Offset => keywords::PROGRAM_OFFSET,
        ProgramKind::ZeroField => keywords::PROGRAM_ZERO_FIELD,
        ProgramKind::Frequency => keywords::PROGRAM_FREQUENCY,
    };
    let place = format!("in a `{}` program", k.keyword());
    each_setting(block, cur.diags, keys, &place, |c, key, kspan| match key {
        "axes" => {
            while let Some(a) = c.peek() {
                let Some(w) = word_of(a) else { break };
                if keys.contains(&w) {
                    break;
                }
                c.pos += 1;
                match coil_axis(w) {
                    Some(ax) => p.axes.push(Spanned::new(ax, a.span)),
                    None => bad_axis(c.diags, w, a.span, false),
                }
            }
            if p.axes.is_empty() {
                c.missing(key, "coil axes", "axes X_c Y_c Z_c");
            }
        }
        "levels" if matches!(c.peek().map(|a| &a.kind), Some(AtomKind::List(_))) => {
            let Some((items, list_span)) = c.expect_items(key) else {
                return;
            };
            let mut levels = Vec::new();
            for a in items {
                let both = matches!(&a.kind, AtomKind::Quantity(n, ..) if n.plus_minus);
                match quantity_of(Some(a), key, Dimension::Field, c.diags, a.span) {
                    QuantityResult::Ok(q) => {
                        levels.push(Spanned::new((q.value, both), q.span));
                    }
                    _ if !matches!(a.kind, AtomKind::Quantity(..) | AtomKind::Number(_)) => {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::syntax::unexpected_value",
                                format!("expected a field level, found {}", a.kind.describe()),
                            )
                            .label(a.span, "not a field")
                            .help("list the levels with their unit, in the order played, like `[±1000 nT, 2500 nT, -4000 nT]`"),
                        );
                    }
                    _ => {}
                }
            }
            if levels.is_empty() {
                c.missing(key, "field levels", "levels [±1000 nT, 2500 nT, -4000 nT]");
                return;
            }
            if levels.len() > crate::engine::limits::MAX_PROGRAM_STEPS {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        format!(
                            "these levels make more than {} steps",
                            crate::engine::limits::MAX_PROGRAM_STEPS
                        ),
                    )
                    .label(list_span, "too many levels")
                    .help("a facility program has at most a few hundred steps"),
                );
                return;
            }
            let levels = Levels {
                kind: LevelsKind::List(levels),
                both_signs: false,
                span: kspan.to(list_span),
            };
            set_levels(&mut p.levels, levels, kspan, c.diags);
        }
        "levels" => {
            let Some(from) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            let both = matches!(c.atoms.get(c.pos - 1).map(|a| &a.kind), Some(AtomKind::Quantity(n, ..)) if n.plus_minus);
            if c.expect_literal(key, "to").is_none() {
                return;
            }
            let Some(to) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            if c.expect_literal(key, "step").is_none() {
                return;
            }
            let Some(step) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            if step.value.value <= 0.0 {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "the step between levels must be positive",
                    )
                    .label(step.span, "zero or negative")
                    .help("write the step as a positive field, like `step 2000 nT`"),
                );
            } else if to.value.value < from.value.value {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "the levels end below where they start",
                    )
                    .label(to.span, "smaller than the first level")
                    .label(from.span, "first level")
                    .help("write the smaller magnitude first"),
                );
            } else if (to.value.value - from.value.value) / step.value.value > 1e5 {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "these levels make more than 100000 steps",
                    )
                    .label(step.span, "too small a step")
                    .help("a facility program has at most a few hundred steps"),
                );
            }
            let span = kspan.to(step.span);
            let levels = Levels {
                kind: LevelsKind::Range { from, to, step },
                both_signs: both,
                span,
            };
            set_levels(&mut p.levels, levels, kspan, c.diags);
        }
        "vector" => {
            let mut field_nt = [0.0; 3];
            for component in &mut field_nt {
                let Some(q) = c.expect_quantity(key, Dimension::Field) else {
                    return;
                };
                *component = q.value.value;
            }
            let span = kspan.to(c.atoms[c.pos - 1].span);
            push_vectors(&mut p.vectors, &[field_nt], span, c.diags);
        }
        "rotate" => {
            if let Some((vectors, span)) = rotate(c, kspan) {
                push_vectors(&mut p.vectors, &vectors, span, c.diags);
            }
        }
        "dwell" => {
            let v = c.expect_quantity(key, Dimension::Time);
            set_once(&mut p.dwell, v, key, kspan, c.diags)
        }
        "zero" => {
            if let Some(s) = c.expect_literal(key, "between") {
                p.zero_between = Some(kspan.to(s));
            }
        }
        "visit" => {
            let Some((items, _)) = c.expect_items(key) else {
                return;
            };
            for a in items {
                match name_of(a) {
                    Some(n) => p.visits.push(Spanned::new(n, a.span)),
                    None => c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::unexpected_value",
                            format!("expected a position, found {}", a.kind.describe()),
                        )
                        .label(a.span, "not a position name")
                        .help("list the positions by name, like `visit 1, 2, 3, 4`"),
                    ),
                }
            }
        }
        "axis" => {
            let Some(n) = c.expect_name(key, "a coil axis") else {
                return;
            };
            match coil_axis(&n.value) {
                Some(ax) => set_once(
                    &mut p.axis,
                    Some(Spanned::new(ax, n.span)),
                    key,
                    kspan,
                    c.diags,
                ),
                None => bad_axis(c.diags, &n.value, n.span, false),
            }
        }
        "peak_to_peak" => {
            let v = c.expect_quantity(key, Dimension::Field);
            set_once(&mut p.peak_to_peak, v, key, kspan, c.diags)
        }
        "frequencies" => {
            let Some((items, _)) = c.expect_items(key) else {
                return;
            };
            for a in items {
                if let QuantityResult::Ok(q) =
                    quantity_of(Some(a), key, Dimension::Frequency, c.diags, a.span)
                {
                    p.frequencies.push(q);
                } else if !matches!(a.kind, AtomKind::Quantity(..) | AtomKind::Number(_)) {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::unexpected_value",
                            format!("expected a frequency, found {}", a.kind.describe()),
                        )
                        .label(a.span, "not a frequency")
                        .help("list frequencies with their unit, like `[1000 Hz, 794 Hz]`"),
                    );
                }
            }
        }
        _ => p.notes.extend(c.expect_text(key)),
    });
    Some(p)
}

/// Sets a program's levels once; a second `levels` is reported.
fn set_levels(
    slot: &mut Option<Levels>,
    levels: Levels,
    key_span: Span,
    diags: &mut Vec<Diagnostic>,
) {
    if slot.is_some() {
        diags.push(
            Diagnostic::error("camp::syntax::duplicate_setting", "`levels` is set twice")
                .label(key_span, "set again here")
                .help("remove one of them"),
        );
    } else {
        *slot = Some(levels);
    }
}

/// `rotate 2000 nT in X_c Y_c step 30 deg`: a field of one magnitude turned in the plane of
/// two coil axes, from the first towards the second, one direction per step through a full
/// turn (0°, 30°, …, 330°), each held like a level. Its directions as vectors \[nT\].
fn rotate(c: &mut Cursor<'_, '_>, key_span: Span) -> Option<(Vec<[f64; 3]>, Span)> {
    let key = "rotate";
    let magnitude = c.expect_quantity(key, Dimension::Field)?;
    c.expect_literal(key, "in")?;
    let mut axes = Vec::new();
    for _ in 0..2 {
        let n = c.expect_name(key, "a coil axis, like `X_c`")?;
        match coil_axis(&n.value) {
            Some(a) => axes.push(Spanned::new(a, n.span)),
            None => {
                bad_axis(c.diags, &n.value, n.span, false);
                return None;
            }
        }
    }
    c.expect_literal(key, "step")?;
    let step = c.expect_quantity(key, Dimension::Angle)?;
    let span = key_span.to(step.span);
    if axes[0].value == axes[1].value {
        c.diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                "a field turns in the plane of two different coil axes",
            )
            .label(axes[0].span.to(axes[1].span), "the same axis twice")
            .help("name the plane by two axes, like `rotate 2000 nT in X_c Y_c step 30 deg`"),
        );
        return None;
    }
    let step_deg = step.value.value;
    if !(step_deg > 0.0 && step_deg <= 180.0) {
        c.diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                "the step of a turning field must be more than 0° and at most 180°",
            )
            .label(step.span, "no turn in steps of this")
            .help("turn in steps that divide the circle, like `step 30 deg`"),
        );
        return None;
    }
    if magnitude.value.value <= 0.0 {
        c.diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                "a turning field's magnitude must be positive",
            )
            .label(magnitude.span, "zero or negative")
            .help("give the field's magnitude, like `rotate 2000 nT in X_c Y_c step 30 deg`"),
        );
        return None;
    }
    // Every direction below a full turn, to a microdegree (12 of 30°, not 13).
    let count = ((360.0 - 1e-6) / step_deg).floor() as usize + 1;
    let (first, second) = (axes[0].value.index(), axes[1].value.index());
    let vectors = (0..count)
        .map(|k| {
            let angle = (k as f64 * step_deg).to_radians();
            let mut field = [0.0; 3];
            field[first] = magnitude.value.value * angle.cos();
            field[second] = magnitude.value.value * angle.sin();
            // cos 90° is 6e-17, not 0: a component the turn does not reach is exactly zero.
            field.map(|v| {
                if v.abs() < 1e-9 * magnitude.value.value {
                    0.0
                } else {
                    v
                }
            })
        })
        .collect();
    Some((vectors, span))
}

/// Adds a program's field vectors, refusing more than any program plays.
fn push_vectors(
    slot: &mut Vec<Spanned<[f64; 3]>>,
    vectors: &[[f64; 3]],
    span: Span,
    diags: &mut Vec<Diagnostic>,
) {
    if slot.len() + vectors.len() > crate::engine::limits::MAX_PROGRAM_STEPS {
        diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!(
                    "these field vectors make more than {} steps",
                    crate::engine::limits::MAX_PROGRAM_STEPS
                ),
            )
            .label(span, "too many vectors")
            .help("a facility program has at most a few hundred steps"),
        );
        return;
    }
    slot.extend(vectors.iter().map(|v| Spanned::new(*v, span)));
}
