//! Quantities as a statement writes them: a number with its unit, checked against the
//! dimension a setting needs and the physical range of that dimension, with the example and
//! the unit hint a diagnostic offers.

use crate::diagnostic::Diagnostic;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{Atom, AtomKind};
use crate::syntax::units::{Dimension, Quantity, Unit};

pub(super) fn example_of(dim: Dimension) -> &'static str {
    match dim {
        Dimension::Field => "11000 nT",
        Dimension::Conversion => "1.0 nT/count",
        Dimension::Temperature => "-10 °C",
        Dimension::Time => "25 s",
        Dimension::Frequency => "10 Hz",
        Dimension::Angle => "180 deg",
        Dimension::Voltage => "5 V",
        Dimension::Current => "0.0678 A",
        Dimension::Ratio => "100 ppm",
    }
}

/// Words people write for units the grammar does not know, and what they meant.
pub(super) fn unit_hint(w: &str) -> Option<&'static str> {
    Some(match w {
        "sec" | "secs" | "seconds" | "second" => "s",
        "msec" | "msecs" | "millisecond" | "milliseconds" => "ms",
        "mins" | "minute" | "minutes" => "min",
        "hr" | "hrs" | "hours" | "hour" => "h",
        "hz" | "HZ" | "kHz" => "Hz",
        "nt" | "NT" | "nanotesla" => "nT",
        "C" | "celsius" | "K" => "°C",
        "degree" | "degrees" | "rad" => "deg",
        "mV" | "volt" | "volts" => "V",
        "mA" | "amp" | "amps" => "A",
        _ => return None,
    })
}

pub(super) enum QuantityResult {
    Ok(Spanned<Quantity>),
    Reported,
    Missing,
}

pub(super) fn quantity_of(
    atom: Option<&Atom>,
    key: &str,
    dim: Dimension,
    diags: &mut Vec<Diagnostic>,
    _end: Span,
) -> QuantityResult {
    let Some(a) = atom else {
        return QuantityResult::Missing;
    };
    match &a.kind {
        AtomKind::Quantity(n, unit, uspan) => {
            if unit.dimension() != dim {
                diags.push(
                    Diagnostic::error(
                        "camp::unit::wrong_dimension",
                        format!(
                            "`{key}` needs {}, but `{unit}` measures {}",
                            dim.describe(),
                            unit.dimension().name()
                        ),
                    )
                    .label(
                        *uspan,
                        format!(
                            "a unit of {}, not of {}",
                            unit.dimension().name(),
                            dim.name()
                        ),
                    )
                    .help(format!("write it like `{key} {}`", example_of(dim))),
                );
                return QuantityResult::Reported;
            }
            if !n.value.is_finite() {
                diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "this number is too large to be a measurement",
                    )
                    .label(a.span, "not a finite number")
                    .help("check the exponent"),
                );
                return QuantityResult::Reported;
            }
            let value = n.value * unit.to_base() + unit.offset_to_base();
            if let Some(d) = range_problem(key, dim, *unit, value, a.span) {
                diags.push(d);
                return QuantityResult::Reported;
            }
            QuantityResult::Ok(Spanned::new(Quantity { value, unit: *unit }, a.span))
        }
        AtomKind::Number(n) => {
            diags.push(
                Diagnostic::error(
                    "camp::unit::missing",
                    format!(
                        "`{key}` needs {}, but this number has no unit",
                        dim.describe()
                    ),
                )
                .label(a.span, "no unit")
                .help(format!(
                    "write it with its unit, like `{key} {}`",
                    example_of(dim)
                )),
            );
            let _ = n;
            QuantityResult::Reported
        }
        _ => QuantityResult::Missing,
    }
}

pub(super) fn range_problem(
    key: &str,
    dim: Dimension,
    unit: Unit,
    value: f64,
    span: Span,
) -> Option<Diagnostic> {
    match dim {
        Dimension::Temperature
            if matches!(unit, Unit::Celsius | Unit::Kelvin) && value < -273.15 =>
        {
            let written = (value - unit.offset_to_base()) / unit.to_base();
            Some(
                Diagnostic::error(
                    "camp::value::below_absolute_zero",
                    format!("{written} {unit} is below absolute zero"),
                )
                .label(span, "colder than 0 K (−273.15 °C)")
                .help("check the sign and the unit (°C or K)"),
            )
        }
        Dimension::Time if value < 0.0 => Some(
            Diagnostic::error(
                "camp::value::negative_duration",
                format!("`{key}` cannot be negative"),
            )
            .label(span, "a negative duration")
            .help("durations are zero or more; remove the sign"),
        ),
        Dimension::Frequency if value <= 0.0 => Some(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!("`{key}` must be a positive frequency"),
            )
            .label(span, "zero or negative")
            .help("frequencies are greater than 0 Hz"),
        ),
        // A negative size of a count would turn the sensor's axis round, zero would erase it.
        Dimension::Conversion if value <= 0.0 => Some(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!("`{key}` must be a positive size of one count"),
            )
            .label(span, "zero or negative")
            .help("a conversion is the engineering nT of one ADC count, like `1.0 nT/count`"),
        ),
        _ => None,
    }
}
