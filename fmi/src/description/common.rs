//! The parts of a model description that FMI 2 and FMI 3 write alike: units, log
//! categories, the default experiment, and how a variable's unit and type are resolved.

use roxmltree::Node;

use super::xml::{child, children, text, Source};
use super::{
    BaseUnit, DefaultExperiment, DisplayUnit, LogCategory, TypeDefinition, Unit, VariableType,
};
use crate::error::FmuError;

/// `<UnitDefinitions>`; FMI 3 adds `inverse` to display units, FMI 2 never writes it.
pub(super) fn unit_definitions(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<Vec<Unit>, FmuError> {
    let Some(definitions) = child(root, "UnitDefinitions") else {
        return Ok(Vec::new());
    };
    children(definitions, "Unit")
        .map(|unit| {
            let base_unit = child(unit, "BaseUnit")
                .map(|base| base_unit(source, base))
                .transpose()?;
            let display_units = children(unit, "DisplayUnit")
                .map(|display| {
                    Ok(DisplayUnit {
                        name: source.required(display, "name")?.to_string(),
                        factor: source.float(display, "factor")?.unwrap_or(1.0),
                        offset: source.float(display, "offset")?.unwrap_or(0.0),
                        inverse: source.boolean(display, "inverse", false)?,
                    })
                })
                .collect::<Result<_, FmuError>>()?;
            Ok(Unit {
                name: source.required(unit, "name")?.to_string(),
                base_unit,
                display_units,
            })
        })
        .collect()
}

fn base_unit(source: &Source<'_, '_>, node: Node<'_, '_>) -> Result<BaseUnit, FmuError> {
    let exponent = |name: &str| -> Result<i32, FmuError> {
        Ok(source.number::<i32>(node, name)?.unwrap_or(0))
    };
    Ok(BaseUnit {
        kg: exponent("kg")?,
        m: exponent("m")?,
        s: exponent("s")?,
        a: exponent("A")?,
        k: exponent("K")?,
        mol: exponent("mol")?,
        cd: exponent("cd")?,
        rad: exponent("rad")?,
        factor: source.float(node, "factor")?.unwrap_or(1.0),
        offset: source.float(node, "offset")?.unwrap_or(0.0),
    })
}

pub(super) fn log_categories(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<Vec<LogCategory>, FmuError> {
    let Some(categories) = child(root, "LogCategories") else {
        return Ok(Vec::new());
    };
    children(categories, "Category")
        .map(|category| {
            Ok(LogCategory {
                name: source.required(category, "name")?.to_string(),
                description: text(category, "description"),
            })
        })
        .collect()
}

pub(super) fn default_experiment(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<DefaultExperiment, FmuError> {
    let Some(experiment) = child(root, "DefaultExperiment") else {
        return Ok(DefaultExperiment::default());
    };
    Ok(DefaultExperiment {
        start_time: source.float(experiment, "startTime")?,
        stop_time: source.float(experiment, "stopTime")?,
        tolerance: source.float(experiment, "tolerance")?,
        step_size: source.float(experiment, "stepSize")?,
    })
}

/// The declared type of a variable, which must exist and be of the variable's type.
pub(super) fn declared_type<'d>(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
    definitions: &'d [TypeDefinition],
    variable_type: VariableType,
) -> Result<Option<&'d TypeDefinition>, FmuError> {
    let Some(name) = node.attribute("declaredType") else {
        return Ok(None);
    };
    let definition = definitions
        .iter()
        .find(|definition| definition.name == name)
        .ok_or_else(|| {
            source.invalid(node, format!("the declared type '{name}' is not defined"))
        })?;
    if definition.base_type != variable_type {
        return Err(source.invalid(
            node,
            format!(
                "the declared type '{name}' is a {} type, the variable is {variable_type}",
                definition.base_type
            ),
        ));
    }
    Ok(Some(definition))
}

/// A variable's `min` and `max`: its own attributes, or else its declared type's.
pub(super) fn bounds(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
    declared: Option<&TypeDefinition>,
) -> Result<(Option<f64>, Option<f64>), FmuError> {
    let min = source.float(node, "min")?.or(declared.and_then(|d| d.min));
    let max = source.float(node, "max")?.or(declared.and_then(|d| d.max));
    Ok((min, max))
}
