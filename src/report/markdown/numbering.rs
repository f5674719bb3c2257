//! The numbers of the report's sections: the campaign's own, and the next free number in its
//! chapter for a step titled without one.

use std::collections::BTreeMap;

use crate::plan::PlannedStep;
use crate::plan::document::Document;

/// The numeric prefix of a section title (`"2.2.1 Calibration"` → [2, 2, 1]), for ordering.
pub(super) fn section_key(section: Option<&str>) -> Vec<u32> {
    section
        .and_then(|s| s.split_whitespace().next())
        .map(|n| n.split('.').filter_map(|p| p.parse().ok()).collect())
        .unwrap_or_else(|| vec![u32::MAX])
}

/// The number and title of every step with a section of its own. A numbered section keeps
/// its number. An unnumbered measurement step (`"Calibration"`) is numbered next in the
/// chapter of the day whose data table lists its file, after the data table (N.1, where the
/// wording numbers it), that day's
/// sections and the numbered steps of that chapter; an unnumbered thermal step next in the
/// combined chapter (N.k; under its thermal analysis, N.1.k, in the Magnetsrode reports'
/// words), titled by its section or, without one, its id.
pub(super) fn section_numbers<'a>(
    document: &Document,
    steps: &[&'a PlannedStep],
    thermal: &[&'a PlannedStep],
) -> BTreeMap<&'a str, (String, String)> {
    // The last number used under each parent section (`[2]` → 2.3 taken, `[8, 1]` → 8.1.3).
    let mut taken: BTreeMap<Vec<u32>, u32> = BTreeMap::new();
    let mut take = |number: &str| {
        let mut key = section_key(Some(number));
        if let Some(last) = key.pop().filter(|_| !key.is_empty()) {
            let used = taken.entry(key).or_insert(0);
            *used = (*used).max(last);
        }
    };
    for section in document.days.iter().flat_map(|d| &d.sections) {
        take(&section.number);
    }
    let mut out = BTreeMap::new();
    for step in steps.iter().chain(thermal) {
        if let Some((number, title)) = step
            .section
            .as_deref()
            .and_then(crate::syntax::section_number)
            .filter(|(_, title)| !title.is_empty())
        {
            take(number);
            out.insert(step.id.as_str(), (number.to_string(), title.to_string()));
        }
    }
    let combined = document.combined_chapter();
    for (step, is_thermal) in steps
        .iter()
        .map(|s| (s, false))
        .chain(thermal.iter().map(|s| (s, true)))
        .filter(|(s, _)| !out.contains_key(s.id.as_str()))
        .collect::<Vec<_>>()
    {
        // The thermal fits sit under the thermal analysis in the Magnetsrode reports' words,
        // in the combined chapter itself in plain words.
        let numbered_data = document.wording.words().data_numbered;
        let parent = if is_thermal && numbered_data {
            vec![combined, 1]
        } else if is_thermal {
            vec![combined]
        } else {
            vec![
                step.file()
                    .and_then(|f| {
                        document
                            .days
                            .iter()
                            .position(|d| d.rows.iter().any(|r| r.file == f))
                    })
                    .map_or(combined, |k| k as u32 + 2),
            ]
        };
        // In the Magnetsrode reports' words a day's first section is its data table and the
        // combined chapter's first two are the thermal analysis and the profile; in plain
        // words every number is free.
        let first_free = match parent.as_slice() {
            [_, _] => 0,
            [c] if *c == combined && numbered_data => 2,
            _ => u32::from(numbered_data),
        };
        let prefix: Vec<String> = parent.iter().map(u32::to_string).collect();
        let last = taken.entry(parent).or_insert(first_free);
        *last = (*last).max(first_free) + 1;
        let title = match step.section.as_deref().map(str::trim) {
            Some(t) if !t.is_empty() && crate::syntax::section_number(t).is_none() => t.to_string(),
            _ => step.id.clone(),
        };
        out.insert(
            step.id.as_str(),
            (format!("{}.{last}", prefix.join(".")), title),
        );
    }
    out
}

/// A Markdown heading for a section number: `2` → `##`, `2.2` → `###`, deeper → `####`.
pub(super) fn heading(number: &str, title: &str) -> String {
    let depth = number.split('.').filter(|p| !p.is_empty()).count().max(1);
    format!("{} {number} {title}", "#".repeat((depth + 1).min(4)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unnumbered_steps_are_numbered_after_what_their_chapter_already_holds() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/minimal.camp"
        ))
        .unwrap()
        .replace("../campaigns/", "campaigns/")
            + "\nlinear lin2 \"Second Look\" { file '14-01-10\\17-37-32.CCR'; position 1 }\n"
            + "thermal linear th \"Temperature Fit\" { inputs [lin, lin2]; order 1; sensor T59; coil T29 }\n";
        let statements = crate::syntax::parse::parse(&text).expect("parses");
        let mut diagnostics = Vec::new();
        let campaign = crate::syntax::lower::lower(&statements, &mut diagnostics);
        assert!(diagnostics.is_empty(), "{diagnostics:?}");
        let plan = crate::plan::lower(&campaign).expect("plans");
        let own: Vec<&PlannedStep> = plan
            .steps
            .iter()
            .filter(|s| s.file().is_some() && plan.reports_separately(s))
            .collect();
        let thermal: Vec<&PlannedStep> = plan.steps.iter().filter(|s| s.file().is_none()).collect();
        let numbers = section_numbers(&plan.report, &own, &thermal);
        let number = |id: &str| numbers[id].0.as_str();
        // Day 2014-01-10 is chapter 2, whose data table is unnumbered in plain words; the
        // combined chapter is 3.
        assert_eq!(number("lin"), "2.1");
        assert_eq!(number("lin2"), "2.2");
        assert_eq!(number("th"), "3.1");
        assert_eq!(numbers["th"].1, "Temperature Fit");
        // In the Magnetsrode reports' words 2.1 is the data table's.
        let mut magnetsrode = plan.report.clone();
        magnetsrode.wording = crate::syntax::Wording::Magnetsrode;
        let numbers = section_numbers(&magnetsrode, &own, &thermal);
        assert_eq!(numbers["lin"].0, "2.2");
        assert_eq!(numbers["lin2"].0, "2.3");
        assert_eq!(numbers["th"].0, "3.1.1");
    }
}
