//! A Model Exchange FMU behind the bench's component lifecycle, integrated by the bench:
//!
//! | bench | FMU |
//! |---|---|
//! | `set_parameters` | instantiate for Model Exchange; set parameters and start values |
//! | `initialize(t_0, inputs)` | set the inputs' start values; enter and exit initialisation mode at `t_0`; the initial event iteration; Continuous-Time Mode |
//! | `do_step(t_k, h, inputs)` | set the inputs at `t_k` (a changed discrete input is an event at `t_k`); integrate to `t_{k+1}` with them held, handling every event inside; read the outputs at `t_{k+1}`, after the events there |
//! | `terminate` | terminate; free |
//!
//! Events: **time events** (the next event time of the last event update; the
//! integrator steps exactly to it), **state events** (an event indicator changes its
//! domain over an integrator step; located by [`crate::events`] on the step's
//! continuous extension to 1e-10 s), **step events** (`completedIntegratorStep` after
//! every accepted step asks for Event Mode). At each, Event Mode and the event iteration
//! (`newDiscreteStates` / `updateDiscreteStates` until no more is needed); the states
//! are read again and the integrator restarted. The FMU's `terminateSimulation` ends
//! the run at the time it was asked ([`Stepped::EndRequested`]).

use std::sync::Arc;

use cosim::{Component, ComponentError, Parameters, Stepped};

use crate::component::{
    fmu_error, get_outputs, not_instantiated, set_inputs, set_parameters, set_tunable,
};
use crate::description::FmuDescription;
use crate::events;
use crate::solver::{Integrator, Method, Rhs, SolverError};

/// The most event updates at one instant before the event iteration is given up.
pub const MAX_EVENT_ITERATIONS: u32 = 1000;
/// The most integrator steps in one communication step before it is given up.
pub const MAX_STEPS: u64 = 1_000_000;

/// Why integrating the FMU failed.
#[derive(Debug, thiserror::Error)]
pub enum ModelExchangeError {
    #[error(transparent)]
    Fmu(#[from] fmi::FmuError),
    #[error(transparent)]
    Solver(#[from] SolverError<fmi::FmuError>),
    #[error(
        "the event iteration at t = {t} s did not end after {MAX_EVENT_ITERATIONS} updates \
         (the FMU keeps asking for new discrete states)"
    )]
    EventIteration { t: f64 },
    #[error("more than {MAX_STEPS} integrator steps in the communication step from t = {t} s")]
    TooManySteps { t: f64 },
}

impl From<ModelExchangeError> for ComponentError {
    fn from(e: ModelExchangeError) -> ComponentError {
        ComponentError::new(e.to_string())
    }
}

/// The FMU as the integrator sees it: time and states in, derivatives out.
struct Model<'a> {
    instance: &'a mut fmi::Instance,
}

impl Rhs for Model<'_> {
    type Error = fmi::FmuError;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), fmi::FmuError> {
        self.instance.set_time(t)?;
        if !x.is_empty() {
            self.instance.set_continuous_states(x)?;
            self.instance.get_derivatives(dx)?;
        }
        Ok(())
    }
}

/// The continuous part between calls: states, derivatives and indicators at the
/// current time, the next time event, the integrator.
struct Continuous {
    t: f64,
    x: Vec<f64>,
    f: Vec<f64>,
    z: Vec<f64>,
    next_event: Option<f64>,
    integrator: Integrator,
}

pub struct ModelExchangeComponent {
    fmu: fmi::Fmu,
    map: Arc<FmuDescription>,
    name: String,
    method: Method,
    instance: Option<fmi::Instance>,
    state: Option<Continuous>,
    /// The discrete inputs as last set (a change is an event).
    discrete_inputs: Vec<Option<f64>>,
    /// The FMU asked to end at this time during the initial event iteration.
    end_at_start: Option<f64>,
    /// Tunable parameters set since the last step: an event at the next step's start,
    /// where FMI allows them (Event Mode).
    tuned: Vec<(String, f64)>,
    /// One array's values between the bench and the FMU (kept: no allocation per step).
    scratch: Vec<f64>,
}

impl ModelExchangeComponent {
    pub fn new(fmu: fmi::Fmu, map: Arc<FmuDescription>, name: &str, method: Method) -> Self {
        ModelExchangeComponent {
            fmu,
            map,
            name: name.to_string(),
            method,
            instance: None,
            state: None,
            discrete_inputs: Vec::new(),
            end_at_start: None,
            tuned: Vec::new(),
            scratch: Vec::new(),
        }
    }

    fn is_continuous(variable: &fmi::Variable) -> bool {
        variable.variability == fmi::Variability::Continuous
    }

    /// The discrete inputs whose value differs from the last set.
    fn changed_discrete_inputs(&self, inputs: &[f64]) -> bool {
        let variables = self.fmu.description().variables();
        self.map
            .inputs
            .iter()
            .zip(inputs)
            .zip(&self.discrete_inputs)
            .any(|((mapped, &x), last)| {
                !Self::is_continuous(&variables[mapped.fmi])
                    && last.is_none_or(|last| last.to_bits() != x.to_bits())
            })
    }

