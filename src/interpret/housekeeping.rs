//! The housekeeping temperatures a thermal fit may be against (the electronics'): each input
//! step's file is read once more with the channel's column as its temperature, and the fit
//! takes the mean over the file, as it takes the sensor temperature's.

use crate::data::DataSource;
use crate::plan::part::{Housekeeping, StepPart};
use std::collections::BTreeMap;

/// The mean over a file of each housekeeping channel a step's fits are against \[°C\], by
/// channel, or why it could not be read.
pub(super) type Means = BTreeMap<String, Result<f64, String>>;

/// The means of `part`'s housekeeping channels over `file`.
pub(super) fn means(source: &dyn DataSource, file: &str, part: &StepPart) -> Means {
    part.housekeeping
        .iter()
        .map(|h| {
            let mean = source
                .load_reading(file, &part.reading.in_housekeeping(&h.column))
                .map_err(|e| e.to_string())
                .and_then(|(samples, _)| {
                    let n = samples.t_sensor_c.len();
                    if n == 0 {
                        return Err("the file has no samples".to_owned());
                    }
                    Ok(samples.t_sensor_c.iter().sum::<f64>() / n as f64)
                });
            (h.channel.clone(), mean)
        })
        .collect()
}

/// The successful means alone, as results carry them.
pub(super) fn read(means: &Means) -> BTreeMap<String, f64> {
    means
        .iter()
        .filter_map(|(channel, m)| m.as_ref().ok().map(|m| (channel.clone(), *m)))
        .collect()
}

/// Each input's temperature in a fit's channel, by id, or why it has none.
pub(super) type Temperatures = BTreeMap<String, Result<f64, String>>;

/// Each input's temperature in channel `against`, by id, where it was read; an input whose
/// channel could not be read is one the fit drops, with the reason.
pub(super) fn temperatures(
    inputs: &[String],
    against: &Housekeeping,
    means: &BTreeMap<&str, &Means>,
) -> Temperatures {
    inputs
        .iter()
        .map(|id| {
            let mean = match means.get(id.as_str()).and_then(|m| m.get(&against.channel)) {
                Some(Ok(t)) => Ok(*t),
                Some(Err(why)) => Err(format!(
                    "its {} (column {}) could not be read: {why}",
                    against.channel, against.column
                )),
                None => Err(format!("it has no reading of {}", against.channel)),
            };
            (id.clone(), mean)
        })
        .collect()
}
