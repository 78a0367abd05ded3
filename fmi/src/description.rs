//! The model description (`modelDescription.xml`) as owned Rust values.
//!
//! FMI 2 and FMI 3 describe the same things with different XML; both are read into these
//! one set of types so that the code above never asks which version it has, except where
//! the standards really differ (FMI 3's extra integer types, arrays and clocks).
//! FMI 2's `Real` is [`VariableType::Float64`] and its `Integer` is [`VariableType::Int32`].

mod common;
mod fmi2;
mod fmi3;
mod xml;

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

pub use crate::attributes::{Causality, Initial, Variability, VariableType};
use crate::error::{FmuError, ShapeError};
use crate::value::Value;

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FmiVersion::Fmi2 => "FMI 2.0",
            FmiVersion::Fmi3 => "FMI 3.0",
        })
    }
}

/// One dimension of an FMI 3 array variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// `<Dimension start="n"/>`.
    Fixed(u64),
    /// `<Dimension valueReference="vr"/>`: the size is the value of a structural parameter.
    Variable(u32),
}

/// One variable of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// As declared, or the standard's default for the causality and variability; `None`
    /// where the standard gives none (inputs, the independent variable).
    pub initial: Option<Initial>,
    pub variable_type: VariableType,
    /// The name of the type definition the variable refers to, if any.
    pub declared_type: Option<String>,
    /// The variable's own unit, or else that of its declared type.
    pub unit: Option<String>,
    /// The start value: empty if none, one value for a scalar, all elements of an array.
    pub start: Vec<Value>,
    /// `min` / `max`: the variable's own, or else its declared type's (numbers only).
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// FMI 3 `<Dimension>`s; empty for a scalar.
    pub dimensions: Vec<Dimension>,
    /// Position in [`ModelDescription::variables`]; ties a `&Variable` to its FMU.
    pub(crate) index: usize,
}

impl Variable {
    /// An FMI 3 array: parsed and described, but not usable as a signal.
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }
}

/// A unit of `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: String,
    /// The unit in SI base units, if the FMU says.
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// A unit in SI base units: `value_SI = factor · value + offset`, with the exponents of
/// kg, m, s, A, K, mol, cd and rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// A unit for showing values: `value_display = factor · value + offset` (or its inverse).
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
    /// FMI 3: `value_display = 1 / value` before factor and offset.
    pub inverse: bool,
}

/// A type of `<TypeDefinitions>` (FMI 2 `<SimpleType>`, FMI 3 `<Float64Type>` …).
#[derive(Debug, Clone, PartialEq)]
pub struct TypeDefinition {
    pub name: String,
    pub base_type: VariableType,
    pub description: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    /// `min` / `max` of a numeric type.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The items of an enumeration type; empty for other types.
    pub items: Vec<EnumerationItem>,
}

/// One item of an enumeration type.
#[derive(Debug, Clone, PartialEq)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i64,
    pub description: Option<String>,
}

/// `<DefaultExperiment>`: what the FMU's author suggests; every field is optional.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// The `<CoSimulation>` element: the model identifier and the capability flags.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    /// The binary's file name without extension.
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    /// FMI 3.
    pub provides_adjoint_derivatives: bool,
    /// Whether `doStep` accepts a different step size at each call.
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// FMI 2.
    pub can_run_asynchronously: bool,
    /// FMI 2.
    pub can_not_use_memory_management_functions: bool,
    /// FMI 3: the FMU's internal fixed step, if it has one.
    pub fixed_internal_step_size: Option<f64>,
    /// FMI 3.
    pub might_return_early_from_do_step: bool,
    /// FMI 3.
    pub can_return_early_after_intermediate_update: bool,
    /// FMI 3.
    pub has_event_mode: bool,
    /// FMI 3.
    pub provides_intermediate_update: bool,
    /// FMI 3.
    pub provides_evaluate_discrete_states: bool,
    /// FMI 3.
    pub recommended_intermediate_input_smoothness: i32,
}

