//! The cursor over one statement's atoms that every block's lowering reads with, and
//! the value readers it shares: names, quantities with units, ranges, settings read once.

use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::suggest;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{Atom, AtomKind, Block, Date, Statement, TimeOfDay};
use crate::syntax::units::{Dimension, Quantity};

pub(super) use super::quantity::{QuantityResult, example_of, quantity_of, unit_hint};

/// Reads the atoms of one statement left to right.
pub(super) struct Cursor<'a, 'd> {
    pub(super) atoms: &'a [Atom],
    pub(super) pos: usize,
    pub(super) block: Option<&'a Block>,
    block_taken: bool,
    /// Where the statement's atoms end: missing values are reported there.
    end: usize,
    pub(super) diags: &'d mut Vec<Diagnostic>,
    pub(super) abandoned: bool,
}

pub(super) fn word_of(a: &Atom) -> Option<&str> {
    match &a.kind {
        AtomKind::Word(w) => Some(w),
        _ => None,
    }
}

impl<'a, 'd> Cursor<'a, 'd> {
    pub(crate) fn new(st: &'a Statement, diags: &'d mut Vec<Diagnostic>) -> Self {
        let end = st.atoms.last().map_or(st.span.start, |a| a.span.end);
        Cursor {
            atoms: &st.atoms,
            pos: 0,
            block: st.block.as_ref(),
            block_taken: false,
            end,
            diags,
            abandoned: false,
        }
    }

