//! QFT: plant families, templates, bounds, loop checks, design, validation.
//!
//! Everything the paper does with a QFT toolbox, for its problem by default
//! ([`paper`], [`problem::Problem::paper`]) and for any problem described in a file.

pub mod beam;
pub mod bounds;
pub mod expr;
pub mod family;
pub mod paper;
pub mod spec;
pub mod template;

pub use beam::{BeamParams, BeamSet, Interval};
pub mod analysis;
pub mod design;
pub mod problem;
pub mod switching;
pub mod validate;
