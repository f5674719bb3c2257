//! What hovering a name or value explains: a position its mapping and R_nom, a program what it
//! plays and for how long, a step its plan, a file where and how it was recorded, a quantity its
//! unit, a code in an allow directive its meaning, a keyword what it says (docs/language.md's
//! keyword reference).

use std::fmt::Write;

use super::document::Document;
use super::symbols::{Kind, Occurrence};
use crate::syntax::lower::keywords;
use crate::syntax::tree::{Atom, AtomKind, Statement};
use crate::syntax::{Campaign, ProgramKind, Span, StepKind};

/// The explanation (markdown) of what is at byte `offset`, and the span it explains.
pub fn hover(doc: &Document, offset: usize) -> Option<(String, Span)> {
    if let Some(found) = code_at(&doc.text, offset) {
        return Some(found);
    }
    let campaign = doc.campaign.as_ref()?;
    if let Some(o) = doc.index.at(offset) {
        let text = match o.kind {
            Kind::Position => position(doc, campaign, &o.name),
            Kind::Program => program(doc, campaign, &o.name),
            Kind::Step => step(doc, campaign, &o.name),
            Kind::File => file(campaign, o),
        }?;
        return Some((text, o.span));
    }
    let atom = atom_at(doc.tree.as_deref()?, offset)?;
    keyword(doc, atom)
        .or_else(|| quantity(&atom.kind))
        .map(|t| (t, atom.span))
}

/// The language reference, whose keyword table hover shows.
const LANGUAGE: &str = include_str!("../../docs/language.md");

/// The rows of docs/language.md's keyword reference: the keyword, where it is read (`the top
/// level`, `` `linear` ``, `a data row`, `every step`) and what it says.
pub fn keyword_reference() -> impl Iterator<Item = (&'static str, &'static str, &'static str)> {
    let section = LANGUAGE
        .split("\n## Keyword reference\n")
        .nth(1)
        .unwrap_or_default();
    let section = section.split("\n## ").next().unwrap_or_default();
    section.lines().filter_map(|line| {
        let mut cells = line.strip_prefix("| `")?.splitn(3, " | ");
        let word = cells.next()?.strip_suffix('`')?;
        let place = cells.next()?;
        let text = cells.next()?.trim_end().strip_suffix('|')?.trim_end();
        Some((word, place, text))
    })
}

/// What a keyword says, where `atom` is a keyword of the block it is written in.
fn keyword(doc: &Document, atom: &Atom) -> Option<String> {
    let AtomKind::Word(word) = &atom.kind else {
        return None;
    };
    let (blocks, _, _) = super::complete::context(&doc.text, atom.span.start);
    let head: Vec<&str> = blocks
        .last()
        .map(|b| b.iter().map(String::as_str).collect())
        .unwrap_or_default();
    if !keywords::of_block(&head).contains(&word.as_str()) {
        return None;
    }
    let place = match head.first() {
        None => "the top level".to_owned(),
        Some(&"data") => "a data row".to_owned(),
        Some(&"defaults") => "`linear`".to_owned(),
        Some(_) if keywords::EVERY_STEP.contains(&word.as_str()) => "every step".to_owned(),
        Some(&("linear" | "offset" | "frequency"))
            if keywords::MEASUREMENT_STEP.contains(&word.as_str()) =>
        {
            "every measurement step".to_owned()
        }
        Some(block) => format!("`{block}`"),
    };
    let (_, _, text) = keyword_reference().find(|(w, p, _)| w == word && *p == place)?;
    Some(format!(
        "**`{word}`** (in {place}): {text}\n\n*docs/language.md, keyword reference*"
    ))
}

fn uses(doc: &Document, kind: Kind, name: &str) -> usize {
    doc.index
        .occurrences_of(kind, name)
        .filter(|o| !o.declaration)
        .count()
}

