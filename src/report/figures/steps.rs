//! The figures of one measurement step, built while its samples are in memory: applied
//! fields, measured data, residuals over time and against each axis, temperatures, and the
//! frequency response.

use super::ChannelNames;
use super::common::{AXES, components_over_time, one_panel, time_axis};
use crate::engine::frequency::FrequencyAnalysis;
use crate::engine::{LinearCalibration, LinearOptions, Samples};
use crate::report::figure::{
    Axis, ENVELOPE_BUCKETS, Figure, Legend, Panel, SCATTER_CELLS, Series, Style, envelope,
    thin_scatter,
};

/// Coil and sensor temperature of one file, as the report shows them for every analysis.
pub(super) fn temperature_figures(
    step: &str,
    samples: &Samples,
    channels: &ChannelNames,
) -> [Figure; 2] {
    let trace = |values: &[f64], label: &str, colour| {
        let points: Vec<(f64, f64)> = samples
            .t_s
            .iter()
            .copied()
            .zip(values.iter().copied())
            .collect();
        vec![Series::new(
            label,
            Style::Line,
            colour,
            envelope(&points, ENVELOPE_BUCKETS),
        )]
    };
    [
        one_panel(
            format!("{step}-coil-temperature"),
            "Coil System Temperature",
            time_axis(),
            Axis::linear(format!("coil temperature {} [°C]", channels.coil)),
            trace(&samples.t_coil_c, &channels.coil, 4),
        ),
        one_panel(
            format!("{step}-sensor-temperature"),
            "Sensor Temperature",
            time_axis(),
            Axis::linear(format!("sensor temperature {} [°C]", channels.sensor)),
            trace(&samples.t_sensor_c, &channels.sensor, 0),
        ),
    ]
}

/// The figures of a linear calibration: applied fields, measured data, model quality over
/// time, residuals against each field axis, coil and sensor temperature.
pub fn linear_figures(
    step: &str,
    samples: &Samples,
    fit: &LinearCalibration,
    options: &LinearOptions,
    channels: &ChannelNames,
) -> Vec<Figure> {
    let residuals = fit.residuals_nt(samples, options);
    linear_figures_of(step, samples, &residuals, channels)
}

/// The figures of a linear calibration over several runs, each `(samples, fit)` holding the
/// shared `Φ` with that run's own offset trend: the runs are shown one after the other, each
/// starting where the one before ended, on the time of the first.
pub fn linear_runs_figures(
    step: &str,
    runs: &[(&Samples, LinearCalibration)],
    options: &LinearOptions,
    channels: &ChannelNames,
) -> Vec<Figure> {
    let mut joined = Samples::default();
    let mut residuals: Vec<(usize, nalgebra::Vector3<f64>)> = Vec::new();
    let mut shift_s = 0.0;
    for (samples, fit) in runs {
        let first = joined.len();
        residuals.extend(
            fit.residuals_nt(samples, options)
                .into_iter()
                .map(|(i, e)| (first + i, e)),
        );
        let step_s = samples
            .t_s
            .get(1)
            .zip(samples.t_s.first())
            .map_or(0.0, |(b, a)| b - a);
        let start_s = samples.t_s.first().copied().unwrap_or(0.0);
        joined
            .t_s
            .extend(samples.t_s.iter().map(|t| shift_s + t - start_s));
        joined.field_nt.extend_from_slice(&samples.field_nt);
        joined.raw_ent.extend_from_slice(&samples.raw_ent);
        joined.t_sensor_c.extend_from_slice(&samples.t_sensor_c);
        joined.t_coil_c.extend_from_slice(&samples.t_coil_c);
        shift_s = joined.t_s.last().copied().unwrap_or(shift_s) + step_s;
    }
    linear_figures_of(step, &joined, &residuals, channels)
}

