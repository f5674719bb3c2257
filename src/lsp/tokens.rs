//! Semantic tokens: what each word of a campaign is, as the language reads it (a keyword, a
//! step, a position, a program, a file, a number, a unit, text), so that an editor colours
//! names by kind where a TextMate grammar can only guess from their shape.

use lsp_types::{SemanticToken, SemanticTokenType, SemanticTokens, SemanticTokensLegend};
use std::collections::HashSet;

use super::document::Document;
use super::lines::Lines;
use super::symbols::Kind;
use crate::syntax::Span;
use crate::syntax::lower::keywords;
use crate::syntax::tree::{Atom, AtomKind, Statement};

/// The token types, in the order their indices refer to.
const TYPES: [SemanticTokenType; 8] = [
    SemanticTokenType::KEYWORD,
    SemanticTokenType::FUNCTION,  // a step
    SemanticTokenType::VARIABLE,  // a position
    SemanticTokenType::CLASS,     // a program
    SemanticTokenType::STRING,    // free text, a file name
    SemanticTokenType::NUMBER,    // a number, a date, a time
    SemanticTokenType::TYPE,      // a unit
    SemanticTokenType::PARAMETER, // an axis of a mapping
];

const KEYWORD: u32 = 0;
const STEP: u32 = 1;
const POSITION: u32 = 2;
const PROGRAM: u32 = 3;
const STRING: u32 = 4;
const NUMBER: u32 = 5;
const UNIT: u32 = 6;
const AXIS: u32 = 7;

/// The legend the server announces.
pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend {
        token_types: TYPES.to_vec(),
        token_modifiers: Vec::new(),
    }
}

/// Every keyword of every block.
fn all_keywords() -> HashSet<&'static str> {
    keywords::ALL
        .iter()
        .flat_map(|l| l.iter().copied())
        .collect()
}

/// The tokens of the whole document, in source order, encoded as the protocol wants them.
pub fn tokens(doc: &Document, lines: &Lines<'_>) -> SemanticTokens {
    let keywords = all_keywords();
    let mut spans: Vec<(Span, u32)> = Vec::new();
    fn walk(atoms: &[Atom], doc: &Document, keywords: &HashSet<&str>, out: &mut Vec<(Span, u32)>) {
        for atom in atoms {
            let name = doc
                .index
                .at(atom.span.start)
                .filter(|o| o.span == atom.span);
            let kind = match (&atom.kind, name.map(|o| o.kind)) {
                (_, Some(Kind::Step)) => Some(STEP),
                (_, Some(Kind::Position)) => Some(POSITION),
                (_, Some(Kind::Program)) => Some(PROGRAM),
                (AtomKind::Word(w), None) if keywords.contains(w.as_str()) => Some(KEYWORD),
                (AtomKind::Text(_) | AtomKind::Path(_), _) => Some(STRING),
                (AtomKind::Number(_) | AtomKind::Date(_) | AtomKind::Time(_), _) => Some(NUMBER),
                (AtomKind::Quantity(_, _, unit), _) => {
                    let written = doc
                        .text
                        .get(atom.span.start..unit.start.max(atom.span.start))
                        .unwrap_or_default();
                    let number_end = atom.span.start + written.trim_end().len();
                    out.push((Span::new(atom.span.start, number_end), NUMBER));
                    out.push((*unit, UNIT));
                    None
                }
                (AtomKind::Equation { lhs, rhs, .. }, _) => {
                    out.push((lhs.1, AXIS));
                    out.push((rhs.1, AXIS));
                    None
                }
                (AtomKind::Pair(a, b), _) => {
                    out.push((a.1, POSITION));
                    out.push((b.1, POSITION));
                    None
                }
                (AtomKind::List(items), _) => {
                    walk(items, doc, keywords, out);
                    None
                }
                _ => None,
            };
            if let Some(kind) = kind {
                out.push((atom.span, kind));
            }
        }
    }
    fn statements(
        list: &[Statement],
        doc: &Document,
        keywords: &HashSet<&str>,
        out: &mut Vec<(Span, u32)>,
    ) {
        for s in list {
            walk(&s.atoms, doc, keywords, out);
            if let Some(block) = &s.block {
                statements(&block.statements, doc, keywords, out);
            }
        }
    }
    if let Some(tree) = doc.tree.as_deref() {
        statements(tree, doc, &keywords, &mut spans);
    }
    spans.retain(|(s, _)| s.end > s.start);
    spans.sort_by_key(|(s, _)| s.start);
    let mut data = Vec::with_capacity(spans.len());
    let (mut line, mut character) = (0u32, 0u32);
    for (span, kind) in spans {
        let start = lines.position(span.start);
        let end = lines.position(span.end);
        // A token is one line; a text spanning lines (none the grammar reads) is left out.
        if end.line != start.line {
            continue;
        }
        let delta_line = start.line - line;
        let delta_start = if delta_line == 0 {
            start.character - character
        } else {
            start.character
        };
        data.push(SemanticToken {
            delta_line,
            delta_start,
            length: end.character - start.character,
            token_type: kind,
            token_modifiers_bitset: 0,
        });
        (line, character) = (start.line, start.character);
    }
    SemanticTokens {
        result_id: None,
        data,
    }
}
