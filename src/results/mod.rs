//! The results contract: what a run computed, in the shapes every output and every client
//! reads. `results.json` ([`run::Results`] and the step results of [`steps`]), the per-step
//! parameter files ([`parameters`]), the instrument's `calibration.toml` ([`instrument`]), the
//! comparison with the printed report ([`comparison`]), the comparison of two runs ([`diff`]),
//! the finiteness walk every output passes ([`finite`]) and the names and units of its
//! quantities ([`quantities`]). Rendering lives in `report`, which reads these types and adds
//! none of its own.

pub mod comparison;
pub mod diff;
pub mod finite;
pub mod instrument;
pub mod parameters;
pub mod polynomials;
pub mod quantities;
pub mod run;
pub mod schema;
pub mod spice;
pub mod steps;
pub mod thermal;

pub use run::{CampaignInfo, Failure, PartResult, Results};
pub use steps::{
    AmplitudeResult, FrequencyResult, LinearResult, LinearRun, Mat3, MeanTemperature,
    MisalignmentResult, ModelErrorResult, OffsetResult, OffsetTrend, PairResult, PositionResult,
    Stats3Result, matrix3,
};
pub use thermal::ThermalResult;
