//! The reproduced calibration report as Markdown: title block, contents, introduction and
//! general setup, every day with its data table, every analysis in the report's order with its
//! numbers printed as the report prints them, the thermal analyses, and the notes where the
//! run differs from the printed report. Figures and the HTML rendering are not part of it yet.

use std::fmt::Write;

use super::format::{dms, fixed, scientific, signed_fixed};
use super::results::{FrequencyResult, LinearResult, Mat3, OffsetResult, Results, ThermalResult};
use crate::plan::Plan;
use crate::syntax::{Campaign, EventKind};

fn matrix(out: &mut String, title: &str, m: &Mat3) {
    let _ = writeln!(out, "{title}\n\n```text");
    for row in m {
        let cells: Vec<String> = row.iter().map(|v| signed_fixed(*v, 6)).collect();
        let _ = writeln!(out, "{}", cells.join("  "));
    }
    let _ = writeln!(out, "```\n");
}

fn used_file(out: &mut String, file: &str, parameter: Option<&str>) {
    let _ = write!(out, "Used file: `{file}`");
    if let Some(p) = parameter {
        let _ = write!(out, " · Parameter file: `{p}`");
    }
    let _ = writeln!(out, "\n");
}

fn diagonal(v: &[f64; 3]) -> Mat3 {
    [[v[0], 0.0, 0.0], [0.0, v[1], 0.0], [0.0, 0.0, v[2]]]
}

fn xyz_table(out: &mut String, unit: &str, rows: &[(&str, [f64; 3])], decimals: usize) {
    let _ = writeln!(
        out,
        "| [{unit}] | X | Y | Z |\n| --- | ---: | ---: | ---: |"
    );
    for (name, v) in rows {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {} |",
            fixed(v[0], decimals),
            fixed(v[1], decimals),
            fixed(v[2], decimals)
        );
    }
    let _ = writeln!(out);
}

/// The numeric prefix of a section title (`"2.2.1 Calibration"` → [2, 2, 1]), for ordering.
fn section_key(section: Option<&str>) -> Vec<u32> {
    section
        .and_then(|s| s.split_whitespace().next())
        .map(|n| n.split('.').filter_map(|p| p.parse().ok()).collect())
        .unwrap_or_else(|| vec![u32::MAX])
}