    pub(crate) fn peek(&self) -> Option<&'a Atom> {
        self.atoms.get(self.pos)
    }

    pub(crate) fn at_end(&self) -> bool {
        self.abandoned || self.pos >= self.atoms.len()
    }

    pub(crate) fn bump(&mut self) -> Option<&'a Atom> {
        let a = self.atoms.get(self.pos);
        self.pos += 1;
        a
    }

    /// The span where a missing value would have been written.
    fn here(&self) -> Span {
        match self.peek() {
            Some(a) => a.span,
            None => Span::point(self.end),
        }
    }

    /// Stops reading this statement (after an error, the rest of the line is not trusted).
    pub(crate) fn abandon(&mut self) {
        self.abandoned = true;
    }

    pub(crate) fn missing(&mut self, key: &str, what: &str, example: &str) {
        let span = self.here();
        let found = match self.peek() {
            Some(a) => format!("found {}", a.kind.describe()),
            None => "found the end of the line".to_owned(),
        };
        self.diags.push(
            Diagnostic::error(
                "camp::syntax::expected_value",
                format!("`{key}` needs {what}, {found}"),
            )
            .label(span, format!("expected {what} here"))
            .help(format!("write it like `{example}`")),
        );
        self.abandon();
    }

    /// The next key (a word); reports anything else.
    pub(crate) fn expect_key(&mut self) -> Option<(&'a str, Span)> {
        if self.at_end() {
            return None;
        }
        let a = self.bump()?;
        match &a.kind {
            AtomKind::Word(w) => Some((w.as_str(), a.span)),
            other => {
                self.diags.push(
                    Diagnostic::error(
                        "camp::syntax::expected_keyword",
                        format!("expected a keyword, found {}", other.describe()),
                    )
                    .label(a.span, "a setting starts with a keyword")
                    .help("each setting is a keyword followed by its values, like `dwell 25 s`"),
                );
                self.abandon();
                None
            }
        }
    }

    pub(crate) fn unknown_key(&mut self, key: &str, span: Span, known: &[&str], place: &str) {
        let hint = suggest(key, known.iter().copied());
        let help = match hint {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!(
                "known here: {}",
                known
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut d = Diagnostic::error(
            "camp::syntax::unknown_keyword",
            format!("unknown keyword `{key}` {place}"),
        )
        .label(span, "not a keyword here")
        .help(help);
        if let Some(s) = hint {
            d = d.fix(span, s);
        }
        self.diags.push(d);
        self.abandon();
    }

    /// Reports atoms left over and a block nobody took.
    pub(crate) fn finish(&mut self) {
        if let Some(b) = self.block
            && !self.block_taken
            && !self.abandoned
        {
            self.diags.push(
                Diagnostic::error(
                    "camp::syntax::unexpected_block",
                    "this statement takes no block",
                )
                .label(
                    Span::new(b.span.start, b.span.start + 1),
                    "block not expected here",
                )
                .help("remove the braces, or move the settings into the block they belong to"),
            );
        }
    }

    pub(crate) fn expect_block(&mut self, key: &str) -> Option<&'a Block> {
        match self.block {
            Some(b) if !self.block_taken && self.at_end() => {
                self.block_taken = true;
                Some(b)
            }
            Some(_) if !self.at_end() => {
                let span = self.here();
                self.diags.push(
                    Diagnostic::error(
                        "camp::syntax::unexpected_value",
                        format!(
                            "unexpected {} before the block of `{key}`",
                            self.peek().map_or("value", |a| a.kind.describe())
                        ),
                    )
                    .label(span, "not expected here")
                    .help("remove it, or move it into the block"),
                );
                self.abandon();
                self.block_taken = true;
                self.block
            }
            _ => {
                let span = Span::point(self.end);
                self.diags.push(
                    Diagnostic::error(
                        "camp::syntax::missing_block",
                        format!("`{key}` needs a `{{ ... }}` block"),
                    )
                    .label(span, "expected `{` here")
                    .help("open the block with `{` at the end of this line"),
                );
                None
            }
        }
    }

    pub(crate) fn expect_text(&mut self, key: &str) -> Option<Spanned<String>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Text(t), span)) => {
                self.pos += 1;
                Some(Spanned::new(t.clone(), span))
            }
            _ => {
                self.missing(key, "free text in double quotes", &format!("{key} \"...\""));
                None
            }
        }
    }

    pub(crate) fn optional_text(&mut self) -> Option<Spanned<String>> {
        if self.at_end() {
            return None;
        }
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Text(t), span)) => {
                self.pos += 1;
                Some(Spanned::new(t.clone(), span))
            }
            _ => None,
        }
    }

    pub(crate) fn expect_path(&mut self, key: &str) -> Option<Spanned<String>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Path(t), span)) => {
                self.pos += 1;
                Some(Spanned::new(t.clone(), span))
            }
            Some((AtomKind::Text(t), span)) => {
                self.diags.push(
                    Diagnostic::error(
                        "camp::syntax::expected_value",
                        format!("`{key}` needs a file name in single quotes, found free text"),
                    )
                    .label(span, "double quotes make free text")
                    .help(format!(
                        "write the file name in single quotes: `{key} '{t}'`"
                    ))
                    .fix(span, format!("'{t}'")),
                );
                self.abandon();
                None
            }
            _ => {
                self.missing(
                    key,
                    "a file name in single quotes",
                    &format!("{key} '14-01-10\\17-37-32.CCR'"),
                );
                None
            }
        }
    }

    /// The file name a data row starts with. A row has no keyword, so its messages name the
    /// row and show one whole.
    pub(crate) fn expect_row_file(&mut self) -> Option<Spanned<String>> {
        let example = "'14-01-10\\17-37-32.CCR'  LIN.MAG";
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Path(t), span)) => {
                self.pos += 1;
                Some(Spanned::new(t.clone(), span))
            }
            Some((kind, span)) => {
                let (message, help) = match kind {
                    AtomKind::Text(t) => (
                        "a data row's file name is written in single quotes, not double".to_owned(),
                        format!("write the row like `'{t}'  PROGRAM`"),
                    ),
                    other => (
                        format!(
                            "a data row starts with its file name in single quotes, found {}",
                            other.describe()
                        ),
                        format!(
                            "write the row like `{example}`: the file, then the field program it was recorded with"
                        ),
                    ),
                };
                self.diags.push(
                    Diagnostic::error("camp::syntax::expected_value", message)
                        .label(span, "expected the file name here")
                        .help(help),
                );
                self.abandon();
                None
            }
            None => None,
        }
    }

    /// The field program a data row's file was recorded with, after its file name.
    pub(crate) fn expect_row_program(&mut self, file: &Spanned<String>) -> Option<Spanned<String>> {
        match self.peek().map(|a| (name_of(a), a.span)) {
            Some((Some(n), span)) => {
                self.pos += 1;
                Some(Spanned::new(n, span))
            }
            _ => {
                let found = match self.peek() {
                    Some(a) => format!("found {}", a.kind.describe()),
                    None => "found the end of the line".to_owned(),
                };
                let span = self.here();
                self.diags.push(
                    Diagnostic::error(
                        "camp::syntax::expected_value",
                        format!(
                            "a data row names the field program its file was recorded with after the file name, {found}"
                        ),
                    )
                    .label(span, "expected the program here")
                    .help(format!(
                        "write the row like `'{}'  LIN.MAG`, with the `.MAG` program of the facility's log",
                        file.value
                    )),
                );
                self.abandon();
                None
            }
        }
    }

    /// A name: a word or a whole number (positions are numbered).
    pub(crate) fn expect_name(&mut self, key: &str, what: &str) -> Option<Spanned<String>> {
        match self.peek().map(|a| (name_of(a), a.span)) {
            Some((Some(n), span)) => {
                self.pos += 1;
                Some(Spanned::new(n, span))
            }
            _ => {
                self.missing(key, what, &format!("{key} NAME"));
                None
            }
        }
    }

    pub(crate) fn expect_literal(&mut self, key: &str, word: &str) -> Option<Span> {
        match self.peek() {
            Some(a) if word_of(a) == Some(word) => {
                self.pos += 1;
                Some(a.span)
            }
            _ => {
                self.missing(
                    key,
                    &format!("the word `{word}`"),
                    &format!("{key} {word} ..."),
                );
                None
            }
        }
    }

    /// A plain finite number without a unit (an exponent, a ratio).
    pub(crate) fn expect_ratio(&mut self, key: &str, example: &str) -> Option<Spanned<f64>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Number(x), span)) if !x.plus_minus && x.value.is_finite() => {
                self.pos += 1;
                Some(Spanned::new(x.value, span))
            }
            _ => {
                self.missing(key, "a number", example);
                None
            }
        }
    }

    pub(crate) fn expect_integer(&mut self, key: &str, example: &str) -> Option<Spanned<i64>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Number(n), span))
                if n.integral && !n.plus_minus && n.value.abs() < 1e15 =>
            {
                self.pos += 1;
                Some(Spanned::new(n.value as i64, span))
            }
            _ => {
                self.missing(key, "a whole number", example);
                None
            }
        }
    }

    pub(crate) fn expect_choice(
        &mut self,
        key: &str,
        choices: &'static [&'static str],
    ) -> Option<Spanned<&'static str>> {
        let Some(a) = self.peek() else {
            self.missing(key, &one_of(choices), &format!("{key} {}", choices[0]));
            return None;
        };
        let Some(w) = word_of(a) else {
            self.missing(key, &one_of(choices), &format!("{key} {}", choices[0]));
            return None;
        };
        self.pos += 1;
        if let Some(c) = choices.iter().find(|c| c.eq_ignore_ascii_case(w)) {
            return Some(Spanned::new(*c, a.span));
        }
        let hint = suggest(w, choices.iter().copied());
        let help = match hint {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("write {}", one_of(choices)),
        };
        let mut d = Diagnostic::error(
            "camp::syntax::unknown_choice",
            format!("`{key}` cannot be `{w}`"),
        )
        .label(a.span, format!("expected {}", one_of(choices)))
        .help(help);
        if let Some(s) = hint {
            d = d.fix(a.span, s);
        }
        self.diags.push(d);
        self.abandon();
        None
    }

    pub(crate) fn expect_on_off(&mut self, key: &str) -> Option<Spanned<bool>> {
        self.expect_choice(key, &["on", "off"])
            .map(|c| Spanned::new(c.value == "on", c.span))
    }

    pub(crate) fn expect_date(&mut self, key: &str) -> Option<Spanned<Date>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Date(d), span)) => {
                self.pos += 1;
                if !d.is_valid() {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::value::invalid_date",
                            format!("{d} is not a date"),
                        )
                        .label(span, "no such day")
                        .help("write the date as YYYY-MM-DD"),
                    );
                    self.abandon();
                    return None;
                }
                Some(Spanned::new(*d, span))
            }
            _ => {
                self.missing(key, "a date", &format!("{key} 2014-01-10"));
                None
            }
        }
    }

    pub(crate) fn expect_time(&mut self, key: &str) -> Option<Spanned<TimeOfDay>> {
        match self.peek().map(|a| (&a.kind, a.span)) {
            Some((AtomKind::Time(t), span)) => {
                self.pos += 1;
                if !t.is_valid() {
                    self.diags.push(
                        Diagnostic::error(
                            "camp::value::invalid_time",
                            format!("{t} is not a time of day"),
                        )
                        .label(span, "no such time")
                        .help("write the time as HH:MM or HH:MM:SS on a 24-hour clock"),
                    );
                    self.abandon();
                    return None;
                }
                Some(Spanned::new(*t, span))
            }
            _ => {
                self.missing(key, "a time", &format!("{key} 07:42"));
                None
            }
        }
    }

    pub(crate) fn expect_quantity(
        &mut self,
        key: &str,
        dim: Dimension,
    ) -> Option<Spanned<Quantity>> {
        if let (
            Some(Atom {
                kind: AtomKind::Number(_),
                span,
            }),
            Some(next),
        ) = (self.peek(), self.atoms.get(self.pos + 1))
            && let Some(meant) = word_of(next).and_then(unit_hint)
        {
            let w = word_of(next).unwrap_or_default();
            self.diags.push(
                Diagnostic::error("camp::unit::unknown", format!("`{w}` is not a unit"))
                    .label(next.span, format!("did you mean `{meant}`?"))
                    .label(*span, format!("`{key}` needs {}", dim.describe()))
                    .help(format!("write it like `{key} {}`", example_of(dim)))
                    .fix(next.span, meant),
            );
            self.pos += 2;
            return None;
        }
        let q = quantity_of(self.peek(), key, dim, self.diags, Span::point(self.end));
        match q {
            QuantityResult::Ok(q) => {
                self.pos += 1;
                Some(q)
            }
            QuantityResult::Reported => {
                self.pos += 1;
                // A unit-less number followed by a stray unit-like word: skip that word too.
                if let Some(next) = self.peek()
                    && word_of(next).is_some_and(|w| unit_hint(w).is_some())
                {
                    self.pos += 1;
                }
                None
            }
            QuantityResult::Missing => {
                self.missing(key, dim.describe(), &format!("{key} {}", example_of(dim)));
                None
            }
        }
    }

    /// A quantity read as a difference (a 1σ, a band's half-width): a temperature in K is not
    /// moved by 273.15, so that 0.1 K is 0.1 °C.
    pub(crate) fn expect_difference(
        &mut self,
        key: &str,
        dim: Dimension,
    ) -> Option<Spanned<Quantity>> {
        let written = match self.peek().map(|a| &a.kind) {
            Some(AtomKind::Quantity(n, unit, _)) => Some(n.value * unit.to_base()),
            _ => None,
        };
        let mut q = self.expect_quantity(key, dim)?;
        if let Some(value) = written {
            q.value.value = value;
        }
        Some(q)
    }

    /// A bracketed list, or else every atom up to the end of the statement.
    pub(crate) fn expect_items(&mut self, key: &str) -> Option<(Vec<&'a Atom>, Span)> {
        match self.peek() {
            Some(Atom {
                kind: AtomKind::List(items),
                span,
            }) => {
                self.pos += 1;
                Some((items.iter().collect(), *span))
            }
            Some(first) => {
                let start = first.span.start;
                let items: Vec<&Atom> = self.atoms[self.pos..].iter().collect();
                let end = items.last().map_or(start, |a| a.span.end);
                self.pos = self.atoms.len();
                Some((items, Span::new(start, end)))
            }
            None => {
                self.missing(key, "a list", &format!("{key} [a, b, c]"));
                None
            }
        }
    }
}

