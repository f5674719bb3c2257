//! Embeds the diagnostics' example campaigns (`tests/ui/*.camp`, one or more per code) so that
//! `fluxcamp explain CODE` shows the same example the test suite checks.

use std::fmt::Write;

fn main() {
    println!("cargo::rerun-if-changed=tests/ui");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ui");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".camp"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut code = String::from("/// The example campaigns of the diagnostics, by file stem.\n");
    code.push_str("pub static EXAMPLES: &[(&str, &[u8])] = &[\n");
    for name in &names {
        let stem = name.trim_end_matches(".camp");
        let path = dir.join(name);
        let _ = writeln!(
            code,
            "    ({stem:?}, include_bytes!({:?})),",
            path.display().to_string()
        );
    }
    code.push_str("];\n");
    let out = std::path::Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("examples.rs");
    std::fs::write(out, code).expect("write the examples");
}
