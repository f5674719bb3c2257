//! The campaign header (`campaign { … }`): its title, document, parts, sources and phases.

use super::cursor::{Cursor, each_setting, set_once, word_of};
use super::keywords;
use crate::diagnostic::Diagnostic;
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::AtomKind;
use crate::syntax::units::{Dimension, Quantity};

pub(super) fn lower_header(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Header> {
    let title = cur.expect_text("campaign")?;
    let block = cur.expect_block("campaign")?;
    let mut h = Header {
        title,
        document: None,
        authors: Vec::new(),
        institute: Vec::new(),
        facility: None,
        facility_report: None,
        sensor: None,
        electronics: None,
        period: None,
        personnel: Vec::new(),
        supplies: Vec::new(),
        meta: Vec::new(),
        tempctrl: Vec::new(),
        notes: Vec::new(),
        source: Source::default(),
        file_naming: None,
        file_naming_unreadable: false,
        wording: None,
        calibration: None,
        span,
    };
    each_setting(
        block,
        cur.diags,
        keywords::CAMPAIGN,
        "in a `campaign` block",
        |c, key, kspan| match key {
            "document" => {
                if let Some(id) = c.expect_text(key) {
                    h.document = Some(Document {
                        id,
                        issue: None,
                        revision: None,
                        date: None,
                    });
                }
            }
            "issue" | "revision" | "date" => {
                let Some(doc) = h.document.as_mut() else {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::out_of_place",
                            format!("`{key}` belongs to a `document`"),
                        )
                        .label(kspan, "no `document` before it")
                        .help(format!("write `document \"ID\" {key} ...` on one line")),
                    );
                    c.abandon();
                    return;
                };
                match key {
                    "issue" => {
                        let v = c.expect_integer(key, "issue 1");
                        set_once(&mut doc.issue, v, key, kspan, c.diags)
                    }
                    "revision" => {
                        let v = c.expect_integer(key, "revision 1");
                        set_once(&mut doc.revision, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_date(key);
                        set_once(&mut doc.date, v, key, kspan, c.diags)
                    }
                }
            }
            "calibration" => {
                if let Some(id) = c.expect_text(key) {
                    h.calibration = Some(CalibrationRelease {
                        id,
                        version: None,
                        valid_from: None,
                        valid_to: None,
                    });
                }
            }
            "version" | "valid_from" | "valid_to" => {
                let Some(release) = h.calibration.as_mut() else {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::out_of_place",
                            format!("`{key}` belongs to a `calibration`"),
                        )
                        .label(kspan, "no `calibration` before it")
                        .help(format!("write `calibration \"ID\" {key} ...` on one line")),
                    );
                    c.abandon();
                    return;
                };
                match key {
                    "version" => {
                        let v = c.expect_integer(key, "version 1");
                        if let Some(v) = &v
                            && v.value < 1
                        {
                            c.diags.push(
                                Diagnostic::error(
                                    "camp::value::out_of_range",
                                    "a calibration's version is 1 or higher",
                                )
                                .label(v.span, "not a version")
                                .help("number the calibration's issues 1, 2, 3, …, each new one higher"),
                            );
                            return;
                        }
                        set_once(&mut release.version, v, key, kspan, c.diags)
                    }
                    "valid_from" => {
                        let v = c.expect_date(key);
                        set_once(&mut release.valid_from, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_date(key);
                        set_once(&mut release.valid_to, v, key, kspan, c.diags)
                    }
                }
                if let (Some(from), Some(to)) = (&release.valid_from, &release.valid_to)
                    && to.value < from.value
                {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::value::out_of_range",
                            "the calibration's validity ends before it starts",
                        )
                        .label(to.span, "valid_to")
                        .label(from.span, "valid_from")
                        .help("write the earlier date as valid_from"),
                    );
                }
            }
            "author" => h.authors.extend(c.expect_text(key)),
            "institute" => h.institute.extend(c.expect_text(key)),
            "facility" => {
                let v = c.expect_text(key);
                set_once(&mut h.facility, v, key, kspan, c.diags)
            }
            "report" => {
                let v = c.expect_text(key);
                set_once(&mut h.facility_report, v, key, kspan, c.diags)
            }
            "sensor" => {
                let v = c.expect_text(key);
                set_once(&mut h.sensor, v, key, kspan, c.diags)
            }
            "electronics" => {
                let v = c.expect_text(key);
                set_once(&mut h.electronics, v, key, kspan, c.diags)
            }
            "period" => {
                let from = c.expect_date(key);
                if from.is_none() {
                    return;
                }
                if c.expect_literal(key, "to").is_none() {
                    return;
                }
                let to = c.expect_date(key);
                if let (Some(from), Some(to)) = (from, to) {
                    if to.value < from.value {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::value::out_of_range",
                                "the period ends before it starts",
                            )
                            .label(to.span, "before the first day")
                            .label(from.span, "first day")
                            .help("write the earlier date first"),
                        );
                    }
                    h.period = Some((from, to));
                }
            }
            "person" => {
                if let Some(name) = c.expect_text(key) {
                    h.personnel.push(Person { name, role: None });
                }
            }
            "role" => {
                let role = c.expect_text(key);
                match h.personnel.last_mut() {
                    Some(p) => set_once(&mut p.role, role, key, kspan, c.diags),
                    None => {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::syntax::out_of_place",
                                "`role` belongs to a `person`",
                            )
                            .label(kspan, "no `person` before it")
                            .help("write `person \"Name\" role \"...\"` on one line"),
                        );
                    }
                }
            }
            "supply" => {
                if let Some(voltage) = c.expect_quantity(key, Dimension::Voltage) {
                    let current = c.expect_quantity(key, Dimension::Current);
                    h.supplies.push(Supply { voltage, current });
                }
            }
            "meta" => {
                let Some(k) = c.expect_name(key, "a key") else {
                    return;
                };
                let v = free_value(c, key);
                if let Some(value) = v {
                    h.meta.push(Setting { key: k, value });
                }
            }
            "tempctrl" => {
                let Some(mode) = c.expect_choice(key, &["heating", "cooling"]) else {
                    return;
                };
                let Some(block) = c.expect_block("tempctrl") else {
                    return;
                };
                let mut settings = Vec::new();
                for st in &block.statements {
                    let mut inner = Cursor::new(st, c.diags);
                    while !inner.at_end() {
                        let Some(k) = inner.expect_name("tempctrl", "a parameter name") else {
                            break;
                        };
                        match free_value(&mut inner, &k.value) {
                            Some(value) => settings.push(Setting { key: k, value }),
                            None => break,
                        }
                    }
                    inner.finish();
                }
                h.tempctrl.push(TempCtrl {
                    mode: Spanned::new(mode.value.to_owned(), mode.span),
                    settings,
                });
            }
            "note" => h.notes.extend(c.expect_text(key)),
            "file_names" => {
                let v = expect_naming(c, key);
                h.file_naming_unreadable |= v.is_none();
                set_once(&mut h.file_naming, v, key, kspan, c.diags)
            }
            "wording" => {
                let v = c.expect_choice(key, &["plain", "magnetsrode"]).map(|w| {
                    let wording = match w.value {
                        "magnetsrode" => crate::syntax::Wording::Magnetsrode,
                        _ => crate::syntax::Wording::Plain,
                    };
                    Spanned::new(wording, w.span)
                });
                set_once(&mut h.wording, v, key, kspan, c.diags)
            }
            "source" => {
                let Some(kind) = c.expect_choice(key, &["twin", "data"]) else {
                    return;
                };
                let p = c.expect_path(key);
                if kind.value == "twin" {
                    set_once(&mut h.source.twin, p, "source twin", kspan, c.diags);
                } else {
                    set_once(&mut h.source.data, p, "source data", kspan, c.diags);
                }
            }
            _ => {}
        },
    );
    Some(h)
}

