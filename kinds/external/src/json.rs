//! The model description an external component prints for `--describe`: one JSON object
//! (`docs/PROTOCOL.md`, "Describing a component"), read strictly — an unknown key is an
//! error, so that a misspelt field is found — and checked as the bench checks its own
//! kinds: names, causalities, types, SI units, defaults of the right type.

use cosim::{Causality, ModelDescription, Role, StepTiming, Value, Variable, VariableType};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Described {
    protocol: u32,
    kind: String,
    role: String,
    timing: String,
    #[serde(default)]
    summary: String,
    variables: Vec<DescribedVariable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DescribedVariable {
    name: String,
    causality: String,
    #[serde(rename = "type", default = "real")]
    ty: String,
    #[serde(default = "dimensionless")]
    unit: String,
    #[serde(default)]
    start: Option<serde_json::Value>,
    #[serde(default)]
    optional: bool,
    #[serde(default)]
    choices: Vec<String>,
    #[serde(default)]
    columns: Vec<String>,
    #[serde(default)]
    range: Option<[f64; 2]>,
    #[serde(default)]
    tunable: bool,
    #[serde(default)]
    description: String,
}

fn real() -> String {
    "real".into()
}

fn dimensionless() -> String {
    "1".into()
}

/// What is wrong with what `--describe` printed.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error("--describe printed text that is not UTF-8: {0}")]
    NotUtf8(std::str::Utf8Error),
    #[error("--describe printed no valid description (docs/PROTOCOL.md): {0}")]
    NotADescription(serde_json::Error),
    #[error("it speaks protocol {printed}, this orchestrator {ours}")]
    Protocol { printed: u32, ours: u32 },
    #[error("kind '{kind}' is not a name (letters, digits and '_', at most 64)")]
    KindName { kind: String },
    #[error("role '{role}' is not one of: plant, controller, source")]
    Role { role: String },
    #[error("timing '{timing}' is not one of: discrete, continuous")]
    Timing { timing: String },
    #[error("more than {MAX_VARIABLES} variables")]
    TooManyVariables,
    #[error("variables[{index}] '{name}': {error}")]
    Variable {
        index: usize,
        name: String,
        error: VariableError,
    },
    #[error("variables[{index}] '{name}': declared twice")]
    DeclaredTwice { index: usize, name: String },
}

/// What is wrong with one variable of a description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VariableError {
    #[error("not a name (letters, digits and '_', at most 64)")]
    NotAName,
    #[error("causality '{0}' is not one of: parameter, input, output")]
    Causality(String),
    #[error("a choice lists its words: \"choices\": [\"a\", \"b\"]")]
    ChoiceWithoutWords,
    #[error("a table names the SI unit of each column: \"columns\": [\"s\", \"rad\"]")]
    TableWithoutColumns,
    #[error("type '{0}' is not one of: real, integer, boolean, choice, file, table")]
    Type(String),
    #[error("\"choices\" belongs to a choice")]
    ChoicesOutsideChoice,
    #[error("\"columns\" belongs to a table")]
    ColumnsOutsideTable,
    #[error("inputs and outputs are real (the samples carry f64)")]
    NotReal,
    #[error("unit '{unit}' is not SI: declare '{si}' (a config may still give {unit})")]
    NotSi { unit: String, si: String },
    #[error("unknown unit '{0}'")]
    UnknownUnit(String),
    #[error("a {0} has no unit")]
    UnitOfNonReal(String),
    #[error("an output takes no start value and is never optional")]
    OutputStartOrOptional,
    #[error("optional means: no default; give one or the other")]
    OptionalWithStart,
    #[error("its start must be {wanted}, not {value}")]
    StartType {
        wanted: &'static str,
        value: serde_json::Value,
    },
    #[error("its start '{word}' is not one of: {}", choices.join(", "))]
    StartNotAChoice { word: String, choices: Vec<String> },
    #[error("a file parameter takes no default: the config names the file")]
    FileStart,
    #[error("a row of its start has {cells} numbers, {columns} columns")]
    StartRowWidth { cells: usize, columns: usize },
    #[error("a range belongs to a real parameter or input")]
    RangeMisplaced,
    #[error("its range [{low}, {high}] is empty")]
    RangeEmpty { low: f64, high: f64 },
    #[error("only a real parameter can be tunable (an override sets it between steps)")]
    TunableNotRealParameter,
    /// The variable's own words for why its start is out of its range.
    #[error("its start: {0}")]
    StartOutOfRange(String),
}

