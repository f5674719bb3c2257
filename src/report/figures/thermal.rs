//! The figures of the thermal fits, from the results of their inputs: each fitted quantity
//! with its data and polynomial, the temperatures of each input, and the campaign's complete
//! temperature profile.

use super::ChannelNames;
use super::common::{AXES, SECONDS_PER_HOUR, one_panel};
use crate::data::twin::ThermalEvent;
use crate::engine::Samples;
use crate::plan::Plan;
use crate::report::figure::{Axis, ENVELOPE_BUCKETS, Figure, Panel, Series, Style, envelope};
use crate::results::{Results, ThermalResult};
use std::collections::BTreeMap;

/// The temperatures of one file on the campaign's clock, for the temperature profiles.
#[derive(Debug, Clone, PartialEq)]
pub struct TemperatureTrace {
    /// The file's start [s since midnight of the campaign's first day].
    pub start_s: f64,
    /// Sensor temperature over campaign time [(h, °C)], thinned to its envelope.
    pub sensor_c: Vec<(f64, f64)>,
    /// Mean sensor temperature [°C].
    pub sensor_mean_c: f64,
    /// Mean coil temperature [°C].
    pub coil_mean_c: f64,
}

impl TemperatureTrace {
    /// The trace of `samples`, recorded from `start_s` on.
    pub fn new(start_s: f64, samples: &Samples) -> Self {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let points: Vec<(f64, f64)> = samples
            .t_s
            .iter()
            .zip(&samples.t_sensor_c)
            .map(|(t, c)| ((start_s + t) / SECONDS_PER_HOUR, *c))
            .collect();
        TemperatureTrace {
            start_s,
            sensor_c: envelope(&points, ENVELOPE_BUCKETS / 8),
            sensor_mean_c: mean(&samples.t_sensor_c),
            coil_mean_c: mean(&samples.t_coil_c),
        }
    }
}

/// The label of the campaign clock's axis.
pub(super) fn campaign_time_axis(plan: &Plan) -> Axis {
    Axis::linear(match plan.report.days.first() {
        Some(day) => format!("time since {} 00:00 [h]", day.date),
        None => "time [h]".to_string(),
    })
}

/// A polynomial in T [°C], ascending coefficients, drawn over `range`.
pub(super) fn polynomial_curve(coefficients: &[f64], (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    const POINTS: usize = 64;
    (0..=POINTS)
        .map(|k| {
            let t = lo + (hi - lo) * k as f64 / POINTS as f64;
            let value = coefficients.iter().rev().fold(0.0, |acc, c| acc * t + c);
            (t, value)
        })
        .collect()
}

/// Three stacked panels, one per component: the steps' values against temperature and, if
/// given, the fitted polynomial.
pub(super) fn fit_panels(
    temperature_axis: &str,
    names: [&str; 3],
    unit: &str,
    data: &[(f64, [f64; 3])],
    polynomials: Option<&Vec<Vec<f64>>>,
) -> Vec<Panel> {
    let range = data
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (t, _)| {
            (lo.min(*t), hi.max(*t))
        });
    (0..3)
        .map(|axis| {
            let mut series = vec![Series::new(
                "steps",
                Style::Points,
                axis,
                data.iter().map(|(t, v)| (*t, v[axis])).collect(),
            )];
            if let Some(p) = polynomials.and_then(|p| p.get(axis))
                && range.0 <= range.1
            {
                series.push(Series::new(
                    format!("fit, order {}", p.len().saturating_sub(1)),
                    Style::Line,
                    3,
                    polynomial_curve(p, range),
                ));
            }
            Panel::new(
                Axis::linear(format!("{temperature_axis} [°C]")),
                Axis::linear(format!("{} [{unit}]", names[axis])),
                series,
            )
        })
        .collect()
}

