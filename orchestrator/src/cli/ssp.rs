//! `export-ssp`: a scenario as an SSP 1.0 package. Every component becomes an FMI 2.0
//! Co-Simulation FMU exactly as `export-fmu` makes it (its configured parameters and
//! start values fixed in); the `system-ssp` crate writes the package around them.

use std::path::{Path, PathBuf};

use cosim::Causality;
use scenario::{ComponentSpec, InputSource, Scenario, Transform};
use simbench_fmu::layout::{Binding, FmiCausality, FmiValue, FmiVariable};
use simbench_fmu::package;
use simbench_fmu::FmiVersion;
use system_ssp::write::{self, Component, Connection, Connector, ConnectorKind, System};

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
        .filter(|c| !exportable.contains(&c.description.kind.as_str()))
        .map(|c| {
            format!(
                "component '{}' (kind '{}') cannot be exported as an FMU: only the \
                 built-in models can (`orchestrator describe` lists them)",
                c.name, c.description.kind
            )
        })
        .collect();
    if !refused.is_empty() {
        return Err(refused);
    }
    let library = library_bytes(library)?;
    let mut errors = Vec::new();
    let mut fmus = Vec::new();
    for c in &scenario.components {
        match package::export(
            &c.description.kind,
            &settings_of(c),
            FmiVersion::V2,
            &library,
        ) {
            Ok(fmu) => fmus.push(fmu),
            Err(e) => errors.push(format!("component '{}': {e}", c.name)),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let components: Vec<Component> = scenario
        .components
        .iter()
        .zip(&fmus)
        .map(|(c, fmu)| Component {
            name: c.name.clone(),
            fmu: fmu.bytes.clone(),
            connectors: fmu.variables.iter().filter_map(connector).collect(),
        })
        .collect();
    // FMU variable names by the bench's input and output indices.
    let input = |c: usize, i: usize| variable(&fmus[c].variables, |b| *b == Binding::Input(i));
    let output = |c: usize, o: usize| {
        variable(
            &fmus[c].variables,
            |b| matches!(b, Binding::Output { index, .. } if *index == o),
        )
    };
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
            let (Some(to), Some(from)) = (input(c, i), output(component, o)) else {
                errors.push(format!(
                    "the connection to input {i} of '{}' has no FMU variable at one end",
                    spec.name
                ));
                continue;
            };
            connections.push(Connection {
                from: (scenario.components[component].name.clone(), from),
                to: (spec.name.clone(), to),
                factor: linear.factor,
                offset: linear.offset,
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
    })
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
        unit: unit.clone(),
        value,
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
