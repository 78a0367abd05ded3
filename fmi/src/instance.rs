//! A safe instance of an FMU, FMI 2 or FMI 3 alike, Co-Simulation or Model Exchange (whose
//! own calls are in `model_exchange`).
//!
//! The instance keeps the standard's state machine itself, so that a call the standard
//! forbids is refused here with an error that says why, instead of being passed to the FMU
//! (which may answer with Error and so end the instance). Every FMI status is checked:
//! OK and Warning succeed (a Warning is also reported to the logger), Discard, Error and
//! Fatal fail naming the C function, the status and the time.

use std::ffi::{c_int, c_void, CString};
use std::mem::ManuallyDrop;
use std::os::unix::ffi::OsStringExt;
use std::ptr;
use std::sync::Arc;

use crate::archive::Fmu;
use crate::binary::{Api, InstanceSlot};
use crate::description::{DefaultExperiment, FmiVersion, ModelDescription};
use crate::error::{FmuError, Status};
use crate::fmi2;
use crate::logger::{log_fmi3, simbench_fmi2_logger, Fmi2Environment, LogContext, LogMessage};
use crate::state::InstanceState;

mod model_exchange;
mod values;

pub use model_exchange::{DiscreteStatesUpdate, IntegratorStep};

extern "C" {
    // The C library's, given to FMI 2 FMUs as allocateMemory / freeMemory.
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// Which of the FMU's interfaces an instance runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// The FMU steps itself (`doStep`).
    CoSimulation,
    /// The importer integrates the FMU's equations and handles its events.
    ModelExchange,
}

impl std::fmt::Display for Interface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        })
    }
}

/// The experiment an instance is initialised for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    /// The FMU may refuse to step beyond it; `None` for an open end.
    pub stop_time: Option<f64>,
    /// Relative tolerance for FMUs with an internal variable-step solver.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// The FMU's default experiment; start time 0 if it gives none.
    pub fn from_default(default: &DefaultExperiment) -> Experiment {
        Experiment {
            start_time: default.start_time.unwrap_or(0.0),
            stop_time: default.stop_time,
            tolerance: default.tolerance,
        }
    }
}

/// What `doStep` reported besides its status. FMI 2 reports none of it: the flags are
/// false and the last successful time is `t + h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// FMI 3: an event happened in the step; without event mode it is only informative.
    pub event_handling_needed: bool,
    /// FMI 3: the FMU asks to end the simulation; only `terminate` is allowed next.
    pub terminate_simulation: bool,
    /// FMI 3: the FMU stopped before `t + h` (never requested by this crate).
    pub early_return: bool,
    /// The time the FMU reached.
    pub last_successful_time: f64,
}

