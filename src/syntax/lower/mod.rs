//! Lowering: the untyped statement tree to the typed [`Campaign`].
//!
//! Every line is read as a sequence of settings, `key value... key value...`; each block kind
//! knows its keys and what values each key takes. Problems are collected, never fatal: an
//! unknown key or a value of the wrong kind is reported and the rest of that line skipped, and
//! lowering carries on with the next line, so one run reports every problem of the file.
//!
//! Naming: `expect_*` methods of `Cursor` consume a value or report that it is missing;
//! `lower_*` functions turn one kind of block into its typed node.

use super::campaign::*;
use super::span::Span;
use super::tree::Statement;
use crate::diagnostic::Diagnostic;
use cursor::Cursor;
use day::lower_day;
use facility::lower_facility_uncertainty;
use header::lower_header;
use instrument::lower_instrument;
use position::lower_position;
use program::lower_program;
use step::{lower_linear_settings, lower_step};

mod cursor;
mod day;
mod facility;
mod header;
mod instrument;
pub mod keywords;
mod position;
mod program;
mod quantity;
mod reported;
mod step;

/// Lowers the top-level statements of a file; problems are appended to `diags`.
pub fn lower(statements: &[Statement], diags: &mut Vec<Diagnostic>) -> Campaign {
    let mut c = Campaign::default();
    let mut header_span: Option<Span> = None;
    let mut instrument_span: Option<Span> = None;
    let mut facility_span: Option<Span> = None;
    for st in statements {
        let mut cur = Cursor::new(st, diags);
        let Some((key, kspan)) = cur.expect_key() else {
            continue;
        };
        match key {
            "campaign" => {
                if let Some(prev) = header_span {
                    cur.diags.push(duplicate_block("campaign", prev, kspan));
                }
                header_span.get_or_insert(kspan);
                let h = lower_header(&mut cur, st.span);
                if c.header.is_none() {
                    c.header = h;
                }
            }
            "instrument" => {
                if let Some(prev) = instrument_span {
                    cur.diags.push(duplicate_block("instrument", prev, kspan));
                }
                instrument_span.get_or_insert(kspan);
                let i = lower_instrument(&mut cur, st.span);
                if c.instrument.is_none() {
                    c.instrument = i;
                }
            }
            "facility_uncertainty" => {
                if let Some(prev) = facility_span {
                    cur.diags
                        .push(duplicate_block("facility_uncertainty", prev, kspan));
                }
                facility_span.get_or_insert(kspan);
                let f = lower_facility_uncertainty(&mut cur, st.span);
                if c.facility_uncertainty.is_none() {
                    c.facility_uncertainty = f;
                }
            }
            "position" => {
                if let Some(p) = lower_position(&mut cur, st.span) {
                    c.positions.push(p);
                }
            }
            "program" => {
                if let Some(p) = lower_program(&mut cur, st.span) {
                    c.programs.push(p);
                }
            }
            "day" => {
                if let Some(d) = lower_day(&mut cur, st.span) {
                    c.days.push(d);
                }
            }
            "defaults" => {
                if cur.expect_literal("defaults", "linear").is_some()
                    && let Some(block) = cur.expect_block("defaults linear")
                {
                    let s = lower_linear_settings(block, cur.diags, false);
                    if c.linear_defaults.is_some() {
                        cur.diags.push(
                            Diagnostic::error(
                                "camp::name::duplicate",
                                "`defaults linear` is declared twice",
                            )
                            .label(kspan, "declared again here")
                            .help("merge the two blocks into one"),
                        );
                    } else {
                        c.linear_defaults = Some(s);
                    }
                }
            }
            "linear" | "offset" | "frequency" | "thermal" => {
                if let Some(s) = lower_step(&mut cur, key, st.span) {
                    c.steps.push(s);
                }
            }
            other => {
                cur.unknown_key(
                    other,
                    kspan,
                    keywords::TOP,
                    "at the top level of a campaign",
                );
                c.unknown_statements.push(st.span);
                continue;
            }
        }
        cur.finish();
    }
    c
}

fn duplicate_block(what: &str, first: Span, again: Span) -> Diagnostic {
    Diagnostic::error(
        "camp::name::duplicate",
        format!("a campaign has one `{what}` block, this is a second"),
    )
    .label(again, "second block")
    .label(first, "first block")
    .help("merge the two blocks into one")
}
