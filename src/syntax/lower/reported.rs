//! Lowering of a step's `reported { … }` block: the values its report section printed.

use super::cursor::Cursor;
use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::with_article;
use crate::syntax::reported::{
    Bound, Explanation, Printed, Reportable, Reported, Shape, find, reportable,
};
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{Atom, AtomKind, Block};
use crate::syntax::units::{Dimension, Unit};

/// Every line of the `reported` blocks of a step of `kind` (`linear`, `thermal offset`, …);
/// `order` is a thermal fit's polynomial order, which fixes the length of its rows.
pub(super) fn lower_reported(
    blocks: &[Block],
    kind: &str,
    order: usize,
    diags: &mut Vec<Diagnostic>,
) -> Vec<Reported> {
    let mut out: Vec<Reported> = Vec::new();
    let mut explained: Vec<(Spanned<String>, Explanation)> = Vec::new();
    let mut known: Vec<&str> = reportable(kind).map(|r| r.name).collect();
    known.push("explain");
    for block in blocks {
        for st in &block.statements {
            let mut c = Cursor::new(st, diags);
            let Some((key, kspan)) = c.expect_key() else {
                c.finish();
                continue;
            };
            if key == "explain" {
                if let Some(e) = read_explain(&mut c, kind, &known, &explained) {
                    explained.push(e);
                }
                c.finish();
                continue;
            }
            let Some(quantity) = find(kind, key) else {
                c.unknown_key(
                    key,
                    kspan,
                    &known,
                    &format!("in what {} step reports", with_article(kind)),
                );
                c.finish();
                continue;
            };
            let line = read_line(&mut c, quantity, order, st.span);
            c.finish();
            let Some(mut line) = line else { continue };
            line.quantity = Spanned::new(key.to_owned(), kspan);
            let again = out.iter().find(|r| {
                r.quantity.value == key
                    && r.at_hz.as_ref().map(|f| f.value) == line.at_hz.as_ref().map(|f| f.value)
            });
            if let Some(first) = again {
                let what = match &line.at_hz {
                    Some(f) => format!("the amplitudes at {} Hz are", f.value),
                    None => format!("`{key}` is"),
                };
                diags.push(
                    Diagnostic::error(
                        "camp::syntax::duplicate_setting",
                        format!("{what} reported twice"),
                    )
                    .label(line.span, "reported again here")
                    .label(first.span, "first reported here")
                    .help("give each printed value once"),
                );
                continue;
            }
            out.push(line);
        }
    }
    // `explain QUANTITY within B "why"` explains every line of the quantity that has no
    // explanation of its own.
    for (quantity, why) in &explained {
        let mut used = false;
        for line in out
            .iter_mut()
            .filter(|l| l.quantity.value == quantity.value)
        {
            used = true;
            if line.explanation.is_none() {
                line.explanation = Some(why.clone());
            }
        }
        if !used {
            diags.push(
                Diagnostic::error(
                    "camp::reported::shape",
                    format!("`explain {}` explains no reported value", quantity.value),
                )
                .label(quantity.span, "no line of the block reports this")
                .help("report the quantity's printed values, or remove the explanation"),
            );
        }
    }
    out
}

/// `explain QUANTITY within B "why"`: one explanation for every line of a quantity.
fn read_explain(
    c: &mut Cursor<'_, '_>,
    kind: &str,
    known: &[&str],
    explained: &[(Spanned<String>, Explanation)],
) -> Option<(Spanned<String>, Explanation)> {
    let name = c.expect_name("explain", "a reported quantity")?;
    let Some(quantity) = find(kind, &name.value) else {
        c.unknown_key(
            &name.value,
            name.span,
            &known[..known.len() - 1],
            &format!("in what {} step reports", with_article(kind)),
        );
        return None;
    };
    let why = match read_explanation(c, quantity, name.span) {
        Ok(Some(why)) => why,
        Ok(None) => {
            c.missing(
                "explain",
                "a bound and a text",
                &format!("explain {} within 5 % \"why it differs\"", name.value),
            );
            return None;
        }
        Err(()) => return None,
    };
    if let Some((first, _)) = explained.iter().find(|(q, _)| q.value == name.value) {
        c.diags.push(
            Diagnostic::error(
                "camp::syntax::duplicate_setting",
                format!("`{}` is explained twice", name.value),
            )
            .label(name.span, "explained again here")
            .label(first.span, "first explained here")
            .help("give one explanation per quantity; a line's own text overrides it"),
        );
        return None;
    }
    Some((name, why))
}

