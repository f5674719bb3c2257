//! Each run a prediction designs: its recording as the plan holds it and its temperature as
//! the twin plays it.
use crate::data::twin::{self, TwinTruth};
use crate::plan::Plan;

/// The mean sensor temperature of the run of `file` as the twin plays it \[°C\], for the
/// sensor `truth` is of (a sensor after the first at its own offset).
pub(super) fn run_temperature_c(
    truth: &TwinTruth,
    setups: &[twin::MeasurementSetup],
    file: &str,
) -> Option<f64> {
    truth
        .measurement(file)
        .and_then(|m| m.mean_sensor_temperature_c)
        .or_else(|| {
            setups.iter().find(|s| s.file == file).map(|s| {
                0.5 * (s.sensor_temperature_c.0 + s.sensor_temperature_c.1)
                    + truth.temperature_offset_c
            })
        })
}

/// The recording of `file`, or why the plan has none.
pub(super) fn recording<'a>(plan: &'a Plan, file: &str) -> Result<&'a twin::Recording, String> {
    plan.recordings
        .recordings
        .iter()
        .find(|r| r.file == file)
        .ok_or_else(|| format!("no data table row plays a program for '{file}'"))
}
