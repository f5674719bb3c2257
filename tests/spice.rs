//! The SPICE frames kernel a run writes for the sensors the campaign names frames for, read by
//! the SPICE toolkit itself (spiceypy, from PyPI): the frames known by name and id, the matrix
//! SPICE gives from each frame to its relative frame the calibration's `R_nom ρ₀` (to 1e-15),
//! and every known answer of the calibration reproduced through SPICE's matrix. TERN (one
//! sensor) and HELIX (two, each with its own frame). Needs python3 with numpy and spiceypy;
//! without them the test fails, it does not skip.

mod common;

use std::path::Path;

fn spice_check(out: &Path, frames: &[&str]) -> String {
    let path = |p: &Path| p.to_str().expect("UTF-8").to_owned();
    let (kernel, calibration) = (
        path(&out.join("frames.tf")),
        path(&out.join("calibration.toml")),
    );
    let mut args = vec![kernel.as_str(), calibration.as_str()];
    args.extend_from_slice(frames);
    common::python_ok("tests/spice_check.py", &args, "numpy and spiceypy")
}

#[test]
fn spice_reads_tern_s_sensor_frame_as_its_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::run_ok(Path::new("campaigns/tern_2026.camp"), &out);
    let said = spice_check(&out, &["TERN_MAG_S2="]);
    assert!(said.contains("ok 1 frames"), "{said}");
    let kernel = std::fs::read_to_string(out.join("frames.tf")).unwrap();
    assert!(kernel.starts_with("KPL/FK\n"), "{kernel}");
    assert!(
        kernel.contains("SIMULATED"),
        "the twin's kernel says so: {kernel}"
    );
}

#[test]
fn spice_reads_each_helix_sensor_s_frame_as_its_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::run_ok(Path::new("campaigns/helix_2026.camp"), &out);
    let said = spice_check(
        &out,
        &["HELIX_MAG_OB=outboard/R0", "HELIX_MAG_IB=inboard/R0"],
    );
    assert!(
        said.contains("ok 2 frames of 'HELIX-MAG-CAL V1 SENSOR FRAMES'"),
        "{said}"
    );
}

#[test]
fn a_campaign_without_frames_writes_no_kernel() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("campaigns/tern_2026.camp").unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("spice_frame"))
        .expect("TERN names its frame");
    let campaign = dir.path().join("tern_2026.camp");
    std::fs::write(&campaign, text.replace(line, "")).unwrap();
    let twin = "tern_fgm.twin.toml";
    std::fs::copy(Path::new("campaigns").join(twin), dir.path().join(twin)).unwrap();
    let out = dir.path().join("out");
    common::run_ok(&campaign, &out);
    assert!(out.join("calibration.toml").exists());
    assert!(!out.join("frames.tf").exists());
}
