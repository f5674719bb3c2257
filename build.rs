//! Embeds the diagnostics' example campaigns (`tests/ui/*.camp`, one or more per code) so that
//! `fluxcamp explain CODE` shows the same example the test suite checks, and gives the build a
//! hash of its sources (`FLUXCAMP_BUILD_SOURCES`), so that what a build caches is never read
//! by another.

use std::fmt::Write;

fn main() {
    println!("cargo::rerun-if-changed=tests/ui");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut sources = Vec::new();
    for part in ["src", "grammar", "Cargo.lock", "build.rs"] {
        println!("cargo::rerun-if-changed={part}");
        files_under(&root.join(part), &mut sources);
    }
    sources.sort();
    // FNV-1a over every source's path and bytes: only a change has to be told apart.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for path in &sources {
        let name = path.strip_prefix(root).unwrap_or(path).to_string_lossy();
        let bytes = std::fs::read(path).unwrap_or_default();
        for b in name.as_bytes().iter().chain([0u8].iter()).chain(&bytes) {
            hash = (hash ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!(
        "cargo::rustc-env=FLUXCAMP_BUILD_SOURCES={}-{hash:016x}",
        std::env::var("CARGO_PKG_VERSION").unwrap_or_default()
    );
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

/// Every file under `path` (or `path` itself, if it is a file).
fn files_under(path: &std::path::Path, into: &mut Vec<std::path::PathBuf>) {
    match std::fs::read_dir(path) {
        Ok(entries) => {
            for entry in entries.filter_map(|e| e.ok()) {
                files_under(&entry.path(), into);
            }
        }
        Err(_) if path.is_file() => into.push(path.to_owned()),
        Err(_) => {}
    }
}
