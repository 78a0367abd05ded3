//! iceoryx2 trusts the shared memory of its services: bytes another process wrote over a
//! run's segments can make it panic inside its own bookkeeping (an index out of range
//! while reclaiming a sample). Every operation of the master on the run's services goes
//! through [`shield`], which turns such a panic into [`TransportError::Corrupted`] and
//! remembers that the memory is no longer the run's. From then on the ports on it are
//! leaked, not dropped ([`Shielded`]): dropping them walks the same bookkeeping, and a
//! second panic while the first unwinds would abort the process before the run's end is
//! written.

use std::cell::{Cell, RefCell};
use std::mem::ManuallyDrop;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

use crate::error::TransportError;

static CORRUPTED: AtomicBool = AtomicBool::new(false);

/// iceoryx2 failed on this process's view of a run's shared memory: what is left of it
/// must not be touched again (only its files removed).
pub fn shared_memory_corrupted() -> bool {
    CORRUPTED.load(Ordering::Acquire)
}

/// Runs `operation` on `service`; a panic in it is the run's memory gone bad.
pub(crate) fn shield<T>(
    service: impl FnOnce() -> String,
    operation: impl FnOnce() -> Result<T, TransportError>,
) -> Result<T, TransportError> {
    shield_with(&CORRUPTED, service, operation)
}

thread_local! {
    /// This thread is inside a shielded operation: a panic is caught and told as an error.
    static SHIELDING: Cell<bool> = const { Cell::new(false) };
    /// Where the caught panic happened, noted by the hook for the error.
    static CAUGHT_AT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs, once, a panic hook that stays silent for a panic a shield catches (the
/// error names it) and hands every other panic to the hook there was before.
fn quiet_caught_panics() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if SHIELDING.with(Cell::get) {
                let at = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()));
                CAUGHT_AT.with(|c| *c.borrow_mut() = at);
            } else {
                previous(info);
            }
        }));
    });
}

/// [`shield`], remembering a corruption in `corrupted`.
fn shield_with<T>(
    corrupted: &AtomicBool,
    service: impl FnOnce() -> String,
    operation: impl FnOnce() -> Result<T, TransportError>,
) -> Result<T, TransportError> {
    if corrupted.load(Ordering::Acquire) {
        return Err(TransportError::Corrupted {
            service: service(),
            detail: "an earlier operation found it corrupted".into(),
        });
    }
    quiet_caught_panics();
    let outer = SHIELDING.with(|s| s.replace(true));
    let result = catch_unwind(AssertUnwindSafe(operation));
    SHIELDING.with(|s| s.set(outer));
    result.unwrap_or_else(|payload| {
        corrupted.store(true, Ordering::Release);
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into());
        let at = CAUGHT_AT
            .with(|c| c.borrow_mut().take())
            .map_or_else(String::new, |at| format!(" at {at}"));
        Err(TransportError::Corrupted {
            service: service(),
            detail: format!("iceoryx2 panicked{at}: {message}"),
        })
    })
}

/// Owns ports on a run's shared memory: drops them, unless that memory was found
/// corrupted, in which case they are leaked (the process ends soon after; the run's files
/// are removed by name, and the next run sweeps what is left).
pub(crate) struct Shielded<T> {
    ports: ManuallyDrop<T>,
    corrupted: &'static AtomicBool,
}

impl<T> Shielded<T> {
    pub fn new(ports: T) -> Self {
        Shielded {
            ports: ManuallyDrop::new(ports),
            corrupted: &CORRUPTED,
        }
    }
}

impl<T> std::ops::Deref for Shielded<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.ports
    }
}

impl<T> std::ops::DerefMut for Shielded<T> {
    fn deref_mut(&mut self) -> &mut T {
        &mut self.ports
    }
}

impl<T> Drop for Shielded<T> {
    fn drop(&mut self) {
        if self.corrupted.load(Ordering::Acquire) {
            return;
        }
        // SAFETY: taken once, here, and never used again.
        let ports = unsafe { ManuallyDrop::take(&mut self.ports) };
        if catch_unwind(AssertUnwindSafe(move || drop(ports))).is_err() {
            self.corrupted.store(true, Ordering::Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_a_corruption_error_and_later_operations_are_refused() {
        // A flag of the test's own: the process's flag stays clear for the other tests.
        static CORRUPTED: AtomicBool = AtomicBool::new(false);
        let caught = shield_with(
            &CORRUPTED,
            || "a/out".into(),
            || -> Result<(), TransportError> { panic!("index out of bounds") },
        );
        match caught {
            Err(TransportError::Corrupted { service, detail }) => {
                assert_eq!(service, "a/out");
                assert!(detail.contains("index out of bounds"), "{detail}");
                assert!(detail.contains("shield.rs:"), "where it panicked: {detail}");
            }
            other => panic!("{other:?}"),
        }
        assert!(CORRUPTED.load(Ordering::Acquire));
        let ran = std::cell::Cell::new(false);
        let refused = shield_with(
            &CORRUPTED,
            || "b/out".into(),
            || {
                ran.set(true);
                Ok(())
            },
        );
        assert!(matches!(refused, Err(TransportError::Corrupted { .. })));
        assert!(!ran.get(), "nothing touches corrupted memory again");
        // Leaked, not dropped, once the memory is corrupted.
        struct Loud;
        impl Drop for Loud {
            fn drop(&mut self) {
                panic!("dropped");
            }
        }
        drop(Shielded {
            ports: ManuallyDrop::new(Loud),
            corrupted: &CORRUPTED,
        });
    }
}
