//! Analysis steps: their settings, texts, parameter files and reported values.

use super::cursor::{Cursor, each_setting, name_of, set_once, split_statements, word_of};
use super::position::{bad_axis, coil_axis};
use super::{keywords, reported};
use crate::diagnostic::Diagnostic;
use crate::engine::frame::SensorAxis;
use crate::engine::limits::MAX_TREND_ORDER;
use crate::syntax::campaign::*;
use crate::syntax::span::{Span, Spanned};
use crate::syntax::tree::{AtomKind, Block};
use crate::syntax::units::Dimension;

pub(super) fn lower_linear_settings(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
    with_file: bool,
) -> LinearSettings {
    let mut s = LinearSettings {
        span: block.span,
        ..LinearSettings::default()
    };
    let keys: &[&str] = if with_file {
        keywords::LINEAR
    } else {
        &keywords::LINEAR[3..]
    };
    each_setting(
        block,
        diags,
        keys,
        "in a linear analysis",
        |c, key, kspan| match key {
            "file" => {
                let v = c.expect_path(key);
                set_once(&mut s.file, v, key, kspan, c.diags)
            }
            "files" => {
                let Some((items, list_span)) = c.expect_items(key) else {
                    return;
                };
                if !s.files.is_empty() {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::duplicate_setting",
                            "`files` is set twice",
                        )
                        .label(kspan, "set again here")
                        .label(s.files[0].span, "first set here")
                        .help("list every run in one `files [...]`"),
                    );
                    return;
                }
                if items.is_empty() {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::syntax::expected_value",
                            "`files` needs at least one file name",
                        )
                        .label(list_span, "an empty list")
                        .help("list the runs of the calibration, like `files ['x.CCR', 'y.CCR', 'z.CCR']`"),
                    );
                    return;
                }
                for a in items {
                    match &a.kind {
                        AtomKind::Path(t) => s.files.push(Spanned::new(t.clone(), a.span)),
                        _ => c.diags.push(
                            Diagnostic::error(
                                "camp::syntax::unexpected_value",
                                format!("expected a file name in single quotes, found {}", a.kind.describe()),
                            )
                            .label(a.span, "not a file name")
                            .help("list the runs' files in single quotes, like `files ['x.CCR', 'y.CCR', 'z.CCR']`"),
                        ),
                    }
                }
            }
            "position" => {
                let v = c.expect_name(key, "a position");
                set_once(&mut s.position, v, key, kspan, c.diags)
            }
            "offset_trend" => {
                if c.expect_literal(key, "order").is_none() {
                    return;
                }
                let v = c.expect_integer(key, "offset_trend order 2");
                if let Some(o) = &v
                    && !(0..=MAX_TREND_ORDER as i64).contains(&o.value)
                {
                    c.diags.push(
                        Diagnostic::error(
                            "camp::value::out_of_range",
                            format!("an offset trend has order 0 to {MAX_TREND_ORDER}"),
                        )
                        .label(o.span, "out of range")
                        .help("the report fits a trend of order 2"),
                    );
                    return;
                }
                set_once(&mut s.trend_order, v, key, kspan, c.diags)
            }
            "settle" => {
                let v = c.expect_quantity(key, Dimension::Time);
                set_once(&mut s.settle, v, key, kspan, c.diags)
            }
            "field_source" => {
                let v = c.expect_name(key, "a field source");
                set_once(&mut s.field_source, v, key, kspan, c.diags)
            }
            "coil_correction" => {
                let v = c.expect_on_off(key);
                set_once(&mut s.coil_correction, v, key, kspan, c.diags)
            }
            "earthfield" => {
                const MODES: &[&str] = &["dynamic", "fixed", "off"];
                let mode = |w: &str| match w {
                    "dynamic" => Earthfield::Dynamic,
                    "fixed" => Earthfield::Fixed,
                    _ => Earthfield::Off,
                };
                if c.peek()
                    .and_then(word_of)
                    .is_some_and(|w| MODES.contains(&w))
                {
                    let Some(m) = c.expect_choice(key, MODES) else {
                        return;
                    };
                    for slot in s.earthfield.iter_mut() {
                        set_once(
                            slot,
                            Some(Spanned::new(mode(m.value), m.span)),
                            key,
                            kspan,
                            c.diags,
                        );
                    }
                    return;
                }
                let mut any = false;
                while let Some(a) = c.peek() {
                    let idx = match word_of(a) {
                        Some("x" | "X") => 0,
                        Some("y" | "Y") => 1,
                        Some("z" | "Z") => 2,
                        _ => break,
                    };
                    c.pos += 1;
                    let Some(m) = c.expect_choice(key, MODES) else {
                        return;
                    };
                    any = true;
                    let name = ["x", "y", "z"][idx];
                    set_once(
                        &mut s.earthfield[idx],
                        Some(Spanned::new(mode(m.value), m.span)),
                        &format!("earthfield {name}"),
                        a.span,
                        c.diags,
                    );
                }
                if !any {
                    c.missing(
                        key,
                        "`dynamic`, `fixed` or `off`, for all axes or per axis",
                        "earthfield x dynamic y dynamic z fixed",
                    );
                }
            }
            _ => {}
        },
    );
    if let (Some(file), Some(first)) = (&s.file, s.files.first()) {
        diags.push(
            Diagnostic::error(
                "camp::syntax::duplicate_setting",
                "`file` and `files` both name the step's measurements",
            )
            .label(file.span, "one file here")
            .label(first.span, "a list of runs here")
            .help("write one file as `file '…'`, several runs of one calibration as `files ['…', '…']`"),
        );
        s.files.clear();
    }
    s
}