/// Most variables a description may declare.
const MAX_VARIABLES: usize = 4096;

/// A name as the bench's own: a letter or `_`, then letters, digits or `_`.
fn valid_name(name: &str, max: usize) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name.len() <= max
}

/// An SI unit the bench knows (a variable is declared in SI; configs may use others).
fn si_unit(unit: &str) -> Result<(), VariableError> {
    match cosim::units::find(unit) {
        Some(u) if u.symbol == u.si => Ok(()),
        Some(u) => Err(VariableError::NotSi {
            unit: unit.to_string(),
            si: u.si.to_string(),
        }),
        None => Err(VariableError::UnknownUnit(unit.to_string())),
    }
}

/// Parses and checks what `--describe` printed.
pub fn parse(printed: &[u8]) -> Result<ModelDescription, DescriptionError> {
    let text = std::str::from_utf8(printed).map_err(DescriptionError::NotUtf8)?;
    let d: Described = serde_json::from_str(text).map_err(DescriptionError::NotADescription)?;
    let version = transport::samples::PROTOCOL_VERSION;
    if d.protocol != version {
        return Err(DescriptionError::Protocol {
            printed: d.protocol,
            ours: version,
        });
    }
    if !valid_name(&d.kind, 64) {
        return Err(DescriptionError::KindName { kind: d.kind });
    }
    let role = match d.role.as_str() {
        "plant" => Role::Plant,
        "controller" => Role::Controller,
        "source" => Role::Source,
        other => {
            return Err(DescriptionError::Role {
                role: other.to_string(),
            })
        }
    };
    let timing = match d.timing.as_str() {
        "discrete" => StepTiming::Discrete,
        "continuous" => StepTiming::Continuous,
        other => {
            return Err(DescriptionError::Timing {
                timing: other.to_string(),
            })
        }
    };
    if d.variables.len() > MAX_VARIABLES {
        return Err(DescriptionError::TooManyVariables);
    }
    let mut variables: Vec<Variable> = Vec::with_capacity(d.variables.len());
    for (i, v) in d.variables.into_iter().enumerate() {
        let name = v.name.clone();
        let variable = variable(v).map_err(|error| DescriptionError::Variable {
            index: i,
            name: name.clone(),
            error,
        })?;
        if variables.iter().any(|w| w.name == variable.name) {
            return Err(DescriptionError::DeclaredTwice { index: i, name });
        }
        variables.push(variable);
    }
    Ok(ModelDescription {
        kind: d.kind,
        role,
        timing,
        summary: d.summary,
        variables,
    })
}

