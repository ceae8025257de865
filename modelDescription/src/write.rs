//! Writing: [`ModelDescription`] to indented UTF-8 XML in the FMI 2.0 schema's order.

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::types::*;
use crate::xml::format_double;
use crate::Error;

pub(crate) fn format_list<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    items.iter().map(f).collect::<Vec<_>>().join(" ")
}

/// XML 1.0 cannot carry these characters at all, escaped or not.
fn check_text(element: &str, key: &str, value: &str) -> Result<(), Error> {
    match value
        .chars()
        .find(|&c| matches!(c, '\u{0}'..='\u{8}' | '\u{b}' | '\u{c}' | '\u{e}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}'))
    {
        Some(c) => Err(Error::invalid(
            element,
            format!(
                "attribute \"{key}\" contains the character U+{:04X}, which XML 1.0 cannot represent",
                u32::from(c)
            ),
        )),
        None => Ok(()),
    }
}

/// An element being assembled: its name, its attributes, and where errors point.
pub(crate) struct El {
    start: BytesStart<'static>,
    context: String,
}

impl El {
    pub(crate) fn new(name: &'static str, context: impl Into<String>) -> Self {
        Self {
            start: BytesStart::new(name),
            context: context.into(),
        }
    }

    pub(crate) fn attr(mut self, key: &str, value: &str) -> Result<Self, Error> {
        check_text(&self.context, key, value)?;
        self.start.push_attribute((key, value));
        Ok(self)
    }

    pub(crate) fn opt(self, key: &str, value: Option<&str>) -> Result<Self, Error> {
        match value {
            Some(v) => self.attr(key, v),
            None => Ok(self),
        }
    }

    pub(crate) fn opt_display<T: ToString>(
        self,
        key: &str,
        value: Option<T>,
    ) -> Result<Self, Error> {
        match value {
            Some(v) => self.attr(key, &v.to_string()),
            None => Ok(self),
        }
    }

    pub(crate) fn opt_f64(self, key: &str, value: Option<f64>) -> Result<Self, Error> {
        self.opt_display(key, value.map(format_double))
    }

    /// A boolean whose XML default is `false`: written only when true.
    pub(crate) fn flag(self, key: &str, value: bool) -> Result<Self, Error> {
        if value {
            self.attr(key, "true")
        } else {
            Ok(self)
        }
    }

    /// A number written only when it differs from the XML default.
    pub(crate) fn non_default<T: PartialEq + ToString>(
        self,
        key: &str,
        value: T,
        default: T,
    ) -> Result<Self, Error> {
        if value == default {
            Ok(self)
        } else {
            self.attr(key, &value.to_string())
        }
    }

    fn f64_non_default(self, key: &str, value: f64, default: f64) -> Result<Self, Error> {
        if value.to_bits() == default.to_bits() {
            Ok(self)
        } else {
            self.attr(key, &format_double(value))
        }
    }
}

pub(crate) struct Out {
    w: Writer<Vec<u8>>,
}

pub(crate) fn io(e: std::io::Error) -> Error {
    Error::invalid("fmiModelDescription", format!("writing XML failed: {e}"))
}

impl Out {
    pub(crate) fn empty(&mut self, el: El) -> Result<(), Error> {
        self.w.write_event(Event::Empty(el.start)).map_err(io)
    }

    pub(crate) fn open(&mut self, el: El) -> Result<(), Error> {
        self.w.write_event(Event::Start(el.start)).map_err(io)
    }

    pub(crate) fn close(&mut self, name: &str) -> Result<(), Error> {
        self.w
            .write_event(Event::End(BytesEnd::new(name.to_owned())))
            .map_err(io)
    }

    /// Writes `el` with children, or as an empty element when `children` writes nothing.
    pub(crate) fn element(
        &mut self,
        el: El,
        has_children: bool,
        children: impl FnOnce(&mut Self) -> Result<(), Error>,
    ) -> Result<(), Error> {
        if has_children {
            let name = el.start.name().as_ref().to_owned();
            self.open(el)?;
            children(self)?;
            self.close(&name)
        } else {
            self.empty(el)
        }
    }
}

impl Out {
    /// A document with its XML declaration written.
    pub(crate) fn document() -> Result<Self, Error> {
        let mut out = Out {
            w: Writer::new_with_indent(Vec::new(), b' ', 2),
        };
        out.w
            .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
            .map_err(io)?;
        Ok(out)
    }

