//! FMI 2.0 `modelDescription.xml`: `<ScalarVariable>`s with a `<Real>`, `<Integer>`,
//! `<Boolean>`, `<String>` or `<Enumeration>` child, and `<SimpleType>` definitions.

use roxmltree::Node;

use super::common::{bounds, declared_type, default_experiment, log_categories, unit_definitions};
use super::xml::{child, children, text, Source};
use super::{
    default_initial, CoSimulation, EnumerationItem, FmiVersion, Header, ModelDescription,
    ModelExchange, Parts, TypeDefinition, Variability, Variable, VariableType,
};
use crate::error::FmuError;

const TYPE_ELEMENTS: [(&str, VariableType); 5] = [
    ("Real", VariableType::Float64),
    ("Integer", VariableType::Int32),
    ("Boolean", VariableType::Boolean),
    ("String", VariableType::String),
    ("Enumeration", VariableType::Enumeration),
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
            interfaces: "none".to_string(),
        });
    }
    let type_definitions = type_definitions(source, root)?;
    let header = Header {
        fmi_version: FmiVersion::Fmi2,
        model_name: source.required(root, "modelName")?.to_string(),
        instantiation_token: source.required(root, "guid")?.to_string(),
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
        type_definitions,
    };
    let variables = match child(root, "ModelVariables") {
        None => Vec::new(),
        Some(list) => children(list, "ScalarVariable")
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
        can_get_and_set_fmu_state: flag("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: flag("canSerializeFMUstate")?,
        provides_directional_derivatives: flag("providesDirectionalDerivative")?,
        can_handle_variable_communication_step_size: flag(
            "canHandleVariableCommunicationStepSize",
        )?,
        can_interpolate_inputs: flag("canInterpolateInputs")?,
        max_output_derivative_order: source
            .number(node, "maxOutputDerivativeOrder")?
            .unwrap_or(0),
        // The standard's schema spells it this way.
        can_run_asynchronously: flag("canRunAsynchronuously")?,
        can_not_use_memory_management_functions: flag("canNotUseMemoryManagementFunctions")?,
        ..CoSimulation::default()
    })
}

fn model_exchange_capabilities(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
    node: Node<'_, '_>,
) -> Result<ModelExchange, FmuError> {
    let flag = |name: &str| source.boolean(node, name, false);
    let states = child(root, "ModelStructure")
        .and_then(|structure| child(structure, "Derivatives"))
        .map_or(0, |derivatives| children(derivatives, "Unknown").count());
    Ok(ModelExchange {
        model_identifier: source.required(node, "modelIdentifier")?.to_string(),
        needs_execution_tool: flag("needsExecutionTool")?,
        can_be_instantiated_only_once_per_process: flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_get_and_set_fmu_state: flag("canGetAndSetFMUstate")?,
        provides_directional_derivatives: flag("providesDirectionalDerivative")?,
        needs_completed_integrator_step: !flag("completedIntegratorStepNotNeeded")?,
        number_of_continuous_states: states,
        number_of_event_indicators: source.number(root, "numberOfEventIndicators")?.unwrap_or(0),
    })
}

fn type_definitions(
    source: &Source<'_, '_>,
    root: Node<'_, '_>,
) -> Result<Vec<TypeDefinition>, FmuError> {
    let Some(definitions) = child(root, "TypeDefinitions") else {
        return Ok(Vec::new());
    };
    children(definitions, "SimpleType")
        .map(|simple_type| {
            let (type_node, base_type) = type_element(source, simple_type)?;
            let items = children(type_node, "Item")
                .map(|item| {
                    Ok(EnumerationItem {
                        name: source.required(item, "name")?.to_string(),
                        value: source.required_number(item, "value")?,
                        description: text(item, "description"),
                    })
                })
                .collect::<Result<_, FmuError>>()?;
            Ok(TypeDefinition {
                name: source.required(simple_type, "name")?.to_string(),
                base_type,
                description: text(simple_type, "description"),
                quantity: text(type_node, "quantity"),
                unit: text(type_node, "unit"),
                display_unit: text(type_node, "displayUnit"),
                min: source.float(type_node, "min")?,
                max: source.float(type_node, "max")?,
                items,
            })
        })
        .collect()
}

/// The one type element (`<Real>` …) inside a `<ScalarVariable>` or `<SimpleType>`.
fn type_element<'a, 'input>(
    source: &Source<'_, '_>,
    node: Node<'a, 'input>,
) -> Result<(Node<'a, 'input>, VariableType), FmuError> {
    node.children()
        .filter(|candidate| candidate.is_element())
        .find_map(|candidate| {
            TYPE_ELEMENTS
                .iter()
                .find(|(name, _)| candidate.tag_name().name() == *name)
                .map(|&(_, variable_type)| (candidate, variable_type))
        })
        .ok_or_else(|| {
            source.invalid(
                node,
                "no type element (Real, Integer, Boolean, String or Enumeration)".to_string(),
            )
        })
}

fn variable(
    source: &Source<'_, '_>,
    node: Node<'_, '_>,
    definitions: &[TypeDefinition],
) -> Result<Variable, FmuError> {
    let (type_node, variable_type) = type_element(source, node)?;
    let causality = source.causality(node)?;
    // The schema's default is "continuous", which only a Real may be.
    let default_variability = if variable_type == VariableType::Float64 {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    let variability = source.variability(node, default_variability)?;
    let declared = declared_type(source, type_node, definitions, variable_type)?;
    if variable_type == VariableType::Enumeration && declared.is_none() {
        return Err(source.invalid(
            type_node,
            "an Enumeration variable needs a declaredType".to_string(),
        ));
    }
    let (min, max) = bounds(source, type_node, declared)?;
    let start = match type_node.attribute("start") {
        None => Vec::new(),
        Some(text) => vec![source.value(type_node, variable_type, text)?],
    };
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
        unit: text(type_node, "unit").or_else(|| declared.and_then(|d| d.unit.clone())),
        start,
        min,
        max,
        dimensions: Vec::new(),
        index: 0,
    })
}
