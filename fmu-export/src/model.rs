//! What a model provides: its identity, its variable table and its physics hooks.
//!
//! A model never sees the C ABI. Every variable lives in one `f64` slot of
//! [`Values`], indexed by its value reference, so the table in [`ModelInfo`] is the
//! only place a variable is declared: get/set dispatch, the modelDescription.xml
//! and the GUID all derive from it.

use std::path::PathBuf;

/// FMI 2.0 causality and variability: the modelDescription's own types, so a table
/// entry is written to the XML as it is declared.
pub use model_description::{Causality, Variability};

/// Type and type-specific attributes of a variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Real {
        start: f64,
        unit: Option<&'static str>,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
    },
    Integer {
        start: i32,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: bool,
    },
    /// Items are `(name, description)`; item `i` of the slice has value `i + 1`.
    Enumeration {
        type_name: &'static str,
        items: &'static [(&'static str, &'static str)],
        start: i32,
    },
}

impl Kind {
    /// A Real without max or nominal: most rows of a table.
    pub const fn real(start: f64, unit: Option<&'static str>, min: Option<f64>) -> Kind {
        Kind::Real {
            start,
            unit,
            min,
            max: None,
            nominal: None,
        }
    }

    /// A Real with both bounds declared.
    pub const fn real_in(start: f64, unit: Option<&'static str>, min: f64, max: f64) -> Kind {
        Kind::Real {
            start,
            unit,
            min: Some(min),
            max: Some(max),
            nominal: None,
        }
    }
}

/// One variable of a model. `vr` must equal the variable's position in the table,
/// which [`variables!`](crate::variables) guarantees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
    pub description: &'static str,
}

impl Var {
    /// The start value as stored in [`Values`].
    pub fn start_slot(&self) -> f64 {
        match self.kind {
            Kind::Real { start, .. } => start,
            Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => f64::from(start),
            Kind::Boolean { start } => f64::from(u8::from(start)),
        }
    }
}

impl Var {
    /// `v` if it is a finite number inside the declared `min`/`max` of this Real;
    /// else an error naming the parameter, the value and the range. The declared
    /// range is the one a model enforces, so the modelDescription tells the truth.
    pub fn check_real(&self, v: f64) -> Result<f64, String> {
        let (min, max) = match self.kind {
            Kind::Real { min, max, .. } => (min, max),
            _ => (None, None),
        };
        let lo = min.unwrap_or(f64::NEG_INFINITY);
        let hi = max.unwrap_or(f64::INFINITY);
        if v.is_finite() && v >= lo && v <= hi {
            return Ok(v);
        }
        let range = match (min, max) {
            (None, None) => String::new(),
            (Some(lo), None) => format!(" at least {lo}"),
            (None, Some(hi)) => format!(" at most {hi}"),
            (Some(lo), Some(hi)) => format!(" in [{lo}, {hi}]"),
        };
        Err(format!(
            "parameter {} = {v}: must be a finite number{range}",
            self.name
        ))
    }
}

/// The default experiment written to the modelDescription.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: f64,
    pub step_size: f64,
}

/// Identity and variable table of a model.
#[derive(Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub variables: &'static [Var],
    pub default_experiment: DefaultExperiment,
    pub can_handle_variable_communication_step_size: bool,
}

/// All variable values of an instance, one `f64` slot per value reference.
/// Integers and enumerations are stored exactly, Booleans as 0 or 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<f64>);

impl Values {
    /// The start values of a table.
    pub fn start(vars: &[Var]) -> Self {
        Values(vars.iter().map(Var::start_slot).collect())
    }
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.0.get(vr as usize).copied().unwrap_or(f64::NAN)
    }
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.real(vr) as i32
    }
    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.real(vr) != 0.0
    }
    #[inline]
    pub fn set(&mut self, vr: u32, value: f64) {
        if let Some(slot) = self.0.get_mut(vr as usize) {
            *slot = value;
        }
    }
    #[inline]
    pub fn set_integer(&mut self, vr: u32, value: i32) {
        self.set(vr, f64::from(value));
    }
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, value: bool) {
        self.set(vr, f64::from(u8::from(value)));
    }
}

/// Log categories an FMU can report under (FMI 2.0 `LogCategories`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogCategory {
    Events,
    StatusWarning,
    StatusError,
    All,
}

