//! The canonical layout of a campaign file, for `fluxcamp fmt` and the language server.
//!
//! The formatter rewrites only what lies between the words: every word, number, text and file
//! name, and every comment, is printed as written. The layout:
//! - four spaces of indentation per block level, and one more inside a `[` list that spans
//!   lines; a line that starts with `}` or `]` takes the level it closes to;
//! - one space between words (none where the author wrote none, as in `25s`), none before `,`
//!   and `;`, one after them, one around `=`, one on each side of `{` and `}` on a line, none
//!   inside `[ ]`;
//! - a data row (a statement of words that starts with a file name) separates its file name and
//!   its program by two spaces each, so the columns of a day's files line up;
//! - one space before a comment that ends a line; no spaces at the end of a line;
//! - runs of blank lines collapsed to one, none at the start or end of the file or of a block,
//!   one final line end, in the
//!   file's own line ending (`\r\n` if its first line ends so, else `\n`).
//!
//! The author's line breaks are kept: a one-line `{ a; b }` block stays on one line. A file that
//! does not parse is not formatted, and a layout that would parse to another tree (which no
//! input is known to give) is refused rather than written.

use super::parse::parse;
use super::span::Span;
use super::tree::{Atom, AtomKind, Statement};
use crate::diagnostic::Diagnostic;

/// Why a file was not formatted.
#[derive(Debug)]
pub enum FormatError {
    /// The file has a syntax error; nothing is formatted until it parses.
    Syntax(Box<Diagnostic>),
    /// The layout would change what the file says; the file is left as it is.
    WouldChangeMeaning,
}

impl std::fmt::Display for FormatError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FormatError::Syntax(d) => write!(f, "{}", d.message),
            FormatError::WouldChangeMeaning => f.write_str(
                "formatting would change what the file says, so it is left as it is; please report this file",
            ),
        }
    }
}

/// The file in its canonical layout.
pub fn format(src: &str) -> Result<String, FormatError> {
    let before = parse(src).map_err(FormatError::Syntax)?;
    let formatted = layout(src);
    match parse(&formatted) {
        Ok(after) if same_tree(&before, &after) => Ok(formatted),
        _ => Err(FormatError::WouldChangeMeaning),
    }
}

/// One piece of a line between gaps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Piece {
    /// A word, number, text, file name or any other run printed as written.
    Word,
    /// A file name in single quotes.
    Path,
    Open,
    Close,
    ListOpen,
    ListClose,
    Comma,
    Semicolon,
    Equals,
}

/// A piece, its text, and whether whitespace preceded it on its line.
#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    piece: Piece,
    text: &'a str,
    spaced: bool,
}

/// A physical line: its tokens and the comment that ends it.
#[derive(Debug, Default)]
struct Line<'a> {
    tokens: Vec<Token<'a>>,
    comment: Option<&'a str>,
}

impl Line<'_> {
    fn is_blank(&self) -> bool {
        self.tokens.is_empty() && self.comment.is_none()
    }
}

fn is_space(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\u{FEFF}')
}

fn is_special(c: char) -> bool {
    matches!(
        c,
        '{' | '}' | '[' | ']' | ',' | ';' | '=' | '"' | '\'' | '#' | '\n' | '\r'
    ) || is_space(c)
}

