//! Waiting for a step's wall-clock time without oversleeping, and the schedule of those
//! times. A relative `sleep` wakes up late by the time the kernel takes to notice its
//! timer plus the time between computing "how long" and falling asleep; an absolute
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` removes the second part; a short,
//! bounded spin after waking a little early removes most of the first.
//! `orchestrator bench --realtime` measures all three on the machine at hand.
//!
//! Every wait here is bounded: a spin never lasts more than [`SPIN_BUDGET_NS`] nor a
//! quarter of the step period, so that a paced run under `SCHED_FIFO` never holds a CPU
//! for long (a real-time spinner on a small machine starves everything else of its CPU,
//! the kernel threads included; the kernel's RT throttling is a last resort, not a plan).

use std::time::Duration;

use nix::sys::time::TimeSpec;
use nix::time::{clock_nanosleep, ClockId, ClockNanosleepFlags};

use crate::timing::StepTiming;
use scenario::{Overrun, Pacing, RunSettings};

/// How the master waits for a step's wall-clock time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WakeMethod {
    /// `std::thread::sleep` for the time left (relative): the naive way.
    Sleep,
    /// `clock_nanosleep` to the absolute deadline.
    Nanosleep,
    /// `clock_nanosleep` to [`SPIN_BUDGET_NS`] before the deadline, then a bounded spin
    /// on the clock (default).
    NanosleepSpin,
}

impl WakeMethod {
    pub const ALL: [WakeMethod; 3] = [
        WakeMethod::Sleep,
        WakeMethod::Nanosleep,
        WakeMethod::NanosleepSpin,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            WakeMethod::Sleep => "sleep",
            WakeMethod::Nanosleep => "nanosleep",
            WakeMethod::NanosleepSpin => "nanosleep+spin",
        }
    }
}

/// The method paced runs use: chosen from the measurement in docs/REALTIME.md ("Measured"):
/// on the 2-core VM an absolute nanosleep wakes about 55 µs late at p50 (the timer slack
/// and the VM's timer path), nanosleep + spin within a microsecond or two.
pub const DEFAULT_WAKE: WakeMethod = WakeMethod::NanosleepSpin;

/// How early the master wakes before a deadline to spin the rest [ns]: above the p99 of
/// an absolute nanosleep's lateness on the 2-core VM (measured with `bench --realtime`),
/// so that most wake-ups land before the deadline and the spin absorbs the difference.
pub const SPIN_BUDGET_NS: u64 = 100_000;

/// The longest single sleep [ns]: a long wait is cut into naps so that a signal asking
/// the run to stop is noticed within this time.
const NAP_NS: u64 = 10_000_000;

/// The timer slack asked for while pacing [ns]: Linux lets a normal thread's timers fire
/// up to 50 µs late by default so that wake-ups can be merged; a paced run wants 1 ns.
/// (Threads under a real-time policy get no slack anyway.)
const PACING_TIMER_SLACK_NS: u64 = 1;

/// Nanoseconds on `CLOCK_MONOTONIC` (the clock `Instant` reads, too).
pub fn now_ns() -> u64 {
    // CLOCK_MONOTONIC always exists on Linux.
    let ts = ClockId::CLOCK_MONOTONIC
        .now()
        .unwrap_or_else(|_| TimeSpec::new(0, 0));
    ts.tv_sec() as u64 * 1_000_000_000 + ts.tv_nsec() as u64
}

/// Asks the kernel to fire this thread's timers on time (see [`PACING_TIMER_SLACK_NS`]).
pub fn tighten_timer_slack() {
    let _ = nix::sys::prctl::set_timerslack(PACING_TIMER_SLACK_NS);
}

/// Sleeps until `CLOCK_MONOTONIC` reads `due_ns` (or a little later), in naps of at most
/// [`NAP_NS`]. Returns false when `interrupted` said to stop first.
fn nanosleep_until(due_ns: u64, interrupted: &dyn Fn() -> bool) -> bool {
    loop {
        if interrupted() {
            return false;
        }
        let now = now_ns();
        if now >= due_ns {
            return true;
        }
        let target = due_ns.min(now + NAP_NS);
        let ts = TimeSpec::new(
            (target / 1_000_000_000) as i64,
            (target % 1_000_000_000) as i64,
        );
        // An interruption (EINTR) goes round the loop, which checks `interrupted` first.
        let _ = clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        );
    }
}

/// Waits until `due_ns` by `method`, spinning at most `spin_ns` (see [`spin_for`]).
/// Returns false when a signal asked to stop first.
pub fn wait_until(
    due_ns: u64,
    method: WakeMethod,
    spin_ns: u64,
    interrupted: &dyn Fn() -> bool,
) -> bool {
    match method {
        WakeMethod::Sleep => loop {
            if interrupted() {
                return false;
            }
            let now = now_ns();
            if now >= due_ns {
                return true;
            }
            let nap = (due_ns - now).min(NAP_NS);
            std::thread::sleep(std::time::Duration::from_nanos(nap));
        },
        WakeMethod::Nanosleep => nanosleep_until(due_ns, interrupted),
        WakeMethod::NanosleepSpin => {
            if !nanosleep_until(due_ns.saturating_sub(spin_ns), interrupted) {
                return false;
            }
            // Bounded twice: by the deadline, and by the spin budget from here, whatever
            // the clock does.
            let spin_end = now_ns() + spin_ns;
            loop {
                let now = now_ns();
                if now >= due_ns || now >= spin_end {
                    return true;
                }
                std::hint::spin_loop();
            }
        }
    }
}

/// The spin for a step of `period_ns` of wall time: the budget, but never more than a
/// quarter of the period, so that a spinning master leaves most of its CPU to others.
pub fn spin_for(period_ns: f64) -> u64 {
    SPIN_BUDGET_NS.min((period_ns / 4.0) as u64)
}

/// The wall-clock time of each step of a paced run: `origin + (t_k − t_0) / factor`,
/// computed from the step counter, shifted by what re-basing after overruns added.
#[derive(Debug, Clone)]
pub struct Schedule {
    origin_ns: u64,
    /// Wall-clock nanoseconds per simulated second.
    ns_per_second: f64,
    start_time: f64,
    /// Added by [`Schedule::rebase`]: how far the schedule has slipped [ns].
    slipped_ns: u64,
    /// Added by [`Schedule::shift`]: how long the run was paused [ns].
    paused_ns: u64,
}

impl Schedule {
    pub fn new(origin_ns: u64, start_time: f64, factor: f64) -> Schedule {
        Schedule {
            origin_ns,
            ns_per_second: 1e9 / factor,
            start_time,
            slipped_ns: 0,
            paused_ns: 0,
        }
    }

    /// When the step that starts at simulated time `t` is due [ns, `CLOCK_MONOTONIC`].
    pub fn due(&self, t: f64) -> u64 {
        let offset = ((t - self.start_time) * self.ns_per_second).round();
        self.origin_ns + offset.max(0.0) as u64 + self.slipped_ns + self.paused_ns
    }

    /// Moves the rest of the schedule by a pause of `ns`: no deadline is missed for it,
    /// and it is no slip.
    pub fn shift(&mut self, ns: u64) {
        self.paused_ns += ns;
    }

    /// Moves the rest of the schedule so that the step starting at `t` is due `now_ns`
    /// (the `skip` catch-up rule: the time lost is given up, not made up in a burst).
    pub fn rebase(&mut self, t: f64, now_ns: u64) {
        let due = self.due(t);
        self.slipped_ns += now_ns.saturating_sub(due);
    }

    /// How far the schedule has slipped through re-basing [ns].
    pub fn slipped_ns(&self) -> u64 {
        self.slipped_ns
    }
}

/// The master's side of pacing: the schedule, how it waits, and the overrun rule.
pub struct Pacer {
    schedule: Schedule,
    origin_ns: u64,
    method: WakeMethod,
    spin_ns: u64,
    overrun: Overrun,
}

impl Pacer {
    pub fn new(run: &RunSettings, p: Pacing) -> Pacer {
        tighten_timer_slack();
        let origin_ns = now_ns();
        let period_ns = run.step_size / p.factor * 1e9;
        Pacer {
            schedule: Schedule::new(origin_ns, run.start_time, p.factor),
            origin_ns,
            method: DEFAULT_WAKE,
            spin_ns: spin_for(period_ns),
            overrun: p.overrun,
        }
    }

    /// Waits for the step that starts at `t`; how late it starts [ns], or none when a
    /// signal asked to stop.
    pub fn start(&mut self, t: f64, interrupted: &dyn Fn() -> bool) -> Option<u64> {
        let due = self.schedule.due(t);
        if !wait_until(due, self.method, self.spin_ns, interrupted) {
            return None;
        }
        Some(now_ns().saturating_sub(due))
    }

    /// After step `k` (ending at `next`) ran: its timing against the deadline (the next
    /// step's due time); under `skip`, a missed deadline re-bases the schedule at now.
    pub fn finish(
        &mut self,
        k: u64,
        next: f64,
        start_jitter_ns: u64,
        exchange: Duration,
    ) -> StepTiming {
        let deadline = self.schedule.due(next);
        let now = now_ns();
        let slack_ns = deadline as i64 - now as i64;
        if slack_ns < 0 && self.overrun == Overrun::Skip {
            self.schedule.rebase(next, now);
        }
        StepTiming {
            slack_ns,
            step: k,
            start_jitter_ns,
            exchange_ns: u64::try_from(exchange.as_nanos()).unwrap_or(u64::MAX),
        }
    }

    /// The run was paused for `pause`: the schedule goes on from now.
    pub fn paused(&mut self, pause: Duration) {
        self.schedule
            .shift(u64::try_from(pause.as_nanos()).unwrap_or(u64::MAX));
    }

    pub fn overrun(&self) -> Overrun {
        self.overrun
    }

    /// How far the schedule has slipped through `skip` re-basing [ns].
    pub fn slipped_ns(&self) -> u64 {
        self.schedule.slipped_ns()
    }

    /// How long after pacing began the step that starts at `t` is due [ns].
    pub fn offset_of(&self, t: f64) -> u64 {
        self.schedule.due(t) - self.origin_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_comes_from_the_step_time() {
        let s = Schedule::new(1_000, 0.0, 2.0);
        assert_eq!(s.due(0.0), 1_000);
        assert_eq!(s.due(1.0), 1_000 + 500_000_000);
        assert_eq!(s.due(0.001), 1_000 + 500_000);
    }

    #[test]
    fn rebasing_moves_every_later_step() {
        let mut s = Schedule::new(0, 0.0, 1.0);
        s.rebase(0.002, 2_300_000);
        assert_eq!(s.due(0.002), 2_300_000);
        assert_eq!(s.due(0.003), 3_300_000);
        assert_eq!(s.slipped_ns(), 300_000);
        // A step on time moves nothing.
        s.rebase(0.003, 3_000_000);
        assert_eq!(s.slipped_ns(), 300_000);
    }

    #[test]
    fn a_pause_moves_every_later_step_and_is_no_slip() {
        let mut s = Schedule::new(0, 0.0, 1.0);
        s.shift(5_000_000);
        assert_eq!(s.due(0.001), 6_000_000);
        assert_eq!(s.slipped_ns(), 0);
    }

    #[test]
    fn the_spin_is_bounded_by_the_period() {
        assert_eq!(spin_for(1e6), SPIN_BUDGET_NS.min(250_000));
        assert_eq!(spin_for(40_000.0), 10_000);
        assert_eq!(spin_for(0.0), 0);
    }

    #[test]
    fn every_method_waits_until_the_deadline_and_stops_when_asked() {
        for method in WakeMethod::ALL {
            let due = now_ns() + 2_000_000;
            assert!(wait_until(due, method, 100_000, &|| false));
            assert!(now_ns() >= due, "{method:?} woke early");
            let far = now_ns() + 60_000_000_000;
            assert!(!wait_until(far, method, 100_000, &|| true));
        }
    }
}
