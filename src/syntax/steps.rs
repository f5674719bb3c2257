//! The analysis steps of the typed syntax tree: their kinds and settings as written, each with
//! its span. Part of the tree of [`super::campaign`].

use super::span::{Span, Spanned};
use super::units::Quantity;
use crate::engine::frame::{CoilAxis, SensorAxis};

/// Earth-field compensation of one coil axis during a linear measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Earthfield {
    /// Dynamically compensated.
    Dynamic,
    /// Compensated with a fixed field.
    Fixed,
    /// Not compensated.
    Off,
}

impl Earthfield {
    /// The report's word for it (`DYNAMIC`, `FIXED`, `OFF`).
    pub fn word(&self) -> &'static str {
        match self {
            Earthfield::Dynamic => "DYNAMIC",
            Earthfield::Fixed => "FIXED",
            Earthfield::Off => "OFF",
        }
    }
}

/// The settings of a linear analysis, shared by `linear` steps and `defaults linear`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinearSettings {
    /// The measurement file.
    pub file: Option<Spanned<String>>,
    /// `files ['a.CCR', 'b.CCR', 'c.CCR']`: the runs of one calibration in one position (three
    /// single-axis runs, say), in place of `file`; one `Φ`, each run its own offset trend.
    pub files: Vec<Spanned<String>>,
    /// The position the sensor was in.
    pub position: Option<Spanned<String>>,
    /// Order of the offset trend polynomial fitted and subtracted.
    pub trend_order: Option<Spanned<i64>>,
    /// Time discarded at the start of each step.
    pub settle: Option<Spanned<Quantity>>,
    /// Nominal field source.
    pub field_source: Option<Spanned<String>>,
    /// Automatic coil correction.
    pub coil_correction: Option<Spanned<bool>>,
    /// Earth-field compensation per coil axis X, Y, Z.
    pub earthfield: [Option<Spanned<Earthfield>>; 3],
    /// The block.
    pub span: Span,
}

impl LinearSettings {
    /// These settings with every unset one taken from `defaults`.
    pub fn merged(&self, defaults: Option<&LinearSettings>) -> LinearSettings {
        let Some(d) = defaults else {
            return self.clone();
        };
        let mut earthfield = self.earthfield.clone();
        for (mine, theirs) in earthfield.iter_mut().zip(d.earthfield.iter()) {
            if mine.is_none() {
                mine.clone_from(theirs);
            }
        }
        LinearSettings {
            file: self.file.clone().or_else(|| d.file.clone()),
            files: self.files.clone(),
            position: self.position.clone().or_else(|| d.position.clone()),
            trend_order: self.trend_order.clone().or_else(|| d.trend_order.clone()),
            settle: self.settle.clone().or_else(|| d.settle.clone()),
            field_source: self.field_source.clone().or_else(|| d.field_source.clone()),
            coil_correction: self
                .coil_correction
                .clone()
                .or_else(|| d.coil_correction.clone()),
            earthfield,
            span: self.span,
        }
    }
}

/// `x 1/2`: the normal and turned positions for one sensor axis of an offset analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct PairDecl {
    /// The sensor axis.
    pub axis: Spanned<SensorAxis>,
    /// The normal (0°) position.
    pub normal: Spanned<String>,
    /// The turned (180°) position.
    pub turned: Spanned<String>,
    /// The whole pair.
    pub span: Span,
}

/// Settings of an offset analysis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OffsetSettings {
    /// The measurement file.
    pub file: Option<Spanned<String>>,
    /// Normal/turned pairs per axis.
    pub pairs: Vec<PairDecl>,
    /// Time dropped after every turn, while the sensor comes to rest (default 10 s).
    pub settle: Option<Spanned<Quantity>>,
}

/// How the −3 dB corner frequency is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CornerMethod {
    /// Interpolate where the normalised amplitude crosses −3 dB.
    Crossing,
    /// Fit a low-pass model to the whole response.
    Fit,
}

/// Settings of a frequency analysis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrequencySettings {
    /// The measurement file.
    pub file: Option<Spanned<String>>,
    /// Elevation of the thermal box.
    pub elevation: Option<Spanned<Quantity>>,
    /// Azimuth of the thermal box.
    pub azimuth: Option<Spanned<Quantity>>,
    /// Coil axis the field is applied on.
    pub field: Option<Spanned<CoilAxis>>,
    /// Whether the attenuator is in.
    pub attenuator: Option<Spanned<bool>>,
    /// Corner-frequency method.
    pub corner: Option<Spanned<CornerMethod>>,
    /// Time dropped at the start of every frequency, while the switched field settles
    /// (default 2 s).
    pub settle: Option<Spanned<Quantity>>,
    /// `rate_mean weighted|unweighted`: how the axes' sampling frequencies combine (default
    /// weighted by inverse variance).
    pub rate_mean: Option<Spanned<crate::engine::frequency::RateMean>>,
    /// `normalise lowest 3` or `normalise at 1 Hz`: the plateau the response is normalised to
    /// (default its 3 lowest frequencies).
    pub normalise: Option<Spanned<crate::engine::frequency::Normalisation>>,
    /// `snr 20`: the smallest amplitude over its scatter a segment's frequency is fitted at
    /// (default 20).
    pub snr: Option<Spanned<f64>>,
}

