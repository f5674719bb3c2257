//! The pest parser and its conversion to the untyped [`tree`](super::tree).
//!
//! pest has no error recovery, so [`parse`] stops at the first syntax error. The error is turned
//! into a [`Diagnostic`] that says in words what was expected (never a rule name) and carries a
//! byte span into the whole file. [`parse_recovering`] parses each top-level statement on its
//! own when the whole file does not parse, so that one broken statement hides none of the others.

use super::span::Span;
use super::tree::{Atom, AtomKind, Block, Date, Number, Statement, TimeOfDay};
use super::units::Unit;
use crate::diagnostic::Diagnostic;
use pest::Parser;
use pest::iterators::Pair;

/// Blocks may nest this deep; the grammar has one rule per level.
pub const MAX_NESTING: usize = 3;

/// The generated parser, kept private: its rule names are an implementation detail that no
/// message shows.
mod generated {
    #[derive(pest_derive::Parser)]
    #[grammar = "../grammar/campaign.pest"]
    pub struct CampaignParser;
}
use generated::{CampaignParser, Rule};

/// Parses a whole file into its top-level statements, or the first syntax error.
pub fn parse(src: &str) -> Result<Vec<Statement>, Box<Diagnostic>> {
    if let Some(d) = nesting_error(src) {
        return Err(Box::new(d));
    }
    let mut pairs =
        CampaignParser::parse(Rule::file, src).map_err(|e| Box::new(syntax_error(src, &e)))?;
    let file = match pairs.next() {
        Some(p) => p,
        None => return Ok(Vec::new()),
    };
    Ok(file
        .into_inner()
        .filter(|p| p.as_rule() != Rule::EOI)
        .map(statement)
        .collect())
}

/// Whether `text` is one word of the language as a whole (a name a step, a program or a
/// position may take: letters of any script, digits, `_` and `.`, not starting with a digit).
pub fn is_word(text: &str) -> bool {
    CampaignParser::parse(Rule::word, text)
        .ok()
        .and_then(|mut pairs| pairs.next())
        .is_some_and(|p| p.as_str().len() == text.len())
}

/// Parses a whole file, recovering at each top-level statement: the statements that parse, in
/// order, and the syntax error of each one that does not. A brace that is unclosed, unmatched
/// or too deep leaves no statement boundary to trust, so it is the only error reported.
pub fn parse_recovering(src: &str) -> (Vec<Statement>, Vec<Diagnostic>) {
    let whole = match parse(src) {
        Ok(statements) => return (statements, Vec::new()),
        Err(d) => d,
    };
    if nesting_error(src).is_some() {
        return (Vec::new(), vec![*whole]);
    }
    let mut statements = Vec::new();
    let mut errors = Vec::new();
    for (start, end) in top_level_chunks(src) {
        let chunk = &src[start..end];
        match CampaignParser::parse(Rule::file, chunk) {
            Ok(mut pairs) => {
                if let Some(file) = pairs.next() {
                    statements.extend(
                        file.into_inner()
                            .filter(|p| p.as_rule() != Rule::EOI)
                            .map(|p| shifted(statement(p), start)),
                    );
                }
            }
            Err(e) => {
                let mut d = syntax_error(chunk, &e);
                for label in &mut d.labels {
                    label.span = Span::new(label.span.start + start, label.span.end + start);
                }
                for fix in &mut d.fixes {
                    fix.span = Span::new(fix.span.start + start, fix.span.end + start);
                }
                errors.push(d);
            }
        }
    }
    (statements, errors)
}

