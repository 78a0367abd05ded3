//! FMI 3.0 `modelDescription.xml`: one element per type (`<Float64>`, `<Int8>` …,
//! `<Binary>`, `<Clock>`), `<Dimension>`s for arrays, `<Start>` children for strings and
//! binaries, and `<Float64Type>`-style type definitions.

use roxmltree::Node;

use super::common::{bounds, declared_type, default_experiment, log_categories, unit_definitions};
use super::xml::{child, children, text, Source};
use super::{
    default_initial, CoSimulation, Dimension, EnumerationItem, FmiVersion, Header,
    ModelDescription, ModelExchange, Parts, TypeDefinition, Variability, Variable, VariableType,
};
use crate::error::FmuError;
use crate::value::Value;

const VARIABLE_ELEMENTS: [(&str, VariableType); 15] = [
    ("Float32", VariableType::Float32),
    ("Float64", VariableType::Float64),
    ("Int8", VariableType::Int8),
    ("UInt8", VariableType::UInt8),
    ("Int16", VariableType::Int16),
    ("UInt16", VariableType::UInt16),
    ("Int32", VariableType::Int32),
    ("UInt32", VariableType::UInt32),
    ("Int64", VariableType::Int64),
    ("UInt64", VariableType::UInt64),
    ("Boolean", VariableType::Boolean),
    ("String", VariableType::String),
    ("Binary", VariableType::Binary),
    ("Enumeration", VariableType::Enumeration),
    ("Clock", VariableType::Clock),
];