/// An explanation where the cursor stands: `within B "why"`, nothing (`Ok(None)`), or a
/// reported problem (`Err`): a text without a bound, a bound without a text, a bound that
/// measures something else than `quantity`.
fn read_explanation(
    c: &mut Cursor<'_, '_>,
    quantity: &Reportable,
    at: Span,
) -> Result<Option<Explanation>, ()> {
    let name = quantity.name;
    let example = bound_example(quantity);
    match c.peek().map(|a| (&a.kind, a.span)) {
        None => return Ok(None),
        Some((AtomKind::Text(_), tspan)) => {
            c.diags.push(
                Diagnostic::error(
                    "camp::reported::unbounded_explanation",
                    format!("the explanation of `{name}` says why, but not by how much"),
                )
                .label(tspan, "an explanation without a bound")
                .label(at, "for this quantity")
                .help(format!(
                    "an explanation is a claim the run checks: say how far the value may lie from the print, like `within {example} \"why\"` (or `within 5 % \"why\"`)"
                )),
            );
            c.pos = c.atoms.len();
            return Err(());
        }
        Some(_) if c.peek().and_then(super::cursor::word_of) == Some("within") => {
            c.pos += 1;
        }
        Some(_) => return Ok(None),
    }
    let Some(atom) = c.peek() else {
        c.missing(
            "within",
            "how far the value may differ",
            &format!("within {example} \"why\""),
        );
        return Err(());
    };
    let bound = match bound(atom, quantity) {
        Ok(b) => b,
        Err(d) => {
            c.diags.push(d);
            c.pos = c.atoms.len();
            return Err(());
        }
    };
    c.pos += 1;
    let Some(text) = c.optional_text() else {
        c.missing(
            "within",
            "a text after the bound, saying why the value differs",
            &format!("within {example} \"why\""),
        );
        return Err(());
    };
    Ok(Some(Explanation {
        text,
        bound: Spanned::new(bound, atom.span),
    }))
}

/// A bound as written: a bare number in the quantity's unit, a quantity of its dimension, or a
/// ratio of the printed value (`%`, `ppm`).
fn bound(atom: &Atom, quantity: &Reportable) -> Result<Bound, Diagnostic> {
    let name = quantity.name;
    let bad = |what: String| {
        Diagnostic::error(
            "camp::reported::bad_bound",
            format!("the bound of an explanation of `{name}` {what}"),
        )
        .label(atom.span, "this bound")
        .help(format!(
            "write a positive number in the quantity's unit, or a share of the printed value: `within {}` or `within 5 %`",
            bound_example(quantity)
        ))
    };
    let (value, unit) = match &atom.kind {
        AtomKind::Number(n) if !n.plus_minus => (n.value, None),
        AtomKind::Quantity(n, unit, _) if !n.plus_minus => (n.value, Some(*unit)),
        other => return Err(bad(format!("is {}, not a number", other.describe()))),
    };
    if !(value.is_finite() && value > 0.0) {
        return Err(bad("must be a positive number".to_owned()));
    }
    match unit {
        None => Ok(Bound::Absolute(value)),
        Some(u) if u.dimension() == Dimension::Ratio => Ok(Bound::Relative(value * u.to_base())),
        Some(u) if Some(u.dimension()) == quantity.dimension => {
            Ok(Bound::Absolute(value * u.to_base()))
        }
        Some(u) => Err(bad(format!(
            "is in `{u}`, a unit of {}, but `{name}` is {}",
            u.dimension().name(),
            quantity
                .dimension
                .map_or("a ratio or a coefficient", |d| d.describe())
        ))),
    }
}

/// A bound written as a campaign would write one for `quantity`.
fn bound_example(quantity: &Reportable) -> &'static str {
    match quantity.dimension {
        Some(Dimension::Field) => "0.02 enT",
        Some(Dimension::Angle) => "5 arcsec",
        Some(Dimension::Frequency) => "0.001 Hz",
        Some(Dimension::Temperature) => "0.1 °C",
        Some(Dimension::Time) => "1 s",
        _ => "2e-5",
    }
}

