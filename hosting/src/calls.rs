//! The component call in progress inside the orchestrator, as the master's thread notes
//! it, for the watchdog thread that ends a run whose call never returns.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A lifecycle call, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetUp,
    Initialize,
    Step,
    Terminate,
}

impl Call {
    pub fn as_str(self) -> &'static str {
        match self {
            Call::SetUp => "set-up",
            Call::Initialize => "Initialize",
            Call::Step => "Step",
            Call::Terminate => "Terminate",
        }
    }

    fn code(self) -> usize {
        self as usize
    }

    fn of(code: usize) -> Call {
        [Call::SetUp, Call::Initialize, Call::Step, Call::Terminate][code.min(3)]
    }
}

/// The component call in progress, if any, as the master's thread noted it: which
/// component, which call, at which step, since when. Read by the in-process watchdog.
pub struct Calls {
    epoch: Instant,
    /// Nanoseconds since `epoch` (at least 1) at which the call began; [`IDLE`] between
    /// calls, [`ABANDONED`] once the watchdog has taken the run over.
    started_ns: AtomicU64,
    component: AtomicUsize,
    call: AtomicUsize,
    step: AtomicU64,
}

const IDLE: u64 = 0;
const ABANDONED: u64 = u64::MAX;

/// A call in progress, as [`Calls::in_progress`] saw it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InCall {
    pub component: usize,
    pub call: Call,
    pub step: u64,
    /// How long it has been going.
    pub for_: Duration,
    started_ns: u64,
}

impl Default for Calls {
    fn default() -> Self {
        Calls {
            epoch: Instant::now(),
            started_ns: AtomicU64::new(IDLE),
            component: AtomicUsize::new(0),
            call: AtomicUsize::new(0),
            step: AtomicU64::new(0),
        }
    }
}

impl Calls {
    pub(crate) fn begin(&self, component: usize, call: Call, step: u64) {
        self.begin_at(component, call, step, Instant::now());
    }

    /// As [`Self::begin`], for a call whose start the caller read the clock for already.
    pub(crate) fn begin_at(&self, component: usize, call: Call, step: u64, at: Instant) {
        self.component.store(component, Ordering::Relaxed);
        self.call.store(call.code(), Ordering::Relaxed);
        self.step.store(step, Ordering::Relaxed);
        let since = at.saturating_duration_since(self.epoch).as_nanos().max(1) as u64;
        self.started_ns.store(since, Ordering::Release);
    }

    /// The call returned. If the watchdog took the run over meanwhile, this thread must
    /// not go on (the watchdog is writing the results and ends the process): it waits
    /// for that end.
    pub(crate) fn end(&self) {
        if self.started_ns.swap(IDLE, Ordering::AcqRel) == ABANDONED {
            loop {
                std::thread::park();
            }
        }
    }

    /// The call in progress, if there is one.
    pub fn in_progress(&self) -> Option<InCall> {
        let started_ns = self.started_ns.load(Ordering::Acquire);
        if started_ns == IDLE || started_ns == ABANDONED {
            return None;
        }
        let now = self.epoch.elapsed().as_nanos() as u64;
        Some(InCall {
            component: self.component.load(Ordering::Relaxed),
            call: Call::of(self.call.load(Ordering::Relaxed)),
            step: self.step.load(Ordering::Relaxed),
            for_: Duration::from_nanos(now.saturating_sub(started_ns)),
            started_ns,
        })
    }

    /// Takes the run over from the master's thread, stuck in `call`: true if that call
    /// had not returned yet (from then on the master's thread stops at its end). The
    /// caller then ends the run itself and the process with it.
    pub fn abandon(&self, call: &InCall) -> bool {
        self.started_ns
            .compare_exchange(
                call.started_ns,
                ABANDONED,
                Ordering::AcqRel,
                Ordering::Acquire,
            )
            .is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_is_seen_and_only_a_call_in_progress_can_be_abandoned() {
        let calls = Calls::default();
        assert!(calls.in_progress().is_none());
        calls.begin(2, Call::Step, 41);
        let seen = calls.in_progress().unwrap();
        assert_eq!((seen.component, seen.call, seen.step), (2, Call::Step, 41));
        calls.end();
        // That call returned: it cannot be abandoned any more, nor can none.
        assert!(!calls.abandon(&seen));
        assert!(calls.in_progress().is_none());
        calls.begin(0, Call::Initialize, 0);
        let stuck = calls.in_progress().unwrap();
        assert!(calls.abandon(&stuck));
        assert!(
            calls.in_progress().is_none(),
            "abandoned: nothing more to watch"
        );
    }
}
