//! The FMI 3.0 C API that Co-Simulation and Model Exchange need, declared by hand from
//! `fmi3FunctionTypes.h` and `fmi3PlatformTypes.h` (no bindgen), and the table of those
//! functions looked up in a binary.

use std::ffi::{c_char, c_int, c_void};
use std::path::Path;

use libloading::Library;

use crate::error::FmuError;
use crate::symbols::{optional, required, Interfaces};

pub(crate) type Instance = *mut c_void;
/// `fmi3Status`, an `enum` (an `int` in the C ABI).
pub(crate) type Status = c_int;
pub(crate) type ValueReference = u32;
// `fmi3Boolean` is C `bool`, which is Rust's `bool`.

/// `fmi3LogMessageCallback`: not variadic, so Rust implements it directly.
pub(crate) type LogMessageCallback = unsafe extern "C" fn(
    instance_environment: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
);
pub(crate) type IntermediateUpdateCallback = unsafe extern "C" fn(
    instance_environment: *mut c_void,
    intermediate_update_time: f64,
    intermediate_variable_set_requested: bool,
    intermediate_variable_get_allowed: bool,
    intermediate_step_finished: bool,
    can_return_early: bool,
    early_return_requested: *mut bool,
    early_return_time: *mut f64,
);

pub(crate) type InstantiateCoSimulationFn = unsafe extern "C" fn(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    early_return_allowed: bool,
    required_intermediate_variables: *const ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
    intermediate_update: Option<IntermediateUpdateCallback>,
) -> Instance;
pub(crate) type InstantiateModelExchangeFn = unsafe extern "C" fn(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    visible: bool,
    logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Option<LogMessageCallback>,
) -> Instance;
pub(crate) type FreeInstanceFn = unsafe extern "C" fn(instance: Instance);
pub(crate) type EnterInitializationModeFn = unsafe extern "C" fn(
    instance: Instance,
    tolerance_defined: bool,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> Status;
/// `fmi3ExitInitializationMode`, `fmi3Terminate`, `fmi3EnterEventMode`,
/// `fmi3EnterContinuousTimeMode`.
pub(crate) type InstanceFn = unsafe extern "C" fn(instance: Instance) -> Status;
pub(crate) type DoStepFn = unsafe extern "C" fn(
    instance: Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status;
pub(crate) type GetFn<T> = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut T,
    n_values: usize,
) -> Status;
pub(crate) type SetFn<T> = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const T,
    n_values: usize,
) -> Status;
pub(crate) type GetBinaryFn = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    value_sizes: *mut usize,
    values: *mut *const u8,
    n_values: usize,
) -> Status;
pub(crate) type SetBinaryFn = unsafe extern "C" fn(
    instance: Instance,
    value_references: *const ValueReference,
    n_value_references: usize,
    value_sizes: *const usize,
    values: *const *const u8,
    n_values: usize,
) -> Status;

