//! The reproduced calibration report as Markdown, in the structure of the facility's report:
//! title block, contents, introduction and general setup, every day with its data table and
//! the analyses of that day (numbers printed as the report prints them, uncertainties the
//! report lacks beside them), the thermal analyses, the complete temperature profile, the
//! mathematical description and the nomenclature. Figures are linked as `figures/<name>.svg`;
//! [`super::html`] draws them inline.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::figure::tick_label as tick;
use super::format::{dms, fixed, precise, scientific, signed_fixed};
use super::results::{FrequencyResult, LinearResult, Mat3, OffsetResult, Results, ThermalResult};
use crate::plan::{FacilitySettings, Plan, PlannedKind, PlannedStep};
use crate::syntax::{Campaign, ChannelRole, EventKind, ReportSection};

fn matrix(out: &mut String, title: &str, m: &Mat3) {
    let _ = writeln!(out, "{title}\n\n```text");
    for row in m {
        let cells: Vec<String> = row.iter().map(|v| signed_fixed(*v, 6)).collect();
        let _ = writeln!(out, "{}", cells.join("  "));
    }
    let _ = writeln!(out, "```\n");
}

/// What a measurement section states about its step besides the results: its parameter
/// file, the data-table row of its file, and the facility's settings.
#[derive(Default)]
struct UsedFile<'a> {
    parameter: Option<&'a str>,
    program: Option<&'a str>,
    remark: Option<&'a str>,
    facility: Option<&'a FacilitySettings>,
}

/// The facility's nominal field source and automatic coil correction, where stated.
fn source_and_correction(out: &mut String, f: &FacilitySettings) {
    if let Some(source) = &f.field_source {
        let _ = writeln!(out, "Nominal field source: {source}\n");
    }
    if let Some(on) = f.coil_correction {
        let _ = writeln!(
            out,
            "Automatic coil correction: {}\n",
            if on { "used" } else { "not used" }
        );
    }
}

fn used_file(out: &mut String, file: &str, used: &UsedFile) {
    let _ = writeln!(
        out,
        "Used files:\n\n| CCD File | Configuration File | Remark |\n| --- | --- | --- |\n| `{file}` | {} | {} |\n",
        used.program.unwrap_or("–"),
        used.remark.unwrap_or("")
    );
    if let Some(p) = used.parameter {
        let _ = writeln!(out, "Parameter file: `{p}`\n");
    }
}

/// ` (±0.12″)`: the 1σ of angle `k` of `std` \[deg\] in arcseconds, or nothing.
fn arcsec_std(std: Option<[f64; 3]>, k: usize) -> String {
    std.map(|s| format!(" (±{}″)", precise(s[k] * 3600.0, 2)))
        .unwrap_or_default()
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

fn linear_section(out: &mut String, title: &str, used: &UsedFile, r: &LinearResult) {
    let _ = writeln!(out, "{title}\n");
    used_file(out, &r.file, used);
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
        "Rotation angles: λ_x = {}{}, μ_y = {}{}, ν_z = {}{} · Determinant of the rotation matrix: {}\n",
        dms(a[0]),
        arcsec_std(r.rotation_angles_std_deg, 0),
        dms(a[1]),
        arcsec_std(r.rotation_angles_std_deg, 1),
        dms(a[2]),
        arcsec_std(r.rotation_angles_std_deg, 2),
        fixed(r.rho_det, 6)
    );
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

fn offset_section(out: &mut String, title: &str, used: &UsedFile, r: &OffsetResult) {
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
        "\nRemark: the residual field is given in actual DUT coordinates, not in coil coordinates. Mean sensor temperature: {}°C\n",
        fixed(r.mean_sensor_temperature_c, 1)
    );
}