/// What the environment tells a model at initialization.
pub struct Context<'a> {
    /// The unpacked FMU's `resources/` folder, if the importer gave one.
    pub resource_dir: Option<PathBuf>,
    pub start_time: f64,
    /// `fmi2SetupExperiment`'s stop time, if defined.
    pub stop_time: Option<f64>,
    /// Sends a message to the importer's logger (honours `fmi2SetDebugLogging`).
    pub log: &'a dyn Fn(LogCategory, &str),
}

/// The physics of an FMU. Errors are messages for the importer's log; they must
/// name the variable and the value at fault.
pub trait Model: Clone + Send + 'static {
    /// Identity and variable table (a `static`).
    fn info() -> &'static ModelInfo;

    /// A model before initialization.
    fn new() -> Self;

    /// Called at `fmi2ExitInitializationMode`: check every parameter, precompute
    /// what stepping needs, set the dynamic state to its initial value and write
    /// the outputs at the start time into `values`.
    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), String>;

    /// Whether [`Model::do_step`] leaves the outputs at `time + step` to
    /// [`Model::update_outputs`], which then runs before they are next read. A
    /// model whose outputs depend on its inputs recomputes them anyway once the
    /// importer sets the next inputs; deferring saves computing them twice.
    const DEFERS_STEP_OUTPUTS: bool = false;

    /// Value references of the outputs that depend on no input at any
    /// communication point (no direct feedthrough), declared with
    /// `dependencies=""` in the ModelStructure's Outputs so that an importer may
    /// read them before it sets the inputs. Every other output is declared as
    /// depending on all inputs.
    const OUTPUTS_WITHOUT_FEEDTHROUGH: &'static [u32] = &[];

    /// Advance from `time` to `time + step` with the inputs in `values` held, then
    /// write the outputs at `time + step` into `values` (unless
    /// [`Model::DEFERS_STEP_OUTPUTS`]; the outputs [`Model::output_is_current`]
    /// names are written either way).
    fn do_step(&mut self, values: &mut Values, time: f64, step: f64) -> Result<(), String>;

    /// Recompute the outputs at `time` after inputs changed between steps (direct
    /// feedthrough). Called lazily before outputs are read. The default does nothing.
    fn update_outputs(&mut self, values: &mut Values, time: f64) {
        let _ = (values, time);
    }

    /// Whether output `vr` in `values` is up to date whatever inputs were set
    /// since the last [`Model::update_outputs`]: it depends on no input (no
    /// direct feedthrough) and [`Model::do_step`] writes it even when it defers
    /// the others. A read of only such outputs skips `update_outputs`, so an
    /// importer that reads, say, only the control signal does not pay for
    /// outputs it never asks for. The default: no output is.
    #[inline(always)]
    fn output_is_current(&self, vr: u32) -> bool {
        let _ = vr;
        false
    }

    /// The continuous states as `(state, derivative)` value-reference pairs, in
    /// state-vector order. A model that declares any also offers Model Exchange;
    /// both variables are `Local`, computed when read.
    const CONTINUOUS_STATES: &'static [(u32, u32)] = &[];

    /// The inputs the state derivatives depend on (beside the states), for
    /// `ModelStructure/Derivatives`.
    const DERIVATIVE_INPUTS: &'static [u32] = &[];

    /// Refuses, at the end of initialization, what the model cannot do under
    /// Model Exchange. The default accepts everything.
    fn check_model_exchange(&self, values: &Values) -> Result<(), String> {
        let _ = values;
        Ok(())
    }

    /// Writes the continuous states into `x` (`CONTINUOUS_STATES.len()` long).
    fn continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// Sets the continuous states from `x` (`CONTINUOUS_STATES.len()` long,
    /// finite).
    fn set_continuous_states(&mut self, x: &[f64]) {
        let _ = x;
    }

    /// The state derivatives at `time` with the inputs in `values`, into `dx`.
    fn derivatives(&self, values: &Values, time: f64, dx: &mut [f64]) {
        let _ = (values, time);
        dx.fill(0.0);
    }

    /// The first time event after `time`, if any (Model Exchange).
    fn next_time_event(&self, time: f64) -> Option<f64> {
        let _ = time;
        None
    }

    /// The dynamic state (beyond `values` and time) for FMU-state serialization.
    fn save_state(&self) -> Vec<f64>;

    /// Restore what [`Model::save_state`] produced. Called after `initialize` has
    /// run with the same `values`, so caches are valid.
    fn restore_state(&mut self, state: &[f64]) -> Result<(), String>;
}
