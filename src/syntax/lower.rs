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
use super::span::{Span, Spanned};
use super::tree::{Atom, AtomKind, Block, Date, Statement, TimeOfDay};
use super::units::{Dimension, Quantity, Unit};
use crate::diagnostic::Diagnostic;
use crate::diagnostic::suggest::suggest;
use crate::engine::frame::{CoilAxis, SensorAxis, SignedAxis};
use crate::engine::limits::MAX_TREND_ORDER;

mod reported;

/// Lowers the top-level statements of a file; problems are appended to `diags`.
/// The keywords each kind of block reads, as the lowering reads them: one list per block, for
/// "did you mean", completion and docs/language.md's table.
pub mod keywords {
    /// The top level of a file.
    pub const TOP: &[&str] = &[
        "campaign",
        "instrument",
        "position",
        "program",
        "day",
        "defaults",
        "linear",
        "offset",
        "frequency",
        "thermal",
    ];
    /// A `campaign` block.
    pub const CAMPAIGN: &[&str] = &[
        "document",
        "issue",
        "revision",
        "date",
        "author",
        "institute",
        "facility",
        "report",
        "sensor",
        "electronics",
        "period",
        "person",
        "role",
        "supply",
        "meta",
        "tempctrl",
        "note",
        "source",
    ];
    /// An `instrument` block.
    pub const INSTRUMENT: &[&str] = &["phase", "sample_rate", "conversion", "channel", "noise"];
    /// An instrument's `noise` block.
    pub const NOISE: &[&str] = &[
        "white",
        "pink_corner",
        "field",
        "field_exponent",
        "field_correlation",
    ];
    /// A `position` block, besides its axis equations.
    pub const POSITION: &[&str] = &["elevation", "azimuth", "note"];
    /// A linearity program.
    pub const PROGRAM_LINEARITY: &[&str] = &["axes", "levels", "dwell", "zero", "note"];
    /// An offset program.
    pub const PROGRAM_OFFSET: &[&str] = &["visit", "dwell", "note"];
    /// A zero-field program.
    pub const PROGRAM_ZERO_FIELD: &[&str] = &["dwell", "note"];
    /// A frequency program.
    pub const PROGRAM_FREQUENCY: &[&str] =
        &["axis", "peak_to_peak", "frequencies", "dwell", "note"];
    /// A `day` block.
    pub const DAY: &[&str] = &[
        "at",
        "note",
        "section",
        "thermistors",
        "target",
        "phase",
        "position",
        "data",
    ];
    /// A row of a `data` table, after its file name and program.
    pub const DATA_ROW: &[&str] = &["position", "assumed", "no_data"];
    /// A `linear` step; `defaults linear` takes all but the first two.
    pub const LINEAR: &[&str] = &[
        "file",
        "position",
        "offset_trend",
        "settle",
        "field_source",
        "coil_correction",
        "earthfield",
    ];
    /// An `offset` step.
    pub const OFFSET: &[&str] = &["file", "pairs"];
    /// A `frequency` step.
    pub const FREQUENCY: &[&str] = &[
        "file",
        "elevation",
        "azimuth",
        "field",
        "attenuator",
        "corner",
    ];
    /// A `thermal` step.
    pub const THERMAL: &[&str] = &["inputs", "order", "sensor", "coil"];
    /// Every analysis step, besides its own.
    pub const EVERY_STEP: &[&str] = &["parameter_file", "text", "reported"];

    /// The keywords of the block opened by a statement whose words begin with `head`
    /// (`["program", "X.MAG", "offset"]`, `["day", …]`), or of the top level for none.
    pub fn of_block(head: &[&str]) -> Vec<&'static str> {
        let own: &[&str] = match head {
            [] => TOP,
            ["campaign", ..] => CAMPAIGN,
            ["instrument", ..] => INSTRUMENT,
            ["noise", ..] => NOISE,
            ["position", ..] => POSITION,
            ["program", _, "linearity", ..] => PROGRAM_LINEARITY,
            ["program", _, "offset", ..] => PROGRAM_OFFSET,
            ["program", _, "zero_field", ..] => PROGRAM_ZERO_FIELD,
            ["program", _, "frequency", ..] => PROGRAM_FREQUENCY,
            ["day", ..] => DAY,
            ["data", ..] => DATA_ROW,
            ["defaults", ..] => &LINEAR[2..],
            ["linear", ..] => LINEAR,
            ["offset", ..] => OFFSET,
            ["frequency", ..] => FREQUENCY,
            ["thermal", ..] => THERMAL,
            _ => &[],
        };
        let step = matches!(
            head.first(),
            Some(&("linear" | "offset" | "frequency" | "thermal"))
        );
        own.iter()
            .chain(if step { EVERY_STEP } else { &[] })
            .copied()
            .collect()
    }
}