fn position(doc: &Document, campaign: &Campaign, name: &str) -> Option<String> {
    let p = campaign.position(name)?;
    let mut s = format!("**position {name}**");
    if let Some(title) = &p.title {
        let _ = write!(s, " \"{}\"", title.value);
    }
    let equations: Vec<&str> = p
        .equations
        .iter()
        .filter_map(|e| doc.text.get(e.span.start..e.span.end))
        .collect();
    let _ = write!(s, "\n\n`{}`", equations.join(", "));
    // A rotation written out or turned: its R_nom in full.
    let written = (p.rotation.is_some() || !p.turns.is_empty())
        .then(|| p.r_nom())
        .flatten();
    match p.mapping().map(|m| m.r_nom()) {
        _ if written.is_some() => {
            let r = written.expect("matched");
            s.push_str("\n\nR_nom, coil (c) to sensor (m) coordinates:\n\n```text\n");
            for row in 0..3 {
                let cells: Vec<String> = (0..3).map(|c| format!("{:>9.6}", r[(row, c)])).collect();
                let _ = writeln!(s, "[{} ]", cells.join(" "));
            }
            s.push_str("```");
        }
        Some(Ok(r)) => {
            s.push_str("\n\nR_nom, coil (c) to sensor (m) coordinates:\n\n```text\n");
            for row in 0..3 {
                let cells: Vec<String> = (0..3).map(|c| format!("{:>2}", r[(row, c)])).collect();
                let _ = writeln!(s, "[{} ]", cells.join(" "));
            }
            s.push_str("```");
        }
        Some(Err(e)) => {
            let _ = write!(s, "\n\nno R_nom: {e}");
        }
        None => s.push_str("\n\nno R_nom: the mapping does not give every sensor axis"),
    }
    let angle = |q: &Option<crate::syntax::Spanned<crate::syntax::Quantity>>| {
        q.as_ref().map(|q| format!("{}°", q.value.value))
    };
    if let (Some(e), Some(a)) = (angle(&p.elevation), angle(&p.azimuth)) {
        let _ = write!(s, "\n\nelevation {e}, azimuth {a}");
    }
    let _ = write!(
        s,
        "\n\nnamed {} times in the campaign",
        uses(doc, Kind::Position, name)
    );
    Some(s)
}

/// A duration in words: `1400 s (23 min 20 s)`.
fn program(doc: &Document, campaign: &Campaign, name: &str) -> Option<String> {
    let p = campaign.program(name)?;
    let mut s = format!("**program {}** ({})", p.name.value, p.kind.value.keyword());
    let source = |span: Span| doc.text.get(span.start..span.end).unwrap_or("");
    match p.kind.value {
        ProgramKind::Linearity => {
            if let Some(l) = &p.levels {
                let _ = write!(s, "\n\n`{}`", source(l.span));
            }
            if !p.axes.is_empty() {
                let axes: Vec<&str> = p.axes.iter().map(|a| source(a.span)).collect();
                let _ = write!(s, " on {}", axes.join(", "));
            }
            if !p.vectors.is_empty() {
                let _ = write!(s, "\n\n{} field vectors", p.vectors.len());
                let mut settings: Vec<Span> = p.vectors.iter().map(|v| v.span).collect();
                settings.dedup();
                for span in settings {
                    let _ = write!(s, "\n- `{}`", source(span));
                }
            }
            match (p.zero_between.is_some(), p.vectors.is_empty()) {
                (true, true) => s.push_str(", zero field between levels"),
                (true, false) => s.push_str("\n\nzero field between the vectors"),
                _ => {}
            }
        }
        ProgramKind::Offset => {
            let visits: Vec<&str> = p.visits.iter().map(|v| v.value.as_str()).collect();
            let _ = write!(s, "\n\nvisits positions {}", visits.join(", "));
        }
        ProgramKind::Frequency => {
            if let (Some(axis), Some(pp)) = (&p.axis, &p.peak_to_peak) {
                let _ = write!(
                    s,
                    "\n\n{} peak to peak on {}",
                    source(pp.span),
                    source(axis.span)
                );
            }
            let f: Vec<f64> = p.frequencies.iter().map(|f| f.value.value).collect();
            if let (Some(lo), Some(hi)) = (
                f.iter().copied().reduce(f64::min),
                f.iter().copied().reduce(f64::max),
            ) {
                let _ = write!(s, ", {} frequencies from {hi} Hz to {lo} Hz", f.len());
            }
        }
        ProgramKind::ZeroField => s.push_str("\n\nzero field"),
    }
    if let Some(d) = &p.dwell {
        let _ = write!(s, "; dwell {}", source(d.span));
    }
    let known = |id: i64| {
        campaign
            .position(&id.to_string())
            .and_then(|p| p.r_nom())
            .is_some()
    };
    match crate::plan::setups::field_program(p, known, f64::INFINITY) {
        Ok(program) => {
            let segments = program.segments();
            let total: f64 = segments.iter().map(|s| s.duration_s).sum();
            let _ = write!(
                s,
                "\n\nplays {} segments, lasts {}",
                segments.len(),
                crate::plan::timeline::duration_text(total)
            );
        }
        Err(why) => {
            let _ = write!(s, "\n\ncannot be played: {why}");
        }
    }
    let _ = write!(
        s,
        "\n\nrecorded in {} files",
        uses(doc, Kind::Program, name)
    );
    Some(s)
}

