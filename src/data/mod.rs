//! Measurement files and data sources.

pub mod measurement;
pub mod source;
pub mod twin;

pub use measurement::{
    Measurement, MeasurementStream, ReadError, ReadOptions, read_measurement,
    read_measurement_file, read_measurement_file_with, read_measurement_with, write_measurement,
    write_measurement_with,
};
pub use source::{DataRoot, DataSource, SourceError};
pub use twin::TwinSource;
