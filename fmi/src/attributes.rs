//! The standard's words for what a variable is: its causality, variability, initial and
//! type. A file of their own, below the description that reads them and the errors and
//! state rules that name them.

use std::fmt;

/// What a variable is for (`causality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before initialisation (and while stepping, if tunable).
    Parameter,
    /// Computed by the FMU from parameters during initialisation.
    CalculatedParameter,
    /// Set by the importer at each communication point.
    Input,
    /// Computed by the FMU; read after each step.
    Output,
    /// Internal; may be read, not connected.
    Local,
    /// The independent variable (time).
    Independent,
    /// FMI 3: a parameter that changes the structure (array sizes); set in Configuration
    /// Mode, which this crate does not enter.
    StructuralParameter,
}

impl Causality {
    /// The name the standard uses in XML.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
            Causality::StructuralParameter => "structuralParameter",
        }
    }
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// When a variable's value may change (`variability`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    /// Fixed after initialisation.
    Fixed,
    /// Changes only at event instants, or when the importer sets it between steps.
    Tunable,
    /// Changes only at event instants (sample-and-hold between them).
    Discrete,
    /// May change continuously in time (floats only).
    Continuous,
}

impl Variability {
    /// The name the standard uses in XML.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl fmt::Display for Variability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a variable's start value is used (`initial`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// Initialised with the start value.
    Exact,
    /// The start value is a guess for an iteration during initialisation.
    Approx,
    /// Computed during initialisation; a start value has no meaning.
    Calculated,
}

impl Initial {
    /// The name the standard uses in XML.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The type of a variable's value. FMI 2's `Real` is `Float64`, its `Integer` is `Int32`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VariableType {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl VariableType {
    /// The FMI 3 element name; FMI 2 types map to these (Real → Float64, Integer → Int32).
    pub fn as_str(self) -> &'static str {
        match self {
            VariableType::Float32 => "Float32",
            VariableType::Float64 => "Float64",
            VariableType::Int8 => "Int8",
            VariableType::UInt8 => "UInt8",
            VariableType::Int16 => "Int16",
            VariableType::UInt16 => "UInt16",
            VariableType::Int32 => "Int32",
            VariableType::UInt32 => "UInt32",
            VariableType::Int64 => "Int64",
            VariableType::UInt64 => "UInt64",
            VariableType::Boolean => "Boolean",
            VariableType::String => "String",
            VariableType::Binary => "Binary",
            VariableType::Enumeration => "Enumeration",
            VariableType::Clock => "Clock",
        }
    }

    /// Float32 or Float64: the types whose variables may be continuous.
    pub fn is_float(self) -> bool {
        matches!(self, VariableType::Float32 | VariableType::Float64)
    }
}

impl fmt::Display for VariableType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
