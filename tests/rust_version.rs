//! The `rust-version` that Cargo.toml declares is true: no dependency of the build declares a
//! higher one (cargo would refuse the build on an older toolchain with its own message, after
//! the README promised it works).

use std::process::Command;

/// `1.89.0` or `1.89` as (major, minor, patch).
fn version(text: &str) -> [u64; 3] {
    let mut parts = text.split('.').map(|p| p.parse().unwrap_or(0));
    [0; 3].map(|_| parts.next().unwrap_or(0))
}

#[test]
fn the_declared_rust_version_covers_every_dependency() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let host = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_owned()))
        .arg("-vV")
        .output()
        .expect("rustc runs");
    let host = String::from_utf8_lossy(&host.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_owned))
        .expect("rustc names its host");
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--offline"])
        .args(["--filter-platform", &host])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // The packages the build resolves for this platform, not every one the lock file lists.
    let resolved: Vec<&str> = metadata["resolve"]["nodes"]
        .as_array()
        .expect("a resolve graph")
        .iter()
        .filter_map(|n| n["id"].as_str())
        .collect();
    let mut ours = None;
    let mut highest: Option<([u64; 3], String)> = None;
    for p in metadata["packages"].as_array().expect("packages") {
        if !resolved.contains(&p["id"].as_str().unwrap_or_default()) {
            continue;
        }
        let Some(declared) = p["rust_version"].as_str() else {
            continue;
        };
        if p["name"] == "fluxcamp" {
            ours = Some(version(declared));
            continue;
        }
        if highest.as_ref().is_none_or(|(v, _)| version(declared) > *v) {
            highest = Some((version(declared), format!("{} {declared}", p["name"])));
        }
    }
    let ours = ours.expect("Cargo.toml declares a rust-version");
    let (highest, which) = highest.expect("dependencies declare theirs");
    assert!(
        ours >= highest,
        "Cargo.toml's rust-version {ours:?} is below {which}: raise it"
    );
}
