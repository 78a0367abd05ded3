//! An FMU's model description in the bench's terms: which FMI variables are the
//! component's parameters, inputs, outputs and calculated parameters, in which SI unit,
//! and which it leaves out, with the reason (strings and binaries are not signals, clocks
//! are not supported yet).
//!
//! An FMI 3 array of a float, integer or Boolean type is one bench variable per element, named with
//! 1-based indices (`y[1]`, `A[1,2]` for a matrix, row-major); its dimensions are fixed
//! or the start values of structural parameters (which cannot be changed: Configuration
//! Mode is not supported). The component reads and writes each array whole.

use cosim::{Causality, ModelDescription, Role, StepTiming, Value, Variable, VariableType};
use fmi::{Causality as FmiCausality, Initial, VariableType as FmiType};

use super::units::{map_unit, Dimension, UnitMap};

/// One bench variable of an FMU: the FMI variable behind it and its unit conversion.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// Index into the FMU's variables.
    pub fmi: usize,
    pub unit: UnitMap,
    /// For an enumeration shown as a choice: `(item name, item value)`.
    pub items: Vec<(String, i64)>,
    /// For an element of an FMI 3 array: where it is in the array.
    pub element: Option<Element>,
}

/// An element of an FMI 3 array variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Element {
    /// Row-major position in the array.
    pub index: usize,
    /// How many elements the array has.
    pub count: usize,
}