/// The `<ModelExchange>` element: the model identifier, the capability flags the
/// importer acts on, and the sizes of the continuous part (from `<ModelStructure>`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelExchange {
    /// The binary's file name without extension.
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    /// Whether `completedIntegratorStep` must be called after every integrator step
    /// (FMI 2: not `completedIntegratorStepNotNeeded`; FMI 3: `needsCompletedIntegratorStep`).
    pub needs_completed_integrator_step: bool,
    /// The continuous states: FMI 2 `<Derivatives>` unknowns, FMI 3
    /// `<ContinuousStateDerivative>` elements (an FMI 3 instance is asked again).
    pub number_of_continuous_states: usize,
    /// FMI 2 `numberOfEventIndicators`, FMI 3 `<EventIndicator>` elements.
    pub number_of_event_indicators: usize,
}

/// A `<LogCategories>` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

/// Which C getter and setter family reaches a variable; FMI 2 value references are unique
/// only within one family (a Real and an Integer may share a number).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Access {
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
    Clock,
}

impl Access {
    pub(crate) fn of(variable_type: VariableType, version: FmiVersion) -> Access {
        match variable_type {
            VariableType::Float32 => Access::Float32,
            VariableType::Float64 => Access::Float64,
            VariableType::Int8 => Access::Int8,
            VariableType::UInt8 => Access::UInt8,
            VariableType::Int16 => Access::Int16,
            VariableType::UInt16 => Access::UInt16,
            VariableType::Int32 => Access::Int32,
            VariableType::UInt32 => Access::UInt32,
            VariableType::Int64 => Access::Int64,
            VariableType::UInt64 => Access::UInt64,
            VariableType::Boolean => Access::Boolean,
            VariableType::String => Access::String,
            VariableType::Binary => Access::Binary,
            VariableType::Clock => Access::Clock,
            VariableType::Enumeration => match version {
                FmiVersion::Fmi2 => Access::Int32,
                FmiVersion::Fmi3 => Access::Int64,
            },
        }
    }

    pub(crate) fn as_str(self) -> &'static str {
        match self {
            Access::Float32 => "Float32",
            Access::Float64 => "Float64",
            Access::Int8 => "Int8",
            Access::UInt8 => "UInt8",
            Access::Int16 => "Int16",
            Access::UInt16 => "UInt16",
            Access::Int32 => "Int32",
            Access::UInt32 => "UInt32",
            Access::Int64 => "Int64",
            Access::UInt64 => "UInt64",
            Access::Boolean => "Boolean",
            Access::String => "String",
            Access::Binary => "Binary",
            Access::Clock => "Clock",
        }
    }
}

/// An FMU's model description.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: FmiVersion,
    pub model_name: String,
    /// FMI 3 `instantiationToken`, FMI 2 `guid`: checked by the binary at instantiation.
    pub instantiation_token: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    /// The Co-Simulation interface, if the FMU has one.
    pub co_simulation: Option<CoSimulation>,
    /// The Model Exchange interface, if the FMU has one.
    pub model_exchange: Option<ModelExchange>,
    /// Whether the FMU offers Model Exchange (`model_exchange.is_some()`).
    pub has_model_exchange: bool,
    pub default_experiment: DefaultExperiment,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<TypeDefinition>,
    pub log_categories: Vec<LogCategory>,
    variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
    by_reference: HashMap<(Access, u32), Vec<usize>>,
}

