//! Byte offsets into a document and the line/character positions of LSP, in the encoding the
//! client and server agreed on: UTF-16 code units (the protocol's default) or UTF-8 bytes.
//! `°`, `±` and `ü` are two bytes but one UTF-16 unit, so the two differ on many campaign lines.

use lsp_types::{Position, Range};

use crate::diagnostic::lines::{LineIndex, floor_boundary};
use crate::syntax::Span;

/// How a position's `character` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-16 code units.
    Utf16,
    /// UTF-8 bytes.
    Utf8,
}

/// The lines of one text (the checker's [`LineIndex`]), for conversions both ways.
#[derive(Debug, Clone)]
pub struct Lines<'a> {
    text: &'a str,
    index: LineIndex,
    encoding: Encoding,
}

impl<'a> Lines<'a> {
    /// The lines of `text`, ended by `\n`, `\r\n` or a lone `\r` as LSP counts them.
    pub fn new(text: &'a str, encoding: Encoding) -> Self {
        Lines {
            text,
            index: LineIndex::new(text),
            encoding,
        }
    }

    /// The position of byte `offset` (clamped to the text, to a character boundary and to the
    /// end of its line's text).
    pub fn position(&self, offset: usize) -> Position {
        let offset = floor_boundary(self.text, offset);
        let line = self.index.line_of(offset);
        let range = self.index.text_range(line);
        let prefix = &self.text[range.start..offset.clamp(range.start, range.end)];
        let character = match self.encoding {
            Encoding::Utf16 => prefix.encode_utf16().count(),
            Encoding::Utf8 => prefix.len(),
        };
        Position::new(line as u32, character as u32)
    }

    /// The byte offset of `position`; a character past its line's end is the line's end, a line
    /// past the text's end is the text's end, as the protocol asks.
    pub fn offset(&self, position: Position) -> usize {
        let line = position.line as usize;
        if line >= self.index.len() {
            return self.text.len();
        }
        let range = self.index.text_range(line);
        let wanted = position.character as usize;
        let mut units = 0;
        for (i, c) in self.text[range.clone()].char_indices() {
            if units >= wanted {
                return range.start + i;
            }
            units += match self.encoding {
                Encoding::Utf16 => c.len_utf16(),
                Encoding::Utf8 => c.len_utf8(),
            };
        }
        range.end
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
