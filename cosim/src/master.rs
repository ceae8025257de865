//! Co-simulation master: instances of FMUs coupled output -> input, stepped with a
//! fixed (or scheduled) communication step in Gauss-Seidel or Jacobi order.
//!
//! # The loop, exactly
//!
//! Initialization: every instance is instantiated, `fmi2SetupExperiment(start,
//! stop)` is called, start values are set, then `fmi2EnterInitializationMode` and
//! `fmi2ExitInitializationMode` are called on each in declaration order (inputs
//! keep their start values during initialization). Then the outputs at `start` of
//! all instances are read (one `fmi2GetReal`/`GetInteger`/`GetBoolean` call per
//! instance and type).
//!
//! One macro step from `t` to `t + h`:
//! - **Gauss-Seidel** (default): for each instance in declaration order: set its
//!   connected inputs from the latest values read, `fmi2DoStep(t, h)`, read its
//!   outputs. So an instance declared after another sees that one's outputs at
//!   `t + h`; one declared before sees outputs at `t`. With the plant declared
//!   first: the plant steps with `u(t)`, the controller then steps with `ym(t+h)`.
//! - **Jacobi**: every instance gets its inputs from the outputs at `t`, all step,
//!   then all outputs are read. Each coupling carries one step of delay.
//!
//! The loop resolves every name to value references and buffer slots up front; a
//! step makes no allocation and no name lookup.

use std::ops::Range;

use crate::error::{Error, Result};
use crate::fmi::{
    suggestions, BaseType, Causality, Fmu, FmuState, Instance, InstanceOptions, StepOutcome,
    VarInfo, WireType,
};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ordering {
    #[default]
    GaussSeidel,
    Jacobi,
}

impl std::str::FromStr for Ordering {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "gauss-seidel" => Ok(Ordering::GaussSeidel),
            "jacobi" => Ok(Ordering::Jacobi),
            other => Err(format!(
                "unknown ordering '{other}' (expected \"gauss-seidel\" or \"jacobi\")"
            )),
        }
    }
}

/// A value to set on a variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// Parses `text` for `var`: a number for Real, an integer for Integer, an
    /// integer or item name for Enumeration, true/false/1/0 for Boolean.
    pub fn parse(var: &VarInfo, text: &str) -> std::result::Result<Value, String> {
        let text = text.trim();
        match var.base {
            BaseType::Real => text
                .parse::<f64>()
                .map(Value::Real)
                .map_err(|_| format!("'{text}' is not a number (variable '{}' is Real)", var.name)),
            BaseType::Integer => text.parse::<i32>().map(Value::Integer).map_err(|_| {
                format!(
                    "'{text}' is not an integer (variable '{}' is Integer)",
                    var.name
                )
            }),
            BaseType::Enumeration => {
                if let Ok(i) = text.parse::<i32>() {
                    return Ok(Value::Integer(i));
                }
                var.items
                    .iter()
                    .find(|(name, _)| name == text)
                    .map(|(_, v)| Value::Integer(*v))
                    .ok_or_else(|| {
                        let names: Vec<&str> = var.items.iter().map(|(n, _)| n.as_str()).collect();
                        format!(
                            "'{text}' is not a value of enumeration '{}' (expected an integer{}{})",
                            var.name,
                            if names.is_empty() { "" } else { " or one of " },
                            names.join(", ")
                        )
                    })
            }
            BaseType::Boolean => match text {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!(
                    "'{text}' is not a Boolean (variable '{}'; expected true, false, 1 or 0)",
                    var.name
                )),
            },
            BaseType::String => Ok(Value::String(text.to_owned())),
        }
    }

    /// Checks that this value fits `var`'s type, converting integers to reals.
    pub fn coerce(self, var: &VarInfo) -> std::result::Result<Value, String> {
        match (var.base, self) {
            (BaseType::Real, Value::Real(x)) => Ok(Value::Real(x)),
            (BaseType::Real, Value::Integer(i)) => Ok(Value::Real(f64::from(i))),
            (BaseType::Integer | BaseType::Enumeration, Value::Integer(i)) => Ok(Value::Integer(i)),
            (BaseType::Enumeration, Value::String(s)) => Value::parse(var, &s),
            (BaseType::Boolean, Value::Boolean(b)) => Ok(Value::Boolean(b)),
            (BaseType::String, Value::String(s)) => Ok(Value::String(s)),
            (base, v) => Err(format!(
                "variable '{}' is {} but the value {} is {}",
                var.name,
                base.name(),
                v.display(),
                v.kind()
            )),
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Value::Real(_) => "a real number",
            Value::Integer(_) => "an integer",
            Value::Boolean(_) => "a Boolean",
            Value::String(_) => "a string",
        }
    }

    fn display(&self) -> String {
        match self {
            Value::Real(x) => format!("{x}"),
            Value::Integer(i) => format!("{i}"),
            Value::Boolean(b) => format!("{b}"),
            Value::String(s) => format!("{s:?}"),
        }
    }
}

