//! The FMI 2.0 Co-Simulation C API over an [`Instance`].
//!
//! Every function checks its instance pointer against the registry of live instances,
//! every array and string pointer before use, and catches panics: nothing unwinds across
//! the C boundary. An error becomes `fmi2Error` with its message sent to the importer's
//! logger (errors and warnings are always logged; debug messages only with logging on),
//! and leaves the instance in its error state, where only getters, `fmi2Reset` and
//! `fmi2FreeInstance` are of use. `fmi2SetReal` sets a tunable parameter also between
//! `fmi2DoStep` calls. Model Exchange, FMU states, directional and input
//! derivatives and asynchronous steps are not supported: those functions exist (an
//! importer may look every symbol up) and return `fmi2Error`.
//!
//! # Safety
//!
//! These functions are called from C. Their contract is the FMI 2.0 standard's: the
//! instance is one that `fmi2Instantiate` returned and that was not freed (checked
//! against the registry all the same), arrays hold the number of elements the call says,
//! strings are NUL-terminated, and one instance is not used by two threads at once.
#![deny(unsafe_op_in_unsafe_fn)]
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_uint, c_void, CString};

use crate::ffi::{self, c_message, guarded, slice, slice_mut, text, CallError};
use crate::instance::{path_from_uri, Fixed, Instance, State};
use crate::FmiVersion;

pub type Fmi2Component = *mut c_void;
pub type Fmi2Status = c_int;
pub type Fmi2Boolean = c_int;
pub type Fmi2ValueReference = c_uint;
pub type Fmi2String = *const c_char;

pub const FMI2_OK: Fmi2Status = 0;
pub const FMI2_WARNING: Fmi2Status = 1;
pub const FMI2_DISCARD: Fmi2Status = 2;
pub const FMI2_ERROR: Fmi2Status = 3;

const FMI2_COSIMULATION: c_int = 1;
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

/// `fmi2CallbackLogger`: `printf`-like, so messages are passed as `"%s"` arguments.
pub type Fmi2Logger = unsafe extern "C" fn(
    environment: *mut c_void,
    instance_name: Fmi2String,
    status: Fmi2Status,
    category: Fmi2String,
    message: Fmi2String,
    ...
);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    pub logger: Option<Fmi2Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

#[derive(Clone)]
struct Logger {
    callback: Option<Fmi2Logger>,
    environment: *mut c_void,
    name: CString,
    debug: bool,
}

