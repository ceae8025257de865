//! QFT: plant families, templates, bounds, loop checks, design, validation.
//!
//! Everything the paper does with a QFT toolbox, for its problem by default
//! ([`problem::Problem::paper`], from the numbers in `beam::paper`) and for any
//! problem described in a file:
//!
//! - [`family`]: uncertain plants (the beam of Eq. 5, or an expression in `s`, see
//!   [`expr`]) with fault gains; vertex, edge and random plant sets;
//! - [`template`]: the plant set's responses at one frequency;
//! - [`spec`]: closed-loop specifications with constant or transfer-function weights;
//! - [`bounds`]: Chait–Yaniv bounds on the nominal loop, their brute-force oracle,
//!   and the loop check;
//! - [`design`]: fixed-structure gain design;
//! - [`validate`]: dense-grid validation of a designed loop;
//! - [`switching`]: the switching condition, Eq. (4);
//! - [`shaping`]: automatic loop shaping beyond the paper;
//! - [`problem`]: problem files (TOML); [`analysis`]: the whole study of a problem.

pub mod analysis;
pub mod bounds;
pub mod design;
pub mod expr;
pub mod family;
pub mod problem;
pub mod shaping;
pub mod spec;
pub mod switching;
pub mod template;
pub mod validate;