fn linear_section(out: &mut String, title: &str, parameter: Option<&str>, r: &LinearResult) {
    let _ = writeln!(out, "### {title}\n");
    used_file(out, &r.file, parameter);
    let _ = writeln!(out, "**Facility Parameter**\n");
    matrix(
        out,
        "Nominal sensor setup `B_DUT = R_nom B_c`, `R_nom` =",
        &r.r_nom,
    );
    matrix(out, "Calculated sensor rotation `ρ` =", &r.rho);
    let a = r.rotation_angles_deg;
    let _ = writeln!(
        out,
        "Rotation angles: λ_x = {}, μ_y = {}, ν_z = {} · Determinant of the rotation matrix: {}\n",
        dms(a[0]),
        dms(a[1]),
        dms(a[2]),
        fixed(r.rho_det, 6)
    );
    let _ = writeln!(
        out,
        "Fields applied for {} s · Mean sensor temperature: {}°C\n",
        fixed(r.field_duration_s, 1),
        fixed(r.mean_sensor_temperature_c, 1)
    );
    let _ = writeln!(
        out,
        "**Offset Treatment**: a polynomial offset trend of order {} has been fitted and subtracted from the raw data before creating the sensor model. Mean coil system residual + sensor offset: `B^or` = ({}, {}, {}) nT\n",
        r.offset_trend_order,
        fixed(r.b_or_mean_nt[0], 3),
        fixed(r.b_or_mean_nt[1], 3),
        fixed(r.b_or_mean_nt[2], 3)
    );
    let _ = writeln!(
        out,
        "**Raw Data Quality** — standard deviation of the used raw data blocks:\n"
    );
    xyz_table(
        out,
        "eng nT",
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
        "Sensor misalignment angles: ξ_xy = {}, ξ_xz = {}, ξ_yz = {}\n",
        dms(m.xy),
        dms(m.xz),
        dms(m.yz)
    );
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

fn offset_section(out: &mut String, title: &str, parameter: Option<&str>, r: &OffsetResult) {
    let _ = writeln!(out, "### {title}\n");
    let _ = writeln!(
        out,
        "`B_off = (B_normal + B_turned)/2`, `B_res = (B_normal − B_turned)/2`\n"
    );
    used_file(out, &r.file, parameter);
    let _ = writeln!(
        out,
        "\n| Component | Offset [enT] | Standard deviation [enT] | Standard error [enT] |\n| --- | ---: | ---: | ---: |"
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
    let _ = writeln!(out, "\n| Component | B_res [enT] |\n| --- | ---: |");
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(out, "| {c} | {} |", fixed(r.residual_ent[i], 2));
    }
    let _ = writeln!(
        out,
        "\nRemark: the residual field is given in actual DUT coordinates, not in coil coordinates. Mean sensor temperature: {}°C\n",
        fixed(r.mean_sensor_temperature_c, 1)
    );
}

fn frequency_section(out: &mut String, title: &str, parameter: Option<&str>, r: &FrequencyResult) {
    let _ = writeln!(out, "### {title}\n");
    used_file(out, &r.file, parameter);
    let _ = writeln!(
        out,
        "\n| Component | f_s [Hz] | Standard deviation [Hz] |\n| --- | ---: | ---: |"
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "| {c} | {} | {} |",
            fixed(r.fs_hz[i], 4),
            fixed(r.fs_std_hz[i], 6)
        );
    }
    let _ = writeln!(
        out,
        "| Mean Sampling Frequency | {} | {} |\n",
        fixed(r.fs_mean_hz, 4),
        fixed(r.fs_mean_std_hz, 6)
    );
    let _ = writeln!(out, "| Component | f_3dB [Hz] |\n| --- | ---: |");
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(out, "| {c} | {} |", fixed(r.f3db_hz[i], 2));
    }
    let _ = writeln!(
        out,
        "\nNote: the corner is the {} of the measured response. The corners the report prints do not follow from its own amplitude tables (see docs/frequency-response.md).\n",
        if r.corner_method == "fit" {
            "fitted boxcar corner"
        } else {
            "−3 dB crossing"
        }
    );
    let _ = writeln!(
        out,
        "| Applied Frequency [Hz] | Bx [enT] | By [enT] | Bz [enT] | not used for f_s |\n| ---: | ---: | ---: | ---: | --- |"
    );
    for a in &r.amplitudes {
        let mut reasons: Vec<&str> = a.excluded.iter().flatten().map(String::as_str).collect();
        reasons.dedup();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            fixed(a.freq_hz, 3),
            fixed(a.ent[0], 2),
            fixed(a.ent[1], 2),
            fixed(a.ent[2], 2),
            reasons.join("; ")
        );
    }
    let _ = writeln!(out);
}

fn polynomial_table(
    out: &mut String,
    symbol: &str,
    names: [&str; 3],
    polys: &[Vec<f64>],
    decimals: usize,
) {
    let order = polys.iter().map(|p| p.len()).max().unwrap_or(0);
    let header: Vec<String> = (0..order).map(|k| format!("{symbol}_{k},i")).collect();
    let _ = writeln!(
        out,
        "| | {} |\n| --- |{}",
        header.join(" | "),
        " ---: |".repeat(order)
    );
    for (name, p) in names.iter().zip(polys) {
        let cells: Vec<String> = p.iter().map(|c| scientific(*c, decimals)).collect();
        let _ = writeln!(out, "| {name} | {} |", cells.join(" | "));
    }
    let _ = writeln!(out);
}