    /// The document's text, ending in a newline.
    pub(crate) fn finish(self) -> Result<String, Error> {
        let mut bytes = self.w.into_inner();
        bytes.push(b'\n');
        String::from_utf8(bytes).map_err(|e| {
            Error::invalid(
                "fmiModelDescription",
                format!("written XML is not UTF-8: {e}"),
            )
        })
    }
}

pub(crate) fn write(md: &ModelDescription) -> Result<String, Error> {
    let mut out = Out::document()?;

    let root = El::new("fmiModelDescription", "fmiModelDescription")
        .attr("fmiVersion", &md.fmi_version)?
        .attr("modelName", &md.model_name)?
        .attr("guid", &md.guid)?;
    let root =
        about(root, md)?.opt_display("numberOfEventIndicators", md.number_of_event_indicators)?;
    out.open(root)?;

    if let Some(me) = &md.model_exchange {
        write_model_exchange(&mut out, me)?;
    }
    if let Some(cs) = &md.co_simulation {
        write_co_simulation(&mut out, cs)?;
    }
    write_definitions(&mut out, md, write_simple_type)?;

    // The schema requires the element even when it would be empty.
    out.element(
        El::new("ModelVariables", "ModelVariables"),
        !md.model_variables.is_empty(),
        |out| {
            for v in &md.model_variables {
                write_variable(out, v)?;
            }
            Ok(())
        },
    )?;

    let ms = &md.model_structure;
    let any =
        !(ms.outputs.is_empty() && ms.derivatives.is_empty() && ms.initial_unknowns.is_empty());
    out.element(El::new("ModelStructure", "ModelStructure"), any, |out| {
        // An empty list element is invalid against the schema: leave it out.
        for (name, list) in [
            ("Outputs", &ms.outputs),
            ("Derivatives", &ms.derivatives),
            ("InitialUnknowns", &ms.initial_unknowns),
        ] {
            if list.is_empty() {
                continue;
            }
            out.open(El::new(name, format!("ModelStructure/{name}")))?;
            for (i, u) in list.iter().enumerate() {
                write_unknown(out, &format!("ModelStructure/{name}/Unknown[{}]", i + 1), u)?;
            }
            out.close(name)?;
        }
        Ok(())
    })?;

    out.close("fmiModelDescription")?;
    out.finish()
}

fn write_source_files(out: &mut Out, element: &str, files: &[String]) -> Result<(), Error> {
    if files.is_empty() {
        return Ok(());
    }
    out.open(El::new("SourceFiles", format!("{element}/SourceFiles")))?;
    for f in files {
        out.empty(El::new("File", format!("{element}/SourceFiles/File")).attr("name", f)?)?;
    }
    out.close("SourceFiles")
}

fn write_model_exchange(out: &mut Out, me: &ModelExchange) -> Result<(), Error> {
    let el = El::new("ModelExchange", "ModelExchange")
        .attr("modelIdentifier", &me.model_identifier)?
        .flag("needsExecutionTool", me.needs_execution_tool)?
        .flag(
            "completedIntegratorStepNotNeeded",
            me.completed_integrator_step_not_needed,
        )?
        .flag(
            "canBeInstantiatedOnlyOncePerProcess",
            me.can_be_instantiated_only_once_per_process,
        )?
        .flag(
            "canNotUseMemoryManagementFunctions",
            me.can_not_use_memory_management_functions,
        )?
        .flag("canGetAndSetFMUstate", me.can_get_and_set_fmu_state)?
        .flag("canSerializeFMUstate", me.can_serialize_fmu_state)?
        .flag(
            "providesDirectionalDerivative",
            me.provides_directional_derivative,
        )?;
    out.element(el, !me.source_files.is_empty(), |out| {
        write_source_files(out, "ModelExchange", &me.source_files)
    })
}