fn frequency_section(out: &mut String, title: &str, used: &UsedFile, r: &FrequencyResult) {
    let _ = writeln!(out, "{title}\n");
    let _ = writeln!(
        out,
        "The AC measurement gives the instrument's actual sampling frequency f_s and its frequency response (amplitude against frequency). One frequency is applied at a time, on one coil axis, so no beats occur; the sensor's three axes see it at once.\n"
    );
    used_file(out, &r.file, used);
    let _ = writeln!(
        out,
        "**Calibration Parameter**\n\nSampling frequency (nominal {} Hz):\n\n| Component | f_s [Hz] | Standard deviation [Hz] |\n| --- | ---: | ---: |",
        tick(r.nominal_rate_hz)
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "| {c} | {} | {} |",
            fixed(r.fs_hz[i], 4),
            precise(r.fs_std_hz[i], 6)
        );
    }
    let _ = writeln!(
        out,
        "| Mean Sampling Frequency | {} | {} |\n",
        fixed(r.fs_mean_hz, 4),
        precise(r.fs_mean_std_hz, 6)
    );
    let _ = writeln!(
        out,
        "3 dB corner frequency:\n\n| Component | f_3dB [Hz] |\n| --- | ---: |"
    );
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
        "Applied frequencies and measured amplitudes:\n\n| Applied Frequency [Hz] | Bx [enT] | By [enT] | Bz [enT] | not used for f_s |\n| ---: | ---: | ---: | ---: | --- |"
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

