//! The semantic rules of FMI 2.0 that importers (fmpy, fmusim) check.

use std::collections::{HashMap, HashSet};

use serde::{Deserialize, Serialize};

use crate::types::*;
use crate::xml::format_double;
use crate::Error;

/// How many rules to apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Strictness {
    /// Rules whose breach makes a description unusable or ambiguous. Every published
    /// Reference-FMUs FMI 2.0 description passes these.
    Standard,
    /// Also the rules that fmpy's `validate_fmu` adds: no `start` with
    /// `initial="calculated"`, no continuous non-Real variables, no `initial` on inputs,
    /// the exact ordered set of `InitialUnknowns`, every state derivative listed in
    /// `Derivatives` when Model Exchange is offered, and variable names that follow
    /// `variableNamingConvention`.
    Strict,
}

pub(crate) fn problems(md: &ModelDescription, strictness: Strictness) -> Vec<Error> {
    let mut c = Checker {
        md,
        strict: strictness == Strictness::Strict,
        out: Vec::new(),
    };
    c.root();
    c.interfaces();
    c.units();
    c.types();
    c.categories();
    c.experiment();
    c.variables();
    c.structure();
    c.out
}

struct Checker<'a> {
    md: &'a ModelDescription,
    strict: bool,
    out: Vec<Error>,
}

fn var_element(v: &ScalarVariable) -> String {
    format!("ScalarVariable \"{}\"", v.name)
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Names that occur more than once, each reported once, with the first position.
fn duplicates<'n>(names: impl Iterator<Item = &'n str>) -> Vec<(usize, &'n str, usize)> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    let mut dups = Vec::new();
    for (i, n) in names.enumerate() {
        match seen.get(n) {
            Some(&first) => dups.push((i, n, first)),
            None => {
                seen.insert(n, i);
            }
        }
    }
    dups
}

fn allowed_variabilities(c: Causality) -> &'static [Variability] {
    use Variability as V;
    match c {
        Causality::Parameter | Causality::CalculatedParameter => &[V::Fixed, V::Tunable],
        Causality::Input => &[V::Discrete, V::Continuous],
        Causality::Output => &[V::Constant, V::Discrete, V::Continuous],
        Causality::Local => V::ALL,
        Causality::Independent => &[V::Continuous],
    }
}

/// The values of `initial` the FMI 2.0 table allows to be written for a (legal)
/// causality/variability pair. fmpy accepts `initial="exact"` on inputs, so only the
/// strict check forbids it, as the FMI 2.0 table does.
fn allowed_initials(c: Causality, v: Variability, strict: bool) -> &'static [Initial] {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (v, c) {
        (V::Constant, C::Output | C::Local) => &[I::Exact],
        (V::Fixed | V::Tunable, C::Parameter) => &[I::Exact],
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => &[I::Calculated, I::Approx],
        (V::Discrete | V::Continuous, C::Input) if !strict => &[I::Exact],
        (V::Discrete | V::Continuous, C::Output | C::Local) => {
            &[I::Calculated, I::Exact, I::Approx]
        }
        _ => &[],
    }
}

