//! How an FMU component runs, from its config table: the interface (`interface =
//! "co-simulation"` or `"model-exchange"`; by default Co-Simulation when the FMU has it)
//! and, for Model Exchange, the bench's integrator (`solver`, `substeps`, `rtol`,
//! `atol`). Checked when the scenario is read, each mistake at its key; handed to a
//! component process as arguments.

use std::ffi::OsString;

use scenario::{join, Context, Node, Table};

use crate::solver::Method;

pub const INTERFACE_KEY: &str = "interface";
pub const SOLVER_KEY: &str = "solver";
pub const SUBSTEPS_KEY: &str = "substeps";
pub const RTOL_KEY: &str = "rtol";
pub const ATOL_KEY: &str = "atol";

/// The solver keys, which only Model Exchange takes.
const SOLVER_KEYS: [&str; 4] = [SOLVER_KEY, SUBSTEPS_KEY, RTOL_KEY, ATOL_KEY];

pub const INTERFACES: [&str; 2] = ["co-simulation", "model-exchange"];
pub const SOLVERS: [&str; 3] = ["dopri5", "rk4", "euler"];

/// The default solver and its tolerances.
pub const DEFAULT_SOLVER: &str = "dopri5";
pub const DEFAULT_RTOL: f64 = 1e-6;
pub const DEFAULT_ATOL: f64 = 1e-9;
/// The bounds of the settings, both included.
pub const SUBSTEPS_RANGE: (i64, i64) = (1, 10_000);
pub const RTOL_RANGE: (f64, f64) = (1e-14, 0.1);
pub const ATOL_RANGE: (f64, f64) = (1e-300, 1e6);

/// How the FMU is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Run {
    /// The FMU steps itself (`doStep`).
    CoSimulation,
    /// The bench integrates it with this method.
    ModelExchange(Method),
}

impl Run {
    /// Without settings: Co-Simulation if the FMU has it, else Model Exchange with the
    /// default solver.
    pub fn default_for(description: &fmi::ModelDescription) -> Run {
        if description.co_simulation.is_some() {
            Run::CoSimulation
        } else {
            Run::ModelExchange(default_method())
        }
    }

    /// The arguments that tell a component process the same (none for Co-Simulation, so
    /// that its command line is as it always was).
    pub fn to_arguments(&self) -> Vec<OsString> {
        let Run::ModelExchange(method) = self else {
            return Vec::new();
        };
        let mut arguments = vec![ARGUMENT.into()];
        arguments.push(
            match method {
                Method::Euler { substeps } => format!("euler:{substeps}"),
                Method::Rk4 { substeps } => format!("rk4:{substeps}"),
                // `{:?}` prints the shortest text that reads back as the same double.
                Method::Dopri5 { rtol, atol } => format!("dopri5:{rtol:?}:{atol:?}"),
            }
            .into(),
        );
        arguments
    }

    /// What [`Run::to_arguments`] wrote, from a component process's arguments.
    pub fn from_arguments(arguments: &[OsString]) -> Result<Run, SettingsError> {
        let Some(position) = arguments.iter().position(|a| a == ARGUMENT) else {
            return Ok(Run::CoSimulation);
        };
        let text = arguments
            .get(position + 1)
            .and_then(|a| a.to_str())
            .ok_or(SettingsError::Argument(String::new()))?;
        let invalid = || SettingsError::Argument(text.to_string());
        let parts: Vec<&str> = text.split(':').collect();
        let substeps = |s: &str| s.parse::<u32>().map_err(|_| invalid());
        let number = |s: &str| s.parse::<f64>().map_err(|_| invalid());
        let method = match parts.as_slice() {
            ["euler", n] => Method::Euler {
                substeps: substeps(n)?,
            },
            ["rk4", n] => Method::Rk4 {
                substeps: substeps(n)?,
            },
            ["dopri5", rtol, atol] => Method::Dopri5 {
                rtol: number(rtol)?,
                atol: number(atol)?,
            },
            _ => return Err(invalid()),
        };
        Ok(Run::ModelExchange(method))
    }
}

/// The argument of a component process that says Model Exchange, and how it is solved.
const ARGUMENT: &str = "--model-exchange";

/// A component process's arguments that do not say how to run the FMU.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("--model-exchange takes euler:N, rk4:N or dopri5:RTOL:ATOL, not '{0}'")]
    Argument(String),
}

fn default_method() -> Method {
    Method::Dopri5 {
        rtol: DEFAULT_RTOL,
        atol: DEFAULT_ATOL,
    }
}