impl Logger {
    fn log(&self, status: Fmi2Status, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        let category: &std::ffi::CStr = match status {
            FMI2_OK => c"logDebug",
            FMI2_WARNING => c"logStatusWarning",
            _ => c"logStatusError",
        };
        if status == FMI2_OK && !self.debug {
            return;
        }
        let message = c_message(message);
        // SAFETY: the importer gave this logger for this instance; every string passed
        // is NUL-terminated and outlives the call, and the format "%s" takes exactly the
        // one string argument passed.
        unsafe {
            callback(
                self.environment,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// What an `fmi2Component` points to.
type Fmi2 = ffi::Exported<Logger>;

impl ffi::StatusLog for Logger {
    fn log_status(&self, status: Fmi2Status, message: &str) {
        self.log(status, message);
    }
}

/// Runs `body` on the live instance `c` ([`ffi::with_instance`]).
fn with_instance(
    c: Fmi2Component,
    function: &str,
    body: impl FnOnce(&mut Fmi2) -> Result<Fmi2Status, CallError>,
) -> Fmi2Status {
    ffi::with_instance(c, function, FMI2_ERROR, body)
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> Fmi2String {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> Fmi2String {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    _n_categories: usize,
    _categories: *const Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", |fmu| {
        fmu.logger.debug = logging_on != 0;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    guarded(std::ptr::null_mut(), || {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: not null; the importer passes a valid fmi2CallbackFunctions, copied
        // here (its fields are plain pointers).
        let callbacks = unsafe { std::ptr::read(functions) };
        // SAFETY: a NUL-terminated string or NULL, per the standard.
        let name = unsafe { text(instance_name, "instanceName") };
        let logger = Logger {
            callback: callbacks.logger,
            environment: callbacks.component_environment,
            name: c_message(name.as_deref().unwrap_or("?")),
            debug: logging_on != 0,
        };
        let made = (|| -> Result<Fmi2, CallError> {
            name?;
            if fmu_type != FMI2_COSIMULATION {
                return Err(CallError::ModelExchange);
            }
            // SAFETY: NUL-terminated strings or NULL, per the standard.
            let guid = unsafe { text(fmu_guid, "fmuGUID") }?;
            // SAFETY: as above.
            let location = unsafe { text(fmu_resource_location, "fmuResourceLocation") }?;
            let resources = path_from_uri(&location)?;
            let instance = Instance::new(&resources, &guid, FmiVersion::V2)?;
            let texts = instance
                .texts()
                .into_iter()
                .map(|(vr, s)| (vr, c_message(&s)))
                .collect();
            Ok(Fmi2 {
                logger: logger.clone(),
                instance,
                texts,
            })
        })();
        match made {
            Ok(fmu) => {
                fmu.logger.log(
                    FMI2_OK,
                    &format!("fmi2Instantiate: {} instantiated", fmu.instance.kind()),
                );
                let pointer = Box::into_raw(Box::new(fmu)) as Fmi2Component;
                ffi::register(pointer);
                pointer
            }
            Err(message) => {
                logger.log(FMI2_ERROR, &format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    guarded((), || {
        if !ffi::unregister(c) {
            return;
        }
        // SAFETY: `c` was live (just unregistered, so never freed twice): it is the Box
        // fmi2Instantiate leaked.
        let fmu = unsafe { Box::from_raw(c as *mut Fmi2) };
        drop(fmu);
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Fmi2Boolean,
    _stop_time: f64,
) -> Fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |fmu| {
        fmu.instance.setup(start_time)?;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |fmu| {
        fmu.instance.enter_initialization()?;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |fmu| {
        fmu.instance.exit_initialization()?;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2Terminate", |fmu| {
        fmu.instance.terminate()?;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2Reset", |fmu| {
        fmu.instance.reset();
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2DoStep", |fmu| {
        fmu.instance
            .do_step(current_communication_point, communication_step_size)?;
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut f64,
) -> Fmi2Status {
    with_instance(c, "fmi2GetReal", |fmu| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, x) in vr.iter().zip(value.iter_mut()) {
            *x = fmu.instance.get_real(*r)?;
        }
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const f64,
) -> Fmi2Status {
    with_instance(c, "fmi2SetReal", |fmu| {
        // SAFETY: the importer passes nvr value references and nvr values.
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        for (r, x) in vr.iter().zip(value) {
            fmu.instance.set_real(*r, *x)?;
        }
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut c_int,
) -> Fmi2Status {
    with_instance(c, "fmi2GetInteger", |fmu| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, x) in vr.iter().zip(value.iter_mut()) {
            *x = match fmu.instance.get_fixed(*r)? {
                Fixed::Integer(i) => c_int::try_from(i)?,
                _ => {
                    return Err(CallError::NotOfType {
                        value_reference: *r,
                        what: "an Integer",
                    })
                }
            };
        }
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2GetBoolean", |fmu| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, x) in vr.iter().zip(value.iter_mut()) {
            *x = match fmu.instance.get_fixed(*r)? {
                Fixed::Boolean(b) => Fmi2Boolean::from(b),
                _ => {
                    return Err(CallError::NotOfType {
                        value_reference: *r,
                        what: "a Boolean",
                    })
                }
            };
        }
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2GetString", |fmu| {
        // SAFETY: the importer passes nvr value references and room for nvr values.
        let (vr, value) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        for (r, x) in vr.iter().zip(value.iter_mut()) {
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
        Ok(FMI2_OK)
    })
}

macro_rules! refuse_set {
    ($($name:ident($ty:ty);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            _value: *const $ty,
        ) -> Fmi2Status {
            with_instance(c, stringify!($name), |fmu| {
                // SAFETY: the importer passes nvr value references.
                let vr = unsafe { slice(vr, nvr, "vr")? };
                match vr.first() {
                    Some(r) => Err(fmu.instance.refuse_set(*r).into()),
                    None => Ok(FMI2_OK),
                }
            })
        }
    )*};
}

refuse_set! {
    fmi2SetInteger(c_int);
    fmi2SetBoolean(Fmi2Boolean);
    fmi2SetString(Fmi2String);
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with_instance(c, "fmi2GetStatus", |_| Ok(FMI2_DISCARD))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |fmu| {
        if kind != FMI2_LAST_SUCCESSFUL_TIME {
            return Ok(FMI2_DISCARD);
        }
        // SAFETY: the importer passes room for one value.
        let value = unsafe { slice_mut(value, 1, "value")? };
        value[0] = fmu.instance.time();
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with_instance(c, "fmi2GetIntegerStatus", |_| Ok(FMI2_DISCARD))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |fmu| {
        if kind != FMI2_TERMINATED {
            return Ok(FMI2_DISCARD);
        }
        // SAFETY: the importer passes room for one value.
        let value = unsafe { slice_mut(value, 1, "value")? };
        value[0] = Fmi2Boolean::from(fmu.instance.state() == State::Terminated);
        Ok(FMI2_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2GetStringStatus", |_| Ok(FMI2_DISCARD))
}

/// Functions of FMI 2.0 this FMU does not support: each logs that and returns
/// `fmi2Error`.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi2Component, $($arg: $ty),*) -> Fmi2Status {
            $(let _ = $arg;)*
            with_instance(c, stringify!($name), |_| {
                Err(CallError::Unsupported("Co-Simulation, no FMU state"))
            })
        }
    )*};
}

unsupported! {
    fmi2GetFMUstate(state: *mut *mut c_void);
    fmi2SetFMUstate(state: *mut c_void);
    fmi2FreeFMUstate(state: *mut *mut c_void);
    fmi2SerializedFMUstateSize(state: *mut c_void, size: *mut usize);
    fmi2SerializeFMUstate(state: *mut c_void, bytes: *mut c_char, size: usize);
    fmi2DeSerializeFMUstate(bytes: *const c_char, size: usize, state: *mut *mut c_void);
    fmi2GetDirectionalDerivative(
        unknowns: *const Fmi2ValueReference, n_unknowns: usize,
        knowns: *const Fmi2ValueReference, n_knowns: usize,
        dv_known: *const f64, dv_unknown: *mut f64);
    fmi2SetRealInputDerivatives(
        vr: *const Fmi2ValueReference, nvr: usize, order: *const c_int, value: *const f64);
    fmi2GetRealOutputDerivatives(
        vr: *const Fmi2ValueReference, nvr: usize, order: *const c_int, value: *mut f64);
    fmi2CancelStep();
    fmi2EnterEventMode();
    fmi2NewDiscreteStates(event_info: *mut c_void);
    fmi2EnterContinuousTimeMode();
    fmi2CompletedIntegratorStep(
        no_set_prior: Fmi2Boolean, enter_event_mode: *mut Fmi2Boolean,
        terminate_simulation: *mut Fmi2Boolean);
    fmi2SetTime(time: f64);
    fmi2SetContinuousStates(x: *const f64, nx: usize);
    fmi2GetDerivatives(derivatives: *mut f64, nx: usize);
    fmi2GetEventIndicators(indicators: *mut f64, ni: usize);
    fmi2GetContinuousStates(x: *mut f64, nx: usize);
    fmi2GetNominalsOfContinuousStates(x_nominal: *mut f64, nx: usize);
}
