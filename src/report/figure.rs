//! Figures of the report: a small description of what is drawn (panels of series on labelled
//! axes), the thinning that keeps an SVG small without changing what the eye sees, and the
//! SVG rendering with plotters.
//!
//! A figure is data first: the builders in [`super::figures`] fill it from the samples and
//! results, [`render_svg`] draws it. The same figure always gives the same bytes.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

/// Width of every figure \[px\].
pub const WIDTH_PX: u32 = 860;
/// Height of one panel \[px\]; a figure is as tall as its panels.
pub const PANEL_HEIGHT_PX: u32 = 300;
/// Buckets of an envelope over the plot's width: two points each, about one per pixel.
pub const ENVELOPE_BUCKETS: usize = 700;
/// Cells per axis of the grid that thins scatter plots: one point per occupied cell.
pub const SCATTER_CELLS: usize = 400;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Points joined by straight lines.
    Line,
    /// Points joined by a heavier line, for short pieces on a long axis.
    Thick,
    /// Horizontal then vertical steps, each value held until the next point.
    Steps,
    /// Unjoined dots.
    Points,
    /// Unjoined hollow circles, for points singled out (excluded, assumed).
    Circles,
}

/// One labelled series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry.
    pub label: String,
    /// How it is drawn.
    pub style: Style,
    /// Index into the report's palette: 0, 1, 2 are the x, y, z components.
    pub colour: usize,
    /// The points; non-finite ones are left out when drawing.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series of `style` in `colour`.
    pub fn new(
        label: impl Into<String>,
        style: Style,
        colour: usize,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Series {
            label: label.into(),
            style,
            colour,
            points,
        }
    }
}

/// One axis: its label (with the unit) and whether it is logarithmic.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label with the unit in brackets, e.g. `time \[s\]`.
    pub label: String,
    /// Logarithmic scale (only positive values are drawn).
    pub log: bool,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            log: false,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            log: true,
        }
    }
}

/// Where a panel's legend sits, so that it hides no data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// The corner whose legend box covers the fewest data, or, where every corner holds some,
    /// the top right corner above the data, with the vertical axis extended to make room.
    #[default]
    Auto,
    /// Top right corner.
    UpperRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom left corner.
    LowerLeft,
    /// Bottom right corner.
    LowerRight,
}

/// One plot area with its axes and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// What is drawn, in order (later series on top).
    pub series: Vec<Series>,
    /// Where the legend goes.
    pub legend: Legend,
}

impl Panel {
    /// A panel whose legend is placed off its data ([`Legend::Auto`]).
    pub fn new(x: Axis, y: Axis, series: Vec<Series>) -> Self {
        Panel {
            x,
            y,
            series,
            legend: Legend::default(),
        }
    }

    /// The same panel with its legend at `legend`.
    pub fn legend_at(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }
}

/// A tick label: the value rounded to ten significant digits and written in its shortest
/// form, so that 0.30000000000000004 reads 0.3 and 10000.0 reads 10000.
pub fn tick_label(value: f64) -> String {
    let rounded: f64 = format!("{value:.9e}").parse().unwrap_or(value);
    if rounded == 0.0 {
        return "0".into();
    }
    format!("{rounded}")
}

/// A figure: one or more panels stacked vertically under one caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem under `figures/`, unique within a report.
    pub name: String,
    /// The caption, as the report titles its figures ("Applied Fields").
    pub caption: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// The report's palette: x, y, z in red, green, blue, then further colours.