/// What one line holds after its keyword: its values by shape, then an explanation.
fn read_line(
    c: &mut Cursor<'_, '_>,
    quantity: &Reportable,
    order: usize,
    span: Span,
) -> Option<Reported> {
    let name = quantity.name;
    let mut values = Vec::new();
    let mut at_hz = None;
    let mut ok = true;
    let take = |atom: &Atom, dimension: Option<Dimension>, c: &mut Cursor<'_, '_>| match value(
        atom, name, dimension,
    ) {
        Ok(p) => Some(p),
        Err(d) => {
            c.diags.push(d);
            None
        }
    };
    match quantity.shape {
        Shape::Scalar | Shape::Axes | Shape::Amplitude => {
            if quantity.shape == Shape::Amplitude {
                let atom = c.peek();
                match atom.map(|a| value(a, name, Some(Dimension::Frequency))) {
                    Some(Ok(f)) => {
                        c.pos += 1;
                        at_hz = Some(f);
                    }
                    _ => {
                        c.missing(
                            name,
                            "the applied frequency, then the three amplitudes",
                            "amplitudes 1.000 Hz 2989.50 2910.35 2825.43",
                        );
                        return None;
                    }
                }
            }
            let count = if quantity.shape == Shape::Scalar {
                1
            } else {
                3
            };
            while let Some(a) = c.peek() {
                if matches!(a.kind, AtomKind::Text(_))
                    || super::cursor::word_of(a) == Some("within")
                {
                    break;
                }
                c.pos += 1;
                match take(a, quantity.dimension, c) {
                    Some(p) => values.push(p),
                    None => ok = false,
                }
            }
            if ok && values.len() != count {
                c.diags.push(shape_error(
                    quantity,
                    count_words(count),
                    values.len(),
                    span,
                ));
                ok = false;
            }
        }
        Shape::Matrix | Shape::Polynomials => {
            let columns = if quantity.shape == Shape::Matrix {
                3
            } else {
                order + 1
            };
            let mut rows = 0;
            while let Some(a) = c.peek() {
                let AtomKind::List(items) = &a.kind else {
                    break;
                };
                c.pos += 1;
                rows += 1;
                if items.len() != columns {
                    let expected = if quantity.shape == Shape::Matrix {
                        "3 values".to_owned()
                    } else {
                        format!("{columns} coefficients (the fit is of order {order})")
                    };
                    c.diags.push(
                        Diagnostic::error(
                            "camp::reported::shape",
                            format!(
                                "a row of `{name}` needs {expected}, this one has {}",
                                items.len()
                            ),
                        )
                        .label(a.span, "this row")
                        .help(row_help(quantity)),
                    );
                    ok = false;
                    continue;
                }
                for item in items {
                    match take(item, quantity.dimension, c) {
                        Some(p) => values.push(p),
                        None => ok = false,
                    }
                }
            }
            let extra = c
                .peek()
                .filter(|a| {
                    !matches!(a.kind, AtomKind::Text(_))
                        && super::cursor::word_of(a) != Some("within")
                })
                .map(|a| a.span);
            if ok && (rows != 3 || extra.is_some()) {
                let mut d = Diagnostic::error(
                    "camp::reported::shape",
                    format!("`{name}` needs three `[…]` rows, one per axis"),
                )
                .label(extra.unwrap_or(span), "not three rows")
                .help(row_help(quantity));
                if extra.is_some() {
                    d = d.label(span, format!("found {rows} rows, then another value"));
                }
                c.diags.push(d);
                c.pos = c.atoms.len();
                ok = false;
            }
        }
    }
    let explanation = match read_explanation(c, quantity, span) {
        Ok(e) => e,
        Err(()) => return None,
    };
    if let Some(a) = c.peek() {
        c.diags.push(
            Diagnostic::error(
                "camp::syntax::unexpected_value",
                format!("unexpected {} after the values", a.kind.describe()),
            )
            .label(a.span, "not expected here")
            .help("a line ends in at most one explanation: `within B \"why the value differs\"`"),
        );
        c.pos = c.atoms.len();
        return None;
    }
    ok.then(|| Reported {
        quantity: Spanned::new(name.to_owned(), span),
        at_hz,
        values,
        explanation,
        span,
    })
}

fn count_words(count: usize) -> &'static str {
    if count == 1 {
        "one value"
    } else {
        "three values, one per axis"
    }
}

