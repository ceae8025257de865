//! Reading an FMI 3.0 description: the element tree into [`ModelDescription`]
//! with the helpers the FMI 2.0 reader uses, then the checks that need the
//! whole description (unique names and value references, references that
//! resolve), each located at the element it is about.

use std::collections::HashMap;
use std::str::FromStr;

use super::types::*;
use crate::read::{with_tree, Mapper, Value};
use crate::xml::Element;
use crate::Error;

pub(crate) fn read(xml: &str) -> Result<ModelDescription, Error> {
    with_tree(xml, |m, root| {
        let mut nodes = Nodes::default();
        let md = Reader { m }.model_description(root, &mut nodes)?;
        Checker {
            m,
            md: &md,
            nodes: &nodes,
        }
        .check()?;
        Ok(md)
    })
}

/// The element each read item came from, so that the checks can point at it.
#[derive(Default)]
struct Nodes<'n> {
    units: Vec<&'n Element>,
    types: Vec<&'n Element>,
    variables: Vec<&'n Element>,
    /// Per list of the model structure, in [`STRUCTURE`] order.
    unknowns: [Vec<&'n Element>; 5],
}

/// The elements of the model structure, one list each.
const STRUCTURE: [&str; 5] = [
    "Output",
    "ContinuousStateDerivative",
    "ClockedState",
    "InitialUnknown",
    "EventIndicator",
];

/// Binary start values: `xs:hexBinary`, two hexadecimal digits a byte.
struct Hex(Vec<u8>);

impl Value for Hex {
    const WHAT: &'static str = "hexadecimal bytes (two digits each)";
    fn parse(text: &str) -> Option<Self> {
        let digits = text.trim().as_bytes();
        if digits.len() % 2 != 0 || !digits.iter().all(u8::is_ascii_hexdigit) {
            return None;
        }
        digits
            .chunks(2)
            .map(|pair| u8::from_str_radix(std::str::from_utf8(pair).ok()?, 16).ok())
            .collect::<Option<Vec<u8>>>()
            .map(Hex)
    }
}

/// A String start value: any text.
struct Text(String);

impl Value for Text {
    const WHAT: &'static str = "a string";
    fn parse(text: &str) -> Option<Self> {
        Some(Text(text.to_owned()))
    }
}

struct Reader<'a> {
    m: &'a Mapper<'a>,
}

