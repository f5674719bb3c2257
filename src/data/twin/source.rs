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
}