impl Fmu {
    /// Instantiates the FMU for Co-Simulation; see [`Instance::new`].
    pub fn instantiate(
        &self,
        instance_name: &str,
        logger: impl FnMut(&LogMessage<'_>) + Send + 'static,
    ) -> Result<Instance, FmuError> {
        Instance::new(self, instance_name, logger)
    }

    /// Instantiates the FMU for Model Exchange; see [`Instance::with_interface`].
    pub fn instantiate_model_exchange(
        &self,
        instance_name: &str,
        logger: impl FnMut(&LogMessage<'_>) + Send + 'static,
    ) -> Result<Instance, FmuError> {
        Instance::with_interface(self, instance_name, Interface::ModelExchange, logger)
    }
}

/// What the FMU holds pointers to: it must outlive `freeInstance`.
struct Callbacks {
    log: Box<LogContext>,
    /// FMI 2's environment and callback struct, only kept alive for the FMU.
    _fmi2: Option<(Box<Fmi2Environment>, Box<fmi2::CallbackFunctions>)>,
}

/// A Co-Simulation or Model Exchange instance. Freed (`freeInstance`) exactly once when
/// dropped, in any state but Fatal.
pub struct Instance {
    /// The `fmi2Component` / `fmi3Instance`; which one the binary's API says.
    handle: *mut c_void,
    interface: Interface,
    state: InstanceState,
    /// The current communication point, for messages and errors.
    time: f64,
    /// FMI 3 `doStep`, or a Model Exchange event update or integrator step, set
    /// `terminateSimulation`.
    terminate_requested: bool,
    /// Not dropped after Fatal, when the FMU may still use them.
    callbacks: ManuallyDrop<Callbacks>,
    slot: InstanceSlot,
    fmu: Fmu,
}

// SAFETY: FMI allows an instance's functions to be called from any thread as long as no
// two calls run at once, which `&mut self` on every call guarantees. The callbacks'
// context is `Sync` (behind mutexes). `Instance` is not `Sync`.
unsafe impl Send for Instance {}

impl Instance {
    /// Instantiates the FMU for Co-Simulation (`fmi2Instantiate` with `fmi2CoSimulation`,
    /// or `fmi3InstantiateCoSimulation` without event mode or early return), with logging
    /// on; every message goes to `logger`.
    pub fn new(
        fmu: &Fmu,
        instance_name: &str,
        logger: impl FnMut(&LogMessage<'_>) + Send + 'static,
    ) -> Result<Instance, FmuError> {
        Instance::with_interface(fmu, instance_name, Interface::CoSimulation, logger)
    }

    /// Instantiates the FMU for `interface`: Co-Simulation as [`Instance::new`] does,
    /// Model Exchange with `fmi2Instantiate(fmi2ModelExchange, …)` or
    /// `fmi3InstantiateModelExchange`; refused if the FMU lacks the interface.
    pub fn with_interface(
        fmu: &Fmu,
        instance_name: &str,
        interface: Interface,
        logger: impl FnMut(&LogMessage<'_>) + Send + 'static,
    ) -> Result<Instance, FmuError> {
        let description = fmu.description();
        let function = match (description.fmi_version, interface) {
            (FmiVersion::Fmi2, _) => "fmi2Instantiate",
            (FmiVersion::Fmi3, Interface::CoSimulation) => "fmi3InstantiateCoSimulation",
            (FmiVersion::Fmi3, Interface::ModelExchange) => "fmi3InstantiateModelExchange",
        };
        let file = || fmu.archive().join("modelDescription.xml");
        let only_once_per_process = match interface {
            Interface::CoSimulation => match &description.co_simulation {
                Some(cs) => cs.can_be_instantiated_only_once_per_process,
                None => {
                    return Err(FmuError::NotCoSimulation {
                        file: file(),
                        interfaces: description.interfaces(),
                    })
                }
            },
            Interface::ModelExchange => match &description.model_exchange {
                Some(me) if me.model_identifier != description.model_identifier() => {
                    return Err(FmuError::InvalidArgument {
                        operation: function,
                        message: format!(
                            "the Model Exchange interface names the binary '{}', the \
                             Co-Simulation interface '{}'; only FMUs with one binary are supported",
                            me.model_identifier,
                            description.model_identifier()
                        ),
                    })
                }
                Some(me) => me.can_be_instantiated_only_once_per_process,
                None => {
                    return Err(FmuError::NotModelExchange {
                        file: file(),
                        interfaces: description.interfaces(),
                    })
                }
            },
        };
        let binary = fmu.binary()?;
        if binary.is_fatal() {
            return Err(FmuError::InvalidState {
                operation: function,
                state: InstanceState::Fatal,
                reason: "an instance of this FMU returned Fatal".to_string(),
            });
        }
        let slot = InstanceSlot::take(&binary, only_once_per_process, &description.model_name)?;
        if instance_name.trim().is_empty() {
            return Err(FmuError::InvalidArgument {
                operation: function,
                message: "the instance name must not be empty".to_string(),
            });
        }
        let name = c_string(function, "the instance name", instance_name)?;
        let token = c_string(
            function,
            "the instantiation token",
            &description.instantiation_token,
        )?;
        let log = Box::new(LogContext::new(instance_name.to_string(), Box::new(logger)));
        let mark = log.mark();
        let failed = |log: &LogContext| FmuError::Instantiation {
            function,
            instance: instance_name.to_string(),
            message: log.failure_since(mark),
        };
        let missing = || FmuError::MissingFunction {
            library: binary.path.clone(),
            function,
        };

        let (handle, callbacks) = match &slot.binary().api {
            Api::Fmi2(api) => {
                let location = c_string(
                    function,
                    "the resource location",
                    &file_uri(&fmu.resources_directory()),
                )?;
                // SAFETY: the context is boxed and lives in `Callbacks` until after
                // `fmi2FreeInstance` (or forever, after Fatal).
                let environment = Box::new(unsafe { Fmi2Environment::new(&*log) });
                let functions = Box::new(fmi2::CallbackFunctions {
                    logger: Some(simbench_fmi2_logger),
                    allocate_memory: Some(calloc),
                    free_memory: Some(free),
                    step_finished: None,
                    component_environment: ptr::from_ref(&*environment).cast_mut().cast(),
                });
                // SAFETY: the strings are NUL-terminated and outlive the call; the
                // callback struct and what it points to outlive the instance.
                let component = unsafe {
                    (api.instantiate)(
                        name.as_ptr(),
                        match interface {
                            Interface::CoSimulation => fmi2::CO_SIMULATION,
                            Interface::ModelExchange => fmi2::MODEL_EXCHANGE,
                        },
                        token.as_ptr(),
                        location.as_ptr(),
                        &*functions,
                        fmi2::FALSE,
                        fmi2::TRUE,
                    )
                };
                if component.is_null() {
                    return Err(failed(&log));
                }
                (
                    component,
                    Callbacks {
                        log,
                        _fmi2: Some((environment, functions)),
                    },
                )
            }
            Api::Fmi3(api) => {
                // The native path with a trailing separator, its bytes as they are.
                let mut resource_path = fmu.resources_directory().into_os_string().into_vec();
                resource_path.push(b'/');
                let resource_path =
                    CString::new(resource_path).map_err(|_| FmuError::InvalidArgument {
                        operation: function,
                        message: "the resource path contains a NUL character".to_string(),
                    })?;
                let environment: *const LogContext = &*log;
                let instance = match interface {
                    Interface::CoSimulation => {
                        let instantiate = api.instantiate_co_simulation.ok_or_else(missing)?;
                        // SAFETY: the strings are NUL-terminated and outlive the call; the
                        // environment is the boxed context, alive until after
                        // `fmi3FreeInstance`.
                        unsafe {
                            instantiate(
                                name.as_ptr(),
                                token.as_ptr(),
                                resource_path.as_ptr(),
                                false, // visible
                                true,  // loggingOn
                                false, // eventModeUsed
                                false, // earlyReturnAllowed
                                ptr::null(),
                                0,
                                environment.cast_mut().cast(),
                                Some(log_fmi3),
                                None,
                            )
                        }
                    }
                    Interface::ModelExchange => {
                        let api = api.model_exchange.as_ref().ok_or_else(missing)?;
                        // SAFETY: as above.
                        unsafe {
                            (api.instantiate)(
                                name.as_ptr(),
                                token.as_ptr(),
                                resource_path.as_ptr(),
                                false, // visible
                                true,  // loggingOn
                                environment.cast_mut().cast(),
                                Some(log_fmi3),
                            )
                        }
                    }
                };
                if instance.is_null() {
                    return Err(failed(&log));
                }
                (instance, Callbacks { log, _fmi2: None })
            }
        };
        Ok(Instance {
            handle,
            interface,
            state: InstanceState::Instantiated,
            time: description.default_experiment.start_time.unwrap_or(0.0),
            terminate_requested: false,
            callbacks: ManuallyDrop::new(callbacks),
            slot,
            fmu: fmu.clone(),
        })
    }

    pub fn state(&self) -> InstanceState {
        self.state
    }

    /// The interface it was instantiated for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// The current communication point: the start time, then `t + h` after each step.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn name(&self) -> &str {
        self.callbacks.log.instance_name()
    }

    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    pub fn description(&self) -> &ModelDescription {
        self.fmu.description()
    }

    /// Sets up the experiment and enters initialisation mode: FMI 2 `fmi2SetupExperiment`
    /// then `fmi2EnterInitializationMode`; FMI 3 `fmi3EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self, experiment: &Experiment) -> Result<(), FmuError> {
        let names = ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        let operation = self.pick(names);
        self.expect_state(operation, &[InstanceState::Instantiated])?;
        check_experiment(operation, experiment)?;
        let start = experiment.start_time;
        let (stop_defined, stop) = (
            experiment.stop_time.is_some(),
            experiment.stop_time.unwrap_or(0.0),
        );
        let (tolerance_defined, tolerance) = (
            experiment.tolerance.is_some(),
            experiment.tolerance.unwrap_or(0.0),
        );
        self.time = start;
        let binary = Arc::clone(self.slot.binary());
        match &binary.api {
            Api::Fmi2(api) => {
                let mark = self.callbacks.log.mark();
                // SAFETY: a live component in state Instantiated.
                let status = unsafe {
                    (api.setup_experiment)(
                        self.handle,
                        fmi2_boolean(tolerance_defined),
                        tolerance,
                        start,
                        fmi2_boolean(stop_defined),
                        stop,
                    )
                };
                self.check("fmi2SetupExperiment", status, mark)?;
                let mark = self.callbacks.log.mark();
                // SAFETY: a live component in state Instantiated.
                let status = unsafe { (api.enter_initialization_mode)(self.handle) };
                self.check(operation, status, mark)?;
            }
            Api::Fmi3(api) => {
                let mark = self.callbacks.log.mark();
                // SAFETY: a live instance in state Instantiated.
                let status = unsafe {
                    (api.enter_initialization_mode)(
                        self.handle,
                        tolerance_defined,
                        tolerance,
                        start,
                        stop_defined,
                        stop,
                    )
                };
                self.check(operation, status, mark)?;
            }
        }
        self.state = InstanceState::InitializationMode;
        Ok(())
    }

    /// Leaves initialisation mode: for Step Mode (Co-Simulation) or Event Mode (Model
    /// Exchange, where the initial event iteration follows).
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        let operation = self.pick(("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"));
        self.expect_state(operation, &[InstanceState::InitializationMode])?;
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            // SAFETY: a live component / instance in initialisation mode.
            Api::Fmi2(api) => unsafe { (api.exit_initialization_mode)(self.handle) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe { (api.exit_initialization_mode)(self.handle) },
        };
        self.check(operation, status, mark)?;
        self.state = match self.interface {
            Interface::CoSimulation => InstanceState::StepMode,
            Interface::ModelExchange => InstanceState::EventMode,
        };
        Ok(())
    }

    /// Advances from communication point `t` by `h` (`fmi2DoStep(t, h, fmi2True)` /
    /// `fmi3DoStep(t, h, true, …)`). Set the inputs at `t` before; read outputs after.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, FmuError> {
        let operation = self.pick(("fmi2DoStep", "fmi3DoStep"));
        self.expect_state(operation, &[InstanceState::StepMode])?;
        if self.terminate_requested {
            return Err(FmuError::InvalidState {
                operation,
                state: self.state,
                reason: "the FMU asked to terminate the simulation".to_string(),
            });
        }
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return Err(FmuError::InvalidArgument {
                operation,
                message: format!("need a finite t and h > 0, got t = {t}, h = {h}"),
            });
        }
        self.time = t;
        let mark = self.callbacks.log.mark();
        let mut outcome = StepOutcome {
            event_handling_needed: false,
            terminate_simulation: false,
            early_return: false,
            last_successful_time: t + h,
        };
        let binary = Arc::clone(self.slot.binary());
        let status = match &binary.api {
            Api::Fmi2(api) => {
                let do_step = api.do_step.ok_or_else(|| self.missing(operation))?;
                // SAFETY: a live component in step mode.
                unsafe { do_step(self.handle, t, h, fmi2::TRUE) }
            }
            Api::Fmi3(api) => {
                let do_step = api.do_step.ok_or_else(|| self.missing(operation))?;
                // SAFETY: a live instance in step mode; the out-arguments point to locals.
                unsafe {
                    do_step(
                        self.handle,
                        t,
                        h,
                        true,
                        &mut outcome.event_handling_needed,
                        &mut outcome.terminate_simulation,
                        &mut outcome.early_return,
                        &mut outcome.last_successful_time,
                    )
                }
            }
        };
        let result = self.check(operation, status, mark);
        if let Err(error) = result {
            if self.state == InstanceState::StepMode {
                // Discard: the step is lost, the instance can still be read.
                self.state = InstanceState::StepDiscarded;
                // FMI 2 says "end the simulation" so: a Discard with fmi2Terminated.
                if let Some(reached) = self.fmi2_terminated() {
                    self.time = reached;
                    self.terminate_requested = true;
                    return Ok(StepOutcome {
                        terminate_simulation: true,
                        early_return: reached < t + h,
                        last_successful_time: reached,
                        ..outcome
                    });
                }
            }
            return Err(error);
        }
        if !outcome.early_return {
            outcome.last_successful_time = t + h;
        }
        self.time = outcome.last_successful_time;
        self.terminate_requested = outcome.terminate_simulation;
        Ok(outcome)
    }

    /// After a `Discard` of `fmi2DoStep`: the time the FMU reached, if it says it has
    /// terminated the simulation (`fmi2Terminated`), from `fmi2LastSuccessfulTime`.
    fn fmi2_terminated(&self) -> Option<f64> {
        let Api::Fmi2(api) = &self.slot.binary().api else {
            return None;
        };
        let mut terminated = fmi2::FALSE;
        // SAFETY: a live component whose doStep returned Discard; the out-argument points
        // to a local.
        let status =
            unsafe { (api.get_boolean_status?)(self.handle, fmi2::TERMINATED, &mut terminated) };
        if Status::from_fmi2(status) != Status::Ok || terminated.0 == 0 {
            return None;
        }
        let mut reached = self.time;
        if let Some(get_real_status) = api.get_real_status {
            let mut time = f64::NAN;
            // SAFETY: as above.
            let status =
                unsafe { get_real_status(self.handle, fmi2::LAST_SUCCESSFUL_TIME, &mut time) };
            if Status::from_fmi2(status) == Status::Ok && time.is_finite() {
                reached = time;
            }
        }
        Some(reached)
    }

    /// Ends the simulation (`fmi2Terminate` / `fmi3Terminate`); values may still be read.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        let operation = self.pick(("fmi2Terminate", "fmi3Terminate"));
        self.expect_state(
            operation,
            &[
                InstanceState::StepMode,
                InstanceState::StepDiscarded,
                InstanceState::EventMode,
                InstanceState::ContinuousTimeMode,
            ],
        )?;
        let mark = self.callbacks.log.mark();
        let status = match &self.slot.binary().api {
            // SAFETY: a live component / instance in step mode.
            Api::Fmi2(api) => unsafe { (api.terminate)(self.handle) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe { (api.terminate)(self.handle) },
        };
        self.check(operation, status, mark)?;
        self.state = InstanceState::Terminated;
        Ok(())
    }

    /// The FMI 2 or FMI 3 name of an operation.
    fn pick(&self, names: (&'static str, &'static str)) -> &'static str {
        match self.slot.binary().api {
            Api::Fmi2(_) => names.0,
            Api::Fmi3(_) => names.1,
        }
    }

    /// Refuses a call in a state that does not allow it, and every call after Fatal.
    fn expect_state(
        &mut self,
        operation: &'static str,
        allowed: &[InstanceState],
    ) -> Result<(), FmuError> {
        if self.slot.binary().is_fatal() {
            self.state = InstanceState::Fatal;
        }
        if allowed.contains(&self.state) {
            return Ok(());
        }
        let reason = match self.state {
            InstanceState::Fatal => {
                "a call returned Fatal; no FMI function may be called".to_string()
            }
            InstanceState::Error => {
                "a call returned Error; the instance can only be freed".to_string()
            }
            _ => format!(
                "allowed in {}",
                allowed
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        Err(FmuError::InvalidState {
            operation,
            state: self.state,
            reason,
        })
    }

    /// Turns a returned status into success or an error, updating the state.
    fn check(
        &mut self,
        function: &'static str,
        code: c_int,
        mark: u64,
    ) -> Result<Status, FmuError> {
        let status = match self.slot.binary().api {
            Api::Fmi2(_) => Status::from_fmi2(code),
            Api::Fmi3(_) => Status::from_fmi3(code),
        };
        match status {
            Status::Ok => return Ok(status),
            Status::Warning => {
                let note = format!("{function} returned Warning at t = {}", self.time);
                self.callbacks.log.note(Status::Warning, &note);
                return Ok(status);
            }
            Status::Discard => {}
            Status::Fatal => {
                self.state = InstanceState::Fatal;
                self.slot.binary().mark_fatal();
            }
            Status::Error | Status::Pending | Status::Unknown(_) => {
                self.state = InstanceState::Error;
            }
        }
        Err(FmuError::Call {
            function,
            status,
            time: self.time,
            message: self.callbacks.log.failure_since(mark),
        })
    }

    fn missing(&self, function: &'static str) -> FmuError {
        FmuError::MissingFunction {
            library: self.slot.binary().path.clone(),
            function,
        }
    }

    fn fmi3_only(&self, operation: &'static str) -> FmuError {
        FmuError::InvalidArgument {
            operation,
            message: "binary values exist in FMI 3 only".to_string(),
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.state == InstanceState::Fatal || self.slot.binary().is_fatal() {
            // The standard forbids every call after Fatal, `freeInstance` too; the FMU may
            // still hold pointers to the callbacks, so they are leaked with it.
            return;
        }
        match &self.slot.binary().api {
            // SAFETY: the component is live and freed only here, once; the FMU is done
            // with the callbacks after it returns.
            Api::Fmi2(api) => unsafe { (api.free_instance)(self.handle) },
            // SAFETY: as above.
            Api::Fmi3(api) => unsafe { (api.free_instance)(self.handle) },
        }
        // SAFETY: dropped once, here, after `freeInstance`; never used again.
        unsafe { ManuallyDrop::drop(&mut self.callbacks) };
    }
}

fn fmi2_boolean(value: bool) -> fmi2::Boolean {
    if value {
        fmi2::TRUE
    } else {
        fmi2::FALSE
    }
}

fn check_experiment(operation: &'static str, experiment: &Experiment) -> Result<(), FmuError> {
    let invalid = |message: String| Err(FmuError::InvalidArgument { operation, message });
    if !experiment.start_time.is_finite() {
        return invalid(format!(
            "the start time {} is not finite",
            experiment.start_time
        ));
    }
    if let Some(stop) = experiment.stop_time {
        if stop.is_nan() || stop < experiment.start_time {
            return invalid(format!(
                "the stop time {stop} is before the start time {}",
                experiment.start_time
            ));
        }
    }
    if let Some(tolerance) = experiment.tolerance {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return invalid(format!("the tolerance {tolerance} is not positive"));
        }
    }
    Ok(())
}

fn c_string(operation: &'static str, what: &str, text: &str) -> Result<CString, FmuError> {
    CString::new(text).map_err(|_| FmuError::InvalidArgument {
        operation,
        message: format!("{what} contains a NUL character"),
    })
}

/// An absolute path as a `file://` URI (RFC 3986: bytes outside the unreserved set and
/// `/` percent-encoded), as FMI 2 wants the resource location.
fn file_uri(path: &std::path::Path) -> String {
    use std::os::unix::ffi::OsStrExt;
    let mut uri = String::from("file://");
    for &byte in path.as_os_str().as_bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~/".contains(&byte) {
            uri.push(char::from(byte));
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::file_uri;
    use std::path::Path;

    #[test]
    fn resource_locations_are_percent_encoded_uris() {
        assert_eq!(
            file_uri(Path::new("/tmp/fmu-Ab1/resources")),
            "file:///tmp/fmu-Ab1/resources"
        );
        assert_eq!(
            file_uri(Path::new("/tmp/my fmu/ü")),
            "file:///tmp/my%20fmu/%C3%BC"
        );
    }
}
