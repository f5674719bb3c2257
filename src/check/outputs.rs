//! Names from the campaign that become paths: a step's parameter file is written under
//! `parameters/` of the output folder, so it must be a single file name there, and one step's
//! alone; a data-table file name is read under the data root, so it must stay inside it.

use std::collections::HashMap;

use crate::data::DataRoot;
use crate::diagnostic::Diagnostic;
use crate::plan::{
    FILE_NAME_MAX_BYTES, LONGEST_STEP_FILE_SUFFIX, parameter_output_name, unsafe_file_name,
};
use crate::syntax::{Campaign, Span};

/// Checks the names of `c` that become paths.
pub fn check_outputs(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let mut written: HashMap<String, Span> = HashMap::new();
    for step in &c.steps {
        let id = &step.name.value;
        if id.len() + LONGEST_STEP_FILE_SUFFIX.len() > FILE_NAME_MAX_BYTES {
            diags.push(
                Diagnostic::error(
                    "camp::step::name_too_long",
                    format!(
                        "the step name is {} bytes long: its output files, up to `…{LONGEST_STEP_FILE_SUFFIX}`, would pass the {FILE_NAME_MAX_BYTES} bytes a file name may have",
                        id.len()
                    ),
                )
                .label(step.name.span, "names the step's figures and parameter file")
                .help(format!(
                    "give the step a name of at most {} bytes; its section title may be as long as it needs",
                    FILE_NAME_MAX_BYTES - LONGEST_STEP_FILE_SUFFIX.len()
                )),
            );
            continue;
        }
        if let Some(p) = &step.parameter_file
            && let Some(why) = unsafe_file_name(&p.value)
        {
            diags.push(
                Diagnostic::error(
                    "camp::step::parameter_file_path",
                    format!(
                        "the parameter file '{}' is not a single file name: {why}",
                        p.value
                    ),
                )
                .label(p.span, "written under the output folder's `parameters/`")
                .help(
                    "name the facility's file alone, like 'PARAMETER_LIN__14-01-10_17-37-32.CPF'",
                ),
            );
            continue;
        }
        let name = parameter_output_name(
            &step.name.value,
            step.parameter_file.as_ref().map(|p| p.value.as_str()),
        );
        let span = step
            .parameter_file
            .as_ref()
            .map_or(step.name.span, |p| p.span);
        if name.len() > FILE_NAME_MAX_BYTES {
            diags.push(
                Diagnostic::error(
                    "camp::step::name_too_long",
                    format!(
                        "the parameter file `{name}` would be {} bytes long, past the {FILE_NAME_MAX_BYTES} bytes a file name may have",
                        name.len()
                    ),
                )
                .label(span, "written under the output folder's `parameters/`")
                .help("name the facility's file by a shorter name"),
            );
            continue;
        }
        // Names differ on every file system only if they differ ignoring case.
        match written.get(&name.to_lowercase()) {
            Some(first) => diags.push(
                Diagnostic::error(
                    "camp::step::duplicate_parameter_file",
                    format!("two steps would write the parameter file `{name}`"),
                )
                .label(span, "written again here")
                .label(*first, "first written here")
                .help("give each step its own parameter file; the extension is replaced by `.toml`, so names that differ only in it collide"),
            ),
            None => {
                written.insert(name.to_lowercase(), span);
            }
        }
    }
    let root = DataRoot::new("");
    for row in c.days.iter().flat_map(|d| &d.rows) {
        if let Err(e) = root.resolve(&row.file.value) {
            diags.push(
                Diagnostic::error("camp::data::file_name_outside", e.to_string())
                    .label(row.file.span, "read under the data root")
                    .help("name files relative to the data root, as the report does"),
            );
        }
    }
}
