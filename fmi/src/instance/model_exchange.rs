//! The calls of a Model Exchange instance: the modes (Event Mode, Continuous-Time Mode),
//! the event update, time and continuous states in, derivatives and event indicators out.
//!
//! The importer integrates: it sets the time and the states, reads the derivatives, and
//! watches the event indicators; at an event it enters Event Mode and updates the
//! discrete states until the FMU needs no more. Each call checks the state first (a call
//! the standard forbids is refused here, not passed to the FMU), then its status.

use std::ffi::{c_int, c_void};
use std::sync::Arc;

use super::{Instance, Interface};
use crate::binary::Api;
use crate::description::FmiVersion;
use crate::error::{FmuError, Status};
use crate::state::InstanceState;
use crate::{fmi2, fmi3};

/// What an event update (`fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`) reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteStatesUpdate {
    /// Another update is needed at this instant (the event iteration goes on).
    pub discrete_states_need_update: bool,
    /// The FMU asks to end the simulation; only `terminate` is allowed next.
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    /// The continuous states jumped: the integrator must read them again.
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if the FMU has one.
    pub next_event_time: Option<f64>,
}

/// What `completedIntegratorStep` reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IntegratorStep {
    /// A step event: the FMU asks for Event Mode now.
    pub enter_event_mode: bool,
    /// The FMU asks to end the simulation.
    pub terminate_simulation: bool,
}