/// The sensor temperature of the steps a thermal fit used, over the campaign's time.
pub(super) fn thermal_profile(
    id: &str,
    plan: &Plan,
    inputs: &[String],
    traces: &BTreeMap<String, TemperatureTrace>,
) -> Figure {
    let channels = ChannelNames::of(plan);
    let mut series: Vec<Series> = Vec::new();
    let mut means = Vec::new();
    for (k, input) in inputs.iter().enumerate() {
        if let Some(trace) = traces.get(input) {
            series.push(Series::new(
                if k == 0 { channels.sensor.as_str() } else { "" },
                Style::Thick,
                0,
                trace.sensor_c.clone(),
            ));
            means.push((trace.start_s / SECONDS_PER_HOUR, trace.sensor_mean_c));
        }
    }
    series.push(Series::new("mean of each step", Style::Points, 3, means));
    one_panel(
        format!("{id}-temperature-profile"),
        "Temperature Profile",
        campaign_time_axis(plan),
        Axis::linear(format!("sensor temperature {} [°C]", channels.sensor)),
        series,
    )
}

/// The figures of a thermal fit: the temperature profile of its inputs, each fitted quantity
/// with its data, and what the report adds per kind (model residuals and rotation for linear
/// axes, coil temperature and residual field for offsets, coil temperature and sample rate
/// for the AC transfer function).
pub fn thermal_figures(
    plan: &Plan,
    thermal: &ThermalResult,
    results: &Results,
    traces: &BTreeMap<String, TemperatureTrace>,
) -> Vec<Figure> {
    let id = thermal.id.as_str();
    let channels = ChannelNames::of(plan);
    // The fit's temperature: the sensor's, or the housekeeping channel it is against.
    let channel = thermal.temperature_channel.as_deref();
    let temperature_axis = match channel {
        Some(c) => format!("housekeeping temperature {c}"),
        None => format!("sensor temperature {}", channels.sensor),
    };
    let t_c =
        |r: &dyn crate::results::MeanTemperature| r.mean_temperature_c(channel).unwrap_or(f64::NAN);
    let mut figures = vec![thermal_profile(id, plan, &thermal.inputs, traces)];
    let figure = |what: &str, caption: &str, panels: Vec<Panel>| Figure {
        name: format!("{id}-{what}"),
        caption: caption.into(),
        panels,
    };
    let coil_temperature = |caption: &str| {
        let points: Vec<(f64, f64)> = thermal
            .inputs
            .iter()
            .filter_map(|i| traces.get(i))
            .map(|t| (t.start_s / SECONDS_PER_HOUR, t.coil_mean_c))
            .collect();
        one_panel(
            format!("{id}-coil-temperature"),
            caption,
            campaign_time_axis(plan),
            Axis::linear(format!("mean coil temperature {} [°C]", channels.coil)),
            vec![
                Series::new(channels.coil.as_str(), Style::Line, 4, points.clone()),
                Series::new("", Style::Points, 4, points),
            ],
        )
    };
    match thermal.kind.as_str() {
        "linear" => {
            let steps: Vec<_> = thermal
                .inputs
                .iter()
                .filter_map(|i| results.linear.iter().find(|r| &r.id == i))
                .collect();
            let at =
                |f: &dyn Fn(&crate::results::LinearResult) -> [f64; 3]| -> Vec<(f64, [f64; 3])> {
                    steps.iter().map(|r| (t_c(*r), f(r))).collect()
                };
            figures.push(figure(
                "sensitivities",
                "Temperature dependence of Sensitivities",
                fit_panels(
                    &temperature_axis,
                    ["σ_x", "σ_y", "σ_z"],
                    "1",
                    &at(&|r| r.sigma),
                    thermal.sigma.as_ref(),
                ),
            ));
            figures.push(figure(
                "misalignment",
                "Temperature dependence of Misalignment Angles",
                fit_panels(
                    &temperature_axis,
                    ["ξ_xy", "ξ_xz", "ξ_yz"],
                    "deg",
                    &at(&|r| {
                        [
                            r.misalignment_deg.xy,
                            r.misalignment_deg.xz,
                            r.misalignment_deg.yz,
                        ]
                    }),
                    thermal.misalignment_deg.as_ref(),
                ),
            ));
            figures.push(figure(
                "b-or",
                "Temperature dependence of Offset and Residual Field",
                fit_panels(
                    &temperature_axis,
                    ["B^or_x", "B^or_y", "B^or_z"],
                    "enT",
                    &at(&|r| r.b_or_mean_nt),
                    thermal.b_or_ent.as_ref(),
                ),
            ));
            let errors: Vec<Panel> = (0..3)
                .map(|axis| {
                    Panel::new(
                        Axis::linear(format!("{temperature_axis} [°C]")),
                        Axis::linear(format!("model error {} [nT]", AXES[axis].to_uppercase())),
                        vec![
                            Series::new(
                                "maximum",
                                Style::Points,
                                axis,
                                steps
                                    .iter()
                                    .map(|r| (t_c(*r), r.model_error_nt.max[axis]))
                                    .collect(),
                            ),
                            Series::new(
                                "minimum",
                                Style::Circles,
                                axis,
                                steps
                                    .iter()
                                    .map(|r| (t_c(*r), r.model_error_nt.min[axis]))
                                    .collect(),
                            ),
                        ],
                    )
                })
                .collect();
            figures.push(figure(
                "model-residuals",
                "Residuals of Thermal Model",
                errors,
            ));
            figures.push(figure(
                "rotation",
                "Sensor Rotation during Test",
                fit_panels(
                    &temperature_axis,
                    ["rotation @ X λ_x", "rotation @ Y μ_y", "rotation @ Z ν_z"],
                    "deg",
                    &at(&|r| r.rotation_angles_deg),
                    None,
                ),
            ));
        }
        "offset" => {
            let steps: Vec<_> = thermal
                .inputs
                .iter()
                .filter_map(|i| results.offset.iter().find(|r| &r.id == i))
                .collect();
            let data: Vec<(f64, [f64; 3])> =
                steps.iter().map(|r| (t_c(*r), r.offset_ent)).collect();
            figures.push(figure(
                "b-off",
                "Temperature dependence of Sensor Offsets",
                fit_panels(
                    &temperature_axis,
                    ["B_off,x", "B_off,y", "B_off,z"],
                    "enT",
                    &data,
                    thermal.b_off_ent.as_ref(),
                ),
            ));
            figures.push(coil_temperature(
                "Coil System Temperature during Thermal Measurements",
            ));
            let residual: Vec<Series> = (0..3)
                .map(|axis| {
                    let points: Vec<(f64, f64)> = steps
                        .iter()
                        .filter_map(|r| {
                            Some((
                                traces.get(&r.id)?.start_s / SECONDS_PER_HOUR,
                                r.residual_ent[axis],
                            ))
                        })
                        .collect();
                    Series::new(format!("B_res,{}", AXES[axis]), Style::Line, axis, points)
                })
                .collect();
            figures.push(one_panel(
                format!("{id}-residual-field"),
                "Coil System Residual Fields during Thermal Measurements",
                campaign_time_axis(plan),
                Axis::linear("residual field, sensor axes [enT]"),
                residual,
            ));
        }
        "frequency" => {
            let steps: Vec<_> = thermal
                .inputs
                .iter()
                .filter_map(|i| results.frequency.iter().find(|r| &r.id == i))
                .collect();
            figures.push(coil_temperature(
                "Coil System Temperature during Thermal AC Measurements",
            ));
            // A thermal fit's inputs have every axis's corner (an input without one is dropped).
            let data: Vec<(f64, [f64; 3])> = steps
                .iter()
                .filter_map(|r| match r.f3db_hz {
                    [Some(x), Some(y), Some(z)] => Some((t_c(*r), [x, y, z])),
                    _ => None,
                })
                .collect();
            figures.push(figure(
                "f3db",
                "Temperature dependence of 3dB Corner Frequency",
                fit_panels(
                    &temperature_axis,
                    ["f_3dB,x", "f_3dB,y", "f_3dB,z"],
                    "Hz",
                    &data,
                    thermal.f3db_hz.as_ref(),
                ),
            ));
            let rates: Vec<Series> = (0..3)
                .map(|axis| {
                    Series::new(
                        format!("f_s from B{}", AXES[axis].to_uppercase()),
                        Style::Points,
                        axis,
                        steps
                            .iter()
                            .filter_map(|r| Some((t_c(*r), r.fs_hz[axis]?)))
                            .collect(),
                    )
                })
                .chain(thermal.sample_rate_mean_hz.map(|mean| {
                    let range = steps
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                            (lo.min(t_c(*r)), hi.max(t_c(*r)))
                        });
                    Series::new(
                        format!("mean {mean:.6} Hz"),
                        Style::Line,
                        3,
                        vec![(range.0, mean), (range.1, mean)],
                    )
                }))
                .collect();
            figures.push(one_panel(
                format!("{id}-sample-rate"),
                "Instrument Sampling Frequency versus Sensor Temperature",
                Axis::linear(format!("{temperature_axis} [°C]")),
                Axis::linear("sampling frequency f_s [Hz]"),
                rates,
            ));
        }
        _ => {}
    }
    figures
}