fn thermal_section(out: &mut String, title: &str, parameter: Option<&str>, r: &ThermalResult) {
    let _ = writeln!(out, "### {title}\n");
    if let Some(p) = parameter {
        let _ = writeln!(out, "Thermal parameter file: `{p}`\n");
    }
    let _ = writeln!(
        out,
        "Inputs ({}): {}\n",
        r.inputs.len(),
        r.inputs.join(", ")
    );
    if !r.dropped.is_empty() {
        let _ = writeln!(out, "Left out: {}\n", r.dropped.join("; "));
    }
    let _ = writeln!(
        out,
        "Polynomials `p(T) = Σ_k p_k T^k` of order {}, T in °C:\n",
        r.order
    );
    if let Some(p) = &r.sigma {
        polynomial_table(out, "σ", ["σ_x", "σ_y", "σ_z"], p, 5);
    }
    if let Some(p) = &r.misalignment_deg {
        polynomial_table(out, "ξ", ["ξ_xy", "ξ_xz", "ξ_yz"], p, 4);
    }
    if let Some(p) = &r.b_or_ent {
        polynomial_table(out, "B^or", ["B^or_x", "B^or_y", "B^or_z"], p, 3);
    }
    if let Some(rho) = &r.initial_rho {
        matrix(out, "Calculated initial sensor rotation `R` =", rho);
    }
    if let Some(p) = &r.b_off_ent {
        polynomial_table(out, "B_off", ["B_off,x", "B_off,y", "B_off,z"], p, 5);
    }
    if let Some(p) = &r.f3db_hz {
        polynomial_table(out, "f_3dB", ["f_3dB,x", "f_3dB,y", "f_3dB,z"], p, 5);
    }
    if let Some(rate) = r.sample_rate_mean_hz {
        let _ = writeln!(
            out,
            "Mean samplerate: {} Hz{}\n",
            fixed(rate, 6),
            r.sample_rate_std_hz
                .map(|s| format!(" · standard deviation over the steps: {} Hz", fixed(s, 6)))
                .unwrap_or_default()
        );
    }
    for (quantity, stds) in &r.coefficient_std {
        let rows: Vec<String> = stds
            .iter()
            .map(|s| {
                s.iter()
                    .map(|v| scientific(*v, 2))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .collect();
        let _ = writeln!(
            out,
            "1σ of the `{quantity}` coefficients (not in the printed report): {}\n",
            rows.join(" · ")
        );
    }
}

/// Renders the reproduced report.
pub fn render_markdown(campaign: &Campaign, plan: &Plan, results: &Results) -> String {
    let mut out = String::new();
    let header = campaign.header.as_ref();
    let _ = writeln!(out, "# {}\n", plan.name);
    if let Some(d) = header.and_then(|h| h.document.as_ref()) {
        let _ = writeln!(
            out,
            "**{}** · Issue {} · Revision {}{}\n",
            d.id.value,
            d.issue
                .as_ref()
                .map_or("–".to_string(), |v| v.value.to_string()),
            d.revision
                .as_ref()
                .map_or("–".to_string(), |v| v.value.to_string()),
            d.date
                .as_ref()
                .map(|v| format!(" · {}", v.value))
                .unwrap_or_default()
        );
    }
    if let Some(h) = header {
        for a in &h.authors {
            let _ = writeln!(out, "{}  ", a.value);
        }
        for i in &h.institute {
            let _ = writeln!(out, "{}  ", i.value);
        }
    }
    let _ = writeln!(
        out,
        "\n_Reproduced by fluxcamp from {} (campaign sha256 `{}`)._\n",
        results.campaign.data_source, results.campaign.source_sha256
    );

    // Contents.
    let _ = writeln!(out, "## Contents\n\n1. Introduction");
    for (k, day) in campaign.days.iter().enumerate() {
        let _ = writeln!(out, "{}. Measurements on {}", k + 2, day.date.value);
    }
    let _ = writeln!(
        out,
        "{}. Analyses\n{}. Thermal analyses\n",
        campaign.days.len() + 2,
        campaign.days.len() + 3
    );

    // Introduction and general setup.
    let _ = writeln!(out, "## 1 Introduction\n");
    if let Some(h) = header {
        if let Some(f) = &h.facility {
            let _ = writeln!(
                out,
                "Facility: {}{}\n",
                f.value,
                h.facility_report
                    .as_ref()
                    .map(|r| format!(" (calibrated as described in {})", r.value))
                    .unwrap_or_default()
            );
        }
        if let (Some(s), Some(e)) = (&h.sensor, &h.electronics) {
            let _ = writeln!(
                out,
                "Part identification: sensor {}, electronics {}\n",
                s.value, e.value
            );
        }
        if !h.personnel.is_empty() {
            let _ = writeln!(out, "Key personnel:\n");
            for p in &h.personnel {
                let _ = writeln!(
                    out,
                    "- {}: {}",
                    p.name.value,
                    p.role.as_ref().map_or("", |r| r.value.as_str())
                );
            }
            let _ = writeln!(out);
        }
        let _ = writeln!(out, "General setup:\n");
        for n in &h.notes {
            let _ = writeln!(out, "- {}", n.value);
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "Mounting positions (`R_nom` derived from the axis mapping):\n"
    );
    for p in &campaign.positions {
        let eq: Vec<String> = p
            .equations
            .iter()
            .map(|e| format!("{} = {}", e.sensor.value, e.coil.value))
            .collect();
        let _ = writeln!(
            out,
            "- Position {}{}: {}{}",
            p.name.value,
            p.title
                .as_ref()
                .map(|t| format!(" — {}", t.value))
                .unwrap_or_default(),
            eq.join(", "),
            match (&p.elevation, &p.azimuth) {
                (Some(e), Some(a)) => format!(
                    ". Elevation = {}°, Azimuth = {}°",
                    e.value.value, a.value.value
                ),
                _ => String::new(),
            }
        );
    }
    let _ = writeln!(out);

    // Days.
    for (k, day) in campaign.days.iter().enumerate() {
        let _ = writeln!(out, "## {} Measurements on {}\n", k + 2, day.date.value);
        for e in &day.events {
            let at = e
                .time
                .as_ref()
                .map(|t| format!("{}: ", t.value))
                .unwrap_or_default();
            let line = match &e.kind {
                EventKind::Note(n) => Some(n.value.clone()),
                EventKind::Readings(r) => Some(format!(
                    "Thermistors: {}",
                    r.iter()
                        .map(|x| format!("{} = {}°C", x.channel.value, x.value.value.value))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                EventKind::Target(q) => Some(format!("Temperature set-point {} °C", q.value.value)),
                EventKind::TargetOff(_) => Some("Heating and cooling switched off".to_string()),
                EventKind::Position(p) => Some(format!("Sensor in position {}", p.value)),
                EventKind::Phase(_) => Some("Phase settings changed".to_string()),
            };
            if let Some(line) = line {
                let _ = writeln!(out, "- {at}{line}");
            }
        }
        let _ = writeln!(
            out,
            "\n| CCD File | Configuration File | Remark |\n| --- | --- | --- |"
        );
        for row in &day.rows {
            let remark = row
                .remark
                .as_ref()
                .map(|r| r.value.clone())
                .or_else(|| {
                    row.no_data
                        .as_ref()
                        .map(|r| format!("no data: {}", r.value))
                })
                .or_else(|| {
                    row.assumed
                        .as_ref()
                        .map(|r| format!("assumed: {}", r.value))
                })
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "| `{}` | {} | {} |",
                row.file.value, row.program.value, remark
            );
        }
        let _ = writeln!(out);
    }

    // Analyses in the report's order.
    let _ = writeln!(out, "## {} Analyses\n", campaign.days.len() + 2);
    let mut steps: Vec<_> = plan.steps.iter().filter(|s| s.file().is_some()).collect();
    steps.sort_by_key(|s| section_key(s.section.as_deref()));
    for step in steps {
        let title = step.section.clone().unwrap_or_else(|| step.id.clone());
        let title = format!("{title} (`{}`)", step.id);
        let parameter = step.parameter_file.as_deref();
        if let Some(r) = results.linear.iter().find(|r| r.id == step.id) {
            linear_section(&mut out, &title, parameter, r);
        } else if let Some(r) = results.offset.iter().find(|r| r.id == step.id) {
            offset_section(&mut out, &title, parameter, r);
        } else if let Some(r) = results.frequency.iter().find(|r| r.id == step.id) {
            frequency_section(&mut out, &title, parameter, r);
        }
    }
    let _ = writeln!(out, "## {} Thermal analyses\n", campaign.days.len() + 3);
    for step in plan.steps.iter().filter(|s| s.file().is_none()) {
        if let Some(r) = results.thermal.iter().find(|r| r.id == step.id) {
            let title = format!(
                "{} (`{}`)",
                step.section.clone().unwrap_or_else(|| step.id.clone()),
                step.id
            );
            thermal_section(&mut out, &title, step.parameter_file.as_deref(), r);
        }
    }
    if !results.failures.is_empty() {
        let _ = writeln!(out, "## Steps that could not be computed\n");
        for f in &results.failures {
            let _ = writeln!(
                out,
                "- `{}`{}: {}",
                f.step,
                f.file
                    .as_deref()
                    .map(|x| format!(" (`{x}`)"))
                    .unwrap_or_default(),
                f.error
            );
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "## Mathematical description and nomenclature\n\nThe calibration follows section 9 of the report: `B^c = R_nom B^FLD = Φ (B^r − B^or)`, `Φ = R_nom ρ ω σ`; see docs/mathematics.md for every estimator and where fluxcamp departs from the printed formulas. enT: engineering nT (ADC counts × 1.0 nT/count); `B^or = B^off + B^res`: sensor offset plus coil residual field."
    );
    out
}
