//! SIGINT, SIGTERM and SIGHUP to the orchestrator: remembered, and acted on by the master
//! loop, which stops at the end of the current step (or at once, when it is waiting for a
//! step that does not come), shuts the components down and flushes the log. A closed
//! terminal (SIGHUP) is a request to stop like the others. The component processes are in
//! their own process group, so a Ctrl-C at the terminal reaches the orchestrator alone.

use std::sync::atomic::{AtomicI32, Ordering};

use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};

static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// The signals that ask the orchestrator to stop.
const STOP_SIGNALS: [Signal; 3] = [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP];

/// Keeps the stop signals away from the calling thread, so that they reach the master's
/// thread and interrupt its waits there. Called first in every helper thread.
pub fn block_in_this_thread() {
    let mut set = SigSet::empty();
    for signal in STOP_SIGNALS {
        set.add(signal);
    }
    let _ = set.thread_block();
}

extern "C" fn remember(signal: i32) {
    RECEIVED.store(signal, Ordering::SeqCst);
}

/// Installs the handler for the stop signals, except one the orchestrator was started
/// with ignored (`nohup` ignores SIGHUP): that one stays ignored, as the caller meant.
pub fn install() {
    let action = SigAction::new(
        SigHandler::Handler(remember),
        SaFlags::empty(),
        SigSet::empty(),
    );
    for signal in STOP_SIGNALS {
        if ignored(signal) {
            continue;
        }
        // SAFETY: the handler only stores into an atomic, which is async-signal-safe.
        let _ = unsafe { sigaction(signal, &action) };
    }
}

/// Whether `signal`'s disposition is "ignore" (asked without changing it).
fn ignored(signal: Signal) -> bool {
    let mut current = std::mem::MaybeUninit::<nix::libc::sigaction>::zeroed();
    // SAFETY: a null new action only reads the disposition into `current`, which is
    // valid for writes.
    let read =
        unsafe { nix::libc::sigaction(signal as i32, std::ptr::null(), current.as_mut_ptr()) };
    // SAFETY: zero-initialised, and filled by sigaction when it succeeded.
    read == 0 && unsafe { current.assume_init() }.sa_sigaction == nix::libc::SIG_IGN
}

/// SIGPIPE to its default, like any Unix tool: a program whose output is piped to one
/// that stops reading (`orchestrator describe | head`) ends quietly instead of failing
/// its next write. Called first in `main`, before any thread starts.
pub fn default_sigpipe() {
    let default = SigAction::new(SigHandler::SigDfl, SaFlags::empty(), SigSet::empty());
    // SAFETY: the default disposition runs no handler of ours.
    let _ = unsafe { sigaction(Signal::SIGPIPE, &default) };
}

pub fn interrupted() -> bool {
    RECEIVED.load(Ordering::SeqCst) != 0
}

pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The signals of a crash: memory that is not what it should be (shared memory another
/// process altered, truncated or removed), an abort (a panic while unwinding), a bug.
const CRASH_SIGNALS: [Signal; 5] = [
    Signal::SIGSEGV,
    Signal::SIGBUS,
    Signal::SIGABRT,
    Signal::SIGILL,
    Signal::SIGFPE,
];

/// What the crash handler writes, made before the run starts (a handler may not
/// allocate): the summary file and, per signal of [`CRASH_SIGNALS`], the summary and the
/// line for stderr.
struct CrashNotes {
    fd: std::os::fd::RawFd,
    summaries: Vec<Vec<u8>>,
    lines: Vec<Vec<u8>>,
}

/// The notes of the run going on, if any (read by the handler without a lock: the
/// crashed thread may hold any lock).
static CRASH_ARMED: std::sync::atomic::AtomicPtr<CrashNotes> =
    std::sync::atomic::AtomicPtr::new(std::ptr::null_mut());

/// From now until [`disarm_crash_summary`], a crash of this process (SIGSEGV, SIGBUS,
/// SIGABRT, SIGILL, SIGFPE) writes `summary(signal name)` over the summary file `fd`
/// and `line(signal name)` to stderr, then ends the process with exit code 1: a run
/// whose shared memory was altered from outside ends as a named failure, not as a
/// summary that still says "running".
pub fn arm_crash_summary(
    fd: std::os::fd::RawFd,
    summary: impl Fn(&str) -> String,
    line: impl Fn(&str) -> String,
) {
    let notes = Box::new(CrashNotes {
        fd,
        summaries: CRASH_SIGNALS
            .iter()
            .map(|s| summary(s.as_str()).into_bytes())
            .collect(),
        lines: CRASH_SIGNALS
            .iter()
            .map(|s| (line(s.as_str()) + "\n").into_bytes())
            .collect(),
    });
    // Leaked on purpose while armed: the handler reads it without a lock.
    let previous = CRASH_ARMED.swap(Box::into_raw(notes), std::sync::atomic::Ordering::AcqRel);
    release(previous);
    let action = SigAction::new(
        SigHandler::Handler(crashed),
        SaFlags::SA_RESETHAND,
        SigSet::empty(),
    );
    for signal in CRASH_SIGNALS {
        // SAFETY: the handler makes only async-signal-safe system calls (pwrite,
        // ftruncate, write, _exit) on memory prepared before it was installed.
        let _ = unsafe { sigaction(signal, &action) };
    }
}

/// The run's summary is written: a crash from now on is no longer the run's.
pub fn disarm_crash_summary() {
    let previous = CRASH_ARMED.swap(std::ptr::null_mut(), std::sync::atomic::Ordering::AcqRel);
    release(previous);
    let default = SigAction::new(SigHandler::SigDfl, SaFlags::empty(), SigSet::empty());
    for signal in CRASH_SIGNALS {
        // SAFETY: restoring a signal's default disposition.
        let _ = unsafe { sigaction(signal, &default) };
    }
}

/// Frees notes no handler can reach any more.
fn release(notes: *mut CrashNotes) {
    if !notes.is_null() {
        // SAFETY: made by Box::into_raw in arm_crash_summary and swapped out of
        // CRASH_ARMED, so this is its only owner. (A handler running at this very moment
        // could still read it: leaked then rather than freed, on the crash path only.)
        drop(unsafe { Box::from_raw(notes) });
    }
}

extern "C" fn crashed(signal: i32) {
    let notes = CRASH_ARMED.swap(std::ptr::null_mut(), std::sync::atomic::Ordering::AcqRel);
    if !notes.is_null() {
        // SAFETY: set by arm_crash_summary and taken out of CRASH_ARMED by this handler
        // alone; never freed while armed.
        let notes = unsafe { &*notes };
        if let Some(i) = CRASH_SIGNALS.iter().position(|s| *s as i32 == signal) {
            let summary = &notes.summaries[i];
            // SAFETY: pwrite, ftruncate and write are async-signal-safe; the buffers
            // were made before the handler was installed and are not freed.
            unsafe {
                nix::libc::pwrite(notes.fd, summary.as_ptr().cast(), summary.len(), 0);
                nix::libc::ftruncate(notes.fd, summary.len() as nix::libc::off_t);
                let line = &notes.lines[i];
                nix::libc::write(2, line.as_ptr().cast(), line.len());
            }
        }
    }
    // SAFETY: _exit is async-signal-safe.
    unsafe { nix::libc::_exit(1) };
}
