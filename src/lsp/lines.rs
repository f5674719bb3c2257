//! Byte offsets into a document and the line/character positions of LSP, in the encoding the
//! client and server agreed on: UTF-16 code units (the protocol's default) or UTF-8 bytes.
//! `°`, `±` and `ü` are two bytes but one UTF-16 unit, so the two differ on many campaign lines.

use lsp_types::{Position, Range};

use crate::syntax::Span;

/// How a position's `character` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-16 code units.
    Utf16,
    /// UTF-8 bytes.
    Utf8,
}

/// The start of every line of one text, for conversions both ways.
#[derive(Debug, Clone)]
pub struct Lines<'a> {
    text: &'a str,
    starts: Vec<usize>,
    encoding: Encoding,
}

impl<'a> Lines<'a> {
    /// The lines of `text`, ended by `\n`, `\r\n` or a lone `\r` as LSP counts them.
    pub fn new(text: &'a str, encoding: Encoding) -> Self {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'\r' if bytes.get(i + 1) == Some(&b'\n') => {
                    starts.push(i + 2);
                    i += 2;
                    continue;
                }
                b'\r' | b'\n' => starts.push(i + 1),
                _ => {}
            }
            i += 1;
        }
        Lines {
            text,
            starts,
            encoding,
        }
    }

    /// The position of byte `offset` (clamped to the text and to a character boundary).
    pub fn position(&self, offset: usize) -> Position {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let prefix = &self.text[self.starts[line]..offset];
        let character = match self.encoding {
            Encoding::Utf16 => prefix.encode_utf16().count(),
            Encoding::Utf8 => prefix.len(),
        };
        Position::new(line as u32, character as u32)
    }

    /// The byte offset of `position`; a character past its line's end is the line's end, a line
    /// past the text's end is the text's end, as the protocol asks.
    pub fn offset(&self, position: Position) -> usize {
        let Some(&start) = self.starts.get(position.line as usize) else {
            return self.text.len();
        };
        let end = self
            .starts
            .get(position.line as usize + 1)
            .copied()
            .unwrap_or(self.text.len());
        let line = self.text[start..end].trim_end_matches(['\n', '\r']);
        let wanted = position.character as usize;
        let mut units = 0;
        for (i, c) in line.char_indices() {
            if units >= wanted {
                return start + i;
            }
            units += match self.encoding {
                Encoding::Utf16 => c.len_utf16(),
                Encoding::Utf8 => c.len_utf8(),
            };
        }
        start + line.len()
    }

    /// The range of `span`.
    pub fn range(&self, span: Span) -> Range {
        Range::new(self.position(span.start), self.position(span.end))
    }

    /// The range of the whole text.
    pub fn whole(&self) -> Range {
        Range::new(Position::new(0, 0), self.position(self.text.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_degree_sign_is_one_utf16_unit_and_two_bytes() {
        let text = "day {\n    target -10 °C x\r\ny\rz";
        let at_x = text.find('x').expect("x");
        let utf16 = Lines::new(text, Encoding::Utf16);
        let utf8 = Lines::new(text, Encoding::Utf8);
        assert_eq!(utf16.position(at_x), Position::new(1, 18));
        assert_eq!(utf8.position(at_x), Position::new(1, 19));
        assert_eq!(utf16.offset(Position::new(1, 18)), at_x);
        assert_eq!(
            utf16.position(text.rfind('y').expect("y")),
            Position::new(2, 0)
        );
        assert_eq!(
            utf16.position(text.rfind('z').expect("z")),
            Position::new(3, 0)
        );
        assert_eq!(
            utf16.offset(Position::new(1, 99)),
            at_x + 1,
            "past the line's end"
        );
        assert_eq!(
            utf16.offset(Position::new(9, 0)),
            text.len(),
            "past the text's end"
        );
    }

    proptest! {
        #[test]
        fn offset_to_position_and_back(text in "[a-z °±ü\\n\\r\u{1F600}]{0,40}", pick in 0usize..64) {
            for encoding in [Encoding::Utf16, Encoding::Utf8] {
                let lines = Lines::new(&text, encoding);
                let mut offset = pick.min(text.len());
                while !text.is_char_boundary(offset) { offset -= 1; }
                // Inside a `\r\n` there is no position of its own.
                if offset > 0 && text[..offset].ends_with('\r') && text[offset..].starts_with('\n') {
                    continue;
                }
                prop_assert_eq!(lines.offset(lines.position(offset)), offset);
            }
        }
    }
}
