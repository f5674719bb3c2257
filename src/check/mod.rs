//! Semantic checks of a campaign and their diagnostics.
//!
//! [`check`] runs the whole front end on one file: UTF-8 decoding, parsing, lowering and the
//! semantic [`rules`]. It never panics on any input; it returns the lowered campaign (when the
//! file parsed) and every diagnostic in source order.

pub mod allow;
pub mod codes;
pub mod design;
pub mod limits;
pub mod outputs;
pub mod rules;
pub mod sources;
pub mod thermal;

pub use sources::SourceContext;

pub use crate::diagnostic::{Diagnostic, Label, Severity};

use crate::syntax::{Campaign, Span};

/// The result of checking one file.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The campaign, if the file parsed (it may still have errors).
    pub campaign: Option<Campaign>,
    /// Every diagnostic, in source order.
    pub diagnostics: Vec<Diagnostic>,
    /// Some top-level statements did not parse: the campaign holds the others, and only what
    /// each statement says by itself was checked (no rule that relates statements ran).
    pub partial: bool,
}

impl Checked {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == Severity::Error)
    }

    /// Number of diagnostics of `severity`.
    pub fn count(&self, severity: Severity) -> usize {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == severity)
            .count()
    }
}

/// Checks one campaign file given as raw bytes.
pub fn check(bytes: &[u8]) -> Checked {
    let mut checked = check_unallowed(bytes);
    apply_allows(bytes, &mut checked);
    checked
}

/// The campaign's allow directives applied to its diagnostics (see [`allow`]).
fn apply_allows(bytes: &[u8], checked: &mut Checked) {
    if let (Some(campaign), Ok(text)) = (&checked.campaign, std::str::from_utf8(bytes)) {
        allow::apply(text, campaign, &mut checked.diagnostics);
        // What an allow accepts may come from a rule that did not run.
        if checked.partial {
            checked
                .diagnostics
                .retain(|d| d.code != "camp::allow::unused");
        }
    }
}

/// [`check`] before the campaign's allow directives are applied.
fn check_unallowed(bytes: &[u8]) -> Checked {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let at = e.valid_up_to();
            let len = e.error_len().unwrap_or(bytes.len() - at).max(1);
            let end = (at + len).min(bytes.len());
            return Checked {
                campaign: None,
                diagnostics: vec![
                    Diagnostic::error("camp::syntax::not_utf8", "this file is not valid UTF-8")
                        .label(Span::new(at, end), "invalid byte here")
                        .help("save the file as UTF-8"),
                ],
                partial: false,
            };
        }
    };
    check_str_unallowed(text)
}

/// Checks one campaign file given as raw bytes, and the sources it names, resolved in
/// `context` (a data root that is not there, a twin truth that cannot be read or contradicts
/// the campaign).
pub fn check_with_sources(bytes: &[u8], context: &SourceContext) -> Checked {
    let mut checked = check_unallowed(bytes);
    if let (Some(campaign), false) = (&checked.campaign, checked.partial) {
        sources::check_sources(campaign, context, &mut checked.diagnostics);
        checked.diagnostics.sort_by_key(|d| d.primary_span().start);
    }
    apply_allows(bytes, &mut checked);
    checked
}

/// Checks one campaign file.
pub fn check_str(text: &str) -> Checked {
    let mut checked = check_str_unallowed(text);
    apply_allows(text.as_bytes(), &mut checked);
    checked
}

/// [`check_str`] before the campaign's allow directives are applied.
fn check_str_unallowed(text: &str) -> Checked {
    let (statements, syntax_errors) = crate::syntax::parse::parse_recovering(text);
    let partial = !syntax_errors.is_empty();
    if partial && statements.is_empty() {
        return Checked {
            campaign: None,
            diagnostics: syntax_errors,
            partial: true,
        };
    }
    let mut diagnostics = syntax_errors;
    let mut campaign = crate::syntax::lower::lower(&statements, &mut diagnostics);
    campaign.attach_reported_text(text);
    // A statement of unknown keyword may be a misspelt declaration: every use of what it
    // declares would be an error too.
    let partial = partial || !campaign.unknown_statements.is_empty();
    if !partial {
        rules::check_campaign(&campaign, &mut diagnostics);
        limits::check_limits(&campaign, &mut diagnostics);
        design::check_design(&campaign, &mut diagnostics);
        outputs::check_outputs(&campaign, &mut diagnostics);
    }
    diagnostics.sort_by_key(|d| d.primary_span().start);
    Checked {
        campaign: Some(campaign),
        diagnostics,
        partial,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directives_cover_the_same_statements_whatever_ends_the_lines() {
        let text = "campaign \"x\" { source twin 't' }\ninstrument { phase x 104 y 107 z 109 }\n\
                    day 2014-01-15 {\n    # camp: allow(phase::unchanged) on purpose\n    \
                    phase x 104 y 107 z 109\n    phase x 104 y 107 z 109  # camp: allow(note::x)\n}\n";
        for ending in ["\n", "\r\n", "\r"] {
            let checked = check_str(&text.replace('\n', ending));
            let codes: Vec<&str> = checked.diagnostics.iter().map(|d| d.code).collect();
            // The first phase change is allowed; the second is not, and its directive names
            // no code.
            assert_eq!(
                codes,
                ["camp::phase::unchanged", "camp::allow::unknown_code"],
                "{ending:?}"
            );
        }
    }
}