/// Splits `src` into physical lines of tokens. Quotes end at their closing quote or the line's
/// end, as the grammar's do, so a `#` in a text or file name is not a comment.
fn lines(src: &str) -> Vec<Line<'_>> {
    let mut lines = vec![Line::default()];
    let mut spaced = false;
    let mut rest = src;
    while let Some(c) = rest.chars().next() {
        let current = lines.last_mut().expect("there is always a line");
        let len = match c {
            '\n' | '\r' => {
                let len = if rest.starts_with("\r\n") { 2 } else { 1 };
                lines.push(Line::default());
                spaced = false;
                rest = &rest[len..];
                continue;
            }
            c if is_space(c) => {
                spaced = true;
                rest = &rest[c.len_utf8()..];
                continue;
            }
            '#' => {
                let end = rest.find(['\n', '\r']).unwrap_or(rest.len());
                current.comment = Some(rest[..end].trim_end_matches([' ', '\t']));
                rest = &rest[end..];
                continue;
            }
            '"' => quoted_len(rest, '"'),
            '\'' => quoted_len(rest, '\''),
            '{' | '}' | '[' | ']' | ',' | ';' | '=' => 1,
            _ => rest.find(is_special).unwrap_or(rest.len()),
        };
        let piece = match c {
            '{' => Piece::Open,
            '}' => Piece::Close,
            '[' => Piece::ListOpen,
            ']' => Piece::ListClose,
            ',' => Piece::Comma,
            ';' => Piece::Semicolon,
            '=' => Piece::Equals,
            '\'' => Piece::Path,
            _ => Piece::Word,
        };
        current.tokens.push(Token {
            piece,
            text: &rest[..len],
            spaced,
        });
        spaced = false;
        rest = &rest[len..];
    }
    lines
}

/// The length of the quoted run at the start of `rest`: to its closing quote, or to the end of
/// its line when there is none. Only double quotes know the escape `\"`.
fn quoted_len(rest: &str, quote: char) -> usize {
    let mut chars = rest.char_indices().skip(1);
    while let Some((i, c)) = chars.next() {
        match c {
            '\n' | '\r' => return i,
            '\\' if quote == '"' => {
                chars.next();
            }
            c if c == quote => return i + 1,
            _ => {}
        }
    }
    rest.len()
}

/// The gap printed between two tokens of one line.
fn gap(previous: Token<'_>, next: Token<'_>) -> &'static str {
    use Piece::*;
    match (previous.piece, next.piece) {
        (_, Comma | Semicolon | ListClose) | (ListOpen, _) => "",
        (Comma | Semicolon, _) | (Equals, _) | (_, Equals) => " ",
        (Open | Close, _) | (_, Open | Close) => " ",
        _ if next.spaced => " ",
        _ => "",
    }
}

/// Whether a line is one data row: words only, the first a file name.
fn is_data_row(line: &Line<'_>) -> bool {
    line.tokens.len() >= 2
        && line.tokens[0].piece == Piece::Path
        && line.tokens[1..]
            .iter()
            .all(|t| matches!(t.piece, Piece::Word | Piece::Path))
}

/// The canonical layout of `src`, whether or not it parses.
fn layout(src: &str) -> String {
    let newline = match src.find(['\n', '\r']) {
        Some(i) if src[i..].starts_with("\r\n") => "\r\n",
        _ => "\n",
    };
    let mut out = String::with_capacity(src.len());
    let mut depth: usize = 0;
    let mut in_list = false;
    let mut pending_blank = false;
    let mut opened_block = false;
    for line in lines(src) {
        if line.is_blank() {
            pending_blank = !out.is_empty() && !opened_block;
            continue;
        }
        let first = line.tokens.first().map(|t| t.piece);
        if pending_blank && first != Some(Piece::Close) {
            out.push_str(newline);
        }
        pending_blank = false;
        opened_block =
            line.comment.is_none() && line.tokens.last().map(|t| t.piece) == Some(Piece::Open);
        let leading_closes = line
            .tokens
            .iter()
            .take_while(|t| t.piece == Piece::Close)
            .count();
        let closes_list = first == Some(Piece::ListClose);
        let level = depth.saturating_sub(leading_closes) + usize::from(in_list && !closes_list);
        for _ in 0..level {
            out.push_str("    ");
        }
        let data_row = depth > 0 && !in_list && is_data_row(&line);
        let mut previous: Option<Token<'_>> = None;
        for (i, &token) in line.tokens.iter().enumerate() {
            if let Some(p) = previous {
                out.push_str(if data_row && i <= 2 {
                    "  "
                } else {
                    gap(p, token)
                });
            }
            out.push_str(token.text);
            match token.piece {
                Piece::Open => depth += 1,
                Piece::Close => depth = depth.saturating_sub(1),
                Piece::ListOpen => in_list = true,
                Piece::ListClose => in_list = false,
                _ => {}
            }
            previous = Some(token);
        }
        if let Some(comment) = line.comment {
            if previous.is_some() {
                out.push(' ');
            }
            out.push_str(comment);
        }
        out.push_str(newline);
    }
    out
}