/// The bench name of an array element: `y[1]`, `A[2,3]` (1-based, row-major).
pub fn element_name(name: &str, shape: &[usize], index: usize) -> String {
    let mut indices = vec![0; shape.len()];
    let mut rest = index;
    for (slot, &size) in indices.iter_mut().zip(shape).rev() {
        *slot = rest % size.max(1) + 1;
        rest /= size.max(1);
    }
    let list: Vec<String> = indices.iter().map(usize::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

/// The bench's view of an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuDescription {
    pub description: ModelDescription,
    /// Per parameter (and settable start) of `description`, by name.
    pub settable: Vec<(String, Mapped)>,
    /// Per input, in description order.
    pub inputs: Vec<Mapped>,
    /// Per output, in description order.
    pub outputs: Vec<Mapped>,
    /// Per calculated parameter, in description order.
    pub calculated: Vec<(String, Mapped)>,
    /// The FMI variables that are not bench variables: `(name, why)`.
    pub unsupported: Vec<(String, String)>,
}

/// The kind name of every FMU component.
pub const FMU_KIND: &str = "fmu";

fn dimension(unit: &fmi::Unit) -> Option<(Dimension, f64, f64)> {
    unit.base_unit.as_ref().map(|b| {
        (
            [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad],
            b.factor,
            b.offset,
        )
    })
}

/// Why an FMI variable cannot be a bench variable, if it cannot.
fn unsupported(v: &fmi::Variable) -> Option<String> {
    if v.is_array() && v.variable_type == FmiType::Enumeration {
        return Some(
            "an array of Enumeration: arrays of numbers and Booleans are signals, of \
             enumerations not yet"
                .into(),
        );
    }
    match v.variable_type {
        FmiType::String | FmiType::Binary => Some(format!(
            "a {}: strings and binaries are not signals",
            v.variable_type
        )),
        FmiType::Clock => Some("a clock: clocks are not supported yet".into()),
        _ if v.causality == FmiCausality::StructuralParameter => Some(
            "a structural parameter: its start value fixes the sizes of the arrays it \
                 dimensions, and changing it needs Configuration Mode, which the bench does \
                 not enter"
                .into(),
        ),
        _ => None,
    }
}

/// An FMI variable's `min` / `max` as the bench's plausible range, in SI (`None` when it
/// declares neither; an open end is infinite). `min` and `max` are in the variable's own
/// unit, so they convert like its values.
fn plausible_range(v: &fmi::Variable, unit: &UnitMap) -> Option<(f64, f64)> {
    if v.min.is_none() && v.max.is_none() {
        return None;
    }
    let low = v.min.map_or(f64::NEG_INFINITY, |x| unit.to_si(x));
    let high = v.max.map_or(f64::INFINITY, |x| unit.to_si(x));
    // A negative factor would swap the ends.
    Some((low.min(high), low.max(high)))
}

/// How the master steps the FMU: as a plant (outputs at `t + h` after `doStep(t, h)`),
/// unless the bench exported it (`orchestrator export-fmu`) from a discrete kind (a
/// controller, a source): such an FMU leaves its outputs at `t`, computed from the inputs
/// at `t`, as the kind does in the bench, so it is stepped as that kind is (in dependency
/// levels at the same instant) and gives the kind's own results.
fn timing(fmu: &fmi::ModelDescription) -> StepTiming {
    let exported = fmu.generation_tool.as_deref().is_some_and(|tool| {
        tool.starts_with("simbench ") && tool.ends_with("(orchestrator export-fmu)")
    });
    let kind = exported
        .then(|| scenario::kinds::description(fmu.model_identifier()))
        .flatten()
        .filter(|d| d.kind != FMU_KIND);
    kind.map_or(StepTiming::Continuous, |d| d.timing)
}

/// The name of an FMI variable's unit: its own, else its declared type's.
pub fn unit_name(fmu: &fmi::ModelDescription, v: &fmi::Variable) -> Option<String> {
    v.unit.clone().or_else(|| {
        v.declared_type
            .as_deref()
            .and_then(|t| fmu.type_definition(t))
            .and_then(|t| t.unit.clone())
    })
}

/// The definition of an FMU's unit in SI base units, if the FMU gives one:
/// `(exponents, factor, offset)`.
pub fn unit_definition(fmu: &fmi::ModelDescription, name: &str) -> Option<(Dimension, f64, f64)> {
    fmu.unit(name).and_then(dimension)
}

/// Maps the FMU's description.
pub fn map(fmu: &fmi::ModelDescription, source: &str) -> FmuDescription {
    let mut variables = Vec::new();
    let mut unsupported_list = Vec::new();
    let mut settable = Vec::new();
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    let mut calculated = Vec::new();
    for (i, v) in fmu.variables().iter().enumerate() {
        let relevant = matches!(
            v.causality,
            FmiCausality::Parameter
                | FmiCausality::CalculatedParameter
                | FmiCausality::Input
                | FmiCausality::Output
                | FmiCausality::StructuralParameter
        );
        if !relevant {
            continue;
        }
        if let Some(why) = unsupported(v) {
            unsupported_list.push((
                v.name.clone(),
                format!("{} {} is {why}", v.causality, v.name),
            ));
            continue;
        }
        let shape = match fmu.shape(v) {
            Ok(shape) => shape,
            Err(why) => {
                unsupported_list.push((
                    v.name.clone(),
                    format!(
                        "{} {} is an array of unknown size: {why}",
                        v.causality, v.name
                    ),
                ));
                continue;
            }
        };
        let unit_name = unit_name(fmu, v);
        let unit = match &unit_name {
            None => UnitMap::identity("1"),
            Some(name) => map_unit(name, unit_definition(fmu, name)),
        };
        let items: Vec<(String, i64)> = if v.variable_type == FmiType::Enumeration {
            v.declared_type
                .as_deref()
                .and_then(|t| fmu.type_definition(t))
                .map(|t| {
                    t.items
                        .iter()
                        .map(|it| (it.name.clone(), it.value))
                        .collect()
                })
                .unwrap_or_default()
        } else {
            Vec::new()
        };
        let mut text = v.description.clone().unwrap_or_default();
        if let Some(note) = &unit.note {
            text = if text.is_empty() {
                note.clone()
            } else {
                format!("{text} ({note})")
            };
        }
        let elements: Vec<(String, Option<Element>)> = if v.is_array() {
            let count = shape.iter().product();
            (0..count)
                .map(|index| {
                    (
                        element_name(&v.name, &shape, index),
                        Some(Element { index, count }),
                    )
                })
                .collect()
        } else {
            vec![(v.name.clone(), None)]
        };
        for (name, element) in elements {
            let start = match element {
                Some(e) if v.start.len() > 1 => v.start.get(e.index),
                _ => v.start.first(),
            };
            let start_si = start.and_then(|s| s.to_f64()).map(|x| unit.to_si(x));
            let range = plausible_range(v, &unit);
            let mapped = Mapped {
                fmi: i,
                unit: unit.clone(),
                items: items.clone(),
                element,
            };
            match v.causality {
                FmiCausality::Parameter => {
                    let mut var = Variable::new(
                        name.clone(),
                        Causality::Parameter,
                        unit.si.clone(),
                        text.clone(),
                    );
                    if v.variable_type == FmiType::Boolean {
                        var.ty = VariableType::Boolean;
                        var.start = start.and_then(|s| match s {
                            fmi::Value::Boolean(b) => Some(Value::Boolean(*b)),
                            _ => None,
                        });
                    } else if !items.is_empty() {
                        var.ty =
                            VariableType::Choice(items.iter().map(|(n, _)| n.clone()).collect());
                        let default = start.and_then(|s| match s {
                            fmi::Value::Enumeration(x) => items.iter().find(|(_, v)| v == x),
                            _ => None,
                        });
                        var.start = default.map(|(n, _)| Value::Text(n.clone()));
                    } else {
                        var.start = start_si.map(Value::Real);
                        // FMI lets a tunable parameter be set while stepping; the bench
                        // sets the floats (an override's value is a real).
                        var.tunable = v.variability == fmi::Variability::Tunable
                            && v.variable_type.is_float();
                    }
                    var.range = range;
                    settable.push((name.clone(), mapped));
                    variables.push(var);
                }
                FmiCausality::CalculatedParameter => {
                    let var = Variable::new(
                        name.clone(),
                        Causality::CalculatedParameter,
                        unit.si.clone(),
                        text.clone(),
                    );
                    calculated.push((name.clone(), mapped));
                    variables.push(var);
                }
                FmiCausality::Input => {
                    let mut var = Variable::new(
                        name.clone(),
                        Causality::Input,
                        unit.si.clone(),
                        text.clone(),
                    );
                    var.start = Some(Value::Real(start_si.unwrap_or(0.0)));
                    var.range = range;
                    var.labels = labels(&items);
                    inputs.push(mapped);
                    variables.push(var);
                }
                FmiCausality::Output => {
                    let mut var = Variable::new(
                        name.clone(),
                        Causality::Output,
                        unit.si.clone(),
                        text.clone(),
                    );
                    var.labels = labels(&items);
                    // An output with an exact start value is a state the config may start.
                    if let (Some(Initial::Exact), Some(x)) = (v.initial, start_si) {
                        var = var.state(x);
                        var.range = range;
                        settable.push((name.clone(), mapped.clone()));
                    }
                    outputs.push(mapped);
                    variables.push(var);
                }
                _ => {}
            }
        }
    }
    let description = ModelDescription {
        kind: FMU_KIND.into(),
        role: Role::Fmu,
        timing: timing(fmu),
        summary: format!(
            "{} ({}, {}){}",
            fmu.model_name,
            fmu.fmi_version,
            source,
            fmu.description
                .as_deref()
                .map_or(String::new(), |d| format!(": {d}"))
        ),
        variables,
    };
    FmuDescription {
        description,
        unsupported: unsupported_list,
        settable,
        inputs,
        outputs,
        calculated,
    }
}

/// An enumeration's items as the labels of its integer signal (a start value may name
/// one; the log's MDF 4 copy shows them as text).
fn labels(items: &[(String, i64)]) -> Vec<(i64, String)> {
    items
        .iter()
        .map(|(name, value)| (*value, name.clone()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::element_name;

    #[test]
    fn elements_are_named_with_one_based_row_major_indices() {
        assert_eq!(element_name("y", &[3], 0), "y[1]");
        assert_eq!(element_name("y", &[3], 2), "y[3]");
        let names: Vec<String> = (0..6).map(|i| element_name("A", &[2, 3], i)).collect();
        assert_eq!(
            names,
            ["A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]", "A[2,3]"]
        );
    }
}
