//! One open document: its text, where its lines start, and its campaign checked as the
//! checker sees it, which every request of the server reads.

use super::symbols::Index;
use crate::check::{Checked, SourceContext, check_str, check_with_sources};
use crate::syntax::Campaign;

/// One open document and what the server knows of it, as of its last change.
#[derive(Debug)]
pub struct Document {
    /// The client's text.
    pub text: String,
    /// The lowered campaign of the statements that parsed (all of them, or all but those with a
    /// syntax error).
    pub campaign: Option<Campaign>,
    /// The untyped tree of the statements that parsed.
    pub tree: Option<Vec<crate::syntax::tree::Statement>>,
    /// Every name and where it is used.
    pub index: Index,
    /// The plan, when the campaign checks without errors.
    pub plan: Option<crate::plan::Plan>,
    /// The diagnostics of the last check.
    pub checked: Checked,
}

impl Document {
    /// Checks `text` as the file at `path` (sources resolved beside it), or alone without one.
    pub fn new(text: String, path: Option<&std::path::Path>) -> Self {
        let checked = match path.and_then(|p| p.parent()) {
            Some(dir) => check_with_sources(text.as_bytes(), &SourceContext::all(dir)),
            None => check_str(&text),
        };
        let (statements, _) = crate::syntax::parse::parse_recovering(&text);
        let (campaign, tree) = match closed_for_navigation(&text, &checked) {
            Some((campaign, statements)) => (campaign, statements),
            None => (checked.campaign.clone(), statements),
        };
        let tree = Some(tree);
        let index = campaign.as_ref().map(Index::of).unwrap_or_default();
        let plan = match &campaign {
            Some(c) if !checked.has_errors() => crate::plan::lower(c).ok(),
            _ => None,
        };
        Document {
            text,
            campaign,
            tree,
            index,
            plan,
            checked,
        }
    }
}

/// While a block is still open (the one error reported is its `{`), the text as it would read
/// with the block closed at its end: what hover, definition and outline navigate, the
/// diagnostics staying those of the text as typed. Blocks nest at most three deep.
fn closed_for_navigation(
    text: &str,
    checked: &Checked,
) -> Option<(Option<Campaign>, Vec<crate::syntax::tree::Statement>)> {
    let open = checked
        .diagnostics
        .iter()
        .any(|d| d.code == "camp::syntax::unclosed_block");
    if !open {
        return None;
    }
    (1..=3).find_map(|depth| {
        let closed = format!("{text}{}", "\n}".repeat(depth));
        let (statements, errors) = crate::syntax::parse::parse_recovering(&closed);
        let braces = errors.iter().any(|e| {
            matches!(
                e.code,
                "camp::syntax::unclosed_block" | "camp::syntax::unmatched_brace"
            )
        });
        (!braces && !statements.is_empty()).then(|| (check_str(&closed).campaign, statements))
    })
}
