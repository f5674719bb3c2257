//! The section of a thermal fit: its inputs, the facility's parameters of its first step, and
//! its polynomials with their uncertainties.

use std::fmt::Write;

use super::super::format::{dms, fixed, scientific};
use super::common::{Context, FigureList, matrix, source_and_correction};
use crate::plan::PlannedKind;
use crate::results::{MeanTemperature, ThermalResult};

/// A table of polynomials, one row per component, each followed by the 1σ of its
/// coefficients where the fit gives them (the report prints none).
pub(super) fn polynomial_table(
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
        // A fit through exactly as many inputs as coefficients has no 1σ: no row then.
        if let Some(s) = std.and_then(|s| s.get(k)).filter(|s| s.len() == p.len()) {
            let cells: Vec<String> = s
                .iter()
                .map(|c| format!("±{}", scientific(*c, 2)))
                .collect();
            let _ = writeln!(out, "| 1σ | {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(out);
}

pub(super) fn thermal_section(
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
        let _ = writeln!(
            out,
            "Thermal parameter file: `{p}`, written by fluxcamp as `parameters/{}`\n",
            crate::plan::parameter_output_name("", Some(p))
        );
    }
    if !r.dropped.is_empty() {
        let _ = writeln!(out, "Left out: {}\n", r.dropped.join("; "));
    }
    if let (Some(rho), Some(first)) = (&r.initial_rho, &r.initial_step) {
        let _ = writeln!(out, "**Facility Parameter**\n");
        if let Some(l) = context.results.linear.iter().find(|l| &l.id == first) {
            matrix(
                out,
                &format!(
                    "Nominal sensor setup `{} = R_nom B_c`, `R_nom` =",
                    context.plan.report.wording.words().sensor_frame
                ),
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
    if let Some(channel) = &r.temperature_channel {
        let _ = writeln!(
            out,
            "The fit is against the housekeeping temperature {channel}: each input at its mean {channel} over its file, and the calibration holds in {channel}.\n"
        );
    }
    figures.place(out, &r.id, "temperature-profile");
    if r.kind == "frequency" {
        figures.place(out, &r.id, "coil-temperature");
    }
    // Without degrees of freedom (as many inputs as coefficients) the scatter about the fit
    // is zero by construction, and says nothing of the coefficients' uncertainty: the rows
    // then give the total of the parts, which the inputs' own 1σ carry.
    let has_std = r.coefficient_std.values().flatten().any(|s| !s.is_empty());
    let _ = writeln!(
        out,
        "**Calibration Parameter** — polynomials in the {} [°C] of order {}; {}:\n",
        match &r.temperature_channel {
            Some(channel) => format!("housekeeping temperature T = {channel}"),
            None => "sensor temperature T".to_owned(),
        },
        r.order,
        if has_std {
            "the 1σ rows, from the steps' scatter about the fit, are not in the printed report"
        } else {
            "the fit has as many coefficients as inputs, so no scatter about it is left: the 1σ rows are the total of its statistical, reproducibility and systematic parts (The Parts of the Uncertainty), not in the printed report"
        }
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
            r.one_sigma(std_key).map(|(s, _)| s).as_ref(),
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
    if let Some(c) = r.sample_rate_hz.as_ref().filter(|c| c.len() > 1) {
        let std = r
            .coefficient_std
            .get("sample_rate_hz")
            .and_then(|rows| rows.first());
        let terms: Vec<String> = c
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let sd = std
                    .and_then(|s| s.get(k))
                    .map(|s| format!(" ± {}", scientific(*s, 2)))
                    .unwrap_or_default();
                match k {
                    0 => format!("({}{sd})", fixed(*v, 6)),
                    1 => format!("({}{sd}) T", scientific(*v, 4)),
                    _ => format!("({}{sd}) T^{k}", scientific(*v, 4)),
                }
            })
            .collect();
        let _ = writeln!(
            out,
            "Sampling frequency against the {}: f_s(T) = {} Hz, T in °C.\n",
            temperature_words(r),
            terms.join(" + ")
        );
    }
    let tabulated = [
        "sigma",
        "misalignment_deg",
        "b_or_ent",
        "b_off_ent",
        "f3db_hz",
        "sample_rate_hz",
    ];
    for (quantity, stds) in r
        .coefficient_std
        .iter()
        .filter(|(q, _)| !tabulated.contains(&q.as_str()))
        .filter(|(_, stds)| stds.iter().all(|s| !s.is_empty()))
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

/// The table of a thermal fit's inputs, as the report's "Used Temperature Measurements",
/// with each input's temperature and the values the fit used.
pub(super) fn inputs_table(out: &mut String, r: &ThermalResult, context: &Context) {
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
    let channel = r.temperature_channel.as_deref();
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
                .and_then(|x| Some((x.mean_temperature_c(channel)?, x.sigma, 6))),
            "offset" => context
                .results
                .offset
                .iter()
                .find(|x| &x.id == id)
                .and_then(|x| Some((x.mean_temperature_c(channel)?, x.offset_ent, 2))),
            _ => context
                .results
                .frequency
                .iter()
                .find(|x| &x.id == id)
                .and_then(|x| {
                    let [a, b, c] = x.f3db_hz;
                    Some((x.mean_temperature_c(channel)?, [a?, b?, c?], 3))
                }),
        };
        if let Some((t, v, decimals)) = found {
            let _ = writeln!(
                out,
                "| {} | `{id}` | {} | {} | {} | {} |",
                super::common::code(parameter),
                fixed(t, 1),
                fixed(v[0], decimals),
                fixed(v[1], decimals),
                fixed(v[2], decimals)
            );
        }
    }
    let _ = writeln!(out);
}

/// What a fit's polynomials are in: the sensor temperature, or its housekeeping channel.
fn temperature_words(r: &ThermalResult) -> String {
    match &r.temperature_channel {
        Some(channel) => format!("housekeeping temperature {channel}"),
        None => "sensor temperature".to_owned(),
    }
}