/// The byte ranges of the top-level statements of `src`, each with the line end or `;` that
/// ends it: split where no block, list, quote or comment is open.
fn top_level_chunks(src: &str) -> Vec<(usize, usize)> {
    let bytes = src.as_bytes();
    let (mut braces, mut brackets) = (0usize, 0usize);
    let mut chunks = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'#' => {
                while i + 1 < bytes.len() && !matches!(bytes[i + 1], b'\n' | b'\r') {
                    i += 1;
                }
            }
            q @ (b'"' | b'\'') => {
                while i + 1 < bytes.len() && !matches!(bytes[i + 1], b'\n' | b'\r') {
                    i += 1;
                    if bytes[i] == q {
                        break;
                    }
                    if q == b'"'
                        && bytes[i] == b'\\'
                        && i + 1 < bytes.len()
                        && bytes[i + 1] != b'\n'
                    {
                        i += 1;
                    }
                }
            }
            b'{' => braces += 1,
            b'}' => braces = braces.saturating_sub(1),
            b'[' => brackets += 1,
            b']' => brackets = brackets.saturating_sub(1),
            b'\n' | b'\r' | b';' if braces == 0 && brackets == 0 => {
                chunks.push((start, i + 1));
                start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    if start < bytes.len() {
        chunks.push((start, bytes.len()));
    }
    chunks
}

/// `statement` with every span moved `by` bytes later.
fn shifted(mut statement: Statement, by: usize) -> Statement {
    fn span(s: &mut Span, by: usize) {
        *s = Span::new(s.start + by, s.end + by);
    }
    fn atom(a: &mut Atom, by: usize) {
        span(&mut a.span, by);
        match &mut a.kind {
            AtomKind::Quantity(_, _, unit) => span(unit, by),
            AtomKind::Equation { lhs, rhs, .. } => {
                span(&mut lhs.1, by);
                span(&mut rhs.1, by);
            }
            AtomKind::Pair(a, b) => {
                span(&mut a.1, by);
                span(&mut b.1, by);
            }
            AtomKind::List(items) => items.iter_mut().for_each(|i| atom(i, by)),
            AtomKind::Word(_)
            | AtomKind::Text(_)
            | AtomKind::Path(_)
            | AtomKind::Number(_)
            | AtomKind::Date(_)
            | AtomKind::Time(_) => {}
        }
    }
    fn walk(s: &mut Statement, by: usize) {
        span(&mut s.span, by);
        s.atoms.iter_mut().for_each(|a| atom(a, by));
        if let Some(block) = &mut s.block {
            span(&mut block.span, by);
            block.statements.iter_mut().for_each(|t| walk(t, by));
        }
    }
    walk(&mut statement, by);
    statement
}

fn span_of(p: &Pair<'_, Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

fn statement(p: Pair<'_, Rule>) -> Statement {
    let span = span_of(&p);
    let mut atoms = Vec::new();
    let mut block = None;
    for inner in p.into_inner() {
        match inner.as_rule() {
            Rule::block1 | Rule::block2 | Rule::block3 => {
                let bspan = span_of(&inner);
                block = Some(Block {
                    statements: inner.into_inner().map(statement).collect(),
                    span: bspan,
                });
            }
            _ => push_atom(&mut atoms, inner),
        }
    }
    Statement { atoms, block, span }
}

/// Appends the atom of `p`; a `= -Z_c` or `/b` tail is joined to the word before it.
fn push_atom(atoms: &mut Vec<Atom>, p: Pair<'_, Rule>) {
    match p.as_rule() {
        Rule::eq_rhs | Rule::word_pair => {
            let tail_span = span_of(&p);
            let rule = p.as_rule();
            let Some(inner) = p.into_inner().next() else {
                return;
            };
            let Some(Atom {
                kind: AtomKind::Word(lhs),
                span: lspan,
            }) = atoms.pop()
            else {
                return;
            };
            let span = lspan.to(tail_span);
            let rspan = span_of(&inner);
            let text = inner.as_str();
            let kind = if rule == Rule::eq_rhs {
                let (negative, name) = match text.chars().next() {
                    Some('-') => (true, &text[1..]),
                    Some('+') => (false, &text[1..]),
                    Some('±') => (false, &text['±'.len_utf8()..]),
                    _ => (false, text),
                };
                AtomKind::Equation {
                    lhs: (lhs, lspan),
                    negative,
                    rhs: (name.to_owned(), rspan),
                }
            } else {
                AtomKind::Pair((lhs, lspan), (text.to_owned(), rspan))
            };
            atoms.push(Atom { kind, span });
        }
        _ => atoms.push(atom(p)),
    }
}

fn number(p: &Pair<'_, Rule>) -> Number {
    let text = p.as_str().trim();
    // `+-` is the ASCII spelling of `±`.
    let (plus_minus, digits) = match text.strip_prefix('±').or(text.strip_prefix("+-")) {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    let integral = !digits.contains(['.', 'e', 'E']);
    Number {
        value: digits.parse().unwrap_or(f64::NAN),
        plus_minus,
        integral,
        resolution: resolution_of(digits),
    }
}

/// The value of one unit in the last digit of a number as written (`21.089` → 0.001,
/// `9.98815e-1` → 1e-6, `12` → 1).
fn resolution_of(digits: &str) -> f64 {
    let (mantissa, exponent) = match digits.find(['e', 'E']) {
        Some(at) => (&digits[..at], digits[at + 1..].parse::<i32>().unwrap_or(0)),
        None => (digits, 0),
    };
    let decimals = mantissa
        .split_once('.')
        .map_or(0, |(_, frac)| frac.len() as i32);
    10f64.powi(exponent.saturating_sub(decimals))
}

/// An angle written `+89°41′1″`: the degrees are `n`, the rest is the `dms` tail. Returns the
/// angle in degrees, its sign that of the degrees as written (`-0°33′16″` is negative), with
/// the resolution of its last digit of arcseconds.
fn dms_angle(n: &Pair<'_, Rule>, tail: &str) -> Number {
    let degrees = number(n);
    let negative = n.as_str().trim_start().starts_with('-');
    let body = tail.trim_start_matches('°').trim_end_matches('″');
    let (minutes, seconds) = body.split_once('′').unwrap_or((body, "0"));
    let minutes: f64 = minutes.parse().unwrap_or(f64::NAN);
    let magnitude =
        degrees.value.abs() + minutes / 60.0 + seconds.parse().unwrap_or(f64::NAN) / 3600.0;
    Number {
        value: if negative { -magnitude } else { magnitude },
        plus_minus: degrees.plus_minus,
        integral: false,
        resolution: resolution_of(seconds) / 3600.0,
    }
}

fn digits<T: std::str::FromStr + Default>(s: &str) -> T {
    s.parse().unwrap_or_default()
}

fn atom(p: Pair<'_, Rule>) -> Atom {
    let span = span_of(&p);
    let kind = match p.as_rule() {
        Rule::word => AtomKind::Word(p.as_str().to_owned()),
        Rule::string => {
            let body = p.as_str();
            let body = &body[1..body.len() - 1];
            AtomKind::Text(body.replace("\\\"", "\"").replace("\\\\", "\\"))
        }
        Rule::path => {
            let body = p.as_str();
            AtomKind::Path(body[1..body.len() - 1].to_owned())
        }
        Rule::quantity => {
            let mut inner = p.into_inner();
            let Some(n) = inner.next() else {
                return Atom {
                    kind: AtomKind::List(Vec::new()),
                    span,
                };
            };
            let value = number(&n);
            match inner.next() {
                None => AtomKind::Number(value),
                Some(u) if u.as_rule() == Rule::unit => {
                    let unit = Unit::from_symbol(u.as_str()).unwrap_or(Unit::NanoTesla);
                    AtomKind::Quantity(value, unit, span_of(&u))
                }
                Some(tail) if tail.as_rule() == Rule::dms => {
                    AtomKind::Quantity(dms_angle(&n, tail.as_str()), Unit::Degree, span_of(&tail))
                }
                Some(side) => AtomKind::Pair(
                    (n.as_str().to_owned(), span_of(&n)),
                    (side.as_str().to_owned(), span_of(&side)),
                ),
            }
        }
        Rule::date => {
            let s = p.as_str();
            AtomKind::Date(Date {
                year: digits(&s[0..4]),
                month: digits(&s[5..7]),
                day: digits(&s[8..10]),
            })
        }
        Rule::time => {
            let mut parts = p.as_str().split(':');
            let mut next = || parts.next().map(digits::<u8>).unwrap_or(0);
            AtomKind::Time(TimeOfDay {
                hour: next(),
                minute: next(),
                second: next(),
            })
        }
        Rule::list => {
            let mut items = Vec::new();
            for inner in p.into_inner() {
                push_atom(&mut items, inner);
            }
            AtomKind::List(items)
        }
        _ => AtomKind::List(Vec::new()),
    };
    Atom { kind, span }
}

/// Scans braces outside strings, file names and comments, and reports the first block that
/// nests deeper than [`MAX_NESTING`], an unmatched `}` or an unclosed `{`, with the span of the
/// brace at fault. Doing this before pest runs gives better messages than pest's and bounds the
/// work pest can be made to do.
fn nesting_error(src: &str) -> Option<Diagnostic> {
    let bytes = src.as_bytes();
    // Each open `{` with the indentation of its line.
    let mut open: Vec<(usize, usize)> = Vec::new();
    // The first `}` that starts its line indented less than the `{` it closes: the block it
    // was written for is an outer one, so the `{` it closed is likely the one left open.
    let mut misindented: Option<(usize, usize)> = None;
    let mut line_start = 0;
    let indent_at = |line_start: usize| {
        bytes[line_start..]
            .iter()
            .take_while(|b| matches!(b, b' ' | b'\t'))
            .count()
    };
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' | b'\r' => line_start = i + 1,
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' && bytes[i] != b'\r' {
                    i += 1;
                }
                continue;
            }
            q @ (b'"' | b'\'') => {
                i += 1;
                while i < bytes.len() && bytes[i] != q && bytes[i] != b'\n' && bytes[i] != b'\r' {
                    if q == b'"' && bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                note_line_end(bytes, i, &mut line_start);
            }
            b'{' => {
                open.push((i, indent_at(line_start)));
                if open.len() > MAX_NESTING {
                    return Some(
                        Diagnostic::error(
                            "camp::syntax::too_deep",
                            format!("blocks nest at most {MAX_NESTING} levels deep"),
                        )
                        .label(Span::new(i, i + 1), "this block is one level too deep")
                        .help("no construct of the language needs deeper blocks; close the enclosing block first"),
                    );
                }
            }
            b'}' => match open.pop() {
                None => {
                    return Some(
                        Diagnostic::error(
                            "camp::syntax::unmatched_brace",
                            "this `}` closes no block",
                        )
                        .label(Span::new(i, i + 1), "no `{` before it is still open")
                        .help("remove it, or add the `{` it was meant to close"),
                    );
                }
                Some((at, indent)) => {
                    let first_on_line = indent_at(line_start) == i - line_start;
                    if misindented.is_none() && first_on_line && i - line_start < indent {
                        misindented = Some((at, i));
                    }
                }
            },
            _ => {}
        }
        i += 1;
    }
    let &(last, _) = open.last()?;
    let end = Span::point(src.len());
    Some(match misindented {
        Some((at, close)) => {
            let line_of = |offset: usize| src[..offset].matches('\n').count() + 1;
            Diagnostic::error("camp::syntax::unclosed_block", "a block is never closed")
                .label(Span::new(at, at + 1), "this `{` is probably the one without its `}`")
                .label(
                    Span::new(close, close + 1),
                    format!(
                        "this `}}` is indented as for an outer block, yet closes the `{{` of line {}",
                        line_of(at)
                    ),
                )
                .label(end, "the file ends here with a block open")
                .help("add the missing `}` before the line of this `}`")
        }
        None => Diagnostic::error("camp::syntax::unclosed_block", "this block is never closed")
            .label(Span::new(last, last + 1), "this `{` has no matching `}`")
            .label(end, "the file ends here")
            .help("add a `}` where the block ends"),
    })
}