/// Sets `values` (already coerced) on an instance, one FMI call per value.
pub fn apply_values(instance: &mut Instance, values: &[(&VarInfo, Value)]) -> Result<()> {
    for (var, value) in values {
        match value {
            Value::Real(x) => instance.set_real(&[var.vr], &[*x])?,
            Value::Integer(i) => instance.set_integer(&[var.vr], &[*i])?,
            Value::Boolean(b) => instance.set_boolean(&[var.vr], &[i32::from(*b)])?,
            Value::String(s) => instance.set_string(&[var.vr], &[s.as_str()])?,
        }
    }
    Ok(())
}

/// One instance of a system.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceSpec {
    pub name: String,
    pub fmu: Fmu,
    /// `(variable name, value)`, set after `fmi2SetupExperiment`.
    pub start_values: Vec<(String, Value)>,
}

/// A whole system, before it is instantiated.
#[derive(Clone, Debug)]
pub struct SystemSpec {
    /// Where the spec came from, for messages (a scenario path, "simulate", ...).
    pub context: String,
    pub instances: Vec<InstanceSpec>,
    /// `("plant.ym", "controller.ym")`: output -> input.
    pub connections: Vec<(String, String)>,
    /// Variables read after every step (besides connected outputs), e.g. `plant.y`.
    pub probes: Vec<String>,
    pub ordering: Ordering,
    pub options: InstanceOptions,
}

/// A variable read every step: its type and slot in the value buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Probe {
    pub wire: WireType,
    slot: usize,
}

/// Inputs of one type an instance takes from the system's value buffer every
/// step: slot `slots[k]` goes to `vrs[k]`.
struct Inputs<T> {
    vrs: Vec<u32>,
    slots: Vec<usize>,
    /// `slots` as one increasing run, when it is one: the values are then
    /// passed straight from the buffer, with no copy.
    run: Option<Range<usize>>,
    /// The gathered values otherwise.
    scratch: Vec<T>,
}

impl<T: Copy + Default> Inputs<T> {
    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.scratch.push(T::default());
        let first = self.slots[0];
        let consecutive = self.slots.iter().enumerate().all(|(k, &s)| s == first + k);
        self.run = consecutive.then(|| first..first + self.slots.len());
    }

    /// The value references and their values from `buffer`.
    #[inline(always)]
    fn take<'a>(&'a mut self, buffer: &'a [T]) -> (&'a [u32], &'a [T]) {
        match &self.run {
            Some(run) => (&self.vrs, &buffer[run.clone()]),
            None => {
                for (dst, &src) in self.scratch.iter_mut().zip(&self.slots) {
                    *dst = buffer[src];
                }
                (&self.vrs, &self.scratch)
            }
        }
    }
}

impl<T> Default for Inputs<T> {
    fn default() -> Self {
        Inputs {
            vrs: Vec::new(),
            slots: Vec::new(),
            run: None,
            scratch: Vec::new(),
        }
    }
}

/// Outputs of one type an instance writes into the slots `slots` of the
/// system's value buffer every step, in `vrs` order.
#[derive(Default)]
struct Outputs {
    vrs: Vec<u32>,
    slots: Range<usize>,
}

