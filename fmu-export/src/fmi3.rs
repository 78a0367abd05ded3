//! The FMI 3.0 Co-Simulation C API over an [`Instance`].
//!
//! The same rules as [`crate::fmi2`]: the instance pointer is checked against the
//! registry, every other pointer before use, panics are caught, an error becomes
//! `fmi3Error` with its message sent through `logMessage` and leaves the instance in its
//! error state. Supported: Co-Simulation without event mode, `Float64` getters and
//! setters (a tunable parameter also in Step Mode), getters of the constants (`Int64`,
//! `Boolean`, `String`). Everything else of
//! the API (Model Exchange, Scheduled Execution, clocks, other types, FMU states,
//! derivatives, configuration mode) exists and returns `fmi3Error`.
//!
//! # Safety
//!
//! These functions are called from C. Their contract is the FMI 3.0 standard's: the
//! instance is one that `fmi3InstantiateCoSimulation` returned and that was not freed
//! (checked against the registry all the same), arrays hold the number of elements the
//! call says, strings are NUL-terminated, and one instance is not used by two threads at
//! once.
#![deny(unsafe_op_in_unsafe_fn)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

use crate::ffi::{self, c_message, guarded, slice, slice_mut, text, CallError};
use crate::instance::{Fixed, Instance};
use crate::FmiVersion;

pub type Fmi3Instance = *mut c_void;
pub type Fmi3Status = c_int;
pub type Fmi3ValueReference = u32;
pub type Fmi3String = *const c_char;

pub const FMI3_OK: Fmi3Status = 0;
pub const FMI3_WARNING: Fmi3Status = 1;
pub const FMI3_ERROR: Fmi3Status = 3;

/// `fmi3LogMessageCallback`.
pub type Fmi3LogMessage = unsafe extern "C" fn(
    environment: *mut c_void,
    status: Fmi3Status,
    category: Fmi3String,
    message: Fmi3String,
);

#[derive(Clone)]
struct Logger {
    callback: Option<Fmi3LogMessage>,
    environment: *mut c_void,
    debug: bool,
}

