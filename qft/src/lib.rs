//! QFT: plant families, templates, bounds, loop checks, design, validation.

pub mod beam;
pub mod paper;

pub use beam::{BeamParams, BeamSet, Interval};