impl ModelDescription {
    /// Reads a model description. `file` only names the source in error messages.
    ///
    /// Refuses FMI versions other than 2.0 and 3.0 and FMUs with neither Co-Simulation nor
    /// Model Exchange.
    pub fn from_xml(text: &str, file: impl Into<PathBuf>) -> Result<ModelDescription, FmuError> {
        let file = file.into();
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let document = roxmltree::Document::parse(text).map_err(|error| {
            let position = error.pos();
            FmuError::Xml {
                file: file.clone(),
                line: position.row,
                column: position.col,
                message: error.to_string(),
            }
        })?;
        let source = xml::Source::new(&file, &document);
        let root = document.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(source.invalid(
                root,
                "the root element must be <fmiModelDescription>".to_string(),
            ));
        }
        let version = source.required(root, "fmiVersion")?;
        let parsed = match fmi_version(version) {
            Some(FmiVersion::Fmi2) => fmi2::parse(&source, root)?,
            Some(FmiVersion::Fmi3) => fmi3::parse(&source, root)?,
            None => {
                return Err(FmuError::UnsupportedFmiVersion {
                    file,
                    version: version.to_string(),
                })
            }
        };
        Ok(parsed)
    }

    /// Reads `modelDescription.xml` from a file.
    pub fn from_file(path: &Path) -> Result<ModelDescription, FmuError> {
        let bytes = std::fs::read(path).map_err(|source| FmuError::Io {
            path: path.to_path_buf(),
            action: "read the model description",
            source,
        })?;
        let text = utf8(&bytes, path)?;
        ModelDescription::from_xml(text, path)
    }

    /// The identifier that names the binary: the Co-Simulation interface's, else the
    /// Model Exchange interface's (one binary per FMU: an FMU whose interfaces name
    /// different binaries is run through the one named here).
    pub fn model_identifier(&self) -> &str {
        match (&self.co_simulation, &self.model_exchange) {
            (Some(cs), _) => &cs.model_identifier,
            (None, Some(me)) => &me.model_identifier,
            (None, None) => "",
        }
    }

    /// The interfaces it has, for messages: `Co-Simulation, Model Exchange`.
    pub fn interfaces(&self) -> String {
        let mut names = Vec::new();
        if self.co_simulation.is_some() {
            names.push("Co-Simulation");
        }
        if self.model_exchange.is_some() {
            names.push("Model Exchange");
        }
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    }

    /// Every variable, in the order of the XML.
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// The variable of this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.by_name
            .get(name)
            .and_then(|&index| self.variables.get(index))
    }

    /// The variables of one causality, in the order of the XML.
    pub fn variables_with(&self, causality: Causality) -> impl Iterator<Item = &Variable> + '_ {
        self.variables
            .iter()
            .filter(move |variable| variable.causality == causality)
    }

    /// The unit definition of this name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.iter().find(|unit| unit.name == name)
    }

    /// The type definition of this name.
    pub fn type_definition(&self, name: &str) -> Option<&TypeDefinition> {
        self.type_definitions
            .iter()
            .find(|definition| definition.name == name)
    }

    /// The variables reached through one getter/setter family with this value reference
    /// (several only for FMI 2 aliases), in the order of the XML.
    pub(crate) fn by_reference(
        &self,
        access: Access,
        value_reference: u32,
    ) -> impl Iterator<Item = &Variable> + '_ {
        self.by_reference
            .get(&(access, value_reference))
            .into_iter()
            .flatten()
            .filter_map(|&index| self.variables.get(index))
    }

    /// Whether `variable` is this description's (not a copy from another FMU).
    /// The element count of each dimension of an FMI 3 array variable (empty for a
    /// scalar): `<Dimension start>`, or the start value of the structural parameter (or
    /// constant) a `<Dimension valueReference>` names, as the FMU is instantiated (before
    /// any Configuration Mode). The reason when a dimension names no such variable.
    pub fn shape(&self, variable: &Variable) -> Result<Vec<usize>, ShapeError> {
        variable
            .dimensions
            .iter()
            .map(|dimension| match *dimension {
                Dimension::Fixed(n) => usize::try_from(n).map_err(|_| ShapeError::TooLarge(n)),
                Dimension::Variable(vr) => {
                    let size = self
                        .variables
                        .iter()
                        .find(|v| v.value_reference == vr && !v.is_array())
                        .ok_or(ShapeError::NoSuchDimension(vr))?;
                    size.start
                        .first()
                        .and_then(Value::to_f64)
                        .filter(|x| x.fract() == 0.0 && *x >= 0.0 && *x <= 1e9)
                        .map(|x| x as usize)
                        .ok_or_else(|| ShapeError::NoWholeStart(size.name.clone()))
                }
            })
            .collect()
    }

    /// The number of elements of an array variable (1 for a scalar).
    pub fn element_count(&self, variable: &Variable) -> Result<usize, ShapeError> {
        Ok(self.shape(variable)?.iter().product())
    }

    pub(crate) fn owns(&self, variable: &Variable) -> bool {
        self.variables.get(variable.index).is_some_and(|own| {
            own.name == variable.name
                && own.value_reference == variable.value_reference
                && own.variable_type == variable.variable_type
        })
    }

    /// Builds the description and its look-up tables from what a parser read.
    fn assemble(parts: Parts, source: &xml::Source<'_, '_>) -> Result<ModelDescription, FmuError> {
        let Parts {
            header,
            mut variables,
        } = parts;
        let mut by_name = HashMap::with_capacity(variables.len());
        let mut by_reference: HashMap<(Access, u32), Vec<usize>> =
            HashMap::with_capacity(variables.len());
        for (index, (variable, node_position)) in variables.iter_mut().enumerate() {
            variable.index = index;
            if by_name.insert(variable.name.clone(), index).is_some() {
                return Err(source.invalid_at(
                    *node_position,
                    "ModelVariables",
                    format!("two variables are named '{}'", variable.name),
                ));
            }
            let access = Access::of(variable.variable_type, header.fmi_version);
            by_reference
                .entry((access, variable.value_reference))
                .or_default()
                .push(index);
        }
        Ok(ModelDescription {
            fmi_version: header.fmi_version,
            model_name: header.model_name,
            instantiation_token: header.instantiation_token,
            description: header.description,
            generation_tool: header.generation_tool,
            has_model_exchange: header.model_exchange.is_some(),
            co_simulation: header.co_simulation,
            model_exchange: header.model_exchange,
            default_experiment: header.default_experiment,
            unit_definitions: header.unit_definitions,
            type_definitions: header.type_definitions,
            log_categories: header.log_categories,
            variables: variables
                .into_iter()
                .map(|(variable, _)| variable)
                .collect(),
            by_name,
            by_reference,
        })
    }
}