fn variable(v: DescribedVariable) -> Result<Variable, VariableError> {
    if !valid_name(&v.name, 64) {
        return Err(VariableError::NotAName);
    }
    let causality = match v.causality.as_str() {
        "parameter" => Causality::Parameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        other => return Err(VariableError::Causality(other.to_string())),
    };
    let ty = match v.ty.as_str() {
        "real" => VariableType::Real,
        "integer" => VariableType::Integer,
        "boolean" => VariableType::Boolean,
        "choice" if v.choices.is_empty() => return Err(VariableError::ChoiceWithoutWords),
        "choice" => VariableType::Choice(v.choices.clone()),
        "file" => VariableType::File,
        "table" if v.columns.is_empty() => return Err(VariableError::TableWithoutColumns),
        "table" => VariableType::Table(v.columns.clone()),
        other => return Err(VariableError::Type(other.to_string())),
    };
    if !v.choices.is_empty() && v.ty != "choice" {
        return Err(VariableError::ChoicesOutsideChoice);
    }
    if !v.columns.is_empty() && v.ty != "table" {
        return Err(VariableError::ColumnsOutsideTable);
    }
    if causality != Causality::Parameter && ty != VariableType::Real {
        return Err(VariableError::NotReal);
    }
    match &ty {
        VariableType::Real => si_unit(&v.unit)?,
        VariableType::Table(columns) => {
            for c in columns {
                si_unit(c)?;
            }
        }
        _ if v.unit != "1" => return Err(VariableError::UnitOfNonReal(v.ty.clone())),
        _ => {}
    }
    if causality == Causality::Output && (v.start.is_some() || v.optional) {
        return Err(VariableError::OutputStartOrOptional);
    }
    if v.optional && v.start.is_some() {
        return Err(VariableError::OptionalWithStart);
    }
    let start = match &v.start {
        None => None,
        Some(value) => Some(start_value(value, &ty)?),
    };
    let mut variable = Variable {
        ty,
        start,
        ..Variable::new(v.name, causality, v.unit, v.description)
    };
    if v.optional {
        variable = variable.optional();
    }
    if v.tunable {
        if variable.causality != Causality::Parameter || variable.ty != VariableType::Real {
            return Err(VariableError::TunableNotRealParameter);
        }
        variable = variable.tunable();
    }
    if let Some([low, high]) = v.range {
        if variable.ty != VariableType::Real || variable.causality == Causality::Output {
            return Err(VariableError::RangeMisplaced);
        }
        if low.is_nan() || high.is_nan() || low > high {
            return Err(VariableError::RangeEmpty { low, high });
        }
        variable = variable.range(low, high);
        let start = match variable.start {
            Some(Value::Real(x)) => Some(x),
            _ => None,
        };
        if let Some(why) = start.and_then(|x| variable.out_of_range(x)) {
            return Err(VariableError::StartOutOfRange(why));
        }
    }
    Ok(variable)
}