/// What a thermal fit models against temperature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThermalKind {
    /// Sensitivity, misalignment and offset+residual from linear steps.
    Linear,
    /// Sensor offset from offset steps.
    Offset,
    /// Corner frequency from frequency steps.
    Frequency,
}

impl ThermalKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            ThermalKind::Linear => "linear",
            ThermalKind::Offset => "offset",
            ThermalKind::Frequency => "frequency",
        }
    }
}

/// Settings of a thermal fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalSettings {
    /// What is fitted.
    pub kind: Spanned<ThermalKind>,
    /// The steps whose results are fitted.
    pub inputs: Vec<Spanned<String>>,
    /// The whole `inputs` setting.
    pub inputs_span: Option<Span>,
    /// Polynomial order.
    pub order: Option<Spanned<i64>>,
    /// Sensor temperature channel.
    pub sensor_channel: Option<Spanned<String>>,
    /// Coil-system temperature channel.
    pub coil_channel: Option<Spanned<String>>,
    /// The channel the fit is against where it is not the sensor's own temperature: a
    /// housekeeping channel read from a column of the files (the electronics temperature).
    pub temperature_channel: Option<Spanned<String>>,
}

/// The kinds of analysis step.
#[derive(Debug, Clone, PartialEq)]
pub enum StepKind {
    /// `linear NAME "section" { ... }`.
    Linear(LinearSettings),
    /// `offset NAME "section" { ... }`.
    Offset(OffsetSettings),
    /// `frequency NAME "section" { ... }`.
    Frequency(FrequencySettings),
    /// `thermal KIND NAME "section" { ... }`.
    Thermal(ThermalSettings),
}

impl StepKind {
    /// The keyword of the step.
    pub fn keyword(&self) -> &'static str {
        match self {
            StepKind::Linear(_) => "linear",
            StepKind::Offset(_) => "offset",
            StepKind::Frequency(_) => "frequency",
            StepKind::Thermal(_) => "thermal",
        }
    }

    /// The measurement file the step analyses, the first of a linear step's `files` (thermal
    /// steps have none).
    pub fn file(&self) -> Option<&Spanned<String>> {
        match self {
            StepKind::Linear(s) => s.file.as_ref().or(s.files.first()),
            StepKind::Offset(s) => s.file.as_ref(),
            StepKind::Frequency(s) => s.file.as_ref(),
            StepKind::Thermal(_) => None,
        }
    }

    /// Every measurement file the step analyses, in the order written: one, or a linear
    /// step's `files`.
    pub fn files(&self) -> Vec<&Spanned<String>> {
        match self {
            StepKind::Linear(s) if !s.files.is_empty() => s.files.iter().collect(),
            _ => self.file().into_iter().collect(),
        }
    }
}

/// A named analysis step; results and reports refer to it by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The name.
    pub name: Spanned<String>,
    /// The report section it reproduces (`"2.2.1 Calibration on 3 Linear Axes"`).
    pub section: Option<Spanned<String>>,
    /// The facility's parameter file whose numbers the step reproduces
    /// (`'PARAMETER_LIN__14-01-10_17-37-32.CPF'`), for reports that cite it.
    pub parameter_file: Option<Spanned<String>>,
    /// `text "paragraph" ...`: what the report says in the step's section besides its
    /// numbers, one paragraph per string.
    pub text: Vec<Spanned<String>>,
    /// `reported { … }`: the values the report section printed, which a run compares with
    /// what it reproduces.
    pub reported: Vec<super::reported::Reported>,
    /// `sensor outboard; range R2; mode burst`: which part of the instrument a measurement
    /// step calibrates and in which mode it was recorded.
    pub part: InstrumentPart,
    /// What it does.
    pub kind: StepKind,
    /// The whole declaration.
    pub span: Span,
}

/// The sensor, field range and mode a measurement step names, each where it names one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InstrumentPart {
    /// `sensor NAME`.
    pub sensor: Option<Spanned<String>>,
    /// `range NAME`.
    pub range: Option<Spanned<String>>,
    /// `mode NAME`.
    pub mode: Option<Spanned<String>>,
}