pub fn lower(statements: &[Statement], diags: &mut Vec<Diagnostic>) -> Campaign {
    let mut c = Campaign::default();
    let mut header_span: Option<Span> = None;
    let mut instrument_span: Option<Span> = None;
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
                if cur.expect_literal("defaults", "linear").is_some() {
                    if let Some(block) = cur.expect_block("defaults linear") {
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

/// Reads the atoms of one statement left to right.
struct Cursor<'a, 'd> {
    atoms: &'a [Atom],
    pos: usize,
    block: Option<&'a Block>,
    block_taken: bool,
    /// Where the statement's atoms end: missing values are reported there.
    end: usize,
    diags: &'d mut Vec<Diagnostic>,
    abandoned: bool,
}

fn word_of(a: &Atom) -> Option<&str> {
    match &a.kind {
        AtomKind::Word(w) => Some(w),
        _ => None,
    }
}

impl<'a, 'd> Cursor<'a, 'd> {
    fn new(st: &'a Statement, diags: &'d mut Vec<Diagnostic>) -> Self {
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

    fn peek(&self) -> Option<&'a Atom> {
        self.atoms.get(self.pos)
    }

    fn at_end(&self) -> bool {
        self.abandoned || self.pos >= self.atoms.len()
    }

    fn bump(&mut self) -> Option<&'a Atom> {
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
    fn abandon(&mut self) {
        self.abandoned = true;
    }

    fn missing(&mut self, key: &str, what: &str, example: &str) {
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
    fn expect_key(&mut self) -> Option<(&'a str, Span)> {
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

    fn unknown_key(&mut self, key: &str, span: Span, known: &[&str], place: &str) {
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
        self.diags.push(
            Diagnostic::error(
                "camp::syntax::unknown_keyword",
                format!("unknown keyword `{key}` {place}"),
            )
            .label(span, "not a keyword here")
            .help(help),
        );
        self.abandon();
    }

    /// Reports atoms left over and a block nobody took.
    fn finish(&mut self) {
        if let Some(b) = self.block {
            if !self.block_taken && !self.abandoned {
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
    }

    fn expect_block(&mut self, key: &str) -> Option<&'a Block> {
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

    fn expect_text(&mut self, key: &str) -> Option<Spanned<String>> {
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

    fn optional_text(&mut self) -> Option<Spanned<String>> {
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

    fn expect_path(&mut self, key: &str) -> Option<Spanned<String>> {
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
                    )),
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

    /// A name: a word or a whole number (positions are numbered).
    fn expect_name(&mut self, key: &str, what: &str) -> Option<Spanned<String>> {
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

    fn expect_literal(&mut self, key: &str, word: &str) -> Option<Span> {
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

    fn expect_integer(&mut self, key: &str, example: &str) -> Option<Spanned<i64>> {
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

    fn expect_choice(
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
        let help = match suggest(w, choices.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("write {}", one_of(choices)),
        };
        self.diags.push(
            Diagnostic::error(
                "camp::syntax::unknown_choice",
                format!("`{key}` cannot be `{w}`"),
            )
            .label(a.span, format!("expected {}", one_of(choices)))
            .help(help),
        );
        self.abandon();
        None
    }

    fn expect_on_off(&mut self, key: &str) -> Option<Spanned<bool>> {
        self.expect_choice(key, &["on", "off"])
            .map(|c| Spanned::new(c.value == "on", c.span))
    }

    fn expect_date(&mut self, key: &str) -> Option<Spanned<Date>> {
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

    fn expect_time(&mut self, key: &str) -> Option<Spanned<TimeOfDay>> {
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

    fn expect_quantity(&mut self, key: &str, dim: Dimension) -> Option<Spanned<Quantity>> {
        if let (
            Some(Atom {
                kind: AtomKind::Number(_),
                span,
            }),
            Some(next),
        ) = (self.peek(), self.atoms.get(self.pos + 1))
        {
            if let Some(meant) = word_of(next).and_then(unit_hint) {
                let w = word_of(next).unwrap_or_default();
                self.diags.push(
                    Diagnostic::error("camp::unit::unknown", format!("`{w}` is not a unit"))
                        .label(next.span, format!("did you mean `{meant}`?"))
                        .label(*span, format!("`{key}` needs {}", dim.describe()))
                        .help(format!("write it like `{key} {}`", example_of(dim))),
                );
                self.pos += 2;
                return None;
            }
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
                if let Some(next) = self.peek() {
                    if word_of(next).is_some_and(|w| unit_hint(w).is_some()) {
                        self.pos += 1;
                    }
                }
                None
            }
            QuantityResult::Missing => {
                self.missing(key, dim.describe(), &format!("{key} {}", example_of(dim)));
                None
            }
        }
    }

    /// A bracketed list, or else every atom up to the end of the statement.
    fn expect_items(&mut self, key: &str) -> Option<(Vec<&'a Atom>, Span)> {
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

fn name_of(a: &Atom) -> Option<String> {
    match &a.kind {
        AtomKind::Word(w) => Some(w.clone()),
        AtomKind::Number(n) if n.integral && !n.plus_minus && n.value >= 0.0 && n.value < 1e15 => {
            Some(format!("{}", n.value as i64))
        }
        _ => None,
    }
}

fn one_of(choices: &[&str]) -> String {
    let quoted: Vec<String> = choices.iter().map(|c| format!("`{c}`")).collect();
    match quoted.as_slice() {
        [] => "a word".to_owned(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {}", rest.join(", "), last),
    }
}

fn example_of(dim: Dimension) -> &'static str {
    match dim {
        Dimension::Field => "11000 nT",
        Dimension::Conversion => "1.0 nT/count",
        Dimension::Temperature => "-10 °C",
        Dimension::Time => "25 s",
        Dimension::Frequency => "10 Hz",
        Dimension::Angle => "180 deg",
        Dimension::Voltage => "5 V",
        Dimension::Current => "0.0678 A",
    }
}

/// Words people write for units the grammar does not know, and what they meant.
fn unit_hint(w: &str) -> Option<&'static str> {
    Some(match w {
        "sec" | "secs" | "seconds" | "second" => "s",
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

enum QuantityResult {
    Ok(Spanned<Quantity>),
    Reported,
    Missing,
}

fn quantity_of(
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
            let value = n.value * unit.to_base();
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

fn range_problem(
    key: &str,
    dim: Dimension,
    unit: Unit,
    value: f64,
    span: Span,
) -> Option<Diagnostic> {
    match dim {
        Dimension::Temperature if unit == Unit::Celsius && value < -273.15 => Some(
            Diagnostic::error(
                "camp::value::below_absolute_zero",
                format!("{value} °C is below absolute zero"),
            )
            .label(span, "colder than −273.15 °C")
            .help("check the sign and the unit; a Kelvin value must be converted to °C"),
        ),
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
        _ => None,
    }
}

fn set_once<T>(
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
fn each_setting<'a>(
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

fn lower_header(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Header> {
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

fn free_value(c: &mut Cursor<'_, '_>, key: &str) -> Option<Spanned<FreeValue>> {
    let a = c.peek();
    let v = match a.map(|a| &a.kind) {
        Some(AtomKind::Text(t)) => FreeValue::Text(t.clone()),
        Some(AtomKind::Word(w)) => FreeValue::Word(w.clone()),
        Some(AtomKind::Quantity(n, u, _)) if n.value.is_finite() => FreeValue::Quantity(Quantity {
            value: n.value * u.to_base(),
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

fn lower_phases(c: &mut Cursor<'_, '_>, kspan: Span) -> Option<Phases> {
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

fn lower_instrument(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Instrument> {
    let block = cur.expect_block("instrument")?;
    let mut i = Instrument {
        phase: None,
        sample_rate: None,
        conversion: None,
        channels: Vec::new(),
        noise: None,
        span,
    };
    each_setting(
        block,
        cur.diags,
        keywords::INSTRUMENT,
        "in an `instrument` block",
        |c, key, kspan| match key {
            "phase" => {
                if let Some(p) = lower_phases(c, kspan) {
                    if i.phase.is_some() {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::syntax::duplicate_setting",
                                "`phase` is set twice",
                            )
                            .label(kspan, "set again here")
                            .help("give all three axes in one `phase x .. y .. z ..`"),
                        );
                    } else {
                        i.phase = Some(p);
                    }
                }
            }
            "sample_rate" => {
                let v = c.expect_quantity(key, Dimension::Frequency);
                set_once(&mut i.sample_rate, v, key, kspan, c.diags)
            }
            "conversion" => {
                let v = c.expect_quantity(key, Dimension::Conversion);
                set_once(&mut i.conversion, v, key, kspan, c.diags)
            }
            "channel" => {
                let Some(name) = c.expect_name(key, "a channel name") else {
                    return;
                };
                let Some(role) = c.expect_choice(key, &["sensor", "coil", "housekeeping"]) else {
                    return;
                };
                let r = match role.value {
                    "sensor" => ChannelRole::Sensor,
                    "coil" => ChannelRole::Coil,
                    _ => ChannelRole::Housekeeping,
                };
                i.channels.push(Channel {
                    name,
                    role: Spanned::new(r, role.span),
                });
            }
            "noise" => {
                let Some(block) = c.expect_block(key) else {
                    return;
                };
                let noise = lower_noise(block, Span::new(kspan.start, block.span.end), c.diags);
                if let Some(first) = &i.noise {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::duplicate_setting",
                            "`noise` is set twice",
                        )
                        .label(kspan, "set again here")
                        .label(first.span, "first set here")
                        .help("give every part of the noise in one `noise { … }`"),
                    );
                } else {
                    i.noise = Some(noise);
                }
            }
            _ => {}
        },
    );
    Some(i)
}

/// A value of the noise model that must not be negative, or an error on it.
fn non_negative(
    q: Option<Spanned<Quantity>>,
    key: &str,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<Quantity>> {
    let q = q?;
    if q.value.value < 0.0 {
        diags.push(
            Diagnostic::error(
                "camp::value::out_of_range",
                format!("`{key}` cannot be negative"),
            )
            .label(q.span, "an rms, a frequency or a time, all at least 0")
            .help("write 0 for a part the instrument does not have"),
        );
        return None;
    }
    Some(q)
}

fn lower_noise(block: &Block, span: Span, diags: &mut Vec<Diagnostic>) -> NoiseDeclaration {
    let mut n = NoiseDeclaration {
        white: None,
        pink_corner: None,
        field: None,
        field_exponent: None,
        field_correlation: None,
        span,
    };
    each_setting(
        block,
        diags,
        keywords::NOISE,
        "in a `noise` block",
        |c, key, kspan| match key {
            "white" => {
                let v = c.expect_quantity(key, Dimension::Field);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.white, v, key, kspan, c.diags)
            }
            "pink_corner" => {
                let v = c.expect_quantity(key, Dimension::Frequency);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.pink_corner, v, key, kspan, c.diags)
            }
            "field_correlation" => {
                let v = c.expect_quantity(key, Dimension::Time);
                let v = non_negative(v, key, c.diags);
                set_once(&mut n.field_correlation, v, key, kspan, c.diags)
            }
            "field_exponent" => {
                let v = match c.peek().map(|a| (&a.kind, a.span)) {
                    Some((AtomKind::Number(x), span)) if !x.plus_minus && x.value.is_finite() => {
                        c.pos += 1;
                        Some(Spanned::new(x.value, span))
                    }
                    _ => {
                        c.missing(key, "a number", "field_exponent 0.5");
                        None
                    }
                };
                set_once(&mut n.field_exponent, v, key, kspan, c.diags)
            }
            "field" => {
                let mut axes = Vec::new();
                for _ in 0..3 {
                    match non_negative(c.expect_quantity(key, Dimension::Field), key, c.diags) {
                        Some(q) => axes.push(q),
                        None => return,
                    }
                }
                if c.expect_literal(key, "at").is_none() {
                    return;
                }
                let Some(reference) = c.expect_quantity(key, Dimension::Field) else {
                    return;
                };
                if reference.value.value <= 0.0 {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::value::out_of_range",
                            "the field the field-dependent noise is given at must be above 0",
                        )
                        .label(reference.span, "at this field")
                        .help("give the rms at a field the instrument sees, like `at 11000 nT`"),
                    );
                    return;
                }
                let v = Spanned::new(
                    (
                        [axes[0].value, axes[1].value, axes[2].value],
                        reference.value,
                    ),
                    Span::new(axes[0].span.start, reference.span.end),
                );
                set_once(&mut n.field, Some(v), key, kspan, c.diags)
            }
            _ => {}
        },
    );
    n
}

fn sensor_axis(name: &str) -> Option<SensorAxis> {
    Some(match name {
        "X_m" => SensorAxis::X,
        "Y_m" => SensorAxis::Y,
        "Z_m" => SensorAxis::Z,
        _ => return None,
    })
}

fn coil_axis(name: &str) -> Option<CoilAxis> {
    Some(match name {
        "X_c" => CoilAxis::X,
        "Y_c" => CoilAxis::Y,
        "Z_c" => CoilAxis::Z,
        _ => return None,
    })
}

fn bad_axis(diags: &mut Vec<Diagnostic>, name: &str, span: Span, sensor: bool) {
    let (known, what): (&[&str], _) = if sensor {
        (&["X_m", "Y_m", "Z_m"], "a sensor axis")
    } else {
        (&["X_c", "Y_c", "Z_c"], "a coil axis")
    };
    let help = match suggest(name, known.iter().copied()) {
        Some(s) => format!("did you mean `{s}`?"),
        None => format!("write {}", one_of(known)),
    };
    diags.push(
        Diagnostic::error(
            "camp::position::unknown_axis",
            format!("`{name}` is not {what}"),
        )
        .label(span, format!("expected {}", one_of(known)))
        .help(help),
    );
}

fn lower_position(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Position> {
    let name = cur.expect_name("position", "a position name or number")?;
    let title = cur.optional_text();
    let block = cur.expect_block("position")?;
    let mut p = Position {
        name,
        title,
        equations: Vec::new(),
        elevation: None,
        azimuth: None,
        notes: Vec::new(),
        span,
    };
    for st in &block.statements {
        if matches!(
            st.atoms.first().map(|a| &a.kind),
            Some(AtomKind::Equation { .. })
        ) {
            for a in &st.atoms {
                let AtomKind::Equation { lhs, negative, rhs } = &a.kind else {
                    cur.diags.push(
                        Diagnostic::error("camp::syntax::unexpected_value", format!("expected another axis equation, found {}", a.kind.describe()))
                            .label(a.span, "not an axis equation")
                            .help("write the mapping on its own line, like `X_m = -Z_c, Y_m = Y_c, Z_m = X_c`"),
                    );
                    break;
                };
                let s = sensor_axis(&lhs.0);
                let k = coil_axis(&rhs.0);
                if s.is_none() {
                    bad_axis(cur.diags, &lhs.0, lhs.1, true);
                }
                if k.is_none() {
                    bad_axis(cur.diags, &rhs.0, rhs.1, false);
                }
                if let (Some(s), Some(k)) = (s, k) {
                    p.equations.push(Equation {
                        sensor: Spanned::new(s, lhs.1),
                        coil: Spanned::new(
                            SignedAxis {
                                negative: *negative,
                                axis: k,
                            },
                            rhs.1,
                        ),
                        span: a.span,
                    });
                }
            }
            if let Some(b) = &st.block {
                cur.diags.push(
                    Diagnostic::error(
                        "camp::syntax::unexpected_block",
                        "an axis mapping takes no block",
                    )
                    .label(
                        Span::new(b.span.start, b.span.start + 1),
                        "block not expected here",
                    )
                    .help("remove the braces"),
                );
            }
            continue;
        }
        let one = Block {
            statements: vec![st.clone()],
            span: st.span,
        };
        each_setting(
            &one,
            cur.diags,
            keywords::POSITION,
            "in a `position` block",
            |c, key, kspan| match key {
                "elevation" => {
                    let v = c.expect_quantity(key, Dimension::Angle);
                    if let Some(q) = &v {
                        if !(-90.0..=90.0).contains(&q.value.value) {
                            c.diags.push(
                            Diagnostic::error("camp::value::out_of_range", "an elevation lies between -90° and +90°")
                                .label(q.span, "out of range")
                                .help("the elevation of the thermal box is an angle from the horizontal"),
                        );
                        }
                    }
                    set_once(&mut p.elevation, v, key, kspan, c.diags)
                }
                "azimuth" => {
                    let v = c.expect_quantity(key, Dimension::Angle);
                    set_once(&mut p.azimuth, v, key, kspan, c.diags)
                }
                _ => p.notes.extend(c.expect_text(key)),
            },
        );
    }
    Some(p)
}

fn lower_program(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Program> {
    let name = cur.expect_name(
        "program",
        "the configuration file name, like `LIN11000XYZ.MAG`",
    )?;
    let kind = cur.expect_choice(
        "program",
        &["linearity", "offset", "zero_field", "frequency"],
    )?;
    let k = match kind.value {
        "linearity" => ProgramKind::Linearity,
        "offset" => ProgramKind::Offset,
        "zero_field" => ProgramKind::ZeroField,
        _ => ProgramKind::Frequency,
    };
    let mut p = Program {
        name,
        kind: Spanned::new(k, kind.span),
        axes: Vec::new(),
        levels: None,
        dwell: None,
        zero_between: None,
        visits: Vec::new(),
        axis: None,
        peak_to_peak: None,
        frequencies: Vec::new(),
        notes: Vec::new(),
        span,
    };
    if cur.block.is_none() && k == ProgramKind::ZeroField {
        return Some(p);
    }
    let block = cur.expect_block("program")?;
    let keys: &[&str] = match k {
        ProgramKind::Linearity => keywords::PROGRAM_LINEARITY,
        ProgramKind::Offset => keywords::PROGRAM_OFFSET,
        ProgramKind::ZeroField => keywords::PROGRAM_ZERO_FIELD,
        ProgramKind::Frequency => keywords::PROGRAM_FREQUENCY,
    };
    let place = format!("in a `{}` program", k.keyword());
    each_setting(block, cur.diags, keys, &place, |c, key, kspan| match key {
        "axes" => {
            while let Some(a) = c.peek() {
                let Some(w) = word_of(a) else { break };
                if keys.contains(&w) {
                    break;
                }
                c.pos += 1;
                match coil_axis(w) {
                    Some(ax) => p.axes.push(Spanned::new(ax, a.span)),
                    None => bad_axis(c.diags, w, a.span, false),
                }
            }
            if p.axes.is_empty() {
                c.missing(key, "coil axes", "axes X_c Y_c Z_c");
            }
        }
        "levels" => {
            let Some(from) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            let both = matches!(c.atoms.get(c.pos - 1).map(|a| &a.kind), Some(AtomKind::Quantity(n, ..)) if n.plus_minus);
            if c.expect_literal(key, "to").is_none() {
                return;
            }
            let Some(to) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            if c.expect_literal(key, "step").is_none() {
                return;
            }
            let Some(step) = c.expect_quantity(key, Dimension::Field) else {
                return;
            };
            if step.value.value <= 0.0 {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "the step between levels must be positive",
                    )
                    .label(step.span, "zero or negative")
                    .help("write the step as a positive field, like `step 2000 nT`"),
                );
            } else if to.value.value < from.value.value {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "the levels end below where they start",
                    )
                    .label(to.span, "smaller than the first level")
                    .label(from.span, "first level")
                    .help("write the smaller magnitude first"),
                );
            } else if (to.value.value - from.value.value) / step.value.value > 1e5 {
                c.diags.push(
                    Diagnostic::error(
                        "camp::value::out_of_range",
                        "these levels make more than 100000 steps",
                    )
                    .label(step.span, "too small a step")
                    .help("a facility program has at most a few hundred steps"),
                );
            }
            let span = kspan.to(step.span);
            if p.levels.is_some() {
                c.diags.push(
                    Diagnostic::error("camp::syntax::duplicate_setting", "`levels` is set twice")
                        .label(kspan, "set again here")
                        .help("remove one of them"),
                );
            } else {
                p.levels = Some(Levels {
                    from,
                    to,
                    step,
                    both_signs: both,
                    span,
                });
            }
        }
        "dwell" => {
            let v = c.expect_quantity(key, Dimension::Time);
            set_once(&mut p.dwell, v, key, kspan, c.diags)
        }
        "zero" => {
            if let Some(s) = c.expect_literal(key, "between") {
                p.zero_between = Some(kspan.to(s));
            }
        }
        "visit" => {
            let Some((items, _)) = c.expect_items(key) else {
                return;
            };
            for a in items {
                match name_of(a) {
                    Some(n) => p.visits.push(Spanned::new(n, a.span)),
                    None => c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::unexpected_value",
                            format!("expected a position, found {}", a.kind.describe()),
                        )
                        .label(a.span, "not a position name")
                        .help("list the positions by name, like `visit 1, 2, 3, 4`"),
                    ),
                }
            }
        }
        "axis" => {
            let Some(n) = c.expect_name(key, "a coil axis") else {
                return;
            };
            match coil_axis(&n.value) {
                Some(ax) => set_once(
                    &mut p.axis,
                    Some(Spanned::new(ax, n.span)),
                    key,
                    kspan,
                    c.diags,
                ),
                None => bad_axis(c.diags, &n.value, n.span, false),
            }
        }
        "peak_to_peak" => {
            let v = c.expect_quantity(key, Dimension::Field);
            set_once(&mut p.peak_to_peak, v, key, kspan, c.diags)
        }
        "frequencies" => {
            let Some((items, _)) = c.expect_items(key) else {
                return;
            };
            for a in items {
                if let QuantityResult::Ok(q) =
                    quantity_of(Some(a), key, Dimension::Frequency, c.diags, a.span)
                {
                    p.frequencies.push(q);
                } else if !matches!(a.kind, AtomKind::Quantity(..) | AtomKind::Number(_)) {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::unexpected_value",
                            format!("expected a frequency, found {}", a.kind.describe()),
                        )
                        .label(a.span, "not a frequency")
                        .help("list frequencies with their unit, like `[1000 Hz, 794 Hz]`"),
                    );
                }
            }
        }
        _ => p.notes.extend(c.expect_text(key)),
    });
    Some(p)
}

fn lower_day(cur: &mut Cursor<'_, '_>, span: Span) -> Option<Day> {
    let date = cur.expect_date("day")?;
    let block = cur.expect_block("day")?;
    let mut d = Day {
        date,
        events: Vec::new(),
        rows: Vec::new(),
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
                    if let Some(b) = c.expect_block(key) {
                        lower_rows(b, c.diags, &mut d.rows);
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

fn lower_rows(block: &Block, diags: &mut Vec<Diagnostic>, rows: &mut Vec<Row>) {
    for st in &block.statements {
        let mut c = Cursor::new(st, diags);
        let Some(file) = c.expect_path("a data row") else {
            c.finish();
            continue;
        };
        let Some(program) =
            c.expect_name("a data row", "the configuration file it was recorded with")
        else {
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

fn lower_linear_settings(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
    with_file: bool,
) -> LinearSettings {
    let mut s = LinearSettings {
        span: block.span,
        ..LinearSettings::default()
    };
    let keys: &[&str] = if with_file {
        keywords::LINEAR
    } else {
        &keywords::LINEAR[2..]
    };
    each_setting(
        block,
        diags,
        keys,
        "in a linear analysis",
        |c, key, kspan| match key {
            "file" => {
                let v = c.expect_path(key);
                set_once(&mut s.file, v, key, kspan, c.diags)
            }
            "position" => {
                let v = c.expect_name(key, "a position");
                set_once(&mut s.position, v, key, kspan, c.diags)
            }
            "offset_trend" => {
                if c.expect_literal(key, "order").is_none() {
                    return;
                }
                let v = c.expect_integer(key, "offset_trend order 2");
                if let Some(o) = &v {
                    if !(0..=MAX_TREND_ORDER as i64).contains(&o.value) {
                        c.diags.push(
                            Diagnostic::error(
                                "camp::value::out_of_range",
                                format!("an offset trend has order 0 to {MAX_TREND_ORDER}"),
                            )
                            .label(o.span, "out of range")
                            .help("the report fits a trend of order 2"),
                        );
                        return;
                    }
                }
                set_once(&mut s.trend_order, v, key, kspan, c.diags)
            }
            "settle" => {
                let v = c.expect_quantity(key, Dimension::Time);
                set_once(&mut s.settle, v, key, kspan, c.diags)
            }
            "field_source" => {
                let v = c.expect_name(key, "a field source");
                set_once(&mut s.field_source, v, key, kspan, c.diags)
            }
            "coil_correction" => {
                let v = c.expect_on_off(key);
                set_once(&mut s.coil_correction, v, key, kspan, c.diags)
            }
            "earthfield" => {
                const MODES: &[&str] = &["dynamic", "fixed", "off"];
                let mode = |w: &str| match w {
                    "dynamic" => Earthfield::Dynamic,
                    "fixed" => Earthfield::Fixed,
                    _ => Earthfield::Off,
                };
                if c.peek()
                    .and_then(word_of)
                    .is_some_and(|w| MODES.contains(&w))
                {
                    let Some(m) = c.expect_choice(key, MODES) else {
                        return;
                    };
                    for slot in s.earthfield.iter_mut() {
                        set_once(
                            slot,
                            Some(Spanned::new(mode(m.value), m.span)),
                            key,
                            kspan,
                            c.diags,
                        );
                    }
                    return;
                }
                let mut any = false;
                while let Some(a) = c.peek() {
                    let idx = match word_of(a) {
                        Some("x" | "X") => 0,
                        Some("y" | "Y") => 1,
                        Some("z" | "Z") => 2,
                        _ => break,
                    };
                    c.pos += 1;
                    let Some(m) = c.expect_choice(key, MODES) else {
                        return;
                    };
                    any = true;
                    let name = ["x", "y", "z"][idx];
                    set_once(
                        &mut s.earthfield[idx],
                        Some(Spanned::new(mode(m.value), m.span)),
                        &format!("earthfield {name}"),
                        a.span,
                        c.diags,
                    );
                }
                if !any {
                    c.missing(
                        key,
                        "`dynamic`, `fixed` or `off`, for all axes or per axis",
                        "earthfield x dynamic y dynamic z fixed",
                    );
                }
            }
            _ => {}
        },
    );
    s
}

fn lower_step(cur: &mut Cursor<'_, '_>, keyword: &str, span: Span) -> Option<Step> {
    let thermal_kind = if keyword == "thermal" {
        let k = cur.expect_choice("thermal", &["linear", "offset", "frequency"])?;
        Some(Spanned::new(
            match k.value {
                "linear" => ThermalKind::Linear,
                "offset" => ThermalKind::Offset,
                _ => ThermalKind::Frequency,
            },
            k.span,
        ))
    } else {
        None
    };
    let name = cur.expect_name(keyword, "a step name")?;
    let section = cur.optional_text();
    let block = cur.expect_block(keyword)?;
    let (parameter_file, rest) = split_parameter_file(block, cur.diags);
    let (text, rest) = split_text(&rest, cur.diags);
    let (reported_blocks, rest) = reported::split_reported(&rest, cur.diags);
    let block = &rest;
    let kind = match keyword {
        "linear" => StepKind::Linear(lower_linear_settings(block, cur.diags, true)),
        "offset" => {
            let mut s = OffsetSettings::default();
            each_setting(
                block,
                cur.diags,
                keywords::OFFSET,
                "in an offset analysis",
                |c, key, kspan| match key {
                    "file" => {
                        let v = c.expect_path(key);
                        set_once(&mut s.file, v, key, kspan, c.diags)
                    }
                    _ => {
                        let mut any = false;
                        while let Some(a) = c.peek() {
                            let axis = match word_of(a) {
                                Some("x" | "X") => SensorAxis::X,
                                Some("y" | "Y") => SensorAxis::Y,
                                Some("z" | "Z") => SensorAxis::Z,
                                _ => break,
                            };
                            c.pos += 1;
                            match c.peek().map(|p| (&p.kind, p.span)) {
                                Some((AtomKind::Pair(n, t), pspan)) => {
                                    c.pos += 1;
                                    any = true;
                                    if let Some(prev) =
                                        s.pairs.iter().find(|p| p.axis.value == axis)
                                    {
                                        c.diags.push(
                                            Diagnostic::error(
                                                "camp::syntax::duplicate_setting",
                                                format!("the pair for {axis} is given twice"),
                                            )
                                            .label(a.span, "given again here")
                                            .label(prev.axis.span, "first given here")
                                            .help("give one normal/turned pair per axis"),
                                        );
                                        continue;
                                    }
                                    s.pairs.push(PairDecl {
                                        axis: Spanned::new(axis, a.span),
                                        normal: Spanned::new(n.0.clone(), n.1),
                                        turned: Spanned::new(t.0.clone(), t.1),
                                        span: a.span.to(pspan),
                                    });
                                }
                                _ => {
                                    c.missing(
                                        key,
                                        "a normal/turned pair of positions",
                                        "pairs x 1/2 y 1/2 z 3/4",
                                    );
                                    return;
                                }
                            }
                        }
                        if !any {
                            c.missing(
                                key,
                                "an axis and a pair of positions",
                                "pairs x 1/2 y 1/2 z 3/4",
                            );
                        }
                    }
                },
            );
            StepKind::Offset(s)
        }
        "frequency" => {
            let mut s = FrequencySettings::default();
            each_setting(
                block,
                cur.diags,
                keywords::FREQUENCY,
                "in a frequency analysis",
                |c, key, kspan| match key {
                    "file" => {
                        let v = c.expect_path(key);
                        set_once(&mut s.file, v, key, kspan, c.diags)
                    }
                    "elevation" => {
                        let v = c.expect_quantity(key, Dimension::Angle);
                        set_once(&mut s.elevation, v, key, kspan, c.diags)
                    }
                    "azimuth" => {
                        let v = c.expect_quantity(key, Dimension::Angle);
                        set_once(&mut s.azimuth, v, key, kspan, c.diags)
                    }
                    "field" => {
                        let Some(n) = c.expect_name(key, "a coil axis") else {
                            return;
                        };
                        match coil_axis(&n.value) {
                            Some(ax) => set_once(
                                &mut s.field,
                                Some(Spanned::new(ax, n.span)),
                                key,
                                kspan,
                                c.diags,
                            ),
                            None => bad_axis(c.diags, &n.value, n.span, false),
                        }
                    }
                    "attenuator" => {
                        let v = c.expect_on_off(key);
                        set_once(&mut s.attenuator, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_choice(key, &["crossing", "fit"]).map(|m| {
                            Spanned::new(
                                if m.value == "fit" {
                                    CornerMethod::Fit
                                } else {
                                    CornerMethod::Crossing
                                },
                                m.span,
                            )
                        });
                        set_once(&mut s.corner, v, key, kspan, c.diags)
                    }
                },
            );
            StepKind::Frequency(s)
        }
        _ => {
            let kind = thermal_kind?;
            let mut s = ThermalSettings {
                kind,
                inputs: Vec::new(),
                inputs_span: None,
                order: None,
                sensor_channel: None,
                coil_channel: None,
            };
            each_setting(
                block,
                cur.diags,
                keywords::THERMAL,
                "in a thermal fit",
                |c, key, kspan| match key {
                    "inputs" => {
                        let Some((items, ispan)) = c.expect_items(key) else {
                            return;
                        };
                        s.inputs_span = Some(ispan);
                        for a in items {
                            match name_of(a) {
                            Some(n) => s.inputs.push(Spanned::new(n, a.span)),
                            None => c.diags.push(
                                Diagnostic::error("camp::syntax::unexpected_value", format!("expected a step name, found {}", a.kind.describe()))
                                    .label(a.span, "not a step name")
                                    .help("list the steps whose results are fitted, like `inputs [dc_env_0110, dc_low_0113]`"),
                            ),
                        }
                        }
                    }
                    "order" => {
                        let v = c.expect_integer(key, "order 1");
                        set_once(&mut s.order, v, key, kspan, c.diags)
                    }
                    "sensor" => {
                        let v = c.expect_name(key, "a channel");
                        set_once(&mut s.sensor_channel, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_name(key, "a channel");
                        set_once(&mut s.coil_channel, v, key, kspan, c.diags)
                    }
                },
            );
            StepKind::Thermal(s)
        }
    };
    let (reporting_kind, order) = match &kind {
        StepKind::Thermal(t) => (
            format!("thermal {}", t.kind.value.keyword()),
            t.order
                .as_ref()
                .map_or(1, |o| o.value.clamp(0, 64) as usize),
        ),
        other => (other.keyword().to_owned(), 0),
    };
    let reported = reported::lower_reported(&reported_blocks, &reporting_kind, order, cur.diags);
    Some(Step {
        name,
        section,
        parameter_file,
        text,
        reported,
        kind,
        span,
    })
}

/// Takes the statements that start with `key` out of a step's block and reads each with
/// `read`; whatever follows what `read` consumed goes back to the block, whose own settings
/// report it if it is not one of them. Returns the block without those statements.
fn split_statements(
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

/// Takes the `text "paragraph" ...` statements out of a step's block: every step may carry
/// the words of its report section, whatever its kind.
fn split_text(block: &Block, diags: &mut Vec<Diagnostic>) -> (Vec<Spanned<String>>, Block) {
    let mut paragraphs = Vec::new();
    let rest = split_statements(block, diags, "text", |c, _| {
        if let Some(first) = c.expect_text("text") {
            paragraphs.push(first);
            while let Some(more) = c.optional_text() {
                paragraphs.push(more);
            }
        }
    });
    (paragraphs, rest)
}

/// Takes the `parameter_file 'NAME'` setting, which every kind of step accepts, out of a
/// step's block; returns it and the block without it.
fn split_parameter_file(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
) -> (Option<Spanned<String>>, Block) {
    let mut found: Option<Spanned<String>> = None;
    let rest = split_statements(block, diags, "parameter_file", |c, kspan| {
        let v = c.expect_path("parameter_file");
        set_once(&mut found, v, "parameter_file", kspan, c.diags);
    });
    (found, rest)
}
