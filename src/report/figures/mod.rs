//! The report's figures, built from a step's samples and fit (while the samples are in
//! memory) or from the results of the steps a thermal fit used: applied fields, measured data,
//! model residuals over time and against each field axis, coil and sensor temperatures, the
//! frequency response, each thermal fit with its data, and the complete temperature profile.
//!
//! Names are `<step id>-<what>`; captions follow the report's ("Applied Fields").

mod common;
mod steps;
mod thermal;
pub use common::ChannelNames;
pub use steps::{frequency_figures, linear_figures, linear_runs_figures, offset_figures};
pub use thermal::{TemperatureTrace, complete_temperature_profile, thermal_figures};
