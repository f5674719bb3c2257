//! Where measurements come from. Analyses read through [`DataSource`] and never learn whether
//! the samples came from files under a data root or from the digital twin.

use super::measurement::{ReadError, SensorColumns};
use crate::engine::Samples;

/// Why a measurement could not be delivered.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The campaign's file name cannot be mapped onto a path inside the data root.
    #[error(
        "file name `{name}` would leave the data root ({reason}); name files relative to the root, \
         as the report does (`14-01-10\\17-37-32.CCR`)"
    )]
    OutsideRoot {
        /// The name as written in the campaign.
        name: String,
        /// What makes it leave the root.
        reason: &'static str,
    },
    /// The file exists but breaks the measurement format, or cannot be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The source has no such measurement.
    #[error("{0}")]
    Unavailable(String),
    /// A file or folder below the data root is a symbolic link, which could lead anywhere.
    #[error(
        "{path} is a symbolic link; fluxcamp reads only the files and folders inside the data \
         root, so copy the file there instead of linking it"
    )]
    Link {
        /// The link.
        path: String,
    },
}

/// Where a run's measurements came from, as its results and calibration files record it: a
/// calibration must never be mistaken for one made from recorded data when it was simulated.
#[derive(
    Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Provenance {
    /// Simulated by the digital twin.
    Twin {
        /// The twin truth's name.
        name: String,
        /// The seed of its random streams.
        seed: u64,
    },
    /// Read from recorded measurement files.
    Recorded {
        /// The data root, as given.
        data_root: String,
    },
    /// Read from a data root whose files the digital twin wrote, as their headers say
    /// (`# recorder: fluxcamp digital twin`, `# twin:`, `# seed:`): simulated, although read
    /// from files.
    SimulatedFiles {
        /// The data root, as given.
        data_root: String,
        /// Each twin and seed the files name, once, in order.
        twins: Vec<TwinSeed>,
        /// How many of the files read the twin wrote.
        simulated_files: usize,
        /// How many of the files read have no twin's header: recorded, beside simulated ones.
        recorded_files: usize,
    },
}

/// A twin and the seed of its random streams, as a file it wrote names them.
#[derive(
    Debug,
    Clone,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct TwinSeed {
    /// The twin truth's name.
    pub name: String,
    /// The seed.
    pub seed: u64,
}

impl Provenance {
    /// Whether any of the data were simulated: a calibration from them calibrates no
    /// instrument.
    pub fn is_simulated(&self) -> bool {
        !matches!(self, Provenance::Recorded { .. })
    }

    /// What simulated the data, in words for banners and headers (`digital twin "T", seed
    /// 2014`), or `None` for recorded data.
    pub fn simulated_by(&self) -> Option<String> {
        match self {
            Provenance::Recorded { .. } => None,
            Provenance::Twin { name, seed } => {
                Some(format!("digital twin \"{name}\", seed {seed}"))
            }
            Provenance::SimulatedFiles {
                data_root,
                twins,
                simulated_files,
                recorded_files,
            } => {
                let twins: Vec<String> = twins
                    .iter()
                    .map(|t| format!("digital twin \"{}\", seed {}", t.name, t.seed))
                    .collect();
                let recorded = if *recorded_files > 0 {
                    format!(" beside {recorded_files} recorded")
                } else {
                    String::new()
                };
                Some(format!(
                    "{} ({simulated_files} files in data root {data_root} written by it{recorded})",
                    twins.join(" and ")
                ))
            }
        }
    }
}

/// A source of measurements, by the file name the campaign uses.
pub trait DataSource: Sync {
    /// A short description for reports and logs ("data root data/mascot_2014").
    fn describe(&self) -> String;

    /// Where the measurements come from.
    fn provenance(&self) -> Provenance;

    /// The samples of the measurement the campaign calls `name` (`14-01-10\17-37-32.CCR`).
    fn load(&self, name: &str) -> Result<Samples, SourceError>;

