//! Parameter and start values as a component receives them: SI, complete, validated.

use std::collections::BTreeMap;

use crate::error::ComponentError;

/// Rows of numbers (a profile, a map). Every row has the same number of columns.
pub type Table = Vec<Vec<f64>>;

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    /// A choice or a file path (already resolved against the config's folder).
    Text(String),
    Table(Table),
}

impl Value {
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Real(_) => "real",
            Value::Integer(_) => "integer",
            Value::Boolean(_) => "boolean",
            Value::Text(_) => "text",
            Value::Table(_) => "table",
        }
    }
}

/// The values a component is configured with: every parameter of its description (the
/// config's or the default) and the start values of its states, by variable name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Parameters {
    values: BTreeMap<String, Value>,
}

impl Parameters {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn set(&mut self, name: impl Into<String>, value: Value) {
        self.values.insert(name.into(), value);
    }

    pub fn get(&self, name: &str) -> Option<&Value> {
        self.values.get(name)
    }

    pub fn iter(&self) -> impl Iterator<Item = (&String, &Value)> {
        self.values.iter()
    }

    fn require(&self, name: &str) -> Result<&Value, ComponentError> {
        self.values
            .get(name)
            .ok_or_else(|| ComponentError::new(format!("parameter '{name}' is missing")))
    }

    fn mismatch(name: &str, wanted: &str, got: &Value) -> ComponentError {
        ComponentError::new(format!(
            "parameter '{name}' must be {wanted}, not {}",
            got.type_name()
        ))
    }

    pub fn real(&self, name: &str) -> Result<f64, ComponentError> {
        match self.require(name)? {
            Value::Real(x) => Ok(*x),
            Value::Integer(i) => Ok(*i as f64),
            other => Err(Self::mismatch(name, "a number", other)),
        }
    }

    pub fn integer(&self, name: &str) -> Result<i64, ComponentError> {
        match self.require(name)? {
            Value::Integer(i) => Ok(*i),
            other => Err(Self::mismatch(name, "an integer", other)),
        }
    }

    pub fn boolean(&self, name: &str) -> Result<bool, ComponentError> {
        match self.require(name)? {
            Value::Boolean(b) => Ok(*b),
            other => Err(Self::mismatch(name, "true or false", other)),
        }
    }

    pub fn text(&self, name: &str) -> Result<&str, ComponentError> {
        match self.require(name)? {
            Value::Text(s) => Ok(s),
            other => Err(Self::mismatch(name, "a word", other)),
        }
    }

    pub fn table(&self, name: &str) -> Result<&Table, ComponentError> {
        match self.require(name)? {
            Value::Table(t) => Ok(t),
            other => Err(Self::mismatch(name, "a table", other)),
        }
    }

    /// A real that must be finite and strictly positive (a mass, a length, a stiffness).
    pub fn positive(&self, name: &str) -> Result<f64, ComponentError> {
        let x = self.real(name)?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(ComponentError::new(format!(
                "parameter '{name}' must be > 0, got {x}"
            )))
        }
    }

    /// A real that must be finite.
    pub fn finite(&self, name: &str) -> Result<f64, ComponentError> {
        let x = self.real(name)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ComponentError::new(format!(
                "parameter '{name}' must be finite, got {x}"
            )))
        }
    }
}
