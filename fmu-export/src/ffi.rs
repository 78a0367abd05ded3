//! What the two C APIs share: the registry of live instances (a pointer the importer
//! passes is used only if this library made it and has not freed it), reading C arrays
//! and strings with every pointer checked, and panics turned into messages.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use crate::instance::{Instance, InstanceError};

/// Why a call of a C API fails; logged to the importer as `function: message` (the
/// text handed over at the C boundary is this error's message).
#[derive(Debug, thiserror::Error)]
pub(crate) enum CallError {
    #[error("{0}")]
    Instance(#[from] InstanceError),
    /// A pointer the importer passed is NULL.
    #[error("{0} is NULL")]
    Null(&'static str),
    #[error(
        "{n_values} values for {n_value_references} value references (this FMU has scalars only)"
    )]
    Counts {
        n_value_references: usize,
        n_values: usize,
    },
    /// `what`: the type, with its article ("an Integer").
    #[error("value reference {value_reference} is not {what}")]
    NotOfType {
        value_reference: u32,
        what: &'static str,
    },
    #[error("{0}")]
    Range(#[from] std::num::TryFromIntError),
    #[error("this FMU supports Co-Simulation only, not Model Exchange")]
    ModelExchange,
    /// A function of the standard this FMU does not support, and why.
    #[error("not supported by this FMU ({0})")]
    Unsupported(&'static str),
}

/// Where an instance's messages go: the importer's logger callback of its FMI version.
pub(crate) trait StatusLog {
    fn log_status(&self, status: c_int, message: &str);
}

/// What an instance pointer handed to the importer points to, in either FMI version.
pub(crate) struct Exported<L> {
    pub logger: L,
    pub instance: Instance,
    /// The constants' texts, alive as long as the instance (`fmi2GetString`,
    /// `fmi3GetString`).
    pub texts: Vec<(u32, CString)>,
}

/// Runs `body` on the live instance `ptr`, catching panics; an error is logged as
/// `function: message`, puts the instance in its error state and returns `error`.
pub(crate) fn with_instance<L: StatusLog>(
    ptr: *mut c_void,
    function: &str,
    error: c_int,
    body: impl FnOnce(&mut Exported<L>) -> Result<c_int, CallError>,
) -> c_int {
    if !is_live(ptr) {
        return error;
    }
    // SAFETY: `ptr` is live: the version's instantiate function made it with
    // Box::into_raw of an Exported<L> and its free function has not freed it; the
    // importer does not call one instance from two threads at once, so this is the only
    // reference.
    let fmu = unsafe { &mut *(ptr as *mut Exported<L>) };
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut *fmu)));
    let message = match outcome {
        Ok(Ok(status)) => return status,
        Ok(Err(e)) => e.to_string(),
        Err(panic) => format!("panicked: {}", panic_text(panic.as_ref())),
    };
    fmu.instance.fail();
    fmu.logger
        .log_status(error, &format!("{function}: {message}"));
    error
}

/// Catches a panic of a function that has no instance to report it to.
pub(crate) fn guarded<T>(fallback: T, body: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(fallback)
}

/// Addresses of the instances made and not yet freed.
static LIVE: Mutex<Vec<usize>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<usize>> {
    // A panic while the lock was held cannot leave the list inconsistent: every change
    // is one push or one swap_remove.
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

pub(crate) fn register(instance: *mut c_void) {
    live().push(instance as usize);
}

/// Forgets an instance; false if it was not live.
pub(crate) fn unregister(instance: *mut c_void) -> bool {
    let mut live = live();
    match live.iter().position(|&p| p == instance as usize) {
        Some(i) => {
            live.swap_remove(i);
            true
        }
        None => false,
    }
}

pub(crate) fn is_live(instance: *const c_void) -> bool {
    !instance.is_null() && live().contains(&(instance as usize))
}

pub(crate) fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// The `n` elements at `ptr`, refused if `ptr` is null (unless `n` is 0).
///
/// # Safety
/// If `ptr` is not null it must point to `n` initialised elements that stay valid and
/// unchanged for `'a` (the FMI standard's contract for the arrays an importer passes).
pub(crate) unsafe fn slice<'a, T>(
    ptr: *const T,
    n: usize,
    what: &'static str,
) -> Result<&'a [T], CallError> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(CallError::Null(what));
    }
    // SAFETY: not null, and by this function's contract valid for n elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// The `n` writable elements at `ptr`, refused if `ptr` is null (unless `n` is 0).
///
/// # Safety
/// If `ptr` is not null it must point to `n` elements writable for `'a`, aliased by
/// nothing else meanwhile.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &'static str,
) -> Result<&'a mut [T], CallError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(CallError::Null(what));
    }
    // SAFETY: not null, and by this function's contract valid and unaliased.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A C string, refused if null.
///
/// # Safety
/// If `ptr` is not null it must point to a NUL-terminated string valid for the call.
pub(crate) unsafe fn text(ptr: *const c_char, what: &'static str) -> Result<String, CallError> {
    if ptr.is_null() {
        return Err(CallError::Null(what));
    }
    // SAFETY: not null, and NUL-terminated by this function's contract.
    let s = unsafe { CStr::from_ptr(ptr) };
    Ok(s.to_string_lossy().into_owned())
}

/// A message as a C string (an interior NUL would end it early: replaced).
pub(crate) fn c_message(message: &str) -> std::ffi::CString {
    std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default()
}
