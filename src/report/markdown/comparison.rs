//! The chapter that sets the run beside the printed report: how many printed values it
//! reproduces within their tolerance, counted apart by what the reproduction owes to the print
//! (the free ones first), the largest deviations, and why the campaign expects each value that
//! lies outside, with the bound its explanation claims.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::common::{cell, code};
use crate::report::format::precise;
use crate::results::Results;
use crate::results::comparison::{ComparisonEntry, Outcome, Provenance, Tally, tally};

/// How many of the largest deviations the chapter lists one by one.
const WORST_LISTED: usize = 12;

/// A number of a deviation, in the printed value's precision and two more digits.
fn shown(entry: &ComparisonEntry, value: f64) -> String {
    let decimals = (-(2.0 * entry.half_last_digit).log10()).round().max(0.0) as usize + 2;
    precise(value, decimals)
}

/// The quantity as a reader finds it in the section: its name, and for an amplitude the
/// frequency.
fn quantity(entry: &ComparisonEntry) -> String {
    match entry.at_hz {
        Some(f) => format!("{} at {f} Hz", entry.quantity),
        None => entry.quantity.clone(),
    }
}

/// The one-line summary for the report's opening, or nothing without printed values.
pub(super) fn summary_line(results: &Results, chapter: &str) -> Option<String> {
    if results.comparison.is_empty() {
        return None;
    }
    let t = tally(&results.comparison);
    let free = tally(
        results
            .comparison
            .iter()
            .filter(|e| e.provenance == Provenance::Free),
    );
    Some(format!(
        "**Comparison with the printed report** (chapter {chapter}): of {} printed values, {} are reproduced within their tolerance and {} lie outside it within the bound of an explanation; {} lie outside it unexplained{}. Of the {} values reproduced freely (nothing printed went into them), {} are within their tolerance.\n",
        t.compared,
        t.within,
        t.explained,
        t.unexplained,
        rest(&t),
        free.compared,
        free.within
    ))
}

/// The counts a sentence adds after the unexplained ones: excluded and not reproduced values.
fn rest(t: &Tally) -> String {
    let mut out = String::new();
    if t.excluded > 0 {
        let _ = write!(
            out,
            "; {} lie outside it where the analysis itself does not trust its value",
            t.excluded
        );
    }
    if t.not_reproduced > 0 {
        let _ = write!(
            out,
            "; {} have no reproduced value (their steps could not be computed)",
            t.not_reproduced
        );
    }
    out
}

/// A table row of two leading cells and the counts of `t`.
fn counts_row(first: &str, second: &str, t: &Tally) -> String {
    format!(
        "| {first} | {second} | {} | {} | {} | {} | {} |",
        t.compared, t.within, t.explained, t.unexplained, t.excluded
    )
}

/// What each provenance means, for the chapter's table.
fn provenance_meaning(p: Provenance) -> &'static str {
    match p {
        Provenance::Free => "reproduced independently of the print",
        Provenance::Tuned => {
            "a twin parameter was derived from printed values or statistics; reproduced through the noise"
        }
        Provenance::Imposed => "the twin holds this run's printed value as its truth",
        Provenance::Setting => "echoes the campaign or the model's construction",
    }
}