impl<'a> Reader<'a> {
    fn model_description<'n>(
        &self,
        root: &'n Element,
        nodes: &mut Nodes<'n>,
    ) -> Result<ModelDescription, Error> {
        let m = self.m;
        let el = "fmiModelDescription";
        let fmi_version = m.fmi_version(
            root,
            |v| v.starts_with("3."),
            "this reader reads FMI 3.0 (fmiVersion=\"3.0\")",
        )?;
        let model_name = m.required(el, root, "modelName")?.to_owned();
        let instantiation_token = match m.attr(root, "instantiationToken") {
            Some(token) => token.to_owned(),
            // FMI 2.0 calls it `guid`: say so, for the description that says 3.0 but is 2.0.
            None if m.attr(root, "guid").is_some() => {
                return Err(m.err(
                    el,
                    root,
                    "attribute \"instantiationToken\" is missing, and \"guid\", its FMI 2.0 name, is there: an FMI 2.0 description that says fmiVersion=\"3.0\"?",
                ))
            }
            None => m.required(el, root, "instantiationToken")?.to_owned(),
        };
        let model_exchange = match m.single(root, "ModelExchange")? {
            Some(n) => Some(ModelExchange {
                interface: self.interface("ModelExchange", n)?,
                needs_completed_integrator_step: m.flag(
                    "ModelExchange",
                    n,
                    "needsCompletedIntegratorStep",
                )?,
                provides_evaluate_discrete_states: m.flag(
                    "ModelExchange",
                    n,
                    "providesEvaluateDiscreteStates",
                )?,
            }),
            None => None,
        };
        let co_simulation = match m.single(root, "CoSimulation")? {
            Some(n) => Some(self.co_simulation(n)?),
            None => None,
        };
        let scheduled_execution = match m.single(root, "ScheduledExecution")? {
            Some(n) => Some(ScheduledExecution {
                interface: self.interface("ScheduledExecution", n)?,
            }),
            None => None,
        };

        let mut unit_definitions = Vec::new();
        if let Some(defs) = m.single(root, "UnitDefinitions")? {
            for (i, n) in m.children(defs, "Unit").enumerate() {
                unit_definitions.push(self.unit(n, i + 1)?);
                nodes.units.push(n);
            }
        }
        let mut type_definitions = Vec::new();
        if let Some(defs) = m.single(root, "TypeDefinitions")? {
            for (i, n) in defs.children.iter().enumerate() {
                type_definitions.push(self.type_definition(n, i + 1)?);
                nodes.types.push(n);
            }
        }
        let mut model_variables = Vec::new();
        if let Some(vars) = m.single(root, "ModelVariables")? {
            for (i, n) in vars.children.iter().enumerate() {
                model_variables.push(self.variable(n, i + 1)?);
                nodes.variables.push(n);
            }
        }
        let mut model_structure = ModelStructure::default();
        if let Some(s) = m.single(root, "ModelStructure")? {
            let lists = [
                &mut model_structure.outputs,
                &mut model_structure.continuous_state_derivatives,
                &mut model_structure.clocked_states,
                &mut model_structure.initial_unknowns,
                &mut model_structure.event_indicators,
            ];
            for ((name, list), list_nodes) in STRUCTURE.iter().zip(lists).zip(&mut nodes.unknowns) {
                for (i, u) in m.children(s, name).enumerate() {
                    list.push(self.unknown(&format!("ModelStructure/{name}[{}]", i + 1), u)?);
                    list_nodes.push(u);
                }
            }
        }

        Ok(ModelDescription {
            fmi_version,
            model_name,
            instantiation_token,
            description: m.string(root, "description"),
            author: m.string(root, "author"),
            version: m.string(root, "version"),
            copyright: m.string(root, "copyright"),
            license: m.string(root, "license"),
            generation_tool: m.string(root, "generationTool"),
            generation_date_and_time: m.string(root, "generationDateAndTime"),
            variable_naming_convention: m.string(root, "variableNamingConvention"),
            model_exchange,
            co_simulation,
            scheduled_execution,
            unit_definitions,
            type_definitions,
            log_categories: m.log_categories(root)?,
            default_experiment: m.default_experiment(root)?,
            model_variables,
            model_structure,
        })
    }

    fn interface(&self, e: &str, n: &Element) -> Result<Interface, Error> {
        let m = self.m;
        Ok(Interface {
            model_identifier: m.required(e, n, "modelIdentifier")?.to_owned(),
            needs_execution_tool: m.flag(e, n, "needsExecutionTool")?,
            can_be_instantiated_only_once_per_process: m.flag(
                e,
                n,
                "canBeInstantiatedOnlyOncePerProcess",
            )?,
            can_get_and_set_fmu_state: m.flag(e, n, "canGetAndSetFMUState")?,
            can_serialize_fmu_state: m.flag(e, n, "canSerializeFMUState")?,
            provides_directional_derivatives: m.flag(e, n, "providesDirectionalDerivatives")?,
            provides_adjoint_derivatives: m.flag(e, n, "providesAdjointDerivatives")?,
            provides_per_element_dependencies: m.flag(e, n, "providesPerElementDependencies")?,
        })
    }

    fn co_simulation(&self, n: &Element) -> Result<CoSimulation, Error> {
        let (m, e) = (self.m, "CoSimulation");
        Ok(CoSimulation {
            interface: self.interface(e, n)?,
            can_handle_variable_communication_step_size: m.flag(
                e,
                n,
                "canHandleVariableCommunicationStepSize",
            )?,
            fixed_internal_step_size: m.f64(e, n, "fixedInternalStepSize")?,
            max_output_derivative_order: m.u32(e, n, "maxOutputDerivativeOrder")?.unwrap_or(0),
            recommended_intermediate_input_smoothness: m
                .i32(e, n, "recommendedIntermediateInputSmoothness")?
                .unwrap_or(0),
            provides_intermediate_update: m.flag(e, n, "providesIntermediateUpdate")?,
            might_return_early_from_do_step: m.flag(e, n, "mightReturnEarlyFromDoStep")?,
            can_return_early_after_intermediate_update: m.flag(
                e,
                n,
                "canReturnEarlyAfterIntermediateUpdate",
            )?,
            has_event_mode: m.flag(e, n, "hasEventMode")?,
            provides_evaluate_discrete_states: m.flag(e, n, "providesEvaluateDiscreteStates")?,
        })
    }

    fn unit(&self, n: &Element, position: usize) -> Result<Unit, Error> {
        let m = self.m;
        let name = m
            .required(&format!("UnitDefinitions/Unit[{position}]"), n, "name")?
            .to_owned();
        let e = format!("Unit \"{name}\"");
        let mut display_units = Vec::new();
        for (i, d) in m.children(n, "DisplayUnit").enumerate() {
            let de = format!("{e}/DisplayUnit[{}]", i + 1);
            display_units.push(DisplayUnit {
                name: m.required(&de, d, "name")?.to_owned(),
                factor: m.f64(&de, d, "factor")?.unwrap_or(1.0),
                offset: m.f64(&de, d, "offset")?.unwrap_or(0.0),
                inverse: m.flag(&de, d, "inverse")?,
            });
        }
        Ok(Unit {
            base_unit: m.base_unit(&e, n)?,
            display_units,
            name,
        })
    }

    fn float<T: Value>(&self, e: &str, n: &Element) -> Result<FloatAttributes<T>, Error> {
        let m = self.m;
        Ok(FloatAttributes {
            quantity: m.string(n, "quantity"),
            unit: m.string(n, "unit"),
            display_unit: m.string(n, "displayUnit"),
            relative_quantity: m.bool(e, n, "relativeQuantity")?,
            unbounded: m.bool(e, n, "unbounded")?,
            min: m.value(e, n, "min")?,
            max: m.value(e, n, "max")?,
            nominal: m.value(e, n, "nominal")?,
        })
    }

    fn int<T: Value>(&self, e: &str, n: &Element) -> Result<IntAttributes<T>, Error> {
        let m = self.m;
        Ok(IntAttributes {
            quantity: m.string(n, "quantity"),
            min: m.value(e, n, "min")?,
            max: m.value(e, n, "max")?,
        })
    }

    fn binary(&self, e: &str, n: &Element) -> Result<BinaryAttributes, Error> {
        Ok(BinaryAttributes {
            mime_type: self.m.string(n, "mimeType"),
            max_size: self.m.u32(e, n, "maxSize")?,
        })
    }

    fn clock(&self, e: &str, n: &Element) -> Result<ClockAttributes, Error> {
        let m = self.m;
        Ok(ClockAttributes {
            can_be_deactivated: m.flag(e, n, "canBeDeactivated")?,
            priority: m.u32(e, n, "priority")?,
            interval_variability: m.enumerated(e, n, "intervalVariability")?,
            interval_decimal: m.value(e, n, "intervalDecimal")?,
            shift_decimal: m.value(e, n, "shiftDecimal")?,
            supports_fraction: m.flag(e, n, "supportsFraction")?,
            resolution: m.value(e, n, "resolution")?,
            interval_counter: m.value(e, n, "intervalCounter")?,
            shift_counter: m.value(e, n, "shiftCounter")?,
        })
    }

    fn type_definition(&self, n: &Element, position: usize) -> Result<TypeDefinition, Error> {
        let m = self.m;
        let name = m
            .required(
                &format!("TypeDefinitions/{}[{position}]", n.name),
                n,
                "name",
            )?
            .to_owned();
        let e = format!("{} \"{name}\"", n.name);
        let e = e.as_str();
        let kind = match n.name.as_str() {
            "Float32Type" => TypeKind::Float32(self.float(e, n)?),
            "Float64Type" => TypeKind::Float64(self.float(e, n)?),
            "Int8Type" => TypeKind::Int8(self.int(e, n)?),
            "UInt8Type" => TypeKind::UInt8(self.int(e, n)?),
            "Int16Type" => TypeKind::Int16(self.int(e, n)?),
            "UInt16Type" => TypeKind::UInt16(self.int(e, n)?),
            "Int32Type" => TypeKind::Int32(self.int(e, n)?),
            "UInt32Type" => TypeKind::UInt32(self.int(e, n)?),
            "Int64Type" => TypeKind::Int64(self.int(e, n)?),
            "UInt64Type" => TypeKind::UInt64(self.int(e, n)?),
            "BooleanType" => TypeKind::Boolean,
            "StringType" => TypeKind::String,
            "BinaryType" => TypeKind::Binary(self.binary(e, n)?),
            "EnumerationType" => TypeKind::Enumeration {
                quantity: m.string(n, "quantity"),
                items: m.enumeration_items(e, n, |name, value, description| EnumerationItem {
                    name,
                    value,
                    description,
                })?,
            },
            "ClockType" => TypeKind::Clock(self.clock(e, n)?),
            other => {
                return Err(m.err(e, n, format!("<{other}> is not an FMI 3.0 type definition")))
            }
        };
        Ok(TypeDefinition {
            description: m.string(n, "description"),
            kind,
            name,
        })
    }

    /// The `start` attribute: one value, or for an array a whitespace-separated list.
    fn start<T: Value>(&self, e: &str, n: &Element, array: bool) -> Result<Vec<T>, Error> {
        let m = self.m;
        if !array {
            return Ok(m.value(e, n, "start")?.into_iter().collect());
        }
        Ok(m.list(e, n, "start", |s| {
            T::parse(s).ok_or_else(|| format!("\"{s}\" is not {}", T::WHAT))
        })?
        .unwrap_or_default())
    }

    /// The `Start` child elements of a String or Binary variable: one for a scalar,
    /// one per element for an array.
    fn start_elements<T: Value>(&self, e: &str, n: &Element, array: bool) -> Result<Vec<T>, Error> {
        let m = self.m;
        let mut values = Vec::new();
        for (i, s) in m.children(n, "Start").enumerate() {
            let se = format!("{e}/Start[{}]", i + 1);
            if i == 1 && !array {
                return Err(m.err(&se, s, "a scalar variable has one <Start> at most"));
            }
            values.push(m.required_value(&se, s, "value")?);
        }
        Ok(values)
    }

    fn float_var<T: Value>(&self, e: &str, n: &Element, array: bool) -> Result<FloatVar<T>, Error> {
        Ok(FloatVar {
            attributes: self.float(e, n)?,
            start: self.start(e, n, array)?,
            derivative: self.m.u32(e, n, "derivative")?,
            reinit: self.m.flag(e, n, "reinit")?,
        })
    }

    fn int_var<T: Value>(&self, e: &str, n: &Element, array: bool) -> Result<IntVar<T>, Error> {
        Ok(IntVar {
            attributes: self.int(e, n)?,
            start: self.start(e, n, array)?,
        })
    }

    fn variable(&self, n: &Element, position: usize) -> Result<Variable, Error> {
        let m = self.m;
        let name = m
            .required(
                &format!("ModelVariables/{} (variable {position})", n.name),
                n,
                "name",
            )?
            .to_owned();
        let e = format!("{} \"{name}\"", n.name);
        let e = e.as_str();
        let value_reference = m.required_value(e, n, "valueReference")?;
        let mut dimensions = Vec::new();
        for (i, d) in m.children(n, "Dimension").enumerate() {
            let de = format!("{e}/Dimension[{}]", i + 1);
            dimensions.push(
                match (m.value(&de, d, "start")?, m.u32(&de, d, "valueReference")?) {
                    (Some(size), None) => Dimension::Fixed(size),
                    (None, Some(vr)) => Dimension::Parameter(vr),
                    _ => {
                        return Err(m.err(
                            &de,
                            d,
                            "needs exactly one of the attributes \"start\" and \"valueReference\"",
                        ))
                    }
                },
            );
        }
        let array = !dimensions.is_empty();
        let kind = match n.name.as_str() {
            "Float32" => VariableKind::Float32(self.float_var(e, n, array)?),
            "Float64" => VariableKind::Float64(self.float_var(e, n, array)?),
            "Int8" => VariableKind::Int8(self.int_var(e, n, array)?),
            "UInt8" => VariableKind::UInt8(self.int_var(e, n, array)?),
            "Int16" => VariableKind::Int16(self.int_var(e, n, array)?),
            "UInt16" => VariableKind::UInt16(self.int_var(e, n, array)?),
            "Int32" => VariableKind::Int32(self.int_var(e, n, array)?),
            "UInt32" => VariableKind::UInt32(self.int_var(e, n, array)?),
            "Int64" => VariableKind::Int64(self.int_var(e, n, array)?),
            "UInt64" => VariableKind::UInt64(self.int_var(e, n, array)?),
            "Boolean" => VariableKind::Boolean(Start {
                start: self.start(e, n, array)?,
            }),
            "String" => VariableKind::String(Start {
                start: self
                    .start_elements::<Text>(e, n, array)?
                    .into_iter()
                    .map(|t| t.0)
                    .collect(),
            }),
            "Binary" => VariableKind::Binary(BinaryVar {
                attributes: self.binary(e, n)?,
                start: self
                    .start_elements::<Hex>(e, n, array)?
                    .into_iter()
                    .map(|h| h.0)
                    .collect(),
            }),
            "Enumeration" => {
                m.required(e, n, "declaredType")?;
                VariableKind::Enumeration(EnumerationVar {
                    quantity: m.string(n, "quantity"),
                    min: m.value(e, n, "min")?,
                    max: m.value(e, n, "max")?,
                    start: self.start(e, n, array)?,
                })
            }
            "Clock" => VariableKind::Clock(self.clock(e, n)?),
            other => return Err(m.err(e, n, format!("<{other}> is not an FMI 3.0 variable type"))),
        };
        let mut aliases = Vec::new();
        for (i, a) in m.children(n, "Alias").enumerate() {
            let ae = format!("{e}/Alias[{}]", i + 1);
            aliases.push(Alias {
                name: m.required(&ae, a, "name")?.to_owned(),
                description: m.string(a, "description"),
                display_unit: m.string(a, "displayUnit"),
            });
        }
        Ok(Variable {
            value_reference,
            description: m.string(n, "description"),
            causality: m.enumerated(e, n, "causality")?.unwrap_or_default(),
            variability: m.enumerated(e, n, "variability")?,
            initial: m.enumerated(e, n, "initial")?,
            can_handle_multiple_set_per_time_instant: m.bool(
                e,
                n,
                "canHandleMultipleSetPerTimeInstant",
            )?,
            intermediate_update: m.flag(e, n, "intermediateUpdate")?,
            previous: m.u32(e, n, "previous")?,
            clocks: m.list(e, n, "clocks", vr_item)?,
            declared_type: m.string(n, "declaredType"),
            dimensions,
            aliases,
            kind,
            name,
        })
    }

    fn unknown(&self, e: &str, u: &Element) -> Result<Unknown, Error> {
        let m = self.m;
        Ok(Unknown {
            value_reference: m.required_value(e, u, "valueReference")?,
            dependencies: m.list(e, u, "dependencies", vr_item)?,
            dependencies_kind: m.list(e, u, "dependenciesKind", DependencyKind::from_str)?,
        })
    }
}