pub(super) fn name_of(a: &Atom) -> Option<String> {
    match &a.kind {
        AtomKind::Word(w) => Some(w.clone()),
        AtomKind::Number(n) if n.integral && !n.plus_minus && n.value >= 0.0 && n.value < 1e15 => {
            Some(format!("{}", n.value as i64))
        }
        _ => None,
    }
}

pub(super) fn one_of(choices: &[&str]) -> String {
    let quoted: Vec<String> = choices.iter().map(|c| format!("`{c}`")).collect();
    match quoted.as_slice() {
        [] => "a word".to_owned(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {}", rest.join(", "), last),
    }
}

pub(super) fn set_once<T>(
    slot: &mut Option<Spanned<T>>,
    value: Option<Spanned<T>>,
    key: &str,
    key_span: Span,
    diags: &mut Vec<Diagnostic>,
) {
    let Some(v) = value else { return };
    if let Some(prev) = slot {
        diags.push(
            Diagnostic::error(
                "camp::syntax::duplicate_setting",
                format!("`{key}` is set twice"),
            )
            .label(key_span, "set again here")
            .label(prev.span, "first set here")
            .help("remove one of them"),
        );
        return;
    }
    *slot = Some(v);
}

/// Runs `f(cursor, key, key_span)` for every setting of every statement of `block`.
pub(super) fn each_setting<'a>(
    block: &'a Block,
    diags: &mut Vec<Diagnostic>,
    keys: &[&str],
    place: &str,
    mut f: impl FnMut(&mut Cursor<'a, '_>, &'a str, Span),
) {
    for st in &block.statements {
        let mut cur = Cursor::new(st, diags);
        while !cur.at_end() {
            let Some((key, kspan)) = cur.expect_key() else {
                break;
            };
            if !keys.contains(&key) {
                cur.unknown_key(key, kspan, keys, place);
                break;
            }
            f(&mut cur, key, kspan);
        }
        cur.finish();
    }
}

/// Takes the statements that start with `key` out of a step's block and reads each with
/// `read`; whatever follows what `read` consumed goes back to the block, whose own settings
/// report it if it is not one of them. Returns the block without those statements.
pub(super) fn split_statements(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
    key: &str,
    mut read: impl FnMut(&mut Cursor<'_, '_>, Span),
) -> Block {
    let mut rest = Block {
        statements: Vec::with_capacity(block.statements.len()),
        span: block.span,
    };
    for st in &block.statements {
        if st.atoms.first().and_then(word_of) != Some(key) {
            rest.statements.push(st.clone());
            continue;
        }
        let mut c = Cursor::new(st, diags);
        let kspan = c.expect_key().map_or(st.span, |(_, s)| s);
        read(&mut c, kspan);
        let consumed = c.pos.min(st.atoms.len());
        let abandoned = c.abandoned;
        c.finish();
        if !abandoned && consumed < st.atoms.len() {
            let atoms = st.atoms[consumed..].to_vec();
            let start = atoms.first().map_or(st.span.start, |a| a.span.start);
            rest.statements.push(Statement {
                atoms,
                block: None,
                span: Span::new(start, st.span.end),
            });
        }
    }
    rest
}
