//! fluxcamp: a declarative language and interpreter for the ground calibration of spacecraft
//! fluxgate magnetometers.
//!
//! The pipeline is text → syntax tree → checked campaign → plan → engine → report. The
//! [`engine`] is the mathematics of the calibration and knows nothing of the campaign
//! language, files or the command line; everything else is a client of it.

pub mod check;
pub mod cli;
pub mod data;
pub mod engine;
pub mod report;
pub mod syntax;
