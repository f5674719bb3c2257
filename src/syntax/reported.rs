//! The values a facility report printed for a step, as a campaign transcribes them in the
//! step's `reported { … }` block, and which quantities a step of each kind may report.
//!
//! Each line names one quantity by its key in `results.json` (`sigma`, `model_error_nt.std`,
//! `misalignment_deg`), then gives its printed values in the report's precision: a printed
//! value is known to half its last digit, which the comparison with the reproduced value
//! takes as part of its tolerance. A line may end in an explanation of why the value is not
//! reproduced: a claim with a bound (`within 0.02 enT "why"`, `within 5 % "why"`) that the
//! comparison checks, so that an explanation covers a difference of the size it names and no
//! other.

use super::span::{Span, Spanned};
use super::units::Dimension;

/// One printed number, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Printed {
    /// The value, in the unit of its quantity (the unit its `results.json` key names).
    pub value: f64,
    /// One unit of its last digit, in the same unit.
    pub resolution: f64,
    /// Written as degrees, arcminutes and arcseconds (`+89°41′1″`).
    pub dms: bool,
    /// Where.
    pub span: Span,
    /// As written in the campaign (`+0.999545`, `+89°41′1″`), once
    /// [`Campaign::attach_reported_text`](super::Campaign::attach_reported_text) has read it.
    pub text: String,
}

/// One line of a `reported` block: the printed values of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Reported {
    /// The quantity's key in the step's `results.json` entry.
    pub quantity: Spanned<String>,
    /// For an amplitude row, the applied frequency it belongs to (Hz), as printed.
    pub at_hz: Option<Printed>,
    /// The values, row by row for a matrix or a set of polynomials.
    pub values: Vec<Printed>,
    /// Why the value is not reproduced and by how much it may differ, where the campaign knows.
    pub explanation: Option<Explanation>,
    /// The whole line.
    pub span: Span,
}

/// How far a reproduced value may lie from its printed value and still be explained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// At most this far, in the quantity's unit (`within 0.02 enT`, `within 5 arcsec`).
    Absolute(f64),
    /// At most this fraction of the printed value's magnitude (`within 5 %`, `within 20 ppm`).
    Relative(f64),
}

impl Bound {
    /// The largest difference this bound explains for a value printed as `printed`.
    pub fn limit(&self, printed: f64) -> f64 {
        match *self {
            Bound::Absolute(b) => b,
            Bound::Relative(r) => r * printed.abs(),
        }
    }
}

/// A campaign's explanation of a difference: why, and how large it may be.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// Why the value differs.
    pub text: Spanned<String>,
    /// How far it may differ, as written after `within`.
    pub bound: Spanned<Bound>,
}

/// How many values a quantity has and how they are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// One value.
    Scalar,
    /// One value per sensor axis (or per axis pair, `xy xz yz`).
    Axes,
    /// A 3×3 matrix, written as three `[a, b, c]` rows.
    Matrix,
    /// One polynomial per axis, ascending coefficients, written as three `[c0, c1, …]` rows of
    /// the fit's order + 1 each.
    Polynomials,
    /// `amplitudes F Hz ax ay az`: the amplitudes at one applied frequency.
    Amplitude,
}

/// A quantity a step may report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reportable {
    /// The step kind: `linear`, `offset`, `frequency`, `thermal linear`, `thermal offset`,
    /// `thermal frequency`.
    pub kind: &'static str,
    /// Its key in `results.json`, which is also its keyword in the block.
    pub name: &'static str,
    /// How many values it has.
    pub shape: Shape,
    /// What it measures; `None` for a ratio or a coefficient.
    pub dimension: Option<Dimension>,
}

const fn q(
    kind: &'static str,
    name: &'static str,
    shape: Shape,
    dimension: Option<Dimension>,
) -> Reportable {
    Reportable {
        kind,
        name,
        shape,
        dimension,
    }
}

use Dimension::{Angle, Field, Frequency, Temperature, Time};
use Shape::{Amplitude, Axes, Matrix, Polynomials, Scalar};

/// Every quantity a step may report, by step kind, in the order a report prints them.
pub const REPORTABLE: &[Reportable] = &[
    q("linear", "r_nom", Matrix, None),
    q("linear", "rho", Matrix, None),
    q("linear", "rotation_angles_deg", Axes, Some(Angle)),
    q("linear", "rho_det", Scalar, None),
    q("linear", "field_duration_s", Scalar, Some(Time)),
    q(
        "linear",
        "mean_sensor_temperature_c",
        Scalar,
        Some(Temperature),
    ),
    q("linear", "offset_trend_order", Scalar, None),
    q("linear", "b_or_mean_nt", Axes, Some(Field)),
    q("linear", "raw_std_ent.min", Axes, Some(Field)),
    q("linear", "raw_std_ent.mean", Axes, Some(Field)),
    q("linear", "raw_std_ent.max", Axes, Some(Field)),
    q("linear", "phi", Matrix, None),
    q("linear", "phi_reduced", Matrix, None),
    q("linear", "sigma", Axes, None),
    q("linear", "omega", Matrix, None),
    q("linear", "misalignment_deg", Axes, Some(Angle)),
    q("linear", "model_error_nt.std", Axes, Some(Field)),
    q("linear", "model_error_nt.max", Axes, Some(Field)),
    q("linear", "model_error_nt.min", Axes, Some(Field)),
    q(
        "offset",
        "mean_sensor_temperature_c",
        Scalar,
        Some(Temperature),
    ),
    q("offset", "offset_ent", Axes, Some(Field)),
    q("offset", "offset_std_ent", Axes, Some(Field)),
    q("offset", "residual_ent", Axes, Some(Field)),
    q(
        "frequency",
        "mean_sensor_temperature_c",
        Scalar,
        Some(Temperature),
    ),
    q("frequency", "fs_hz", Axes, Some(Frequency)),
    q("frequency", "fs_std_hz", Axes, Some(Frequency)),
    q("frequency", "fs_mean_hz", Scalar, Some(Frequency)),
    q("frequency", "fs_mean_std_hz", Scalar, Some(Frequency)),
    q("frequency", "f3db_hz", Axes, Some(Frequency)),
    q("frequency", "amplitudes", Amplitude, Some(Field)),
    q("thermal linear", "initial_rho", Matrix, None),
    q(
        "thermal linear",
        "initial_rotation_angles_deg",
        Axes,
        Some(Angle),
    ),
    q("thermal linear", "initial_rho_det", Scalar, None),
    q("thermal linear", "sigma", Polynomials, None),
    q("thermal linear", "misalignment_deg", Polynomials, None),
    q("thermal linear", "b_or_ent", Polynomials, None),
    q("thermal offset", "b_off_ent", Polynomials, None),
    q("thermal frequency", "f3db_hz", Polynomials, None),
    q(
        "thermal frequency",
        "sample_rate_mean_hz",
        Scalar,
        Some(Frequency),
    ),
    q(
        "thermal frequency",
        "sample_rate_std_hz",
        Scalar,
        Some(Frequency),
    ),
];

/// The quantities a step of `kind` (as [`Reportable::kind`] spells it) may report.
pub fn reportable(kind: &str) -> impl Iterator<Item = &'static Reportable> + '_ {
    REPORTABLE.iter().filter(move |r| r.kind == kind)
}

/// The quantity `name` of a step of `kind`, if it may report it.
pub fn find(kind: &str, name: &str) -> Option<&'static Reportable> {
    reportable(kind).find(|r| r.name == name)
}