/// Notes a line end that ended an unclosed quote, so that the next line starts after it.
fn note_line_end(bytes: &[u8], i: usize, line_start: &mut usize) {
    if let Some(b'\n' | b'\r') = bytes.get(i) {
        *line_start = i + 1;
    }
}

fn describe(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::statement1 | Rule::statement2 | Rule::statement3 | Rule::statement4 => "a statement",
        Rule::block1 | Rule::block2 | Rule::block3 => "a `{` block",
        Rule::quantity
        | Rule::num
        | Rule::list
        | Rule::word
        | Rule::date
        | Rule::time
        | Rule::string
        | Rule::path
        | Rule::sign => "a value",
        Rule::signed_word => "an axis such as `-Z_c`",
        Rule::unit => "a unit",
        Rule::dms => "an angle such as `+89°41′1″`",
        Rule::EOI => "the end of the line",
        _ => return None,
    })
}

fn found_at(src: &str, at: usize) -> String {
    match src.get(at..).and_then(|s| s.chars().next()) {
        None => "the end of the file".to_owned(),
        Some('\n' | '\r') => "the end of the line".to_owned(),
        Some(c) => format!("`{c}`"),
    }
}

fn char_span(src: &str, at: usize) -> Span {
    let len = src
        .get(at..)
        .and_then(|s| s.chars().next())
        .map_or(0, char::len_utf8);
    Span::new(at, at + len)
}

