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
    used_file(out, used);
    let _ = writeln!(
        out,
        "**Calibration Parameter**\n\nSensor offsets (the standard deviation as the report defines it, ½√(s_n² + s_t²); the standard error of the offset with the samples' scatter taken as white; and the offset's 1σ, its statistical, reproducibility and systematic parts together):\n"
    );
    let _ = writeln!(
        out,
        "| Component | Offset [enT] | Standard deviation [enT] | Standard error, white [enT] | 1σ [enT] |\n| --- | ---: | ---: | ---: | ---: |"
    );
    let total = |i: usize| {
        r.total
            .as_ref()
            .and_then(|t| t.get("offset_sem_ent")?.get(i)?.as_f64())
            .map_or_else(|| "–".to_owned(), |v| fixed(v, 4))
    };
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "| {c} | {} | {} | {} | {} |",
            fixed(r.offset_ent[i], 2),
            fixed(r.offset_std_ent[i], 3),
            fixed(r.offset_sem_ent[i], 4),
            total(i)
        );
    }
    let leak = r
        .parts
        .systematic_components
        .get(crate::plan::uncertainty::RESIDUAL_FIELD_LEAK)
        .and_then(|c| c.get("offset_ent"))
        .and_then(|v| serde_json::from_value::<[f64; 3]>(v.clone()).ok());
    let _ = match leak {
        Some(l) => writeln!(
            out,
            "\nThe 1σ holds the residual field the sensor's own axes keep in the offsets, which both the pairs and the least squares take for offset: X {}, Y {}, Z {} enT (the offsets are high by it; from the linear calibrations of this sensor and range).",
            fixed(l[0], 4),
            fixed(l[1], 4),
            fixed(l[2], 4)
        ),
        None => writeln!(
            out,
            "\nThe residual field the sensor's own axes keep in the offsets is not estimated: the campaign calibrates this sensor and range in no linear step, so the 1σ lacks it."
        ),
    };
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