/// The figures of a linear calibration from its samples and its residuals at the samples the
/// fit used, as (sample index, residual \[nT\]).
fn linear_figures_of(
    step: &str,
    samples: &Samples,
    residuals: &[(usize, nalgebra::Vector3<f64>)],
    channels: &ChannelNames,
) -> Vec<Figure> {
    let residual_series: Vec<Series> = (0..3)
        .map(|axis| {
            let points: Vec<(f64, f64)> = residuals
                .iter()
                .map(|(i, e)| (samples.t_s[*i], e[axis]))
                .collect();
            Series::new(
                format!("ΔB{}", AXES[axis].to_uppercase()),
                Style::Points,
                axis,
                envelope(&points, ENVELOPE_BUCKETS),
            )
        })
        .collect();
    let mut figures = vec![
        one_panel(
            format!("{step}-applied-fields"),
            "Applied Fields",
            time_axis(),
            Axis::linear("applied field B^FLD, coil axes [nT]"),
            components_over_time(samples, "FLD ", |i| samples.field_nt[i].into()),
        ),
        one_panel(
            format!("{step}-measured-data"),
            "Measured Data",
            time_axis(),
            Axis::linear("raw output B^r [enT]"),
            components_over_time(samples, "B", |i| samples.raw_ent[i].into()),
        ),
        one_panel(
            format!("{step}-model-quality"),
            "Model Quality - Differences of applied field and modelled measurement data",
            time_axis(),
            Axis::linear("B^c − Φ (B^r − B^or) [nT]"),
            residual_series,
        ),
    ];
    for (field_axis, name) in AXES.iter().enumerate() {
        let series = (0..3)
            .map(|axis| {
                let points: Vec<(f64, f64)> = residuals
                    .iter()
                    .map(|(i, e)| (samples.field_nt[*i][field_axis], e[axis]))
                    .collect();
                Series::new(
                    format!("ΔB{}", AXES[axis].to_uppercase()),
                    Style::Points,
                    axis,
                    thin_scatter(&points, SCATTER_CELLS),
                )
            })
            .collect();
        figures.push(one_panel(
            format!("{step}-residuals-vs-fld-{name}"),
            &format!("RESIDUALS vs FLD {}", name.to_uppercase()),
            Axis::linear(format!("coil field FLD {} [nT]", name.to_uppercase())),
            Axis::linear("residual [nT]"),
            series,
        ));
    }
    figures.extend(temperature_figures(step, samples, channels));
    figures
}

/// The figures of an offset calculation: raw data and the position over time.
pub fn offset_figures(step: &str, samples: &Samples, channels: &ChannelNames) -> Vec<Figure> {
    let mut panels = vec![Panel::new(
        time_axis(),
        Axis::linear("raw output B^r [enT]"),
        components_over_time(samples, "B", |i| samples.raw_ent[i].into()),
    )];
    if let Some(positions) = &samples.position {
        let mut changes: Vec<(f64, f64)> = Vec::new();
        for (k, p) in positions.iter().enumerate() {
            if k == 0 || positions[k - 1] != *p {
                changes.push((samples.t_s[k], *p as f64));
            }
        }
        if let Some(last) = samples.t_s.last() {
            changes.push((*last, *positions.last().unwrap_or(&0) as f64));
        }
        panels.push(Panel::new(
            time_axis(),
            Axis::linear("position [id]"),
            vec![Series::new("position", Style::Steps, 3, changes)],
        ));
    }
    let mut figures = vec![Figure {
        name: format!("{step}-measured-data"),
        caption: "Measured Data".into(),
        panels,
    }];
    figures.extend(temperature_figures(step, samples, channels));
    figures
}

