//! The campaign language: grammar, untyped tree, typed tree.
//!
//! `text → parse (pest) → tree → lower → Campaign`. pest has no recovery, so a file that does
//! not parse is parsed again statement by statement ([`parse::parse_recovering`]): each
//! top-level statement with a syntax error is reported and the others are read. Lowering and the
//! checks in [`crate::check`] report every problem of a file at once. Every node of both trees carries the byte [`Span`] it was read from.
//! [`format`](mod@format) gives a file its canonical layout without changing a word of it.

pub mod campaign;
pub mod format;
pub mod instrument;
pub mod lower;
pub mod naming;
pub mod parse;
pub mod reported;
pub mod span;
pub mod steps;
pub mod tree;
pub mod units;

pub use campaign::*;
pub use naming::{FileNaming, Stamp};
pub use span::{Span, Spanned};
pub use tree::{Date, TimeOfDay};
pub use units::{Dimension, Quantity, Unit};
