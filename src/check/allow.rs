//! Lint levels in a campaign: comment directives that allow a warning or a note where the
//! campaign accepts it on purpose, as `# noqa` and `#[allow]` do elsewhere.
//!
//! - `# camp: allow(CODE, ...) why` at the end of a statement's line, or on its own line just
//!   before a statement, allows those codes for that statement (a block: all it holds);
//! - `# camp: allow-file(CODE, ...) why` anywhere allows them for the whole file.
//!
//! A code is written whole (`camp::phase::unchanged`) or without its `camp::`. Errors cannot be
//! allowed (`camp::allow::error`); a code no check emits is reported with the nearest known
//! one (`camp::allow::unknown_code`); an allow that allows nothing is noted
//! (`camp::allow::unused`), so that directives do not outlive their reason.

use crate::diagnostic::{Diagnostic, Severity};
use crate::syntax::{Campaign, Span};

/// The marker that starts a directive inside a comment.
const MARKER: &str = "camp:";
/// One directive: the codes it names, where each is written, and what it covers.
struct Directive {
    codes: Vec<(String, Span)>,
    covers: Span,
    used: Vec<bool>,
}

/// Which diagnostics a pass of the allow directives judges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// `check`'s own: every problem of the directives, and unused allows of its codes.
    Check,
    /// `plan --predict`'s: unused allows of the codes only it raises.
    Prediction,
}

/// Applies the campaign's allow directives to `diagnostics`: drops the warnings and notes they
/// allow, and adds what is wrong with the directives themselves.
pub fn apply(text: &str, campaign: &Campaign, diagnostics: &mut Vec<Diagnostic>) {
    apply_at(text, campaign, diagnostics, Stage::Check);
}

/// Applies the campaign's allow directives to what `plan --predict` raises: drops the
/// warnings they allow, and notes an allow of one of
/// [`super::codes::RAISED_BY_PREDICTION`] that allows nothing. What else is wrong with the
/// directives `check` has said already.
pub fn apply_to_prediction(text: &str, campaign: &Campaign, diagnostics: &mut Vec<Diagnostic>) {
    apply_at(text, campaign, diagnostics, Stage::Prediction);
}