/// What one instance exchanges every step.
#[derive(Default)]
struct Plan {
    real_in: Inputs<f64>,
    int_in: Inputs<i32>,
    bool_in: Inputs<i32>,
    real_out: Outputs,
    int_out: Outputs,
    bool_out: Outputs,
    /// Any Integer or Boolean exchange at all (one test skips the four lists).
    discrete: bool,
}

/// An instantiated, connected system.
pub struct System {
    context: String,
    instances: Vec<Instance>,
    names: Vec<String>,
    plans: Vec<Plan>,
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<i32>,
    /// `(qualified name, probe)` for every variable read each step.
    probes: Vec<(String, Probe)>,
    ordering: Ordering,
}

/// Instantiates `inst`, sets up the experiment and sets the start values.
fn new_instance(
    spec: &SystemSpec,
    inst: &InstanceSpec,
    start: f64,
    stop: Option<f64>,
    tolerance: Option<f64>,
) -> Result<Instance> {
    let mut instance = inst.fmu.instantiate(&inst.name, spec.options)?;
    instance.setup_experiment(tolerance, start, stop)?;
    let mut values = Vec::with_capacity(inst.start_values.len());
    for (name, value) in &inst.start_values {
        let var = inst.fmu.lookup(name, &spec.context)?;
        let value = value
            .clone()
            .coerce(var)
            .map_err(|message| Error::Variable {
                context: format!("{}: start value {}.{name}", spec.context, inst.name),
                message,
            })?;
        values.push((var, value));
    }
    apply_values(&mut instance, &values)?;
    Ok(instance)
}

/// Splits `plant.ym` into instance and variable (the variable may contain dots).
pub fn split_name(name: &str) -> Option<(&str, &str)> {
    let (instance, variable) = name.split_once('.')?;
    if instance.is_empty() || variable.is_empty() {
        None
    } else {
        Some((instance, variable))
    }
}

impl SystemSpec {
    fn instance_index(&self, name: &str, what: &str) -> Result<usize> {
        self.instances
            .iter()
            .position(|i| i.name == name)
            .ok_or_else(|| {
                Error::config(
                    &self.context,
                    format!(
                        "{what}: no instance named '{name}' (instances: {}){}",
                        self.instances
                            .iter()
                            .map(|i| format!("'{}'", i.name))
                            .collect::<Vec<_>>()
                            .join(", "),
                        {
                            let s =
                                suggestions(name, self.instances.iter().map(|i| i.name.as_str()));
                            if s.is_empty() {
                                String::new()
                            } else {
                                format!("; did you mean {}?", s.join(", "))
                            }
                        }
                    ),
                )
            })
    }

    /// Resolves `instance.variable`.
    pub fn resolve(&self, qualified: &str, what: &str) -> Result<(usize, VarInfo)> {
        let (inst, var) = split_name(qualified).ok_or_else(|| {
            Error::config(
                &self.context,
                format!("{what}: '{qualified}' is not of the form instance.variable"),
            )
        })?;
        let index = self.instance_index(inst, what)?;
        let info = self.instances[index]
            .fmu
            .lookup(var, &format!("{}: {what}", self.context))?
            .clone();
        Ok((index, info))
    }

