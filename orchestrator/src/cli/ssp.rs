//! `export-ssp`: a scenario as an SSP 1.0 package. Every built-in component becomes an
//! FMI 2.0 Co-Simulation FMU exactly as `export-fmu` makes it (its configured parameters
//! and start values fixed in); a component that is an FMU already goes in as its file is,
//! with the values the config sets in the parameter set. The `system-ssp` crate writes
//! the package around them.

use std::path::{Path, PathBuf};

use cosim::{Causality, Value};
use kind_fmu::description::Mapped;
use kind_fmu::units::UnitMap;
use kind_fmu::{FmuKind, Run, FMU_KIND};
use scenario::{ComponentSpec, InputSource, Scenario, Transform};
use simbench_fmu::layout::{Binding, FmiCausality, FmiValue, FmiVariable};
use simbench_fmu::package;
use simbench_fmu::FmiVersion;
use system_ssp::write::{
    self, Component, Connection, Connector, ConnectorKind, ConnectorType, System, UnitDefinition,
};

use super::common::{EXIT_CONFIG, EXIT_IO};

#[derive(Debug, Clone, clap::Args)]
pub struct ExportSspArgs {
    /// The scenario config (TOML, or a system another tool wrote).
    config: PathBuf,
    /// Override a config value first, as `run` takes it: --set components.plant.v_x_kph=70
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// The SSP file to write, e.g. system.ssp
    #[arg(long)]
    out: PathBuf,
    /// The FMUs' shared library (default: libsimbench_fmu.so of this executable's build,
    /// as for export-fmu).
    #[arg(long)]
    library: Option<PathBuf>,
}