/// One entry of a list of value references.
fn vr_item(s: &str) -> Result<u32, String> {
    s.parse()
        .map_err(|_| format!("\"{s}\" is not a value reference"))
}

/// The checks over the whole description, each error at its element.
struct Checker<'a> {
    m: &'a Mapper<'a>,
    md: &'a ModelDescription,
    nodes: &'a Nodes<'a>,
}

fn var_element(v: &Variable) -> String {
    format!("{} \"{}\"", v.kind.type_name(), v.name)
}

impl Checker<'_> {
    fn check(&self) -> Result<(), Error> {
        let md = self.md;
        let m = self.m;
        let by_vr = self.unique_variables()?;
        self.unique("Unit", &md.unit_definitions, &self.nodes.units, |u| {
            u.name.as_str()
        })?;
        self.unique("type", &md.type_definitions, &self.nodes.types, |t| {
            t.name.as_str()
        })?;
        for (t, n) in md.type_definitions.iter().zip(&self.nodes.types) {
            let e = format!("{}Type \"{}\"", t.kind.type_name(), t.name);
            if let Some((unit, display_unit)) = float_units(&t.kind) {
                self.unit_ref(&e, n, unit, display_unit)?;
            }
        }
        let variable_at = |vr: u32| by_vr.get(&vr).map(|&i| &md.model_variables[i]);
        for (v, n) in md.model_variables.iter().zip(&self.nodes.variables) {
            let e = var_element(v);
            let e = e.as_str();
            let declared = match &v.declared_type {
                None => None,
                Some(name) => {
                    let t = md.type_definition(name).ok_or_else(|| {
                        m.attr_err(
                            e,
                            n,
                            "declaredType",
                            format!("declaredType \"{name}\" is not defined in TypeDefinitions"),
                        )
                    })?;
                    if t.kind.type_name() != v.kind.type_name() {
                        return Err(m.attr_err(
                            e,
                            n,
                            "declaredType",
                            format!(
                                "declaredType \"{name}\" is a {}Type, not a {}Type",
                                t.kind.type_name(),
                                v.kind.type_name()
                            ),
                        ));
                    }
                    Some(t)
                }
            };
            if let Some((unit, display_unit)) = float_var_units(&v.kind) {
                let inherited = declared
                    .and_then(|t| float_units(&t.kind))
                    .and_then(|u| u.0);
                self.unit_ref(e, n, unit.or(inherited), display_unit)?;
            }
            let refers =
                |key: &str, vr: u32, what: &str, ok: &dyn Fn(&Variable) -> bool| match variable_at(
                    vr,
                ) {
                    Some(target) if ok(target) => Ok(()),
                    Some(target) => Err(m.attr_err(
                        e,
                        n,
                        key,
                        format!("{key} {vr} is {}, which is not {what}", var_element(target)),
                    )),
                    None => Err(m.attr_err(
                        e,
                        n,
                        key,
                        format!("{key} {vr} is the value reference of no variable"),
                    )),
                };
            if let Some(d) = derivative(&v.kind) {
                refers("derivative", d, "a float variable", &|t| {
                    matches!(t.kind, VariableKind::Float32(_) | VariableKind::Float64(_))
                })?;
            }
            if let Some(p) = v.previous {
                refers("previous", p, "a variable", &|_| true)?;
            }
            for &c in v.clocks.iter().flatten() {
                refers("clocks", c, "a Clock", &|t| {
                    matches!(t.kind, VariableKind::Clock(_))
                })?;
            }
            let mut size = Some(1u128);
            for (i, d) in v.dimensions.iter().enumerate() {
                let n = n.children_named("Dimension").nth(i).unwrap_or(n);
                let de = format!("{e}/Dimension[{}]", i + 1);
                let this = match *d {
                    Dimension::Fixed(k) => Some(k),
                    Dimension::Parameter(vr) => match variable_at(vr) {
                        Some(Variable {
                            causality: Causality::StructuralParameter,
                            kind: VariableKind::UInt64(p),
                            dimensions,
                            ..
                        }) if dimensions.is_empty() => p.start.first().copied(),
                        Some(t) => return Err(m.attr_err(&de, n, "valueReference", format!("valueReference {vr} is {}, which is not a scalar UInt64 with causality=\"structuralParameter\"", var_element(t)))),
                        None => return Err(m.attr_err(&de, n, "valueReference", format!("valueReference {vr} is the value reference of no variable"))),
                    },
                };
                size = size
                    .zip(this)
                    .and_then(|(a, b)| a.checked_mul(u128::from(b)));
            }
            let starts = v.kind.start_len();
            if let Some(size) = size.filter(|_| starts > 0) {
                if u128::try_from(starts).ok() != Some(size) {
                    return Err(m.attr_err(
                        e,
                        n,
                        "start",
                        format!(
                            "has {starts} start values, but its dimensions give {size} elements"
                        ),
                    ));
                }
            }
        }
        self.structure(&variable_at)
    }

    /// Names (aliases included) and value references that occur once.
    fn unique_variables(&self) -> Result<HashMap<u32, usize>, Error> {
        let m = self.m;
        let mut names: HashMap<&str, &Element> = HashMap::new();
        let mut by_vr: HashMap<u32, usize> = HashMap::new();
        for (i, (v, n)) in self
            .md
            .model_variables
            .iter()
            .zip(&self.nodes.variables)
            .enumerate()
        {
            for name in std::iter::once(&v.name).chain(v.aliases.iter().map(|a| &a.name)) {
                if let Some(first) = names.insert(name, n) {
                    return Err(m.err(
                        &var_element(v),
                        n,
                        format!(
                            "variable name \"{name}\" is not unique (also at {})",
                            m.p.at(first.pos)
                        ),
                    ));
                }
            }
            if let Some(first) = by_vr.insert(v.value_reference, i) {
                return Err(m.attr_err(
                    &var_element(v),
                    n,
                    "valueReference",
                    format!(
                        "value reference {} is also that of {}",
                        v.value_reference,
                        var_element(&self.md.model_variables[first])
                    ),
                ));
            }
        }
        Ok(by_vr)
    }

    /// Names that occur once among `items`.
    fn unique<T>(
        &self,
        what: &str,
        items: &[T],
        nodes: &[&Element],
        name: impl Fn(&T) -> &str,
    ) -> Result<(), Error> {
        let mut seen: HashMap<&str, &Element> = HashMap::new();
        for (item, n) in items.iter().zip(nodes) {
            if let Some(first) = seen.insert(name(item), n) {
                return Err(self.m.err(
                    &format!("{} \"{}\"", n.name, name(item)),
                    n,
                    format!(
                        "{what} name \"{}\" is defined more than once (also at {})",
                        name(item),
                        self.m.p.at(first.pos)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A unit and display unit named by a float type or variable are defined.
    fn unit_ref(
        &self,
        e: &str,
        n: &Element,
        unit: Option<&str>,
        display_unit: Option<&str>,
    ) -> Result<(), Error> {
        let m = self.m;
        let defined = match unit {
            None => None,
            Some(u) => Some(self.md.unit(u).ok_or_else(|| {
                m.attr_err(
                    e,
                    n,
                    "unit",
                    format!("unit \"{u}\" is not defined in UnitDefinitions"),
                )
            })?),
        };
        match (display_unit, defined) {
            (Some(d), None) => Err(m.attr_err(
                e,
                n,
                "displayUnit",
                format!("displayUnit \"{d}\" is given without a unit"),
            )),
            (Some(d), Some(u)) if !u.display_units.iter().any(|x| x.name == d) => Err(m.attr_err(
                e,
                n,
                "displayUnit",
                format!(
                    "displayUnit \"{d}\" is not a display unit of unit \"{}\"",
                    u.name
                ),
            )),
            _ => Ok(()),
        }
    }

    fn structure<'v>(
        &self,
        variable_at: &dyn Fn(u32) -> Option<&'v Variable>,
    ) -> Result<(), Error> {
        let m = self.m;
        let ms = &self.md.model_structure;
        let lists = [
            &ms.outputs,
            &ms.continuous_state_derivatives,
            &ms.clocked_states,
            &ms.initial_unknowns,
            &ms.event_indicators,
        ];
        for ((name, list), nodes) in STRUCTURE.iter().zip(lists).zip(&self.nodes.unknowns) {
            let mut seen: HashMap<u32, usize> = HashMap::new();
            for (k, (u, n)) in list.iter().zip(nodes).enumerate() {
                let e = format!("ModelStructure/{name}[{}]", k + 1);
                let vr = u.value_reference;
                let Some(v) = variable_at(vr) else {
                    return Err(m.attr_err(
                        &e,
                        n,
                        "valueReference",
                        format!("valueReference {vr} is the value reference of no variable"),
                    ));
                };
                if let Some(first) = seen.insert(vr, k) {
                    return Err(m.err(
                        &e,
                        n,
                        format!(
                            "{} is listed more than once (also {name}[{}])",
                            var_element(v),
                            first + 1
                        ),
                    ));
                }
                let wrong = match *name {
                    "Output" if v.causality != Causality::Output => Some(format!(
                        "whose causality is \"{}\", not \"output\"",
                        v.causality
                    )),
                    "ContinuousStateDerivative" if derivative(&v.kind).is_none() => {
                        Some("which has no derivative attribute".to_owned())
                    }
                    _ => None,
                };
                if let Some(wrong) = wrong {
                    return Err(m.err(&e, n, format!("refers to {}, {wrong}", var_element(v))));
                }
                for &d in u.dependencies.iter().flatten() {
                    if variable_at(d).is_none() {
                        return Err(m.attr_err(
                            &e,
                            n,
                            "dependencies",
                            format!("dependencies names {d}, the value reference of no variable"),
                        ));
                    }
                }
                match (&u.dependencies, &u.dependencies_kind) {
                    (None, Some(_)) => {
                        return Err(m.err(&e, n, "dependenciesKind is given without dependencies"))
                    }
                    (Some(d), Some(k)) if d.len() != k.len() => {
                        return Err(m.err(
                            &e,
                            n,
                            format!(
                                "dependencies has {} entries but dependenciesKind has {}",
                                d.len(),
                                k.len()
                            ),
                        ))
                    }
                    _ => {}
                }
            }
        }
        for (v, n) in self.md.model_variables.iter().zip(&self.nodes.variables) {
            if v.causality == Causality::Output
                && !ms
                    .outputs
                    .iter()
                    .any(|u| u.value_reference == v.value_reference)
            {
                return Err(m.err(
                    &var_element(v),
                    n,
                    "has causality=\"output\" but is not listed as an <Output> of the ModelStructure",
                ));
            }
        }
        Ok(())
    }
}

/// `unit` and `displayUnit` of a float type.
fn float_units(kind: &TypeKind) -> Option<(Option<&str>, Option<&str>)> {
    match kind {
        TypeKind::Float32(a) => Some((a.unit.as_deref(), a.display_unit.as_deref())),
        TypeKind::Float64(a) => Some((a.unit.as_deref(), a.display_unit.as_deref())),
        _ => None,
    }
}

/// `unit` and `displayUnit` of a float variable.
fn float_var_units(kind: &VariableKind) -> Option<(Option<&str>, Option<&str>)> {
    match kind {
        VariableKind::Float32(v) => Some((
            v.attributes.unit.as_deref(),
            v.attributes.display_unit.as_deref(),
        )),
        VariableKind::Float64(v) => Some((
            v.attributes.unit.as_deref(),
            v.attributes.display_unit.as_deref(),
        )),
        _ => None,
    }
}

/// `derivative` of a float variable.
fn derivative(kind: &VariableKind) -> Option<u32> {
    match kind {
        VariableKind::Float32(v) => v.derivative,
        VariableKind::Float64(v) => v.derivative,
        _ => None,
    }
}
