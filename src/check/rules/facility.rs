//! The `facility_uncertainty` block: each error says where it comes from, and is small enough
//! for its first-order propagation to hold.

use crate::diagnostic::Diagnostic;
use crate::syntax::{Campaign, Declared, Quantity, Span, Spanned};

/// The largest relative error (coil constant, time base) whose effect is propagated to first
/// order: 1 %, where the second order is 10⁻⁴ of the value.
const MAX_RELATIVE: f64 = 0.01;
/// The largest angle error (coil axes, alignment) propagated to first order: 1°.
const MAX_ANGLE_DEG: f64 = 1.0;
/// The largest thermometer error: 10 °C, beyond which no temperature step is resolved.
const MAX_THERMOMETER_C: f64 = 10.0;

/// Checks the campaign's facility declaration.
pub(super) fn check_facility(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let Some(f) = &c.facility_uncertainty else {
        return;
    };
    let vector = [
        (
            "coil_constant",
            &f.coil_constant,
            MAX_RELATIVE,
            "a relative error",
        ),
        (
            "coil_orthogonality",
            &f.coil_orthogonality,
            MAX_ANGLE_DEG,
            "an angle [deg]",
        ),
        ("alignment", &f.alignment, MAX_ANGLE_DEG, "an angle [deg]"),
    ];
    for (key, declared, limit, what) in vector {
        if let Some(d) = declared {
            source(key, d, diags);
            for q in &d.value.value.value {
                large(key, q, limit, what, d.value.value.span, diags);
            }
        }
    }
    let scalar = [
        (
            "thermometer",
            &f.thermometer,
            MAX_THERMOMETER_C,
            "a temperature [°C]",
        ),
        ("timing", &f.timing, MAX_RELATIVE, "a relative error"),
    ];
    for (key, declared, limit, what) in scalar {
        if let Some(d) = declared {
            source(key, d, diags);
            large(
                key,
                &d.value.value.value,
                limit,
                what,
                d.value.value.span,
                diags,
            );
        }
    }
}

/// Warns of an error that does not say where it comes from.
fn source<T>(key: &str, d: &Spanned<Declared<T>>, diags: &mut Vec<Diagnostic>) {
    if d.value.source.is_none() {
        diags.push(
            Diagnostic::warning(
                "camp::facility::no_source",
                format!("the facility's `{key}` does not say where it comes from"),
            )
            .label(d.span, "a 1σ without its source")
            .help(format!(
                "end the line with `source \"…\"` (the facility's report or certificate), or \
                 `assumed \"…\"` for a figure taken from a facility of its class: `{key} … \
                 assumed \"Merayo et al. 2000\"`"
            )),
        );
    }
}

/// An error too large for its first-order propagation.
fn large(key: &str, q: &Quantity, limit: f64, what: &str, span: Span, diags: &mut Vec<Diagnostic>) {
    if q.value > limit {
        diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!(
                    "the facility's `{key}` 1σ of {} is too large to propagate",
                    q.value
                ),
            )
            .label(span, format!("at most {limit} as {what}"))
            .help(
                "a facility error this large is not a calibration's: the systematic part is \
                 propagated to first order, which holds for coil constants to 1 %, angles to 1° \
                 and thermometers to 10 °C",
            ),
        );
    }
}