/// The complete thermal cycle: the nominal set-points (green), the sensor temperature of every
/// file read (red) and the thermistor readings the campaign logs.
pub fn complete_temperature_profile(
    plan: &Plan,
    traces: &BTreeMap<String, TemperatureTrace>,
) -> Figure {
    let mut series = Vec::new();
    let end_h = traces
        .values()
        .filter_map(|t| t.sensor_c.last().map(|p| p.0))
        .fold(0.0, f64::max);
    // The nominal temperature: held from one set-point to the next, absent while the control
    // is off.
    let mut piece: Vec<(f64, f64)> = Vec::new();
    let mut pieces = Vec::new();
    let set_points = plan
        .recordings
        .thermal_events
        .iter()
        .filter_map(|&(at_s, e)| match e {
            ThermalEvent::SetPoint(c) => Some((at_s, Some(c))),
            ThermalEvent::Off => Some((at_s, None)),
            _ => None,
        });
    for (at_s, target) in set_points {
        let at_h = at_s / SECONDS_PER_HOUR;
        if let Some(&(_, held)) = piece.last() {
            piece.push((at_h, held));
        }
        match target {
            Some(c) => piece.push((at_h, c)),
            None => pieces.push(std::mem::take(&mut piece)),
        }
    }
    if let Some(&(at_h, held)) = piece.last() {
        piece.push((end_h.max(at_h), held));
    }
    pieces.push(piece);
    for (k, p) in pieces.into_iter().filter(|p| !p.is_empty()).enumerate() {
        series.push(Series::new(
            if k == 0 { "nominal" } else { "" },
            Style::Line,
            1,
            p,
        ));
    }
    let mut traces: Vec<&TemperatureTrace> = traces.values().collect();
    traces.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    for (k, t) in traces.iter().enumerate() {
        series.push(Series::new(
            if k == 0 { "measured (files read)" } else { "" },
            Style::Thick,
            0,
            t.sensor_c.clone(),
        ));
    }
    let readings: Vec<(f64, f64)> = plan
        .recordings
        .thermal_events
        .iter()
        .filter_map(|&(at_s, e)| match e {
            ThermalEvent::SensorReading(c) => Some((at_s / SECONDS_PER_HOUR, c)),
            _ => None,
        })
        .collect();
    if let Some(channel) = &plan.instrument.sensor_channel {
        series.push(Series::new(
            format!("thermistor {channel} (logged)"),
            Style::Circles,
            3,
            readings,
        ));
    }
    one_panel(
        "complete-temperature-profile".into(),
        "Complete thermal cycle",
        campaign_time_axis(plan),
        Axis::linear("sensor temperature [°C]"),
        series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_curve_is_its_polynomial_over_the_data_range() {
        // 2 + 3 T − 0.5 T², ascending coefficients as the thermal fits give them.
        let curve = polynomial_curve(&[2.0, 3.0, -0.5], (-10.0, 30.0));
        assert_eq!(curve.first().map(|p| p.0), Some(-10.0));
        assert_eq!(curve.last().map(|p| p.0), Some(30.0));
        for (t, value) in curve {
            assert!(
                (value - (2.0 + 3.0 * t - 0.5 * t * t)).abs() < 1e-9,
                "at {t} °C"
            );
        }
    }
}