fn step(doc: &Document, campaign: &Campaign, name: &str) -> Option<String> {
    let step = campaign.steps.iter().find(|s| s.name.value == name)?;
    let mut s = match &step.kind {
        StepKind::Thermal(t) => format!("**thermal {} {name}**", t.kind.value.keyword()),
        other => format!("**{} {name}**", other.keyword()),
    };
    if let Some(section) = &step.section {
        let _ = write!(s, " — {}", section.value);
    }
    let planned = doc
        .plan
        .as_ref()
        .and_then(|p| p.steps.iter().find(|s| s.id == name));
    match planned {
        Some(planned) => {
            let view = planned.view();
            s.push_str("\n\nplan:");
            if let Some(file) = view.file {
                let _ = write!(s, "\n- file `'{file}'`");
            }
            for (key, value) in &view.settings {
                let _ = write!(s, "\n- {key} `{}`", crate::plan::setting_text(value));
            }
            if !view.depends_on.is_empty() {
                let _ = write!(s, "\n- from {}", view.depends_on.join(", "));
            }
        }
        None => {
            for file in step.kind.files() {
                let _ = write!(s, "\n\nfile `'{}'`", file.value);
            }
            s.push_str("\n\n(no plan until the campaign checks without errors)");
        }
    }
    if let Some(p) = &step.parameter_file {
        let _ = write!(s, "\n\nreproduces `{}`", p.value);
    }
    let users: Vec<&str> = campaign
        .steps
        .iter()
        .filter(|other| match &other.kind {
            StepKind::Thermal(t) => t.inputs.iter().any(|i| i.value == name),
            _ => false,
        })
        .map(|other| other.name.value.as_str())
        .collect();
    if !users.is_empty() {
        let _ = write!(s, "\n\ninput of {}", users.join(", "));
    }
    Some(s)
}

fn file(campaign: &Campaign, o: &Occurrence) -> Option<String> {
    let (day, row) = campaign
        .days
        .iter()
        .find_map(|d| Some((d, d.rows.iter().find(|r| r.file.value == o.name)?)))?;
    let mut s = format!(
        "**'{}'**\n\nrecorded on {} with {}",
        row.file.value, day.date.value, row.program.value
    );
    if let Some(position) = campaign.row_positions().get(row.file.value.as_str()) {
        let _ = write!(s, " in position {position}");
    }
    for (what, value) in [
        ("remark", &row.remark),
        ("assumed", &row.assumed),
        ("no data", &row.no_data),
    ] {
        if let Some(v) = value {
            let _ = write!(s, "\n\n{what}: {}", v.value);
        }
    }
    let steps: Vec<&str> = campaign
        .steps
        .iter()
        .filter(|s| s.kind.files().iter().any(|f| f.value == o.name))
        .map(|s| s.name.value.as_str())
        .collect();
    if steps.is_empty() {
        s.push_str("\n\nanalysed by no step");
    } else {
        let _ = write!(s, "\n\nanalysed by {}", steps.join(", "));
    }
    Some(s)
}

