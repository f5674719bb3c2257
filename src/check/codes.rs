//! The registry of diagnostic codes: each code's severity and meaning, read from the table of
//! `docs/language.md` (the one list people read is the one `allow` and `explain` hold codes
//! against), and an example campaign for each from `tests/ui/`.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::diagnostic::Severity;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/examples.rs"));
}

/// The codes only `fluxcamp plan --predict` raises, from the design and the noise model: the
/// registry holds them so that a campaign can allow them, but `check` never gives them, so
/// its allow directives are judged unused by the prediction, not by `check`.
pub const RAISED_BY_PREDICTION: [&str; 2] = [
    "camp::design::weak_thermal_fit",
    "camp::design::offset_drift",
];

/// What the registry knows of one code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CodeInfo {
    /// How bad it is.
    pub severity: Severity,
    /// What it reports, as the table says it.
    pub meaning: String,
}

/// Every diagnostic code with its severity and meaning, from the table of `docs/language.md`.
pub fn registry() -> &'static BTreeMap<String, CodeInfo> {
    static CODES: OnceLock<BTreeMap<String, CodeInfo>> = OnceLock::new();
    CODES.get_or_init(|| {
        let docs = include_str!("../../docs/language.md");
        let mut codes = BTreeMap::new();
        for line in docs.lines() {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            // `| codes | severity | meaning |` splits into ["", codes, severity, meaning, ""].
            if cells.len() < 5 || !cells[1].starts_with("`camp::") {
                continue;
            }
            let severity = match cells[2] {
                "error" => Severity::Error,
                "warning" => Severity::Warning,
                "note" => Severity::Note,
                _ => continue,
            };
            let meaning = cells[3..cells.len() - 1].join("|").trim().to_string();
            let mut namespace = String::new();
            for name in cells[1].split(',').map(|c| c.trim().trim_matches('`')) {
                let code = if name.starts_with("camp::") {
                    namespace = name.rsplit_once("::").map_or("", |(n, _)| n).to_string();
                    name.to_string()
                } else {
                    format!("{namespace}::{name}")
                };
                codes.insert(
                    code,
                    CodeInfo {
                        severity,
                        meaning: meaning.clone(),
                    },
                );
            }
        }
        codes
    })
}

/// What every code starts with, and what a person may leave out when naming one.
const PREFIX: &str = concat!("camp", "::");

/// A code as a person writes it (whole, or without its `camp::`) in its whole form.
pub fn full_code(written: &str) -> String {
    let written = written.trim();
    if written.starts_with(PREFIX) {
        written.to_string()
    } else {
        format!("{PREFIX}{written}")
    }
}

/// The known code nearest to `code`, for a "did you mean".
pub fn nearest(code: &str) -> Option<&'static str> {
    crate::diagnostic::suggest::suggest(code, registry().keys().map(String::as_str))
}

/// The example campaigns of `tests/ui/`, by file stem, with their bytes (one is not UTF-8, on
/// purpose).
pub fn examples() -> &'static [(&'static str, &'static [u8])] {
    embedded::EXAMPLES
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_gives_every_code_its_severity_and_meaning() {
        let codes = registry();
        let unchanged = &codes["camp::phase::unchanged"];
        assert_eq!(unchanged.severity, Severity::Warning);
        assert!(
            unchanged.meaning.contains("changes nothing"),
            "{unchanged:?}"
        );
        assert_eq!(codes["camp::data::never_analysed"].severity, Severity::Note);
        // A row of several codes shares the first one's namespace.
        assert_eq!(codes["camp::syntax::too_deep"].severity, Severity::Error);
        assert!(
            examples()
                .iter()
                .any(|(stem, _)| *stem == "phase_unchanged")
        );
        assert_eq!(codes["camp::allow::unused"].severity, Severity::Note);
        assert_eq!(full_code("phase::unchanged"), "camp::phase::unchanged");
        assert_eq!(
            full_code("camp::phase::unchanged"),
            "camp::phase::unchanged"
        );
        assert_eq!(
            nearest("camp::phase::unchange"),
            Some("camp::phase::unchanged")
        );
    }
}
