//! The SchedulingQFT model: the scheduling QFT controller with integrated fault
//! detection of Jeyasenthil, Lee and Choi (2019), as an FMI 2.0 and FMI 3.0
//! Co-Simulation FMU.
//!
//! G (Eq. (8)) and Gf (Eq. (9)) share their dynamics, so one realization runs with
//! the scheduled gain on its input: `x' = A x + B g e`, `u = C x`. Switching changes
//! only `g`, so `u` is continuous. The detector compares `|ym(t)|` with
//! `max(tolerance(t), margin · y_max(t), floor)` at every communication point, where
//! `y_max` is the worst-case fault-free response over the plant set, computed at
//! initialization; with `detector = bank` the model bank ([`bank`]) decides
//! beside it during the disturbance transient. The FMI functions come from
//! [`fmu_export::export_fmu!`].

pub mod bank;
pub mod detector;
pub mod envelope;
pub mod filter;
mod model;
pub mod params;
pub mod threshold;
pub mod vars;

pub use envelope::{Envelope, Sampling};
pub use model::{SchedulingQft, DECISION_OUTPUTS, STATE_EXTRA};
pub use params::{DetectorKind, LatchMode, Mode, Params, ThresholdSource};
pub use vars::{Vr, INFO, VARIABLES};

fmu_export::export_fmu!(SchedulingQft);
