//! How a data table's file names carry the date and time they were recorded at.
//!
//! A pattern such as `YY-MM-DD\hh-mm-ss*` (the Magnetsrode facility's, the default) or
//! `mag_YYYYMMDD_hhmmss.csv` is matched against the whole name: `YYYY`, `YY`, `MM`, `DD`, `hh`,
//! `mm` and `ss` each read that many digits, `*` reads any characters, `\` and `/` match either
//! folder separator, and every other character stands for itself. A two-digit year is read in
//! the century of the day the row is listed under, so `99-04-12` under `day 1999-04-12` is 1999.

use crate::syntax::tree::Date;

/// The facility's naming, which a table that declares none follows.
pub const FACILITY_NAMING: &str = "YY-MM-DD\\hh-mm-ss*";

/// The longest pattern read: longer than any file name a file system keeps.
pub const MAX_PATTERN_CHARS: usize = 255;

/// One piece of a file-name pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Piece {
    /// Digits of one field.
    Field(Field),
    /// Any run of characters.
    Any,
    /// A folder separator, `\` or `/`.
    Separator,
    /// One character as written.
    Literal(char),
}

/// A date or time field of a name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    Year4,
    Year2,
    Month,
    Day,
    Hour,
    Minute,
    Second,
}

impl Field {
    const ALL: [(&'static str, Field); 7] = [
        ("YYYY", Field::Year4),
        ("YY", Field::Year2),
        ("MM", Field::Month),
        ("DD", Field::Day),
        ("hh", Field::Hour),
        ("mm", Field::Minute),
        ("ss", Field::Second),
    ];

    fn width(self) -> usize {
        match self {
            Field::Year4 => 4,
            _ => 2,
        }
    }

    fn slot(self) -> usize {
        match self {
            Field::Year4 | Field::Year2 => 0,
            Field::Month => 1,
            Field::Day => 2,
            Field::Hour => 3,
            Field::Minute => 4,
            Field::Second => 5,
        }
    }
}

/// A checked file-name pattern.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileNaming {
    pieces: Vec<Piece>,
    text: String,
}

/// When a recording started, from its name or its row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Stamp {
    /// The day it was recorded on.
    pub date: Date,
    /// Seconds since that day's midnight.
    pub time_of_day_s: u32,
}

impl Stamp {
    /// The time of day as `HH:MM:SS`.
    pub fn clock(&self) -> String {
        let t = self.time_of_day_s;
        format!("{:02}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
    }
}

impl FileNaming {
    /// Reads a pattern; the error says what is wrong with it. A pattern must carry the hour
    /// and the minute (a recording's start is what the name is read for), each field at most
    /// once and one year at most.
    pub fn parse(text: &str) -> Result<Self, String> {
        if text.chars().count() > MAX_PATTERN_CHARS {
            return Err(format!(
                "the pattern is {} characters long; a file name pattern has at most {MAX_PATTERN_CHARS}",
                text.chars().count()
            ));
        }
        let mut pieces = Vec::new();
        let mut seen = [false; 6];
        let mut rest = text;
        while let Some(c) = rest.chars().next() {
            if let Some((token, field)) = Field::ALL.iter().find(|(t, _)| rest.starts_with(t)) {
                if std::mem::replace(&mut seen[field.slot()], true) {
                    let what = if field.slot() == 0 {
                        "a year".to_owned()
                    } else {
                        format!("`{token}`")
                    };
                    return Err(format!("`{text}` has {what} twice"));
                }
                pieces.push(Piece::Field(*field));
                rest = &rest[token.len()..];
                continue;
            }
            pieces.push(match c {
                '*' => Piece::Any,
                '\\' | '/' => Piece::Separator,
                c => Piece::Literal(c),
            });
            rest = &rest[c.len_utf8()..];
        }
        if !(seen[3] && seen[4]) {
            return Err(format!(
                "`{text}` carries no time of day: a pattern needs `hh` and `mm` (and `ss` where names carry seconds)"
            ));
        }
        if (seen[1] || seen[2]) && !(seen[0] && seen[1] && seen[2]) {
            return Err(format!(
                "`{text}` carries part of a date: write all of `YY` (or `YYYY`), `MM` and `DD`, or none"
            ));
        }
        Ok(FileNaming {
            pieces,
            text: text.to_owned(),
        })
    }

    /// The facility's naming, `YY-MM-DD\hh-mm-ss*`.
    pub fn facility() -> Self {
        Self::parse(FACILITY_NAMING).expect("the facility's pattern is valid")
    }

    /// The pattern as written.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Whether names carry their date (not only the time of day).
    pub fn carries_date(&self) -> bool {
        self.pieces
            .iter()
            .any(|p| matches!(p, Piece::Field(Field::Year2 | Field::Year4)))
    }

    /// When the recording named `name` started, for a row listed under `day`; `None` where
    /// the name does not follow the pattern or names a date or time that does not exist. A
    /// name without a date is taken as recorded on `day`.
    pub fn stamp(&self, name: &str, day: Date) -> Option<Stamp> {
        let chars: Vec<char> = name.chars().collect();
        let mut values = [None; 6];
        let mut failed = std::collections::HashSet::new();
        if !self.matches(0, &chars, 0, &mut values, &mut failed) {
            return None;
        }
        let year = match self.pieces.iter().find_map(|p| match p {
            Piece::Field(f @ (Field::Year2 | Field::Year4)) => Some(*f),
            _ => None,
        }) {
            None => day.year,
            Some(Field::Year4) => u16::try_from(values[0]?).ok()?,
            Some(_) => century_nearest(values[0]?, day.year)?,
        };
        let date = if self.carries_date() {
            Date {
                year,
                month: u8::try_from(values[1]?).ok()?,
                day: u8::try_from(values[2]?).ok()?,
            }
        } else {
            day
        };
        let (h, m, s) = (values[3]?, values[4]?, values[5].unwrap_or(0));
        (date.is_valid() && h < 24 && m < 60 && s < 60).then_some(Stamp {
            date,
            time_of_day_s: h * 3600 + m * 60 + s,
        })
    }

