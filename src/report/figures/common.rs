//! What every figure builder shares: the axes' names, time in hours from a recording's
//! start, one panel per field component, and the temperature channels' names.

use crate::engine::Samples;
use crate::plan::Plan;
use crate::report::figure::{Axis, ENVELOPE_BUCKETS, Figure, Panel, Series, Style, envelope};

pub(super) const AXES: [&str; 3] = ["x", "y", "z"];

pub(super) const SECONDS_PER_HOUR: f64 = 3600.0;

pub(super) fn time_axis() -> Axis {
    Axis::linear("time since the file's start [s]")
}

/// One series per component, each the envelope of `value(i)[axis]` over the samples' time.
pub(super) fn components_over_time(
    samples: &Samples,
    prefix: &str,
    value: impl Fn(usize) -> [f64; 3],
) -> Vec<Series> {
    (0..3)
        .map(|axis| {
            let points: Vec<(f64, f64)> = (0..samples.len())
                .map(|i| (samples.t_s[i], value(i)[axis]))
                .collect();
            Series::new(
                format!("{prefix}{}", AXES[axis].to_uppercase()),
                Style::Line,
                axis,
                envelope(&points, ENVELOPE_BUCKETS),
            )
        })
        .collect()
}

pub(super) fn one_panel(
    name: String,
    caption: &str,
    x: Axis,
    y: Axis,
    series: Vec<Series>,
) -> Figure {
    Figure {
        name,
        caption: caption.into(),
        panels: vec![Panel::new(x, y, series)],
    }
}

/// The campaign's names of the temperature channels, for axis labels and legends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelNames {
    /// The sensor channel (`T59`), or "sensor" where the campaign declares none.
    pub sensor: String,
    /// The coil-system channel (`T29`), or "coil" where the campaign declares none.
    pub coil: String,
}

impl ChannelNames {
    /// The channel names `plan`'s instrument declares.
    pub fn of(plan: &Plan) -> Self {
        ChannelNames {
            sensor: plan
                .instrument
                .sensor_channel
                .clone()
                .unwrap_or_else(|| "sensor".into()),
            coil: plan
                .instrument
                .coil_channel
                .clone()
                .unwrap_or_else(|| "coil".into()),
        }
    }
}
