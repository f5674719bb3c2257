//! Rendering diagnostics: miette's graphical report for people, JSON lines for tools.

use super::{Diagnostic, Severity};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceCode};
use std::fmt;

/// One diagnostic together with the file it is about, as a [`miette::Diagnostic`].
pub struct WithSource<'a> {
    /// The diagnostic.
    pub diagnostic: &'a Diagnostic,
    /// The file, named.
    pub source: &'a NamedSource<String>,
}

impl fmt::Debug for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.diagnostic, f)
    }
}

impl fmt::Display for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diagnostic.message)
    }
}

impl std::error::Error for WithSource<'_> {}

impl miette::Diagnostic for WithSource<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diagnostic.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diagnostic.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
            Severity::Note => miette::Severity::Advice,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.diagnostic
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let len = self.source.inner().len();
        Some(Box::new(self.diagnostic.labels.iter().enumerate().map(
            move |(i, l)| {
                let text_of = self.source.inner();
                let mut start = l.span.start.min(len);
                while !text_of.is_char_boundary(start) {
                    start -= 1;
                }
                let mut end = l.span.end.clamp(start, len);
                while !text_of.is_char_boundary(end) {
                    end += 1;
                }
                let text = (!l.text.is_empty()).then(|| l.text.clone());
                let span = miette::SourceSpan::new(start.into(), end - start);
                if i == 0 {
                    LabeledSpan::new_primary_with_span(text, span)
                } else {
                    LabeledSpan::new_with_span(text, span)
                }
            },
        )))
    }
}

/// How to draw human output.
#[derive(Debug, Clone, Copy)]
pub struct Style {
    /// Wrap width in columns.
    pub width: usize,
    /// Use ANSI colours.
    pub colour: bool,
}

impl Default for Style {
    /// 80 columns, no colour: deterministic, for tests and logs.
    fn default() -> Self {
        Style {
            width: 80,
            colour: false,
        }
    }
}

/// Renders one diagnostic with miette's graphical handler: fixed width, no links, colour only
/// when asked.
pub fn human(d: &Diagnostic, source: &NamedSource<String>, style: Style) -> String {
    let theme = if style.colour {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(style.width)
        .with_links(false)
        .with_urls(false);
    let mut out = String::new();
    let w = WithSource {
        diagnostic: d,
        source,
    };
    if handler.render_report(&mut out, &w).is_err() {
        out = format!("{d}\n");
    }
    out
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// One diagnostic as a JSON object: code, severity, message, file, byte offset and length,
/// line, column, labels (each with message, offset, length, line, column) and help.
pub fn json(d: &Diagnostic, file: &str, text: &str) -> serde_json::Value {
    let span = d.primary_span();
    let (line, column) = line_col(text, span.start);
    let labels: Vec<serde_json::Value> = d
        .labels
        .iter()
        .map(|l| {
            let (line, column) = line_col(text, l.span.start);
            serde_json::json!({
                "message": l.text,
                "offset": l.span.start,
                "length": l.span.len(),
                "line": line,
                "column": column,
            })
        })
        .collect();
    serde_json::json!({
        "code": d.code,
        "severity": d.severity.as_str(),
        "message": d.message,
        "file": file,
        "offset": span.start,
        "length": span.len(),
        "line": line,
        "column": column,
        "labels": labels,
        "help": d.help,
    })
}
