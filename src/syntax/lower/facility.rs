//! The `facility_uncertainty` block: the facility's own 1σ errors, each with its source.

use super::cursor::{Cursor, each_setting, set_once, word_of};
use super::instrument::non_negative;
use super::keywords;
use crate::diagnostic::Diagnostic;
use crate::syntax::campaign::{Declared, FacilityUncertainty};
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::AtomKind;
use crate::syntax::units::{Dimension, Quantity};

pub(super) fn lower_facility_uncertainty(
    cur: &mut Cursor<'_, '_>,
    span: Span,
) -> Option<FacilityUncertainty> {
    let block = cur.expect_block("facility_uncertainty")?;
    let mut f = FacilityUncertainty {
        coil_constant: None,
        coil_orthogonality: None,
        alignment: None,
        thermometer: None,
        timing: None,
        span,
    };
    each_setting(
        block,
        cur.diags,
        keywords::FACILITY_UNCERTAINTY,
        "in a `facility_uncertainty` block",
        |c, key, kspan| match key {
            "coil_constant" => {
                let v = per_axis(c, key, Dimension::Ratio).map(|v| declared(c, v));
                set_once(&mut f.coil_constant, v, key, kspan, c.diags)
            }
            "coil_orthogonality" => {
                let v = per_axis(c, key, Dimension::Angle).map(|v| declared(c, v));
                set_once(&mut f.coil_orthogonality, v, key, kspan, c.diags)
            }
            "alignment" => {
                let v = per_axis(c, key, Dimension::Angle).map(|v| declared(c, v));
                set_once(&mut f.alignment, v, key, kspan, c.diags)
            }
            "thermometer" => {
                // The thermometer's 1σ is a difference of temperatures: 0.1 K is 0.1 °C.
                let v = c.expect_difference(key, Dimension::Temperature);
                let v = non_negative(v, key, c.diags).map(|v| declared(c, v));
                set_once(&mut f.thermometer, v, key, kspan, c.diags)
            }
            "timing" => {
                let v = non_negative(c.expect_quantity(key, Dimension::Ratio), key, c.diags)
                    .map(|v| declared(c, v));
                set_once(&mut f.timing, v, key, kspan, c.diags)
            }
            _ => {
                // `source` and `assumed` belong after a value.
                c.diags.push(
                    Diagnostic::error(
                        "camp::syntax::unexpected_value",
                        format!("`{key}` says where the value before it comes from"),
                    )
                    .label(kspan, "no value before it on this line")
                    .help(format!(
                        "write it after the value it describes: `thermometer 0.1 °C {key} \"…\"`"
                    )),
                );
                c.abandon();
            }
        },
    );
    Some(f)
}

/// One value for all three axes, or three values (`x y z`, or the pairs `xy xz yz`).
fn per_axis(
    c: &mut Cursor<'_, '_>,
    key: &str,
    dimension: Dimension,
) -> Option<Spanned<[Quantity; 3]>> {
    let first = non_negative(c.expect_quantity(key, dimension), key, c.diags)?;
    let more = matches!(
        c.peek().map(|a| &a.kind),
        Some(AtomKind::Quantity(..) | AtomKind::Number(_))
    );
    if !more {
        return Some(Spanned::new([first.value; 3], first.span));
    }
    let second = non_negative(c.expect_quantity(key, dimension), key, c.diags)?;
    let third = non_negative(c.expect_quantity(key, dimension), key, c.diags)?;
    Some(Spanned::new(
        [first.value, second.value, third.value],
        Span::new(first.span.start, third.span.end),
    ))
}

/// `value` with the `source "…"` or `assumed "…"` that follows it, if one does.
fn declared<T>(c: &mut Cursor<'_, '_>, value: Spanned<T>) -> Spanned<Declared<T>> {
    let span = value.span;
    let mut out = Declared {
        value,
        source: None,
        assumed: false,
    };
    if let Some(word) = c.peek().and_then(word_of)
        && (word == "source" || word == "assumed")
    {
        c.bump();
        out.assumed = word == "assumed";
        out.source = c.expect_text(word);
    }
    let end = out.source.as_ref().map_or(span.end, |s| s.span.end);
    Spanned::new(out, Span::new(span.start, end))
}
