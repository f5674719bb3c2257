//! A SPICE frames kernel (FK) fragment of the calibrated sensors: for each frame the campaign
//! names, a text-kernel (TK) frame whose matrix is the calibration's `R_nom ρ₀`, the turn from
//! the orthogonalised sensor axes (the frame `ω σ (B^r − B_off)` is in) into the frame of the
//! sensor's nominal mounting, which the mission's own kernels define. SPICE's TK frames give
//! the matrix that takes vectors from the frame to its relative frame, column by column.

use crate::plan::SpiceFramePlan;
use crate::results::instrument::InstrumentCalibration;

/// The file a run writes the kernel to.
pub const FRAMES_KERNEL: &str = "frames.tf";

/// One frame and the calibration its matrix comes from (`part`: its `sensor/range`, or empty
/// for an instrument of one).
pub struct FrameSource<'a> {
    /// The frame as the campaign names it.
    pub frame: &'a SpiceFramePlan,
    /// The sensor and range of the calibration, `outboard/R0`, or empty.
    pub part: &'a str,
    /// The calibration.
    pub calibration: &'a InstrumentCalibration,
}

/// The calibration of each frame among `parts` (`sensor/range` and its calibration, in
/// order): an instrument-wide frame takes the first, a sensor's frame the first of its
/// ranges (a sensor's ranges share its mounting).
pub fn frame_sources<'a>(
    frames: &'a [SpiceFramePlan],
    parts: &[(&'a str, &'a InstrumentCalibration)],
) -> Result<Vec<FrameSource<'a>>, String> {
    frames
        .iter()
        .map(|frame| {
            let found = parts.iter().find(|(part, _)| match &frame.sensor {
                None => true,
                Some(sensor) => part.split('/').next() == Some(sensor.as_str()),
            });
            let (part, calibration) = found.ok_or_else(|| match &frame.sensor {
                Some(sensor) => format!(
                    "SPICE frame {} is sensor `{sensor}`'s, and calibration.toml holds no calibration of it",
                    frame.name
                ),
                None => format!("SPICE frame {} has no calibration", frame.name),
            })?;
            Ok(FrameSource {
                frame,
                part,
                calibration,
            })
        })
        .collect()
}

/// Whether `name` can stand in a kernel as written: SPICE's characters only (the rule `check`
/// holds campaigns to), so that nothing of the campaign can end a string or a data block.
fn plain(name: &str) -> bool {
    crate::syntax::bad_frame_name(name).is_none()
}

/// A comment line's text with nothing SPICE reads as a control word or data.
fn comment(text: &str) -> String {
    text.chars()
        .map(|c| if c == '\\' || c.is_control() { ' ' } else { c })
        .collect()
}

/// The kernel of `sources`, written at `generated_utc`.
pub fn frames_kernel(
    sources: &[FrameSource],
    generated_utc: Option<&str>,
) -> Result<String, String> {
    let first = sources
        .first()
        .ok_or_else(|| "no SPICE frame is declared".to_owned())?;
    for s in sources {
        for name in [&s.frame.name, &s.frame.relative] {
            if !plain(name) {
                return Err(format!("`{name}` is not a SPICE frame name"));
            }
        }
    }
    let release = &first.calibration.release;
    let provenance = &first.calibration.provenance;
    let kernel_id = match (&release.calibration, release.version) {
        (Some(id), version) => format!("{} V{} SENSOR FRAMES", comment(id), version.unwrap_or(1)),
        (None, _) => format!("{} SENSOR FRAMES", first.frame.name),
    };
    let mut out = String::from("KPL/FK\n\n");
    let mut say = |line: &str| {
        out.push_str("   ");
        out.push_str(&comment(line));
        out.push('\n');
    };
    say(&format!(
        "Sensor frames of {}, written by fluxcamp {}{}.",
        provenance.campaign,
        env!("CARGO_PKG_VERSION"),
        generated_utc.map_or_else(String::new, |g| format!(" at {g}"))
    ));
    if let Some(id) = &release.calibration {
        say(&format!(
            "Calibration {id}, version {}, valid from {} to {}.",
            release.version.unwrap_or(1),
            release.valid_from.as_deref().unwrap_or("(open)"),
            release.valid_to.as_deref().unwrap_or("(open)")
        ));
    }
    if let Some(by) = provenance.data.simulated_by() {
        say(&format!(
            "SIMULATED: computed from data of the {by}; it calibrates no instrument."
        ));
    }
    say("");
    say("Each frame is the orthogonalised sensor frame of calibration.toml's model,");
    say(
        "B = R_nom rho0 omega(xi) sigma (B^r - B_off): omega sigma (B^r - B_off) is the field in it,",
    );
    say("and its matrix R_nom rho0 turns that into the sensor's nominal mounting frame, the");
    say("RELATIVE frame, which the mission's own frames kernel defines.");
    for s in sources {
        let r = &s.calibration.rotation;
        say("");
        say(&format!(
            "{}: {}rotation rho0 of step `{}`, angles {:.4} {:.4} {:.4} deg{}.",
            s.frame.name,
            if s.part.is_empty() {
                String::new()
            } else {
                format!("{}, ", s.part)
            },
            r.step,
            r.rotation_angles_deg[0],
            r.rotation_angles_deg[1],
            r.rotation_angles_deg[2],
            r.rotation_angles_std_deg
                .map_or_else(String::new, |e| format!(
                    " (1 sigma {:.4} {:.4} {:.4})",
                    e[0], e[1], e[2]
                ))
        ));
    }
    out.push_str("\n\\begindata\n\n");
    out.push_str(&format!("   TEXT_KERNEL_ID = '{kernel_id}'\n"));
    for s in sources {
        let f = s.frame;
        let m = mounting(s.calibration);
        let id = f.id;
        out.push('\n');
        out.push_str(&format!("   FRAME_{} = {id}\n", f.name));
        out.push_str(&format!("   FRAME_{id}_NAME = '{}'\n", f.name));
        out.push_str(&format!("   FRAME_{id}_CLASS = 4\n"));
        out.push_str(&format!("   FRAME_{id}_CLASS_ID = {id}\n"));
        out.push_str(&format!("   FRAME_{id}_CENTER = {}\n", f.center));
        out.push_str(&format!("   TKFRAME_{id}_RELATIVE = '{}'\n", f.relative));
        out.push_str(&format!("   TKFRAME_{id}_SPEC = 'MATRIX'\n"));
        // Column by column: SPICE's order for a TK frame's matrix.
        let columns: Vec<String> = (0..3)
            .map(|c| {
                (0..3)
                    .map(|r| format!("{:.16E}", m[r][c]))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        out.push_str(&format!(
            "   TKFRAME_{id}_MATRIX = ( {}\n",
            columns.join("\n                             ")
        ));
        out.push_str("                           )\n");
    }
    out.push_str("\n\\begintext\n");
    Ok(out)
}

/// `R_nom ρ₀` of `calibration`, row by row.
pub fn mounting(calibration: &InstrumentCalibration) -> [[f64; 3]; 3] {
    let r = &calibration.rotation;
    let m = crate::results::matrix3(&r.r_nom) * crate::results::matrix3(&r.rho);
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]))
}
