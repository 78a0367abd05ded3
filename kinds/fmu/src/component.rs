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
}

impl FmuComponent {
    pub fn new(fmu: fmi::Fmu, map: Arc<FmuDescription>, name: &str) -> Self {
        FmuComponent {
            fmu,
            map,
            name: name.to_string(),
            instance: None,
        }
    }

    fn instance(&mut self) -> Result<&mut fmi::Instance, ComponentError> {
        self.instance.as_mut().ok_or_else(not_instantiated)
    }

    fn set_inputs(&mut self, inputs: &[f64]) -> Result<(), ComponentError> {
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        set_inputs(self.instance()?, &fmu, &map, inputs, |_| true)
    }

    fn get_outputs(&mut self, outputs: &mut [f64]) -> Result<(), ComponentError> {
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        get_outputs(self.instance()?, &fmu, &map, outputs)
    }
}

pub(crate) fn not_instantiated() -> ComponentError {
    ComponentError::new("the FMU is not instantiated (parameters were not set)")
}

/// Sets the inputs `pick` chooses, converted from SI to the FMU's units.
pub(crate) fn set_inputs(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    inputs: &[f64],
    pick: impl Fn(&fmi::Variable) -> bool,
) -> Result<(), ComponentError> {
    // Handles, not copies: the FMU and the map are shared, their variables borrowed.
    let variables = fmu.description().variables();
    for (mapped, &x) in map.inputs.iter().zip(inputs) {
        let variable = &variables[mapped.fmi];
        if pick(variable) {
            instance
                .set_f64(variable, mapped.unit.from_si(x))
                .map_err(fmu_error)?;
        }
    }
    Ok(())
}

/// Reads the outputs, converted to SI.
pub(crate) fn get_outputs(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    outputs: &mut [f64],
) -> Result<(), ComponentError> {
    let variables = fmu.description().variables();
    for (mapped, out) in map.outputs.iter().zip(outputs) {
        let value = instance
            .get_f64(&variables[mapped.fmi])
            .map_err(fmu_error)?;
        *out = mapped.unit.to_si(value);
    }
    Ok(())
}

/// Sets the parameters and start values the config gives, in the FMU's units.
pub(crate) fn set_parameters(
    instance: &mut fmi::Instance,
    fmu: &fmi::Fmu,
    map: &FmuDescription,
    parameters: &Parameters,
) -> Result<(), ComponentError> {
    let variables = fmu.description().variables();
    for (key, mapped) in &map.settable {
        let variable = &variables[mapped.fmi];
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

    fn terminate(&mut self) -> Result<(), ComponentError> {
        let result = match &mut self.instance {
            Some(instance) => instance.terminate().map_err(fmu_error),
            None => Ok(()),
        };
        self.instance = None;
        result
    }
}
