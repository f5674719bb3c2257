//! The twin as a data source: measurements simulated on demand from their setups.

use super::{MeasurementSetup, TwinTruth, simulate};
use crate::engine::Samples;
use std::collections::BTreeMap;

/// The twin as a [`DataSource`](crate::data::DataSource): measurements are simulated on
/// demand from their setups, one at a time, so memory does not grow with the number of files.
#[derive(Debug, Clone)]
pub struct TwinSource {
    truth: TwinTruth,
    seed: u64,
    setups: BTreeMap<String, MeasurementSetup>,
}

impl TwinSource {
    /// A twin with `truth` that knows how each of `setups` was recorded.
    pub fn new(
        truth: TwinTruth,
        seed: u64,
        setups: impl IntoIterator<Item = MeasurementSetup>,
    ) -> Self {
        TwinSource {
            truth,
            seed,
            setups: setups.into_iter().map(|s| (s.file.clone(), s)).collect(),
        }
    }

    /// The truth simulated.
    pub fn truth(&self) -> &TwinTruth {
        &self.truth
    }
}

impl crate::data::DataSource for TwinSource {
    fn describe(&self) -> String {
        format!("digital twin \"{}\", seed {}", self.truth.name, self.seed)
    }

    fn simulates(&self) -> bool {
        true
    }

    fn provenance(&self) -> crate::data::source::Provenance {
        crate::data::source::Provenance::Twin {
            name: self.truth.name.clone(),
            seed: self.seed,
        }
    }

    fn load(&self, name: &str) -> Result<Samples, crate::data::SourceError> {
        let setup = self.setups.get(name).ok_or_else(|| {
            crate::data::SourceError::Unavailable(format!(
                "the twin has no setup for `{name}`: it is in no data table of the campaign"
            ))
        })?;
        simulate(&self.truth, setup, self.seed)
            .map_err(|e| crate::data::SourceError::Unavailable(e.to_string()))
    }

    /// The twin simulates one sensor, the instrument's first, recorded at its own conversion:
    /// a step of another sensor, or at another conversion, fails rather than read the first
    /// sensor's numbers as its own.
    fn load_reading(
        &self,
        name: &str,
        reading: &crate::data::Reading,
    ) -> Result<(Samples, Option<String>), crate::data::SourceError> {
        let refuse = |why: String| {
            Err(crate::data::SourceError::Unavailable(format!(
                "the twin truth \"{}\" {why}",
                self.truth.name
            )))
        };
        if let Some((index, sensor)) = &reading.sensor
            && *index > 0
        {
            return refuse(format!(
                "simulates the instrument's first sensor only; sensor `{sensor}` is not in it"
            ));
        }
        let recorded = self.truth.conversion_nt_per_count();
        if let Some(c) = reading.conversion_nt_per_count
            && c.iter().any(|c| (c - recorded).abs() > 1e-12 * recorded)
        {
            return refuse(format!(
                "records at {recorded} nT/count, the step reads {}, {}, {} nT/count",
                c[0], c[1], c[2]
            ));
        }
        self.load(name).map(|s| (s, None))
    }
}
