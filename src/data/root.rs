//! A data root: the measurement files of a campaign in a folder, read and fingerprinted in one
//! pass, with names that cannot leave the folder.

use super::fingerprint::HashingReader;
use super::measurement::{ReadError, ReadOptions, read_measurement_sized};
use super::source::{DataSource, Provenance, Reading, SourceError, TwinSeed};
use crate::engine::Samples;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

/// What each file read says of who wrote it: the twin and seed its header names, or `None`
/// for a file without the twin's header.
type Writers = BTreeMap<String, Option<TwinSeed>>;

/// Measurement files under one directory, named as the measurement format prescribes:
/// `<root>/<name with every '\' replaced by '/'>.csv`. It remembers which files the digital
/// twin wrote, from their headers, so that a run on them says its data were simulated.
#[derive(Debug, Clone)]
pub struct DataRoot {
    root: PathBuf,
    declared_positions: Option<BTreeSet<i64>>,
    conversion_nt_per_count: f64,
    writers: Arc<Mutex<Writers>>,
}

impl PartialEq for DataRoot {
    /// The same folder read the same way (whatever has been read from it so far).
    fn eq(&self, other: &Self) -> bool {
        self.root == other.root
            && self.declared_positions == other.declared_positions
            && self.conversion_nt_per_count == other.conversion_nt_per_count
    }
}

/// The twin and seed a file's `# key: value` header names, where it says the twin wrote it.
fn twin_writer(metadata: &[(String, String)]) -> Option<TwinSeed> {
    let value = |key: &str| {
        metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.trim())
    };
    if value("recorder") != Some(crate::data::twin::RECORDER) {
        return None;
    }
    Some(TwinSeed {
        name: value("twin").unwrap_or("unnamed").to_owned(),
        seed: value("seed").and_then(|s| s.parse().ok()).unwrap_or(0),
    })
}

impl DataRoot {
    /// A data root at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        DataRoot {
            root: root.into(),
            declared_positions: None,
            conversion_nt_per_count: 1.0,
            writers: Arc::default(),
        }
    }

    /// The same root, its raw columns read as counts of `conversion_nt_per_count`
    /// engineering nT (the campaign's declared conversion).
    pub fn with_conversion(mut self, conversion_nt_per_count: f64) -> Self {
        self.conversion_nt_per_count = conversion_nt_per_count;
        self
    }

    /// The same root, refusing files whose `position` column names a position the campaign
    /// does not declare.
    pub fn with_declared_positions(mut self, positions: BTreeSet<i64>) -> Self {
        self.declared_positions = Some(positions);
        self
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Refuses `path` (below the root) if it, or a folder between the root and it, is a
    /// symbolic link: a link inside the data root could read a file from anywhere. The root
    /// itself may be one.
    fn refuse_links(&self, path: &Path) -> Result<(), SourceError> {
        let Ok(relative) = path.strip_prefix(&self.root) else {
            return Ok(());
        };
        let mut at = self.root.clone();
        for part in relative.components() {
            at.push(part);
            if std::fs::symlink_metadata(&at).is_ok_and(|m| m.file_type().is_symlink()) {
                return Err(SourceError::Link {
                    path: at.display().to_string(),
                });
            }
        }
        Ok(())
    }

    /// The path of the CSV file the campaign calls `name`, checked to stay inside the root
    /// before anything is opened.
    pub fn resolve(&self, name: &str) -> Result<PathBuf, SourceError> {
        self.resolve_as(name, "csv")
    }

    /// The path of the file the campaign calls `name` as it is on disk: the CSV file, or the
    /// CDF file (`….CCR.cdf`) where there is no CSV; the CSV path where neither is. Both
    /// present is an error, since either could be the recording.
    pub fn measurement_path(&self, name: &str) -> Result<PathBuf, SourceError> {
        let csv = self.resolve_as(name, "csv")?;
        let cdf = self.resolve_as(name, "cdf")?;
        match (csv.exists(), cdf.exists()) {
            (true, true) => Err(SourceError::Unavailable(format!(
                "both {} and {} hold `{name}`: keep the one that is the recording",
                csv.display(),
                cdf.display()
            ))),
            (false, true) => Ok(cdf),
            _ => Ok(csv),
        }
    }

    /// The path of the file the campaign calls `name` with the file-name `extension`
    /// (`csv`, `cdf`), checked to stay inside the root before anything is opened.
    pub fn resolve_as(&self, name: &str, extension: &str) -> Result<PathBuf, SourceError> {
        let outside = |reason| SourceError::OutsideRoot {
            name: name.to_string(),
            reason,
        };
        if name.trim().is_empty() {
            return Err(outside("it is empty"));
        }
        let relative = name.replace('\\', "/");
        let bytes = relative.as_bytes();
        if bytes.len() >= 2 && bytes[1] == b':' && bytes[0].is_ascii_alphabetic() {
            return Err(outside("it starts with a drive letter"));
        }
        if relative.starts_with('/') {
            return Err(outside("it is an absolute path"));
        }
        if relative
            .split('/')
            .any(|part| part.is_empty() || part == ".")
        {
            return Err(outside("it has an empty or `.` part"));
        }
        if relative.chars().any(char::is_control) {
            return Err(outside("it holds a control character"));
        }
        let mut path = self.root.clone();
        for component in Path::new(&relative).components() {
            match component {
                Component::Normal(part) => path.push(part),
                Component::CurDir => return Err(outside("it has an empty or `.` part")),
                Component::ParentDir => return Err(outside("it contains `..`")),
                Component::RootDir | Component::Prefix(_) => {
                    return Err(outside("it is an absolute path"));
                }
            }
        }
        let mut file_name = path
            .file_name()
            .map(|f| f.to_os_string())
            .unwrap_or_default();
        file_name.push(".");
        file_name.push(extension);
        path.set_file_name(file_name);
        Ok(path)
    }
}

