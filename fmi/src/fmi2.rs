//! The FMI 2.0 C API that Co-Simulation and Model Exchange need, declared by hand from
//! `fmi2FunctionTypes.h` and `fmi2TypesPlatform.h` (no bindgen), and the table of those
//! functions looked up in a binary.

use std::ffi::{c_char, c_int, c_uint, c_void};
use std::path::Path;

use libloading::Library;

use crate::error::FmuError;
use crate::symbols::{optional, required, Interfaces};

pub(crate) type Component = *mut c_void;
/// `fmi2Status`, an `enum` (an `int` in the C ABI).
pub(crate) type Status = c_int;
/// `fmi2Boolean` is an `int`, not a C `bool`; a type of its own so that it is never
/// mistaken for an `fmi2Integer`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[repr(transparent)]
pub(crate) struct Boolean(pub c_int);
pub(crate) type ValueReference = c_uint;

pub(crate) const TRUE: Boolean = Boolean(1);
pub(crate) const FALSE: Boolean = Boolean(0);
/// `fmi2Type::fmi2ModelExchange`.
pub(crate) const MODEL_EXCHANGE: c_int = 0;
/// `fmi2Type::fmi2CoSimulation`.
pub(crate) const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: C-variadic, so it is implemented in C (`fmi2_logger.c`).
pub(crate) type Logger = unsafe extern "C" fn(
    component_environment: *mut c_void,
    instance_name: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    ...
);
pub(crate) type AllocateMemory = unsafe extern "C" fn(count: usize, size: usize) -> *mut c_void;
pub(crate) type FreeMemory = unsafe extern "C" fn(object: *mut c_void);
pub(crate) type StepFinished =
    unsafe extern "C" fn(component_environment: *mut c_void, status: Status);

/// `fmi2CallbackFunctions`; the header packs it to 8 bytes, which is the natural layout
/// of five pointers on x86_64.
#[repr(C)]
pub(crate) struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<AllocateMemory>,
    pub free_memory: Option<FreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: *mut c_void,
}