    /// Checks names, types and causalities without instantiating anything.
    pub fn validate(&self) -> Result<()> {
        let mut seen = std::collections::HashSet::new();
        for inst in &self.instances {
            if !seen.insert(inst.name.as_str()) {
                return Err(Error::config(
                    &self.context,
                    format!("instance name '{}' is used twice", inst.name),
                ));
            }
            if inst.name.is_empty() || inst.name.contains('.') {
                return Err(Error::config(
                    &self.context,
                    format!(
                        "instance name '{}' must be non-empty and contain no '.'",
                        inst.name
                    ),
                ));
            }
            for (name, value) in &inst.start_values {
                let var = inst.fmu.lookup(
                    name,
                    &format!("{}: start value of instance '{}'", self.context, inst.name),
                )?;
                if var.variability == crate::fmi::Variability::Constant {
                    return Err(Error::Variable {
                        context: format!("{}: start value {}.{name}", self.context, inst.name),
                        message: "the variable is a constant and cannot be set".to_owned(),
                    });
                }
                value
                    .clone()
                    .coerce(var)
                    .map_err(|message| Error::Variable {
                        context: format!("{}: start value {}.{name}", self.context, inst.name),
                        message,
                    })?;
            }
        }
        let mut connected_inputs = std::collections::HashSet::new();
        for (from, to) in &self.connections {
            let what = format!("connection {from} -> {to}");
            let (fi, fv) = self.resolve(from, &what)?;
            let (ti, tv) = self.resolve(to, &what)?;
            if fv.causality != Causality::Output {
                return Err(Error::config(
                    &self.context,
                    format!(
                        "{what}: '{from}' is not an output (its causality is {:?})",
                        fv.causality
                    ),
                ));
            }
            if tv.causality != Causality::Input {
                return Err(Error::config(
                    &self.context,
                    format!(
                        "{what}: '{to}' is not an input (its causality is {:?})",
                        tv.causality
                    ),
                ));
            }
            if fv.base.wire() == WireType::String || tv.base.wire() == WireType::String {
                return Err(Error::config(
                    &self.context,
                    format!("{what}: String variables cannot be connected"),
                ));
            }
            if fv.base.wire() != tv.base.wire() {
                return Err(Error::config(
                    &self.context,
                    format!(
                        "{what}: incompatible types: '{from}' is {} but '{to}' is {}",
                        fv.base.name(),
                        tv.base.name()
                    ),
                ));
            }
            if fi == ti {
                return Err(Error::config(
                    &self.context,
                    format!("{what}: connects an instance to itself"),
                ));
            }
            if !connected_inputs.insert((ti, tv.vr, tv.base.wire() as u8)) {
                return Err(Error::config(
                    &self.context,
                    format!("{what}: input '{to}' is already connected"),
                ));
            }
        }
        for probe in &self.probes {
            let (_, var) = self.resolve(probe, "recorded variable")?;
            if var.base.wire() == WireType::String {
                return Err(Error::config(
                    &self.context,
                    format!("recorded variable '{probe}': String variables cannot be recorded"),
                ));
            }
        }
        Ok(())
    }
}