/// Reads the interface and solver keys of the component table at `path`; `None` after
/// telling `cx` what was wrong.
pub fn read(
    cx: &mut Context,
    table: &Table,
    path: &str,
    description: &fmi::ModelDescription,
) -> Option<Run> {
    let errors_before = cx.errors.len();
    let key = |name: &str| join(path, name);
    let interface = cx.word(table, &key(INTERFACE_KEY), INTERFACE_KEY, &INTERFACES)?;
    let model_exchange = match interface {
        Some("model-exchange") => {
            if description.model_exchange.is_none() {
                interface_missing(cx, table, path, "Model Exchange", description);
            }
            true
        }
        Some(_) => {
            if description.co_simulation.is_none() {
                interface_missing(cx, table, path, "Co-Simulation", description);
            }
            false
        }
        None => description.co_simulation.is_none(),
    };
    if !model_exchange {
        for name in SOLVER_KEYS {
            if let Some(entry) = table.get(name) {
                cx.error(
                    entry.key_origin,
                    &key(name),
                    "the bench integrates only a Model Exchange FMU; this one runs as \
                     Co-Simulation (interface = \"model-exchange\" to integrate it)",
                );
            }
        }
        return (cx.errors.len() == errors_before).then_some(Run::CoSimulation);
    }
    let solver = cx
        .word(table, &key(SOLVER_KEY), SOLVER_KEY, &SOLVERS)?
        .unwrap_or(DEFAULT_SOLVER);
    let fixed = solver != "dopri5";
    for (name, wanted) in [
        (SUBSTEPS_KEY, fixed),
        (RTOL_KEY, !fixed),
        (ATOL_KEY, !fixed),
    ] {
        if let (Some(entry), false) = (table.get(name), wanted) {
            let message = if fixed {
                format!("{name} is for the adaptive solver dopri5; {solver} takes substeps")
            } else {
                "substeps is for the fixed-step solvers rk4 and euler; dopri5 chooses its \
                 steps by rtol and atol"
                    .to_string()
            };
            cx.error(entry.key_origin, &key(name), message);
        }
    }
    let method = if fixed {
        let substeps = match table.get(SUBSTEPS_KEY) {
            None => 1,
            Some(entry) => match entry.item.node {
                Node::Int(n) if (SUBSTEPS_RANGE.0..=SUBSTEPS_RANGE.1).contains(&n) => n as u32,
                _ => {
                    cx.error(
                        entry.item.origin,
                        &key(SUBSTEPS_KEY),
                        format!(
                            "must be a whole number from {} to {}",
                            SUBSTEPS_RANGE.0, SUBSTEPS_RANGE.1
                        ),
                    );
                    1
                }
            },
        };
        if solver == "euler" {
            Method::Euler { substeps }
        } else {
            Method::Rk4 { substeps }
        }
    } else {
        Method::Dopri5 {
            rtol: tolerance(cx, table, path, RTOL_KEY, DEFAULT_RTOL, RTOL_RANGE),
            atol: tolerance(cx, table, path, ATOL_KEY, DEFAULT_ATOL, ATOL_RANGE),
        }
    };
    (cx.errors.len() == errors_before).then_some(Run::ModelExchange(method))
}

fn interface_missing(
    cx: &mut Context,
    table: &Table,
    path: &str,
    wanted: &str,
    description: &fmi::ModelDescription,
) {
    if let Some(entry) = table.get(INTERFACE_KEY) {
        cx.error(
            entry.item.origin,
            &join(path, INTERFACE_KEY),
            format!(
                "the FMU has no {wanted} interface (it has: {})",
                description.interfaces()
            ),
        );
    }
}

/// A tolerance in `range` (both ends included), `default` when absent.
fn tolerance(
    cx: &mut Context,
    table: &Table,
    path: &str,
    name: &str,
    default: f64,
    range: (f64, f64),
) -> f64 {
    let Some(entry) = table.get(name) else {
        return default;
    };
    let key = join(path, name);
    let Some(value) = cx.number(&entry.item, &key) else {
        return default;
    };
    if !(range.0..=range.1).contains(&value) {
        cx.error(
            entry.item.origin,
            &key,
            format!("must be from {:e} to {:e}, not {value}", range.0, range.1),
        );
        return default;
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_goes_to_a_component_process_and_back_as_it_was() {
        for run in [
            Run::CoSimulation,
            Run::ModelExchange(Method::Euler { substeps: 7 }),
            Run::ModelExchange(Method::Rk4 { substeps: 10_000 }),
            Run::ModelExchange(Method::Dopri5 {
                rtol: 1e-7,
                atol: 0.1 + 0.2,
            }),
        ] {
            let mut arguments: Vec<OsString> = vec!["--fmu".into(), "x.fmu".into()];
            arguments.extend(run.to_arguments());
            assert_eq!(Run::from_arguments(&arguments).unwrap(), run);
        }
        let wrong: Vec<OsString> = vec![ARGUMENT.into(), "rk5:1".into()];
        assert!(Run::from_arguments(&wrong).is_err());
        let missing: Vec<OsString> = vec![ARGUMENT.into()];
        assert!(Run::from_arguments(&missing).is_err());
    }
}