pub(crate) type InstantiateFn = unsafe extern "C" fn(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    visible: Boolean,
    logging_on: Boolean,
) -> Component;
pub(crate) type FreeInstanceFn = unsafe extern "C" fn(component: Component);
pub(crate) type SetupExperimentFn = unsafe extern "C" fn(
    component: Component,
    tolerance_defined: Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: Boolean,
    stop_time: f64,
) -> Status;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`.
pub(crate) type ComponentFn = unsafe extern "C" fn(component: Component) -> Status;
pub(crate) type DoStepFn = unsafe extern "C" fn(
    component: Component,
    current_communication_point: f64,
    communication_step_size: f64,
    no_set_fmu_state_prior_to_current_point: Boolean,
) -> Status;
/// `fmi2StatusKind`, as `fmi2GetBooleanStatus` and `fmi2GetRealStatus` take it.
pub(crate) type StatusKind = c_int;
pub(crate) const LAST_SUCCESSFUL_TIME: StatusKind = 2;
pub(crate) const TERMINATED: StatusKind = 3;
pub(crate) type GetStatusFn<T> =
    unsafe extern "C" fn(component: Component, kind: StatusKind, value: *mut T) -> Status;
pub(crate) type GetFn<T> = unsafe extern "C" fn(
    component: Component,
    value_references: *const ValueReference,
    count: usize,
    values: *mut T,
) -> Status;
pub(crate) type SetFn<T> = unsafe extern "C" fn(
    component: Component,
    value_references: *const ValueReference,
    count: usize,
    values: *const T,
) -> Status;

/// `fmi2EventInfo`; packed to 8 bytes by the header, which is the natural layout: five
/// `int`s, four bytes of padding, a `double`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct EventInfo {
    pub new_discrete_states_needed: Boolean,
    pub terminate_simulation: Boolean,
    pub nominals_of_continuous_states_changed: Boolean,
    pub values_of_continuous_states_changed: Boolean,
    pub next_event_time_defined: Boolean,
    pub next_event_time: f64,
}

pub(crate) type NewDiscreteStatesFn =
    unsafe extern "C" fn(component: Component, event_info: *mut EventInfo) -> Status;
pub(crate) type CompletedIntegratorStepFn = unsafe extern "C" fn(
    component: Component,
    no_set_fmu_state_prior_to_current_point: Boolean,
    enter_event_mode: *mut Boolean,
    terminate_simulation: *mut Boolean,
) -> Status;
pub(crate) type SetTimeFn = unsafe extern "C" fn(component: Component, time: f64) -> Status;
/// `fmi2SetContinuousStates`.
pub(crate) type SetRealsFn =
    unsafe extern "C" fn(component: Component, values: *const f64, count: usize) -> Status;
/// `fmi2GetContinuousStates`, `fmi2GetDerivatives`, `fmi2GetEventIndicators`,
/// `fmi2GetNominalsOfContinuousStates`.
pub(crate) type GetRealsFn =
    unsafe extern "C" fn(component: Component, values: *mut f64, count: usize) -> Status;

/// The Model Exchange functions of an FMI 2 binary, all required by the standard.
pub(crate) struct ModelExchangeApi {
    pub enter_event_mode: ComponentFn,
    pub new_discrete_states: NewDiscreteStatesFn,
    pub enter_continuous_time_mode: ComponentFn,
    pub completed_integrator_step: CompletedIntegratorStepFn,
    pub set_time: SetTimeFn,
    pub set_continuous_states: SetRealsFn,
    pub get_derivatives: GetRealsFn,
    pub get_event_indicators: GetRealsFn,
    pub get_continuous_states: GetRealsFn,
    pub get_nominals_of_continuous_states: GetRealsFn,
}

/// The functions of one FMI 2 binary. The lifecycle is required, and the functions of
/// each interface the description declares; a getter or setter family may be missing,
/// which fails only when it is used.
pub(crate) struct Api {
    pub instantiate: InstantiateFn,
    pub free_instance: FreeInstanceFn,
    pub setup_experiment: SetupExperimentFn,
    pub enter_initialization_mode: ComponentFn,
    pub exit_initialization_mode: ComponentFn,
    pub terminate: ComponentFn,
    /// Co-Simulation: there when the description declares it.
    pub do_step: Option<DoStepFn>,
    /// Model Exchange: there when the description declares it.
    pub model_exchange: Option<ModelExchangeApi>,
    pub get_real: Option<GetFn<f64>>,
    pub get_integer: Option<GetFn<c_int>>,
    pub get_boolean: Option<GetFn<Boolean>>,
    pub get_string: Option<GetFn<*const c_char>>,
    pub set_real: Option<SetFn<f64>>,
    pub set_integer: Option<SetFn<c_int>>,
    pub set_boolean: Option<SetFn<Boolean>>,
    pub set_string: Option<SetFn<*const c_char>>,
    /// After a `Discard` of `fmi2DoStep`: whether the FMU terminated the simulation, and
    /// the time it reached.
    pub get_boolean_status: Option<GetStatusFn<Boolean>>,
    pub get_real_status: Option<GetStatusFn<f64>>,
}

impl Api {
    /// Looks the functions up in `library` (loaded from `path`).
    ///
    /// # Safety
    /// `library` must be an FMI 2 binary, so that each function has the type its header
    /// declares, which is the type given here.
    pub(crate) unsafe fn load(
        library: &Library,
        path: &Path,
        interfaces: Interfaces,
    ) -> Result<Api, FmuError> {
        // SAFETY: every name is looked up with the type `fmi2FunctionTypes.h` gives it.
        unsafe {
            let model_exchange = if interfaces.model_exchange {
                Some(ModelExchangeApi {
                    enter_event_mode: required(library, path, "fmi2EnterEventMode")?,
                    new_discrete_states: required(library, path, "fmi2NewDiscreteStates")?,
                    enter_continuous_time_mode: required(
                        library,
                        path,
                        "fmi2EnterContinuousTimeMode",
                    )?,
                    completed_integrator_step: required(
                        library,
                        path,
                        "fmi2CompletedIntegratorStep",
                    )?,
                    set_time: required(library, path, "fmi2SetTime")?,
                    set_continuous_states: required(library, path, "fmi2SetContinuousStates")?,
                    get_derivatives: required(library, path, "fmi2GetDerivatives")?,
                    get_event_indicators: required(library, path, "fmi2GetEventIndicators")?,
                    get_continuous_states: required(library, path, "fmi2GetContinuousStates")?,
                    get_nominals_of_continuous_states: required(
                        library,
                        path,
                        "fmi2GetNominalsOfContinuousStates",
                    )?,
                })
            } else {
                None
            };
            let do_step = if interfaces.co_simulation {
                Some(required(library, path, "fmi2DoStep")?)
            } else {
                None
            };
            Ok(Api {
                instantiate: required(library, path, "fmi2Instantiate")?,
                free_instance: required(library, path, "fmi2FreeInstance")?,
                setup_experiment: required(library, path, "fmi2SetupExperiment")?,
                enter_initialization_mode: required(library, path, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: required(library, path, "fmi2ExitInitializationMode")?,
                terminate: required(library, path, "fmi2Terminate")?,
                do_step,
                model_exchange,
                get_real: optional(library, "fmi2GetReal"),
                get_integer: optional(library, "fmi2GetInteger"),
                get_boolean: optional(library, "fmi2GetBoolean"),
                get_string: optional(library, "fmi2GetString"),
                set_real: optional(library, "fmi2SetReal"),
                set_integer: optional(library, "fmi2SetInteger"),
                set_boolean: optional(library, "fmi2SetBoolean"),
                set_string: optional(library, "fmi2SetString"),
                get_boolean_status: optional(library, "fmi2GetBooleanStatus"),
                get_real_status: optional(library, "fmi2GetRealStatus"),
            })
        }
    }
}
