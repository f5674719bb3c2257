//! Measurement files and data sources.
