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
    /// Each sensor after the first by name: its nominal mounting on the positions' frame.
    mountings: BTreeMap<String, nalgebra::Matrix3<f64>>,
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
            mountings: BTreeMap::new(),
        }
    }

    /// The same twin, simulating the instrument's other sensors too, each mounted on the
    /// positions' frame as `mountings` says (by sensor name).
    pub fn with_sensors(mut self, mountings: BTreeMap<String, nalgebra::Matrix3<f64>>) -> Self {
        self.mountings = mountings;
        self
    }

    /// The setup of `file` as sensor `sensor` (its place and name) sees it: turned by its
    /// mounting, with a random stream of its own; the first sensor's is the file's own.
    pub fn setup_of(
        &self,
        file: &str,
        sensor: Option<(usize, &str)>,
    ) -> Result<MeasurementSetup, crate::data::SourceError> {
        let setup = self.setups.get(file).ok_or_else(|| {
            crate::data::SourceError::Unavailable(format!(
                "the twin has no setup for `{file}`: it is in no data table of the campaign"
            ))
        })?;
        let Some((index, name)) = sensor.filter(|(index, _)| *index > 0) else {
            return Ok(setup.clone());
        };
        let mounting = self.mountings.get(name).ok_or_else(|| {
            crate::data::SourceError::Unavailable(format!(
                "the twin does not know how sensor `{name}` is mounted"
            ))
        })?;
        Ok(sensor_setup(setup, index, name, mounting))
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

    /// Each sensor and range with its own truth (`parts`), the other sensors turned by their
    /// mountings; a part the truth does not describe fails rather than give the first
    /// sensor's numbers as its own.
    fn load_reading(
        &self,
        name: &str,
        reading: &crate::data::Reading,
    ) -> Result<(Samples, Option<String>), crate::data::SourceError> {
        let sensor = reading.sensor.as_ref().map(|(i, n)| (*i, n.as_str()));
        let truth = self
            .truth
            .for_part(sensor, reading.range.as_deref())
            .ok_or_else(|| {
                crate::data::SourceError::Unavailable(format!(
                    "the twin truth \"{}\" has no part for {}: give it `[parts.\"…\"]`",
                    self.truth.name,
                    reading.describe()
                ))
            })?;
        let truth = match reading.mode_rate_hz {
            Some(rate_hz) => truth.in_mode(rate_hz),
            None => truth,
        };
        let setup = self.setup_of(name, sensor)?;
        let mut samples = simulate(&truth, &setup, self.seed)
            .map_err(|e| crate::data::SourceError::Unavailable(e.to_string()))?;
        // A housekeeping column read as the temperature: the same run, in that thermistor.
        if let Some(column) = &reading.housekeeping {
            if !self.truth.housekeeping.contains_key(column) {
                return Err(crate::data::SourceError::Unavailable(format!(
                    "the twin truth \"{}\" models no housekeeping column `{column}`: give it `[housekeeping.{column}]`",
                    self.truth.name
                )));
            }
            for t in &mut samples.t_sensor_c {
                *t = self.truth.housekeeping_at(column, *t).unwrap_or(*t);
            }
        }
        Ok((samples, None))
    }
}

/// `setup` as the instrument's sensor `index` (`name`, after the first) sees it: every
/// orientation turned by its `mounting` on the positions' frame, and a random stream of its
/// own (its noise and run scatter); the facility's draw and the coil's drift are the seed's,
/// the same for every sensor.
pub fn sensor_setup(
    setup: &MeasurementSetup,
    index: usize,
    name: &str,
    mounting: &nalgebra::Matrix3<f64>,
) -> MeasurementSetup {
    let mut seen = setup.clone();
    seen.orientation.coil_to_sensor = mounting * seen.orientation.coil_to_sensor;
    for orientation in seen.positions.values_mut() {
        orientation.coil_to_sensor = mounting * orientation.coil_to_sensor;
    }
    seen.file = format!("{} (sensor {index} `{name}`)", setup.file);
    seen
}