/// The Model Exchange functions of the binary, by version.
#[derive(Clone, Copy)]
enum MeApi<'a> {
    Fmi2(&'a fmi2::ModelExchangeApi),
    Fmi3(&'a fmi3::ModelExchangeApi),
}

const EVENT: &[InstanceState] = &[InstanceState::EventMode];
const CONTINUOUS: &[InstanceState] = &[InstanceState::ContinuousTimeMode];
/// Where states, derivatives and event indicators may be read.
const EVALUATED: &[InstanceState] = &[
    InstanceState::InitializationMode,
    InstanceState::EventMode,
    InstanceState::ContinuousTimeMode,
    InstanceState::Terminated,
    InstanceState::Error,
];

impl Instance {
    /// From Continuous-Time Mode to Event Mode (`fmi2EnterEventMode` /
    /// `fmi3EnterEventMode`), at the time last set: a time, state or step event, or an
    /// input that changed a discrete value.
    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        self.me_call(
            ("fmi2EnterEventMode", "fmi3EnterEventMode"),
            CONTINUOUS,
            |api, c| match api {
                // SAFETY: a live component in Continuous-Time Mode.
                MeApi::Fmi2(api) => unsafe { (api.enter_event_mode)(c) },
                // SAFETY: a live instance in Continuous-Time Mode.
                MeApi::Fmi3(api) => unsafe { (api.enter_event_mode)(c) },
            },
        )?;
        self.state = InstanceState::EventMode;
        Ok(())
    }

    /// One event update in Event Mode (`fmi2NewDiscreteStates` /
    /// `fmi3UpdateDiscreteStates`); repeat while `discrete_states_need_update`.
    pub fn update_discrete_states(&mut self) -> Result<DiscreteStatesUpdate, FmuError> {
        if self.terminate_requested {
            return Err(self.terminated("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"));
        }
        let mut info = fmi2::EventInfo::default();
        let mut flags = [false; 5];
        let mut next_event_time = 0.0f64;
        let names = ("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates");
        self.me_call(names, EVENT, |api, c| match api {
            // SAFETY: a live component in Event Mode; the struct is a local of the
            // header's layout.
            MeApi::Fmi2(api) => unsafe { (api.new_discrete_states)(c, &mut info) },
            // SAFETY: a live instance in Event Mode; the out-arguments point to locals.
            MeApi::Fmi3(api) => unsafe {
                let [need, terminate, nominals, values, defined] = &mut flags;
                (api.update_discrete_states)(
                    c,
                    need,
                    terminate,
                    nominals,
                    values,
                    defined,
                    &mut next_event_time,
                )
            },
        })?;
        let update = match self.description().fmi_version {
            FmiVersion::Fmi2 => DiscreteStatesUpdate {
                discrete_states_need_update: info.new_discrete_states_needed.0 != 0,
                terminate_simulation: info.terminate_simulation.0 != 0,
                nominals_of_continuous_states_changed: info.nominals_of_continuous_states_changed.0
                    != 0,
                values_of_continuous_states_changed: info.values_of_continuous_states_changed.0
                    != 0,
                next_event_time: (info.next_event_time_defined.0 != 0)
                    .then_some(info.next_event_time),
            },
            FmiVersion::Fmi3 => {
                let [need, terminate, nominals, values, defined] = flags;
                DiscreteStatesUpdate {
                    discrete_states_need_update: need,
                    terminate_simulation: terminate,
                    nominals_of_continuous_states_changed: nominals,
                    values_of_continuous_states_changed: values,
                    next_event_time: defined.then_some(next_event_time),
                }
            }
        };
        self.terminate_requested = update.terminate_simulation;
        Ok(update)
    }

    /// From Event Mode to Continuous-Time Mode, once the event iteration is done.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        let names = ("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode");
        if self.terminate_requested {
            return Err(self.terminated(names.0, names.1));
        }
        self.me_call(names, EVENT, |api, c| match api {
            // SAFETY: a live component in Event Mode.
            MeApi::Fmi2(api) => unsafe { (api.enter_continuous_time_mode)(c) },
            // SAFETY: a live instance in Event Mode.
            MeApi::Fmi3(api) => unsafe { (api.enter_continuous_time_mode)(c) },
        })?;
        self.state = InstanceState::ContinuousTimeMode;
        Ok(())
    }

    /// After an accepted integrator step (`completedIntegratorStep`, no state set back
    /// before the current point): whether a step event or the end was asked for.
    pub fn completed_integrator_step(&mut self) -> Result<IntegratorStep, FmuError> {
        let names = ("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep");
        let (mut enter2, mut terminate2) = (fmi2::FALSE, fmi2::FALSE);
        let (mut enter3, mut terminate3) = (false, false);
        self.me_call(names, CONTINUOUS, |api, c| match api {
            // SAFETY: a live component in Continuous-Time Mode; the out-arguments point
            // to locals.
            MeApi::Fmi2(api) => unsafe {
                (api.completed_integrator_step)(c, fmi2::TRUE, &mut enter2, &mut terminate2)
            },
            // SAFETY: as above, for an instance.
            MeApi::Fmi3(api) => unsafe {
                (api.completed_integrator_step)(c, true, &mut enter3, &mut terminate3)
            },
        })?;
        let step = match self.description().fmi_version {
            FmiVersion::Fmi2 => IntegratorStep {
                enter_event_mode: enter2.0 != 0,
                terminate_simulation: terminate2.0 != 0,
            },
            FmiVersion::Fmi3 => IntegratorStep {
                enter_event_mode: enter3,
                terminate_simulation: terminate3,
            },
        };
        self.terminate_requested = step.terminate_simulation;
        Ok(step)
    }

    /// Sets the independent variable in Continuous-Time Mode (`fmi2SetTime` /
    /// `fmi3SetTime`); it is also the time errors name from then on.
    pub fn set_time(&mut self, time: f64) -> Result<(), FmuError> {
        let names = ("fmi2SetTime", "fmi3SetTime");
        if !time.is_finite() {
            return Err(FmuError::InvalidArgument {
                operation: self.pick(names),
                message: format!("the time {time} is not finite"),
            });
        }
        self.time = time;
        self.me_call(names, CONTINUOUS, |api, c| match api {
            // SAFETY: a live component in Continuous-Time Mode.
            MeApi::Fmi2(api) => unsafe { (api.set_time)(c, time) },
            // SAFETY: a live instance in Continuous-Time Mode.
            MeApi::Fmi3(api) => unsafe { (api.set_time)(c, time) },
        })?;
        Ok(())
    }

    /// Sets the continuous states in Continuous-Time Mode (all of them, in the FMU's
    /// order).
    pub fn set_continuous_states(&mut self, states: &[f64]) -> Result<(), FmuError> {
        let names = ("fmi2SetContinuousStates", "fmi3SetContinuousStates");
        let (pointer, count) = (states.as_ptr(), states.len());
        self.me_call(names, CONTINUOUS, |api, c| match api {
            // SAFETY: a live component in Continuous-Time Mode; `pointer` is valid for
            // `count` values during the call.
            MeApi::Fmi2(api) => unsafe { (api.set_continuous_states)(c, pointer, count) },
            // SAFETY: as above, for an instance.
            MeApi::Fmi3(api) => unsafe { (api.set_continuous_states)(c, pointer, count) },
        })?;
        Ok(())
    }

    /// The continuous states (all of them, in the FMU's order).
    pub fn get_continuous_states(&mut self, states: &mut [f64]) -> Result<(), FmuError> {
        let names = ("fmi2GetContinuousStates", "fmi3GetContinuousStates");
        self.me_read(names, states, |api| match api {
            MeApi::Fmi2(api) => api.get_continuous_states,
            MeApi::Fmi3(api) => api.get_continuous_states,
        })
    }

    /// The derivatives of the continuous states at the time and states set.
    pub fn get_derivatives(&mut self, derivatives: &mut [f64]) -> Result<(), FmuError> {
        let names = ("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives");
        self.me_read(names, derivatives, |api| match api {
            MeApi::Fmi2(api) => api.get_derivatives,
            MeApi::Fmi3(api) => api.get_continuous_state_derivatives,
        })
    }

    /// The event indicators at the time and states set: a state event is a change of
    /// an indicator's domain (z > 0 or z ≤ 0).
    pub fn get_event_indicators(&mut self, indicators: &mut [f64]) -> Result<(), FmuError> {
        let names = ("fmi2GetEventIndicators", "fmi3GetEventIndicators");
        self.me_read(names, indicators, |api| match api {
            MeApi::Fmi2(api) => api.get_event_indicators,
            MeApi::Fmi3(api) => api.get_event_indicators,
        })
    }

    /// The nominal values of the continuous states (their scale, for error control).
    pub fn get_nominals_of_continuous_states(
        &mut self,
        nominals: &mut [f64],
    ) -> Result<(), FmuError> {
        let names = (
            "fmi2GetNominalsOfContinuousStates",
            "fmi3GetNominalsOfContinuousStates",
        );
        self.me_read(names, nominals, |api| match api {
            MeApi::Fmi2(api) => api.get_nominals_of_continuous_states,
            MeApi::Fmi3(api) => api.get_nominals_of_continuous_states,
        })
    }

    /// The number of continuous states and of event indicators: FMI 3 asks the
    /// instance, FMI 2 has them from the model description.
    pub fn model_exchange_sizes(&mut self) -> Result<(usize, usize), FmuError> {
        let Some(me) = &self.description().model_exchange else {
            return Err(self.not_model_exchange("model_exchange_sizes"));
        };
        let declared = (
            me.number_of_continuous_states,
            me.number_of_event_indicators,
        );
        if self.description().fmi_version == FmiVersion::Fmi2 {
            return Ok(declared);
        }
        let allowed = &[
            InstanceState::Instantiated,
            InstanceState::InitializationMode,
            InstanceState::EventMode,
            InstanceState::ContinuousTimeMode,
        ];
        let mut sizes = [0usize; 2];
        for (size, name) in sizes.iter_mut().zip([
            "fmi3GetNumberOfContinuousStates",
            "fmi3GetNumberOfEventIndicators",
        ]) {
            self.me_call((name, name), allowed, |api, c| match api {
                MeApi::Fmi2(_) => fmi2_status_error(),
                // SAFETY: a live instance; the out-argument points to a local.
                MeApi::Fmi3(api) => unsafe {
                    if name == "fmi3GetNumberOfContinuousStates" {
                        (api.get_number_of_continuous_states)(c, size)
                    } else {
                        (api.get_number_of_event_indicators)(c, size)
                    }
                },
            })?;
        }
        Ok((sizes[0], sizes[1]))
    }

    /// Reads one array of floats through a getter of `(instance, values, count)`.
    fn me_read(
        &mut self,
        names: (&'static str, &'static str),
        values: &mut [f64],
        getter: impl FnOnce(MeApi<'_>) -> fmi2::GetRealsFn,
    ) -> Result<(), FmuError> {
        let (pointer, count) = (values.as_mut_ptr(), values.len());
        self.me_call(names, EVALUATED, |api, c| {
            let get = getter(api);
            // SAFETY: a live component / instance in a state that allows reading (checked);
            // `pointer` is valid for `count` values during the call. FMI 2's and FMI 3's
            // getters of this shape have the same C type.
            unsafe { get(c, pointer, count) }
        })?;
        Ok(())
    }

    /// Checks the interface and the state, calls, and checks the status.
    fn me_call(
        &mut self,
        names: (&'static str, &'static str),
        allowed: &[InstanceState],
        call: impl FnOnce(MeApi<'_>, *mut c_void) -> c_int,
    ) -> Result<Status, FmuError> {
        let operation = self.pick(names);
        if self.interface != Interface::ModelExchange {
            return Err(self.not_model_exchange(operation));
        }
        self.expect_state(operation, allowed)?;
        let binary = Arc::clone(self.slot.binary());
        let api = match &binary.api {
            Api::Fmi2(api) => api.model_exchange.as_ref().map(MeApi::Fmi2),
            Api::Fmi3(api) => api.model_exchange.as_ref().map(MeApi::Fmi3),
        }
        .ok_or_else(|| self.missing(operation))?;
        let mark = self.callbacks.log.mark();
        let status = call(api, self.handle);
        self.check(operation, status, mark)
    }

    fn not_model_exchange(&self, operation: &'static str) -> FmuError {
        FmuError::InvalidState {
            operation,
            state: self.state,
            reason: format!("the instance runs {}, not Model Exchange", self.interface),
        }
    }

    fn terminated(&self, fmi2: &'static str, fmi3: &'static str) -> FmuError {
        FmuError::InvalidState {
            operation: self.pick((fmi2, fmi3)),
            state: self.state,
            reason: "the FMU asked to terminate the simulation".to_string(),
        }
    }
}

/// Never reached (FMI 2 has no such call): an Error status.
fn fmi2_status_error() -> c_int {
    3
}