pub(super) fn lower_step(cur: &mut Cursor<'_, '_>, keyword: &str, span: Span) -> Option<Step> {
    let thermal_kind = if keyword == "thermal" {
        let k = cur.expect_choice("thermal", &["linear", "offset", "frequency"])?;
        Some(Spanned::new(
            match k.value {
                "linear" => ThermalKind::Linear,
                "offset" => ThermalKind::Offset,
                _ => ThermalKind::Frequency,
            },
            k.span,
        ))
    } else {
        None
    };
    let name = cur.expect_name(keyword, "a step name")?;
    let section = cur.optional_text();
    let block = cur.expect_block(keyword)?;
    let (parameter_file, rest) = split_parameter_file(block, cur.diags);
    let (text, rest) = split_text(&rest, cur.diags);
    let (reported_blocks, rest) = reported::split_reported(&rest, cur.diags);
    // A thermal fit takes its sensor and range from its inputs: it names none itself.
    let (part, rest) = if keyword == "thermal" {
        (InstrumentPart::default(), rest)
    } else {
        split_instrument_part(&rest, cur.diags)
    };
    let block = &rest;
    let kind = match keyword {
        "linear" => StepKind::Linear(lower_linear_settings(block, cur.diags, true)),
        "offset" => {
            let mut s = OffsetSettings::default();
            each_setting(
                block,
                cur.diags,
                keywords::OFFSET,
                "in an offset analysis",
                |c, key, kspan| match key {
                    "file" => {
                        let v = c.expect_path(key);
                        set_once(&mut s.file, v, key, kspan, c.diags)
                    }
                    "settle" => {
                        let v = c.expect_quantity(key, Dimension::Time);
                        set_once(&mut s.settle, v, key, kspan, c.diags)
                    }
                    _ => {
                        let mut any = false;
                        while let Some(a) = c.peek() {
                            let axis = match word_of(a) {
                                Some("x" | "X") => SensorAxis::X,
                                Some("y" | "Y") => SensorAxis::Y,
                                Some("z" | "Z") => SensorAxis::Z,
                                _ => break,
                            };
                            c.pos += 1;
                            match c.peek().map(|p| (&p.kind, p.span)) {
                                Some((AtomKind::Pair(n, t), pspan)) => {
                                    c.pos += 1;
                                    any = true;
                                    if let Some(prev) =
                                        s.pairs.iter().find(|p| p.axis.value == axis)
                                    {
                                        c.diags.push(
                                            Diagnostic::error(
                                                "camp::syntax::duplicate_setting",
                                                format!("the pair for {axis} is given twice"),
                                            )
                                            .label(a.span, "given again here")
                                            .label(prev.axis.span, "first given here")
                                            .help("give one normal/turned pair per axis"),
                                        );
                                        continue;
                                    }
                                    s.pairs.push(PairDecl {
                                        axis: Spanned::new(axis, a.span),
                                        normal: Spanned::new(n.0.clone(), n.1),
                                        turned: Spanned::new(t.0.clone(), t.1),
                                        span: a.span.to(pspan),
                                    });
                                }
                                _ => {
                                    c.missing(
                                        key,
                                        "a normal/turned pair of positions",
                                        "pairs x 1/2 y 1/2 z 3/4",
                                    );
                                    return;
                                }
                            }
                        }
                        if !any {
                            c.missing(
                                key,
                                "an axis and a pair of positions",
                                "pairs x 1/2 y 1/2 z 3/4",
                            );
                        }
                    }
                },
            );
            StepKind::Offset(s)
        }
        "frequency" => {
            let mut s = FrequencySettings::default();
            each_setting(
                block,
                cur.diags,
                keywords::FREQUENCY,
                "in a frequency analysis",
                |c, key, kspan| match key {
                    "file" => {
                        let v = c.expect_path(key);
                        set_once(&mut s.file, v, key, kspan, c.diags)
                    }
                    "elevation" => {
                        let v = c.expect_quantity(key, Dimension::Angle);
                        set_once(&mut s.elevation, v, key, kspan, c.diags)
                    }
                    "settle" => {
                        let v = c.expect_quantity(key, Dimension::Time);
                        set_once(&mut s.settle, v, key, kspan, c.diags)
                    }
                    "rate_mean" => {
                        use crate::engine::frequency::RateMean;
                        let v = c.expect_choice(key, &["weighted", "unweighted"]).map(|m| {
                            let rule = if m.value == "weighted" {
                                RateMean::Weighted
                            } else {
                                RateMean::Unweighted
                            };
                            Spanned::new(rule, m.span)
                        });
                        set_once(&mut s.rate_mean, v, key, kspan, c.diags)
                    }
                    "normalise" => {
                        let v = lower_normalise(c, key, kspan);
                        set_once(&mut s.normalise, v, key, kspan, c.diags)
                    }
                    "snr" => {
                        let v = c.expect_ratio(key, "snr 20");
                        if let Some(r) = &v
                            && !(1.0..=1e6).contains(&r.value)
                        {
                            c.diags.push(
                                Diagnostic::error(
                                    "camp::value::out_of_range",
                                    "an amplitude threshold lies between 1 and 10⁶",
                                )
                                .label(r.span, "not an amplitude over its scatter")
                                .help("the analysis fits a segment's frequency where its amplitude is at least this many times its scatter; 20 unless said"),
                            );
                            return;
                        }
                        set_once(&mut s.snr, v, key, kspan, c.diags)
                    }
                    "azimuth" => {
                        let v = c.expect_quantity(key, Dimension::Angle);
                        set_once(&mut s.azimuth, v, key, kspan, c.diags)
                    }
                    "field" => {
                        let Some(n) = c.expect_name(key, "a coil axis") else {
                            return;
                        };
                        match coil_axis(&n.value) {
                            Some(ax) => set_once(
                                &mut s.field,
                                Some(Spanned::new(ax, n.span)),
                                key,
                                kspan,
                                c.diags,
                            ),
                            None => bad_axis(c.diags, &n.value, n.span, false),
                        }
                    }
                    "attenuator" => {
                        let v = c.expect_on_off(key);
                        set_once(&mut s.attenuator, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_choice(key, &["crossing", "fit"]).map(|m| {
                            Spanned::new(
                                if m.value == "fit" {
                                    CornerMethod::Fit
                                } else {
                                    CornerMethod::Crossing
                                },
                                m.span,
                            )
                        });
                        set_once(&mut s.corner, v, key, kspan, c.diags)
                    }
                },
            );
            StepKind::Frequency(s)
        }
        _ => {
            let kind = thermal_kind?;
            let mut s = ThermalSettings {
                kind,
                inputs: Vec::new(),
                inputs_span: None,
                order: None,
                sensor_channel: None,
                coil_channel: None,
                temperature_channel: None,
            };
            each_setting(
                block,
                cur.diags,
                keywords::THERMAL,
                "in a thermal fit",
                |c, key, kspan| match key {
                    "inputs" => {
                        let Some((items, ispan)) = c.expect_items(key) else {
                            return;
                        };
                        s.inputs_span = Some(ispan);
                        for a in items {
                            match name_of(a) {
                            Some(n) => s.inputs.push(Spanned::new(n, a.span)),
                            None => c.diags.push(
                                Diagnostic::error("camp::syntax::unexpected_value", format!("expected a step name, found {}", a.kind.describe()))
                                    .label(a.span, "not a step name")
                                    .help("list the steps whose results are fitted, like `inputs [dc_env_0110, dc_low_0113]`"),
                            ),
                        }
                        }
                    }
                    "order" => {
                        let v = c.expect_integer(key, "order 1");
                        set_once(&mut s.order, v, key, kspan, c.diags)
                    }
                    "sensor" => {
                        let v = c.expect_name(key, "a channel");
                        set_once(&mut s.sensor_channel, v, key, kspan, c.diags)
                    }
                    "temperature" => {
                        let v = c.expect_name(key, "a channel");
                        set_once(&mut s.temperature_channel, v, key, kspan, c.diags)
                    }
                    _ => {
                        let v = c.expect_name(key, "a channel");
                        set_once(&mut s.coil_channel, v, key, kspan, c.diags)
                    }
                },
            );
            StepKind::Thermal(s)
        }
    };
    let (reporting_kind, order) = match &kind {
        StepKind::Thermal(t) => (
            format!("thermal {}", t.kind.value.keyword()),
            t.order
                .as_ref()
                .map_or(1, |o| o.value.clamp(0, 64) as usize),
        ),
        other => (other.keyword().to_owned(), 0),
    };
    let reported = reported::lower_reported(&reported_blocks, &reporting_kind, order, cur.diags);
    Some(Step {
        name,
        section,
        parameter_file,
        text,
        reported,
        part,
        kind,
        span,
    })
}

/// Takes the `text "paragraph" ...` statements out of a step's block: every step may carry
/// the words of its report section, whatever its kind.
pub(super) fn split_text(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
) -> (Vec<Spanned<String>>, Block) {
    let mut paragraphs = Vec::new();
    let rest = split_statements(block, diags, "text", |c, _| {
        if let Some(first) = c.expect_text("text") {
            paragraphs.push(first);
            while let Some(more) = c.optional_text() {
                paragraphs.push(more);
            }
        }
    });
    (paragraphs, rest)
}

/// Takes the `parameter_file 'NAME'` setting, which every kind of step accepts, out of a
/// step's block; returns it and the block without it.
pub(super) fn split_parameter_file(
    block: &Block,
    diags: &mut Vec<Diagnostic>,
) -> (Option<Spanned<String>>, Block) {
    let mut found: Option<Spanned<String>> = None;
    let rest = split_statements(block, diags, "parameter_file", |c, kspan| {
        let v = c.expect_path("parameter_file");
        set_once(&mut found, v, "parameter_file", kspan, c.diags);
    });
    (found, rest)
}

/// Takes `sensor NAME`, `range NAME` and `mode NAME`, which every measurement step accepts,
/// out of its block.
fn split_instrument_part(block: &Block, diags: &mut Vec<Diagnostic>) -> (InstrumentPart, Block) {
    let mut part = InstrumentPart::default();
    let mut rest = block.clone();
    for (key, slot, what) in [
        ("sensor", &mut part.sensor, "a sensor of the instrument"),
        ("range", &mut part.range, "a field range of the instrument"),
        ("mode", &mut part.mode, "a mode of the instrument"),
    ] {
        rest = split_statements(&rest, diags, key, |c, kspan| {
            let v = c.expect_name(key, what);
            set_once(slot, v, key, kspan, c.diags);
        });
    }
    (part, rest)
}

/// `normalise lowest 3` or `normalise at 1 Hz`.
fn lower_normalise(
    c: &mut Cursor<'_, '_>,
    key: &str,
    kspan: Span,
) -> Option<Spanned<crate::engine::frequency::Normalisation>> {
    use crate::engine::frequency::Normalisation;
    let how = c.expect_choice(key, &["lowest", "at"])?;
    if how.value == "lowest" {
        let n = c.expect_integer(key, "normalise lowest 3")?;
        if n.value < 1 || n.value > 1000 {
            c.diags.push(
                Diagnostic::error(
                    "camp::value::out_of_range",
                    "a plateau of the lowest frequencies takes at least one",
                )
                .label(n.span, "not a count of frequencies")
                .help("write `normalise lowest 3`, the report's rule"),
            );
            return None;
        }
        Some(Spanned::new(
            Normalisation::Lowest(n.value as usize),
            kspan.to(n.span),
        ))
    } else {
        let f = c.expect_quantity(key, Dimension::Frequency)?;
        if f.value.value.is_nan() || f.value.value <= 0.0 {
            c.diags.push(
                Diagnostic::error(
                    "camp::value::out_of_range",
                    "a reference frequency is above 0 Hz",
                )
                .label(f.span, "not a frequency the coils play")
                .help("name one of the program's frequencies, like `normalise at 1 Hz`"),
            );
            return None;
        }
        Some(Spanned::new(
            Normalisation::At(f.value.value),
            kspan.to(f.span),
        ))
    }
}