    fn remember_discrete_inputs(&mut self, inputs: &[f64]) {
        let variables = self.fmu.description().variables();
        self.discrete_inputs = self
            .map
            .inputs
            .iter()
            .zip(inputs)
            .map(|(mapped, &x)| (!Self::is_continuous(&variables[mapped.fmi])).then_some(x))
            .collect();
    }

    /// Integrates from `t` to `t + h` (the inputs set); `Some(time)` if the FMU asked to
    /// end there.
    fn integrate(&mut self, t: f64, h: f64) -> Result<Option<f64>, ModelExchangeError> {
        let (Some(instance), Some(state)) = (self.instance.as_mut(), self.state.as_mut()) else {
            return Ok(None);
        };
        let t_end = t + h;
        let substeps = self.method.substeps();
        let needs_completed = self
            .fmu
            .description()
            .model_exchange
            .as_ref()
            .is_some_and(|me| me.needs_completed_integrator_step);
        let mut grid_index: u32 = 1;
        let mut steps: u64 = 0;
        let mut z_start = state.z.clone();
        while state.t < t_end {
            // The next point of the fixed grid (t_end for the adaptive method).
            let grid = match substeps {
                Some(n) if grid_index < n => t + h * f64::from(grid_index) / f64::from(n),
                _ => t_end,
            };
            let time_event = state.next_event.filter(|&te| te <= grid);
            let target = time_event.map_or(grid, |te| te.max(state.t));
            let t_start = state.t;
            if target > state.t {
                let mut model = Model {
                    instance: &mut *instance,
                };
                state.t = state.integrator.step(
                    &mut model,
                    state.t,
                    &mut state.x,
                    &mut state.f,
                    target,
                )?;
                if !state.z.is_empty() {
                    instance.get_event_indicators(&mut state.z)?;
                }
            }
            let mut event = false;
            if state.t > t_start && events::crossed(&z_start, &state.z) {
                // A state event: to the crossing, along the step's extension.
                let integrator = &state.integrator;
                let mut x = state.x.clone();
                let located = events::locate(t_start, &z_start, state.t, &state.z, |time, z| {
                    integrator.interpolate(time, &mut x);
                    instance.set_time(time)?;
                    if !x.is_empty() {
                        instance.set_continuous_states(&x)?;
                    }
                    instance.get_event_indicators(z)
                })?;
                state.integrator.interpolate(located.t, &mut state.x);
                state.t = located.t;
                state.z.copy_from_slice(&located.indicators);
                instance.set_time(state.t)?;
                if !state.x.is_empty() {
                    instance.set_continuous_states(&state.x)?;
                }
                event = true;
            }
            if state.t > t_start && needs_completed {
                let step = instance.completed_integrator_step()?;
                if step.terminate_simulation {
                    return Ok(Some(state.t));
                }
                event |= step.enter_event_mode;
            }
            if time_event.is_some_and(|te| state.t >= te) {
                event = true;
            }
            if event {
                instance.enter_event_mode()?;
                if Self::event_iteration(instance, state)? {
                    return Ok(Some(state.t));
                }
            }
            if substeps.is_some() && state.t >= grid {
                grid_index += 1;
            }
            z_start.copy_from_slice(&state.z);
            steps += 1;
            if steps > MAX_STEPS {
                return Err(ModelExchangeError::TooManySteps { t });
            }
        }
        Ok(None)
    }

    /// In Event Mode: updates the discrete states until the FMU needs no more, then back
    /// to Continuous-Time Mode with the states read again; `true` if the FMU asked to end.
    fn event_iteration(
        instance: &mut fmi::Instance,
        state: &mut Continuous,
    ) -> Result<bool, ModelExchangeError> {
        let mut values_changed = false;
        let mut iterations = 0;
        loop {
            let update = instance.update_discrete_states()?;
            if update.terminate_simulation {
                return Ok(true);
            }
            values_changed |= update.values_of_continuous_states_changed;
            state.next_event = update.next_event_time;
            if !update.discrete_states_need_update {
                break;
            }
            iterations += 1;
            if iterations >= MAX_EVENT_ITERATIONS {
                return Err(ModelExchangeError::EventIteration { t: state.t });
            }
        }
        instance.enter_continuous_time_mode()?;
        if !state.x.is_empty() {
            instance.get_continuous_states(&mut state.x)?;
        }
        Self::evaluate(instance, state)?;
        if values_changed {
            state.integrator.restart();
        }
        Ok(false)
    }

    /// The derivatives and indicators at the current time and states.
    fn evaluate(
        instance: &mut fmi::Instance,
        state: &mut Continuous,
    ) -> Result<(), ModelExchangeError> {
        Model {
            instance: &mut *instance,
        }
        .derivatives(state.t, &state.x, &mut state.f)?;
        if !state.z.is_empty() {
            instance.get_event_indicators(&mut state.z)?;
        }
        Ok(())
    }

