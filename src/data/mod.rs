//! Measurement files and data sources.

pub mod cdf;
pub mod decimal;
pub mod fingerprint;
pub mod measurement;
pub mod root;
pub mod source;
pub mod time;
pub mod twin;

pub use measurement::{
    Measurement, MeasurementStream, ReadError, ReadOptions, SensorColumns, read_measurement,
    read_measurement_file, read_measurement_file_with, read_measurement_sized,
    read_measurement_with, write_measurement, write_measurement_with,
};
pub use root::DataRoot;
pub use source::{DataSource, Provenance, Reading, SourceError, TwinSeed};
pub use twin::TwinSource;
