//! Reading: the text into an element tree with positions ([`crate::xml`]), then the
//! tree into [`ModelDescription`].

use std::borrow::Cow;
use std::str::FromStr;

use crate::types::*;
use crate::xml::{self, Element};
use crate::Error;

/// Formats positions in messages as `line L, column C`.
pub(crate) struct Positions<'a> {
    pub(crate) src: &'a str,
}

impl Positions<'_> {
    pub(crate) fn at(&self, pos: usize) -> String {
        let (line, column) = xml::line_column(self.src, pos);
        format!("line {line}, column {column}")
    }
}

impl From<xml::Error> for Error {
    fn from(e: xml::Error) -> Self {
        Error::Xml {
            line: e.line,
            column: e.column,
            message: e.kind.to_string(),
        }
    }
}

/// Decodes a file's bytes by its XML declaration: UTF-8 (the default, with or without a
/// byte order mark), US-ASCII or ISO-8859-1.
pub(crate) fn decode(bytes: &[u8]) -> Result<Cow<'_, str>, Error> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if bytes.starts_with(b"\xFE\xFF") || bytes.starts_with(b"\xFF\xFE") {
        return Err(Error::Xml {
            line: 1,
            column: 1,
            message: "the file is UTF-16, which is not supported: use UTF-8".into(),
        });
    }
    let declared = declared_encoding(bytes).map(|e| e.to_ascii_lowercase());
    match declared.as_deref() {
        None | Some("utf-8" | "utf8" | "us-ascii" | "ascii") => match std::str::from_utf8(bytes) {
            Ok(text) => Ok(Cow::Borrowed(text)),
            Err(e) => {
                let valid = &bytes[..e.valid_up_to()];
                // The valid prefix is UTF-8 by construction.
                let prefix = String::from_utf8_lossy(valid);
                let (line, column) = xml::line_column(&prefix, prefix.len());
                Err(Error::Xml {
                    line,
                    column,
                    message: format!(
                        "invalid UTF-8 at byte {} (the declared or default encoding is UTF-8)",
                        e.valid_up_to()
                    ),
                })
            }
        },
        Some("iso-8859-1" | "iso8859-1" | "iso_8859-1" | "latin1" | "latin-1" | "l1") => {
            Ok(Cow::Owned(bytes.iter().map(|&b| char::from(b)).collect()))
        }
        Some(other) => Err(Error::Xml {
            line: 1,
            column: 1,
            message: format!(
                "encoding \"{other}\" is not supported (supported: UTF-8, US-ASCII, ISO-8859-1)"
            ),
        }),
    }
}

/// The `encoding` pseudo-attribute of a leading `<?xml ...?>` declaration.
fn declared_encoding(bytes: &[u8]) -> Option<String> {
    let rest = bytes.strip_prefix(b"<?xml")?;
    let end = rest.windows(2).position(|w| w == b"?>")?;
    let decl = String::from_utf8_lossy(&rest[..end]).into_owned();
    let at = decl.find("encoding")?;
    let after = decl[at + "encoding".len()..]
        .trim_start()
        .strip_prefix('=')?
        .trim_start();
    let quote = after.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let value = &after[1..];
    value
        .find(quote)
        .map(|close| value[..close].trim().to_owned())
}

/// Reads a whole description.
pub(crate) fn read(xml: &str) -> Result<ModelDescription, Error> {
    with_tree(xml, |m, root| m.model_description(root))
}

/// The text's element tree handed to `map` with a [`Mapper`] over the text.
pub(crate) fn with_tree<T>(
    xml: &str,
    map: impl FnOnce(&Mapper<'_>, &Element) -> Result<T, Error>,
) -> Result<T, Error> {
    let src = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let root = xml::parse(src)?;
    map(
        &Mapper {
            p: &Positions { src },
        },
        &root,
    )
}

/// Maps tree nodes to types, naming the element and position in every error; the
/// readers of both FMI versions share it.
pub(crate) struct Mapper<'a> {
    pub(crate) p: &'a Positions<'a>,
}

/// What an attribute's text reads as (a number, a boolean, ...), and what a message
/// calls it.
pub(crate) trait Value: Sized {
    const WHAT: &'static str;
    fn parse(text: &str) -> Option<Self>;
}

impl Value for f64 {
    const WHAT: &'static str = "a number";
    fn parse(text: &str) -> Option<Self> {
        xml::parse_double(text)
    }
}

