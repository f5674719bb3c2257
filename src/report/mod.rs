//! Rendering of a run's results: number formats, terminal blocks, the reproduced report in
//! Markdown and HTML, and its figures. What is rendered comes from `crate::results`.

pub mod figure;
pub mod figures;
pub mod format;
pub mod html;
pub mod markdown;
pub mod prediction_text;
pub mod text;