/// An angle written as the report prints it, `+89°41'1"`, on the line `line_start..line_end`:
/// its `'` would open a file name, so the language spells arcminutes and arcseconds with the
/// prime signs.
fn ascii_angle(src: &str, line_start: usize, line_end: usize) -> Option<Diagnostic> {
    let line = &src[line_start..line_end];
    let (degree, _) = line.match_indices('°').find(|(i, _)| {
        let rest = &line[i + '°'.len_utf8()..];
        let minutes = rest.bytes().take_while(u8::is_ascii_digit).count();
        minutes > 0 && rest[minutes..].starts_with('\'')
    })?;
    let start = line[..degree]
        .rfind(|c: char| !(c.is_ascii_digit() || c == '+' || c == '-' || c == '.'))
        .map_or(0, |i| i + 1);
    let rest = &line[degree..];
    let end = rest
        .find('"')
        .map_or(rest.find(char::is_whitespace).unwrap_or(rest.len()), |q| {
            q + 1
        });
    let written = &line[start..degree + end];
    let fixed = written.replace('\'', "′").replace('"', "″");
    let at = line_start + start;
    Some(
        Diagnostic::error(
            "camp::syntax::unexpected",
            "arcminutes and arcseconds are written with `′` and `″`",
        )
        .label(
            Span::new(at, at + written.len()),
            "here `'` opens a file name and `\"` a text",
        )
        .help(format!("write `{fixed}` (U+2032 and U+2033)"))
        .fix(Span::new(at, at + written.len()), fixed),
    )
}