fn names(list: &[Initial]) -> String {
    if list.is_empty() {
        "none".to_owned()
    } else {
        list.iter()
            .map(|i| i.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A start value in a form that compares across aliases.
#[derive(PartialEq)]
enum Start<'a> {
    Real(u64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

fn start_of(v: &ScalarVariable) -> Option<(Start<'_>, String)> {
    match &v.kind {
        VariableKind::Real(r) => r.start.map(|s| {
            // 0.0 and -0.0 are the same start value.
            let key = if s == 0.0 { 0 } else { s.to_bits() };
            (Start::Real(key), format_double(s))
        }),
        VariableKind::Integer(i) => i.start.map(|s| (Start::Integer(s), s.to_string())),
        VariableKind::Enumeration(e) => e.start.map(|s| (Start::Integer(s), s.to_string())),
        VariableKind::Boolean(b) => b.start.map(|s| (Start::Boolean(s), s.to_string())),
        VariableKind::String(s) => s
            .start
            .as_deref()
            .map(|t| (Start::String(t), format!("\"{t}\""))),
    }
}

/// Why a variable name breaks its naming convention (FMI 2.0, section 2.2.9), if it does.
fn name_problem(name: &str, convention: Option<&str>) -> Option<String> {
    if convention == Some("structured") {
        if structured_name(name) {
            None
        } else {
            Some(format!(
                "\"{name}\" is not a legal name for variableNamingConvention=\"structured\""
            ))
        }
    } else {
        name.chars()
            .find(|c| matches!(c, '\r' | '\n' | '\t'))
            .map(|c| {
                format!(
                    "the name contains the character U+{:04X}, which a flat name must not",
                    u32::from(c)
                )
            })
    }
}

/// The grammar of structured names:
/// `name = identifier | "der(" identifier ["," unsignedInteger] ")"`,
/// `identifier = bname [arrayIndices] {"." bname [arrayIndices]}`,
/// `bname = nondigit {digit | nondigit} | Q-name`.
fn structured_name(name: &str) -> bool {
    let s = name.as_bytes();
    let mut i = 0;
    if let Some(rest) = name.strip_prefix("der(") {
        i = name.len() - rest.len();
        if !identifier(s, &mut i) {
            return false;
        }
        if s.get(i) == Some(&b',') {
            i += 1;
            if !unsigned(s, &mut i) {
                return false;
            }
        }
        return s.get(i) == Some(&b')') && i + 1 == s.len();
    }
    identifier(s, &mut i) && i == s.len()
}

fn identifier(s: &[u8], i: &mut usize) -> bool {
    loop {
        if !bname(s, i) {
            return false;
        }
        if s.get(*i) == Some(&b'[') {
            *i += 1;
            loop {
                if !unsigned(s, i) {
                    return false;
                }
                match s.get(*i) {
                    Some(b',') => *i += 1,
                    Some(b']') => {
                        *i += 1;
                        break;
                    }
                    _ => return false,
                }
            }
        }
        if s.get(*i) == Some(&b'.') {
            *i += 1;
        } else {
            return true;
        }
    }
}

fn bname(s: &[u8], i: &mut usize) -> bool {
    let nondigit = |b: u8| b == b'_' || b.is_ascii_alphabetic();
    match s.get(*i) {
        Some(&b) if nondigit(b) => {
            *i += 1;
            while s
                .get(*i)
                .is_some_and(|&b| nondigit(b) || b.is_ascii_digit())
            {
                *i += 1;
            }
            true
        }
        Some(b'\'') => {
            *i += 1;
            let start = *i;
            loop {
                match s.get(*i) {
                    Some(b'\'') => {
                        *i += 1;
                        return *i - 1 > start;
                    }
                    Some(b'\\') => match s.get(*i + 1) {
                        Some(
                            b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r' | b't'
                            | b'v',
                        ) => *i += 2,
                        _ => return false,
                    },
                    Some(&b) if (b.is_ascii_graphic() && b != b'"' && b != b'`') || b == b' ' => {
                        *i += 1
                    }
                    _ => return false,
                }
            }
        }
        _ => false,
    }
}

fn unsigned(s: &[u8], i: &mut usize) -> bool {
    let start = *i;
    while s.get(*i).is_some_and(u8::is_ascii_digit) {
        *i += 1;
    }
    *i > start
}

impl<'a> Checker<'a> {
    fn push(&mut self, element: impl Into<String>, message: impl Into<String>) {
        self.out.push(Error::invalid(element, message));
    }

    fn n_vars(&self) -> usize {
        self.md.model_variables.len()
    }

    fn root(&mut self) {
        let md = self.md;
        let el = "fmiModelDescription";
        if md.fmi_version != "2.0" {
            self.push(
                el,
                format!(
                    "fmiVersion is \"{}\"; only FMI 2.0 (fmiVersion=\"2.0\") is supported",
                    md.fmi_version
                ),
            );
        }
        if md.model_name.is_empty() {
            self.push(el, "modelName is empty");
        }
        if md.guid.trim().is_empty() {
            self.push(el, "guid is empty");
        }
        if let Some(conv) = &md.variable_naming_convention {
            if conv != "flat" && conv != "structured" {
                self.push(
                    el,
                    format!("variableNamingConvention is \"{conv}\", expected \"flat\" or \"structured\""),
                );
            }
        }
        if md.model_exchange.is_none() && md.co_simulation.is_none() {
            self.push(
                el,
                "neither <ModelExchange> nor <CoSimulation> is present: the FMU offers no interface",
            );
        }
    }

    fn interfaces(&mut self) {
        let md = self.md;
        let mut check = |element: &str, id: &str, files: &[String]| {
            if !is_c_identifier(id) {
                self.push(
                    element,
                    format!(
                        "modelIdentifier \"{id}\" is not a C identifier (letters, digits and '_', not starting with a digit)"
                    ),
                );
            }
            for (i, f) in files.iter().enumerate() {
                if f.trim().is_empty() {
                    self.push(
                        format!("{element}/SourceFiles/File[{}]", i + 1),
                        "name is empty",
                    );
                }
            }
        };
        if let Some(me) = &md.model_exchange {
            check("ModelExchange", &me.model_identifier, &me.source_files);
        }
        if let Some(cs) = &md.co_simulation {
            check("CoSimulation", &cs.model_identifier, &cs.source_files);
        }
    }

    fn units(&mut self) {
        let md = self.md;
        for (i, name, first) in duplicates(md.unit_definitions.iter().map(|u| u.name.as_str())) {
            self.push(
                format!("Unit \"{name}\""),
                format!(
                    "defined more than once (UnitDefinitions/Unit[{}] and Unit[{}])",
                    first + 1,
                    i + 1
                ),
            );
        }
        for (i, u) in md.unit_definitions.iter().enumerate() {
            let el = if u.name.is_empty() {
                format!("UnitDefinitions/Unit[{}]", i + 1)
            } else {
                format!("Unit \"{}\"", u.name)
            };
            if u.name.is_empty() {
                self.push(&el, "name is empty");
            }
            if let Some(b) = &u.base_unit {
                if !(b.factor.is_finite() && b.factor != 0.0 && b.offset.is_finite()) {
                    self.push(
                        format!("{el}/BaseUnit"),
                        format!(
                            "factor {} and offset {} must be finite, and factor non-zero",
                            format_double(b.factor),
                            format_double(b.offset)
                        ),
                    );
                }
            }
            for (j, name, _) in duplicates(u.display_units.iter().map(|d| d.name.as_str())) {
                self.push(
                    format!("{el}/DisplayUnit[{}]", j + 1),
                    format!("display unit \"{name}\" is defined more than once in this unit"),
                );
            }
            for (j, d) in u.display_units.iter().enumerate() {
                let del = format!("{el}/DisplayUnit[{}]", j + 1);
                if d.name.is_empty() {
                    self.push(&del, "name is empty");
                }
                if !(d.factor.is_finite() && d.factor != 0.0 && d.offset.is_finite()) {
                    self.push(
                        &del,
                        format!(
                            "factor {} and offset {} must be finite, and factor non-zero",
                            format_double(d.factor),
                            format_double(d.offset)
                        ),
                    );
                }
            }
        }
    }

    /// Checks a unit / display unit reference.
    fn unit_ref(&mut self, element: &str, unit: Option<&str>, display_unit: Option<&str>) {
        let md = self.md;
        let defined = unit.and_then(|u| md.unit(u));
        if let Some(u) = unit {
            if defined.is_none() {
                self.push(
                    element,
                    format!("unit \"{u}\" is not defined in UnitDefinitions"),
                );
            }
        }
        if let Some(d) = display_unit {
            match (unit, defined) {
                (None, _) => self.push(
                    element,
                    format!("displayUnit \"{d}\" is given without a unit"),
                ),
                (Some(u), Some(def)) if !def.display_units.iter().any(|x| x.name == d) => self
                    .push(
                        element,
                        format!("displayUnit \"{d}\" is not a display unit of unit \"{u}\""),
                    ),
                _ => {}
            }
        }
    }

    fn types(&mut self) {
        let md = self.md;
        for (i, name, first) in duplicates(md.type_definitions.iter().map(|t| t.name.as_str())) {
            self.push(
                format!("SimpleType \"{name}\""),
                format!(
                    "defined more than once (TypeDefinitions/SimpleType[{}] and SimpleType[{}])",
                    first + 1,
                    i + 1
                ),
            );
        }
        for (i, t) in md.type_definitions.iter().enumerate() {
            let el = if t.name.is_empty() {
                format!("TypeDefinitions/SimpleType[{}]", i + 1)
            } else {
                format!("SimpleType \"{}\"", t.name)
            };
            if t.name.is_empty() {
                self.push(&el, "name is empty");
            }
            if md.variable(&t.name).is_some() {
                self.push(
                    &el,
                    format!("a ScalarVariable has the same name \"{}\"; type and variable names must differ", t.name),
                );
            }
            match &t.kind {
                SimpleTypeKind::Real {
                    unit,
                    display_unit,
                    min,
                    max,
                    ..
                } => {
                    self.unit_ref(&el, unit.as_deref(), display_unit.as_deref());
                    if let (Some(lo), Some(hi)) = (min, max) {
                        if lo > hi {
                            self.push(
                                &el,
                                format!(
                                    "min ({}) is greater than max ({})",
                                    format_double(*lo),
                                    format_double(*hi)
                                ),
                            );
                        }
                    }
                }
                SimpleTypeKind::Integer { min, max, .. } => {
                    if let (Some(lo), Some(hi)) = (min, max) {
                        if lo > hi {
                            self.push(&el, format!("min ({lo}) is greater than max ({hi})"));
                        }
                    }
                }
                SimpleTypeKind::Boolean | SimpleTypeKind::String => {}
                SimpleTypeKind::Enumeration { items, .. } => {
                    if items.is_empty() {
                        self.push(&el, "enumeration has no Item");
                    }
                    for (j, name, _) in duplicates(items.iter().map(|it| it.name.as_str())) {
                        self.push(
                            format!("{el}/Item[{}]", j + 1),
                            format!("item name \"{name}\" is used more than once"),
                        );
                    }
                    let mut values = HashSet::new();
                    for (j, it) in items.iter().enumerate() {
                        if it.name.is_empty() {
                            self.push(format!("{el}/Item[{}]", j + 1), "name is empty");
                        }
                        if !values.insert(it.value) {
                            self.push(
                                format!("{el}/Item \"{}\"", it.name),
                                format!(
                                    "value {} is used by another item of this enumeration",
                                    it.value
                                ),
                            );
                        }
                    }
                }
            }
        }
    }

    fn categories(&mut self) {
        let md = self.md;
        for (i, name, first) in duplicates(md.log_categories.iter().map(|c| c.name.as_str())) {
            self.push(
                format!("Category \"{name}\""),
                format!(
                    "defined more than once (LogCategories/Category[{}] and Category[{}])",
                    first + 1,
                    i + 1
                ),
            );
        }
        for (i, c) in md.log_categories.iter().enumerate() {
            if c.name.is_empty() {
                self.push(
                    format!("LogCategories/Category[{}]", i + 1),
                    "name is empty",
                );
            }
        }
    }

    fn experiment(&mut self) {
        let Some(d) = &self.md.default_experiment else {
            return;
        };
        let el = "DefaultExperiment";
        for (name, value) in [
            ("startTime", d.start_time),
            ("stopTime", d.stop_time),
            ("tolerance", d.tolerance),
            ("stepSize", d.step_size),
        ] {
            if let Some(x) = value {
                if !x.is_finite() {
                    self.push(
                        el,
                        format!("{name} is {}, expected a finite number", format_double(x)),
                    );
                }
            }
        }
        if let (Some(t0), Some(t1)) = (d.start_time, d.stop_time) {
            if t1 < t0 {
                self.push(
                    el,
                    format!(
                        "stopTime ({}) is before startTime ({})",
                        format_double(t1),
                        format_double(t0)
                    ),
                );
            }
        }
        for (name, value) in [("tolerance", d.tolerance), ("stepSize", d.step_size)] {
            if let Some(x) = value {
                if x <= 0.0 {
                    self.push(
                        el,
                        format!("{name} is {}, expected a positive number", format_double(x)),
                    );
                }
            }
        }
    }

    fn variables(&mut self) {
        let md = self.md;
        if md.model_variables.is_empty() {
            self.push(
                "ModelVariables",
                "has no ScalarVariable (the schema requires at least one)",
            );
        }
        for (i, name, first) in duplicates(md.model_variables.iter().map(|v| v.name.as_str())) {
            self.push(
                format!("ScalarVariable \"{name}\""),
                format!(
                    "variable name is not unique (ModelVariables/ScalarVariable[{}] and ScalarVariable[{}])",
                    first + 1,
                    i + 1
                ),
            );
        }
        let independents: Vec<&ScalarVariable> = md
            .model_variables
            .iter()
            .filter(|v| v.causality == Causality::Independent)
            .collect();
        if independents.len() > 1 {
            self.push(
                var_element(independents[1]),
                format!(
                    "more than one variable has causality=\"independent\" (also ScalarVariable \"{}\")",
                    independents[0].name
                ),
            );
        }
        for (i, v) in md.model_variables.iter().enumerate() {
            self.variable(i, v);
        }
        self.aliases();
    }

    fn variable(&mut self, i: usize, v: &ScalarVariable) {
        let el = if v.name.is_empty() {
            format!("ModelVariables/ScalarVariable[{}]", i + 1)
        } else {
            var_element(v)
        };
        self.variable_name(&el, v);
        let legal = self.combination(&el, v);
        self.start_value(&el, v, legal);
        let declared = self.declared_type(&el, v);
        match &v.kind {
            VariableKind::Real(r) => {
                self.real_attributes(&el, r, declared);
                if let Some(d) = r.derivative {
                    self.derivative(&el, i, d);
                }
            }
            VariableKind::Integer(x) => {
                let (t_min, t_max) = match declared.map(|t| &t.kind) {
                    Some(SimpleTypeKind::Integer { min, max, .. }) => (*min, *max),
                    _ => (None, None),
                };
                self.int_bounds(&el, x.min.or(t_min), x.max.or(t_max), x.start);
            }
            VariableKind::Enumeration(x) => self.enumeration_start(&el, x, declared),
            VariableKind::Boolean(_) | VariableKind::String(_) => {}
        }
    }

    /// A name, and in strict mode its naming convention (FMI 2.0, section 2.2.9).
    fn variable_name(&mut self, el: &str, v: &ScalarVariable) {
        if v.name.is_empty() {
            self.push(el, "name is empty");
        } else if self.strict {
            if let Some(problem) =
                name_problem(&v.name, self.md.variable_naming_convention.as_deref())
            {
                self.push(el, problem);
            }
        }
    }

    /// Causality, variability, initial (FMI 2.0, section 2.2.7), and the types they
    /// allow. Returns whether causality and variability may be combined.
    fn combination(&mut self, el: &str, v: &ScalarVariable) -> bool {
        let legal = allowed_variabilities(v.causality).contains(&v.variability);
        if !legal {
            self.push(
                el,
                format!(
                    "the combination causality=\"{}\" and variability=\"{}\" is not allowed",
                    v.causality, v.variability
                ),
            );
        } else if let Some(init) = v.initial {
            let allowed = allowed_initials(v.causality, v.variability, self.strict);
            if !allowed.contains(&init) {
                self.push(
                    el,
                    format!(
                        "initial=\"{init}\" is not allowed with causality=\"{}\" and variability=\"{}\" (allowed: {})",
                        v.causality,
                        v.variability,
                        names(allowed)
                    ),
                );
            }
        }
        if self.strict
            && v.variability == Variability::Continuous
            && !matches!(v.kind, VariableKind::Real(_))
        {
            self.push(
                el,
                format!(
                    "is of type {} and must not have variability=\"continuous\" (the default; write variability=\"discrete\")",
                    v.kind.type_name()
                ),
            );
        }
        if v.causality == Causality::Independent && !matches!(v.kind, VariableKind::Real(_)) {
            self.push(
                el,
                format!(
                    "the independent variable must be Real, not {}",
                    v.kind.type_name()
                ),
            );
        }
        legal
    }

    /// Whether a start value is required, allowed or forbidden. A missing start that
    /// `initial` requires is only reported for a `legal` combination (an illegal one is
    /// reported already).
    fn start_value(&mut self, el: &str, v: &ScalarVariable, legal: bool) {
        let initial = v.effective_initial();
        if !v.has_start() {
            if v.causality == Causality::Input {
                self.push(el, "has no start value, which causality=\"input\" requires");
            } else if let Some(init @ (Initial::Exact | Initial::Approx)) = initial {
                if legal {
                    self.push(
                        el,
                        format!("has no start value, which initial=\"{init}\" requires"),
                    );
                }
            }
        } else if v.causality == Causality::Independent {
            self.push(
                el,
                "has causality=\"independent\" and must not have a start value",
            );
        } else if self.strict && initial == Some(Initial::Calculated) {
            let how = if v.initial.is_some() {
                "initial=\"calculated\""
            } else {
                "initial=\"calculated\" (the default for this causality and variability)"
            };
            self.push(el, format!("has a start value, which {how} does not allow"));
        }
    }

    /// The simple type a variable declares, if it exists and is of the variable's type.
    fn declared_type(&mut self, el: &str, v: &ScalarVariable) -> Option<&'a SimpleType> {
        let name = v.declared_type()?;
        match self.md.simple_type(name) {
            Some(t) if t.kind.type_name() == v.kind.type_name() => Some(t),
            Some(t) => {
                self.push(
                    el,
                    format!(
                        "declaredType \"{name}\" is of type {}, but the variable is {}",
                        t.kind.type_name(),
                        v.kind.type_name()
                    ),
                );
                None
            }
            None => {
                self.push(
                    el,
                    format!("declaredType \"{name}\" is not defined in TypeDefinitions"),
                );
                None
            }
        }
    }

    /// Units and bounds of a Real, its own or its declared type's.
    fn real_attributes(&mut self, el: &str, r: &RealVar, declared: Option<&SimpleType>) {
        let (t_unit, t_display, t_min, t_max) = match declared.map(|t| &t.kind) {
            Some(SimpleTypeKind::Real {
                unit,
                display_unit,
                min,
                max,
                ..
            }) => (unit.as_deref(), display_unit.as_deref(), *min, *max),
            _ => (None, None, None, None),
        };
        let unit = r.unit.as_deref().or(t_unit);
        let display = r.display_unit.as_deref().or(t_display);
        if r.unit.is_some() || r.display_unit.is_some() {
            self.unit_ref(el, unit, display);
        }
        let min = r.min.or(t_min);
        let max = r.max.or(t_max);
        let f = format_double;
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                self.push(
                    el,
                    format!("min ({}) is greater than max ({})", f(lo), f(hi)),
                );
            }
        }
        if let Some(s) = r.start {
            if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                self.push(
                    el,
                    format!(
                        "start {} is outside [min, max] = [{}, {}]",
                        f(s),
                        min.map_or("-INF".to_owned(), f),
                        max.map_or("INF".to_owned(), f)
                    ),
                );
            }
        }
    }

    /// `derivative="d"` of variable `i` (0-based) names another Real variable.
    fn derivative(&mut self, el: &str, i: usize, d: u32) {
        let n = self.n_vars();
        match self.md.variable_at(d) {
            None => self.push(
                el,
                format!(
                    "derivative=\"{d}\" refers to no variable (there are {n}; indices start at 1)"
                ),
            ),
            Some(_) if usize::try_from(d).ok() == Some(i + 1) => self.push(
                el,
                format!("derivative=\"{d}\" refers to the variable itself"),
            ),
            Some(state) if !matches!(state.kind, VariableKind::Real(_)) => self.push(
                el,
                format!(
                    "derivative=\"{d}\" refers to ScalarVariable \"{}\", which is not Real",
                    state.name
                ),
            ),
            Some(_) => {}
        }
    }

    /// Bounds of an enumeration variable, and its start among the type's items.
    fn enumeration_start(&mut self, el: &str, x: &EnumerationVar, declared: Option<&SimpleType>) {
        let items = match declared.map(|t| &t.kind) {
            Some(SimpleTypeKind::Enumeration { items, .. }) => items.as_slice(),
            _ => &[],
        };
        self.int_bounds(el, x.min, x.max, x.start);
        if let (Some(s), Some(t)) = (x.start, declared) {
            if !items.is_empty() && !items.iter().any(|it| it.value == s) {
                self.push(
                    el,
                    format!(
                        "start {s} is not the value of any item of enumeration \"{}\"",
                        t.name
                    ),
                );
            }
        }
    }

    fn int_bounds(&mut self, el: &str, min: Option<i32>, max: Option<i32>, start: Option<i32>) {
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                self.push(el, format!("min ({lo}) is greater than max ({hi})"));
            }
        }
        if let Some(s) = start {
            if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                let lo = min.map_or("-INF".to_owned(), |x| x.to_string());
                let hi = max.map_or("INF".to_owned(), |x| x.to_string());
                self.push(
                    el,
                    format!("start {s} is outside [min, max] = [{lo}, {hi}]"),
                );
            }
        }
    }

    /// Variables of one base type that share a value reference are aliases of one value;
    /// they must not disagree on the start value.
    fn aliases(&mut self) {
        let md = self.md;
        let mut by_vr: HashMap<(&str, u32), &ScalarVariable> = HashMap::new();
        for v in &md.model_variables {
            let key = (v.kind.value_reference_space(), v.value_reference);
            let Some((start, text)) = start_of(v) else {
                continue;
            };
            match by_vr.get(&key) {
                Some(first) => {
                    if let Some((first_start, first_text)) = start_of(first) {
                        if first_start != start {
                            self.push(
                                var_element(v),
                                format!(
                                    "has valueReference {} like ScalarVariable \"{}\", so the two are one {} value, but their start values differ ({} and {})",
                                    v.value_reference, first.name, key.0, first_text, text
                                ),
                            );
                        }
                    }
                }
                None => {
                    by_vr.insert(key, v);
                }
            }
        }
    }

    fn structure(&mut self) {
        let md = self.md;
        let ms = &md.model_structure;
        let n = self.n_vars();
        for (list_name, list) in [
            ("Outputs", &ms.outputs),
            ("Derivatives", &ms.derivatives),
            ("InitialUnknowns", &ms.initial_unknowns),
        ] {
            let mut seen: HashMap<u32, usize> = HashMap::new();
            for (k, u) in list.iter().enumerate() {
                let el = format!("ModelStructure/{list_name}/Unknown[{}]", k + 1);
                let var = md.variable_at(u.index);
                match var {
                    None => self.push(
                        &el,
                        format!(
                            "index {} is out of range (there are {n} variables; indices start at 1)",
                            u.index
                        ),
                    ),
                    Some(v) => {
                        if let Some(&first) = seen.get(&u.index) {
                            self.push(
                                &el,
                                format!(
                                    "index {} (ScalarVariable \"{}\") is listed more than once (also Unknown[{}])",
                                    u.index,
                                    v.name,
                                    first + 1
                                ),
                            );
                        } else {
                            seen.insert(u.index, k);
                        }
                        self.unknown_target(&el, list_name, v);
                    }
                }
                if let Some(deps) = &u.dependencies {
                    for &d in deps {
                        if md.variable_at(d).is_none() {
                            self.push(
                                &el,
                                format!(
                                    "dependencies refers to variable index {d}, which is out of range (there are {n} variables; indices start at 1)"
                                ),
                            );
                        }
                    }
                }
                match (&u.dependencies, &u.dependencies_kind) {
                    (None, Some(_)) => {
                        self.push(&el, "dependenciesKind is given without dependencies")
                    }
                    (Some(d), Some(k)) if d.len() != k.len() => self.push(
                        &el,
                        format!(
                            "dependencies has {} entries but dependenciesKind has {}",
                            d.len(),
                            k.len()
                        ),
                    ),
                    _ => {}
                }
            }
        }

        let listed: HashSet<u32> = ms.outputs.iter().map(|u| u.index).collect();
        for (i, v) in md.model_variables.iter().enumerate() {
            let index = u32::try_from(i + 1).unwrap_or(u32::MAX);
            if v.causality == Causality::Output && !listed.contains(&index) {
                self.push(
                    var_element(v),
                    "has causality=\"output\" but is not listed in ModelStructure/Outputs",
                );
            }
        }

        if self.strict {
            self.strict_structure();
        }
    }

    fn unknown_target(&mut self, el: &str, list_name: &str, v: &ScalarVariable) {
        match list_name {
            "Outputs" if v.causality != Causality::Output => self.push(
                el,
                format!(
                    "refers to ScalarVariable \"{}\", whose causality is \"{}\", not \"output\"",
                    v.name, v.causality
                ),
            ),
            "Derivatives" => {
                let is_derivative =
                    matches!(&v.kind, VariableKind::Real(r) if r.derivative.is_some());
                if !is_derivative {
                    self.push(
                        el,
                        format!(
                            "refers to ScalarVariable \"{}\", which has no derivative attribute",
                            v.name
                        ),
                    );
                }
            }
            _ => {}
        }
    }

    fn strict_structure(&mut self) {
        let md = self.md;
        let ms = &md.model_structure;

        // InitialUnknowns must be ordered by index.
        for (k, pair) in ms.initial_unknowns.windows(2).enumerate() {
            if pair[1].index < pair[0].index {
                self.push(
                    format!("ModelStructure/InitialUnknowns/Unknown[{}]", k + 2),
                    format!(
                        "index {} comes after index {}; InitialUnknowns must be ordered by index",
                        pair[1].index, pair[0].index
                    ),
                );
            }
        }

        // The exact set of initial unknowns (FMI 2.0, section 2.2.8).
        let calculated_or_approx = |v: &ScalarVariable| {
            matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        let mut expected: Vec<u32> = Vec::new();
        for (i, v) in md.model_variables.iter().enumerate() {
            let index = u32::try_from(i + 1).unwrap_or(u32::MAX);
            if (v.causality == Causality::Output && calculated_or_approx(v))
                || v.causality == Causality::CalculatedParameter
            {
                expected.push(index);
            }
        }
        for u in &ms.derivatives {
            let Some(der) = md.variable_at(u.index) else {
                continue;
            };
            if calculated_or_approx(der) {
                expected.push(u.index);
            }
            if let VariableKind::Real(RealVar {
                derivative: Some(s),
                ..
            }) = &der.kind
            {
                if md.variable_at(*s).is_some_and(calculated_or_approx) {
                    expected.push(*s);
                }
            }
        }
        expected.sort_unstable();
        expected.dedup();
        let mut actual: Vec<u32> = ms.initial_unknowns.iter().map(|u| u.index).collect();
        actual.sort_unstable();
        actual.dedup();
        if expected != actual {
            let show = |list: &[u32]| {
                list.iter()
                    .map(|&i| match md.variable_at(i) {
                        Some(v) => format!("{i} \"{}\"", v.name),
                        None => i.to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            self.push(
                "ModelStructure/InitialUnknowns",
                format!(
                    "does not list the expected variables: expected {{{}}} but found {{{}}}",
                    show(&expected),
                    show(&actual)
                ),
            );
        }

        // Model Exchange needs every state derivative in Derivatives.
        if md.model_exchange.is_some() {
            let listed: HashSet<u32> = ms.derivatives.iter().map(|u| u.index).collect();
            for (i, v) in md.model_variables.iter().enumerate() {
                let index = u32::try_from(i + 1).unwrap_or(u32::MAX);
                if let VariableKind::Real(RealVar {
                    derivative: Some(_),
                    ..
                }) = &v.kind
                {
                    if !listed.contains(&index) {
                        self.push(
                            var_element(v),
                            "is a state derivative but is not listed in ModelStructure/Derivatives (required for Model Exchange)",
                        );
                    }
                }
            }
        }
    }
}
