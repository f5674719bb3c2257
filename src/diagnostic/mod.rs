//! Diagnostics: one problem found in a campaign, where it is, what it is and what to do about
//! it; how it is rendered; and the "did you mean" suggestions. This module sits on the ground
//! floor with the engine: the syntax and the checks both produce diagnostics, and neither
//! imports the other for them.

pub mod lines;
pub mod render;
mod span;
pub mod suggest;

pub use span::Span;
use std::fmt;

/// How bad a diagnostic is. Only errors make `fluxcamp check` fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// Something worth knowing that is not wrong (a measurement never analysed).
    Note,
    /// Probably a mistake, but the campaign still means something (a setting that changes
    /// nothing).
    Warning,
    /// The campaign cannot be run as written.
    Error,
}

impl Severity {
    /// Lower-case name, as in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Note => "note",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

/// A labelled span of source text.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The text under the span; may be empty.
    pub text: String,
    /// The span.
    pub span: Span,
}

/// A correction a diagnostic is sure of: replace the text under `span` with `replacement`.
/// Editors offer it as a quick fix; the help line says the same in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    /// What to replace.
    pub span: Span,
    /// What to write instead.
    pub replacement: String,
}

/// A diagnostic with a stable code such as `camp::position::axis_reused`.
///
/// The first label is the primary one: its span is the position of the diagnostic and decides
/// the order in which diagnostics are reported.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Stable code, a path below `camp::`. Published codes never change meaning.
    pub code: &'static str,
    /// How bad it is.
    pub severity: Severity,
    /// One sentence, written for the person who wrote the file.
    pub message: String,
    /// Labelled spans, primary first.
    pub labels: Vec<Label>,
    /// What to do about it.
    pub help: Option<String>,
    /// The corrections the help names, where they are mechanical.
    pub fixes: Vec<Fix>,
}

impl Diagnostic {
    /// An error with a primary label.
    pub fn error(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            labels: Vec::new(),
            help: None,
            fixes: Vec::new(),
        }
    }

    /// A warning.
    pub fn warning(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message)
        }
    }

    /// A note.
    pub fn note(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Note,
            ..Diagnostic::error(code, message)
        }
    }

    /// Adds a label (the first one added is primary).
    pub fn label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push(Label {
            text: text.into(),
            span,
        });
        self
    }

    /// Sets the help line.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Adds a correction: `replacement` for the text under `span`.
    pub fn fix(mut self, span: Span, replacement: impl Into<String>) -> Self {
        self.fixes.push(Fix {
            span,
            replacement: replacement.into(),
        });
        self
    }

    /// Adds a correction if there is one.
    pub fn maybe_fix(self, span: Span, replacement: Option<String>) -> Self {
        match replacement {
            Some(r) => self.fix(span, r),
            None => self,
        }
    }

    /// Sets the help line if there is one.
    pub fn maybe_help(mut self, help: Option<String>) -> Self {
        if help.is_some() {
            self.help = help;
        }
        self
    }

    /// The primary span (the first label's), or an empty span at the start of the file.
    pub fn primary_span(&self) -> Span {
        self.labels.first().map(|l| l.span).unwrap_or_default()
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}[{}]: {}",
            self.severity.as_str(),
            self.code,
            self.message
        )
    }
}