/// Whether two parses say the same: the same statements and atoms, wherever they stand.
fn same_tree(a: &[Statement], b: &[Statement]) -> bool {
    fn statement(a: &Statement, b: &Statement) -> bool {
        atoms(&a.atoms, &b.atoms)
            && match (&a.block, &b.block) {
                (None, None) => true,
                (Some(x), Some(y)) => {
                    x.statements.len() == y.statements.len()
                        && x.statements
                            .iter()
                            .zip(&y.statements)
                            .all(|(s, t)| statement(s, t))
                }
                _ => false,
            }
    }
    fn atoms(a: &[Atom], b: &[Atom]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| atom(&x.kind, &y.kind))
    }
    fn atom(a: &AtomKind, b: &AtomKind) -> bool {
        use AtomKind::*;
        let name = |x: &(String, Span), y: &(String, Span)| x.0 == y.0;
        match (a, b) {
            (Quantity(n, u, _), Quantity(m, v, _)) => same_number(n, m) && u == v,
            (Number(n), Number(m)) => same_number(n, m),
            (
                Equation { lhs, negative, rhs },
                Equation {
                    lhs: l,
                    negative: n,
                    rhs: r,
                },
            ) => name(lhs, l) && negative == n && name(rhs, r),
            (Pair(x, y), Pair(v, w)) => name(x, v) && name(y, w),
            (List(x), List(y)) => atoms(x, y),
            _ => a == b,
        }
    }
    fn same_number(a: &super::tree::Number, b: &super::tree::Number) -> bool {
        a.value.to_bits() == b.value.to_bits()
            && a.plus_minus == b.plus_minus
            && a.integral == b.integral
    }
    a.len() == b.len() && a.iter().zip(b).all(|(s, t)| statement(s, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(src: &str) -> String {
        format(src).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn indents_by_block_and_list_and_collapses_spaces() {
        let src = "day 2014-01-10   {\n\tposition   1\n  data   {\n'a.CCR'   NULL.MAG\n }\n}\nlinear a {\ninputs [\n a,b ,\n c\n   ]\n}\n";
        assert_eq!(
            fmt(src),
            "day 2014-01-10 {\n    position 1\n    data {\n        'a.CCR'  NULL.MAG\n    }\n}\nlinear a {\n    inputs [\n        a, b,\n        c\n    ]\n}\n"
        );
    }

    #[test]
    fn keeps_comments_texts_and_adjacency() {
        let src = "# head   comment   \n\n\n\nnote   \"a  #  b\"   # tail  \nx   25s  'p # q'\nX_m=-Z_c\n";
        assert_eq!(
            fmt(src),
            "# head   comment\n\nnote \"a  #  b\" # tail\nx 25s 'p # q'\nX_m = -Z_c\n"
        );
    }

    #[test]
    fn one_line_blocks_stay_on_one_line() {
        assert_eq!(
            fmt("linear a \"x\"{file 'f'  ;parameter_file 'p'}\n"),
            "linear a \"x\" { file 'f'; parameter_file 'p' }\n"
        );
    }

    #[test]
    fn keeps_the_files_line_ending() {
        assert_eq!(fmt("a {\r\nb\r\n}"), "a {\r\n    b\r\n}\r\n");
    }

    #[test]
    fn a_file_with_a_syntax_error_is_not_formatted() {
        assert!(matches!(format("a {\n"), Err(FormatError::Syntax(_))));
    }
}
