//! Measurement files and data sources.

pub mod measurement;
pub mod source;
pub mod twin;

pub use measurement::{
    Measurement, ReadError, read_measurement, read_measurement_file, write_measurement,
};
pub use source::{DataRoot, DataSource, SourceError};
pub use twin::TwinSource;