impl Logger {
    fn log(&self, status: Fmi3Status, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if status == FMI3_OK && !self.debug {
            return;
        }
        let category: &std::ffi::CStr = match status {
            FMI3_OK => c"logDebug",
            FMI3_WARNING => c"logStatusWarning",
            _ => c"logStatusError",
        };
        let message = c_message(message);
        // SAFETY: the importer gave this callback for this instance; both strings are
        // NUL-terminated and outlive the call.
        unsafe {
            callback(
                self.environment,
                status,
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// What an `fmi3Instance` points to.
type Fmi3 = ffi::Exported<Logger>;

impl ffi::StatusLog for Logger {
    fn log_status(&self, status: Fmi3Status, message: &str) {
        self.log(status, message);
    }
}

/// Runs `body` on the live instance `instance` ([`ffi::with_instance`]).
fn with_instance(
    instance: Fmi3Instance,
    function: &str,
    body: impl FnOnce(&mut Fmi3) -> Result<Fmi3Status, CallError>,
) -> Fmi3Status {
    ffi::with_instance(instance, function, FMI3_ERROR, body)
}

/// The arrays of a getter or setter: as many values as value references (no arrays).
fn check_counts(n_value_references: usize, n_values: usize) -> Result<(), CallError> {
    if n_value_references == n_values {
        Ok(())
    } else {
        Err(CallError::Counts {
            n_value_references,
            n_values,
        })
    }
}

/// The value references a getter is passed, and the room for their values: as many as
/// value references, every pointer checked.
///
/// # Safety
/// The importer's pointers, valid for their counts (the FMI standard's contract).
unsafe fn get_arrays<'a, T>(
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut T,
    n_values: usize,
) -> Result<(&'a [Fmi3ValueReference], &'a mut [T]), CallError> {
    check_counts(n_value_references, n_values)?;
    // SAFETY: by this function's contract.
    unsafe {
        Ok((
            slice(value_references, n_value_references, "valueReferences")?,
            slice_mut(values, n_values, "values")?,
        ))
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> Fmi3String {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: Fmi3Instance,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const Fmi3String,
) -> Fmi3Status {
    with_instance(instance, "fmi3SetDebugLogging", |fmu| {
        fmu.logger.debug = logging_on;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const Fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _intermediate_update: *const c_void,
) -> Fmi3Instance {
    guarded(std::ptr::null_mut(), || {
        let logger = Logger {
            callback: log_message,
            environment: instance_environment,
            debug: logging_on,
        };
        let made = (|| -> Result<Fmi3, CallError> {
            // SAFETY: NUL-terminated strings or NULL, per the standard.
            unsafe { text(instance_name, "instanceName") }?;
            // SAFETY: as above.
            let token = unsafe { text(instantiation_token, "instantiationToken") }?;
            // SAFETY: as above.
            let resources = unsafe { text(resource_path, "resourcePath") }?;
            let instance = Instance::new(&PathBuf::from(resources), &token, FmiVersion::V3)?;
            let texts = instance
                .texts()
                .into_iter()
                .map(|(vr, s)| (vr, c_message(&s)))
                .collect();
            Ok(Fmi3 {
                logger: logger.clone(),
                instance,
                texts,
            })
        })();
        match made {
            Ok(fmu) => {
                fmu.logger.log(
                    FMI3_OK,
                    &format!(
                        "fmi3InstantiateCoSimulation: {} instantiated",
                        fmu.instance.kind()
                    ),
                );
                let pointer = Box::into_raw(Box::new(fmu)) as Fmi3Instance;
                ffi::register(pointer);
                pointer
            }
            Err(message) => {
                logger.log(
                    FMI3_ERROR,
                    &format!("fmi3InstantiateCoSimulation: {message}"),
                );
                std::ptr::null_mut()
            }
        }
    })
}

/// Model Exchange and Scheduled Execution are not supported: no instance.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
) -> Fmi3Instance {
    guarded(std::ptr::null_mut(), || {
        let logger = Logger {
            callback: log_message,
            environment: instance_environment,
            debug: false,
        };
        logger.log(
            FMI3_ERROR,
            "fmi3InstantiateModelExchange: this FMU supports Co-Simulation only",
        );
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Fmi3Instance {
    guarded(std::ptr::null_mut(), || {
        let logger = Logger {
            callback: log_message,
            environment: instance_environment,
            debug: false,
        };
        logger.log(
            FMI3_ERROR,
            "fmi3InstantiateScheduledExecution: this FMU supports Co-Simulation only",
        );
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Fmi3Instance) {
    guarded((), || {
        if !ffi::unregister(instance) {
            return;
        }
        // SAFETY: `instance` was live (just unregistered, so never freed twice): it is
        // the Box fmi3InstantiateCoSimulation leaked.
        drop(unsafe { Box::from_raw(instance as *mut Fmi3) });
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: Fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Fmi3Status {
    with_instance(instance, "fmi3EnterInitializationMode", |fmu| {
        fmu.instance.setup(start_time)?;
        fmu.instance.enter_initialization()?;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Fmi3Instance) -> Fmi3Status {
    with_instance(instance, "fmi3ExitInitializationMode", |fmu| {
        fmu.instance.exit_initialization()?;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Fmi3Instance) -> Fmi3Status {
    with_instance(instance, "fmi3Terminate", |fmu| {
        fmu.instance.terminate()?;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Fmi3Instance) -> Fmi3Status {
    with_instance(instance, "fmi3Reset", |fmu| {
        fmu.instance.reset();
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with_instance(instance, "fmi3DoStep", |fmu| {
        // SAFETY: the importer passes one writable value behind each out-argument.
        let (event, terminate, early, last) = unsafe {
            (
                slice_mut(event_handling_needed, 1, "eventHandlingNeeded")?,
                slice_mut(terminate_simulation, 1, "terminateSimulation")?,
                slice_mut(early_return, 1, "earlyReturn")?,
                slice_mut(last_successful_time, 1, "lastSuccessfulTime")?,
            )
        };
        let stepped = fmu
            .instance
            .do_step(current_communication_point, communication_step_size);
        event[0] = false;
        terminate[0] = false;
        early[0] = false;
        last[0] = fmu.instance.time();
        stepped?;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    with_instance(instance, "fmi3GetFloat64", |fmu| {
        // SAFETY: the importer passes the value references and room for the values.
        let (vr, values) =
            unsafe { get_arrays(value_references, n_value_references, values, n_values)? };
        for (r, x) in vr.iter().zip(values.iter_mut()) {
            *x = fmu.instance.get_real(*r)?;
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    with_instance(instance, "fmi3SetFloat64", |fmu| {
        check_counts(n_value_references, n_values)?;
        // SAFETY: the importer passes the value references and the values.
        let (vr, values) = unsafe {
            (
                slice(value_references, n_value_references, "valueReferences")?,
                slice(values, n_values, "values")?,
            )
        };
        for (r, x) in vr.iter().zip(values) {
            fmu.instance.set_real(*r, *x)?;
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt64(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut i64,
    n_values: usize,
) -> Fmi3Status {
    with_instance(instance, "fmi3GetInt64", |fmu| {
        // SAFETY: the importer passes the value references and room for the values.
        let (vr, values) =
            unsafe { get_arrays(value_references, n_value_references, values, n_values)? };
        for (r, x) in vr.iter().zip(values.iter_mut()) {
            *x = match fmu.instance.get_fixed(*r)? {
                Fixed::Integer(i) => i,
                _ => {
                    return Err(CallError::NotOfType {
                        value_reference: *r,
                        what: "an Int64",
                    })
                }
            };
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut bool,
    n_values: usize,
) -> Fmi3Status {
    with_instance(instance, "fmi3GetBoolean", |fmu| {
        // SAFETY: the importer passes the value references and room for the values.
        let (vr, values) =
            unsafe { get_arrays(value_references, n_value_references, values, n_values)? };
        for (r, x) in vr.iter().zip(values.iter_mut()) {
            *x = match fmu.instance.get_fixed(*r)? {
                Fixed::Boolean(b) => b,
                _ => {
                    return Err(CallError::NotOfType {
                        value_reference: *r,
                        what: "a Boolean",
                    })
                }
            };
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut Fmi3String,
    n_values: usize,
) -> Fmi3Status {
    with_instance(instance, "fmi3GetString", |fmu| {
        // SAFETY: the importer passes the value references and room for the values.
        let (vr, values) =
            unsafe { get_arrays(value_references, n_value_references, values, n_values)? };
        for (r, x) in vr.iter().zip(values.iter_mut()) {
            *x = fmu
                .texts
                .iter()
                .find(|(v, _)| v == r)
                .map(|(_, s)| s.as_ptr())
                .ok_or(CallError::NotOfType {
                    value_reference: *r,
                    what: "a String",
                })?;
        }
        Ok(FMI3_OK)
    })
}

/// Setters of the types this FMU has only as constants: refused, naming the variable.
macro_rules! refuse_set {
    ($($name:ident($ty:ty);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: Fmi3Instance,
            value_references: *const Fmi3ValueReference,
            n_value_references: usize,
            _values: *const $ty,
            _n_values: usize,
        ) -> Fmi3Status {
            with_instance(instance, stringify!($name), |fmu| {
                // SAFETY: the importer passes the value references.
                let vr = unsafe { slice(value_references, n_value_references, "valueReferences")? };
                match vr.first() {
                    Some(r) => Err(fmu.instance.refuse_set(*r).into()),
                    None => Ok(FMI3_OK),
                }
            })
        }
    )*};
}

refuse_set! {
    fmi3SetFloat32(f32);
    fmi3SetInt8(i8);
    fmi3SetUInt8(u8);
    fmi3SetInt16(i16);
    fmi3SetUInt16(u16);
    fmi3SetInt32(i32);
    fmi3SetUInt32(u32);
    fmi3SetInt64(i64);
    fmi3SetUInt64(u64);
    fmi3SetBoolean(bool);
    fmi3SetString(Fmi3String);
}

/// Functions of FMI 3.0 this FMU does not support: each logs that and returns
/// `fmi3Error`.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Fmi3Instance, $($arg: $ty),*) -> Fmi3Status {
            $(let _ = $arg;)*
            with_instance(instance, stringify!($name), |_| {
                Err(CallError::Unsupported("Co-Simulation without event mode, scalars, no FMU state"))
            })
        }
    )*};
}

type Vr = *const Fmi3ValueReference;

unsupported! {
    fmi3EnterEventMode();
    fmi3GetFloat32(vr: Vr, nvr: usize, values: *mut f32, n: usize);
    fmi3GetInt8(vr: Vr, nvr: usize, values: *mut i8, n: usize);
    fmi3GetUInt8(vr: Vr, nvr: usize, values: *mut u8, n: usize);
    fmi3GetInt16(vr: Vr, nvr: usize, values: *mut i16, n: usize);
    fmi3GetUInt16(vr: Vr, nvr: usize, values: *mut u16, n: usize);
    fmi3GetInt32(vr: Vr, nvr: usize, values: *mut i32, n: usize);
    fmi3GetUInt32(vr: Vr, nvr: usize, values: *mut u32, n: usize);
    fmi3GetUInt64(vr: Vr, nvr: usize, values: *mut u64, n: usize);
    fmi3GetBinary(vr: Vr, nvr: usize, sizes: *mut usize, values: *mut *const u8, n: usize);
    fmi3SetBinary(vr: Vr, nvr: usize, sizes: *const usize, values: *const *const u8, n: usize);
    fmi3GetClock(vr: Vr, nvr: usize, values: *mut bool);
    fmi3SetClock(vr: Vr, nvr: usize, values: *const bool);
    fmi3GetNumberOfVariableDependencies(vr: Fmi3ValueReference, n: *mut usize);
    fmi3GetVariableDependencies(
        dependent: Fmi3ValueReference, element_indices_of_dependent: *mut usize,
        independents: *mut Fmi3ValueReference, element_indices_of_independents: *mut usize,
        dependency_kinds: *mut c_int, n: usize);
    fmi3GetFMUState(state: *mut *mut c_void);
    fmi3SetFMUState(state: *mut c_void);
    fmi3FreeFMUState(state: *mut *mut c_void);
    fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize);
    fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize);
    fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void);
    fmi3GetDirectionalDerivative(
        unknowns: Vr, n_unknowns: usize, knowns: Vr, n_knowns: usize,
        seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize);
    fmi3GetAdjointDerivative(
        unknowns: Vr, n_unknowns: usize, knowns: Vr, n_knowns: usize,
        seed: *const f64, n_seed: usize, sensitivity: *mut f64, n_sensitivity: usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(vr: Vr, nvr: usize, intervals: *mut f64, qualifiers: *mut c_int);
    fmi3GetIntervalFraction(
        vr: Vr, nvr: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int);
    fmi3GetShiftDecimal(vr: Vr, nvr: usize, shifts: *mut f64);
    fmi3GetShiftFraction(vr: Vr, nvr: usize, counters: *mut u64, resolutions: *mut u64);
    fmi3SetIntervalDecimal(vr: Vr, nvr: usize, intervals: *const f64);
    fmi3SetIntervalFraction(vr: Vr, nvr: usize, counters: *const u64, resolutions: *const u64);
    fmi3SetShiftDecimal(vr: Vr, nvr: usize, shifts: *const f64);
    fmi3SetShiftFraction(vr: Vr, nvr: usize, counters: *const u64, resolutions: *const u64);
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(
        discrete_states_need_update: *mut bool, terminate_simulation: *mut bool,
        nominals_changed: *mut bool, values_changed: *mut bool,
        next_event_time_defined: *mut bool, next_event_time: *mut f64);
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(
        no_set_prior: bool, enter_event_mode: *mut bool, terminate_simulation: *mut bool);
    fmi3SetTime(time: f64);
    fmi3SetContinuousStates(x: *const f64, nx: usize);
    fmi3GetContinuousStateDerivatives(derivatives: *mut f64, nx: usize);
    fmi3GetEventIndicators(indicators: *mut f64, ni: usize);
    fmi3GetContinuousStates(x: *mut f64, nx: usize);
    fmi3GetNominalsOfContinuousStates(nominals: *mut f64, nx: usize);
    fmi3GetNumberOfEventIndicators(n: *mut usize);
    fmi3GetNumberOfContinuousStates(n: *mut usize);
    fmi3EnterStepMode();
    fmi3GetOutputDerivatives(vr: Vr, nvr: usize, orders: *const i32, values: *mut f64, n: usize);
    fmi3ActivateModelPartition(clock: Fmi3ValueReference, activation_time: f64);
}
