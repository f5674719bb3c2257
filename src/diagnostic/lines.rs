//! Lines and columns of a campaign file, one convention for every output: a line ends at
//! `\n`, `\r\n` or a lone `\r`, lines and columns count from 1, and a column counts characters.
//! The index is built once per file, so locating every diagnostic of a file is linear in its
//! size, however many diagnostics there are.

use std::ops::Range;

/// Where the lines of one text start.
#[derive(Debug, Clone)]
pub struct LineIndex {
    /// Byte offset of the start of every line; the first is 0.
    starts: Vec<usize>,
    /// Byte offset of the end of every line's text (before its terminator).
    ends: Vec<usize>,
}

impl LineIndex {
    /// The lines of `text`.
    pub fn new(text: &str) -> Self {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        let mut ends = Vec::new();
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'\n' => {
                    ends.push(i);
                    starts.push(i + 1);
                }
                b'\r' => {
                    ends.push(i);
                    if bytes.get(i + 1) == Some(&b'\n') {
                        i += 1;
                    }
                    starts.push(i + 1);
                }
                _ => {}
            }
            i += 1;
        }
        ends.push(bytes.len());
        LineIndex { starts, ends }
    }

    /// Number of lines (a text without a line break has one).
    pub fn len(&self) -> usize {
        self.starts.len()
    }

    /// Whether there are no lines (never: an empty text has one, empty line).
    pub fn is_empty(&self) -> bool {
        self.starts.is_empty()
    }

    /// The 0-based line holding byte `offset` (a terminator belongs to its line).
    pub fn line_of(&self, offset: usize) -> usize {
        self.starts
            .partition_point(|s| *s <= offset)
            .saturating_sub(1)
    }

    /// The bytes of line `line`'s text (0-based), without its terminator.
    pub fn text_range(&self, line: usize) -> Range<usize> {
        self.starts[line]..self.ends[line]
    }

    /// The bytes of line `line` with its terminator.
    pub fn full_range(&self, line: usize) -> Range<usize> {
        let end = self
            .starts
            .get(line + 1)
            .copied()
            .unwrap_or(self.ends[line]);
        self.starts[line]..end
    }

    /// 1-based line and column (in characters) of byte `offset` of `text`, the text this
    /// index was built from. An offset inside a character counts as that character.
    pub fn line_col(&self, text: &str, offset: usize) -> (usize, usize) {
        let offset = floor_boundary(text, offset.min(text.len()));
        let line = self.line_of(offset);
        let start = self.starts[line];
        let end = offset.min(self.ends[line]).max(start);
        (line + 1, text[start..end].chars().count() + 1)
    }
}

/// The largest character boundary of `text` at or before `offset`.
pub fn floor_boundary(text: &str, mut offset: usize) -> usize {
    offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// The smallest character boundary of `text` at or after `offset`.
pub fn ceil_boundary(text: &str, mut offset: usize) -> usize {
    offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset += 1;
    }
    offset
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_ending_ends_a_line_and_columns_count_characters() {
        for (text, offset, expected) in [
            ("a\nbc", 3, (2, 2)),
            ("a\r\nbc", 4, (2, 2)),
            ("a\rbc", 3, (2, 2)),
            ("é\rxé", 6, (2, 3)),
            ("abc", 0, (1, 1)),
            ("abc", 3, (1, 4)),
            ("a\n", 2, (2, 1)),
        ] {
            let index = LineIndex::new(text);
            assert_eq!(
                index.line_col(text, offset),
                expected,
                "{text:?} at {offset}"
            );
        }
        let index = LineIndex::new("a\r\nb\rc\nd");
        assert_eq!(index.len(), 4);
        assert_eq!(index.text_range(1), 3..4);
        assert_eq!(index.full_range(0), 0..3);
        assert_eq!(index.line_of(2), 0, "the terminator belongs to its line");
    }
}