pub(super) fn parse(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<ModelDescription, FmuError> {
    let co_simulation = child(root, "CoSimulation");
    let model_exchange = child(root, "ModelExchange");
    if co_simulation.is_none() && model_exchange.is_none() {
        return Err(FmuError::NoSupportedInterface {
            file: source.file().to_path_buf(),
            interfaces: if child(root, "ScheduledExecution").is_some() {
                "Scheduled Execution".to_string()
            } else {
                "none".to_string()
            },
        });
    }
    let header = Header {
        fmi_version: FmiVersion::Fmi3,
        model_name: source.required(root, "modelName")?.to_string(),
        instantiation_token: source.required(root, "instantiationToken")?.to_string(),
        description: text(root, "description"),
        generation_tool: text(root, "generationTool"),
        co_simulation: co_simulation
            .map(|node| co_simulation_capabilities(source, node))
            .transpose()?,
        model_exchange: model_exchange
            .map(|node| model_exchange_capabilities(source, root, node))
            .transpose()?,
        default_experiment: default_experiment(source, root)?,
        unit_definitions: unit_definitions(source, root)?,
        log_categories: log_categories(source, root)?,
        type_definitions: type_definitions(source, root)?,
    };
    let variables = match child(root, "ModelVariables") {
        None => Vec::new(),
        Some(list) => list
            .children()
            .filter(|node| node.is_element())
            .map(|node| {
                Ok((
                    variable(source, node, &header.type_definitions)?,
                    node.range().start,
                ))
            })
            .collect::<Result<_, FmuError>>()?,
    };
    ModelDescription::assemble(Parts { header, variables }, source)
}

fn co_simulation_capabilities(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
) -> Result<CoSimulation, FmuError> {
    let flag = |name: &str| source.boolean(node, name, false);
    Ok(CoSimulation {
        model_identifier: source.required(node, "modelIdentifier")?.to_string(),
        needs_execution_tool: flag("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: flag("canGetAndSetFMUState")?,
        can_serialize_fmu_state: flag("canSerializeFMUState")?,
        provides_directional_derivatives: flag("providesDirectionalDerivatives")?,
        provides_adjoint_derivatives: flag("providesAdjointDerivatives")?,
        can_handle_variable_communication_step_size: flag(
            "canHandleVariableCommunicationStepSize",
        )?,
        max_output_derivative_order: source
            .number(node, "maxOutputDerivativeOrder")?
            .unwrap_or(0),
        fixed_internal_step_size: source.float(node, "fixedInternalStepSize")?,
        might_return_early_from_do_step: flag("mightReturnEarlyFromDoStep")?,
        can_return_early_after_intermediate_update: flag("canReturnEarlyAfterIntermediateUpdate")?,
        has_event_mode: flag("hasEventMode")?,
        provides_intermediate_update: flag("providesIntermediateUpdate")?,
        provides_evaluate_discrete_states: flag("providesEvaluateDiscreteStates")?,
        recommended_intermediate_input_smoothness: source
            .number(node, "recommendedIntermediateInputSmoothness")?
            .unwrap_or(0),
        ..CoSimulation::default()
    })
}

fn model_exchange_capabilities(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
    node: Node<'_, '_>,
) -> Result<ModelExchange, FmuError> {
    let flag = |name: &str| source.boolean(node, name, false);
    let count = |element: &str| {
        child(root, "ModelStructure").map_or(0, |structure| children(structure, element).count())
    };
    Ok(ModelExchange {
        model_identifier: source.required(node, "modelIdentifier")?.to_string(),
        needs_execution_tool: flag("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: flag("canGetAndSetFMUState")?,
        provides_directional_derivatives: flag("providesDirectionalDerivatives")?,
        needs_completed_integrator_step: flag("needsCompletedIntegratorStep")?,
        number_of_continuous_states: count("ContinuousStateDerivative"),
        number_of_event_indicators: count("EventIndicator"),
    })
}

fn type_definitions(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<Vec<TypeDefinition>, FmuError> {
    let Some(definitions) = child(root, "TypeDefinitions") else {
        return Ok(Vec::new());
    };
    definitions
        .children()
        .filter(|node| node.is_element())
        .map(|node| {
            let element = node.tag_name().name();
            let base_type = element
                .strip_suffix("Type")
                .and_then(variable_type_named)
                .ok_or_else(|| {
                    source.invalid(node, format!("unknown type definition <{element}>"))
                })?;
            let items = children(node, "Item")
                .map(|item| {
                    Ok(EnumerationItem {
                        name: source.required(item, "name")?.to_string(),
                        value: source.required_number(item, "value")?,
                        description: text(item, "description"),
                    })
                })
                .collect::<Result<_, FmuError>>()?;
            Ok(TypeDefinition {
                name: source.required(node, "name")?.to_string(),
                base_type,
                description: text(node, "description"),
                quantity: text(node, "quantity"),
                unit: text(node, "unit"),
                display_unit: text(node, "displayUnit"),
                min: source.float(node, "min")?,
                max: source.float(node, "max")?,
                items,
            })
        })
        .collect()
}

fn variable_type_named(element: &str) -> Option<VariableType> {
    VARIABLE_ELEMENTS
        .iter()
        .find(|(name, _)| *name == element)
        .map(|&(_, variable_type)| variable_type)
}

fn variable(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
    definitions: &[TypeDefinition],
) -> Result<Variable, FmuError> {
    let element = node.tag_name().name();
    let variable_type = variable_type_named(element)
        .ok_or_else(|| source.invalid(node, format!("unknown variable element <{element}>")))?;
    let causality = source.causality(node)?;
    let default_variability = if variable_type.is_float() {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    let variability = source.variability(node, default_variability)?;
    let declared = declared_type(source, node, definitions, variable_type)?;
    if variable_type == VariableType::Enumeration && declared.is_none() {
        return Err(source.invalid(
            node,
            "an Enumeration variable needs a declaredType".to_string(),
        ));
    }
    let (min, max) = bounds(source, node, declared)?;
    Ok(Variable {
        name: source.required(node, "name")?.to_string(),
        value_reference: source.required_number(node, "valueReference")?,
        description: text(node, "description"),
        causality,
        variability,
        initial: source
            .initial(node)?
            .or_else(|| default_initial(causality, variability)),
        variable_type,
        declared_type: declared.map(|definition| definition.name.clone()),
        unit: text(node, "unit").or_else(|| declared.and_then(|d| d.unit.clone())),
        start: start_values(source, node, variable_type)?,
        min,
        max,
        dimensions: dimensions(source, node)?,
        index: 0,
    })
}

/// Strings and binaries give each start value as a `<Start value=".."/>` child; the other
/// types as one `start` attribute, its elements separated by white space for arrays.
fn start_values(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
    variable_type: VariableType,
) -> Result<Vec<Value>, FmuError> {
    match variable_type {
        VariableType::String | VariableType::Binary => children(node, "Start")
            .map(|start| source.value(start, variable_type, source.required(start, "value")?))
            .collect(),
        _ => match node.attribute("start") {
            None => Ok(Vec::new()),
            Some(text) => text
                .split_ascii_whitespace()
                .map(|element| source.value(node, variable_type, element))
                .collect(),
        },
    }
}

fn dimensions(source: &Source<'_, '_>, node: Node<'_, '_>) -> Result<Vec<Dimension>, FmuError> {
    children(node, "Dimension")
        .map(|dimension| {
            match (
                source.number::<u64>(dimension, "start")?,
                source.number::<u32>(dimension, "valueReference")?,
            ) {
                (Some(size), None) => Ok(Dimension::Fixed(size)),
                (None, Some(value_reference)) => Ok(Dimension::Variable(value_reference)),
                _ => Err(source.invalid(
                    dimension,
                    "a Dimension needs exactly one of 'start' and 'valueReference'".to_string(),
                )),
            }
        })
        .collect()
}
