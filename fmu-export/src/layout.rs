//! The FMU's variables, derived from a kind's model description and the settings fixed
//! at export: the one list both the XML and the library index by value reference.
//!
//! * `time` (value reference 0), the independent variable.
//! * Real parameters: FMI parameters, start = the value at export, settable before
//!   initialisation ends. NaN marks an optional parameter left unset. One the kind marks
//!   tunable ([`cosim::Variable::is_tunable`]) has variability tunable and may also be set
//!   between steps; the others are fixed.
//! * Integer, boolean, choice, table and file parameters cannot be FMI reals: they are
//!   fixed at export (`--set`, else their default) and appear as constants (causality
//!   local) whose description says so.
//! * Calculated parameters: FMI calculatedParameters, readable once initialised.
//! * Inputs: start = the bench's start value (its default, a `start.` setting, else 0);
//!   an optional input the bench leaves unset (NaN on its wire) starts at 0, or at the end
//!   of its plausible range nearest 0: an importer that does not connect it simulates.
//! * Real parameters, inputs and states carry the kind's plausible range as `min` / `max`
//!   (the ends that are finite).
//! * Outputs: variability continuous for a plant, discrete for a sampled-and-held
//!   component; a state (a start value the bench lets a config set) has initial exact
//!   and its start, the others are calculated.

use cosim::{Causality, ModelDescription, StepTiming, Value, VariableType};