/// A table of polynomials, one row per component, each followed by the 1σ of its
/// coefficients where the fit gives them (the report prints none).
fn polynomial_table(
    out: &mut String,
    symbol: &str,
    names: [&str; 3],
    polys: &[Vec<f64>],
    decimals: usize,
    std: Option<&Vec<Vec<f64>>>,
) {
    let order = polys.iter().map(|p| p.len()).max().unwrap_or(0);
    let header: Vec<String> = (0..order).map(|k| format!("{symbol}_{k},i")).collect();
    let _ = writeln!(
        out,
        "| | {} |\n| --- |{}",
        header.join(" | "),
        " ---: |".repeat(order)
    );
    for (k, (name, p)) in names.iter().zip(polys).enumerate() {
        let cells: Vec<String> = p.iter().map(|c| scientific(*c, decimals)).collect();
        let _ = writeln!(out, "| {name} | {} |", cells.join(" | "));
        if let Some(s) = std.and_then(|s| s.get(k)) {
            let cells: Vec<String> = s
                .iter()
                .map(|c| format!("±{}", scientific(*c, 2)))
                .collect();
            let _ = writeln!(out, "| 1σ | {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(out);
}

fn thermal_section(
    out: &mut String,
    title: &str,
    parameter: Option<&str>,
    r: &ThermalResult,
    context: &Context,
    figures: &mut FigureList,
) {
    let _ = writeln!(out, "{title}\n");
    inputs_table(out, r, context);
    if let Some(p) = parameter {
        let _ = writeln!(out, "Thermal parameter file: `{p}`\n");
    }
    if !r.dropped.is_empty() {
        let _ = writeln!(out, "Left out: {}\n", r.dropped.join("; "));
    }
    if let (Some(rho), Some(first)) = (&r.initial_rho, &r.initial_step) {
        let _ = writeln!(out, "**Facility Parameter**\n");
        if let Some(l) = context.results.linear.iter().find(|l| &l.id == first) {
            matrix(
                out,
                "Nominal sensor setup `B_DUT = R_nom B_c`, `R_nom` =",
                &l.r_nom,
            );
        }
        matrix(
            out,
            &format!("Calculated initial sensor rotation `R` (`ρ` of `{first}`) ="),
            rho,
        );
        if let Some(a) = r.initial_rotation_angles_deg {
            let _ = writeln!(
                out,
                "Initial rotation angles: λ_x = {}, μ_y = {}, ν_z = {} · Determinant of the rotation matrix: {}\n",
                dms(a[0]),
                dms(a[1]),
                dms(a[2]),
                r.initial_rho_det.map_or("–".into(), |d| fixed(d, 4))
            );
        }
        let facility = context
            .plan
            .steps
            .iter()
            .find(|s| &s.id == first)
            .and_then(|s| match &s.kind {
                PlannedKind::Linear { facility, .. } => Some(facility),
                _ => None,
            });
        if let Some(f) = facility {
            source_and_correction(out, f);
        }
    }
    let _ = writeln!(
        out,
        "Sensor temperature channel: {} · Coil system temperature channel: {}\n",
        context.sensor_channel, context.coil_channel
    );
    figures.place(out, &r.id, "temperature-profile");
    if r.kind == "frequency" {
        figures.place(out, &r.id, "coil-temperature");
    }
    let _ = writeln!(
        out,
        "**Calibration Parameter** — polynomials in the sensor temperature T [°C] of order {}; the 1σ rows, from the steps' scatter about the fit, are not in the printed report:\n",
        r.order
    );
    // (polynomials, what they are, symbol, component names, decimals, key of their 1σ, figure)
    type Fitted<'r> = (
        Option<&'r Vec<Vec<f64>>>,
        &'static str,
        &'static str,
        [&'static str; 3],
        usize,
        &'static str,
        &'static str,
    );
    let fitted: [Fitted; 5] = [
        (
            r.sigma.as_ref(),
            "Sensitivity `σ_i(T) = Σ_k σ_k,i T^k` [1, °C]",
            "σ",
            ["σ_x", "σ_y", "σ_z"],
            5,
            "sigma",
            "sensitivities",
        ),
        (
            r.misalignment_deg.as_ref(),
            "Misalignment angles `ξ_ij(T) = Σ_k ξ_k,ij T^k` [deg, °C]",
            "ξ",
            ["ξ_xy", "ξ_xz", "ξ_yz"],
            4,
            "misalignment_deg",
            "misalignment",
        ),
        (
            r.b_or_ent.as_ref(),
            "Offset and residual field `B^or(T) = B^off + B^res = Σ_k B^or_k T^k` [enT, °C]",
            "B^or",
            ["B^or_x", "B^or_y", "B^or_z"],
            3,
            "b_or_ent",
            "b-or",
        ),
        (
            r.b_off_ent.as_ref(),
            "Sensor offset `B_off,i(T) = Σ_k B_off,k,i T^k` [enT, °C]",
            "B_off",
            ["B_off,x", "B_off,y", "B_off,z"],
            5,
            "b_off_ent",
            "b-off",
        ),
        (
            r.f3db_hz.as_ref(),
            "−3 dB corner frequency `f_3dB,i(T) = Σ_k f_3dB,k,i T^k` [Hz, °C]",
            "f_3dB",
            ["f_3dB,x", "f_3dB,y", "f_3dB,z"],
            5,
            "f3db_hz",
            "f3db",
        ),
    ];
    for (polynomials, what, symbol, names, decimals, std_key, figure) in fitted {
        let Some(p) = polynomials else { continue };
        let _ = writeln!(out, "{what}:\n");
        polynomial_table(
            out,
            symbol,
            names,
            p,
            decimals,
            r.coefficient_std.get(std_key),
        );
        figures.place(out, &r.id, figure);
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
    let tabulated = [
        "sigma",
        "misalignment_deg",
        "b_or_ent",
        "b_off_ent",
        "f3db_hz",
    ];
    for (quantity, stds) in r
        .coefficient_std
        .iter()
        .filter(|(q, _)| !tabulated.contains(&q.as_str()))
    {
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
    figures.place_rest(out, &r.id);
}

/// What the sections need to know besides their own result: the other steps' results (for
/// the tables of a thermal fit's inputs), the plan, and the campaign's channel names.
struct Context<'a> {
    plan: &'a Plan,
    results: &'a Results,
    sensor_channel: String,
    coil_channel: String,
}

/// The figures of the report, placed where the sections name them and numbered in the order
/// they appear.
struct FigureList<'a> {
    /// (name, caption) of every figure drawn.
    drawn: &'a [(&'a str, &'a str)],
    placed: std::collections::BTreeSet<&'a str>,
}

impl<'a> FigureList<'a> {
    fn new(drawn: &'a [(&'a str, &'a str)]) -> Self {
        FigureList {
            drawn,
            placed: Default::default(),
        }
    }

    fn emit(&mut self, out: &mut String, name: &'a str, caption: &str) {
        self.placed.insert(name);
        let _ = writeln!(
            out,
            "![Figure {}: {caption}](figures/{name}.svg)\n",
            self.placed.len()
        );
    }

    /// Places the figure `<owner>-<what>`, if it was drawn and not yet placed.
    fn place(&mut self, out: &mut String, owner: &str, what: &str) {
        let wanted = format!("{owner}-{what}");
        if let Some(&(name, caption)) = self
            .drawn
            .iter()
            .find(|(n, _)| *n == wanted && !self.placed.contains(n))
        {
            self.emit(out, name, caption);
        }
    }

    /// Places every figure of `owner` not placed yet, in the order they were drawn.
    fn place_rest(&mut self, out: &mut String, owner: &str) {
        let prefix = format!("{owner}-");
        for &(name, caption) in self.drawn {
            if name.starts_with(&prefix) && !self.placed.contains(name) {
                self.emit(out, name, caption);
            }
        }
    }
}

/// The table of a thermal fit's inputs, as the report's "Used Temperature Measurements",
/// with each input's temperature and the values the fit used.
fn inputs_table(out: &mut String, r: &ThermalResult, context: &Context) {
    let _ = writeln!(out, "Used temperature measurements:\n");
    let (columns, unit): ([&str; 3], &str) = match r.kind.as_str() {
        "linear" => (["σ_x", "σ_y", "σ_z"], "1"),
        "offset" => (["B_off,x", "B_off,y", "B_off,z"], "enT"),
        _ => (["f_3dB,x", "f_3dB,y", "f_3dB,z"], "Hz"),
    };
    let _ = writeln!(
        out,
        "| Calibration parameter file | Step | T [°C] | {} [{unit}] | {} [{unit}] | {} [{unit}] |\n| --- | --- | ---: | ---: | ---: | ---: |",
        columns[0], columns[1], columns[2]
    );
    for id in &r.inputs {
        let parameter = context
            .plan
            .steps
            .iter()
            .find(|s| &s.id == id)
            .and_then(|s| s.parameter_file.as_deref())
            .unwrap_or("–");
        let found: Option<(f64, [f64; 3], usize)> = match r.kind.as_str() {
            "linear" => context
                .results
                .linear
                .iter()
                .find(|x| &x.id == id)
                .map(|x| (x.mean_sensor_temperature_c, x.sigma, 6)),
            "offset" => context
                .results
                .offset
                .iter()
                .find(|x| &x.id == id)
                .map(|x| (x.mean_sensor_temperature_c, x.offset_ent, 2)),
            _ => context
                .results
                .frequency
                .iter()
                .find(|x| &x.id == id)
                .map(|x| (x.mean_sensor_temperature_c, x.f3db_hz, 3)),
        };
        if let Some((t, v, decimals)) = found {
            let _ = writeln!(
                out,
                "| `{parameter}` | `{id}` | {} | {} | {} | {} |",
                fixed(t, 1),
                fixed(v[0], decimals),
                fixed(v[1], decimals),
                fixed(v[2], decimals)
            );
        }
    }
    let _ = writeln!(out);
}

/// The number and title of every step with a section of its own. A numbered section keeps
/// its number. An unnumbered measurement step (`"Calibration"`) is numbered next in the
/// chapter of the day whose data table lists its file, after the data table (N.1), that day's
/// sections and the numbered steps of that chapter; an unnumbered thermal step next under the
/// combined chapter's thermal analysis (N.1.k), titled by its section or, without one, its id.
fn section_numbers<'a>(
    campaign: &Campaign,
    steps: &[&'a PlannedStep],
    thermal: &[&'a PlannedStep],
) -> BTreeMap<&'a str, (String, String)> {
    // The last number used under each parent section (`[2]` → 2.3 taken, `[8, 1]` → 8.1.3).
    let mut taken: BTreeMap<Vec<u32>, u32> = BTreeMap::new();
    let mut take = |number: &str| {
        let mut key = section_key(Some(number));
        if let Some(last) = key.pop().filter(|_| !key.is_empty()) {
            let used = taken.entry(key).or_insert(0);
            *used = (*used).max(last);
        }
    };
    for day in &campaign.days {
        for e in &day.events {
            if let EventKind::Section(s) = &e.kind {
                take(split_section(&s.heading.value).0);
            }
        }
    }
    let mut out = BTreeMap::new();
    for step in steps.iter().chain(thermal) {
        if let Some((number, title)) = step
            .section
            .as_deref()
            .and_then(crate::syntax::section_number)
            .filter(|(_, title)| !title.is_empty())
        {
            take(number);
            out.insert(step.id.as_str(), (number.to_string(), title.to_string()));
        }
    }
    let combined = campaign.days.len() as u32 + 2;
    for (step, is_thermal) in steps
        .iter()
        .map(|s| (s, false))
        .chain(thermal.iter().map(|s| (s, true)))
        .filter(|(s, _)| !out.contains_key(s.id.as_str()))
        .collect::<Vec<_>>()
    {
        let parent = if is_thermal {
            vec![combined, 1]
        } else {
            vec![
                step.file()
                    .and_then(|f| {
                        campaign
                            .days
                            .iter()
                            .position(|d| d.rows.iter().any(|r| r.file.value == f))
                    })
                    .map_or(combined, |k| k as u32 + 2),
            ]
        };
        // A day's first section is its data table; the combined chapter's first two are the
        // thermal analysis and the profile.
        let first_free = match parent.as_slice() {
            [_, _] => 0,
            [c] if *c == combined => 2,
            _ => 1,
        };
        let prefix: Vec<String> = parent.iter().map(u32::to_string).collect();
        let last = taken.entry(parent).or_insert(first_free);
        *last = (*last).max(first_free) + 1;
        let title = match step.section.as_deref().map(str::trim) {
            Some(t) if !t.is_empty() && crate::syntax::section_number(t).is_none() => t.to_string(),
            _ => step.id.clone(),
        };
        out.insert(
            step.id.as_str(),
            (format!("{}.{last}", prefix.join(".")), title),
        );
    }
    out
}

/// A section number and its title from a heading the checker has accepted
/// (`"2.2.1 Calibration on …"`).
fn split_section(section: &str) -> (&str, &str) {
    crate::syntax::section_number(section).unwrap_or((section.trim(), ""))
}

/// A Markdown heading for a section number: `2` → `##`, `2.2` → `###`, deeper → `####`.
fn heading(number: &str, title: &str) -> String {
    let depth = number.split('.').filter(|p| !p.is_empty()).count().max(1);
    format!("{} {number} {title}", "#".repeat((depth + 1).min(4)))
}

/// Section 9 of the report in brief, with the estimators spelled out in docs/mathematics.md.
const MATHEMATICS: &str = "The coil system applies the field `B^FLD` in coil coordinates. \
The sensor, mounted in a position with nominal rotation `R_nom` (from the position's axis \
mapping), sees `B^c = R_nom B^FLD`, and its raw output `B^r` [enT] follows the linear model\n\n\
```text\nB^c = Φ (B^r − B^or(t)),    Φ = R_nom ρ ω σ,    B^or = B^off + B^res\n```\n\n\
with `σ` the diagonal sensitivity, `ω = (Qᵀ)⁻¹` the orthogonalisation built from the angles \
`ξ_xy, ξ_xz, ξ_yz` between the sensor's axes, and `ρ` the remaining rotation (angles \
`λ, μ, ν` about x, y, z). One least-squares fit over the settled samples of every field \
block gives `Φ` and a polynomial `B^or(t)` in time; `Φ` is decomposed as \
`Ψ = (Φᵀ)⁻¹`, `σ_i = 1/|Ψ_i|`, `Φ̂ = Φ σ⁻¹`, `Φ̃ = ω σ`, `ρ = R_nom⁻¹ Φ̂ ω⁻¹`.\n\n\
Offsets follow from positions turned by 180° about an axis: \
`B^off = (B^r_0° + B^r_180°)/2` and `B^res = (B^r_0° − B^r_180°)/2` for the two axes the turn \
reverses. The frequency response is the amplitude of a sinusoid fitted to each applied \
frequency, with the instrument's true sampling frequency `f_s` fitted with it; `f_3dB` is \
where the response falls to `1/√2` of its low-frequency value. Every thermal model is a \
polynomial in the sensor temperature, `p(T) = Σ_k p_k T^k`, fitted to the steps' results.\n\n\
Beyond the printed report, fluxcamp states the uncertainty of `Φ` from the fit residuals and \
of every polynomial coefficient from the steps' scatter. The estimators, and where fluxcamp \
departs from the printed formulas (the report's `Q₁₃`, its \"standard deviation\" of an \
offset, its corner frequencies), are given in `docs/mathematics.md` and \
`docs/frequency-response.md`.\n";

/// Section 10 of the report, for the symbols this report uses.
const NOMENCLATURE: &[(&str, &str)] = &[
    (
        "`B^FLD`",
        "Field applied by the coil system, coil coordinates [nT]",
    ),
    (
        "`B^c`",
        "Calibration field in nominal sensor coordinates, `R_nom B^FLD` [nT]",
    ),
    ("`B^r`", "Magnetic field raw data [enT]"),
    ("`B^off`", "Offset of the magnetometer [enT]"),
    ("`B^res`", "Residual field of the coil system [enT]"),
    (
        "`B^or`",
        "`B^off + B^res`, offset plus residual field at the centre of the coil system [enT]",
    ),
    (
        "`B^r_0°`, `B^r_180°`",
        "Raw data measured in the normal and the turned position [enT]",
    ),
    (
        "enT",
        "Engineering nanotesla: ADC counts × the nominal 1.0 nT/count",
    ),
    ("`Φ`", "`R_nom ρ ω σ`, calibration transfer matrix"),
    ("`Φ̃`", "`ω σ`, transfer matrix without rotation"),
    ("`Φ̂`", "`Φ σ⁻¹`, reduced transfer matrix"),
    ("`Ψ`", "`(Φᵀ)⁻¹`, auxiliary transfer matrix"),
    ("`Q`", "Base vector orthogonalisation matrix"),
    ("`ω`", "`(Qᵀ)⁻¹`, field components orthogonalisation matrix"),
    (
        "`R_nom`",
        "Nominal rotation matrix of sensor vs. coil system, from the position's axis mapping",
    ),
    ("`ρ`", "Actual rotation matrix"),
    ("`σ`", "Sensitivity matrix (diagonal)"),
    ("`ξ_ij`", "Angle between sensor axes i and j"),
    (
        "`λ, μ, ν`",
        "Rotation angles about x, y, z with respect to the coil system",
    ),
    (
        "`σ_k,i`, `ξ_k,ij`, `B_k`",
        "Coefficient of order k of a polynomial in temperature",
    ),
    ("`f_s`", "The instrument's true sampling frequency [Hz]"),
    (
        "`f_3dB`",
        "Frequency where the response falls to 1/√2 of its low-frequency value [Hz]",
    ),
    (
        "T59, T29",
        "Sensor and coil system temperature channels [°C]",
    ),
    ("CCR", "One recorded measurement (the facility's data file)"),
    (".MAG", "The field program that produced a measurement"),
    ("CoC, DUT", "Centre of the coil system; device under test"),
];

/// Renders the reproduced report with the seed's structure: title block, contents,
/// introduction, one chapter per day (its events, its data table and the analyses the report
/// gives that day), the combined thermal analyses with the complete temperature profile, the
/// mathematical description and the nomenclature. `figures` lists (name, caption) of every
/// figure drawn; each is linked as `figures/<name>.svg` where its section shows it.
pub fn render_markdown(
    campaign: &Campaign,
    plan: &Plan,
    results: &Results,
    figures: &[(&str, &str)],
) -> String {
    let channel = |role: ChannelRole, default: &str| {
        campaign
            .instrument
            .as_ref()
            .and_then(|i| i.channels.iter().find(|c| c.role.value == role))
            .map_or(default.to_string(), |c| c.name.value.clone())
    };
    let context = Context {
        plan,
        results,
        sensor_channel: channel(ChannelRole::Sensor, "T59"),
        coil_channel: channel(ChannelRole::Coil, "T29"),
    };
    let mut figures = FigureList::new(figures);
    let mut body = String::new();
    let mut contents: Vec<(usize, String)> = Vec::new();
    let chapter =
        |out: &mut String, contents: &mut Vec<(usize, String)>, number: &str, title: &str| {
            let depth = number.split('.').count();
            contents.push((depth, format!("{number} {title}")));
            let _ = writeln!(out, "{}\n", heading(number, title));
        };
    let out = &mut body;
    let header = campaign.header.as_ref();

    // Introduction and general setup.
    chapter(out, &mut contents, "1", "Introduction");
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
        if !h.notes.is_empty() {
            let _ = writeln!(out, "General setup:\n");
            for n in &h.notes {
                let _ = writeln!(out, "- {}", n.value);
            }
            let _ = writeln!(out);
        }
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

    // The analyses the report gives a section of its own, by chapter.
    let mut own: Vec<_> = plan
        .steps
        .iter()
        .filter(|s| s.file().is_some() && s.has_own_section())
        .collect();
    let thermal: Vec<&PlannedStep> = plan.steps.iter().filter(|s| s.file().is_none()).collect();
    let numbers = section_numbers(campaign, &own, &thermal);
    let number_of = |s: &PlannedStep| -> Vec<u32> {
        numbers
            .get(s.id.as_str())
            .map_or_else(|| vec![u32::MAX], |(n, _)| section_key(Some(n)))
    };
    own.sort_by_key(|s| number_of(s));
    let measurement_section = |out: &mut String,
                               contents: &mut Vec<(usize, String)>,
                               figures: &mut FigureList,
                               step: &PlannedStep| {
        let (number, title) = numbers
            .get(step.id.as_str())
            .map_or(("", ""), |(n, t)| (n.as_str(), t.as_str()));
        contents.push((number.split('.').count(), format!("{number} {title}")));
        let mut title = format!("{} (`{}`)", heading(number, title), step.id);
        for paragraph in &step.text {
            title.push_str("\n\n");
            title.push_str(paragraph);
        }
        let row = step.file().and_then(|f| {
            campaign
                .days
                .iter()
                .flat_map(|d| &d.rows)
                .find(|r| r.file.value == f)
        });
        let used = UsedFile {
            parameter: step.parameter_file.as_deref(),
            program: row.map(|r| r.program.value.as_str()),
            remark: row
                .and_then(|r| r.remark.as_ref())
                .map(|r| r.value.as_str()),
            facility: match &step.kind {
                PlannedKind::Linear { facility, .. } => Some(facility),
                _ => None,
            },
        };
        if let Some(r) = results.linear.iter().find(|r| r.id == step.id) {
            linear_section(out, &title, &used, r);
        } else if let Some(r) = results.offset.iter().find(|r| r.id == step.id) {
            offset_section(out, &title, &used, r);
        } else if let Some(r) = results.frequency.iter().find(|r| r.id == step.id) {
            frequency_section(out, &title, &used, r);
        } else {
            let _ = writeln!(
                out,
                "{title}\n\nNot computed: see \"Steps that could not be computed\".\n"
            );
        }
        figures.place_rest(out, &step.id);
    };

    // Days.
    for (k, day) in campaign.days.iter().enumerate() {
        let number = (k + 2).to_string();
        chapter(
            out,
            &mut contents,
            &number,
            &format!("Measurements on {}", day.date.value),
        );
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
                // Drawn as sections of their own, below the data table.
                EventKind::Section(_) => None,
            };
            if let Some(line) = line {
                let _ = writeln!(out, "- {at}{line}");
            }
        }
        let _ = writeln!(out);
        chapter(out, &mut contents, &format!("{number}.1"), "Data");
        let _ = writeln!(
            out,
            "| CCD File | Configuration File | Remark |\n| --- | --- | --- |"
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
        // The day's own sections and its analyses, in the order of their numbers.
        let chapter_number = (k + 2) as u32;
        let mut items: Vec<(Vec<u32>, Option<&ReportSection>, Option<&PlannedStep>)> = own
            .iter()
            .filter(|s| number_of(s).first() == Some(&chapter_number))
            .map(|s| (number_of(s), None, Some(*s)))
            .collect();
        for e in &day.events {
            if let EventKind::Section(section) = &e.kind {
                items.push((
                    section_key(Some(&section.heading.value)),
                    Some(section),
                    None,
                ));
            }
        }
        items.sort_by(|a, b| a.0.cmp(&b.0));
        for (_, section, step) in items {
            if let Some(section) = section {
                let (number, title) = split_section(&section.heading.value);
                chapter(out, &mut contents, number, title);
                for paragraph in &section.paragraphs {
                    let _ = writeln!(out, "{}\n", paragraph.value);
                }
            }
            if let Some(step) = step {
                measurement_section(out, &mut contents, &mut figures, step);
            }
        }
    }

    // Combined measurements: the thermal analyses and the complete temperature profile.
    let combined = campaign.days.len() + 2;
    let day_chapters = 2..combined as u32;
    let elsewhere: Vec<_> = own
        .iter()
        .filter(|s| {
            !number_of(s)
                .first()
                .is_some_and(|c| day_chapters.contains(c))
        })
        .collect();
    let period = match (campaign.days.first(), campaign.days.last()) {
        (Some(a), Some(b)) if a.date.value != b.date.value => {
            format!(" from {} – {}", a.date.value, b.date.value)
        }
        (Some(a), _) => format!(" of {}", a.date.value),
        _ => String::new(),
    };
    chapter(
        out,
        &mut contents,
        &combined.to_string(),
        &format!("Combined Measurements{period}"),
    );
    for step in elsewhere {
        measurement_section(out, &mut contents, &mut figures, step);
    }
    // The profile follows the thermal analysis, or stands first without one.
    let profile_number = format!("{combined}.{}", if thermal.is_empty() { 1 } else { 2 });
    if !thermal.is_empty() {
        chapter(
            out,
            &mut contents,
            &format!("{combined}.1"),
            "Thermal-Analysis",
        );
    }
    for step in thermal {
        let (number, title) = numbers
            .get(step.id.as_str())
            .map_or(("", ""), |(n, t)| (n.as_str(), t.as_str()));
        contents.push((number.split('.').count(), format!("{number} {title}")));
        let mut title = format!("{} (`{}`)", heading(number, title), step.id);
        for paragraph in &step.text {
            title.push_str("\n\n");
            title.push_str(paragraph);
        }
        match results.thermal.iter().find(|r| r.id == step.id) {
            Some(r) => thermal_section(
                out,
                &title,
                step.parameter_file.as_deref(),
                r,
                &context,
                &mut figures,
            ),
            None => {
                let _ = writeln!(
                    out,
                    "{title}\n\nNot computed: see \"Steps that could not be computed\".\n"
                );
            }
        }
    }
    chapter(
        out,
        &mut contents,
        &profile_number,
        "Complete Temperature Profile",
    );
    let _ = writeln!(
        out,
        "The complete thermal cycle of the sensor with all cooling and heating phases: the nominal set-points in green, the sensor temperature measured in every file this run read in red, and the thermistor readings the campaign logs as circles. Between the files the recorder's temperature is not part of the data.\n"
    );
    figures.place(out, "complete", "temperature-profile");
    if !results.failures.is_empty() {
        let _ = writeln!(out, "**Steps that could not be computed**\n");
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
    chapter(
        out,
        &mut contents,
        &(combined + 1).to_string(),
        "Mathematical Description of the Calibration",
    );
    let _ = writeln!(out, "{MATHEMATICS}");
    chapter(
        out,
        &mut contents,
        &(combined + 2).to_string(),
        "Nomenclature",
    );
    let _ = writeln!(out, "| Item | Meaning |\n| --- | --- |");
    for (item, meaning) in NOMENCLATURE {
        let _ = writeln!(out, "| {item} | {meaning} |");
    }
    let _ = writeln!(out);

    // Title block, contents, then the body.
    let mut doc = String::new();
    let _ = writeln!(doc, "# {}\n", plan.name);
    if let Some(d) = header.and_then(|h| h.document.as_ref()) {
        let _ = writeln!(
            doc,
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
            let _ = writeln!(doc, "{}  ", a.value);
        }
        for i in &h.institute {
            let _ = writeln!(doc, "{}  ", i.value);
        }
    }
    let _ = writeln!(
        doc,
        "\n_Reproduced by fluxcamp from {} (campaign sha256 `{}`)._\n",
        results.campaign.data_source, results.campaign.source_sha256
    );
    if !results.failures.is_empty() {
        let _ = writeln!(
            doc,
            "**{} step(s) could not be computed**; they are listed at the end of section {profile_number}, and every result that needs them says so.\n",
            results.failures.len()
        );
    }
    let _ = writeln!(doc, "## Contents\n");
    for (depth, line) in &contents {
        let _ = writeln!(doc, "{}- {line}", "  ".repeat(depth.saturating_sub(1)));
    }
    let _ = writeln!(doc);
    doc.push_str(&body);
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unnumbered_steps_are_numbered_after_what_their_chapter_already_holds() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/minimal.camp"
        ))
        .unwrap()
        .replace("../campaigns/", "campaigns/")
            + "\nlinear lin2 \"Second Look\" { file '14-01-10\\17-37-32.CCR'; position 1 }\n"
            + "thermal linear th \"Temperature Fit\" { inputs [lin, lin2]; order 1; sensor T59; coil T29 }\n";
        let checked = crate::check::check(text.as_bytes());
        let campaign = checked.campaign.expect("parses");
        let plan = crate::plan::lower(&campaign).expect("plans");
        let own: Vec<&PlannedStep> = plan
            .steps
            .iter()
            .filter(|s| s.file().is_some() && s.has_own_section())
            .collect();
        let thermal: Vec<&PlannedStep> = plan.steps.iter().filter(|s| s.file().is_none()).collect();
        let numbers = section_numbers(&campaign, &own, &thermal);
        let number = |id: &str| numbers[id].0.as_str();
        // Day 2014-01-10 is chapter 2, whose 2.1 is the data table; the combined chapter is 3.
        assert_eq!(number("lin"), "2.2");
        assert_eq!(number("lin2"), "2.3");
        assert_eq!(number("th"), "3.1.1");
        assert_eq!(numbers["th"].1, "Temperature Fit");
    }
}
