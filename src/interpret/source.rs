//! Which data a run reads: the campaign's own source (a data root or a twin truth, relative to
//! the campaign file) or one given instead, opened as a [`DataSource`].

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::data::twin::{self, TwinSource, TwinTruth};
use crate::data::{DataRoot, DataSource};
use crate::plan::{InstrumentPlan, Plan};

/// What the caller asks for instead of the campaign's own source, if anything.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceChoice {
    /// Read measurement files under this data root.
    pub data: Option<PathBuf>,
    /// Simulate with this twin truth.
    pub twin: Option<PathBuf>,
    /// Seed of the twin's random streams.
    pub seed: u64,
}

/// Why no data source could be opened.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SourceProblem {
    /// Neither the campaign nor the caller names a source.
    #[error("the campaign names no data source; give a data root or a twin truth")]
    NoSource,
    /// The twin truth cannot be read or is not a twin.
    #[error("twin {path}: {reason}")]
    Twin {
        /// The resolved path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The twin records at another rate or conversion than the campaign declares.
    #[error("twin {path}: {reason}")]
    TwinContradicts {
        /// The resolved path.
        path: PathBuf,
        /// What disagrees.
        reason: String,
    },
    /// The data root is not a folder.
    #[error("the data root {0} is not a folder; give the folder that holds the measurement files")]
    DataRootNotAFolder(PathBuf),
}

/// A data source opened for a run, and the folder it reads, if it reads one.
pub struct OpenedSource {
    /// The source.
    pub source: Box<dyn DataSource>,
    /// The data root read, so outputs can be kept out of it.
    pub data_root: Option<PathBuf>,
    /// The twin truth the source simulates from, where it is a twin.
    pub twin: Option<TwinTruth>,
}

/// Opens the data source of `plan` (lowered from a campaign whose file is in `base`), or the
/// one `choice` asks for instead: a data root given wins, then a twin given, then the
/// campaign's data root, then the campaign's twin.
pub fn open_source(
    plan: &Plan,
    base: &Path,
    choice: &SourceChoice,
) -> Result<OpenedSource, SourceProblem> {
    let declared: BTreeSet<i64> = plan
        .report
        .positions
        .iter()
        .filter_map(|p| p.name.parse().ok())
        .collect();
    let data_root = |dir: PathBuf| -> Result<OpenedSource, SourceProblem> {
        if !dir.is_dir() {
            return Err(SourceProblem::DataRootNotAFolder(dir));
        }
        let root = DataRoot::new(&dir)
            .with_declared_positions(declared.clone())
            .with_conversion(plan.instrument.conversion_nt_per_count);
        Ok(OpenedSource {
            source: Box::new(root),
            data_root: Some(dir),
            twin: None,
        })
    };
    if let Some(dir) = &choice.data {
        return data_root(dir.clone());
    }
    let twin = match (&choice.twin, &plan.data, &plan.twin) {
        (Some(path), _, _) => path.clone(),
        (None, Some(dir), _) => return data_root(base.join(dir)),
        (None, None, Some(named)) => base.join(named),
        (None, None, None) => return Err(SourceProblem::NoSource),
    };
    let truth = read_twin(&twin)?;
    if let Some(reason) = twin_contradiction(&truth, &plan.instrument) {
        return Err(SourceProblem::TwinContradicts { path: twin, reason });
    }
    let setups = twin::setups(
        &truth,
        &plan.recordings.recordings,
        &plan.recordings.thermal_events,
    );
    Ok(OpenedSource {
        source: Box::new(
            TwinSource::new(truth.clone(), choice.seed, setups)
                .with_sensors(sensor_mountings(plan)),
        ),
        data_root: None,
        twin: Some(truth),
    })
}

/// Reads and checks the twin truth at `path`.
pub fn read_twin(path: &Path) -> Result<TwinTruth, SourceProblem> {
    std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|t| TwinTruth::from_toml(&t).map_err(|e| e.to_string()))
        .map_err(|reason| SourceProblem::Twin {
            path: path.to_path_buf(),
            reason,
        })
}

/// What a twin truth says that the campaign's instrument contradicts, if anything.
pub fn twin_contradiction(truth: &TwinTruth, instrument: &InstrumentPlan) -> Option<String> {
    let declared_conversion = instrument
        .conversion_declared
        .then_some(instrument.conversion_nt_per_count);
    let found = truth.disagreements(instrument.sample_rate_hz, declared_conversion);
    (!found.is_empty()).then(|| {
        found
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("; ")
    })
}

/// The mounting of every sensor after the first, by name, as the plan's measurement steps give
/// them (a thermal fit's part names its sensor but reads no file).
pub fn sensor_mountings(plan: &Plan) -> std::collections::BTreeMap<String, nalgebra::Matrix3<f64>> {
    plan.steps
        .iter()
        .filter(|s| s.file().is_some())
        .filter_map(|s| {
            let (index, name) = s.part.reading.sensor.as_ref()?;
            (*index > 0).then(|| (name.clone(), s.part.mounting))
        })
        .collect()
}
