//! An FMU instance behind the bench's component lifecycle:
//!
//! | bench | FMU |
//! |---|---|
//! | `set_parameters` | instantiate; set parameters and start values (in the FMU's units) |
//! | `initialize(t_0, inputs)` | set the inputs' start values; enter and exit initialisation mode at `t_0` |
//! | `do_step(t_k, h, inputs)` | set the inputs at `t_k`; `doStep(t_k, h)`; read the outputs at `t_{k+1}` |
//! | `terminate` | terminate; free |
//!
//! An FMU is a continuous component: its outputs after a step belong to the step's end.
//! Every status worse than Warning is an error naming the call and the time; the FMU's
//! log messages go to stderr (the component's `stderr.log` under process hosting).

use std::sync::Arc;

use cosim::{Component, ComponentError, Parameters, Stepped, Value};

use super::description::FmuDescription;

pub struct FmuComponent {
    fmu: fmi::Fmu,
    map: Arc<FmuDescription>,
    name: String,
    instance: Option<fmi::Instance>,
    /// One array's values between the bench and the FMU (kept: no allocation per step).
    scratch: Vec<f64>,
}

impl FmuComponent {
    pub fn new(fmu: fmi::Fmu, map: Arc<FmuDescription>, name: &str) -> Self {
        FmuComponent {
            fmu,
            map,
            name: name.to_string(),
            instance: None,
            scratch: Vec::new(),
        }
    }

    fn instance(&mut self) -> Result<&mut fmi::Instance, ComponentError> {
        self.instance.as_mut().ok_or_else(not_instantiated)
    }

    fn set_inputs(&mut self, inputs: &[f64]) -> Result<(), ComponentError> {
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        set_inputs(
            instance,
            &self.fmu,
            &self.map,
            inputs,
            &mut self.scratch,
            |_| true,
        )
    }

    fn get_outputs(&mut self, outputs: &mut [f64]) -> Result<(), ComponentError> {
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        get_outputs(instance, &self.fmu, &self.map, outputs, &mut self.scratch)
    }
}

pub(crate) fn not_instantiated() -> ComponentError {
    ComponentError::new("the FMU is not instantiated (parameters were not set)")
}

/// The mapped variables grouped by FMI variable: a scalar alone, an array's elements
/// together (they are consecutive), with their position in `mapped`.
fn by_variable<M>(mapped: &[M], fmi: impl Fn(&M) -> usize) -> impl Iterator<Item = (usize, &[M])> {
    let mut offset = 0;
    mapped
        .chunk_by(move |a, b| fmi(a) == fmi(b))
        .map(move |group| {
            let start = offset;
            offset += group.len();
            (start, group)
        })
}

/// Sets the inputs `pick` chooses, converted from SI to the FMU's units; an array whole,
/// in one call.
pub(crate) fn set_inputs(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    inputs: &[f64],
    scratch: &mut Vec<f64>,
    pick: impl Fn(&fmi::Variable) -> bool,
) -> Result<(), ComponentError> {
    // Handles, not copies: the FMU and the map are shared, their variables borrowed.
    let variables = fmu.description().variables();
    for (start, group) in by_variable(&map.inputs, |m| m.fmi) {
        let variable = &variables[group[0].fmi];
        if !pick(variable) {
            continue;
        }
        let values = inputs.get(start..start + group.len()).unwrap_or_default();
        match group[0].element {
            None => {
                if let Some(&x) = values.first() {
                    instance
                        .set_f64(variable, group[0].unit.from_si(x))
                        .map_err(fmu_error)?;
                }
            }
            Some(element) => {
                scratch.clear();
                scratch.resize(element.count, 0.0);
                for (mapped, &x) in group.iter().zip(values) {
                    if let Some(e) = mapped.element {
                        scratch[e.index] = mapped.unit.from_si(x);
                    }
                }
                instance
                    .set_f64_array(variable, scratch)
                    .map_err(fmu_error)?;
            }
        }
    }
    Ok(())
}

