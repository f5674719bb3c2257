//! The numeric calibration engine: the mathematics of section 9 of the MASCOT report and
//! beyond. No I/O, no syntax; inputs are plain sample columns and matrices, outputs are
//! results or an [`EngineError`] that says why there is none.

pub mod decompose;
mod error;
pub mod facility;
pub mod frame;
pub mod frequency;
pub mod limits;
pub mod linear;
pub mod offset;
pub mod predict;
pub mod samples;
mod svd;
pub mod thermal;

pub use decompose::{Decomposition, Misalignment, compose, decompose};

pub use error::EngineError;
pub use frame::{AxisMapping, CoilAxis, MappingError, SensorAxis, SignedAxis};
pub use linear::{
    LinearCalibration, LinearOptions, LinearStream, ResidualStream, RunTrend, RunsCalibration,
    UsedSampleSpill, UsedSamples, calibrate_linear, calibrate_linear_runs,
};
pub use offset::{OffsetCalibration, OffsetMethod, OffsetOptions, OffsetPair, calibrate_offset};
pub use samples::Samples;
pub use svd::{MAX_SVD_ITERATIONS, SVD_EPSILON, bounded_svd};
pub use thermal::{
    DroppedInput, FrequencyStepSummary, LinearUncertainty, PolynomialFit, ThermalFrequency,
    ThermalLinear, ThermalOffset, fit_polynomial, propagate_linear_uncertainty, thermal_frequency,
    thermal_linear, thermal_linear_at, thermal_offset, thermal_offset_at,
};