fn apply_at(text: &str, campaign: &Campaign, diagnostics: &mut Vec<Diagnostic>, stage: Stage) {
    let nodes = statement_spans(campaign);
    let mut directives = Vec::new();
    let mut problems = Vec::new();
    // Lines end at `\n`, `\r\n` or a lone `\r`, as everywhere else in the checker.
    let index_of_lines = crate::diagnostic::lines::LineIndex::new(text);
    let ranges: Vec<std::ops::Range<usize>> = (0..index_of_lines.len())
        .map(|i| index_of_lines.full_range(i))
        .collect();
    let lines: Vec<&str> = ranges.iter().map(|r| &text[r.clone()]).collect();
    for (index, line) in lines.iter().enumerate() {
        let start = ranges[index].start;
        let Some(comment) = comment_start(line) else {
            continue;
        };
        let body = &line[comment + 1..];
        let Some(after) = body.trim_start().strip_prefix(MARKER) else {
            continue;
        };
        let offset = start + comment + 1 + (body.len() - body.trim_start().len()) + MARKER.len();
        let after_trimmed = after.trim_start();
        let offset = offset + (after.len() - after_trimmed.len());
        let (file_wide, rest, skip) = if let Some(r) = after_trimmed.strip_prefix("allow-file(") {
            (true, r, "allow-file(".len())
        } else if let Some(r) = after_trimmed.strip_prefix("allow(") {
            (false, r, "allow(".len())
        } else {
            let end = start + line.trim_end().len();
            problems.push(
                Diagnostic::error(
                    "camp::allow::malformed",
                    "a `camp:` comment is a directive, but not one fluxcamp knows",
                )
                .label(
                    Span::new(offset, end.max(offset)),
                    "not `allow(…)` or `allow-file(…)`",
                )
                .help("write `# camp: allow(CODE) why`, or drop `camp:` from the comment"),
            );
            continue;
        };
        let Some(close) = rest.find(')') else {
            let end = start + line.trim_end().len();
            problems.push(
                Diagnostic::error(
                    "camp::allow::malformed",
                    "the directive's `(` is not closed",
                )
                .label(Span::new(offset, end.max(offset)), "no `)` on this line")
                .help("close the list of codes with `)`, like `allow(phase::unchanged)`"),
            );
            continue;
        };
        let list_start = offset + skip;
        let mut codes = Vec::new();
        let mut at = 0;
        for part in rest[..close].split(',') {
            let lead = part.len() - part.trim_start().len();
            let name = part.trim();
            let span = Span::new(list_start + at + lead, list_start + at + lead + name.len());
            at += part.len() + 1;
            if name.is_empty() {
                continue;
            }
            let code = super::codes::full_code(name);
            match super::codes::registry()
                .get(&code)
                .map(|info| info.severity)
            {
                None => {
                    let mut d = Diagnostic::warning(
                        "camp::allow::unknown_code",
                        format!("`{name}` is no diagnostic code"),
                    )
                    .label(span, "allows nothing");
                    d = match super::codes::nearest(&code) {
                        Some(s) => d.help(format!("did you mean `{s}`?")),
                        None => d.help("`fluxcamp check` prints each diagnostic's code above it"),
                    };
                    problems.push(d);
                }
                Some(Severity::Error) => problems.push(
                    Diagnostic::error(
                        "camp::allow::error",
                        format!("`{code}` is an error, and errors cannot be allowed"),
                    )
                    .label(span, "an error")
                    .help("correct what the error reports; only warnings and notes can be allowed"),
                ),
                Some(_) => codes.push((code, span)),
            }
        }
        if codes.is_empty() {
            continue;
        }
        let covers = if file_wide {
            Span::new(0, text.len())
        } else {
            // A statement starting on this line (a trailing comment), else on the next line
            // that holds more than a comment.
            let own_line = line[..comment].trim().is_empty();
            let target_line = if own_line {
                (index + 1..lines.len()).find(|&i| {
                    let l = lines[i];
                    let code = comment_start(l).map_or(l, |c| &l[..c]);
                    !code.trim().is_empty()
                })
            } else {
                Some(index)
            };
            let target = target_line.map(|i| (ranges[i].start, ranges[i].end));
            let covered = target.and_then(|(from, to)| {
                nodes
                    .iter()
                    .filter(|n| n.start >= from && n.start < to)
                    .max_by_key(|n| n.end - n.start)
                    .copied()
            });
            match covered {
                Some(span) => span,
                None => {
                    let first = codes[0].1;
                    problems.push(
                        Diagnostic::warning(
                            "camp::allow::no_statement",
                            "this allow is followed by no statement it could cover",
                        )
                        .label(Span::new(first.start, codes[codes.len() - 1].1.end), "covers nothing")
                        .help("put it before or at the end of a statement's first line, or write `allow-file(…)`"),
                    );
                    continue;
                }
            }
        };
        let used = vec![false; codes.len()];
        directives.push(Directive {
            codes,
            covers,
            used,
        });
    }
    diagnostics.retain(|d| {
        if d.severity == Severity::Error {
            return true;
        }
        let at = d.primary_span();
        let mut allowed = false;
        for directive in directives.iter_mut() {
            if at.start < directive.covers.start || at.end > directive.covers.end {
                continue;
            }
            for (k, (code, _)) in directive.codes.iter().enumerate() {
                if code == d.code {
                    directive.used[k] = true;
                    allowed = true;
                }
            }
        }
        !allowed
    });
    if stage == Stage::Prediction {
        problems.clear();
    }
    // Each stage judges the allows of the codes it raises.
    let judged_here = |code: &str| {
        let predicted = super::codes::RAISED_BY_PREDICTION.contains(&code);
        predicted == (stage == Stage::Prediction)
    };
    for directive in &directives {
        for ((code, span), used) in directive.codes.iter().zip(&directive.used) {
            if !used && judged_here(code) {
                problems.push(
                    Diagnostic::note(
                        "camp::allow::unused",
                        format!("`{code}` is allowed here, but nothing here reports it"),
                    )
                    .label(*span, "allows nothing")
                    .help(
                        "remove it: an allow outlives its reason once the file no longer needs it",
                    ),
                );
            }
        }
    }
    diagnostics.extend(problems);
    diagnostics.sort_by_key(|d| d.primary_span().start);
}

/// The byte where a line's comment starts: the first `#` outside quotes.
fn comment_start(line: &str) -> Option<usize> {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return Some(i),
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    None
}

/// The spans of every statement and block of the campaign a directive can cover.
fn statement_spans(c: &Campaign) -> Vec<Span> {
    let mut spans = Vec::new();
    spans.extend(c.header.as_ref().map(|h| h.span));
    spans.extend(c.instrument.as_ref().map(|i| i.span));
    spans.extend(c.linear_defaults.as_ref().map(|d| d.span));
    spans.extend(c.positions.iter().map(|p| p.span));
    spans.extend(c.programs.iter().map(|p| p.span));
    for day in &c.days {
        spans.push(day.span);
        spans.extend(day.events.iter().map(|e| e.span));
        spans.extend(day.rows.iter().map(|r| r.span));
    }
    spans.extend(c.steps.iter().map(|s| s.span));
    spans
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hash_inside_quotes_starts_no_comment() {
        assert_eq!(comment_start("note \"#1\" # camp: allow(x)"), Some(10));
        assert_eq!(comment_start("'a#b'"), None);
    }
}
