//! The section of an offset calculation: "OFFSET Calculation".

use std::fmt::Write;

use super::super::format::fixed;
use super::common::{UsedFile, used_file};
use crate::results::OffsetResult;

pub(super) fn offset_section(out: &mut String, title: &str, used: &UsedFile, r: &OffsetResult) {
    let _ = writeln!(out, "{title}\n");
    let pairs: Vec<String> = r
        .pairs
        .iter()
        .map(|p| {
            format!(
                "{} in positions {} (normal) and {} (turned)",
                p.axis, p.normal, p.turned
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "The instrument offsets and the residual field of the coil system follow from two orientations of each component, \"normal\" (0°) and \"turned\" (180°): `B_off = (B_normal + B_turned)/2`, `B_res = (B_normal − B_turned)/2`. Pairs: {}.\n",
        pairs.join("; ")
    );
    if r.method == "least_squares" {
        let _ = writeln!(
            out,
            "The positions' rotations turn no axis exactly onto its opposite (a tilted mounting), so the pair formulas would leak the tilt's share of the residual field into the offsets: `B_off` and `B_res` are solved instead by weighted least squares of `B_p = B_off + R_p B_res` over every visited position, and `B_res` is given in the sensor coordinates of each axis's normal position.\n"
        );
    }
    used_file(out, &r.file, used);
    let _ = writeln!(
        out,
        "**Calibration Parameter**\n\nSensor offsets (the standard deviation as the report defines it, ½√(s_n² + s_t²); the standard error of the offset beside it):\n"
    );
    let _ = writeln!(
        out,
        "| Component | Offset [enT] | Standard deviation [enT] | Standard error [enT] |\n| --- | ---: | ---: | ---: |"
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "| {c} | {} | {} | {} |",
            fixed(r.offset_ent[i], 2),
            fixed(r.offset_std_ent[i], 3),
            fixed(r.offset_sem_ent[i], 4)
        );
    }
    let _ = writeln!(
        out,
        "\nResidual field of the coil system:\n\n| Component | B_res [enT] |\n| --- | ---: |"
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(out, "| {c} | {} |", fixed(r.residual_ent[i], 2));
    }
    let _ = writeln!(
        out,
        "\nRemark: the residual field is given in {}, not in coil coordinates. Mean sensor temperature: {}°C\n",
        used.words.sensor_coordinates,
        fixed(r.mean_sensor_temperature_c, 1)
    );
}