use crate::settings::Settings;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiCausality {
    Independent,
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

impl FmiCausality {
    pub fn as_str(self) -> &'static str {
        match self {
            FmiCausality::Independent => "independent",
            FmiCausality::Parameter => "parameter",
            FmiCausality::CalculatedParameter => "calculatedParameter",
            FmiCausality::Input => "input",
            FmiCausality::Output => "output",
            FmiCausality::Local => "local",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// A variable's FMI type and start value.
#[derive(Debug, Clone, PartialEq)]
pub enum FmiValue {
    /// `Real` (FMI 2) / `Float64` (FMI 3); no start where the value is calculated;
    /// `range` the plausible values (`min`, `max`), if the kind gives them.
    Real {
        unit: String,
        start: Option<f64>,
        range: Option<(f64, f64)>,
    },
    /// A constant `Integer` / `Int64`.
    Integer(i64),
    /// A constant `Boolean`.
    Boolean(bool),
    /// A constant `String`.
    Text(String),
}

/// What a variable is in the component.
#[derive(Debug, Clone, PartialEq)]
pub enum Binding {
    Time,
    /// A real parameter, by name.
    Parameter(String),
    /// A calculated parameter, by name.
    Calculated(String),
    /// The component's input of this index.
    Input(usize),
    /// The component's output of this index; `state` when its start value is settable.
    Output {
        index: usize,
        state: bool,
    },
    /// Fixed at export; the value is the variable's [`FmiValue`].
    Constant,
}

#[derive(Debug, Clone, PartialEq)]
pub struct FmiVariable {
    pub name: String,
    pub value_reference: u32,
    pub causality: FmiCausality,
    pub variability: Variability,
    /// `None` where FMI leaves it out (inputs, the independent variable, constants'
    /// default).
    pub initial: Option<Initial>,
    pub value: FmiValue,
    pub description: String,
    pub binding: Binding,
}

/// Text of a fixed value, as its constant shows it.
pub fn value_text(value: &Value) -> String {
    match value {
        Value::Real(x) => crate::number::number(*x),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::Text(s) => s.clone(),
        Value::Table(rows) => {
            let rows: Vec<String> = rows
                .iter()
                .map(|row| {
                    let cells: Vec<String> =
                        row.iter().map(|x| crate::number::number(*x)).collect();
                    format!("[{}]", cells.join(", "))
                })
                .collect();
            format!("[{}]", rows.join(", "))
        }
    }
}

fn real_of(value: Option<&Value>) -> Option<f64> {
    match value {
        Some(Value::Real(x)) => Some(*x),
        Some(Value::Integer(i)) => Some(*i as f64),
        _ => None,
    }
}

/// The finite start of an input the bench leaves unset: 0, or the end of its plausible
/// range nearest 0.
fn unconnected_start(range: Option<(f64, f64)>) -> f64 {
    match range {
        Some((low, high)) if low <= high => 0.0_f64.clamp(low, high),
        _ => 0.0,
    }
}

/// Why the settings do not give every variable of the FMU what it needs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LayoutError {
    #[error("too many variables for FMI value references")]
    TooManyVariables,
    #[error("parameter '{parameter}' has no real value")]
    NoRealValue { parameter: String },
    #[error("parameter '{parameter}' has no value")]
    NoValue { parameter: String },
    #[error("input '{input}' has no start value")]
    NoInputStart { input: String },
    #[error("state '{state}' has no start value")]
    NoStateStart { state: String },
}

/// The variables of an FMU of `description` with `settings`, value reference = index.
pub fn variables(
    description: &ModelDescription,
    settings: &Settings,
) -> Result<Vec<FmiVariable>, LayoutError> {
    let mut out = vec![FmiVariable {
        name: "time".into(),
        value_reference: 0,
        causality: FmiCausality::Independent,
        variability: Variability::Continuous,
        initial: None,
        value: FmiValue::Real {
            unit: "s".into(),
            start: None,
            range: None,
        },
        description: "simulation time".into(),
        binding: Binding::Time,
    }];
    let output_variability = match description.timing {
        StepTiming::Continuous => Variability::Continuous,
        StepTiming::Discrete => Variability::Discrete,
    };
    let (mut input, mut output) = (0, 0);
    for v in &description.variables {
        let mut push = |causality, variability, initial, value, text: String, binding| {
            let value_reference =
                u32::try_from(out.len()).map_err(|_| LayoutError::TooManyVariables)?;
            out.push(FmiVariable {
                name: v.name.clone(),
                value_reference,
                causality,
                variability,
                initial,
                value,
                description: text,
                binding,
            });
            Ok::<(), LayoutError>(())
        };
        let given = settings.parameters.get(&v.name);
        let unset = |x: f64| if x.is_nan() { " (NaN: not set)" } else { "" };
        match (v.causality, &v.ty) {
            (Causality::Parameter, VariableType::Real) => {
                let x = match real_of(given) {
                    Some(x) => x,
                    None if v.optional => f64::NAN,
                    None => {
                        return Err(LayoutError::NoRealValue {
                            parameter: v.name.clone(),
                        })
                    }
                };
                let real = FmiValue::Real {
                    unit: v.unit.clone(),
                    start: Some(x),
                    range: v.range,
                };
                let text = format!("{}{}", v.description, unset(x));
                let binding = Binding::Parameter(v.name.clone());
                let variability = if v.is_tunable() {
                    Variability::Tunable
                } else {
                    Variability::Fixed
                };
                push(
                    FmiCausality::Parameter,
                    variability,
                    Some(Initial::Exact),
                    real,
                    text,
                    binding,
                )?;
            }
            (Causality::Parameter, ty) => {
                let value = given.ok_or_else(|| LayoutError::NoValue {
                    parameter: v.name.clone(),
                })?;
                let shown = value_text(value);
                let fmi = match (ty, value) {
                    (VariableType::Integer, Value::Integer(i)) => FmiValue::Integer(*i),
                    (VariableType::Boolean, Value::Boolean(b)) => FmiValue::Boolean(*b),
                    _ => FmiValue::Text(shown.clone()),
                };
                let what = match ty {
                    VariableType::File => " (a file in resources/)",
                    VariableType::Table(_) => " (rows, SI)",
                    _ => "",
                };
                let text = format!(
                    "{}; fixed at export{what}: orchestrator export-fmu --set {}=…",
                    v.description, v.name
                );
                push(
                    FmiCausality::Local,
                    Variability::Constant,
                    None,
                    fmi,
                    text,
                    Binding::Constant,
                )?;
            }
            (Causality::CalculatedParameter, _) => {
                let real = FmiValue::Real {
                    unit: v.unit.clone(),
                    start: None,
                    range: None,
                };
                push(
                    FmiCausality::CalculatedParameter,
                    Variability::Fixed,
                    Some(Initial::Calculated),
                    real,
                    v.description.clone(),
                    Binding::Calculated(v.name.clone()),
                )?;
            }
            (Causality::Input, _) => {
                let start = settings
                    .input_starts
                    .get(input)
                    .filter(|(name, _)| *name == v.name)
                    .map(|(_, x)| *x)
                    .ok_or_else(|| LayoutError::NoInputStart {
                        input: v.name.clone(),
                    })?;
                let (start, text) = if start.is_nan() {
                    let start = unconnected_start(v.range);
                    let text = format!(
                        "{} (unset in the bench, NaN there; starts at {})",
                        v.description,
                        crate::number::number(start)
                    );
                    (start, text)
                } else {
                    (start, v.description.clone())
                };
                let real = FmiValue::Real {
                    unit: v.unit.clone(),
                    start: Some(start),
                    range: v.range,
                };
                push(
                    FmiCausality::Input,
                    Variability::Continuous,
                    None,
                    real,
                    text,
                    Binding::Input(input),
                )?;
                input += 1;
            }
            (Causality::Output, _) => {
                let start = if v.start_settable {
                    Some(real_of(given).ok_or_else(|| LayoutError::NoStateStart {
                        state: v.name.clone(),
                    })?)
                } else {
                    None
                };
                let initial = if start.is_some() {
                    Initial::Exact
                } else {
                    Initial::Calculated
                };
                let real = FmiValue::Real {
                    unit: v.unit.clone(),
                    start,
                    range: v.start_settable.then_some(v.range).flatten(),
                };
                let binding = Binding::Output {
                    index: output,
                    state: v.start_settable,
                };
                push(
                    FmiCausality::Output,
                    output_variability,
                    Some(initial),
                    real,
                    v.description.clone(),
                    binding,
                )?;
                output += 1;
            }
            // A local is internal to the component: it has no value the API could read.
            (Causality::Local, _) => {}
        }
    }
    Ok(out)
}