    /// At `t` with new inputs: the continuous ones set as they are, a change of a
    /// discrete one as an event; `Some(t)` if the FMU asked to end.
    fn take_inputs(&mut self, t: f64, inputs: &[f64]) -> Result<Option<f64>, ComponentError> {
        let discrete_changed = self.changed_discrete_inputs(inputs) || !self.tuned.is_empty();
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        let (Some(instance), Some(state)) = (self.instance.as_mut(), self.state.as_mut()) else {
            return Err(not_instantiated());
        };
        set_inputs(
            instance,
            &fmu,
            &map,
            inputs,
            &mut self.scratch,
            Self::is_continuous,
        )?;
        state.t = t;
        if discrete_changed {
            instance.set_time(t).map_err(fmu_error)?;
            instance.enter_event_mode().map_err(fmu_error)?;
            set_inputs(instance, &fmu, &map, inputs, &mut self.scratch, |v| {
                !Self::is_continuous(v)
            })?;
            let tuned = std::mem::take(&mut self.tuned);
            for (name, x) in &tuned {
                set_tunable(instance, &fmu, &map, name, *x, &mut self.scratch)?;
            }
            if !tuned.is_empty() {
                // The derivatives changed: no step of the integrator's memory is valid.
                state.integrator.restart();
            }
            if Self::event_iteration(instance, state)? {
                return Ok(Some(t));
            }
            self.remember_discrete_inputs(inputs);
        } else {
            Self::evaluate(instance, state)?;
        }
        Ok(None)
    }

    fn end(at: f64) -> Stepped {
        Stepped::EndRequested {
            at,
            reason: format!("the FMU asked to end the simulation at t = {at} s"),
        }
    }
}

impl Component for ModelExchangeComponent {
    fn set_parameters(&mut self, parameters: &Parameters) -> Result<(), ComponentError> {
        let name = self.name.clone();
        let mut instance = self
            .fmu
            .instantiate_model_exchange(&self.name, move |message| eprintln!("{name}: {message}"))
            .map_err(fmu_error)?;
        set_parameters(&mut instance, &self.fmu, &self.map, parameters)?;
        self.instance = Some(instance);
        Ok(())
    }

    fn initialize(
        &mut self,
        t0: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        set_inputs(instance, &fmu, &map, inputs, &mut self.scratch, |_| true)?;
        let experiment = fmi::Experiment {
            start_time: t0,
            stop_time: None,
            tolerance: match self.method {
                Method::Dopri5 { rtol, .. } => Some(rtol),
                _ => fmu.description().default_experiment.tolerance,
            },
        };
        instance
            .enter_initialization_mode(&experiment)
            .map_err(fmu_error)?;
        instance.exit_initialization_mode().map_err(fmu_error)?;
        let (states, indicators) = instance.model_exchange_sizes().map_err(fmu_error)?;
        let mut state = Continuous {
            t: t0,
            x: vec![0.0; states],
            f: vec![0.0; states],
            z: vec![0.0; indicators],
            next_event: None,
            integrator: Integrator::new(self.method, states),
        };
        // Exit initialisation leaves the FMU in Event Mode: the initial event iteration.
        if Self::event_iteration(instance, &mut state)? {
            self.end_at_start = Some(t0);
        }
        self.state = Some(state);
        self.remember_discrete_inputs(inputs);
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        get_outputs(instance, &fmu, &map, outputs, &mut self.scratch)
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError> {
        let ended = match self.end_at_start.take() {
            Some(at) => Some(at),
            None => match self.take_inputs(t, inputs)? {
                Some(at) => Some(at),
                None if h > 0.0 => self.integrate(t, h)?,
                None => None,
            },
        };
        let (fmu, map) = (self.fmu.clone(), self.map.clone());
        let instance = self.instance.as_mut().ok_or_else(not_instantiated)?;
        get_outputs(instance, &fmu, &map, outputs, &mut self.scratch)?;
        Ok(ended.map_or(Stepped::Done, Self::end))
    }

    /// Kept for the next step's start, set there in Event Mode (an event: the
    /// integrator restarts from it).
    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        if self.state.is_none() {
            return Err(ComponentError::new(format!(
                "parameter '{name}' set during the run before initialize"
            )));
        }
        let known = self
            .map
            .description
            .variable(name)
            .is_some_and(|v| v.is_tunable());
        if !known {
            return Err(ComponentError::new(format!(
                "'{name}' is not a tunable parameter of the FMU"
            )));
        }
        self.tuned.retain(|(n, _)| n != name);
        self.tuned.push((name.to_string(), value));
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        let result = match &mut self.instance {
            Some(instance) => instance.terminate().map_err(fmu_error),
            None => Ok(()),
        };
        self.instance = None;
        self.state = None;
        result
    }
}