fn start_value(value: &serde_json::Value, ty: &VariableType) -> Result<Value, VariableError> {
    let wrong = |wanted: &'static str| VariableError::StartType {
        wanted,
        value: value.clone(),
    };
    Ok(match ty {
        VariableType::Real => Value::Real(
            value
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| wrong("a finite number"))?,
        ),
        VariableType::Integer => Value::Integer(value.as_i64().ok_or_else(|| wrong("an integer"))?),
        VariableType::Boolean => {
            Value::Boolean(value.as_bool().ok_or_else(|| wrong("true or false"))?)
        }
        VariableType::Choice(choices) => {
            let word = value.as_str().ok_or_else(|| wrong("one of the choices"))?;
            if !choices.iter().any(|c| c == word) {
                return Err(VariableError::StartNotAChoice {
                    word: word.to_string(),
                    choices: choices.clone(),
                });
            }
            Value::Text(word.to_string())
        }
        VariableType::File => return Err(VariableError::FileStart),
        VariableType::Table(columns) => {
            let rows = value.as_array().ok_or_else(|| wrong("rows of numbers"))?;
            let mut table = Vec::with_capacity(rows.len());
            for row in rows {
                let cells = row.as_array().ok_or_else(|| wrong("rows of numbers"))?;
                if cells.len() != columns.len() {
                    return Err(VariableError::StartRowWidth {
                        cells: cells.len(),
                        columns: columns.len(),
                    });
                }
                table.push(
                    cells
                        .iter()
                        .map(|c| c.as_f64().ok_or_else(|| wrong("rows of numbers")))
                        .collect::<Result<Vec<f64>, VariableError>>()?,
                );
            }
            Value::Table(table)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
      "protocol": 3, "kind": "p_controller", "role": "controller", "timing": "discrete",
      "summary": "M_z = K (gamma_ref - gamma)",
      "variables": [
        {"name": "K", "causality": "parameter", "unit": "N*m/(rad/s)", "start": 1000.0, "range": [0, 1e7], "tunable": true, "description": "gain"},
        {"name": "mode", "causality": "parameter", "type": "choice", "choices": ["a", "b"], "start": "b"},
        {"name": "map", "causality": "parameter", "type": "file"},
        {"name": "limit", "causality": "parameter", "optional": true},
        {"name": "gamma", "causality": "input", "unit": "rad/s"},
        {"name": "gamma_ref", "causality": "input", "unit": "rad/s", "optional": true},
        {"name": "M_z", "causality": "output", "unit": "N*m"}
      ]
    }"#;

    #[test]
    fn a_description_is_read() {
        let d = parse(GOOD.as_bytes()).unwrap();
        assert_eq!(d.kind, "p_controller");
        assert_eq!(d.role, Role::Controller);
        assert_eq!(d.inputs().count(), 2);
        assert_eq!(d.outputs().count(), 1);
        assert_eq!(d.variables[0].start, Some(Value::Real(1000.0)));
        assert_eq!(d.variables[0].range, Some((0.0, 1e7)));
        let tunable: Vec<&str> = d.tunables().map(|v| v.name.as_str()).collect();
        assert_eq!(tunable, ["K"], "only what is declared tunable");
        assert_eq!(
            d.variables[1].ty,
            VariableType::Choice(vec!["a".into(), "b".into()])
        );
        assert!(d.variables[2].is_required());
        assert!(!d.variables[3].is_required() && d.variables[3].start.is_none());
        assert!(matches!(d.variables[5].start, Some(Value::Real(x)) if x.is_nan()));
    }

    #[test]
    fn mistakes_are_named() {
        let cases = [
            (r#""protocol": 3"#, r#""protocol": 1"#, "protocol 1"),
            (
                r#""role": "controller""#,
                r#""role": "brain""#,
                "role 'brain'",
            ),
            (
                r#""timing": "discrete""#,
                r#""timing": "sampled""#,
                "timing 'sampled'",
            ),
            (
                r#""unit": "N*m"}"#,
                r#""unit": "Nm"}"#,
                "variables[6] 'M_z': unknown unit 'Nm'",
            ),
            (
                r#""unit": "rad/s"}"#,
                r#""unit": "deg/s"}"#,
                "not SI: declare 'rad/s'",
            ),
            (
                r#""causality": "input", "unit": "rad/s"}"#,
                r#""causality": "inptu", "unit": "rad/s"}"#,
                "causality 'inptu'",
            ),
            (
                r#""start": 1000.0"#,
                r#""start": "big""#,
                "start must be a finite number",
            ),
            (
                r#""start": "b""#,
                r#""start": "c""#,
                "'c' is not one of: a, b",
            ),
            (
                r#""description": "gain""#,
                r#""descripton": "gain""#,
                "unknown field `descripton`",
            ),
            (r#""name": "mode""#, r#""name": "K""#, "declared twice"),
            (
                r#""range": [0, 1e7]"#,
                r#""range": [1, 0]"#,
                "range [1, 0] is empty",
            ),
            (
                r#""range": [0, 1e7]"#,
                r#""range": [0, 10]"#,
                "its start: K = 1000 N*m/(rad/s) is outside its plausible range 0 to 10",
            ),
            (r#""name": "map""#, r#""name": "2map""#, "not a name"),
            (
                r#""type": "file"}"#,
                r#""type": "file", "tunable": true}"#,
                "variables[2] 'map': only a real parameter can be tunable",
            ),
            (
                r#""unit": "rad/s"}"#,
                r#""unit": "rad/s", "tunable": true}"#,
                "variables[4] 'gamma': only a real parameter can be tunable",
            ),
            (
                r#""unit": "N*m"}"#,
                r#""unit": "N*m", "start": 0}"#,
                "an output takes no start",
            ),
        ];
        for (from, to, expected) in cases {
            assert!(GOOD.contains(from), "{from}");
            let text = GOOD.replacen(from, to, 1);
            let e = parse(text.as_bytes()).unwrap_err().to_string();
            assert!(e.contains(expected), "{to}: {e}");
        }
        assert!(parse(b"not json")
            .unwrap_err()
            .to_string()
            .contains("no valid description"));
        assert!(parse(&[0xff, 0xfe])
            .unwrap_err()
            .to_string()
            .contains("UTF-8"));
    }
}