pub(crate) type UpdateDiscreteStatesFn = unsafe extern "C" fn(
    instance: Instance,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_of_continuous_states_changed: *mut bool,
    values_of_continuous_states_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Status;
pub(crate) type CompletedIntegratorStepFn = unsafe extern "C" fn(
    instance: Instance,
    no_set_fmu_state_prior_to_current_point: bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> Status;
pub(crate) type SetTimeFn = unsafe extern "C" fn(instance: Instance, time: f64) -> Status;
/// `fmi3SetContinuousStates`.
pub(crate) type SetFloatsFn =
    unsafe extern "C" fn(instance: Instance, values: *const f64, count: usize) -> Status;
/// `fmi3GetContinuousStates`, `fmi3GetContinuousStateDerivatives`,
/// `fmi3GetEventIndicators`, `fmi3GetNominalsOfContinuousStates`.
pub(crate) type GetFloatsFn =
    unsafe extern "C" fn(instance: Instance, values: *mut f64, count: usize) -> Status;
/// `fmi3GetNumberOfContinuousStates`, `fmi3GetNumberOfEventIndicators`.
pub(crate) type GetCountFn = unsafe extern "C" fn(instance: Instance, count: *mut usize) -> Status;

/// The Model Exchange functions of an FMI 3 binary, all required by the standard.
pub(crate) struct ModelExchangeApi {
    pub instantiate: InstantiateModelExchangeFn,
    pub enter_event_mode: InstanceFn,
    pub update_discrete_states: UpdateDiscreteStatesFn,
    pub enter_continuous_time_mode: InstanceFn,
    pub completed_integrator_step: CompletedIntegratorStepFn,
    pub set_time: SetTimeFn,
    pub set_continuous_states: SetFloatsFn,
    pub get_continuous_state_derivatives: GetFloatsFn,
    pub get_event_indicators: GetFloatsFn,
    pub get_continuous_states: GetFloatsFn,
    pub get_nominals_of_continuous_states: GetFloatsFn,
    pub get_number_of_continuous_states: GetCountFn,
    pub get_number_of_event_indicators: GetCountFn,
}

/// The functions of one FMI 3 binary. The lifecycle is required, and the functions of
/// each interface the description declares; a getter or setter may be missing, which
/// fails only when it is used.
pub(crate) struct Api {
    /// Co-Simulation: there when the description declares it (with `do_step`).
    pub instantiate_co_simulation: Option<InstantiateCoSimulationFn>,
    /// Model Exchange: there when the description declares it.
    pub model_exchange: Option<ModelExchangeApi>,
    pub free_instance: FreeInstanceFn,
    pub enter_initialization_mode: EnterInitializationModeFn,
    pub exit_initialization_mode: InstanceFn,
    pub terminate: InstanceFn,
    pub do_step: Option<DoStepFn>,
    pub get_float32: Option<GetFn<f32>>,
    pub get_float64: Option<GetFn<f64>>,
    pub get_int8: Option<GetFn<i8>>,
    pub get_uint8: Option<GetFn<u8>>,
    pub get_int16: Option<GetFn<i16>>,
    pub get_uint16: Option<GetFn<u16>>,
    pub get_int32: Option<GetFn<i32>>,
    pub get_uint32: Option<GetFn<u32>>,
    pub get_int64: Option<GetFn<i64>>,
    pub get_uint64: Option<GetFn<u64>>,
    pub get_boolean: Option<GetFn<bool>>,
    pub get_string: Option<GetFn<*const c_char>>,
    pub get_binary: Option<GetBinaryFn>,
    pub set_float32: Option<SetFn<f32>>,
    pub set_float64: Option<SetFn<f64>>,
    pub set_int8: Option<SetFn<i8>>,
    pub set_uint8: Option<SetFn<u8>>,
    pub set_int16: Option<SetFn<i16>>,
    pub set_uint16: Option<SetFn<u16>>,
    pub set_int32: Option<SetFn<i32>>,
    pub set_uint32: Option<SetFn<u32>>,
    pub set_int64: Option<SetFn<i64>>,
    pub set_uint64: Option<SetFn<u64>>,
    pub set_boolean: Option<SetFn<bool>>,
    pub set_string: Option<SetFn<*const c_char>>,
    pub set_binary: Option<SetBinaryFn>,
}

impl Api {
    /// Looks the functions up in `library` (loaded from `path`).
    ///
    /// # Safety
    /// `library` must be an FMI 3 binary, so that each function has the type its header
    /// declares, which is the type given here.
    pub(crate) unsafe fn load(
        library: &Library,
        path: &Path,
        interfaces: Interfaces,
    ) -> Result<Api, FmuError> {
        // SAFETY: every name is looked up with the type `fmi3FunctionTypes.h` gives it.
        unsafe {
            let model_exchange = if interfaces.model_exchange {
                Some(ModelExchangeApi {
                    instantiate: required(library, path, "fmi3InstantiateModelExchange")?,
                    enter_event_mode: required(library, path, "fmi3EnterEventMode")?,
                    update_discrete_states: required(library, path, "fmi3UpdateDiscreteStates")?,
                    enter_continuous_time_mode: required(
                        library,
                        path,
                        "fmi3EnterContinuousTimeMode",
                    )?,
                    completed_integrator_step: required(
                        library,
                        path,
                        "fmi3CompletedIntegratorStep",
                    )?,
                    set_time: required(library, path, "fmi3SetTime")?,
                    set_continuous_states: required(library, path, "fmi3SetContinuousStates")?,
                    get_continuous_state_derivatives: required(
                        library,
                        path,
                        "fmi3GetContinuousStateDerivatives",
                    )?,
                    get_event_indicators: required(library, path, "fmi3GetEventIndicators")?,
                    get_continuous_states: required(library, path, "fmi3GetContinuousStates")?,
                    get_nominals_of_continuous_states: required(
                        library,
                        path,
                        "fmi3GetNominalsOfContinuousStates",
                    )?,
                    get_number_of_continuous_states: required(
                        library,
                        path,
                        "fmi3GetNumberOfContinuousStates",
                    )?,
                    get_number_of_event_indicators: required(
                        library,
                        path,
                        "fmi3GetNumberOfEventIndicators",
                    )?,
                })
            } else {
                None
            };
            let (instantiate_co_simulation, do_step) = if interfaces.co_simulation {
                (
                    Some(required(library, path, "fmi3InstantiateCoSimulation")?),
                    Some(required(library, path, "fmi3DoStep")?),
                )
            } else {
                (None, None)
            };
            Ok(Api {
                instantiate_co_simulation,
                model_exchange,
                free_instance: required(library, path, "fmi3FreeInstance")?,
                enter_initialization_mode: required(library, path, "fmi3EnterInitializationMode")?,
                exit_initialization_mode: required(library, path, "fmi3ExitInitializationMode")?,
                terminate: required(library, path, "fmi3Terminate")?,
                do_step,
                get_float32: optional(library, "fmi3GetFloat32"),
                get_float64: optional(library, "fmi3GetFloat64"),
                get_int8: optional(library, "fmi3GetInt8"),
                get_uint8: optional(library, "fmi3GetUInt8"),
                get_int16: optional(library, "fmi3GetInt16"),
                get_uint16: optional(library, "fmi3GetUInt16"),
                get_int32: optional(library, "fmi3GetInt32"),
                get_uint32: optional(library, "fmi3GetUInt32"),
                get_int64: optional(library, "fmi3GetInt64"),
                get_uint64: optional(library, "fmi3GetUInt64"),
                get_boolean: optional(library, "fmi3GetBoolean"),
                get_string: optional(library, "fmi3GetString"),
                get_binary: optional(library, "fmi3GetBinary"),
                set_float32: optional(library, "fmi3SetFloat32"),
                set_float64: optional(library, "fmi3SetFloat64"),
                set_int8: optional(library, "fmi3SetInt8"),
                set_uint8: optional(library, "fmi3SetUInt8"),
                set_int16: optional(library, "fmi3SetInt16"),
                set_uint16: optional(library, "fmi3SetUInt16"),
                set_int32: optional(library, "fmi3SetInt32"),
                set_uint32: optional(library, "fmi3SetUInt32"),
                set_int64: optional(library, "fmi3SetInt64"),
                set_uint64: optional(library, "fmi3SetUInt64"),
                set_boolean: optional(library, "fmi3SetBoolean"),
                set_string: optional(library, "fmi3SetString"),
                set_binary: optional(library, "fmi3SetBinary"),
            })
        }
    }
}