    /// [`Self::load`], with the sha256 (hex) of the file read where there is one, so results
    /// can say exactly which data they came from.
    fn load_with_fingerprint(&self, name: &str) -> Result<(Samples, Option<String>), SourceError> {
        self.load(name).map(|s| (s, None))
    }

    /// [`Self::load_with_fingerprint`] of one sensor of an instrument with several, or at a
    /// conversion of its own: what a step declares it reads. A source that holds one sensor
    /// at one conversion refuses any other reading rather than give the wrong sensor's data.
    fn load_reading(
        &self,
        name: &str,
        reading: &Reading,
    ) -> Result<(Samples, Option<String>), SourceError> {
        if reading.is_plain() {
            return self.load_with_fingerprint(name);
        }
        Err(SourceError::Unavailable(format!(
            "{} holds one sensor at the campaign's conversion; it cannot give {}",
            self.describe(),
            reading.describe()
        )))
    }
}

/// What a step reads of a measurement: which sensor's columns, and at what conversion, where
/// the instrument declares more than the format's one sensor at one conversion.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Reading {
    /// The sensor, by its place among the instrument's sensors and its name; `None` for an
    /// instrument that declares none.
    pub sensor: Option<(usize, String)>,
    /// The field range, where the instrument declares ranges.
    pub range: Option<String>,
    /// Its columns in the file, where they are not `raw_x`, `raw_y`, `raw_z`, `t_sensor`.
    pub columns: Option<SensorColumns>,
    /// Engineering nT per count of each raw axis, where the step's sensor or range declares a
    /// conversion of its own (otherwise the instrument's).
    pub conversion_nt_per_count: Option<[f64; 3]>,
    /// The nominal rate of the mode the file was recorded in \[Hz\], where the step names a
    /// mode; a source that simulates records at it.
    pub mode_rate_hz: Option<f64>,
    /// A housekeeping column (`t_elec`) read in place of the sensor's temperature, for a
    /// thermal fit against that channel.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub housekeeping: Option<String>,
}

impl Reading {
    /// Whether this is the format's one sensor at the instrument's conversion: the first or
    /// only sensor, in the format's own columns.
    pub fn is_plain(&self) -> bool {
        self.sensor.as_ref().is_none_or(|(index, _)| *index == 0)
            && self.range.is_none()
            && self.mode_rate_hz.is_none()
            && self.columns.is_none()
            && self.conversion_nt_per_count.is_none()
            && self.housekeeping.is_none()
    }

    /// The columns read: the sensor's, with the housekeeping column as the temperature
    /// where one is asked for; `None` for the format's own.
    pub fn columns_read(&self) -> Option<SensorColumns> {
        match &self.housekeeping {
            None => self.columns.clone(),
            Some(column) => Some(SensorColumns {
                temperature: column.clone(),
                ..self.columns.clone().unwrap_or_default()
            }),
        }
    }

    /// The same reading with the temperature taken from housekeeping `column`.
    pub fn in_housekeeping(&self, column: &str) -> Reading {
        Reading {
            housekeeping: Some(column.to_owned()),
            ..self.clone()
        }
    }

    /// What is read, in words: "sensor `inboard` (columns raw_ib_x, …) at 0.25, 0.25, 0.25
    /// nT/count".
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some((_, name)) = &self.sensor {
            parts.push(format!("sensor `{name}`"));
        }
        if let Some(range) = &self.range {
            parts.push(format!("range `{range}`"));
        }
        if let Some(c) = &self.columns {
            parts.push(format!(
                "columns {}, {}, {}, {}",
                c.raw[0], c.raw[1], c.raw[2], c.temperature
            ));
        }
        if let Some(c) = &self.conversion_nt_per_count {
            parts.push(format!("at {}, {}, {} nT/count", c[0], c[1], c[2]));
        }
        if let Some(column) = &self.housekeeping {
            parts.push(format!("its temperature from column {column}"));
        }
        parts.join(", ")
    }
}
