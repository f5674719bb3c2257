//! Rename: a step, position, program or measurement file renamed at its declaration and every
//! use, each occurrence written as it was (a program with or without its `.MAG`, a file name
//! inside its quotes). A name that is not one, or one already declared, is refused with the
//! reason.

use lsp_types::{Range, TextEdit, WorkspaceEdit};
use std::collections::HashMap;

use super::symbols::{Kind, Occurrence};
use super::{Server, at, lines::Lines};
use crate::syntax::Span;

/// The part of an occurrence a new name replaces: a file name without its quotes.
fn name_span(o: &Occurrence) -> Span {
    if o.kind == Kind::File && o.span.end >= o.span.start + 2 {
        Span::new(o.span.start + 1, o.span.end - 1)
    } else {
        o.span
    }
}

/// Why `new` cannot name a `kind`, if it cannot.
fn invalid(kind: Kind, new: &str) -> Option<String> {
    let word = crate::syntax::parse::is_word;
    let ok = match kind {
        Kind::Step | Kind::Program => word(new),
        Kind::Position => word(new) || (!new.is_empty() && new.chars().all(|c| c.is_ascii_digit())),
        Kind::File => {
            !new.trim().is_empty() && !new.contains(['\'', '\n', '\r']) && new == new.trim()
        }
    };
    (!ok).then(|| match kind {
        Kind::File => "a file name cannot be empty, hold a `'` or a line break, or start or end with white space".to_owned(),
        Kind::Position => "a position is named by a word or a whole number".to_owned(),
        _ => format!(
            "a {} is named by a word: a letter or `_`, then letters, digits, `_` or `.`",
            kind.word()
        ),
    })
}

impl Server<'_> {
    /// The occurrence under the request's position and the document it is in.
    fn renamed(
        &self,
        params: &serde_json::Value,
    ) -> Option<(&super::Document, lsp_types::Uri, Occurrence, Lines<'_>)> {
        let (_, position) = at(params)?;
        let (doc, uri) = self.document(params)?;
        let lines = Lines::new(&doc.text, self.encoding);
        let here = doc.index.at(lines.offset(position))?.clone();
        Some((doc, uri, here, lines))
    }

    /// `textDocument/prepareRename`: the range of the name under the cursor, without quotes.
    pub(super) fn prepare_rename(&self, params: &serde_json::Value) -> serde_json::Value {
        self.renamed(params)
            .and_then(|(_, _, here, lines)| {
                let range: Range = lines.range(name_span(&here));
                serde_json::to_value(range).ok()
            })
            .unwrap_or(serde_json::Value::Null)
    }

    /// `textDocument/rename`: the edits, or why the new name cannot be taken.
    pub(super) fn rename(&self, params: &serde_json::Value) -> Result<serde_json::Value, String> {
        let Some((doc, uri, here, lines)) = self.renamed(params) else {
            return Ok(serde_json::Value::Null);
        };
        let new = params
            .get("newName")
            .and_then(|n| n.as_str())
            .ok_or("the request names no new name")?;
        if let Some(why) = invalid(here.kind, new) {
            return Err(format!("cannot rename to `{new}`: {why}"));
        }
        let key = if here.kind == Kind::Program {
            new.strip_suffix(".MAG").unwrap_or(new)
        } else {
            new
        };
        if key != here.name && doc.index.declaration(here.kind, key).is_some() {
            return Err(format!(
                "a {} named `{key}` is declared already",
                here.kind.word()
            ));
        }
        let edits: Vec<TextEdit> = doc
            .index
            .occurrences_of(here.kind, &here.name)
            .map(|o| {
                let span = name_span(o);
                let written = doc.text.get(span.start..span.end).unwrap_or_default();
                let text = if o.kind == Kind::Program && written.ends_with(".MAG") {
                    format!("{key}.MAG")
                } else {
                    key.to_owned()
                };
                TextEdit::new(lines.range(span), text)
            })
            .collect();
        let edit = WorkspaceEdit {
            changes: Some(HashMap::from([(uri, edits)])),
            ..WorkspaceEdit::default()
        };
        serde_json::to_value(edit).map_err(|e| e.to_string())
    }
}