/// A file-name pattern (`'mag_YYYYMMDD_hhmmss*'`) after `key`, checked.
pub(super) fn expect_naming(
    c: &mut Cursor<'_, '_>,
    key: &str,
) -> Option<Spanned<crate::syntax::FileNaming>> {
    let text = c.expect_path(key)?;
    match crate::syntax::FileNaming::parse(&text.value) {
        Ok(n) => Some(Spanned::new(n, text.span)),
        Err(why) => {
            c.diags.push(
                Diagnostic::error("camp::data::bad_naming", format!("cannot read the file-name pattern: {why}"))
                    .label(text.span, "this pattern")
                    .help("write the name with `YYYY` or `YY`, `MM`, `DD`, `hh`, `mm`, `ss` where it carries date and time and `*` for any characters, like 'mag_YYYYMMDD_hhmmss*.csv'"),
            );
            None
        }
    }
}

pub(super) fn free_value(c: &mut Cursor<'_, '_>, key: &str) -> Option<Spanned<FreeValue>> {
    let a = c.peek();
    let v = match a.map(|a| &a.kind) {
        Some(AtomKind::Text(t)) => FreeValue::Text(t.clone()),
        Some(AtomKind::Word(w)) => FreeValue::Word(w.clone()),
        Some(AtomKind::Quantity(n, u, _)) if n.value.is_finite() => FreeValue::Quantity(Quantity {
            value: n.value * u.to_base() + u.offset_to_base(),
            unit: *u,
        }),
        _ => {
            c.missing(
                key,
                "a value (free text, a word or a quantity)",
                &format!("{key} \"...\""),
            );
            return None;
        }
    };
    let span = a.map(|a| a.span).unwrap_or_default();
    c.pos += 1;
    Some(Spanned::new(v, span))
}

pub(super) fn lower_phases(c: &mut Cursor<'_, '_>, kspan: Span) -> Option<Phases> {
    let mut values: [Option<Spanned<i64>>; 3] = [None, None, None];
    let mut end = kspan.end;
    while let Some(a) = c.peek() {
        let Some(w) = word_of(a) else { break };
        let idx = match w {
            "x" | "X" => 0,
            "y" | "Y" => 1,
            "z" | "Z" => 2,
            _ => break,
        };
        c.pos += 1;
        let v = c.expect_integer("phase", "phase x 104 y 107 z 109")?;
        end = v.span.end;
        let name = ["x", "y", "z"][idx];
        set_once(
            &mut values[idx],
            Some(v),
            &format!("phase {name}"),
            a.span,
            c.diags,
        );
    }
    if values.iter().all(Option::is_none) {
        c.missing("phase", "an axis and a value", "phase x 104 y 107 z 109");
        return None;
    }
    Some(Phases {
        values,
        span: Span::new(kspan.start, end),
    })
}