/// The innermost atom written at `offset`.
fn atom_at(statements: &[Statement], offset: usize) -> Option<&Atom> {
    fn in_atoms(atoms: &[Atom], offset: usize) -> Option<&Atom> {
        let atom = atoms
            .iter()
            .find(|a| a.span.start <= offset && offset < a.span.end)?;
        match &atom.kind {
            AtomKind::List(items) => in_atoms(items, offset).or(Some(atom)),
            _ => Some(atom),
        }
    }
    let statement = statements
        .iter()
        .find(|s| s.span.start <= offset && offset < s.span.end)?;
    in_atoms(&statement.atoms, offset).or_else(|| {
        let block = statement.block.as_ref()?;
        atom_at(&block.statements, offset)
    })
}

fn quantity(kind: &AtomKind) -> Option<String> {
    let AtomKind::Quantity(n, unit, _) = kind else {
        return None;
    };
    let dimension = unit.dimension();
    let base = dimension.base_symbol();
    let mut s = format!("**{}**: {}", dimension.name(), dimension.describe());
    let (factor, offset) = (unit.to_base(), unit.offset_to_base());
    if factor != 1.0 || offset != 0.0 {
        let _ = write!(
            s,
            "\n\n{} {unit} = {} {base}",
            n.value,
            n.value * factor + offset
        );
    }
    if n.plus_minus {
        s.push_str("\n\nwritten with ±: both signs");
    }
    Some(s)
}

/// A diagnostic code under the cursor in a comment (`# camp: allow(phase::unchanged)`).
fn code_at(text: &str, offset: usize) -> Option<(String, Span)> {
    let line_start = text.get(..offset)?.rfind(['\n', '\r']).map_or(0, |i| i + 1);
    let line_end = text[offset..]
        .find(['\n', '\r'])
        .map_or(text.len(), |i| offset + i);
    let line = &text[line_start..line_end];
    line.find('#')?;
    let is_code = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == ':';
    let at = offset - line_start;
    let start = line[..at].rfind(|c| !is_code(c)).map_or(0, |i| i + 1);
    let end = line[at..]
        .find(|c| !is_code(c))
        .map_or(line.len(), |i| at + i);
    let word = &line[start..end];
    let code = crate::check::codes::full_code(word);
    let info = crate::check::codes::registry().get(&code)?;
    let short = code.trim_start_matches("camp::");
    Some((
        format!(
            "**{code}** ({})\n\n{}\n\n`fluxcamp explain {short}` shows an example and the fix",
            info.severity.as_str(),
            info.meaning
        ),
        Span::new(line_start + start, line_start + end),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_of_field_vectors_is_described_by_its_settings() {
        let text = "campaign \"v\" { source twin 't.twin.toml' }\nprogram ROT.MAG linearity {\n    rotate 2000 nT in X_c Y_c step 30 deg\n    vector 1000 nT, -500 nT, 0 nT\n    dwell 20 s, zero between\n}\nday 2014-01-10 {\n    data {\n        '14-01-10\\17-37-32.CCR'  ROT.MAG\n    }\n}\n";
        let doc = crate::lsp::document::Document::new(text.to_owned(), None);
        let at = text.rfind("ROT.MAG").unwrap() + 2;
        let (shown, _) = hover(&doc, at).expect("a hover");
        assert!(shown.contains("13 field vectors"), "{shown}");
        assert!(
            shown.contains("- `rotate 2000 nT in X_c Y_c step 30 deg`"),
            "{shown}"
        );
        assert!(
            shown.contains("- `vector 1000 nT, -500 nT, 0 nT`"),
            "{shown}"
        );
        assert!(shown.contains("zero field between the vectors"), "{shown}");
    }
}
