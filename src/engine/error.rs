//! Why an analysis could not produce a result.

use super::frame::{CoilAxis, SensorAxis};

/// An analysis that cannot give a trustworthy result says why, instead of returning a NaN or a
/// silently meaningless matrix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    /// Fewer samples than the analysis needs.
    #[error("too few samples: {got}, the {analysis} needs at least {needed}")]
    TooFewSamples {
        /// What was being computed.
        analysis: &'static str,
        /// Samples available.
        got: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Every block of constant field is shorter than the settle time.
    #[error(
        "no block of constant field lasts longer than the settle time of {settle_s} s; \
         the longest lasts {longest_s:.1} s: lower the settle time"
    )]
    NoSettledBlock {
        /// Settle time asked for.
        settle_s: f64,
        /// Longest block found.
        longest_s: f64,
    },
    /// A coil axis never carried a field, so the column of Φ that belongs to it is unknown.
    #[error("axis {axis} was never excited: Φ is undetermined (condition number {condition:.3e})")]
    AxisNotExcited {
        /// The coil axis that saw no field variation.
        axis: CoilAxis,
        /// Condition number of the scaled design matrix.
        condition: f64,
    },
    /// The applied field never varied along some direction of coil space that is not a
    /// single axis.
    #[error(
        "the applied field never varied along ({:+.3}, {:+.3}, {:+.3}) in coil coordinates: \
         Φ is undetermined (condition number {condition:.3e})",
        direction[0], direction[1], direction[2]
    )]
    DirectionNotExcited {
        /// Unit vector of the unexcited direction, coil coordinates.
        direction: [f64; 3],
        /// Ratio of the largest to the smallest rms field excursion.
        condition: f64,
    },
    /// The least-squares design is too ill-conditioned to trust.
    #[error(
        "the fit is ill-conditioned (condition number {condition:.3e}): the applied fields do not \
         separate the sensor axes from the offset trend; lower the trend order or apply more field steps"
    )]
    IllConditioned {
        /// Condition number of the scaled design matrix.
        condition: f64,
    },
    /// `Φ` (or `Φᵀ`) cannot be inverted.
    #[error("the transfer matrix is singular: {0}")]
    SingularTransfer(String),
    /// A geometric quantity has no meaning (parallel axes, singular `Q`).
    #[error("degenerate geometry: {0}")]
    Degenerate(String),
    /// An input value is NaN or infinite.
    #[error("{0} contains a value that is not a finite number")]
    NonFinite(String),
    /// Sample columns of different lengths.
    #[error("sample columns have different lengths ({0})")]
    ColumnLengths(String),
    /// An argument outside its allowed range.
    #[error("{0}")]
    InvalidArgument(String),
    /// An offset analysis needs a position column.
    #[error(
        "the samples carry no mounting position: an offset analysis needs the `position` column"
    )]
    NoPositions,
    /// A position of an offset pair has no settled samples.
    #[error(
        "position {position} has no settled samples for axis {axis}: it is never visited, or \
         every visit is shorter than the settle time of {settle_s} s"
    )]
    PositionMissing {
        /// The position id.
        position: i64,
        /// The sensor axis whose pair needs it.
        axis: SensorAxis,
        /// Settle time used.
        settle_s: f64,
    },
    /// An offset pair in which the axis does not change sign.
    #[error(
        "axis {axis} does not flip between positions {normal} ({normal_mapping}) and {turned} \
         ({turned_mapping}): a normal/turned pair must see the same coil axis with opposite signs"
    )]
    PairDoesNotFlip {
        /// The sensor axis.
        axis: SensorAxis,
        /// The normal position.
        normal: i64,
        /// Its mapping, as text.
        normal_mapping: String,
        /// The turned position.
        turned: i64,
        /// Its mapping, as text.
        turned_mapping: String,
    },
    /// The data are not at the rate the campaign declares.
    #[error(
        "the data are at {recorded_hz} Hz ({how}), but the campaign declares a sample rate of \
         {declared_hz} Hz: more than {} % apart; correct `sample_rate` in the instrument \
         block, or check that these are this instrument's files",
        max_deviation * 100.0
    )]
    SampleRateMismatch {
        /// The declared rate \[Hz\].
        declared_hz: f64,
        /// The rate of the data \[Hz\], rounded for the message.
        recorded_hz: f64,
        /// How the data's rate was found.
        how: &'static str,
        /// The largest relative difference accepted.
        max_deviation: f64,
    },
    /// A thermal fit has fewer usable inputs than its polynomial has coefficients.
    #[error(
        "a thermal polynomial of order {order} needs at least {needed} inputs, only {got} \
         succeeded{}: add steps at other temperatures or lower the order",
        dropped_text(.dropped)
    )]
    TooFewThermalInputs {
        /// Usable inputs.
        got: usize,
        /// Inputs needed: order + 1.
        needed: usize,
        /// The polynomial order asked for.
        order: usize,
        /// The inputs left out, each as `id (reason)`.
        dropped: Vec<String>,
    },
    /// The temperatures of a thermal fit do not determine its polynomial.
    #[error(
        "the thermal fit of order {order} is singular: the inputs have {distinct} distinct \
         temperatures (condition number {condition:.3e}), and a polynomial of order {order} needs \
         {} well separated ones: measure at more temperatures or lower the order",
        order + 1
    )]
    SingularThermalDesign {
        /// Distinct temperatures among the inputs.
        distinct: usize,
        /// The polynomial order asked for.
        order: usize,
        /// Condition number of the scaled design (infinite where it is exactly singular).
        condition: f64,
    },
}

fn dropped_text(dropped: &[String]) -> String {
    if dropped.is_empty() {
        String::new()
    } else {
        format!(" ({} dropped: {})", dropped.len(), dropped.join(", "))
    }
}