    /// Matches the pieces from `piece` on against `name[at..]`, filling `values`; `failed`
    /// remembers the states that cannot match, so any pattern matches in time linear in its
    /// pieces times the name's length.
    fn matches(
        &self,
        piece: usize,
        name: &[char],
        at: usize,
        values: &mut [Option<u32>; 6],
        failed: &mut std::collections::HashSet<(usize, usize)>,
    ) -> bool {
        if failed.contains(&(piece, at)) {
            return false;
        }
        let ok = match self.pieces.get(piece) {
            None => at == name.len(),
            Some(Piece::Any) => {
                (at..=name.len()).any(|next| self.matches(piece + 1, name, next, values, failed))
            }
            Some(Piece::Separator) => {
                matches!(name.get(at), Some('\\' | '/'))
                    && self.matches(piece + 1, name, at + 1, values, failed)
            }
            Some(Piece::Literal(c)) => {
                name.get(at) == Some(c) && self.matches(piece + 1, name, at + 1, values, failed)
            }
            Some(Piece::Field(f)) => {
                let end = at + f.width();
                let digits = name
                    .get(at..end)
                    .filter(|d| d.iter().all(char::is_ascii_digit));
                match digits {
                    Some(d) => {
                        let v = d
                            .iter()
                            .fold(0, |v, c| v * 10 + c.to_digit(10).unwrap_or(0));
                        let before = values[f.slot()].replace(v);
                        let ok = self.matches(piece + 1, name, end, values, failed);
                        if !ok {
                            values[f.slot()] = before;
                        }
                        ok
                    }
                    None => false,
                }
            }
        };
        if !ok {
            failed.insert((piece, at));
        }
        ok
    }
}

/// The year ending in `two_digits` nearest to `near` (so `99` near 2001 is 1999).
fn century_nearest(two_digits: u32, near: u16) -> Option<u16> {
    let near = i64::from(near);
    let base = near - near.rem_euclid(100) + i64::from(two_digits);
    let best = [base - 100, base, base + 100]
        .into_iter()
        .min_by_key(|y| (y - near).abs())?;
    u16::try_from(best).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn day(year: u16, month: u8, day: u8) -> Date {
        Date { year, month, day }
    }

    #[test]
    fn the_facility_form_reads_date_and_time() {
        let n = FileNaming::facility();
        let s = n.stamp("14-01-10\\17-37-32.CCR", day(2014, 1, 10)).unwrap();
        assert_eq!((s.date, s.time_of_day_s), (day(2014, 1, 10), 63452));
        assert_eq!(
            n.stamp("14-01-10/17-37-32.CCR", day(2014, 1, 10)),
            Some(s),
            "either separator"
        );
        assert_eq!(n.stamp("14-01-10\\25-00-00.CCR", day(2014, 1, 10)), None);
        assert_eq!(n.stamp("nothing", day(2014, 1, 10)), None);
    }

    #[test]
    fn a_two_digit_year_is_read_in_the_days_century() {
        let n = FileNaming::facility();
        let s = n.stamp("99-04-12\\08-00-00.CCR", day(1999, 4, 12)).unwrap();
        assert_eq!(s.date, day(1999, 4, 12));
        let s = n.stamp("99-12-31\\23-00-00.CCR", day(2000, 1, 1)).unwrap();
        assert_eq!(s.date.year, 1999, "the nearest century, not 2099");
    }

    #[test]
    fn other_namings_and_wildcards() {
        let n = FileNaming::parse("mag_YYYYMMDD_hhmmss*.csv").unwrap();
        let s = n
            .stamp("mag_20260302_091000_ob_burst.csv", day(2026, 3, 2))
            .unwrap();
        assert_eq!((s.date, s.clock()), (day(2026, 3, 2), "09:10:00".into()));
        let t = FileNaming::parse("run*_hh.mm.csv").unwrap();
        assert!(!t.carries_date());
        let s = t.stamp("run_017_14.05.csv", day(2026, 3, 2)).unwrap();
        assert_eq!(
            (s.date, s.time_of_day_s),
            (day(2026, 3, 2), 14 * 3600 + 300)
        );
        assert_eq!(t.stamp("run_017_14.05.txt", day(2026, 3, 2)), None);
    }

    #[test]
    fn bad_patterns_say_why() {
        assert!(
            FileNaming::parse("YYYY-MM-DD")
                .unwrap_err()
                .contains("no time of day")
        );
        assert!(FileNaming::parse("hh-mm-hh").unwrap_err().contains("twice"));
        assert!(
            FileNaming::parse("YY-YYYY_hhmm")
                .unwrap_err()
                .contains("a year twice")
        );
        assert!(
            FileNaming::parse("MM-DD_hhmm")
                .unwrap_err()
                .contains("part of a date")
        );
    }

    #[test]
    fn many_wildcards_match_quickly() {
        let n = FileNaming::parse(&format!("{}hh-mm", "*".repeat(40))).unwrap();
        let name = format!("{}12-30", "-".repeat(300));
        assert_eq!(
            n.stamp(&name, day(2026, 1, 1)).unwrap().time_of_day_s,
            45000
        );
        assert_eq!(n.stamp(&"-".repeat(300), day(2026, 1, 1)), None);
    }
}
