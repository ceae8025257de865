//! Values to set on variables, parsed from text or checked against a variable's type.

use model_description::xml::parse_boolean;

use crate::error::Result;
use crate::fmi::{BaseType, Instance, VarInfo};

/// A value to set on a variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// For a Real variable.
    Real(f64),
    /// For an Integer or Enumeration variable.
    Integer(i32),
    /// For a Boolean variable.
    Boolean(bool),
    /// For a String variable (or an enumeration item's name).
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
            BaseType::Boolean => parse_boolean(text).map(Value::Boolean).ok_or_else(|| {
                format!(
                    "'{text}' is not a Boolean (variable '{}'; expected true, false, 1 or 0)",
                    var.name
                )
            }),
            BaseType::String => Ok(Value::String(text.to_owned())),
        }
    }

    /// Checks that this value fits `var`'s type and its declared range (the
    /// FMU would refuse it later, without the place it was given), converting
    /// integers to reals.
    pub fn coerce(self, var: &VarInfo) -> std::result::Result<Value, String> {
        let value = self.coerce_type(var)?;
        let number = match value {
            Value::Real(x) => Some(x),
            Value::Integer(i) => Some(f64::from(i)),
            Value::Boolean(_) | Value::String(_) => None,
        };
        match number.and_then(|x| var.out_of_range(x)) {
            Some(why) => Err(format!("variable '{}': {why}", var.name)),
            None => Ok(value),
        }
    }

    fn coerce_type(self, var: &VarInfo) -> std::result::Result<Value, String> {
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
