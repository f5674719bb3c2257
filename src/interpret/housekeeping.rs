//! The housekeeping temperatures a thermal fit may be against (the electronics'): each input
//! step's file is read once more with the channel's column as its temperature, and the fit
//! takes the mean over the file, as it takes the sensor temperature's.

use crate::data::DataSource;
use crate::plan::part::{Housekeeping, StepPart};
use std::collections::BTreeMap;

/// The mean over a file of each housekeeping channel a step's fits are against \[°C\], by
/// channel, or why it could not be read.
pub(super) type Means = BTreeMap<String, Result<f64, String>>;

/// The means of `part`'s housekeeping channels over `files`, every sample of every file
/// alike (a calibration over several runs takes its temperature so).
pub(super) fn means(source: &dyn DataSource, files: &[&str], part: &StepPart) -> Means {
    part.housekeeping
        .iter()
        .map(|h| {
            let reading = part.reading.in_housekeeping(&h.column);
            let mut sum = 0.0;
            let mut n = 0usize;
            let mut failed = None;
            for file in files {
                match source.load_reading(file, &reading) {
                    Ok((samples, _)) => {
                        sum += samples.t_sensor_c.iter().sum::<f64>();
                        n += samples.t_sensor_c.len();
                    }
                    Err(e) => {
                        failed = Some(e.to_string());
                        break;
                    }
                }
            }
            let mean = match failed {
                Some(why) => Err(why),
                None if n == 0 => Err("the file has no samples".to_owned()),
                None => Ok(sum / n as f64),
            };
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
