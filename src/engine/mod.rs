//! The numeric calibration engine: the mathematics of section 9 of the MASCOT report and
//! beyond. No I/O, no syntax; inputs are plain sample columns and matrices.

pub mod frame;
