//! Quick fixes: every correction a diagnostic carries (a misspelt keyword, name, unit or
//! choice, a file name's quotes or separator, an angle's primes) as a code action that edits
//! the text, offered where the client asks within the diagnostic's span.

use lsp_types::{CodeAction, CodeActionKind, CodeActionOrCommand, Range, TextEdit, WorkspaceEdit};
use std::collections::HashMap;

use super::{Server, lines::Lines, lsp_diagnostic};

/// Whether two ranges overlap or touch (a cursor on a span's edge is on it).
fn meets(a: &Range, b: &Range) -> bool {
    a.start <= b.end && b.start <= a.end
}

impl Server<'_> {
    /// The quick fixes of the diagnostics the requested range meets.
    pub(super) fn code_actions(&self, params: &serde_json::Value) -> serde_json::Value {
        let found = (|| {
            let (doc, uri) = self.document(params)?;
            let wanted: Range = serde_json::from_value(params.get("range")?.clone()).ok()?;
            let lines = Lines::new(&doc.text, self.encoding);
            let mut actions = Vec::new();
            for d in &doc.checked.diagnostics {
                for fix in &d.fixes {
                    let range = lines.range(fix.span);
                    if !meets(&range, &wanted) && !meets(&lines.range(d.primary_span()), &wanted) {
                        continue;
                    }
                    let old = doc
                        .text
                        .get(fix.span.start..fix.span.end)
                        .unwrap_or_default();
                    let edit = WorkspaceEdit {
                        changes: Some(HashMap::from([(
                            uri.clone(),
                            vec![TextEdit::new(range, fix.replacement.clone())],
                        )])),
                        ..WorkspaceEdit::default()
                    };
                    actions.push(CodeActionOrCommand::CodeAction(CodeAction {
                        title: format!("Replace `{old}` with `{}`", fix.replacement),
                        kind: Some(CodeActionKind::QUICKFIX),
                        diagnostics: Some(vec![lsp_diagnostic(d, &lines, &uri)]),
                        edit: Some(edit),
                        is_preferred: Some(d.fixes.len() == 1),
                        ..CodeAction::default()
                    }));
                }
            }
            serde_json::to_value(actions).ok()
        })();
        found.unwrap_or(serde_json::Value::Null)
    }
}
