//! Writing a campaign's measurement files as the digital twin records them, so a campaign can
//! be rehearsed, or run later from files, without the facility.

use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::Progress;
use crate::data::measurement::cdf::write_table_cdf;
use crate::data::measurement::{MeasurementFormat, SensorOutput, measurement_table, write_table};
use crate::data::twin::{self, MeasurementSetup, TwinTruth, simulate};
use crate::data::{DataRoot, Measurement, Reading};
use crate::plan::Plan;
use crate::plan::setups::Skipped;

/// What a simulation writes: one setup per file, the rows it cannot record, and what its
/// thermal model had to ignore.
#[derive(Debug, Clone, Default)]
pub struct ToSimulate {
    /// One setup per file to write, in table order.
    pub setups: Vec<MeasurementSetup>,
    /// Rows that cannot be recorded, and why.
    pub skipped: Vec<Skipped>,
    /// Events the thermal model ignores (set-points without a time).
    pub warnings: Vec<String>,
}

/// The setups of `plan`'s recordings as `truth` plays them; with `only_analysed`, only the
/// rows an analysis step reads.
pub fn setups_to_simulate(plan: &Plan, truth: &TwinTruth, only_analysed: bool) -> ToSimulate {
    let planned = &plan.recordings;
    let analysed: BTreeSet<&str> = plan.steps.iter().flat_map(|s| s.files()).collect();
    let keep = |file: &str| !only_analysed || analysed.contains(file);
    let recordings: Vec<_> = planned
        .recordings
        .iter()
        .filter(|r| keep(&r.file))
        .cloned()
        .collect();
    ToSimulate {
        setups: twin::setups(truth, &recordings, &planned.thermal_events),
        skipped: planned
            .skipped
            .iter()
            .filter(|s| keep(&s.file))
            .cloned()
            .collect(),
        warnings: planned.warnings.clone(),
    }
}

/// What every file holds of an instrument with several sensors or ranges: the readings of the
/// steps that read it, and each sensor's mounting, so that the twin writes every sensor's
/// columns in the range its steps read.
#[derive(Debug, Clone, Default)]
pub struct Sensors {
    /// The readings of each file's steps, by file, in step order.
    pub readings: BTreeMap<String, Vec<Reading>>,
    /// Each sensor after the first: its nominal mounting on the positions' frame.
    pub mountings: BTreeMap<String, nalgebra::Matrix3<f64>>,
    /// When each file started (RFC 3339 UTC), from its data-table row, written into its
    /// metadata as `start_utc` for tools that place samples in time (CDF's Epoch).
    pub starts_utc: BTreeMap<String, String>,
}

impl Sensors {
    /// The sensors of `plan`'s steps.
    pub fn of(plan: &Plan) -> Self {
        let mut readings: BTreeMap<String, Vec<Reading>> = BTreeMap::new();
        for step in &plan.steps {
            for file in step.files() {
                let seen = readings.entry(file.to_owned()).or_default();
                if !seen.contains(&step.part.reading) {
                    seen.push(step.part.reading.clone());
                }
            }
        }
        let recordings = &plan.recordings;
        Sensors {
            readings,
            mountings: super::source::sensor_mountings(plan),
            starts_utc: recordings
                .row_start_s
                .keys()
                .filter_map(|file| Some((file.clone(), recordings.start_utc(file)?)))
                .collect(),
        }
    }
}

/// Why one file was not written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimulateError {
    /// The twin cannot simulate it.
    #[error("{0}")]
    Twin(String),
    /// It could not be written (a full or read-only disk).
    #[error("{0}")]
    Write(String),
}

/// The files of `setups` under `root` that exist already: recordings a simulation would
/// replace.
/// A recording in either format counts: writing the other beside it would leave two.
pub fn existing_files(setups: &[MeasurementSetup], root: &DataRoot) -> Vec<PathBuf> {
    setups
        .iter()
        .flat_map(|s| MeasurementFormat::ALL.map(|f| root.resolve_as(&s.file, f.extension())))
        .filter_map(Result::ok)
        .filter(|p| p.exists())
        .collect()
}

/// Simulates every setup and writes it under `root`, in parallel with one file in memory per
/// worker: the path written, or why not, per setup in order. Each file's random stream depends
/// on the seed and its name only, so the bytes do not depend on the number of threads.
pub fn simulate_files(
    truth: &TwinTruth,
    setups: &[MeasurementSetup],
    seed: u64,
    root: &DataRoot,
    progress: &dyn Progress,
) -> Vec<Result<PathBuf, SimulateError>> {
    let format = MeasurementFormat::Csv;
    simulate_sensors(
        truth,
        setups,
        &Sensors::default(),
        seed,
        (root, format),
        progress,
    )
}

/// [`simulate_files`] of an instrument with several sensors or ranges: every file with every
/// sensor its steps read, each in its steps' range and at its conversion, in `format`.
pub fn simulate_sensors(
    truth: &TwinTruth,
    setups: &[MeasurementSetup],
    sensors: &Sensors,
    seed: u64,
    (root, format): (&DataRoot, MeasurementFormat),
    progress: &dyn Progress,
) -> Vec<Result<PathBuf, SimulateError>> {
    remove_partial_files(setups, root);
    progress.started(setups.len());
    let results = setups
        .par_iter()
        .map(|setup| {
            let result = write_one(truth, setup, sensors, seed, (root, format));
            progress.step_done(&setup.file);
            result
        })
        .collect();
    progress.finished();
    results
}

