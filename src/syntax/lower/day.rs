//! Days and the rows of their data tables.

use super::cursor::{Cursor, set_once, word_of};
use super::header::lower_phases;
use super::keywords;
use crate::diagnostic::Diagnostic;
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{Block, TimeOfDay};
use crate::syntax::units::Dimension;

pub(super) fn lower_day(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Day> {
    let date = cur.expect_date("day")?;
    let block = cur.expect_block("day")?;
    let mut d = Day {
        date,
        events: Vec::new(),
        rows: Vec::new(),
        unreadable_rows: Vec::new(),
        span,
    };
    for st in &block.statements {
        let mut c = Cursor::new(st, cur.diags);
        let mut time: Option<Spanned<TimeOfDay>> = None;
        while !c.at_end() {
            let Some((key, kspan)) = c.expect_key() else {
                break;
            };
            let kind = match key {
                "at" => {
                    let t = c.expect_time(key);
                    set_once(&mut time, t, key, kspan, c.diags);
                    continue;
                }
                "note" => c.expect_text(key).map(EventKind::Note),
                "section" => c.expect_text(key).map(|heading| {
                    let mut paragraphs = Vec::new();
                    while let Some(text) = c.optional_text() {
                        paragraphs.push(text);
                    }
                    EventKind::Section(ReportSection {
                        heading,
                        paragraphs,
                    })
                }),
                "thermistors" => {
                    let mut readings = Vec::new();
                    while let Some(a) = c.peek() {
                        let Some(w) = word_of(a) else { break };
                        if keywords::DAY.contains(&w) {
                            break;
                        }
                        c.pos += 1;
                        let Some(v) = c.expect_quantity(key, Dimension::Temperature) else {
                            break;
                        };
                        readings.push(Reading {
                            channel: Spanned::new(w.to_owned(), a.span),
                            value: v,
                        });
                    }
                    if readings.is_empty() && !c.abandoned {
                        c.missing(
                            key,
                            "a channel and a temperature",
                            "thermistors T59 16.6 °C",
                        );
                    }
                    Some(EventKind::Readings(readings))
                }
                "target" => {
                    if c.peek().and_then(word_of) == Some("off") {
                        let s = c.bump().map_or(kspan, |a| kspan.to(a.span));
                        Some(EventKind::TargetOff(s))
                    } else {
                        c.expect_quantity(key, Dimension::Temperature)
                            .map(EventKind::Target)
                    }
                }
                "phase" => {
                    if c.peek().and_then(word_of) == Some("default") {
                        let s = c.bump().map_or(kspan, |a| kspan.to(a.span));
                        Some(EventKind::Phase(PhaseChange::Default(s)))
                    } else {
                        lower_phases(&mut c, kspan).map(|p| EventKind::Phase(PhaseChange::Set(p)))
                    }
                }
                "position" => c.expect_name(key, "a position").map(EventKind::Position),
                "data" => {
                    let (naming, unreadable) = if c.peek().and_then(word_of) == Some("names") {
                        c.pos += 1;
                        let n = super::header::expect_naming(&mut c, "data names");
                        let unreadable = n.is_none();
                        (n, unreadable)
                    } else {
                        (None, false)
                    };
                    if let Some(b) = c.expect_block(key) {
                        let first = d.rows.len();
                        lower_rows(b, c.diags, &mut d.rows, &mut d.unreadable_rows);
                        for row in &mut d.rows[first..] {
                            row.naming.clone_from(&naming);
                            row.naming_unreadable = unreadable;
                        }
                    }
                    None
                }
                other => {
                    c.unknown_key(other, kspan, keywords::DAY, "in a `day` block");
                    break;
                }
            };
            if let Some(kind) = kind {
                d.events.push(Event {
                    time: time.clone(),
                    kind,
                    span: st.span,
                });
            }
        }
        c.finish();
    }
    Some(d)
}

pub(super) fn lower_rows(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
    rows: &mut Vec<Row>,
    unreadable: &mut Vec<String>,
) {
    for st in &block.statements {
        let mut c = Cursor::new(st, diags);
        let Some(file) = c.expect_row_file() else {
            c.finish();
            continue;
        };
        let Some(program) = c.expect_row_program(&file) else {
            unreadable.push(file.value);
            c.finish();
            continue;
        };
        let mut row = Row {
            file,
            program,
            remark: None,
            position: None,
            assumed: None,
            no_data: None,
            at: None,
            naming: None,
            naming_unreadable: false,
            span: st.span,
        };
        row.remark = c.optional_text();
        while !c.at_end() {
            let Some((key, kspan)) = c.expect_key() else {
                break;
            };
            match key {
                "position" => {
                    let v = c.expect_name(key, "a position");
                    set_once(&mut row.position, v, key, kspan, c.diags)
                }
                "assumed" => {
                    let v = c.expect_text(key);
                    set_once(&mut row.assumed, v, key, kspan, c.diags)
                }
                "no_data" => {
                    let v = c.expect_text(key);
                    set_once(&mut row.no_data, v, key, kspan, c.diags)
                }
                "at" => {
                    let v = c.expect_time(key);
                    set_once(&mut row.at, v, key, kspan, c.diags)
                }
                other => {
                    c.unknown_key(other, kspan, keywords::DATA_ROW, "in a data row");
                    break;
                }
            }
        }
        c.finish();
        rows.push(row);
    }
}