impl Value for f32 {
    const WHAT: &'static str = "a number";
    /// The `xs:float` text read directly (not through `f64`, which could round twice).
    fn parse(text: &str) -> Option<Self> {
        let wide = xml::parse_double(text)?;
        if wide.is_finite() {
            text.trim().parse().ok()
        } else {
            #[allow(clippy::cast_possible_truncation)]
            Some(wide as f32)
        }
    }
}

impl Value for bool {
    const WHAT: &'static str = "a boolean (true or false)";
    fn parse(text: &str) -> Option<Self> {
        xml::parse_boolean(text)
    }
}

macro_rules! integer {
    ($($ty:ty => $what:literal),+ $(,)?) => {
        $(impl Value for $ty {
            const WHAT: &'static str = $what;
            fn parse(text: &str) -> Option<Self> {
                text.trim().parse().ok()
            }
        })+
    };
}

integer!(
    i8 => "an 8-bit integer",
    u8 => "an unsigned 8-bit integer",
    i16 => "a 16-bit integer",
    u16 => "an unsigned 16-bit integer",
    i32 => "a 32-bit integer",
    u32 => "an unsigned 32-bit integer",
    i64 => "a 64-bit integer",
    u64 => "an unsigned 64-bit integer",
);

impl Mapper<'_> {
    pub(crate) fn err(
        &self,
        element: &str,
        node: &Element,
        message: impl std::fmt::Display,
    ) -> Error {
        Error::invalid(element, format!("{message} ({})", self.p.at(node.pos)))
    }

    pub(crate) fn attr<'n>(&self, node: &'n Element, key: &str) -> Option<&'n str> {
        node.attr(key)
    }

    /// An error about one attribute, located at the attribute.
    pub(crate) fn attr_err(
        &self,
        element: &str,
        node: &Element,
        key: &str,
        message: impl std::fmt::Display,
    ) -> Error {
        Error::invalid(
            element,
            format!("{message} ({})", self.p.at(node.attr_pos(key))),
        )
    }

    pub(crate) fn required<'n>(
        &self,
        element: &str,
        node: &'n Element,
        key: &str,
    ) -> Result<&'n str, Error> {
        self.attr(node, key)
            .ok_or_else(|| self.missing(element, node, key))
    }

    fn missing(&self, element: &str, node: &Element, key: &str) -> Error {
        self.err(
            element,
            node,
            format!("missing required attribute \"{key}\""),
        )
    }

    /// A typed attribute that must be there.
    pub(crate) fn required_value<T: Value>(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<T, Error> {
        self.value(element, node, key)?
            .ok_or_else(|| self.missing(element, node, key))
    }

    /// The `Item`s of enumeration type element `t`, named `e` in messages: the same
    /// in both FMI versions but for the width of the values.
    pub(crate) fn enumeration_items<T: Value, I>(
        &self,
        e: &str,
        t: &Element,
        item: impl Fn(String, T, Option<String>) -> I,
    ) -> Result<Vec<I>, Error> {
        let mut items = Vec::new();
        for (i, n) in self.children(t, "Item").enumerate() {
            let ie = format!("{e}/Item[{}]", i + 1);
            items.push(item(
                self.required(&ie, n, "name")?.to_owned(),
                self.required_value(&ie, n, "value")?,
                self.string(n, "description"),
            ));
        }
        Ok(items)
    }

    pub(crate) fn string(&self, node: &Element, key: &str) -> Option<String> {
        self.attr(node, key).map(str::to_owned)
    }

    pub(crate) fn parsed<T>(
        &self,
        element: &str,
        node: &Element,
        key: &str,
        what: &str,
        parse: impl Fn(&str) -> Option<T>,
    ) -> Result<Option<T>, Error> {
        match self.attr(node, key) {
            None => Ok(None),
            Some(text) => parse(text).map(Some).ok_or_else(|| {
                self.attr_err(
                    element,
                    node,
                    key,
                    format!("attribute \"{key}\" is \"{text}\", which is not {what}"),
                )
            }),
        }
    }

    pub(crate) fn bool(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<bool>, Error> {
        self.value(element, node, key)
    }

    pub(crate) fn flag(&self, element: &str, node: &Element, key: &str) -> Result<bool, Error> {
        Ok(self.bool(element, node, key)?.unwrap_or(false))
    }

    pub(crate) fn value<T: Value>(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<T>, Error> {
        self.parsed(element, node, key, T::WHAT, T::parse)
    }

    pub(crate) fn f64(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<f64>, Error> {
        self.value(element, node, key)
    }

    pub(crate) fn i32(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<i32>, Error> {
        self.value(element, node, key)
    }

    pub(crate) fn u32(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<u32>, Error> {
        self.value(element, node, key)
    }

    pub(crate) fn list<T>(
        &self,
        element: &str,
        node: &Element,
        key: &str,
        parse: impl Fn(&str) -> Result<T, String>,
    ) -> Result<Option<Vec<T>>, Error> {
        match self.attr(node, key) {
            None => Ok(None),
            Some(text) => text
                .split_ascii_whitespace()
                .map(|item| {
                    parse(item).map_err(|m| {
                        self.attr_err(element, node, key, format!("attribute \"{key}\": {m}"))
                    })
                })
                .collect::<Result<Vec<T>, Error>>()
                .map(Some),
        }
    }

    pub(crate) fn enumerated<T: FromStr<Err = String>>(
        &self,
        element: &str,
        node: &Element,
        key: &str,
    ) -> Result<Option<T>, Error> {
        match self.attr(node, key) {
            None => Ok(None),
            Some(text) => text
                .parse()
                .map(Some)
                .map_err(|m| self.attr_err(element, node, key, m)),
        }
    }

    /// The single child of each name that may occur once; a repeat is an error.
    pub(crate) fn single<'n>(
        &self,
        parent: &'n Element,
        name: &str,
    ) -> Result<Option<&'n Element>, Error> {
        let mut found = parent.children.iter().filter(|c| c.name == name);
        let first = found.next();
        match found.next() {
            Some(second) => Err(self.err(name, second, format!("<{name}> appears more than once"))),
            None => Ok(first),
        }
    }

    pub(crate) fn children<'n>(
        &self,
        parent: &'n Element,
        name: &'n str,
    ) -> impl Iterator<Item = &'n Element> {
        parent.children_named(name)
    }

    /// The `fmiVersion` of root element `fmiModelDescription`, if `reads` it;
    /// otherwise an error that ends in `expected`.
    pub(crate) fn fmi_version(
        &self,
        root: &Element,
        reads: fn(&str) -> bool,
        expected: &str,
    ) -> Result<String, Error> {
        if root.name != "fmiModelDescription" {
            return Err(self.err(
                &root.name,
                root,
                format!(
                    "the root element is <{}>, expected <fmiModelDescription>",
                    root.name
                ),
            ));
        }
        let el = "fmiModelDescription";
        let fmi_version = self.required(el, root, "fmiVersion")?.to_owned();
        if !reads(fmi_version.trim()) {
            return Err(self.attr_err(
                el,
                root,
                "fmiVersion",
                format!("fmiVersion is \"{fmi_version}\"; {expected}"),
            ));
        }
        Ok(fmi_version)
    }

    fn model_description(&self, root: &Element) -> Result<ModelDescription, Error> {
        let el = "fmiModelDescription";
        let fmi_version = self.fmi_version(
            root,
            |v| v == "2.0",
            "only FMI 2.0 (fmiVersion=\"2.0\") is supported",
        )?;
        let model_name = self.required(el, root, "modelName")?.to_owned();
        let guid = self.required(el, root, "guid")?.to_owned();

        let model_exchange = match self.single(root, "ModelExchange")? {
            Some(n) => Some(self.model_exchange(n)?),
            None => None,
        };
        let co_simulation = match self.single(root, "CoSimulation")? {
            Some(n) => Some(self.co_simulation(n)?),
            None => None,
        };

        let mut unit_definitions = Vec::new();
        if let Some(defs) = self.single(root, "UnitDefinitions")? {
            for (i, n) in self.children(defs, "Unit").enumerate() {
                unit_definitions.push(self.unit(n, i + 1)?);
            }
        }
        let mut type_definitions = Vec::new();
        if let Some(defs) = self.single(root, "TypeDefinitions")? {
            for (i, n) in self.children(defs, "SimpleType").enumerate() {
                type_definitions.push(self.simple_type(n, i + 1)?);
            }
        }
        let log_categories = self.log_categories(root)?;
        let default_experiment = self.default_experiment(root)?;

        let vars_node = self
            .single(root, "ModelVariables")?
            .ok_or_else(|| self.err(el, root, "missing required element <ModelVariables>"))?;
        let mut model_variables = Vec::new();
        for (i, n) in self.children(vars_node, "ScalarVariable").enumerate() {
            model_variables.push(self.scalar_variable(n, i + 1)?);
        }

        let structure_node = self
            .single(root, "ModelStructure")?
            .ok_or_else(|| self.err(el, root, "missing required element <ModelStructure>"))?;
        let model_structure = self.model_structure(structure_node)?;

        Ok(ModelDescription {
            fmi_version,
            model_name,
            guid,
            description: self.string(root, "description"),
            author: self.string(root, "author"),
            version: self.string(root, "version"),
            copyright: self.string(root, "copyright"),
            license: self.string(root, "license"),
            generation_tool: self.string(root, "generationTool"),
            generation_date_and_time: self.string(root, "generationDateAndTime"),
            variable_naming_convention: self.string(root, "variableNamingConvention"),
            number_of_event_indicators: self.u32(el, root, "numberOfEventIndicators")?,
            model_exchange,
            co_simulation,
            unit_definitions,
            type_definitions,
            log_categories,
            default_experiment,
            model_variables,
            model_structure,
        })
    }

    fn source_files(&self, element: &str, node: &Element) -> Result<Vec<String>, Error> {
        let mut files = Vec::new();
        if let Some(list) = self.single(node, "SourceFiles")? {
            for (i, f) in self.children(list, "File").enumerate() {
                let e = format!("{element}/SourceFiles/File[{}]", i + 1);
                files.push(self.required(&e, f, "name")?.to_owned());
            }
        }
        Ok(files)
    }

    fn model_exchange(&self, n: &Element) -> Result<ModelExchange, Error> {
        let e = "ModelExchange";
        Ok(ModelExchange {
            model_identifier: self.required(e, n, "modelIdentifier")?.to_owned(),
            needs_execution_tool: self.flag(e, n, "needsExecutionTool")?,
            completed_integrator_step_not_needed: self.flag(
                e,
                n,
                "completedIntegratorStepNotNeeded",
            )?,
            can_be_instantiated_only_once_per_process: self.flag(
                e,
                n,
                "canBeInstantiatedOnlyOncePerProcess",
            )?,
            can_not_use_memory_management_functions: self.flag(
                e,
                n,
                "canNotUseMemoryManagementFunctions",
            )?,
            can_get_and_set_fmu_state: self.flag(e, n, "canGetAndSetFMUstate")?,
            can_serialize_fmu_state: self.flag(e, n, "canSerializeFMUstate")?,
            provides_directional_derivative: self.flag(e, n, "providesDirectionalDerivative")?,
            source_files: self.source_files(e, n)?,
        })
    }

    fn co_simulation(&self, n: &Element) -> Result<CoSimulation, Error> {
        let e = "CoSimulation";
        Ok(CoSimulation {
            model_identifier: self.required(e, n, "modelIdentifier")?.to_owned(),
            needs_execution_tool: self.flag(e, n, "needsExecutionTool")?,
            can_handle_variable_communication_step_size: self.flag(
                e,
                n,
                "canHandleVariableCommunicationStepSize",
            )?,
            can_interpolate_inputs: self.flag(e, n, "canInterpolateInputs")?,
            max_output_derivative_order: self.u32(e, n, "maxOutputDerivativeOrder")?.unwrap_or(0),
            can_run_asynchronuously: self.flag(e, n, "canRunAsynchronuously")?,
            can_be_instantiated_only_once_per_process: self.flag(
                e,
                n,
                "canBeInstantiatedOnlyOncePerProcess",
            )?,
            can_not_use_memory_management_functions: self.flag(
                e,
                n,
                "canNotUseMemoryManagementFunctions",
            )?,
            can_get_and_set_fmu_state: self.flag(e, n, "canGetAndSetFMUstate")?,
            can_serialize_fmu_state: self.flag(e, n, "canSerializeFMUstate")?,
            provides_directional_derivative: self.flag(e, n, "providesDirectionalDerivative")?,
            source_files: self.source_files(e, n)?,
        })
    }

    /// The `LogCategories` of the root, the same in both FMI versions.
    pub(crate) fn log_categories(&self, root: &Element) -> Result<Vec<Category>, Error> {
        let mut log_categories = Vec::new();
        if let Some(cats) = self.single(root, "LogCategories")? {
            for (i, n) in self.children(cats, "Category").enumerate() {
                let element = format!("LogCategories/Category[{}]", i + 1);
                log_categories.push(Category {
                    name: self.required(&element, n, "name")?.to_owned(),
                    description: self.string(n, "description"),
                });
            }
        }
        Ok(log_categories)
    }

    /// The `DefaultExperiment` of the root, the same in both FMI versions.
    pub(crate) fn default_experiment(
        &self,
        root: &Element,
    ) -> Result<Option<DefaultExperiment>, Error> {
        Ok(match self.single(root, "DefaultExperiment")? {
            Some(n) => {
                let e = "DefaultExperiment";
                Some(DefaultExperiment {
                    start_time: self.f64(e, n, "startTime")?,
                    stop_time: self.f64(e, n, "stopTime")?,
                    tolerance: self.f64(e, n, "tolerance")?,
                    step_size: self.f64(e, n, "stepSize")?,
                })
            }
            None => None,
        })
    }

    /// The `BaseUnit` of unit element `n` (named `e` in messages), the same in both
    /// FMI versions.
    pub(crate) fn base_unit(&self, e: &str, n: &Element) -> Result<Option<BaseUnit>, Error> {
        Ok(match self.single(n, "BaseUnit")? {
            Some(b) => {
                let be = format!("{e}/BaseUnit");
                let exp =
                    |key: &str| -> Result<i32, Error> { Ok(self.i32(&be, b, key)?.unwrap_or(0)) };
                Some(BaseUnit {
                    kg: exp("kg")?,
                    m: exp("m")?,
                    s: exp("s")?,
                    a: exp("A")?,
                    k: exp("K")?,
                    mol: exp("mol")?,
                    cd: exp("cd")?,
                    rad: exp("rad")?,
                    factor: self.f64(&be, b, "factor")?.unwrap_or(1.0),
                    offset: self.f64(&be, b, "offset")?.unwrap_or(0.0),
                })
            }
            None => None,
        })
    }

    fn unit(&self, n: &Element, position: usize) -> Result<Unit, Error> {
        let e = format!("UnitDefinitions/Unit[{position}]");
        let name = self.required(&e, n, "name")?.to_owned();
        let e = format!("Unit \"{name}\"");
        let base_unit = self.base_unit(&e, n)?;
        let mut display_units = Vec::new();
        for (i, d) in self.children(n, "DisplayUnit").enumerate() {
            let de = format!("{e}/DisplayUnit[{}]", i + 1);
            display_units.push(DisplayUnit {
                name: self.required(&de, d, "name")?.to_owned(),
                factor: self.f64(&de, d, "factor")?.unwrap_or(1.0),
                offset: self.f64(&de, d, "offset")?.unwrap_or(0.0),
            });
        }
        Ok(Unit {
            name,
            base_unit,
            display_units,
        })
    }

    /// The one type element (`Real`, `Integer`, ...) of a SimpleType or ScalarVariable.
    fn type_element<'n>(&self, element: &str, n: &'n Element) -> Result<&'n Element, Error> {
        const TYPES: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];
        let mut found = n
            .children
            .iter()
            .filter(|c| TYPES.contains(&c.name.as_str()));
        let first = found.next().ok_or_else(|| {
            self.err(
                element,
                n,
                "has no type element (one of <Real>, <Integer>, <Boolean>, <String>, <Enumeration>)",
            )
        })?;
        if let Some(second) = found.next() {
            return Err(self.err(
                element,
                second,
                format!(
                    "has more than one type element (<{}> and <{}>)",
                    first.name, second.name
                ),
            ));
        }
        Ok(first)
    }

    fn simple_type(&self, n: &Element, position: usize) -> Result<SimpleType, Error> {
        let e = format!("TypeDefinitions/SimpleType[{position}]");
        let name = self.required(&e, n, "name")?.to_owned();
        let e = format!("SimpleType \"{name}\"");
        let t = self.type_element(&e, n)?;
        let te = format!("{e}/{}", t.name);
        let kind = match t.name.as_str() {
            "Real" => SimpleTypeKind::Real {
                quantity: self.string(t, "quantity"),
                unit: self.string(t, "unit"),
                display_unit: self.string(t, "displayUnit"),
                relative_quantity: self.bool(&te, t, "relativeQuantity")?,
                min: self.f64(&te, t, "min")?,
                max: self.f64(&te, t, "max")?,
                nominal: self.f64(&te, t, "nominal")?,
                unbounded: self.bool(&te, t, "unbounded")?,
            },
            "Integer" => SimpleTypeKind::Integer {
                quantity: self.string(t, "quantity"),
                min: self.i32(&te, t, "min")?,
                max: self.i32(&te, t, "max")?,
            },
            "Boolean" => SimpleTypeKind::Boolean,
            "String" => SimpleTypeKind::String,
            _ => SimpleTypeKind::Enumeration {
                quantity: self.string(t, "quantity"),
                items: self.enumeration_items(&te, t, |name, value, description| {
                    EnumerationItem {
                        name,
                        value,
                        description,
                    }
                })?,
            },
        };
        Ok(SimpleType {
            name,
            description: self.string(n, "description"),
            kind,
        })
    }

    fn scalar_variable(&self, n: &Element, position: usize) -> Result<ScalarVariable, Error> {
        let e = format!("ModelVariables/ScalarVariable[{position}]");
        let name = self.required(&e, n, "name")?.to_owned();
        let e = format!("ScalarVariable \"{name}\"");
        let value_reference = self.required_value(&e, n, "valueReference")?;
        let t = self.type_element(&e, n)?;
        let te = format!("{e}/{}", t.name);
        let kind = match t.name.as_str() {
            "Real" => VariableKind::Real(RealVar {
                declared_type: self.string(t, "declaredType"),
                quantity: self.string(t, "quantity"),
                unit: self.string(t, "unit"),
                display_unit: self.string(t, "displayUnit"),
                relative_quantity: self.bool(&te, t, "relativeQuantity")?,
                min: self.f64(&te, t, "min")?,
                max: self.f64(&te, t, "max")?,
                nominal: self.f64(&te, t, "nominal")?,
                unbounded: self.bool(&te, t, "unbounded")?,
                start: self.f64(&te, t, "start")?,
                derivative: self.u32(&te, t, "derivative")?,
                reinit: self.bool(&te, t, "reinit")?,
            }),
            "Integer" => VariableKind::Integer(IntegerVar {
                declared_type: self.string(t, "declaredType"),
                quantity: self.string(t, "quantity"),
                min: self.i32(&te, t, "min")?,
                max: self.i32(&te, t, "max")?,
                start: self.i32(&te, t, "start")?,
            }),
            "Boolean" => VariableKind::Boolean(BooleanVar {
                declared_type: self.string(t, "declaredType"),
                start: self.bool(&te, t, "start")?,
            }),
            "String" => VariableKind::String(StringVar {
                declared_type: self.string(t, "declaredType"),
                start: self.string(t, "start"),
            }),
            _ => VariableKind::Enumeration(EnumerationVar {
                declared_type: self.required(&te, t, "declaredType")?.to_owned(),
                quantity: self.string(t, "quantity"),
                min: self.i32(&te, t, "min")?,
                max: self.i32(&te, t, "max")?,
                start: self.i32(&te, t, "start")?,
            }),
        };
        Ok(ScalarVariable {
            value_reference,
            description: self.string(n, "description"),
            causality: self.enumerated(&e, n, "causality")?.unwrap_or_default(),
            variability: self.enumerated(&e, n, "variability")?.unwrap_or_default(),
            initial: self.enumerated(&e, n, "initial")?,
            can_handle_multiple_set_per_time_instant: self.bool(
                &e,
                n,
                "canHandleMultipleSetPerTimeInstant",
            )?,
            kind,
            name,
        })
    }

    fn model_structure(&self, n: &Element) -> Result<ModelStructure, Error> {
        let list = |name: &str| -> Result<Vec<Unknown>, Error> {
            let mut unknowns = Vec::new();
            if let Some(l) = self.single(n, name)? {
                for (i, u) in self.children(l, "Unknown").enumerate() {
                    let e = format!("ModelStructure/{name}/Unknown[{}]", i + 1);
                    unknowns.push(self.unknown(&e, u)?);
                }
            }
            Ok(unknowns)
        };
        Ok(ModelStructure {
            outputs: list("Outputs")?,
            derivatives: list("Derivatives")?,
            initial_unknowns: list("InitialUnknowns")?,
        })
    }

    fn unknown(&self, e: &str, u: &Element) -> Result<Unknown, Error> {
        Ok(Unknown {
            index: self.required_value(e, u, "index")?,
            dependencies: self.list(e, u, "dependencies", |s| {
                s.parse::<u32>()
                    .map_err(|_| format!("\"{s}\" is not a variable index"))
            })?,
            dependencies_kind: self.list(e, u, "dependenciesKind", DependencyKind::from_str)?,
        })
    }
}