/// A file name written without its single quotes (`14-01-10\17-37-32.CCR`): the parser stops
/// inside it, at a `\`, `/` or `.`. The token around `at` on its line (up to white space, `;`
/// or a brace) is taken as a file name where it holds a path separator, or a dot followed by
/// an extension after a name with a digit (a facility's timestamped file).
fn unquoted_file_name(
    src: &str,
    at: usize,
    line_start: usize,
    line_end: usize,
) -> Option<Diagnostic> {
    let ends = |c: char| c.is_whitespace() || matches!(c, ';' | '{' | '}' | '\'' | '"' | '#');
    let start = src[line_start..at]
        .rfind(|c: char| ends(c) && c != '\\')
        .map_or(line_start, |i| line_start + i + 1);
    let end = src[at..line_end]
        .find(|c: char| ends(c) && c != '\\')
        .map_or(line_end, |i| at + i);
    let token = src.get(start..end)?;
    let separator = token.contains(['\\', '/']);
    let extension = token.rsplit_once('.').is_some_and(|(name, ext)| {
        name.chars().any(|c| c.is_ascii_digit())
            && (2..=4).contains(&ext.len())
            && ext.chars().all(|c| c.is_ascii_alphabetic())
    });
    let numeric = token.chars().next().is_some_and(|c| c.is_ascii_digit());
    if token.is_empty() || !(separator || (extension && numeric)) {
        return None;
    }
    Some(
        Diagnostic::error(
            "camp::syntax::unquoted_file_name",
            "a file name is written in single quotes",
        )
        .label(
            Span::new(start, end),
            "this reads as a file name without its quotes",
        )
        .help(format!("write '{token}'"))
        .fix(Span::new(start, end), format!("'{token}'")),
    )
}

fn syntax_error(src: &str, e: &pest::error::Error<Rule>) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let at = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    }
    .min(src.len());
    let span = char_span(src, at);
    let found = found_at(src, at);
    // An opening quote with no closing quote on its line is the most common cause.
    let line_start = src[..at].rfind(['\n', '\r']).map_or(0, |i| i + 1);
    let line_end = src[at..].find(['\n', '\r']).map_or(src.len(), |i| at + i);
    if let Some(d) = ascii_angle(src, line_start, line_end) {
        return d;
    }
    for quote in ['"', '\''] {
        let line = &src[line_start..line_end];
        if line.matches(quote).count() % 2 == 1
            && !line.trim_start().starts_with('#')
            && let Some(q) = line.rfind(quote)
        {
            let q = line_start + q;
            let what = if quote == '"' {
                "free text"
            } else {
                "file name"
            };
            return Diagnostic::error(
                "camp::syntax::unterminated",
                format!("this {what} is never closed"),
            )
            .label(
                Span::new(q, q + 1),
                format!("this `{quote}` has no closing `{quote}` on its line"),
            )
            .help(format!(
                "add a `{quote}` where the {what} ends; a {what} cannot span lines"
            ));
        }
    }
    if let Some(d) = unquoted_file_name(src, at, line_start, line_end) {
        return d;
    }
    // A file name in double quotes: its `\` is an escape free text does not know.
    if src[at..].starts_with('"') {
        let rest = &src[at + 1..line_end];
        if let Some(body) = rest.find('"').map(|close| &rest[..close])
            && body.contains('\\')
        {
            return Diagnostic::error(
                "camp::syntax::unexpected",
                "a file name is written in single quotes",
            )
            .label(
                Span::new(at, at + body.len() + 2),
                "in double quotes this is free text, where `\\` may only escape `\"` or `\\`",
            )
            .help(format!("write '{body}'"))
            .fix(Span::new(at, at + body.len() + 2), format!("'{body}'"));
        }
    }
    let mut expected: Vec<&str> = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            positives.iter().filter_map(|r| describe(*r)).collect()
        }
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    expected.sort_unstable();
    expected.dedup();
    let expected = match expected.as_slice() {
        [] => "something else".to_owned(),
        [one] => (*one).to_owned(),
        [rest @ .., last] => format!("{} or {}", rest.join(", "), last),
    };
    let help = if found.starts_with('`') {
        "a line is a keyword followed by values, e.g. `dwell 25 s`; a block opens with `{` at the end of a line"
    } else {
        "statements end at a line break or `;`"
    };
    Diagnostic::error(
        "camp::syntax::unexpected",
        format!("expected {expected}, found {found}"),
    )
    .label(span, format!("unexpected {found}"))
    .help(help)
}