const PALETTE: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(0, 0, 0),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// The min/max envelope of a series in `buckets` equal slices of x: each slice contributes
/// its lowest and highest point in x order, so spikes survive and a line drawn through the
/// result looks like one drawn through every sample. Series shorter than two points per
/// bucket are returned as they are.
pub fn envelope(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if buckets == 0 || finite.len() <= 2 * buckets {
        return finite;
    }
    let (x0, x1) = (finite[0].0, finite[finite.len() - 1].0);
    let width = (x1 - x0) / buckets as f64;
    if width.is_nan() || width <= 0.0 {
        return finite;
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut start = 0;
    while start < finite.len() {
        let bucket = (((finite[start].0 - x0) / width) as usize).min(buckets - 1);
        let mut end = start + 1;
        while end < finite.len()
            && (((finite[end].0 - x0) / width) as usize).min(buckets - 1) == bucket
        {
            end += 1;
        }
        let slice = &finite[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in slice.iter().enumerate() {
            if p.1 < slice[lo].1 {
                lo = k;
            }
            if p.1 > slice[hi].1 {
                hi = k;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(slice[a]);
        if b != a {
            out.push(slice[b]);
        }
        start = end;
    }
    out.shrink_to_fit();
    out
}

/// Thins a scatter plot to one point per cell of a `cells` × `cells` grid over its range,
/// keeping the first point of each cell in the input order: at plot resolution the picture
/// is the same, and the SVG holds thousands of points instead of hundreds of thousands.
pub fn thin_scatter(points: &[(f64, f64)], cells: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let Some(((x0, x1), (y0, y1))) = extent(&finite, false, false) else {
        return finite;
    };
    // One bit a cell: the padded extent keeps every point inside the grid, and a bitmap
    // costs a fraction of a hash set per point.
    let cell = |v: f64, lo: f64, hi: f64| {
        ((((v - lo) / (hi - lo)) * cells as f64) as usize).min(cells.saturating_sub(1))
    };
    let mut seen = vec![false; cells * cells];
    let kept: Vec<(f64, f64)> = finite
        .iter()
        .copied()
        .filter(|&(x, y)| {
            let k = cell(x, x0, x1) * cells + cell(y, y0, y1);
            !std::mem::replace(&mut seen[k], true)
        })
        .collect();
    // A new vector of the kept points' size: filtering in place would keep the capacity of
    // every input point.
    kept
}

/// The drawn range of the points (positive ones only on a log axis), padded so nothing sits
/// on the frame; `None` when nothing can be drawn.
fn extent(points: &[(f64, f64)], x_log: bool, y_log: bool) -> Option<((f64, f64), (f64, f64))> {
    let usable = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in points {
        if usable(x, x_log) && usable(y, y_log) {
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    }
    if xs.0 > xs.1 {
        return None;
    }
    Some((pad(xs, x_log), pad(ys, y_log)))
}

/// Most decades a log axis spans, and the largest magnitude a linear axis shows: plotters
/// walks its tick marks one by one, so a range of 10⁻³²⁴ to 10³⁰⁸ would take it for ever.
const MAX_DECADES: f64 = 30.0;
const MAX_LINEAR_MAGNITUDE: f64 = 1e100;

fn pad((lo, hi): (f64, f64), log: bool) -> (f64, f64) {
    if log {
        let h = hi.log10().clamp(-300.0, 300.0);
        let l = lo.log10().clamp(h - MAX_DECADES, h);
        let margin = ((h - l) * 0.05).max(0.05);
        return (10f64.powf(l - margin), 10f64.powf(h + margin));
    }
    let (lo, hi) = (
        lo.clamp(-MAX_LINEAR_MAGNITUDE, MAX_LINEAR_MAGNITUDE),
        hi.clamp(-MAX_LINEAR_MAGNITUDE, MAX_LINEAR_MAGNITUDE),
    );
    let span = hi - lo;
    let margin = if span > 0.0 {
        span * 0.05
    } else {
        (lo.abs() * 1e-3).max(1e-9)
    };
    (lo - margin, hi + margin)
}

/// Renders `figure` as a standalone SVG document.
pub fn render_svg(figure: &Figure) -> Result<String, String> {
    let panels = figure.panels.len().max(1) as u32;
    let height = PANEL_HEIGHT_PX * panels + 30;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH_PX, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(&figure.caption, ("sans-serif", 18))
            .map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels as usize, 1));
        for (panel, area) in figure.panels.iter().zip(&areas) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, panel: &Panel) -> Result<(), String> {
    let all: Vec<(f64, f64)> = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    let ((x0, x1), (y0, mut y1)) =
        extent(&all, panel.x.log, panel.y.log).unwrap_or(((0.0, 1.0), (0.0, 1.0)));
    let (legend, headroom) = place_legend(panel, (x0, x1), (y0, y1));
    if let Some(fraction) = headroom {
        // The data end `fraction` of the height below the top: the legend sits above them.
        y1 = if panel.y.log {
            10f64.powf(y0.log10() + (y1.log10() - y0.log10()) / (1.0 - fraction))
        } else {
            y0 + (y1 - y0) / (1.0 - fraction)
        };
    }
    let placed = Panel {
        legend,
        ..panel.clone()
    };
    let panel = &placed;
    match (panel.x.log, panel.y.log) {
        (false, false) => draw_on(area, panel, x0..x1, y0..y1),
        (true, false) => draw_on(area, panel, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw_on(area, panel, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw_on(area, panel, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

/// The size of a panel's plotting area \[px\], less its label areas and margins.
const PLOT_WIDTH_PX: f64 = (WIDTH_PX - 72 - 16) as f64;
const PLOT_HEIGHT_PX: f64 = (PANEL_HEIGHT_PX - 40 - 16) as f64;

/// Where the legend of `panel` goes over the drawn ranges, and the fraction of the height
/// to free above the data for it, where no corner is free.
fn place_legend(panel: &Panel, xs: (f64, f64), ys: (f64, f64)) -> (Legend, Option<f64>) {
    let labels: Vec<&str> = panel
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    if labels.is_empty() || panel.legend != Legend::Auto {
        return (panel.legend, None);
    }
    // The box plotters draws (a sample and the text per entry, with its margins), and a
    // clearance of 12 px beside and 8 px below it, so that no line touches it.
    let widest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let width = (60.0 + 7.0 * widest) / PLOT_WIDTH_PX;
    let height = (24.0 + 17.0 * labels.len() as f64) / PLOT_HEIGHT_PX;
    let unit = |v: f64, (lo, hi): (f64, f64), log: bool| {
        if log {
            (v.max(f64::MIN_POSITIVE).log10() - lo.log10()) / (hi.log10() - lo.log10())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    // Every point, and along lines the way between them, in the unit square.
    let mut at: Vec<(f64, f64)> = Vec::new();
    for series in &panel.series {
        let points: Vec<(f64, f64)> = series
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| (unit(x, xs, panel.x.log), unit(y, ys, panel.y.log)))
            .collect();
        let joined = !matches!(series.style, Style::Points | Style::Circles);
        for (k, &p) in points.iter().enumerate() {
            if joined && k > 0 {
                let q = points[k - 1];
                for i in 1..8 {
                    let f = f64::from(i) / 8.0;
                    at.push((q.0 + f * (p.0 - q.0), q.1 + f * (p.1 - q.1)));
                }
            }
            at.push(p);
        }
    }
    let corners = [
        (Legend::UpperRight, (1.0 - width, 1.0), (1.0 - height, 1.0)),
        (Legend::UpperLeft, (0.0, width), (1.0 - height, 1.0)),
        (Legend::LowerRight, (1.0 - width, 1.0), (0.0, height)),
        (Legend::LowerLeft, (0.0, width), (0.0, height)),
    ];
    let covered = |(u0, u1): (f64, f64), (v0, v1): (f64, f64)| {
        at.iter()
            .filter(|(u, v)| (u0..=u1).contains(u) && (v0..=v1).contains(v))
            .count()
    };
    match corners.iter().find(|(_, u, v)| covered(*u, *v) == 0) {
        Some((legend, ..)) => (*legend, None),
        None => (Legend::UpperRight, Some(height.min(0.5))),
    }
}

fn draw_on<X, Y>(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    panel: &Panel,
    x_range: X,
    y_range: Y,
) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let error = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(72)
        .build_cartesian_2d(x_range, y_range)
        .map_err(error)?;
    chart
        .configure_mesh()
        .x_desc(panel.x.label.as_str())
        .y_desc(panel.y.label.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 12))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(error)?;
    let usable = |&(x, y): &(f64, f64)| {
        x.is_finite() && y.is_finite() && (!panel.x.log || x > 0.0) && (!panel.y.log || y > 0.0)
    };
    let mut labelled = false;
    for series in &panel.series {
        let c = colour(series.colour);
        let points: Vec<(f64, f64)> = series.points.iter().copied().filter(usable).collect();
        let drawn = match series.style {
            Style::Line => chart.draw_series(LineSeries::new(points, c.stroke_width(1))),
            Style::Thick => chart.draw_series(LineSeries::new(points, c.stroke_width(3))),
            Style::Steps => {
                let mut stepped = Vec::with_capacity(2 * points.len());
                for (k, p) in points.iter().enumerate() {
                    if k > 0 {
                        stepped.push((p.0, points[k - 1].1));
                    }
                    stepped.push(*p);
                }
                chart.draw_series(LineSeries::new(stepped, c.stroke_width(2)))
            }
            Style::Points => chart.draw_series(
                points
                    .into_iter()
                    .map(move |p| Circle::new(p, 2, c.filled())),
            ),
            Style::Circles => chart.draw_series(
                points
                    .into_iter()
                    .map(move |p| Circle::new(p, 4, c.stroke_width(1))),
            ),
        }
        .map_err(error)?;
        if !series.label.is_empty() {
            labelled = true;
            let drawn = drawn.label(series.label.as_str());
            match series.style {
                Style::Points => {
                    drawn.legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
                }
                Style::Circles => {
                    drawn.legend(move |(x, y)| Circle::new((x + 8, y), 4, c.stroke_width(1)));
                }
                _ => {
                    drawn.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                    });
                }
            }
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(match panel.legend {
                Legend::Auto | Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spikes(at_s: &[f64], level: f64) -> Vec<(f64, f64)> {
        let mut points = vec![(0.0, 0.0)];
        for &t in at_s {
            points.extend([(t, 0.0), (t, level), (t + 20.0, level), (t + 20.0, 0.0)]);
        }
        points.push((1820.0, 0.0));
        points
    }

    #[test]
    fn a_legend_goes_where_it_hides_no_data() {
        let axis = || Axis::linear("x");
        // Data reach the top right corner only: the legend goes top left.
        let panel = Panel::new(
            axis(),
            axis(),
            vec![
                Series::new("BX", Style::Line, 0, spikes(&[1770.0], 11000.0)),
                Series::new("BY", Style::Line, 1, spikes(&[1000.0], -11000.0)),
            ],
        );
        let ((x0, x1), ys) = extent(&panel.series[0].points, false, false).unwrap();
        let all: Vec<(f64, f64)> = panel.series.iter().flat_map(|s| s.points.clone()).collect();
        let (_, ys_all) = extent(&all, false, false).unwrap();
        let _ = ys;
        assert_eq!(
            place_legend(&panel, (x0, x1), ys_all),
            (Legend::UpperLeft, None)
        );
        // Data in every corner: top right, above the data.
        let everywhere = Panel::new(
            axis(),
            axis(),
            vec![Series::new(
                "B",
                Style::Line,
                0,
                spikes(&[0.0, 1790.0], 11000.0)
                    .into_iter()
                    .chain(spikes(&[0.0, 1790.0], -11000.0))
                    .collect(),
            )],
        );
        let (xs, ys) = extent(&everywhere.series[0].points, false, false).unwrap();
        let (legend, headroom) = place_legend(&everywhere, xs, ys);
        assert_eq!(legend, Legend::UpperRight);
        assert!(headroom.is_some_and(|h| h > 0.0 && h < 0.5));
    }

    #[test]
    fn extreme_ranges_are_drawn_in_bounded_time() {
        let started = std::time::Instant::now();
        for points in [
            vec![(4.9e-324, 1.0), (1e308, 1e308)],
            vec![(1.0, -1e308), (2.0, 1e308)],
            vec![(1e-300, 1e-300), (1e300, 1e300)],
        ] {
            for (x, y) in [
                (Axis::log("x"), Axis::log("y")),
                (Axis::linear("x"), Axis::linear("y")),
            ] {
                let figure = Figure {
                    name: "f".into(),
                    caption: "f".into(),
                    panels: vec![Panel::new(
                        x,
                        y,
                        vec![Series::new("s", Style::Points, 0, points.clone())],
                    )],
                };
                let _ = render_svg(&figure);
            }
        }
        assert!(started.elapsed() < std::time::Duration::from_secs(10));
    }

    #[test]
    fn the_envelope_keeps_every_extreme() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    i as f64 * 0.1,
                    if i == 54_321 {
                        50.0
                    } else {
                        (i as f64 * 0.01).sin()
                    },
                )
            })
            .collect();
        let thin = envelope(&points, 500);
        assert!(thin.len() <= 1000);
        assert!(thin.contains(&points[54_321]));
        let max = thin.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let min = thin.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(max, 50.0);
        assert!((min + 1.0).abs() < 1e-6);
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0), "x order kept");
    }

    #[test]
    fn a_short_series_is_left_alone() {
        let points = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0)];
        assert_eq!(envelope(&points, 10), vec![(0.0, 1.0), (2.0, 3.0)]);
    }

    #[test]
    fn scatter_thinning_keeps_one_point_per_cell() {
        let points: Vec<(f64, f64)> = (0..200_000)
            .map(|i| (f64::from(i % 45), f64::from(i % 1000) * 1e-3))
            .collect();
        let thin = thin_scatter(&points, 100);
        assert!(thin.len() <= 45 * 101, "{} points", thin.len());
        assert!(thin.len() >= 45 * 50);
    }

    #[test]
    fn a_figure_renders_to_svg_with_its_labels_and_the_same_bytes_twice() {
        let figure = Figure {
            name: "test".into(),
            caption: "Frequency Response".into(),
            panels: vec![Panel::new(
                Axis::log("frequency [Hz]"),
                Axis::log("amplitude [enT]"),
                vec![
                    Series::new(
                        "Bx",
                        Style::Line,
                        0,
                        vec![(0.1, 100.0), (1.0, 99.0), (10.0, 0.0)],
                    ),
                    Series::new("", Style::Circles, 3, vec![(5.0, 60.0)]),
                ],
            )],
        };
        let svg = render_svg(&figure).unwrap();
        assert!(svg.starts_with("<svg"));
        for text in [
            "Frequency Response",
            "frequency [Hz]",
            "amplitude [enT]",
            "Bx",
        ] {
            assert!(svg.contains(text), "{text} missing");
        }
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        assert_eq!(svg, render_svg(&figure).unwrap());
    }

    #[test]
    fn tick_labels_drop_float_noise() {
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(10000.0), "10000");
        assert_eq!(tick_label(-80.0), "-80");
        assert_eq!(tick_label(0.9995), "0.9995");
        assert_eq!(tick_label(1e-5), "0.00001");
        assert_eq!(tick_label(-0.0), "0");
    }

    #[test]
    fn an_empty_panel_still_renders() {
        let figure = Figure {
            name: "empty".into(),
            caption: "Nothing".into(),
            panels: vec![Panel::new(
                Axis::linear("t [s]"),
                Axis::linear("T [°C]"),
                vec![Series::new("T59", Style::Line, 0, vec![])],
            )],
        };
        assert!(render_svg(&figure).unwrap().contains("T [°C]"));
    }
}
