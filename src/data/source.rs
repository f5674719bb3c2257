//! Where measurements come from. Analyses read through [`DataSource`] and never learn whether
//! the samples came from files under a data root or from the digital twin.

use super::measurement::ReadError;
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
}

/// A source of measurements, by the file name the campaign uses.
pub trait DataSource: Sync {
    /// A short description for reports and logs ("data root data/mascot_2014").
    fn describe(&self) -> String;

    /// Whether the samples are simulated rather than read from files (timings call the data
    /// phase "simulate" or "read" accordingly).
    fn simulates(&self) -> bool {
        false
    }

    /// Where the measurements come from.
    fn provenance(&self) -> Provenance;

    /// The samples of the measurement the campaign calls `name` (`14-01-10\17-37-32.CCR`).
    fn load(&self, name: &str) -> Result<Samples, SourceError>;

    /// [`Self::load`], with the sha256 (hex) of the file read where there is one, so results
    /// can say exactly which data they came from.
    fn load_with_fingerprint(&self, name: &str) -> Result<(Samples, Option<String>), SourceError> {
        self.load(name).map(|s| (s, None))
    }
}
