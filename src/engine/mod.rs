//! The numeric calibration engine: the mathematics of section 9 of the MASCOT report and
//! beyond. No I/O, no syntax; inputs are plain sample columns and matrices, outputs are
//! results or an [`EngineError`] that says why there is none.

pub mod decompose;
mod error;
pub mod frame;
pub mod frequency;
pub mod limits;
pub mod linear;
pub mod offset;
pub mod predict;
pub mod samples;
pub mod thermal;

pub use decompose::{Decomposition, Misalignment, compose, decompose};

/// Sweeps an SVD may take before it is given up: nalgebra converges in a few dozen for any
/// matrix of the sizes here, and the bound stops one that does not (an SVD left unbounded
/// spins for good on a matrix of 10³⁰⁵-sized values).
pub const MAX_SVD_ITERATIONS: usize = 10_000;

/// The convergence threshold of [`bounded_svd`]: nalgebra's own for `svd`, so that a bounded
/// SVD gives the same bits as an unbounded one wherever that one converges.
pub const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

/// The SVD of `m`, or `None` where it holds a number that is not finite (nalgebra panics on a
/// NaN) or the iteration does not converge within [`MAX_SVD_ITERATIONS`].
pub fn bounded_svd(
    m: nalgebra::DMatrix<f64>,
) -> Option<nalgebra::linalg::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    m.try_svd(true, true, SVD_EPSILON, MAX_SVD_ITERATIONS)
}
pub use error::EngineError;
pub use frame::{AxisMapping, CoilAxis, MappingError, SensorAxis, SignedAxis};
pub use linear::{
    LinearCalibration, LinearOptions, LinearStream, ResidualStream, calibrate_linear,
};
pub use offset::{OffsetCalibration, OffsetOptions, OffsetPair, calibrate_offset};
pub use samples::Samples;
pub use thermal::{
    DroppedInput, FrequencyStepSummary, LinearUncertainty, PolynomialFit, ThermalFrequency,
    ThermalLinear, ThermalOffset, fit_polynomial, propagate_linear_uncertainty, thermal_frequency,
    thermal_linear, thermal_offset,
};