/// The figures of a frequency analysis: applied frequencies, the used packets of data, the
/// calculated response on log axes, coil and sensor temperature.
pub fn frequency_figures(
    step: &str,
    samples: &Samples,
    fit: &FrequencyAnalysis,
    channels: &ChannelNames,
) -> Vec<Figure> {
    let mut figures = Vec::new();
    if let Some(freq) = &samples.freq_hz {
        let points: Vec<(f64, f64)> = samples
            .t_s
            .iter()
            .copied()
            .zip(freq.iter().copied())
            .collect();
        figures.push(one_panel(
            format!("{step}-applied-frequencies"),
            "Applied Frequencies for AC Analysis",
            time_axis(),
            Axis::log("applied frequency [Hz]"),
            vec![Series::new(
                "f",
                Style::Line,
                3,
                envelope(&points, ENVELOPE_BUCKETS),
            )],
        ));
    }
    let used: Vec<usize> = fit.segments.iter().flat_map(|s| s.range.clone()).collect();
    let per_segment = (ENVELOPE_BUCKETS / fit.segments.len().max(1)).max(4);
    // One line per segment and axis, so that nothing joins the packets across the gaps.
    let packets: Vec<Series> = (0..3)
        .flat_map(|axis| {
            fit.segments.iter().enumerate().map(move |(k, s)| {
                let points: Vec<(f64, f64)> = s
                    .range
                    .clone()
                    .map(|i| (samples.t_s[i], samples.raw_ent[i][axis]))
                    .collect();
                let label = if k == 0 {
                    format!("B{}", AXES[axis].to_uppercase())
                } else {
                    String::new()
                };
                Series::new(label, Style::Line, axis, envelope(&points, per_segment))
            })
        })
        .collect();
    figures.push(one_panel(
        format!("{step}-used-packets"),
        "Used packets of Measured data for the Frequency analysis",
        time_axis(),
        Axis::linear(format!(
            "raw output B^r [enT] ({} samples used)",
            used.len()
        )),
        packets,
    ));
    let mut response: Vec<Series> = Vec::new();
    let mut excluded: Vec<(f64, f64)> = Vec::new();
    // Above the Nyquist frequency an amplitude is an alias, not the response at the applied
    // frequency: those points are drawn apart, unjoined, with the Nyquist frequency marked.
    let nyquist_hz = 0.5 * fit.fs_mean_hz;
    let mut aliased: Vec<(f64, f64)> = Vec::new();
    for (axis, name) in AXES.iter().enumerate() {
        // An axis that does not see the field has no response to draw.
        let Some(corner_hz) = fit.f3db_hz[axis] else {
            continue;
        };
        let plateau = fit.plateau_ent[axis];
        let mut points = Vec::new();
        for s in &fit.segments {
            let gain = s.axes[axis].amplitude_ent / plateau;
            if s.axes[axis].excluded.is_some() {
                excluded.push((s.freq_hz, gain));
            } else if s.freq_hz > nyquist_hz {
                aliased.push((s.freq_hz, gain));
            } else {
                points.push((s.freq_hz, gain));
            }
        }
        response.push(Series::new(
            format!("B{} (f_3dB {:.2} Hz)", name.to_uppercase(), corner_hz),
            Style::Line,
            axis,
            points,
        ));
    }
    if !aliased.is_empty() {
        response.push(Series::new(
            "aliased (above f_s/2)",
            Style::Points,
            4,
            aliased,
        ));
    }
    let (lo, hi) = fit
        .segments
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.freq_hz), hi.max(s.freq_hz))
        });
    response.push(Series::new(
        "−3 dB",
        Style::Line,
        3,
        vec![
            (lo, std::f64::consts::FRAC_1_SQRT_2),
            (hi, std::f64::consts::FRAC_1_SQRT_2),
        ],
    ));
    response.push(Series::new(
        "not used (see table)",
        Style::Circles,
        3,
        excluded,
    ));
    // The marker spans the amplitudes drawn, so it sets no range of its own.
    let gains = response
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|g| g.is_finite() && *g > 0.0);
    let (low, high) = gains.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), g| {
        (l.min(g), h.max(g))
    });
    if nyquist_hz.is_finite() && nyquist_hz > lo && low < high {
        response.push(Series::new(
            format!("f_s/2 = {nyquist_hz:.2} Hz"),
            Style::Line,
            3,
            vec![(nyquist_hz, low), (nyquist_hz, high)],
        ));
    }
    figures.push(Figure {
        name: format!("{step}-frequency-response"),
        caption: "Calculated Frequency Response".into(),
        panels: vec![
            Panel::new(
                Axis::log("applied frequency [Hz]"),
                Axis::log("amplitude / low-frequency amplitude [1]"),
                response,
            )
            .legend_at(Legend::LowerLeft),
        ],
    });
    figures.extend(temperature_figures(step, samples, channels));
    figures
}
