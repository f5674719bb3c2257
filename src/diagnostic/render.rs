//! Rendering diagnostics: miette's graphical report for people, JSON lines for tools. Both
//! locate a diagnostic with one [`LineIndex`] of its file (so rendering every diagnostic of a
//! file is linear in its size) and the same convention: lines end at `\n`, `\r\n` or `\r`,
//! columns count characters. People see an excerpt of the file around each label, its lines
//! numbered as in the file and a very long line cut to a window around the label, so no line
//! length can trouble the graphical handler.

use super::lines::{LineIndex, ceil_boundary, floor_boundary};
use super::{Diagnostic, Severity};
use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents,
    NamedSource, SourceCode, SourceSpan, SpanContents,
};
use std::fmt;

/// The most characters of one line shown to people; a longer line shows a window of this
/// many around its label, marked with `…` where it is cut.
pub const MAX_SHOWN_LINE_CHARS: usize = 240;

/// Characters shown before a label's start when its line is cut.
const CUT_LEAD_CHARS: usize = 60;

/// One shown line of an excerpt.
#[derive(Debug, Clone)]
struct ShownLine {
    /// The line in the file, 0-based.
    line: usize,
    /// Where its text starts in the excerpt (after any `…`).
    start: usize,
    /// Where its `\n` is in the excerpt.
    end: usize,
    /// The bytes of the file it shows.
    window: std::ops::Range<usize>,
    /// Characters of the file's line before the window.
    column_offset: usize,
}

/// The lines of a file a diagnostic's labels need, as one text with `\n` line ends, and the
/// way back to the file's lines and columns.
struct Excerpt {
    name: String,
    text: String,
    lines: Vec<ShownLine>,
}

impl Excerpt {
    /// The excerpt of `text` (indexed by `index`) for labels on the byte ranges `spans`: each
    /// label's lines with one line of context on either side.
    fn new(name: &str, text: &str, index: &LineIndex, spans: &[(usize, usize)]) -> Self {
        let mut wanted: Vec<usize> = Vec::new();
        for &(start, end) in spans {
            let first = index.line_of(start);
            let last = index.line_of(end.saturating_sub(1).max(start));
            // The empty line after a file's last line break is no line to show.
            let final_line = index.len() - 1;
            let shown_last = if index.text_range(final_line).is_empty() {
                final_line.saturating_sub(1)
            } else {
                final_line
            };
            wanted.extend(first.saturating_sub(1)..=(last + 1).min(shown_last.max(last)));
        }
        wanted.sort_unstable();
        wanted.dedup();
        let mut out = Excerpt {
            name: name.to_string(),
            text: String::new(),
            lines: Vec::with_capacity(wanted.len()),
        };
        for line in wanted {
            let range = index.text_range(line);
            let line_text = &text[range.clone()];
            let (window, cut_before, cut_after) =
                if line_text.chars().count() <= MAX_SHOWN_LINE_CHARS {
                    (range.clone(), false, false)
                } else {
                    // Around the first label that starts on this line (or at its very end,
                    // where a missing `{` is pointed at), else its start.
                    let anchor = spans
                        .iter()
                        .map(|s| s.0)
                        .filter(|s| (range.start..=range.end).contains(s))
                        .min()
                        .unwrap_or(range.start);
                    let lead = text[range.start..anchor]
                        .char_indices()
                        .rev()
                        .nth(CUT_LEAD_CHARS.saturating_sub(1))
                        .map_or(range.start, |(i, _)| range.start + i);
                    let end = text[lead..range.end]
                        .char_indices()
                        .nth(MAX_SHOWN_LINE_CHARS)
                        .map_or(range.end, |(i, _)| lead + i);
                    (lead..end, lead > range.start, end < range.end)
                };
            let column_offset = text[range.start..window.start].chars().count();
            if cut_before {
                out.text.push('…');
            }
            let start = out.text.len();
            out.text.push_str(&text[window.clone()]);
            if cut_after {
                out.text.push('…');
            }
            let end = out.text.len();
            out.text.push('\n');
            out.lines.push(ShownLine {
                line,
                start,
                end,
                window,
                column_offset,
            });
        }
        out
    }

    /// Where byte `offset` of the file is in the excerpt (clamped into the window of its line).
    fn map(&self, index: &LineIndex, offset: usize) -> usize {
        let line = index.line_of(offset);
        let Some(shown) = self.lines.iter().find(|l| l.line == line) else {
            return 0;
        };
        if offset <= shown.window.start {
            shown.start
        } else if offset >= shown.window.end {
            // Past the window, or on the line's terminator: the end of the shown line.
            if offset > index.text_range(line).end {
                shown.end + 1
            } else {
                shown.end
            }
        } else {
            shown.start + (offset - shown.window.start)
        }
    }

    /// The shown line holding excerpt offset `offset`.
    fn shown_at(&self, offset: usize) -> usize {
        self.lines
            .partition_point(|l| l.start <= offset)
            .saturating_sub(1)
            .min(self.lines.len().saturating_sub(1))
    }
}

