//! An instantiated system and its macro step.

use super::plan::{Layout, Plan, Probe};
use super::spec::start_value;
use super::value::apply_values;
use super::{InstanceSpec, Ordering, SystemSpec};
use crate::error::{Error, Result};
use crate::fmi::{suggestions, DataCalls, Exchange, Instance, StepOutcome, WireType};

/// An instantiated, connected system.
pub struct System {
    pub(super) context: String,
    pub(super) instances: Vec<Instance>,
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
pub(super) fn new_instance(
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
        let value = start_value(&spec.context, inst, name, var, value)?;
        values.push((var, value));
    }
    apply_values(&mut instance, &values)?;
    Ok(instance)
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
        let layout = Layout::of(spec)?;
        let mut instances = Vec::with_capacity(spec.instances.len());
        for inst in &spec.instances {
            instances.push(new_instance(spec, inst, start, stop, tolerance)?);
        }
        Ok(System {
            context: spec.context.clone(),
            instances,
            names: spec.instances.iter().map(|i| i.name.clone()).collect(),
            plans: layout.plans,
            reals: vec![0.0; layout.reals],
            ints: vec![0; layout.ints],
            bools: vec![0; layout.bools],
            probes: layout.probes,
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

    /// Where the spec came from, for messages.
    pub fn context(&self) -> &str {
        &self.context
    }

    /// The instances, in stepping order.
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The instances, for calls the master does not make.
    pub fn instances_mut(&mut self) -> &mut [Instance] {
        &mut self.instances
    }

    /// The instances' names, in stepping order.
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

    /// A probe's latest value as a real (integers and Booleans converted).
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

    /// A probe's latest value as a Boolean (non-zero is true).
    #[inline]
    pub fn boolean(&self, probe: Probe) -> bool {
        self.real(probe) != 0.0
    }

    /// The exchange of instance `i` in a macro step: `step` sets its inputs
    /// and steps it, `read` reads its outputs.
    #[inline(always)]
    fn exchange(&mut self, i: usize, step: Option<(f64, f64)>, read: bool) -> Result<StepOutcome> {
        let exchange = InstanceExchange {
            plan: &mut self.plans[i],
            reals: &mut self.reals,
            ints: &mut self.ints,
            bools: &mut self.bools,
            step,
            read,
        };
        self.instances[i].exchange(exchange)
    }

    #[inline(always)]
    fn get_outputs(&mut self, i: usize) -> Result<()> {
        self.exchange(i, None, true).map(|_| ())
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
                    let outcome = self.exchange(i, Some((t, h)), true)?;
                    if outcome != StepOutcome::Completed {
                        return self.ended(i..i + 1, outcome);
                    }
                }
            }
            Ordering::Jacobi => {
                for i in 0..n {
                    let outcome = self.exchange(i, Some((t, h)), false)?;
                    if outcome != StepOutcome::Completed {
                        return self.ended(0..i + 1, outcome);
                    }
                }
                for i in 0..n {
                    self.get_outputs(i)?;
                }
            }
        }
        Ok(StepOutcome::Completed)
    }

    /// An FMU ended the simulation: the instances that took the step give their
    /// outputs after it, so that the last row holds the values the step ended
    /// with (as fmusim records them).
    #[cold]
    #[inline(never)]
    fn ended(
        &mut self,
        stepped: std::ops::Range<usize>,
        outcome: StepOutcome,
    ) -> Result<StepOutcome> {
        for i in stepped {
            self.get_outputs(i)?;
        }
        Ok(outcome)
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

/// What one instance exchanges in a macro step, over the system's value
/// buffers.
struct InstanceExchange<'a> {
    plan: &'a mut Plan,
    reals: &'a mut [f64],
    ints: &'a mut [i32],
    bools: &'a mut [i32],
    /// Set the inputs and step from `t` by `h`.
    step: Option<(f64, f64)>,
    /// Read the outputs (after the step, if it completed).
    read: bool,
}

impl Exchange for InstanceExchange<'_> {
    type Output = Result<StepOutcome>;

    #[inline(always)]
    fn run<I: DataCalls>(self, instance: &mut I) -> Result<StepOutcome> {
        let plan = self.plan;
        if let Some((t, h)) = self.step {
            if !plan.real_in.vrs.is_empty() {
                let (vrs, values) = plan.real_in.take(self.reals);
                instance.set_real(vrs, values)?;
            }
            if plan.discrete {
                if !plan.int_in.vrs.is_empty() {
                    let (vrs, values) = plan.int_in.take(self.ints);
                    instance.set_integer(vrs, values)?;
                }
                if !plan.bool_in.vrs.is_empty() {
                    let (vrs, values) = plan.bool_in.take(self.bools);
                    instance.set_boolean(vrs, values)?;
                }
            }
            let outcome = instance.do_step_at(t, h)?;
            if outcome != StepOutcome::Completed {
                return Ok(outcome);
            }
        }
        if self.read {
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
        }
        Ok(StepOutcome::Completed)
    }
}
