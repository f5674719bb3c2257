//! Number formats, text blocks and machine-readable results.

pub mod calibration;
pub mod comparison;
pub mod diff;
pub mod figure;
pub mod figures;
pub mod finite;
pub mod format;
pub mod html;
pub mod instrument;
pub mod markdown;
pub mod results;
pub mod text;
