//! What every section of the report shares: matrices and tables in the report's number
//! styles, the "Used files" block, the facility's settings, the context of the other
//! results, and the list of figures placed where the sections name them.

use std::fmt::Write;

use super::super::format::{fixed, precise, signed_fixed};
use crate::plan::{FacilitySettings, Plan};
use crate::results::{Mat3, Results};

pub(super) fn matrix(out: &mut String, title: &str, m: &Mat3) {
    let _ = writeln!(out, "{title}\n\n```text");
    for row in m {
        let cells: Vec<String> = row.iter().map(|v| signed_fixed(*v, 6)).collect();
        let _ = writeln!(out, "{}", cells.join("  "));
    }
    let _ = writeln!(out, "```\n");
}

/// What a measurement section states about its step besides the results: its parameter
/// file, the data-table row of its file, and the facility's settings.
#[derive(Default)]
pub(super) struct UsedFile<'a> {
    /// The report's words.
    pub(super) words: crate::plan::document::Words,
    pub(super) parameter: Option<&'a str>,
    /// Each file the step reads: its name, and its data row's program and remark where the
    /// day's table lists it.
    pub(super) rows: Vec<(&'a str, Option<&'a str>, Option<&'a str>)>,
    pub(super) facility: Option<&'a FacilitySettings>,
}

/// The facility's nominal field source and automatic coil correction, where stated.
pub(super) fn source_and_correction(out: &mut String, f: &FacilitySettings) {
    if let Some(source) = &f.field_source {
        let _ = writeln!(out, "Nominal field source: {source}\n");
    }
    if let Some(on) = f.coil_correction {
        let _ = writeln!(
            out,
            "Automatic coil correction: {}\n",
            if on { "used" } else { "not used" }
        );
    }
}

/// Campaign text as one cell of a Markdown table: a `|` would end the cell.
pub(super) fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// Campaign text as code, in a table cell or running text: fenced with more backticks than
/// it holds, and its `|` escaped.
pub(super) fn code(text: &str) -> String {
    let text = cell(text);
    if text.contains('`') {
        format!("`` {text} ``")
    } else {
        format!("`{text}`")
    }
}

/// The table of the files a step used (one row each) and the parameter file it reproduces.
pub(super) fn used_file(out: &mut String, used: &UsedFile) {
    let _ = writeln!(
        out,
        "Used files:\n\n{}\n| --- | --- | --- |",
        used.words.data_columns
    );
    for (file, program, remark) in &used.rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} |",
            code(file),
            cell(program.unwrap_or("–")),
            cell(remark.unwrap_or(""))
        );
    }
    let _ = writeln!(out);
    if let Some(p) = used.parameter {
        let _ = writeln!(
            out,
            "Parameter file: {}, written by fluxcamp as {}\n",
            code(p),
            code(&format!(
                "parameters/{}",
                crate::plan::parameter_output_name("", Some(p))
            ))
        );
    }
}

/// ` (±0.12″)`: the 1σ of angle `k` of `std` \[deg\] in arcseconds, or nothing.
pub(super) fn arcsec_std(std: Option<[f64; 3]>, k: usize) -> String {
    std.map(|s| format!(" (±{}″)", precise(s[k] * 3600.0, 2)))
        .unwrap_or_default()
}

pub(super) fn diagonal(v: &[f64; 3]) -> Mat3 {
    [[v[0], 0.0, 0.0], [0.0, v[1], 0.0], [0.0, 0.0, v[2]]]
}

pub(super) fn xyz_table(out: &mut String, unit: &str, rows: &[(&str, [f64; 3])], decimals: usize) {
    let _ = writeln!(
        out,
        "| [{unit}] | X | Y | Z |\n| --- | ---: | ---: | ---: |"
    );
    for (name, v) in rows {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {} |",
            fixed(v[0], decimals),
            fixed(v[1], decimals),
            fixed(v[2], decimals)
        );
    }
    let _ = writeln!(out);
}

/// What the sections need to know besides their own result: the other steps' results (for
/// the tables of a thermal fit's inputs), the plan, and the campaign's channel names.
pub(super) struct Context<'a> {
    pub(super) plan: &'a Plan,
    pub(super) results: &'a Results,
    pub(super) sensor_channel: String,
    pub(super) coil_channel: String,
}

/// The figures of the report, placed where the sections name them and numbered in the order
/// they appear.
pub(super) struct FigureList<'a> {
    /// (name, caption) of every figure drawn.
    drawn: &'a [(&'a str, &'a str)],
    placed: std::collections::BTreeSet<&'a str>,
}

impl<'a> FigureList<'a> {
    pub(super) fn new(drawn: &'a [(&'a str, &'a str)]) -> Self {
        FigureList {
            drawn,
            placed: Default::default(),
        }
    }

    pub(super) fn emit(&mut self, out: &mut String, name: &'a str, caption: &str) {
        self.placed.insert(name);
        let _ = writeln!(
            out,
            "![Figure {}: {caption}](figures/{name}.svg)\n",
            self.placed.len()
        );
    }

    /// Places the figure `<owner>-<what>`, if it was drawn and not yet placed.
    pub(super) fn place(&mut self, out: &mut String, owner: &str, what: &str) {
        let wanted = format!("{owner}-{what}");
        if let Some(&(name, caption)) = self
            .drawn
            .iter()
            .find(|(n, _)| *n == wanted && !self.placed.contains(n))
        {
            self.emit(out, name, caption);
        }
    }

    /// Places every figure of `owner` not placed yet, in the order they were drawn.
    pub(super) fn place_rest(&mut self, out: &mut String, owner: &str) {
        let prefix = format!("{owner}-");
        for &(name, caption) in self.drawn {
            if name.starts_with(&prefix) && !self.placed.contains(name) {
                self.emit(out, name, caption);
            }
        }
    }
}