/// What both version parsers produce: everything but the variables, then the variables
/// with the XML position of each (for duplicate-name errors).
struct Parts {
    header: Header,
    variables: Vec<(Variable, usize)>,
}

struct Header {
    fmi_version: FmiVersion,
    model_name: String,
    instantiation_token: String,
    description: Option<String>,
    generation_tool: Option<String>,
    co_simulation: Option<CoSimulation>,
    model_exchange: Option<ModelExchange>,
    default_experiment: DefaultExperiment,
    unit_definitions: Vec<Unit>,
    type_definitions: Vec<TypeDefinition>,
    log_categories: Vec<LogCategory>,
}

/// FMI 2.0.x writes "2.0"; FMI 3.0.x writes "3.0" (maintenance releases may add ".x").
fn fmi_version(text: &str) -> Option<FmiVersion> {
    let text = text.trim();
    if text == "2.0" {
        Some(FmiVersion::Fmi2)
    } else if text == "3.0"
        || text.strip_prefix("3.0.").is_some_and(|patch| {
            !patch.is_empty() && patch.bytes().all(|byte| byte.is_ascii_digit())
        })
    {
        Some(FmiVersion::Fmi3)
    } else {
        None
    }
}

/// The standard's default `initial` for a causality and variability (FMI 2 and 3 agree).
fn default_initial(causality: Causality, variability: Variability) -> Option<Initial> {
    match (causality, variability) {
        (Causality::Parameter | Causality::StructuralParameter, _) => Some(Initial::Exact),
        (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
        (Causality::Output | Causality::Local, Variability::Constant) => Some(Initial::Exact),
        (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
        (Causality::Input | Causality::Independent, _) => None,
    }
}

pub(crate) fn utf8<'a>(bytes: &'a [u8], file: &Path) -> Result<&'a str, FmuError> {
    std::str::from_utf8(bytes).map_err(|error| {
        let valid = bytes.get(..error.valid_up_to()).unwrap_or(bytes);
        let (line, column) = line_and_column(valid);
        FmuError::Xml {
            file: file.to_path_buf(),
            line,
            column,
            message: "the model description is not UTF-8".to_string(),
        }
    })
}

/// Line and column (1-based) just after `prefix`.
fn line_and_column(prefix: &[u8]) -> (u32, u32) {
    let line = prefix.iter().filter(|&&byte| byte == b'\n').count() + 1;
    let column = prefix
        .iter()
        .rev()
        .take_while(|&&byte| byte != b'\n')
        .count()
        + 1;
    (
        u32::try_from(line).unwrap_or(u32::MAX),
        u32::try_from(column).unwrap_or(u32::MAX),
    )
}

#[cfg(test)]
mod tests;