impl DataSource for DataRoot {
    fn describe(&self) -> String {
        format!("data root {}", self.root.display())
    }

    fn provenance(&self) -> Provenance {
        let data_root = self.root.display().to_string();
        let writers = self.writers.lock().unwrap_or_else(|e| e.into_inner());
        let twins: BTreeSet<&TwinSeed> = writers.values().flatten().collect();
        if twins.is_empty() {
            return Provenance::Recorded { data_root };
        }
        let simulated_files = writers.values().filter(|w| w.is_some()).count();
        Provenance::SimulatedFiles {
            data_root,
            twins: twins.into_iter().cloned().collect(),
            simulated_files,
            recorded_files: writers.len() - simulated_files,
        }
    }

    fn load(&self, name: &str) -> Result<Samples, SourceError> {
        self.load_with_fingerprint(name).map(|(samples, _)| samples)
    }

    fn load_with_fingerprint(&self, name: &str) -> Result<(Samples, Option<String>), SourceError> {
        self.load_reading(name, &Reading::default())
    }

    fn load_reading(
        &self,
        name: &str,
        reading: &Reading,
    ) -> Result<(Samples, Option<String>), SourceError> {
        let path = self.measurement_path(name)?;
        self.refuse_links(&path)?;
        let file_name = path.display().to_string();
        let file = std::fs::File::open(&path).map_err(|source| ReadError::Io {
            file: file_name.clone(),
            source,
        })?;
        let columns = reading.columns_read();
        let options = ReadOptions {
            declared_positions: self.declared_positions.as_ref(),
            conversion_nt_per_count: reading
                .conversion_nt_per_count
                .unwrap_or([self.conversion_nt_per_count; 3]),
            sensor_columns: columns.as_ref(),
        };
        // One pass: the bytes are hashed as the reader takes them, never held whole.
        let size_bytes = file.metadata().ok().map(|m| m.len());
        let mut hashing = HashingReader::new(file);
        let measurement = read_measurement_sized(&mut hashing, &file_name, &options, size_bytes)?;
        self.writers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(name.to_owned(), twin_writer(&measurement.metadata));
        let samples = measurement.samples;
        // Whatever the reader left unread (nothing, for a file it accepts) is hashed too.
        let digest = hashing.finish().map_err(|source| ReadError::Io {
            file: file_name.clone(),
            source,
        })?;
        Ok((samples, Some(digest)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_is_its_csv_or_its_cdf_and_never_both() {
        let dir = tempfile::tempdir().unwrap();
        let root = DataRoot::new(dir.path());
        let name = "14-01-10\\17-37-32.CCR";
        let day = dir.path().join("14-01-10");
        std::fs::create_dir_all(&day).unwrap();
        // Neither: the CSV's path, for the message that it is missing.
        assert!(
            root.measurement_path(name)
                .unwrap()
                .ends_with("17-37-32.CCR.csv")
        );
        std::fs::write(day.join("17-37-32.CCR.cdf"), b"").unwrap();
        assert!(
            root.measurement_path(name)
                .unwrap()
                .ends_with("17-37-32.CCR.cdf")
        );
        std::fs::write(day.join("17-37-32.CCR.csv"), b"").unwrap();
        let both = root.measurement_path(name).unwrap_err().to_string();
        assert!(
            both.contains("keep the one that is the recording"),
            "{both}"
        );
    }

    #[test]
    fn report_names_map_onto_the_contract_path() {
        let root = DataRoot::new("data");
        assert_eq!(
            root.resolve("14-01-10\\17-37-32.CCR").unwrap(),
            PathBuf::from("data/14-01-10/17-37-32.CCR.csv")
        );
    }

    #[test]
    fn names_that_leave_the_root_are_refused_before_any_access() {
        let root = DataRoot::new("data");
        for (name, reason) in [
            ("..\\secret.CCR", "`..`"),
            ("14-01-10\\..\\..\\x.CCR", "`..`"),
            ("\\etc\\passwd", "absolute"),
            ("/etc/passwd", "absolute"),
            ("C:\\data\\x.CCR", "drive letter"),
            ("  ", "empty"),
            (".", "`.`"),
            ("14-01-10\\.", "`.`"),
            ("14-01-10\\\\x.CCR", "empty"),
            ("a\u{7}b.CCR", "control"),
        ] {
            let err = root.resolve(name).unwrap_err().to_string();
            assert!(err.contains(reason), "{name}: {err}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_link_inside_the_root_is_refused_and_the_root_may_be_one() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real");
        std::fs::create_dir_all(real.join("14-01-10")).unwrap();
        let outside = dir.path().join("secret.csv");
        std::fs::write(&outside, "t,fld_x\n").unwrap();
        std::os::unix::fs::symlink(&outside, real.join("14-01-10/17-37-32.CCR.csv")).unwrap();
        std::os::unix::fs::symlink(real.join("14-01-10"), real.join("14-01-11")).unwrap();
        let root = DataRoot::new(&real);
        for name in ["14-01-10\\17-37-32.CCR", "14-01-11\\17-37-32.CCR"] {
            let err = root.load(name).unwrap_err();
            assert!(matches!(err, SourceError::Link { .. }), "{name}: {err}");
        }
        let linked_root = dir.path().join("root-link");
        std::os::unix::fs::symlink(&real, &linked_root).unwrap();
        let err = DataRoot::new(&linked_root)
            .load("14-01-10\\17-37-32.CCR")
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("17-37-32.CCR.csv is a symbolic link"),
            "{err}"
        );
    }

    #[test]
    fn a_missing_file_is_a_read_error_naming_the_path() {
        let dir = std::env::temp_dir().join("fluxcamp-no-such-root");
        let err = DataRoot::new(&dir)
            .load("14-01-10\\17-37-32.CCR")
            .unwrap_err();
        assert!(
            matches!(err, SourceError::Read(ReadError::Io { .. })),
            "{err}"
        );
        assert!(err.to_string().contains("17-37-32.CCR.csv"), "{err}");
    }
}