/// The chapter's body (its heading is the caller's).
pub(super) fn comparison_chapter(out: &mut String, results: &Results) {
    let entries = &results.comparison;
    let t = tally(entries);
    let _ = writeln!(
        out,
        "The campaign transcribes the values the facility report printed (each step's `reported` block, in the report's units and digits). Each is set beside the value this run reproduced. The tolerance is half the printed last digit plus three times the reproduced value's statistical and reproducibility 1σ combined, where the run gives them (the facility's systematic part is shared with the print and left out); other values have only the printed digit. A value outside its tolerance is explained only where the campaign's explanation claims a bound and the value lies within it; values the analysis itself does not trust are counted apart. Every entry is in `results.json` under `comparison`, the counts under `comparison_counts`.\n"
    );
    let _ = writeln!(
        out,
        "Of **{}** printed values, **{}** are within their tolerance, **{}** are outside it within the bound of an explanation, and **{}** are outside it unexplained{}.\n",
        t.compared,
        t.within,
        t.explained,
        t.unexplained,
        rest(&t)
    );
    // A value the twin was given says less than one it reproduced freely: counted apart, the
    // free ones first.
    let _ = writeln!(
        out,
        "What the reproduction owes to the print:\n\n| provenance | meaning | values | within | explained | unexplained | excluded |\n| --- | --- | --- | --- | --- | --- | --- |"
    );
    for p in Provenance::ALL {
        let s = tally(entries.iter().filter(|e| e.provenance == p));
        if s.compared == 0 {
            continue;
        }
        let _ = writeln!(
            out,
            "{}",
            counts_row(&code(p.name()), provenance_meaning(p), &s)
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "| step | section | values | within | explained | unexplained | excluded |\n| --- | --- | --- | --- | --- | --- | --- |"
    );
    let mut steps: Vec<&str> = Vec::new();
    for e in entries {
        if !steps.contains(&e.step.as_str()) {
            steps.push(&e.step);
        }
    }
    for step in &steps {
        let of_step = || entries.iter().filter(|e| e.step == *step);
        let s = tally(of_step());
        let section = of_step()
            .next()
            .and_then(|e| e.section.as_deref())
            .unwrap_or("");
        let _ = writeln!(out, "{}", counts_row(&code(step), &cell(section), &s));
    }
    let _ = writeln!(out);

    // The values the analysis itself excludes (an amplitude aliased onto 0 Hz) are listed with
    // its reason, not among the deviations.
    let mut outside: Vec<&ComparisonEntry> = entries
        .iter()
        .filter(|e| e.reproduced.is_some() && !e.within && e.excluded.is_none())
        .collect();
    outside.sort_by(|a, b| {
        let size = |e: &ComparisonEntry| e.deviation().unwrap_or(f64::INFINITY);
        size(b).total_cmp(&size(a))
    });
    let unexplained: Vec<&&ComparisonEntry> = outside.iter().filter(|e| e.unexplained()).collect();
    if !unexplained.is_empty() {
        let _ = writeln!(
            out,
            "**Unexplained deviations.** These printed values are not reproduced, and no explanation of the campaign claims a bound they lie within:\n"
        );
        deviation_table(out, unexplained.iter().map(|e| **e));
    }
    if !outside.is_empty() {
        let _ = writeln!(
            out,
            "The {} largest deviations, in units of their tolerance (values the analysis excludes aside):\n",
            WORST_LISTED.min(outside.len())
        );
        deviation_table(out, outside.iter().take(WORST_LISTED).copied());
    }

    // Each explanation once, with what it covers.
    let mut reasons: BTreeMap<(String, String), Vec<&ComparisonEntry>> = BTreeMap::new();
    let mut order: Vec<(String, String)> = Vec::new();
    for e in entries
        .iter()
        .filter(|e| matches!(e.outcome, Outcome::Explained | Outcome::Excluded))
    {
        let why = e
            .excluded
            .as_ref()
            .map(|x| format!("excluded by the analysis: {x}"))
            .or_else(|| e.explanation.clone())
            .unwrap_or_default();
        let key = (e.step.clone(), why);
        if !reasons.contains_key(&key) {
            order.push(key.clone());
        }
        reasons.entry(key).or_default().push(e);
    }
    if !order.is_empty() {
        let _ = writeln!(
            out,
            "Why the values outside their tolerance differ, as the campaign and the analysis explain it, with the largest difference each explanation claims:\n\n| step | values | largest deviation | bound | explanation |\n| --- | --- | --- | --- | --- |"
        );
        for key in &order {
            let covered = &reasons[key];
            let worst = covered
                .iter()
                .max_by(|a, b| {
                    let size = |e: &ComparisonEntry| e.deviation().unwrap_or(f64::INFINITY);
                    size(a).total_cmp(&size(b))
                })
                .copied();
            let mut names: Vec<String> = Vec::new();
            for e in covered {
                let head = e
                    .quantity
                    .split('.')
                    .next()
                    .unwrap_or(&e.quantity)
                    .to_owned();
                if !names.contains(&head) {
                    names.push(head);
                }
            }
            let bound = worst
                .and_then(|w| Some((w, w.explanation_bound?)))
                .map_or("–".to_owned(), |(w, b)| shown(w, b));
            let _ = writeln!(
                out,
                "| {} | {} × {} | {} | {bound} | {} |",
                code(&key.0),
                covered.len(),
                names.iter().map(|n| code(n)).collect::<Vec<_>>().join(", "),
                worst.map_or(String::new(), |w| format!(
                    "{}: {} printed, {} reproduced",
                    code(&quantity(w)),
                    w.printed_text,
                    w.reproduced.map_or("none".to_owned(), |r| shown(w, r))
                )),
                cell(&key.1)
            );
        }
        let _ = writeln!(out);
    }
}

fn deviation_table<'a>(out: &mut String, rows: impl Iterator<Item = &'a ComparisonEntry>) {
    let _ = writeln!(
        out,
        "| step | quantity | printed | reproduced | difference | tolerance | × tolerance |\n| --- | --- | --- | --- | --- | --- | --- |"
    );
    for e in rows {
        let unit = e
            .unit
            .as_deref()
            .filter(|u| *u != "1")
            .map(|u| format!(" {u}"))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "| {} | {} | {}{unit} | {} | {} | {} | {} |",
            code(&e.step),
            code(&quantity(e)),
            e.printed_text,
            e.reproduced.map_or("none".to_owned(), |r| shown(e, r)),
            e.difference.map_or("–".to_owned(), |d| shown(e, d)),
            shown(e, e.tolerance),
            e.deviation().map_or("–".to_owned(), |d| format!("{d:.1}"))
        );
    }
    let _ = writeln!(out);
}