/// Removes the `.csv.partial` and `.cdf.partial` files a killed simulation left in the
/// folders it writes to.
fn remove_partial_files(setups: &[MeasurementSetup], root: &DataRoot) {
    let folders: BTreeSet<PathBuf> = setups
        .iter()
        .filter_map(|s| root.resolve(&s.file).ok())
        .filter_map(|p| p.parent().map(Path::to_path_buf))
        .collect();
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.ends_with(".csv.partial") || name.ends_with(".cdf.partial") {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

/// Simulates one measurement and writes it atomically: to a temporary file beside the target,
/// then renamed, so a reader never sees half a file.
fn write_one(
    truth: &TwinTruth,
    setup: &MeasurementSetup,
    sensors: &Sensors,
    seed: u64,
    (root, format): (&DataRoot, MeasurementFormat),
) -> Result<PathBuf, SimulateError> {
    let twin = |e: String| SimulateError::Twin(format!("{}: {e}", setup.file));
    let path = root
        .resolve_as(&setup.file, format.extension())
        .map_err(|e| twin(e.to_string()))?;
    let readings = sensors
        .readings
        .get(&setup.file)
        .map_or(&[][..], Vec::as_slice);
    let is_first = |r: &&Reading| r.sensor.as_ref().is_none_or(|(index, _)| *index == 0);
    let output = |r: Option<&Reading>| SensorOutput {
        columns: r.and_then(|r| r.columns.clone()).unwrap_or_default(),
        conversion_nt_per_count: r
            .and_then(|r| r.conversion_nt_per_count)
            .unwrap_or([truth.conversion_nt_per_count(); 3]),
    };
    let part_of = |r: Option<&Reading>| {
        let sensor = r
            .and_then(|r| r.sensor.as_ref())
            .map(|(i, n)| (*i, n.as_str()));
        let part = truth
            .for_part(sensor, r.and_then(|r| r.range.as_deref()))
            .ok_or_else(|| {
                twin(format!(
                    "the twin truth has no part for {}",
                    r.map(Reading::describe).unwrap_or_default()
                ))
            })?;
        // Recorded in the mode its steps read it in.
        Ok(match readings.iter().find_map(|r| r.mode_rate_hz) {
            Some(rate_hz) => part.in_mode(rate_hz),
            None => part,
        })
    };
    // The first sensor, in the range its steps read the file in.
    let first = readings.iter().find(is_first);
    let samples = simulate(&part_of(first)?, setup, seed).map_err(|e| twin(e.to_string()))?;
    // Every other sensor a step reads from the file, once each.
    let mut others: Vec<(SensorOutput, crate::engine::Samples)> = Vec::new();
    let mut done: Vec<&str> = Vec::new();
    for reading in readings.iter().filter(|r| !is_first(r)) {
        let Some((index, name)) = &reading.sensor else {
            continue;
        };
        if done.contains(&name.as_str()) {
            continue;
        }
        done.push(name);
        let mounting = sensors
            .mountings
            .get(name)
            .ok_or_else(|| twin(format!("the mounting of sensor `{name}` is unknown")))?;
        let seen = twin::source::sensor_setup(setup, *index, name, mounting);
        let simulated =
            simulate(&part_of(Some(reading))?, &seen, seed).map_err(|e| twin(e.to_string()))?;
        others.push((output(Some(reading)), simulated));
    }
    // Each housekeeping thermistor the truth models, from the first sensor's temperature.
    let housekeeping: Vec<(String, Vec<f64>)> = truth
        .housekeeping
        .keys()
        .map(|column| {
            let values = samples
                .t_sensor_c
                .iter()
                .map(|t| truth.housekeeping_at(column, *t).unwrap_or(*t))
                .collect();
            (column.clone(), values)
        })
        .collect();
    let mut metadata = vec![
        ("recorder".into(), crate::data::twin::RECORDER.into()),
        ("twin".into(), truth.name.clone()),
        ("seed".into(), seed.to_string()),
        ("file".into(), setup.file.clone()),
    ];
    if let Some(start) = sensors.starts_utc.get(&setup.file) {
        metadata.push(("start_utc".into(), start.clone()));
    }
    let measurement = Measurement {
        metadata,
        samples,
        ignored_columns: vec![],
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .map_err(|e| SimulateError::Write(format!("cannot create {}: {e}", dir.display())))?;
    let temporary = path.with_extension(format!("{}.partial", format.extension()));
    let write = || -> std::io::Result<()> {
        let file = std::fs::File::create(&temporary)?;
        let mut buffered = std::io::BufWriter::new(file);
        let others: Vec<(SensorOutput, &crate::engine::Samples)> =
            others.iter().map(|(o, s)| (o.clone(), s)).collect();
        let table = measurement_table(&measurement, &output(first), &others, &housekeeping)?;
        match format {
            MeasurementFormat::Csv => write_table(&table, &mut buffered)?,
            MeasurementFormat::Cdf => write_table_cdf(&table, &mut buffered)?,
        }
        buffered.flush()?;
        buffered.get_ref().sync_all()?;
        drop(buffered);
        std::fs::rename(&temporary, &path)?;
        // Written over with --force in the other format: one recording per name.
        for other in MeasurementFormat::ALL.iter().filter(|f| **f != format) {
            if let Ok(stale) = root.resolve_as(&setup.file, other.extension()) {
                match std::fs::remove_file(stale) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                    _ => {}
                }
            }
        }
        Ok(())
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        SimulateError::Write(format!("cannot write {}: {e}", path.display()))
    })?;
    Ok(path)
}
