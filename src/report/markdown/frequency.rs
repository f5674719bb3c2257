//! The section of a frequency analysis: "Frequency Measurements".

use std::fmt::Write;

use super::super::figure::tick_label as tick;
use super::super::format::{fixed, precise};
use super::common::{UsedFile, used_file};
use crate::plan::FrequencySetup;
use crate::results::FrequencyResult;

/// The cell of an axis that does not see the field: it has no value of its own.
const NOT_SEEN: &str = "– (sees no field)";

/// How the field was applied and which sensor axes saw it, in words.
fn field_sentence(setup: Option<&FrequencySetup>) -> String {
    let Some(setup) = setup else {
        return "One frequency is applied at a time, so no beats occur.".to_string();
    };
    let on = setup
        .field_axis
        .map_or("one coil axis".to_string(), |a| format!("{a} only"));
    let orientation = setup
        .elevation_azimuth_deg
        .map(|(e, a)| format!(" (elevation {e}°, azimuth {a}°)"))
        .unwrap_or_default();
    let seen = match setup.axes_seeing_field().as_deref() {
        None => String::new(),
        Some([]) => format!("; in this orientation{orientation} no sensor axis sees it"),
        Some([_, _, _]) => {
            format!("; in this orientation{orientation} all three sensor axes see it at once")
        }
        Some(axes) => {
            let names: Vec<String> = axes.iter().map(|a| a.to_string()).collect();
            format!(
                "; in this orientation{orientation} only {} {} it, the other{} only its cross-talk",
                names.join(" and "),
                if axes.len() == 1 { "sees" } else { "see" },
                if axes.len() == 1 { "s" } else { "" }
            )
        }
    };
    format!("One frequency is applied at a time, on {on}, so no beats occur{seen}.")
}

pub(super) fn frequency_section(
    out: &mut String,
    title: &str,
    used: &UsedFile,
    r: &FrequencyResult,
    setup: Option<&FrequencySetup>,
) {
    let _ = writeln!(out, "{title}\n");
    let _ = writeln!(
        out,
        "The AC measurement gives the instrument's actual sampling frequency f_s and its frequency response (amplitude against frequency). {}\n",
        field_sentence(setup)
    );
    used_file(out, used);
    let _ = writeln!(
        out,
        "**Calibration Parameter**\n\nSampling frequency (nominal {} Hz):\n\n| Component | f_s [Hz] | Standard deviation [Hz] |\n| --- | ---: | ---: |",
        tick(r.nominal_rate_hz)
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(
            out,
            "| {c} | {} | {} |",
            r.fs_hz[i].map_or_else(|| NOT_SEEN.to_owned(), |f| fixed(f, 4)),
            r.fs_std_hz[i].map_or_else(|| "–".to_owned(), |f| precise(f, 6))
        );
    }
    let _ = writeln!(
        out,
        "| Mean Sampling Frequency | {} | {} |\n",
        fixed(r.fs_mean_hz, 4),
        precise(r.fs_mean_std_hz, 6)
    );
    if r.fs_mean_rule == "weighted" {
        let _ = writeln!(
            out,
            "The mean weights each axis by the inverse variance of its own mean (its scatter over the segments it used), so an axis that sees the field weakly counts as little as it knows; its deviation is the mean's 1σ, widened where the axes disagree beyond their scatter.\n"
        );
    }
    let _ = writeln!(
        out,
        "3 dB corner frequency:\n\n| Component | f_3dB [Hz] |\n| --- | ---: |"
    );
    for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
        let corner = r.f3db_hz[i].map_or_else(|| NOT_SEEN.to_owned(), |f| fixed(f, 2));
        let _ = writeln!(out, "| {c} | {corner} |");
    }
    let _ = writeln!(
        out,
        "\nNote: the corner is the {} of the measured response.\n",
        if r.corner_method == "fit" {
            "fitted boxcar corner"
        } else {
            "−3 dB crossing"
        }
    );
    if r.delay_s.iter().any(Option::is_some) {
        let _ = writeln!(
            out,
            "Timing delay, the output's lag behind the applied field from its phase at the frequencies up to an eighth of the nominal rate (1σ statistical):\n\n| Component | τ [ms] | 1σ [ms] |\n| --- | ---: | ---: |"
        );
        for (i, c) in ["X", "Y", "Z"].iter().enumerate() {
            let ms = |v: Option<f64>, decimals| {
                v.map_or_else(|| NOT_SEEN.to_owned(), |v| precise(v * 1e3, decimals))
            };
            let _ = writeln!(
                out,
                "| {c} | {} | {} |",
                ms(r.delay_s[i], 4),
                ms(r.delay_std_s[i], 5)
            );
        }
        let _ = writeln!(out);
    }
    let default = crate::engine::frequency::normalisation_text(Default::default());
    if !r.normalisation.is_empty() && r.normalisation != default {
        let _ = writeln!(
            out,
            "The amplitudes are normalised to the response at {}.\n",
            r.normalisation
        );
    }
    for note in &r.notes {
        let _ = writeln!(out, "Note: {note}.\n");
    }
    let _ = writeln!(
        out,
        "Applied frequencies and measured amplitudes:\n\n| Applied Frequency [Hz] | Bx [enT] | By [enT] | Bz [enT] | not used for f_s |\n| ---: | ---: | ---: | ---: | --- |"
    );
    for a in &r.amplitudes {
        let mut reasons: Vec<&str> = a.excluded.values().map(String::as_str).collect();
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
