//! Plain-text blocks that print an analysis the way the report prints it, for the terminal.

use std::fmt::Write;

use crate::engine::linear::LinearCalibration;
use crate::engine::offset::OffsetCalibration;

use super::format::{dms, fixed, matrix_rows, precise, scientific, vector};
use crate::plan::document::Words;

fn matrix(out: &mut String, title: &str, m: &nalgebra::Matrix3<f64>) {
    let _ = writeln!(out, "{title}");
    for row in matrix_rows(m) {
        let _ = writeln!(out, "    {row}");
    }
}

fn table3(out: &mut String, header: &str, rows: &[(&str, [f64; 3])], decimals: usize) {
    let _ = writeln!(out, "    {header:<22}{:>10}{:>10}{:>10}", "X", "Y", "Z");
    for (name, values) in rows {
        let _ = writeln!(
            out,
            "    {name:<22}{:>10}{:>10}{:>10}",
            fixed(values[0], decimals),
            fixed(values[1], decimals),
            fixed(values[2], decimals)
        );
    }
}

/// The block of a linear calibration: facility parameters, rotation, offset treatment, raw
/// data quality, calibration parameters and model quality, as in section 2.2.1, in `words`.
pub fn linear_block(fit: &LinearCalibration, words: Words) -> String {
    let d = &fit.decomposition;
    let mut out = String::new();
    let _ = writeln!(out, "Facility Parameter:");
    matrix(
        &mut out,
        &format!(
            "  Nominal Sensor Setup {} = R_nom B_c, R_nom =",
            words.sensor_frame
        ),
        &d.r_nom,
    );
    matrix(&mut out, "  Calculated Sensor Rotation rho =", &d.rho);
    let _ = writeln!(out, "  Rotation Angles:");
    for (label, angle) in [
        ("Angle (X_c, X_m): lambda_x", d.rotation_angles_deg.x),
        ("Angle (Y_c, Y_m): mu_y    ", d.rotation_angles_deg.y),
        ("Angle (Z_c, Z_m): nu_z    ", d.rotation_angles_deg.z),
    ] {
        let _ = writeln!(out, "    {label} = {}", dms(angle));
    }
    let _ = writeln!(
        out,
        "  Determinant of Rotation Matrix: {}",
        fixed(d.rho_det, 6)
    );
    if let (Some(duration), Some(dwell)) = (fit.field_duration_s, fit.field_dwell_s) {
        let _ = writeln!(
            out,
            "  Fields applied for {} s (dwell {} s less the settle time)",
            fixed(duration, 1),
            fixed(dwell, 1)
        );
    }
    let _ = writeln!(
        out,
        "  Mean Sensor Temperature: {}°C",
        fixed(fit.mean_sensor_temperature_c, 1)
    );
    let _ = writeln!(out);
    let _ = writeln!(out, "Offset Treatment:");
    let _ = writeln!(
        out,
        "  A polynomial offset trend of order {} has been fitted and subtracted from the raw data before creating the sensor model.",
        fit.trend_order
    );
    let _ = writeln!(
        out,
        "  Mean Coil System Residual + Sensor Offset: B^or = {} nT",
        vector(&fit.b_or_mean_ent, 3)
    );
    let _ = writeln!(out);
    let _ = writeln!(out, "Raw Data Quality:");
    let _ = writeln!(
        out,
        "  Standard Deviation of used Raw Data Blocks [{}]:",
        words.raw_unit
    );
    let s = &fit.raw_std_ent;
    table3(
        &mut out,
        "",
        &[
            ("Minimum", s.min.into()),
            ("Mean", s.mean.into()),
            ("Maximum", s.max.into()),
        ],
        3,
    );
    let _ = writeln!(out);
    let _ = writeln!(out, "Calibration Parameter:");
    matrix(
        &mut out,
        "  Transfermatrix Phi = R_nom rho omega sigma =",
        &d.phi,
    );
    matrix(
        &mut out,
        "  Reduced Transfermatrix Phi~ = omega sigma =",
        &d.phi_reduced,
    );
    matrix(
        &mut out,
        "  Sensitivity sigma =",
        &nalgebra::Matrix3::from_diagonal(&d.sigma),
    );
    matrix(&mut out, "  Misalignment omega =", &d.omega);
    let phi_std = fit.phi_std();
    let _ = writeln!(
        out,
        "  Uncertainty of Phi (1 sigma, from the fit residuals):"
    );
    for r in 0..3 {
        let row: Vec<String> = (0..3).map(|c| scientific(phi_std[(r, c)], 2)).collect();
        let _ = writeln!(out, "    {}", row.join("  "));
    }
    let _ = writeln!(out, "  Sensor Misalignment Angles:");
    let m = &d.misalignment;
    let _ = writeln!(out, "    xi_xy = {}", dms(m.xy_deg));
    let _ = writeln!(out, "    xi_xz = {}", dms(m.xz_deg));
    let _ = writeln!(out, "    xi_yz = {}", dms(m.yz_deg));
    let _ = writeln!(out);
    let _ = writeln!(out, "Model Quality:");
    let _ = writeln!(
        out,
        "  Standard Deviation, Maximum and Minimum Error of Calculated Model [nT]:"
    );
    let e = &fit.model_error_nt;
    table3(
        &mut out,
        "",
        &[
            ("Standard Deviation", e.std.into()),
            ("Maximum Error", e.max.into()),
            ("Minimum Error", e.min.into()),
        ],
        3,
    );
    let _ = writeln!(
        out,
        "  Samples used: {} in {} blocks; condition number of the design {}",
        fit.samples_used,
        fit.blocks_used,
        scientific(fit.condition_number, 2)
    );
    out
}

