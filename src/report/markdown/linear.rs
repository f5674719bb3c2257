//! The section of a linear calibration: "Calibration on 3 Linear Axes".

use std::fmt::Write;

use super::super::format::{dms, fixed, scientific};
use super::common::{
    UsedFile, arcsec_std, diagonal, matrix, source_and_correction, used_file, xyz_table,
};
use crate::results::LinearResult;

pub(super) fn linear_section(out: &mut String, title: &str, used: &UsedFile, r: &LinearResult) {
    let _ = writeln!(out, "{title}\n");
    used_file(out, used);
    let _ = writeln!(out, "**Facility Parameter**\n");
    matrix(
        out,
        &format!(
            "Nominal sensor setup `{} = R_nom B_c`, `R_nom` =",
            used.words.sensor_frame
        ),
        &r.r_nom,
    );
    matrix(out, "Calculated sensor rotation `ρ` =", &r.rho);
    let a = r.rotation_angles_deg;
    let _ = writeln!(
        out,
        "Rotation angles: λ_x = {}{}, μ_y = {}{}, ν_z = {}{} · Determinant of the rotation matrix: {}\n",
        dms(a[0]),
        arcsec_std(r.rotation_angles_std_deg, 0),
        dms(a[1]),
        arcsec_std(r.rotation_angles_std_deg, 1),
        dms(a[2]),
        arcsec_std(r.rotation_angles_std_deg, 2),
        fixed(r.rho_det, 6)
    );
    // Beside the literal ρ, which holds a rotated mounting's 90° or 180° turn, the mounting
    // error alone; where R_nom is the identity the two are the same and one is printed.
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if r.r_nom != identity {
        matrix(
            out,
            "Rotation relative to the nominal mounting (the mounting error, not in the printed report) `R_nom ρ` =",
            &r.mounting_rotation,
        );
        let m = r.mounting_rotation_angles_deg;
        let _ = writeln!(
            out,
            "Angles between the nominal and the actual sensor axes: X_m {}, Y_m {}, Z_m {}\n",
            dms(m[0]),
            dms(m[1]),
            dms(m[2])
        );
    }
    let _ = writeln!(
        out,
        "Fields applied for {} s (dwell {} s less the settle time) · Mean sensor temperature: {}°C\n",
        fixed(r.field_duration_s, 1),
        fixed(r.field_dwell_s, 1),
        fixed(r.mean_sensor_temperature_c, 1)
    );
    if let Some(f) = used.facility {
        source_and_correction(out, f);
        if f.earthfield.iter().any(Option::is_some) {
            let axes: Vec<String> = ["X", "Y", "Z"]
                .iter()
                .zip(&f.earthfield)
                .map(|(a, e)| format!("{a} = {}", e.map_or("–", |e| e.word())))
                .collect();
            let _ = writeln!(out, "Earthfield compensation: {}\n", axes.join(", "));
        }
    }
    let _ = writeln!(
        out,
        "**Offset Treatment**: a polynomial offset trend of order {} has been fitted and subtracted from the raw data before creating the sensor model. Mean coil system residual + sensor offset: `B^or` = ({}, {}, {}) nT\n",
        r.offset_trend_order,
        fixed(r.b_or_mean_nt[0], 3),
        fixed(r.b_or_mean_nt[1], 3),
        fixed(r.b_or_mean_nt[2], 3)
    );
    if !r.runs.is_empty() {
        let _ = writeln!(
            out,
            "One `Φ` was fitted to the {} runs together, each with an offset trend of its own; `B^or` above is their mean, each run weighted by its samples.\n\n| Run | File | `B^or` X [nT] | Y [nT] | Z [nT] | Mean sensor temperature [°C] |\n| ---: | --- | ---: | ---: | ---: | ---: |",
            r.runs.len()
        );
        for (k, run) in r.runs.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} |",
                k + 1,
                super::common::code(&run.file),
                fixed(run.b_or_mean_nt[0], 3),
                fixed(run.b_or_mean_nt[1], 3),
                fixed(run.b_or_mean_nt[2], 3),
                fixed(run.mean_sensor_temperature_c, 1)
            );
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "**Raw Data Quality** — standard deviation of the used raw data blocks:\n"
    );
    xyz_table(
        out,
        used.words.raw_unit,
        &[
            ("Minimum", r.raw_std_ent.min),
            ("Mean", r.raw_std_ent.mean),
            ("Maximum", r.raw_std_ent.max),
        ],
        3,
    );
    let _ = writeln!(out, "**Calibration Parameter**\n");
    matrix(out, "Transfer matrix `Φ = R_nom ρ ω σ` =", &r.phi);
    matrix(out, "Reduced transfer matrix `Φ̃ = ω σ` =", &r.phi_reduced);
    matrix(out, "Sensitivity `σ` =", &diagonal(&r.sigma));
    if let Some(std) = r.sigma_std {
        let _ = writeln!(
            out,
            "1σ of `σ_x, σ_y, σ_z` (propagated from the covariance of `Φ`; not in the printed report): {}, {}, {}\n",
            scientific(std[0], 2),
            scientific(std[1], 2),
            scientific(std[2], 2)
        );
    }
    matrix(out, "Misalignment `ω` =", &r.omega);
    let std: Vec<String> = r
        .phi_std
        .iter()
        .map(|row| {
            row.iter()
                .map(|v| scientific(*v, 2))
                .collect::<Vec<_>>()
                .join("  ")
        })
        .collect();
    let _ = writeln!(
        out,
        "Uncertainty of `Φ` (1σ, from the fit residuals; not in the printed report):\n\n```text\n{}\n```\n",
        std.join("\n")
    );
    let m = &r.misalignment_deg;
    let _ = writeln!(
        out,
        "Sensor misalignment angles: ξ_xy = {}{}, ξ_xz = {}{}, ξ_yz = {}{}\n",
        dms(m.xy),
        arcsec_std(r.misalignment_std_deg, 0),
        dms(m.xz),
        arcsec_std(r.misalignment_std_deg, 1),
        dms(m.yz),
        arcsec_std(r.misalignment_std_deg, 2)
    );
    if r.misalignment_std_deg.is_some() || r.rotation_angles_std_deg.is_some() {
        let _ = writeln!(
            out,
            "(± the 1σ of an angle, propagated from the covariance of `Φ`; not in the printed report.)\n"
        );
    }
    let _ = writeln!(
        out,
        "**Model Quality** — standard deviation, maximum and minimum error of the calculated model:\n"
    );
    xyz_table(
        out,
        "nT",
        &[
            ("Standard Deviation", r.model_error_nt.std),
            ("Maximum Error", r.model_error_nt.max),
            ("Minimum Error", r.model_error_nt.min),
        ],
        3,
    );
}