#[cfg(test)]
mod recovery_tests {
    use super::*;

    #[test]
    fn statements_around_a_broken_one_keep_their_places_in_the_file() {
        let broken = "a 1 s\nb %; c 2\nd {\n    e 2 Hz\n}\nf [1,\n 2] g %\n";
        let (statements, errors) = parse_recovering(broken);
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert_eq!(errors[0].primary_span(), Span::new(8, 9));
        // The same file with the broken statements blanked parses whole, to the same spans.
        let blanked = "a 1 s\n   ; c 2\nd {\n    e 2 Hz\n}\n              \n";
        let expected = parse(blanked).expect("parses");
        assert_eq!(statements, expected);
    }

    #[test]
    fn an_unclosed_brace_is_the_only_error() {
        let (statements, errors) = parse_recovering("a %\nb {\n");
        assert!(statements.is_empty());
        assert_eq!(errors.len(), 1);
        assert_eq!(errors[0].code, "camp::syntax::unclosed_block");
    }
}

#[cfg(test)]
mod number_tests {
    use super::*;

    fn first_atom(text: &str) -> AtomKind {
        let (statements, errors) = parse_recovering(text);
        assert!(errors.is_empty(), "{errors:?}");
        statements[0].atoms[0].kind.clone()
    }

    #[test]
    fn a_number_knows_its_last_written_digit() {
        for (text, value, resolution) in [
            ("21.089", 21.089, 1e-3),
            ("0.020", 0.02, 1e-3),
            ("12", 12.0, 1.0),
            ("9.98815e-1", 0.998815, 1e-6),
            ("-1.78666e-5", -1.78666e-5, 1e-10),
            ("2.220e+1", 22.2, 1e-2),
        ] {
            let AtomKind::Number(n) = first_atom(text) else {
                panic!("{text} is no number")
            };
            assert_eq!(n.value, value, "{text}");
            assert!(
                (n.resolution / resolution - 1.0).abs() < 1e-12,
                "{text}: {}",
                n.resolution
            );
        }
    }

    #[test]
    fn an_angle_in_degrees_minutes_and_seconds_is_a_quantity_in_degrees() {
        for (text, degrees) in [
            ("+89°41′1″", 89.0 + 41.0 / 60.0 + 1.0 / 3600.0),
            ("-0°33′16″", -(33.0 / 60.0 + 16.0 / 3600.0)),
            ("90°7′4.5″", 90.0 + 7.0 / 60.0 + 4.5 / 3600.0),
        ] {
            let AtomKind::Quantity(n, unit, _) = first_atom(text) else {
                panic!("{text} is no quantity")
            };
            assert_eq!(unit, Unit::Degree);
            assert!((n.value - degrees).abs() < 1e-12, "{text}: {}", n.value);
            let resolution = if text.contains('.') { 0.1 } else { 1.0 } / 3600.0;
            assert!((n.resolution - resolution).abs() < 1e-15, "{text}");
        }
        // A plain degree stays one.
        let AtomKind::Quantity(n, Unit::Degree, _) = first_atom("45°") else {
            panic!("45° is no angle")
        };
        assert_eq!(n.value, 45.0);
    }
}