/// The block of an offset calculation: offsets with their standard deviation and the coil
/// system's residual field, as in section 2.2.2.
pub fn offset_block(fit: &OffsetCalibration, words: Words) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Calibration Parameter:");
    let _ = writeln!(out, "  Sensor Offsets:");
    let _ = writeln!(
        out,
        "    {:<10}{:>12}{:>26}{:>25}",
        "Component", "Offset [enT]", "Standard deviation [enT]", "Std. error, white [enT]"
    );
    for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "    {:<10}{:>12}{:>26}{:>25}",
            name,
            fixed(fit.offset_ent[i], 2),
            fixed(fit.offset_std_ent[i], 3),
            fixed(fit.offset_sem_ent[i], 4)
        );
    }
    let _ = writeln!(out, "  Residual Field of the Coil System:");
    let _ = writeln!(out, "    {:<10}{:>14}", "Component", "B_res [enT]");
    for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(out, "    {:<10}{:>14}", name, fixed(fit.residual_ent[i], 2));
    }
    let _ = writeln!(
        out,
        "  Remark: Residual field is given in {}, not in coil-coordinates!",
        words.sensor_coordinates
    );
    let _ = writeln!(
        out,
        "  Remark: the standard error takes the samples' scatter as white; the 1/f noise, the turns' disturbances, the drift and the residual field the sensor's own axes keep are not in it (a campaign's run gives the offset's 1σ with them)."
    );
    let pairs: Vec<String> = ["x", "y", "z"]
        .iter()
        .zip(&fit.pairs)
        .map(|(a, p)| format!("{a}: {} / {}", p.normal, p.turned))
        .collect();
    let _ = writeln!(out, "  Normal / turned positions: {}", pairs.join(", "));
    let _ = writeln!(
        out,
        "  Mean Sensor Temperature: {}°C",
        fixed(fit.mean_sensor_temperature_c, 1)
    );
    out
}

/// The block of a frequency analysis: sampling frequency, corner frequency and the table of
/// applied frequencies and measured amplitudes, as in section 6.4.1.
pub fn frequency_block(analysis: &crate::engine::frequency::FrequencyAnalysis) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Calibration Parameter:");
    let _ = writeln!(out, "  Sampling Frequency:");
    let _ = writeln!(
        out,
        "    {:<26}{:>12}{:>26}",
        "Component", "f_s [Hz]", "Standard deviation [Hz]"
    );
    for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "    {:<26}{:>12}{:>26}",
            name,
            analysis.fs_hz[i].map_or_else(|| "–".to_owned(), |f| fixed(f, 6)),
            analysis.fs_std_hz[i].map_or_else(|| "–".to_owned(), |f| precise(f, 6))
        );
    }
    let _ = writeln!(
        out,
        "    {:<26}{:>12}{:>26}",
        "Mean Sampling Frequency",
        fixed(analysis.fs_mean_hz, 6),
        precise(analysis.fs_mean_std_hz, 6)
    );
    let _ = writeln!(
        out,
        "    {}",
        match analysis.rate_mean {
            crate::engine::frequency::RateMean::Weighted =>
                "(axes weighted by the inverse variance of their means; deviation: the mean's 1σ)",
            crate::engine::frequency::RateMean::Unweighted =>
                "(plain mean of the axes; deviation: their standard deviation)",
        }
    );
    for note in &analysis.notes {
        let _ = writeln!(out, "  Note: {note}.");
    }
    let method = match analysis.corner {
        crate::engine::frequency::CornerMethod::Crossing => "-3 dB crossing, PCHIP in log f",
        crate::engine::frequency::CornerMethod::Fit => "boxcar response fitted",
    };
    let _ = writeln!(out, "  3 dB Corner Frequency ({method}):");
    let _ = writeln!(out, "    {:<10}{:>12}", "Component", "f_3dB [Hz]");
    for (i, name) in ["X", "Y", "Z"].iter().enumerate() {
        let corner = analysis.f3db_hz[i].map_or_else(|| "–".to_owned(), |f| fixed(f, 2));
        let _ = writeln!(out, "    {:<10}{:>12}", name, corner);
    }
    let _ = writeln!(out, "  Applied Frequencies and Measured Amplitudes:");
    let _ = writeln!(
        out,
        "    {:>22}{:>10}{:>10}{:>10}  not used for f_s",
        "Applied Frequency [Hz]", "Bx [enT]", "By [enT]", "Bz [enT]"
    );
    for s in &analysis.segments {
        let reasons: Vec<String> = s
            .axes
            .iter()
            .filter_map(|a| a.excluded.as_ref().map(|e| e.to_string()))
            .collect();
        let mut reasons = reasons;
        reasons.dedup();
        let _ = writeln!(
            out,
            "    {:>22}{:>10}{:>10}{:>10}  {}",
            fixed(s.freq_hz, 3),
            fixed(s.axes[0].amplitude_ent, 2),
            fixed(s.axes[1].amplitude_ent, 2),
            fixed(s.axes[2].amplitude_ent, 2),
            reasons.join("; ")
        );
    }
    let _ = writeln!(
        out,
        "  Mean Sensor Temperature: {}°C",
        fixed(analysis.mean_sensor_temperature_c, 1)
    );
    out
}
