//! A system before it is instantiated: instances, connections, probes, ordering;
//! and the checks of names, types and causalities.

use super::value::Value;
use crate::error::{Error, Result};
use crate::fmi::{suggestions, Causality, Fmu, InstanceOptions, VarInfo, Variability, WireType};

/// The order of a macro step (see the [module documentation](crate::master)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ordering {
    /// Each instance steps with the latest outputs of those before it.
    #[default]
    GaussSeidel,
    /// Every instance steps with the outputs at the start of the step.
    Jacobi,
}

impl Ordering {
    /// The name scenario files and SSP annotations use.
    pub fn name(self) -> &'static str {
        match self {
            Ordering::GaussSeidel => "gauss-seidel",
            Ordering::Jacobi => "jacobi",
        }
    }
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

/// One instance of a system.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceSpec {
    /// The instance's name, the prefix of its variables (`plant` in `plant.y`).
    pub name: String,
    /// The FMU it is an instance of.
    pub fmu: Fmu,
    /// `(variable name, value)`, set after `fmi2SetupExperiment`.
    pub start_values: Vec<(String, Value)>,
}

/// A whole system, before it is instantiated.
#[derive(Clone, Debug)]
pub struct SystemSpec {
    /// Where the spec came from, for messages (a scenario path, "simulate", ...).
    pub context: String,
    /// The instances, in stepping order.
    pub instances: Vec<InstanceSpec>,
    /// `("plant.ym", "controller.ym")`: output -> input.
    pub connections: Vec<(String, String)>,
    /// Variables read after every step (besides connected outputs), e.g. `plant.y`.
    pub probes: Vec<String>,
    /// How a macro step orders the instances.
    pub ordering: Ordering,
    /// How every instance is created.
    pub options: InstanceOptions,
}

/// `value` coerced to `var`'s type as start value `name` of `inst`.
pub(super) fn start_value(
    context: &str,
    inst: &InstanceSpec,
    name: &str,
    var: &VarInfo,
    value: &Value,
) -> Result<Value> {
    value
        .clone()
        .coerce(var)
        .map_err(|message| Error::Variable {
            context: format!("{context}: start value {}.{name}", inst.name),
            message,
        })
}

/// Can `var` be given a start value? Constants never; outputs, calculated
/// parameters and the independent variable are computed by the FMU, which
/// refuses `fmi2Set...` on them.
pub(crate) fn settable(var: &VarInfo) -> std::result::Result<(), String> {
    if var.variability == Variability::Constant {
        return Err("the variable is a constant and cannot be set".to_owned());
    }
    let computed = match var.causality {
        Causality::Output => "an output",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Independent => "the independent variable",
        Causality::Parameter | Causality::Input | Causality::Local => return Ok(()),
    };
    Err(format!(
        "the variable is {computed}, computed by the FMU, and cannot be given a start value"
    ))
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

    /// Do all FMUs accept a communication step that changes between steps?
    pub fn can_vary_step(&self) -> bool {
        self.instances
            .iter()
            .all(|i| i.fmu.description().can_handle_variable_step)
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
                if let Err(message) = settable(var) {
                    return Err(Error::Variable {
                        context: format!("{}: start value {}.{name}", self.context, inst.name),
                        message,
                    });
                }
                start_value(&self.context, inst, name, var, value)?;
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