/// Reads the outputs, converted to SI; an array whole, in one call.
pub(crate) fn get_outputs(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    outputs: &mut [f64],
    scratch: &mut Vec<f64>,
) -> Result<(), ComponentError> {
    let variables = fmu.description().variables();
    for (start, group) in by_variable(&map.outputs, |m| m.fmi) {
        let variable = &variables[group[0].fmi];
        let end = (start + group.len()).min(outputs.len());
        let Some(out) = outputs.get_mut(start..end) else {
            continue;
        };
        match group[0].element {
            None => {
                let value = instance.get_f64(variable).map_err(fmu_error)?;
                if let Some(slot) = out.first_mut() {
                    *slot = group[0].unit.to_si(value);
                }
            }
            Some(element) => {
                scratch.clear();
                scratch.resize(element.count, 0.0);
                instance
                    .get_f64_array(variable, scratch)
                    .map_err(fmu_error)?;
                for (mapped, slot) in group.iter().zip(out) {
                    if let Some(e) = mapped.element {
                        *slot = mapped.unit.to_si(scratch[e.index]);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Sets the parameters and start values the config gives, in the FMU's units; an array
/// whole, its elements the config does not give at their start values.
pub(crate) fn set_parameters(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    parameters: &Parameters,
) -> Result<(), ComponentError> {
    let variables = fmu.description().variables();
    for (_, group) in by_variable(&map.settable, |(_, m)| m.fmi) {
        let (key, mapped) = &group[0];
        let variable = &variables[mapped.fmi];
        if let Some(element) = mapped.element {
            set_array_parameter(instance, variable, element, group, parameters)?;
            continue;
        }
        let set = match parameters.get(key) {
            None => continue,
            Some(Value::Real(x)) => instance.set_f64(variable, mapped.unit.from_si(*x)),
            Some(Value::Integer(i)) => instance.set_f64(variable, *i as f64),
            Some(Value::Boolean(b)) => instance.set_value(variable, &fmi::Value::Boolean(*b)),
            Some(Value::Text(item)) => {
                let (_, v) = mapped
                    .items
                    .iter()
                    .find(|(n, _)| n == item)
                    .ok_or_else(|| {
                        ComponentError::new(format!("'{item}' is not an item of {key}"))
                    })?;
                instance.set_value(variable, &fmi::Value::Enumeration(*v))
            }
            Some(Value::Table(_)) => continue,
        };
        set.map_err(|e| ComponentError::new(format!("{key}: {e}")))?;
    }
    Ok(())
}

/// An array parameter (or array of states) set whole: the elements given, the others at
/// their start values; not set when no element is given.
fn set_array_parameter(
    instance: &mut fmi::Instance,
    variable: &fmi::Variable,
    element: super::description::Element,
    group: &[(String, super::description::Mapped)],
    parameters: &Parameters,
) -> Result<(), ComponentError> {
    let start = |index: usize| {
        let value = if variable.start.len() > 1 {
            variable.start.get(index)
        } else {
            variable.start.first()
        };
        value.and_then(fmi::Value::to_f64).unwrap_or(0.0)
    };
    let mut array: Vec<f64> = (0..element.count).map(start).collect();
    let mut given = false;
    for (key, mapped) in group {
        let Some(e) = mapped.element else { continue };
        let x = match parameters.get(key) {
            None => continue,
            Some(Value::Real(x)) => mapped.unit.from_si(*x),
            Some(Value::Integer(i)) => *i as f64,
            Some(other) => {
                return Err(ComponentError::new(format!(
                    "{key}: an array element takes a number, not {other:?}"
                )))
            }
        };
        array[e.index] = x;
        given = true;
    }
    if !given {
        return Ok(());
    }
    instance
        .set_f64_array(variable, &array)
        .map_err(|e| ComponentError::new(format!("{}: {e}", variable.name)))
}

/// Sets the tunable parameter `name` to `value` (SI) between steps, in the FMU's unit; an
/// array's element by reading the array, changing it and setting it whole.
pub(crate) fn set_tunable(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    name: &str,
    value: f64,
    scratch: &mut Vec<f64>,
) -> Result<(), ComponentError> {
    let tunable = map
        .description
        .variable(name)
        .is_some_and(|v| v.is_tunable());
    let mapped = map.settable.iter().find(|(key, _)| key == name);
    let (Some((_, mapped)), true) = (mapped, tunable) else {
        let names: Vec<&str> = map
            .description
            .tunables()
            .map(|v| v.name.as_str())
            .collect();
        return Err(ComponentError::new(format!(
            "'{name}' is not a tunable parameter of the FMU (tunable: {})",
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        )));
    };
    let variable = &fmu.description().variables()[mapped.fmi];
    let x = mapped.unit.from_si(value);
    let set = match mapped.element {
        None => instance.set_f64(variable, x),
        Some(element) => {
            scratch.clear();
            scratch.resize(element.count, 0.0);
            instance.get_f64_array(variable, scratch).and_then(|()| {
                scratch[element.index] = x;
                instance.set_f64_array(variable, scratch)
            })
        }
    };
    set.map_err(|e| ComponentError::new(format!("{name}: {e}")))
}

pub(crate) fn fmu_error(e: fmi::FmuError) -> ComponentError {
    ComponentError::new(e.to_string())
}

impl Component for FmuComponent {
    fn set_parameters(&mut self, parameters: &Parameters) -> Result<(), ComponentError> {
        let name = self.name.clone();
        let instance = self
            .fmu
            .instantiate(&self.name, move |message| eprintln!("{name}: {message}"))
            .map_err(fmu_error)?;
        self.instance = Some(instance);
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        set_parameters(self.instance()?, &fmu, &map, parameters)
    }

    fn initialize(
        &mut self,
        t0: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        self.set_inputs(inputs)?;
        let experiment = fmi::Experiment {
            start_time: t0,
            stop_time: None,
            tolerance: self.fmu.description().default_experiment.tolerance,
        };
        let instance = self.instance()?;
        instance
            .enter_initialization_mode(&experiment)
            .map_err(fmu_error)?;
        instance.exit_initialization_mode().map_err(fmu_error)?;
        self.get_outputs(outputs)
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError> {
        self.set_inputs(inputs)?;
        let mut stepped = Stepped::Done;
        if h > 0.0 {
            let outcome = self.instance()?.do_step(t, h).map_err(fmu_error)?;
            if outcome.terminate_simulation {
                let at = outcome.last_successful_time;
                stepped = Stepped::EndRequested {
                    at,
                    reason: format!("the FMU asked to end the simulation at t = {at} s"),
                };
            }
        }
        self.get_outputs(outputs)?;
        Ok(stepped)
    }

    /// Between steps: the FMU is in Step Mode, where FMI allows tunable parameters.
    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        set_tunable(instance, &fmu, &map, name, value, &mut self.scratch)
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        let result = match &mut self.instance {
            Some(instance) => instance.terminate().map_err(fmu_error),
            None => Ok(()),
        };
        self.instance = None;
        result
    }
}