pub fn export(args: &ExportSspArgs) -> i32 {
    let scenario = match Scenario::load_with(&args.config, &args.overrides) {
        Ok(s) => s,
        Err(errors) => {
            eprintln!("{errors}");
            return EXIT_CONFIG;
        }
    };
    let system = match system(&scenario, args.library.as_deref()) {
        Ok(system) => system,
        Err(errors) => {
            for e in &errors {
                eprintln!("error: {e}");
            }
            return EXIT_CONFIG;
        }
    };
    let bytes = match write::package(&system) {
        Ok(bytes) => bytes,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    if let Err(e) = super::fmu::write(&args.out, &bytes) {
        eprintln!("error: cannot write {}: {e}", args.out.display());
        return EXIT_IO;
    }
    let parameters = system
        .components
        .iter()
        .flat_map(|c| &c.connectors)
        .filter(|k| k.value.is_some())
        .count();
    println!(
        "{}: SSP 1.0 of {}: {} FMI 2.0 Co-Simulation FMUs, {} connections, {} parameters, {} s to {} s in steps of {} s",
        args.out.display(),
        scenario.name,
        system.components.len(),
        system.connections.len(),
        parameters,
        system.start_time,
        system.stop_time,
        system.step_size,
    );
    0
}

/// The scenario as a system of FMUs; every component that cannot be one is an error.
fn system(scenario: &Scenario, library: Option<&Path>) -> Result<System, Vec<String>> {
    if !scenario.sweep.is_empty() {
        return Err(vec![format!(
            "{} is a sweep of {} variants: an SSP holds one system; export one variant \
             (its --set overrides) of the config",
            scenario.path.display(),
            scenario.sweep.len()
        )]);
    }
    let exportable: Vec<&str> = simbench_fmu::builtin_kinds()
        .iter()
        .map(|k| k.name)
        .collect();
    let refused: Vec<String> = scenario
        .components
        .iter()
        .filter(|c| {
            let kind = c.description.kind.as_str();
            kind != FMU_KIND && !exportable.contains(&kind)
        })
        .map(|c| {
            format!(
                "component '{}' (kind '{}') cannot be exported as an FMU: only the \
                 built-in models can (`orchestrator describe` lists them), and FMUs go in as they are",
                c.name, c.description.kind
            )
        })
        .collect();
    if !refused.is_empty() {
        return Err(refused);
    }
    let builtin = scenario
        .components
        .iter()
        .any(|c| c.description.kind != FMU_KIND);
    let library = if builtin {
        library_bytes(library)?
    } else {
        Vec::new()
    };
    let mut errors = Vec::new();
    let mut parts = Vec::new();
    let mut units = Vec::new();
    for c in &scenario.components {
        let part = if c.description.kind == FMU_KIND {
            fmu_part(c, &mut units)
        } else {
            builtin_part(c, &library)
        };
        match part {
            Ok(part) => parts.push(part),
            Err(e) => errors.extend(e),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let components: Vec<Component> = scenario
        .components
        .iter()
        .zip(&mut parts)
        .map(|(c, part)| Component {
            name: c.name.clone(),
            fmu: std::mem::take(&mut part.fmu),
            connectors: std::mem::take(&mut part.connectors),
        })
        .collect();
    let mut connections = Vec::new();
    for (c, spec) in scenario.components.iter().enumerate() {
        for (i, source) in spec.inputs.iter().enumerate() {
            let &InputSource::Connected {
                component,
                output: o,
                ref transform,
            } = source
            else {
                continue;
            };
            // The exported connectors are reals, which an SSP's mappings (of integers,
            // booleans, enumerations) do not apply to.
            let linear = match transform {
                Transform::Linear(linear) => *linear,
                Transform::Map { map } => {
                    errors.push(format!(
                        "the connection {} has a map, which an SSP's real connectors cannot carry",
                        map.connection
                    ));
                    continue;
                }
            };
            let from_spec = &scenario.components[component];
            let (Some((to, to_unit)), Some((from, from_unit))) =
                (&parts[c].inputs[i], &parts[component].outputs[o])
            else {
                let name = |spec: &ComponentSpec, v: Option<&cosim::Variable>| {
                    format!("{}.{}", spec.name, v.map_or("?", |v| v.name.as_str()))
                };
                errors.push(format!(
                    "the connection {} -> {} joins a variable that is no real, integer or \
                     boolean connector of the FMU (what an SSP 1.0 connector of the export is)",
                    name(from_spec, from_spec.description.outputs().nth(o)),
                    name(spec, spec.description.inputs().nth(i)),
                ));
                continue;
            };
            // The bench's map is in SI; the SSD's acts on the values in the connectors'
            // units: `to = a·from + b` in SI is `to' = (a·(f·from' + o) + b − o_to) / f_to`.
            let (factor, offset) = if linear.factor == 1.0 && linear.offset == 0.0 {
                (1.0, 0.0)
            } else {
                (
                    linear.factor * from_unit.factor / to_unit.factor,
                    (linear.factor * from_unit.offset + linear.offset - to_unit.offset)
                        / to_unit.factor,
                )
            };
            connections.push(Connection {
                from: (from_spec.name.clone(), from.clone()),
                to: (spec.name.clone(), to.clone()),
                factor,
                offset,
            });
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let run = &scenario.run;
    Ok(System {
        name: scenario.name.clone(),
        generation_tool: format!(
            "simbench {} (orchestrator export-ssp)",
            env!("CARGO_PKG_VERSION")
        ),
        start_time: run.start_time,
        stop_time: run.time(run.steps),
        step_size: run.step_size,
        components,
        connections,
        units,
    })
}

/// A component as the package holds it: its FMU, its connectors, and per bench input
/// and output the connector it is with its unit's map to SI (`None`: no connector).
struct Part {
    fmu: Vec<u8>,
    connectors: Vec<Connector>,
    inputs: Vec<Option<(String, UnitMap)>>,
    outputs: Vec<Option<(String, UnitMap)>>,
}

/// A built-in component, exported as `export-fmu` does.
fn builtin_part(c: &ComponentSpec, library: &[u8]) -> Result<Part, Vec<String>> {
    let fmu = package::export(
        &c.description.kind,
        &settings_of(c),
        FmiVersion::V2,
        library,
    )
    .map_err(|e| vec![format!("component '{}': {e}", c.name)])?;
    // Its variables are in the bench's SI units.
    let si = |name: Option<String>| name.map(|n| (n, UnitMap::identity("")));
    let inputs = (0..c.description.inputs().count())
        .map(|i| si(variable(&fmu.variables, |b| *b == Binding::Input(i))))
        .collect();
    let outputs = (0..c.description.outputs().count())
        .map(|o| {
            si(variable(
                &fmu.variables,
                |b| matches!(b, Binding::Output { index, .. } if *index == o),
            ))
        })
        .collect();
    Ok(Part {
        connectors: fmu.variables.iter().filter_map(connector).collect(),
        fmu: fmu.bytes,
        inputs,
        outputs,
    })
}

/// The SSD connector of an FMU's variable as the bench maps it, with its unit (defined
/// in `units` where the FMU defines it); `None` for a type an SSP 1.0 connector of the
/// export is not (enumerations).
fn fmu_connector(
    md: &fmi::ModelDescription,
    mapped: &Mapped,
    kind: ConnectorKind,
    units: &mut Vec<UnitDefinition>,
) -> Option<Connector> {
    let v = &md.variables()[mapped.fmi];
    let ty = match v.variable_type {
        fmi::VariableType::Float32 | fmi::VariableType::Float64 => ConnectorType::Real,
        fmi::VariableType::Boolean => ConnectorType::Boolean,
        fmi::VariableType::Int8
        | fmi::VariableType::UInt8
        | fmi::VariableType::Int16
        | fmi::VariableType::UInt16
        | fmi::VariableType::Int32
        | fmi::VariableType::UInt32
        | fmi::VariableType::Int64
        | fmi::VariableType::UInt64 => ConnectorType::Integer,
        _ => return None,
    };
    let mut unit = String::new();
    if let Some(name) =
        kind_fmu::description::unit_name(md, v).filter(|_| ty == ConnectorType::Real)
    {
        match kind_fmu::description::unit_definition(md, &name) {
            Some((exponents, factor, offset)) => {
                if !units.iter().any(|u| u.name == name) {
                    units.push(UnitDefinition {
                        name: name.clone(),
                        exponents,
                        factor,
                        offset,
                    });
                }
                unit = name;
            }
            // Without a definition the unit is what the bench reads its name as.
            None if cosim::base_units::parse(&name).is_ok() => unit = name,
            None => {}
        }
    }
    Some(Connector {
        name: v.name.clone(),
        kind,
        ty,
        unit,
        value: None,
        value_has_unit: false,
    })
}

/// A component that is an FMU: its file as it is; its connectors from its model
/// description as the bench maps it; the values the config sets that differ from the
/// FMU's own, in the FMU's units, for the parameter set.
fn fmu_part(c: &ComponentSpec, units: &mut Vec<UnitDefinition>) -> Result<Part, Vec<String>> {
    let refuse = |why: String| Err(vec![format!("component '{}' (an FMU): {why}", c.name)]);
    let Some(kind) = c.kind.as_any().and_then(|k| k.downcast_ref::<FmuKind>()) else {
        return refuse("its kind does not say which FMU file it is".into());
    };
    let md = kind.fmu.description();
    if md.fmi_version != fmi::FmiVersion::Fmi2 {
        return refuse(format!(
            "it is an {} FMU; an SSP 1.0 package holds FMI 2 FMUs (FMPy's SSP simulator \
             instantiates no others, and an FMI 3 array has no SSP 1.0 connector)",
            md.fmi_version
        ));
    }
    if kind.run != Run::CoSimulation {
        let why = if md.co_simulation.is_none() {
            "it has no Co-Simulation interface"
        } else {
            "the config runs it through Model Exchange"
        };
        return refuse(format!(
            "{why}; the export runs every FMU as Co-Simulation (FMPy's SSP 1.0 simulator \
             steps Co-Simulation FMUs only)"
        ));
    }
    let fmu = match std::fs::read(&kind.source) {
        Ok(bytes) => bytes,
        Err(e) => return refuse(format!("cannot read {}: {e}", kind.source.display())),
    };
    let map = &kind.map;
    let inputs: Vec<Option<Connector>> = map
        .inputs
        .iter()
        .map(|m| fmu_connector(md, m, ConnectorKind::Input, units))
        .collect();
    let outputs: Vec<Option<Connector>> = map
        .outputs
        .iter()
        .map(|m| fmu_connector(md, m, ConnectorKind::Output, units))
        .collect();
    let parameters: Vec<&(String, Mapped)> = map
        .settable
        .iter()
        .filter(|(_, m)| md.variables()[m.fmi].causality == fmi::Causality::Parameter)
        .collect();
    let mut connectors: Vec<Connector> = inputs.iter().chain(&outputs).flatten().cloned().collect();
    for (_, m) in &parameters {
        connectors.extend(fmu_connector(md, m, ConnectorKind::Parameter, units));
    }
    // Every value the config sets that is not the FMU's own: parameters, states' start
    // values (settable outputs), inputs' start values; SI.
    let mut values: Vec<(&str, &UnitMap, Option<f64>, String)> = Vec::new();
    for (name, mapped) in &map.settable {
        let default = c.description.variable(name).and_then(|v| v.start.as_ref());
        if let Some(value) = c.parameters.get(name).filter(|v| Some(*v) != default) {
            values.push((name, &mapped.unit, number(value), format!("{value:?}")));
        }
    }
    for ((v, x), mapped) in c.description.inputs().zip(&c.input_starts).zip(&map.inputs) {
        if !x.is_nan() && Some(*x) != v.start.as_ref().and_then(number) {
            values.push((&v.name, &mapped.unit, Some(*x), x.to_string()));
        }
    }
    let mut errors = Vec::new();
    for (name, unit, si, shown) in values {
        let k = connectors.iter_mut().find(|k| k.name == name);
        let (Some(k), Some(si)) = (k, si) else {
            errors.push(format!(
                "component '{}': the config sets {name} = {shown}, which is no real, \
                 integer or boolean value, and the parameter set of the export carries no other",
                c.name
            ));
            continue;
        };
        // In the FMU's unit, which the value names unless it is the SI unit itself.
        let converts = unit.factor != 1.0 || unit.offset != 0.0;
        if converts && k.unit.is_empty() {
            errors.push(format!(
                "component '{}': {name} is in a unit the FMU defines in no SI base units, so \
                 the parameter set cannot name it",
                c.name
            ));
            continue;
        }
        k.value = Some(if k.ty == ConnectorType::Real {
            unit.from_si(si)
        } else {
            si
        });
        k.value_has_unit = converts;
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let with_unit =
        |k: &Option<Connector>, m: &Mapped| k.as_ref().map(|k| (k.name.clone(), m.unit.clone()));
    Ok(Part {
        fmu,
        connectors,
        inputs: inputs
            .iter()
            .zip(&map.inputs)
            .map(|(k, m)| with_unit(k, m))
            .collect(),
        outputs: outputs
            .iter()
            .zip(&map.outputs)
            .map(|(k, m)| with_unit(k, m))
            .collect(),
    })
}

/// A value as the parameter set writes it (a boolean as 0 or 1); `None` for text.
fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Real(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        Value::Boolean(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    }
}

fn library_bytes(library: Option<&Path>) -> Result<Vec<u8>, Vec<String>> {
    super::fmu::library_bytes(library).map_err(|e| vec![e])
}

fn variable(variables: &[FmiVariable], bound: impl Fn(&Binding) -> bool) -> Option<String> {
    variables
        .iter()
        .find(|v| bound(&v.binding))
        .map(|v| v.name.clone())
}

/// The SSD connector of an FMU variable: real inputs, outputs and the parameters a
/// parameter set can set (with their values); constants fixed at export are none.
fn connector(v: &FmiVariable) -> Option<Connector> {
    let FmiValue::Real { unit, start, .. } = &v.value else {
        return None;
    };
    let (kind, value) = match (&v.causality, &v.binding) {
        (FmiCausality::Input, _) => (ConnectorKind::Input, None),
        (FmiCausality::Output, _) => (ConnectorKind::Output, None),
        // NaN is the bench's "not set" (an optional parameter): no value to bind.
        (FmiCausality::Parameter, Binding::Parameter(_)) => {
            (ConnectorKind::Parameter, start.filter(|x| !x.is_nan()))
        }
        _ => return None,
    };
    Some(Connector {
        name: v.name.clone(),
        kind,
        ty: ConnectorType::Real,
        unit: unit.clone(),
        value,
        value_has_unit: false,
    })
}

/// The `--set` settings that give an FMU exactly the component's configuration: its
/// parameters, and the start values of its states and inputs.
fn settings_of(spec: &ComponentSpec) -> Vec<String> {
    let mut settings = Vec::new();
    for (name, value) in scenario::params_file::to_table(&spec.parameters) {
        let is_parameter = spec
            .description
            .variable(&name)
            .is_some_and(|v| v.causality == Causality::Parameter);
        let prefix = if is_parameter { "" } else { "start." };
        settings.push(format!("{prefix}{name}={value}"));
    }
    // An input with no start value (NaN) is left unset: the FMU starts it the same way.
    let set_inputs = spec.description.inputs().zip(&spec.input_starts);
    for (v, x) in set_inputs.filter(|(_, x)| !x.is_nan()) {
        settings.push(format!("start.{}={x:?}", v.name));
    }
    settings
}