impl System {
    /// Validates the spec, instantiates every instance, calls
    /// `fmi2SetupExperiment` and sets the start values. Call
    /// [`System::initialize`] next.
    pub fn instantiate(
        spec: &SystemSpec,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<System> {
        spec.validate()?;
        let n = spec.instances.len();
        let mut plans: Vec<Plan> = (0..n).map(|_| Plan::default()).collect();

        // Outputs read each step: connected outputs and probes, de-duplicated.
        let mut outs: Vec<Vec<(WireType, u32, String)>> = vec![Vec::new(); n];
        let mut add_out = |index: usize, var: &VarInfo, qualified: &str| {
            let key = (var.base.wire(), var.vr);
            if !outs[index].iter().any(|(w, vr, _)| (*w, *vr) == key) {
                outs[index].push((key.0, key.1, qualified.to_owned()));
            }
        };
        let mut resolved_connections = Vec::with_capacity(spec.connections.len());
        for (from, to) in &spec.connections {
            let what = format!("connection {from} -> {to}");
            let (fi, fv) = spec.resolve(from, &what)?;
            let (ti, tv) = spec.resolve(to, &what)?;
            add_out(fi, &fv, from);
            resolved_connections.push((fi, fv, ti, tv));
        }
        for probe in &spec.probes {
            let (i, v) = spec.resolve(probe, "recorded variable")?;
            add_out(i, &v, probe);
        }

        let (mut nr, mut ni, mut nb) = (0usize, 0usize, 0usize);
        let mut slot_of: Vec<(usize, WireType, u32, usize)> = Vec::new();
        let mut probes = Vec::new();
        for (index, list) in outs.iter().enumerate() {
            let plan = &mut plans[index];
            let (r0, i0, b0) = (nr, ni, nb);
            for (wire, vr, qualified) in list {
                let slot = match wire {
                    WireType::Real => {
                        plan.real_out.vrs.push(*vr);
                        nr += 1;
                        nr - 1
                    }
                    WireType::Integer => {
                        plan.int_out.vrs.push(*vr);
                        ni += 1;
                        ni - 1
                    }
                    WireType::Boolean | WireType::String => {
                        plan.bool_out.vrs.push(*vr);
                        nb += 1;
                        nb - 1
                    }
                };
                slot_of.push((index, *wire, *vr, slot));
                probes.push((qualified.clone(), Probe { wire: *wire, slot }));
            }
            plan.real_out.slots = r0..nr;
            plan.int_out.slots = i0..ni;
            plan.bool_out.slots = b0..nb;
        }
        let find_slot = |index: usize, wire: WireType, vr: u32| {
            slot_of
                .iter()
                .find(|(i, w, v, _)| *i == index && *w == wire && *v == vr)
                .map(|s| s.3)
                .unwrap_or(0)
        };
        for (fi, fv, ti, tv) in &resolved_connections {
            let src = find_slot(*fi, fv.base.wire(), fv.vr);
            let plan = &mut plans[*ti];
            match fv.base.wire() {
                WireType::Real => plan.real_in.push(tv.vr, src),
                WireType::Integer => plan.int_in.push(tv.vr, src),
                WireType::Boolean | WireType::String => plan.bool_in.push(tv.vr, src),
            }
        }
        for plan in &mut plans {
            plan.discrete = !(plan.int_in.vrs.is_empty()
                && plan.bool_in.vrs.is_empty()
                && plan.int_out.vrs.is_empty()
                && plan.bool_out.vrs.is_empty());
        }

        let mut instances = Vec::with_capacity(n);
        for inst in &spec.instances {
            instances.push(new_instance(spec, inst, start, stop, tolerance)?);
        }
        Ok(System {
            context: spec.context.clone(),
            instances,
            names: spec.instances.iter().map(|i| i.name.clone()).collect(),
            plans,
            reals: vec![0.0; nr],
            ints: vec![0; ni],
            bools: vec![0; nb],
            probes,
            ordering: spec.ordering,
        })
    }

    /// Enters and exits initialization mode on every instance, then reads the
    /// outputs at the start time.
    pub fn initialize(&mut self) -> Result<()> {
        for instance in &mut self.instances {
            instance.enter_initialization_mode()?;
        }
        for instance in &mut self.instances {
            instance.exit_initialization_mode()?;
        }
        for i in 0..self.instances.len() {
            self.get_outputs(i)?;
        }
        Ok(())
    }

    /// Reads every instance's outputs (after restoring states, for instance).
    pub fn refresh_outputs(&mut self) -> Result<()> {
        for i in 0..self.instances.len() {
            self.get_outputs(i)?;
        }
        Ok(())
    }

    /// Instantiates and initializes in one call.
    pub fn new(spec: &SystemSpec, start: f64, stop: Option<f64>) -> Result<System> {
        let mut system = System::instantiate(spec, start, stop, None)?;
        system.initialize()?;
        Ok(system)
    }

    pub fn context(&self) -> &str {
        &self.context
    }

    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    pub fn instances_mut(&mut self) -> &mut [Instance] {
        &mut self.instances
    }

    pub fn instance_names(&self) -> &[String] {
        &self.names
    }

    /// The probe of a variable read every step (`plant.y`), if it is one.
    pub fn probe(&self, qualified: &str) -> Result<Probe> {
        self.probes
            .iter()
            .find(|(n, _)| n == qualified)
            .map(|(_, p)| *p)
            .ok_or_else(|| {
                Error::config(
                    &self.context,
                    format!(
                        "'{qualified}' is not read every step (declare it as recorded or probed){}",
                        {
                            let s =
                                suggestions(qualified, self.probes.iter().map(|(n, _)| n.as_str()));
                            if s.is_empty() {
                                String::new()
                            } else {
                                format!("; did you mean {}?", s.join(", "))
                            }
                        }
                    ),
                )
            })
    }

    #[inline]
    pub fn real(&self, probe: Probe) -> f64 {
        match probe.wire {
            WireType::Real => self.reals.get(probe.slot).copied().unwrap_or(f64::NAN),
            WireType::Integer => self
                .ints
                .get(probe.slot)
                .map_or(f64::NAN, |&i| f64::from(i)),
            WireType::Boolean | WireType::String => self
                .bools
                .get(probe.slot)
                .map_or(f64::NAN, |&b| f64::from(u8::from(b != 0))),
        }
    }

    #[inline]
    pub fn boolean(&self, probe: Probe) -> bool {
        self.real(probe) != 0.0
    }

    #[inline(always)]
    fn set_inputs(&mut self, i: usize) -> Result<()> {
        let plan = &mut self.plans[i];
        let instance = &mut self.instances[i];
        if !plan.real_in.vrs.is_empty() {
            let (vrs, values) = plan.real_in.take(&self.reals);
            instance.set_real(vrs, values)?;
        }
        if plan.discrete {
            if !plan.int_in.vrs.is_empty() {
                let (vrs, values) = plan.int_in.take(&self.ints);
                instance.set_integer(vrs, values)?;
            }
            if !plan.bool_in.vrs.is_empty() {
                let (vrs, values) = plan.bool_in.take(&self.bools);
                instance.set_boolean(vrs, values)?;
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn get_outputs(&mut self, i: usize) -> Result<()> {
        let plan = &self.plans[i];
        let instance = &mut self.instances[i];
        let out = &plan.real_out;
        if !out.vrs.is_empty() {
            instance.get_real(&out.vrs, &mut self.reals[out.slots.clone()])?;
        }
        if plan.discrete {
            let out = &plan.int_out;
            if !out.vrs.is_empty() {
                instance.get_integer(&out.vrs, &mut self.ints[out.slots.clone()])?;
            }
            let out = &plan.bool_out;
            if !out.vrs.is_empty() {
                instance.get_boolean(&out.vrs, &mut self.bools[out.slots.clone()])?;
            }
        }
        Ok(())
    }

    /// One macro step from `t` to `t + h` (see the module documentation for the
    /// exact order). Returns [`StepOutcome::Terminated`] if an FMU ended the
    /// simulation.
    #[inline]
    pub fn step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        let n = self.instances.len();
        match self.ordering {
            Ordering::GaussSeidel => {
                for i in 0..n {
                    self.set_inputs(i)?;
                    let outcome = self.instances[i].do_step_at(t, h)?;
                    if outcome != StepOutcome::Completed {
                        return Ok(outcome);
                    }
                    self.get_outputs(i)?;
                }
            }
            Ordering::Jacobi => {
                for i in 0..n {
                    self.set_inputs(i)?;
                    let outcome = self.instances[i].do_step_at(t, h)?;
                    if outcome != StepOutcome::Completed {
                        return Ok(outcome);
                    }
                }
                for i in 0..n {
                    self.get_outputs(i)?;
                }
            }
        }
        Ok(StepOutcome::Completed)
    }

    /// Terminates every instance (they are freed on drop).
    pub fn terminate(&mut self) -> Result<()> {
        for instance in &mut self.instances {
            instance.terminate()?;
        }
        Ok(())
    }

    /// Do all instances accept a communication step that changes between steps?
    pub fn can_vary_step(&self) -> bool {
        self.instances
            .iter()
            .all(|i| i.fmu().description().can_handle_variable_step)
    }
}

/// A system kept between runs of similar specs: an instance whose spec (FMU and
/// start values) is unchanged since the last run is returned to its state right
/// after initialization (`fmi2SetFMUstate`) instead of being created and
/// initialized again; the others are created anew. The system structure
/// (instances, connections, probes, ordering) must be the same, else everything
/// is rebuilt. Restoring a snapshot must give the same run as a fresh
/// initialization; FMUs without `canGetAndSetFMUstate` are always re-created.
#[derive(Default)]
pub struct WarmSystem {
    current: Option<Warm>,
}

struct Warm {
    spec: SystemSpec,
    times: (f64, Option<f64>, Option<f64>),
    system: System,
    /// Snapshot of each instance right after initialization.
    states: Vec<Option<FmuState>>,
}

impl Drop for Warm {
    fn drop(&mut self) {
        for (instance, state) in self.system.instances.iter_mut().zip(self.states.iter_mut()) {
            if let Some(s) = state.take() {
                // A failure to free only leaks the snapshot.
                let _ = instance.free_fmu_state(s);
            }
        }
    }
}

fn same_shape(a: &SystemSpec, b: &SystemSpec) -> bool {
    a.connections == b.connections
        && a.probes == b.probes
        && a.ordering == b.ordering
        && a.options.debug_logging == b.options.debug_logging
        && a.instances.len() == b.instances.len()
        && a.instances
            .iter()
            .zip(&b.instances)
            .all(|(x, y)| x.name == y.name && x.fmu == y.fmu)
}

fn snapshot(instance: &mut Instance) -> Option<FmuState> {
    if instance.can_get_and_set_state() {
        instance.get_fmu_state().ok()
    } else {
        None
    }
}

impl WarmSystem {
    pub fn new() -> WarmSystem {
        WarmSystem::default()
    }

    /// Forgets the kept system (after a failed run, whose instances may be in
    /// an error state).
    pub fn discard(&mut self) {
        self.current = None;
    }

    /// Runs `run` on this warm system and discards what it kept if the run
    /// fails, so the next run starts from fresh instances.
    pub fn run_or_discard<T>(
        &mut self,
        run: impl FnOnce(&mut WarmSystem) -> Result<T>,
    ) -> Result<T> {
        let result = run(self);
        if result.is_err() {
            self.discard();
        }
        result
    }

    /// A system for `spec`, initialized at `start` with its outputs read.
    pub fn prepare(
        &mut self,
        spec: &SystemSpec,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<&mut System> {
        let times = (start, stop, tolerance);
        let reusable = self
            .current
            .as_ref()
            .is_some_and(|w| w.times == times && same_shape(&w.spec, spec));
        if !reusable {
            self.current = None;
            let mut system = System::instantiate(spec, start, stop, tolerance)?;
            system.initialize()?;
            let states = system.instances.iter_mut().map(snapshot).collect();
            self.current = Some(Warm {
                spec: spec.clone(),
                times,
                system,
                states,
            });
        } else if let Some(warm) = self.current.as_mut() {
            let result = warm.refit(spec, start, stop, tolerance);
            if let Err(e) = result {
                self.current = None;
                return Err(e);
            }
        }
        match self.current.as_mut() {
            Some(warm) => Ok(&mut warm.system),
            None => Err(Error::config(&spec.context, "no system could be prepared")),
        }
    }
}

impl Warm {
    fn refit(
        &mut self,
        spec: &SystemSpec,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<()> {
        for i in 0..spec.instances.len() {
            let unchanged = spec.instances[i] == self.spec.instances[i];
            if unchanged {
                if let Some(state) = &self.states[i] {
                    self.system.instances[i].set_fmu_state(state)?;
                    continue;
                }
            }
            if let Some(old) = self.states[i].take() {
                let _ = self.system.instances[i].free_fmu_state(old);
            }
            let mut fresh = new_instance(spec, &spec.instances[i], start, stop, tolerance)?;
            fresh.enter_initialization_mode()?;
            fresh.exit_initialization_mode()?;
            self.states[i] = snapshot(&mut fresh);
            self.system.instances[i] = fresh;
            self.spec.instances[i] = spec.instances[i].clone();
        }
        self.spec.context = spec.context.clone();
        self.system.context = spec.context.clone();
        self.system.refresh_outputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(slots: &[usize]) -> Inputs<f64> {
        let mut inputs = Inputs::default();
        for (k, &slot) in slots.iter().enumerate() {
            inputs.push(10 + k as u32, slot);
        }
        inputs
    }

    #[test]
    fn inputs_pass_a_run_of_slots_straight_and_gather_the_others() {
        let buffer = [0.5, 1.5, 2.5, 3.5, 4.5, 5.5];
        for (slots, run) in [
            (&[3][..], Some(3..4)),
            (&[3, 4, 5][..], Some(3..6)),
            (&[3, 5][..], None),
            (&[4, 3][..], None),
            (&[2, 2][..], None),
        ] {
            let mut inputs = inputs(slots);
            assert_eq!(inputs.run, run, "{slots:?}");
            let (vrs, values) = inputs.take(&buffer);
            let expected: Vec<f64> = slots.iter().map(|&s| buffer[s]).collect();
            assert_eq!(values, &expected[..], "{slots:?}");
            assert_eq!(vrs, &(10..10 + slots.len() as u32).collect::<Vec<_>>()[..]);
        }
    }
}
