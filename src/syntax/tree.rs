//! The untyped syntax tree: statements made of atoms, with optional blocks.
//!
//! This is what the grammar produces. It knows the shape of a file (lines, blocks, values) but
//! not what any keyword means; [`super::lower`] turns it into the typed [`super::Campaign`].

use super::span::Span;
use super::units::Unit;

/// One statement: a line of atoms, optionally followed by a `{ ... }` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Statement {
    /// The words and values on the line, in order.
    pub atoms: Vec<Atom>,
    /// The block that ends the line, if any.
    pub block: Option<Block>,
    /// The whole statement, block included.
    pub span: Span,
}

/// A `{ ... }` block of statements.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// The statements inside the braces.
    pub statements: Vec<Statement>,
    /// From `{` to `}` inclusive.
    pub span: Span,
}

/// A number as written: its value and whether it was written with `±`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number {
    /// The value (for `±5`, `5`).
    pub value: f64,
    /// Written as `±value`.
    pub plus_minus: bool,
    /// Written without a fractional part or exponent (`12`, `-3`).
    pub integral: bool,
    /// The value of one unit in the last digit written, in the number's own unit: `0.001`
    /// for `21.089`, `1e-6` for `9.98815e-1`, `1/3600` (deg) for `+89°41′1″`. A printed
    /// value is known to half of it.
    pub resolution: f64,
}

/// A calendar date as written (`2014-01-10`), not yet validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Date {
    /// Four-digit year.
    pub year: u16,
    /// Month, 1–12 once validated.
    pub month: u8,
    /// Day of month, 1–31 once validated.
    pub day: u8,
}

impl Date {
    /// Whether the date exists in the Gregorian calendar.
    pub fn is_valid(&self) -> bool {
        let leap = (self.year.is_multiple_of(4) && !self.year.is_multiple_of(100))
            || self.year.is_multiple_of(400);
        let days = match self.month {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if leap => 29,
            2 => 28,
            _ => return false,
        };
        (1..=days).contains(&self.day)
    }

    /// Days since 1970-01-01 (proleptic Gregorian): differences of dates in whole days.
    pub fn days_since_1970(&self) -> i64 {
        let (y, m, d) = (
            i64::from(self.year),
            i64::from(self.month),
            i64::from(self.day),
        );
        let y = if m <= 2 { y - 1 } else { y };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let mp = (m + 9) % 12;
        let doy = (153 * mp + 2) / 5 + d - 1;
        let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
        era * 146_097 + doe - 719_468
    }
}

impl std::fmt::Display for Date {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:04}-{:02}-{:02}", self.year, self.month, self.day)
    }
}

/// A time of day as written (`07:42`, `08:21:13`), not yet validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TimeOfDay {
    /// Hour, 0–23 once validated.
    pub hour: u8,
    /// Minute, 0–59 once validated.
    pub minute: u8,
    /// Second, 0–59 once validated.
    pub second: u8,
}

impl TimeOfDay {
    /// Whether the time exists on a 24-hour clock.
    pub fn is_valid(&self) -> bool {
        self.hour < 24 && self.minute < 60 && self.second < 60
    }

    /// Seconds since midnight.
    pub fn seconds(&self) -> u32 {
        u32::from(self.hour) * 3600 + u32::from(self.minute) * 60 + u32::from(self.second)
    }
}

impl std::fmt::Display for TimeOfDay {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.second == 0 {
            write!(f, "{:02}:{:02}", self.hour, self.minute)
        } else {
            write!(f, "{:02}:{:02}:{:02}", self.hour, self.minute, self.second)
        }
    }
}

/// One word or value on a line.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// What was written.
    pub kind: AtomKind,
    /// Where.
    pub span: Span,
}

/// The kinds of atom the grammar knows.
#[derive(Debug, Clone, PartialEq)]
pub enum AtomKind {
    /// A bare word: a keyword or a name (`dwell`, `LIN11000XYZ.MAG`, `T59`).
    Word(String),
    /// Free text in double quotes, escapes resolved.
    Text(String),
    /// A file name in single quotes, verbatim.
    Path(String),
    /// A number without a unit.
    Number(Number),
    /// A number with a unit (`25 s`, `-10 °C`).
    Quantity(Number, Unit, Span),
    /// A date.
    Date(Date),
    /// A time of day.
    Time(TimeOfDay),
    /// One line of an axis mapping, `X_m = -Z_c`.
    Equation {
        /// The left-hand side and its span.
        lhs: (String, Span),
        /// Whether the right-hand side has a `-`.
        negative: bool,
        /// The right-hand side without its sign, and the span of the signed side.
        rhs: (String, Span),
    },
    /// A `normal/turned` position pair, `1/2`.
    Pair((String, Span), (String, Span)),
    /// A bracketed list `[a, b, c]`.
    List(Vec<Atom>),
}

impl AtomKind {
    /// How the atom is called in messages ("a number", "free text").
    pub fn describe(&self) -> &'static str {
        match self {
            AtomKind::Word(_) => "a word",
            AtomKind::Text(_) => "free text",
            AtomKind::Path(_) => "a file name",
            AtomKind::Number(_) => "a number",
            AtomKind::Quantity(..) => "a quantity",
            AtomKind::Date(_) => "a date",
            AtomKind::Time(_) => "a time",
            AtomKind::Equation { .. } => "an axis mapping",
            AtomKind::Pair(..) => "a position pair",
            AtomKind::List(_) => "a list",
        }
    }
}