fn write_co_simulation(out: &mut Out, cs: &CoSimulation) -> Result<(), Error> {
    let el = El::new("CoSimulation", "CoSimulation")
        .attr("modelIdentifier", &cs.model_identifier)?
        .flag("needsExecutionTool", cs.needs_execution_tool)?
        .flag(
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        )?
        .flag("canInterpolateInputs", cs.can_interpolate_inputs)?
        .non_default(
            "maxOutputDerivativeOrder",
            cs.max_output_derivative_order,
            0,
        )?
        .flag("canRunAsynchronuously", cs.can_run_asynchronuously)?
        .flag(
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        )?
        .flag(
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
        )?
        .flag("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)?
        .flag("canSerializeFMUstate", cs.can_serialize_fmu_state)?
        .flag(
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        )?;
    out.element(el, !cs.source_files.is_empty(), |out| {
        write_source_files(out, "CoSimulation", &cs.source_files)
    })
}

fn write_unit(out: &mut Out, u: &Unit) -> Result<(), Error> {
    let ctx = format!("Unit \"{}\"", u.name);
    let el = El::new("Unit", ctx.clone()).attr("name", &u.name)?;
    let has_children = u.base_unit.is_some() || !u.display_units.is_empty();
    out.element(el, has_children, |out| {
        if let Some(b) = &u.base_unit {
            out.empty(
                El::new("BaseUnit", format!("{ctx}/BaseUnit"))
                    .non_default("kg", b.kg, 0)?
                    .non_default("m", b.m, 0)?
                    .non_default("s", b.s, 0)?
                    .non_default("A", b.a, 0)?
                    .non_default("K", b.k, 0)?
                    .non_default("mol", b.mol, 0)?
                    .non_default("cd", b.cd, 0)?
                    .non_default("rad", b.rad, 0)?
                    .f64_non_default("factor", b.factor, 1.0)?
                    .f64_non_default("offset", b.offset, 0.0)?,
            )?;
        }
        for d in &u.display_units {
            out.empty(
                El::new("DisplayUnit", format!("{ctx}/DisplayUnit \"{}\"", d.name))
                    .attr("name", &d.name)?
                    .f64_non_default("factor", d.factor, 1.0)?
                    .f64_non_default("offset", d.offset, 0.0)?,
            )?;
        }
        Ok(())
    })
}

fn write_simple_type(out: &mut Out, t: &SimpleType) -> Result<(), Error> {
    let ctx = format!("SimpleType \"{}\"", t.name);
    out.open(
        El::new("SimpleType", ctx.clone())
            .attr("name", &t.name)?
            .opt("description", t.description.as_deref())?,
    )?;
    let tctx = format!("{ctx}/{}", t.kind.type_name());
    match &t.kind {
        SimpleTypeKind::Real {
            quantity,
            unit,
            display_unit,
            relative_quantity,
            min,
            max,
            nominal,
            unbounded,
        } => out.empty(
            El::new("Real", tctx)
                .opt("quantity", quantity.as_deref())?
                .opt("unit", unit.as_deref())?
                .opt("displayUnit", display_unit.as_deref())?
                .opt_display("relativeQuantity", *relative_quantity)?
                .opt_f64("min", *min)?
                .opt_f64("max", *max)?
                .opt_f64("nominal", *nominal)?
                .opt_display("unbounded", *unbounded)?,
        )?,
        SimpleTypeKind::Integer { quantity, min, max } => out.empty(
            El::new("Integer", tctx)
                .opt("quantity", quantity.as_deref())?
                .opt_display("min", *min)?
                .opt_display("max", *max)?,
        )?,
        SimpleTypeKind::Boolean => out.empty(El::new("Boolean", tctx))?,
        SimpleTypeKind::String => out.empty(El::new("String", tctx))?,
        SimpleTypeKind::Enumeration { quantity, items } => {
            let el = El::new("Enumeration", tctx.clone()).opt("quantity", quantity.as_deref())?;
            out.element(el, !items.is_empty(), |out| {
                for item in items {
                    out.empty(
                        El::new("Item", format!("{tctx}/Item \"{}\"", item.name))
                            .attr("name", &item.name)?
                            .attr("value", &item.value.to_string())?
                            .opt("description", item.description.as_deref())?,
                    )?;
                }
                Ok(())
            })?
        }
    }
    out.close("SimpleType")
}

fn write_variable(out: &mut Out, v: &ScalarVariable) -> Result<(), Error> {
    let ctx = format!("ScalarVariable \"{}\"", v.name);
    out.open(
        El::new("ScalarVariable", ctx.clone())
            .attr("name", &v.name)?
            .attr("valueReference", &v.value_reference.to_string())?
            .opt("description", v.description.as_deref())?
            .attr("causality", v.causality.as_str())?
            .attr("variability", v.variability.as_str())?
            .opt("initial", v.initial.map(Initial::as_str))?
            .opt_display(
                "canHandleMultipleSetPerTimeInstant",
                v.can_handle_multiple_set_per_time_instant,
            )?,
    )?;
    let tctx = format!("{ctx}/{}", v.kind.type_name());
    let el = match &v.kind {
        VariableKind::Real(r) => El::new("Real", tctx)
            .opt("declaredType", r.declared_type.as_deref())?
            .opt("quantity", r.quantity.as_deref())?
            .opt("unit", r.unit.as_deref())?
            .opt("displayUnit", r.display_unit.as_deref())?
            .opt_display("relativeQuantity", r.relative_quantity)?
            .opt_f64("min", r.min)?
            .opt_f64("max", r.max)?
            .opt_f64("nominal", r.nominal)?
            .opt_display("unbounded", r.unbounded)?
            .opt_f64("start", r.start)?
            .opt_display("derivative", r.derivative)?
            .opt_display("reinit", r.reinit)?,
        VariableKind::Integer(i) => El::new("Integer", tctx)
            .opt("declaredType", i.declared_type.as_deref())?
            .opt("quantity", i.quantity.as_deref())?
            .opt_display("min", i.min)?
            .opt_display("max", i.max)?
            .opt_display("start", i.start)?,
        VariableKind::Boolean(b) => El::new("Boolean", tctx)
            .opt("declaredType", b.declared_type.as_deref())?
            .opt_display("start", b.start)?,
        VariableKind::String(s) => El::new("String", tctx)
            .opt("declaredType", s.declared_type.as_deref())?
            .opt("start", s.start.as_deref())?,
        VariableKind::Enumeration(e) => El::new("Enumeration", tctx)
            .attr("declaredType", &e.declared_type)?
            .opt("quantity", e.quantity.as_deref())?
            .opt_display("min", e.min)?
            .opt_display("max", e.max)?
            .opt_display("start", e.start)?,
    };
    out.empty(el)?;
    out.close("ScalarVariable")
}

fn write_unknown(out: &mut Out, ctx: &str, u: &Unknown) -> Result<(), Error> {
    let el = El::new("Unknown", ctx)
        .attr("index", &u.index.to_string())?
        .opt(
            "dependencies",
            u.dependencies
                .as_ref()
                .map(|d| format_list(d, u32::to_string))
                .as_deref(),
        )?
        .opt(
            "dependenciesKind",
            u.dependencies_kind
                .as_ref()
                .map(|d| format_list(d, |k| k.as_str().to_owned()))
                .as_deref(),
        )?;
    out.empty(el)
}

/// `UnitDefinitions`, `TypeDefinitions` (each type by `write_type`, in its
/// version's elements), `LogCategories` and `DefaultExperiment`.
pub(crate) fn write_definitions(
    out: &mut Out,
    md: &ModelDescription,
    write_type: fn(&mut Out, &SimpleType) -> Result<(), Error>,
) -> Result<(), Error> {
    if !md.unit_definitions.is_empty() {
        out.open(El::new("UnitDefinitions", "UnitDefinitions"))?;
        for u in &md.unit_definitions {
            write_unit(out, u)?;
        }
        out.close("UnitDefinitions")?;
    }
    if !md.type_definitions.is_empty() {
        out.open(El::new("TypeDefinitions", "TypeDefinitions"))?;
        for t in &md.type_definitions {
            write_type(out, t)?;
        }
        out.close("TypeDefinitions")?;
    }
    if !md.log_categories.is_empty() {
        out.open(El::new("LogCategories", "LogCategories"))?;
        for c in &md.log_categories {
            let ctx = format!("Category \"{}\"", c.name);
            out.empty(
                El::new("Category", ctx)
                    .attr("name", &c.name)?
                    .opt("description", c.description.as_deref())?,
            )?;
        }
        out.close("LogCategories")?;
    }
    if let Some(d) = &md.default_experiment {
        out.empty(
            El::new("DefaultExperiment", "DefaultExperiment")
                .opt_f64("startTime", d.start_time)?
                .opt_f64("stopTime", d.stop_time)?
                .opt_f64("tolerance", d.tolerance)?
                .opt_f64("stepSize", d.step_size)?,
        )?;
    }
    Ok(())
}

/// The root's attributes about the model, alike in FMI 2.0 and 3.0.
pub(crate) fn about(root: El, md: &ModelDescription) -> Result<El, Error> {
    root.opt("description", md.description.as_deref())?
        .opt("author", md.author.as_deref())?
        .opt("version", md.version.as_deref())?
        .opt("copyright", md.copyright.as_deref())?
        .opt("license", md.license.as_deref())?
        .opt("generationTool", md.generation_tool.as_deref())?
        .opt(
            "generationDateAndTime",
            md.generation_date_and_time.as_deref(),
        )?
        .opt(
            "variableNamingConvention",
            md.variable_naming_convention.as_deref(),
        )
}