impl SourceCode for Excerpt {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        if self.lines.is_empty() {
            return Err(MietteError::OutOfBounds);
        }
        let start = span.offset().min(self.text.len());
        let end = (span.offset() + span.len()).min(self.text.len());
        let first = self.shown_at(start);
        let last = self.shown_at(end.saturating_sub(1).max(start));
        // Context stays among the lines shown next to each other in the file.
        let mut from = first;
        for _ in 0..context_lines_before {
            if from > 0 && self.lines[from - 1].line + 1 == self.lines[from].line {
                from -= 1;
            }
        }
        let mut to = last;
        for _ in 0..context_lines_after {
            if to + 1 < self.lines.len() && self.lines[to].line + 1 == self.lines[to + 1].line {
                to += 1;
            }
        }
        let shown = &self.lines[from];
        let (data_start, column) = if context_lines_before == 0 {
            let line = &self.lines[first];
            let within = start.clamp(line.start, line.end);
            let column = line.column_offset + self.text[line.start..within].chars().count();
            (within, column)
        } else {
            // A `…` before the window belongs to the line.
            let line_start = if shown.start >= '…'.len_utf8()
                && self.text[..shown.start].ends_with('…')
                && (from == 0 || self.lines[from - 1].end + 1 < shown.start)
            {
                shown.start - '…'.len_utf8()
            } else {
                shown.start
            };
            (line_start, 0)
        };
        let data_end = (self.lines[to].end + 1)
            .min(self.text.len())
            .max(data_start);
        let data = &self.text.as_bytes()[data_start..data_end];
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            data,
            SourceSpan::new(data_start.into(), data_end - data_start),
            shown.line,
            column,
            to - from + 1,
        )))
    }
}

/// One diagnostic with the excerpt it is shown against, as a [`miette::Diagnostic`].
struct Shown<'a> {
    diagnostic: &'a Diagnostic,
    excerpt: Excerpt,
    labels: Vec<(usize, usize)>,
}

impl fmt::Debug for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.diagnostic, f)
    }
}

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diagnostic.message)
    }
}

impl std::error::Error for Shown<'_> {}

impl miette::Diagnostic for Shown<'_> {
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
        Some(&self.excerpt)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        Some(Box::new(
            self.diagnostic
                .labels
                .iter()
                .zip(&self.labels)
                .enumerate()
                .map(|(i, (l, &(start, end)))| {
                    let text = (!l.text.is_empty()).then(|| l.text.clone());
                    let span = SourceSpan::new(start.into(), end - start);
                    if i == 0 {
                        LabeledSpan::new_primary_with_span(text, span)
                    } else {
                        LabeledSpan::new_with_span(text, span)
                    }
                }),
        ))
    }
}

/// Renders the diagnostics of one file: its line index is built once.
pub struct Renderer<'t> {
    name: String,
    text: &'t str,
    index: LineIndex,
}

impl<'t> Renderer<'t> {
    /// A renderer for the file `name` holding `text`.
    pub fn new(name: &str, text: &'t str) -> Self {
        Renderer {
            name: name.to_string(),
            text,
            index: LineIndex::new(text),
        }
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        self.index.line_col(self.text, offset)
    }

    /// One diagnostic drawn by miette's graphical handler: fixed width, no links, colour only
    /// when asked.
    pub fn human(&self, d: &Diagnostic, style: Style) -> String {
        let theme = if style.colour {
            GraphicalTheme::unicode()
        } else {
            GraphicalTheme::unicode_nocolor()
        };
        let handler = GraphicalReportHandler::new_themed(theme)
            .with_width(style.width)
            .with_links(false)
            .with_urls(false);
        let spans: Vec<(usize, usize)> = d
            .labels
            .iter()
            .map(|l| {
                let start = floor_boundary(self.text, l.span.start);
                (start, ceil_boundary(self.text, l.span.end.max(start)))
            })
            .collect();
        let excerpt = Excerpt::new(&self.name, self.text, &self.index, &spans);
        let labels = spans
            .iter()
            .map(|&(start, end)| {
                let a = excerpt.map(&self.index, start);
                (a, excerpt.map(&self.index, end).max(a))
            })
            .collect();
        let shown = Shown {
            diagnostic: d,
            excerpt,
            labels,
        };
        let mut out = String::new();
        if handler.render_report(&mut out, &shown).is_err() {
            out = format!("{d}\n");
        }
        out
    }

    /// One diagnostic as a JSON object: code, severity, message, file, byte offset and length,
    /// line, column, labels (each with message, offset, length, line, column), help and the
    /// fixes it is sure of (each the span to replace, as a label's, and its replacement), so
    /// that a script or an editor can apply them.
    pub fn json(&self, d: &Diagnostic) -> serde_json::Value {
        let span = d.primary_span();
        let (line, column) = self.line_col(span.start);
        let labels: Vec<serde_json::Value> = d
            .labels
            .iter()
            .map(|l| {
                let (line, column) = self.line_col(l.span.start);
                serde_json::json!({
                    "message": l.text,
                    "offset": l.span.start,
                    "length": l.span.len(),
                    "line": line,
                    "column": column,
                })
            })
            .collect();
        let fixes: Vec<serde_json::Value> = d
            .fixes
            .iter()
            .map(|f| {
                let (line, column) = self.line_col(f.span.start);
                serde_json::json!({
                    "offset": f.span.start,
                    "length": f.span.len(),
                    "line": line,
                    "column": column,
                    "replacement": f.replacement,
                })
            })
            .collect();
        serde_json::json!({
            "code": d.code,
            "severity": d.severity.as_str(),
            "message": d.message,
            "file": self.name,
            "offset": span.start,
            "length": span.len(),
            "line": line,
            "column": column,
            "labels": labels,
            "help": d.help,
            "fixes": fixes,
        })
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

/// Renders one diagnostic of `source` for people ([`Renderer::human`]); for many diagnostics
/// of one file, make one [`Renderer`].
pub fn human(d: &Diagnostic, source: &NamedSource<String>, style: Style) -> String {
    Renderer::new(source.name(), source.inner()).human(d, style)
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    LineIndex::new(text).line_col(text, offset)
}

/// One diagnostic of the file `file` holding `text` as JSON ([`Renderer::json`]).
pub fn json(d: &Diagnostic, file: &str, text: &str) -> serde_json::Value {
    Renderer::new(file, text).json(d)
}