fn shape_error(quantity: &Reportable, expected: &str, found: usize, span: Span) -> Diagnostic {
    let example = match (quantity.shape, quantity.dimension) {
        (Shape::Amplitude, _) => "amplitudes 1.000 Hz 2989.50 2910.35 2825.43".to_owned(),
        (Shape::Scalar, _) => format!("{} 16.6", quantity.name),
        (_, Some(Dimension::Angle)) => format!("{} +89°41′1″ +89°42′29″ +90°7′4″", quantity.name),
        _ => format!("{} 0.998496 0.999127 0.999074", quantity.name),
    };
    Diagnostic::error(
        "camp::reported::shape",
        format!("`{}` needs {expected}, found {found}", quantity.name),
    )
    .label(span, format!("{found} values"))
    .help(format!("write it like `{example}`"))
}

fn row_help(quantity: &Reportable) -> String {
    if quantity.shape == Shape::Matrix {
        format!(
            "write the matrix row by row, like `{} [1.0, 0.0, 0.0] [0.0, 1.0, 0.0] [0.0, 0.0, 1.0]`",
            quantity.name
        )
    } else {
        format!(
            "write one polynomial per axis, ascending coefficients, like `{} [9.98815e-1, -1.78666e-5] [9.99394e-1, -1.34155e-5] [9.99098e-1, -1.81212e-5]`",
            quantity.name
        )
    }
}

/// One printed value in the unit of its quantity: a bare number is in that unit already; a
/// number with a unit must measure what the quantity measures.
fn value(atom: &Atom, name: &str, dimension: Option<Dimension>) -> Result<Printed, Diagnostic> {
    let not_a_number = |what: &str| {
        let mut d = Diagnostic::error(
            "camp::syntax::expected_value",
            format!("`{name}` needs numbers as printed, found {what}"),
        )
        .label(atom.span, "not a number");
        d = match &atom.kind {
            AtomKind::Path(p) if p.contains('"') || p.contains('°') => d.help(
                "arcminutes and arcseconds are written with `′` and `″` (U+2032, U+2033): `+89°41′1″`",
            ),
            _ => d.help(format!("write it as the report prints it, like `{name} 0.998496`")),
        };
        d
    };
    match &atom.kind {
        AtomKind::Number(n) if !n.plus_minus && n.value.is_finite() => Ok(Printed {
            value: n.value,
            resolution: n.resolution,
            dms: false,
            span: atom.span,
            text: String::new(),
        }),
        AtomKind::Quantity(n, unit, uspan) if !n.plus_minus && n.value.is_finite() => {
            let Some(dimension) = dimension else {
                return Err(Diagnostic::error(
                    "camp::unit::wrong_dimension",
                    format!("`{name}` is a ratio or a coefficient and takes no unit"),
                )
                .label(*uspan, "no unit belongs here")
                .help("write the number as printed, without a unit"));
            };
            if unit.dimension() != dimension {
                return Err(Diagnostic::error(
                    "camp::unit::wrong_dimension",
                    format!(
                        "`{name}` is {}, but `{unit}` measures {}",
                        dimension.describe(),
                        unit.dimension().name()
                    ),
                )
                .label(*uspan, format!("a unit of {}", unit.dimension().name()))
                .help(format!(
                    "write it in {} or without a unit",
                    dimension.base_symbol()
                )));
            }
            // A `dms` tail is longer than the `°` of a plain degree.
            let dms = *unit == Unit::Degree && uspan.end - uspan.start > '°'.len_utf8();
            Ok(Printed {
                value: n.value * unit.to_base() + unit.offset_to_base(),
                resolution: n.resolution * unit.to_base(),
                dms,
                span: atom.span,
                text: String::new(),
            })
        }
        AtomKind::Number(_) | AtomKind::Quantity(..) => Err(not_a_number("a number with `±`")),
        other => Err(not_a_number(other.describe())),
    }
}

/// Takes the `reported { … }` blocks out of a step's block.
pub(super) fn split_reported(block: &Block, diags: &mut Vec<Diagnostic>) -> (Vec<Block>, Block) {
    let mut blocks = Vec::new();
    let rest = super::cursor::split_statements(block, diags, "reported", |c, _| {
        if let Some(b) = c.expect_block("reported") {
            blocks.push(b.clone());
        }
    });
    (blocks, rest)
}
