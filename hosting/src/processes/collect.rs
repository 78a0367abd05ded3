//! Waiting for what the processes owe the master: their handshake, the samples of a
//! step, and naming those that fail, die or are late, in the order a reader wants them.

use std::path::Path;
use std::time::{Duration, Instant};

use transport::samples::{Stage, StatusKind};
use transport::wiring::Wiring;
use transport::Spell;

use super::super::late::{process_detail, seconds, timeout_detail, ProcessLoad};
use super::super::watchdog::TICK;
use super::super::{EndRequest, Fault, FaultKind};
use super::os::describe_exit;
use super::Processes;

/// After a first failure in a step, how long the master still collects the others'.
const FAILURE_GRACE: Duration = Duration::from_millis(20);

impl Processes {
    /// `faults` in the order a reader wants them (see [`ordered`]).
    pub(super) fn in_order(&self, faults: Vec<Fault>) -> Result<(), Vec<Fault>> {
        ordered(&self.wiring, faults)
    }

    /// Waits for the unasked `Ready` of every component, checking its fingerprint.
    pub(super) fn await_ready(&mut self, timeout: Duration) -> Result<(), Vec<Fault>> {
        let mut waiting: Vec<usize> = self.processes.iter().map(|p| p.index).collect();
        let mut faults = Vec::new();
        let deadline = Instant::now() + timeout;
        let mut spell = Spell::new(self.strategy);
        self.watchdog.waiting();
        while !waiting.is_empty() {
            let mut i = 0;
            while i < waiting.len() {
                let c = waiting[i];
                match self.exchange.take_status(c) {
                    Ok(None) => i += 1,
                    Ok(Some(status)) => {
                        waiting.swap_remove(i);
                        if status.kind != StatusKind::Ready {
                            faults.push(self.fault(
                                c,
                                FaultKind::Transport,
                                format!(
                                    "said {:?} where Ready was expected: {}",
                                    status.kind, status.message
                                ),
                            ));
                        } else if status.fingerprint != self.process(c).fingerprint {
                            faults.push(self.fault(c, FaultKind::Transport, "its model description differs from the orchestrator's (built from other code?)".into()));
                        }
                    }
                    Err(e) => {
                        waiting.swap_remove(i);
                        faults.push(self.fault(c, FaultKind::Transport, e.to_string()));
                    }
                }
            }
            if waiting.is_empty() {
                break;
            }
            self.take_deaths(&mut waiting, &mut faults);
            if crate::signals::interrupted() {
                faults.push(interrupted_fault());
                break;
            }
            if Instant::now() >= deadline {
                for &c in &waiting {
                    let pid = self.process(c).child.id();
                    // It started within the wait: all it did, it did while waited for.
                    let during = Some((ProcessLoad::of(pid), timeout));
                    let detail = format!(
                        "did not connect within the start-up timeout of {} s ({})",
                        seconds(timeout),
                        process_detail(pid, during)
                    );
                    faults.push(self.fault(c, FaultKind::TimedOut, detail));
                }
                break;
            }
            if let Err(e) = self.exchange.wait(&mut spell) {
                faults.push(self.master_fault(e.to_string()));
                break;
            }
        }
        self.watchdog.done();
        ordered(&self.wiring, faults)
    }

    /// Reaps the processes that ended (when the watchdog saw one end) and names those
    /// among `waiting` that did, whenever they ended.
    pub(super) fn take_deaths(&mut self, waiting: &mut Vec<usize>, faults: &mut Vec<Fault>) {
        if self.watchdog.take_child_ended() {
            for p in &mut self.processes {
                if p.exit.is_none() {
                    if let Ok(Some(status)) = p.child.try_wait() {
                        p.exit = Some(status);
                    }
                }
            }
        }
        waiting.retain(|&c| match self.death(c) {
            Some(fault) => {
                faults.push(fault);
                false
            }
            None => true,
        });
    }

    /// A fault naming how component `c`'s process ended, if it has one and it did.
    pub(super) fn death(&self, c: usize) -> Option<Fault> {
        let p = &self.processes[self.process_of[c]?];
        let status = p.exit?;
        Some(Fault {
            component: p.name.clone(),
            kind: FaultKind::Died,
            detail: format!(
                "its process (pid {}, {}) {}{}",
                p.child.id(),
                p.kind_label,
                describe_exit(status),
                stderr_tail(&p.stderr_path)
            ),
        })
    }

    /// Collects the sample each component in `expected` owes: `(component, stage,
    /// instant, into next)`. Returns every failure found.
    pub(super) fn collect(
        &mut self,
        expected: &[(usize, Stage, u64, bool)],
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
        what: &str,
        wait_first: bool,
    ) -> Result<(), Vec<Fault>> {
        let started = Instant::now();
        // A late component is named at its timeout, whatever it was doing: a hung one
        // never gets more, and one the machine did not schedule is named as such.
        let deadline = started + self.step_timeout;
        let mut waiting: Vec<usize> = (0..expected.len()).collect();
        let mut faults: Vec<Fault> = Vec::new();
        let mut first_fault: Option<Instant> = None;
        // Per late component, its use of the machine when it was first late.
        let mut when_late: Vec<Option<(ProcessLoad, Instant)>> =
            vec![None; self.wiring.components.len()];
        let mut last_nudge = started;
        let mut spell = Spell::new(self.strategy);
        self.watchdog.waiting();
        if wait_first {
            // Nothing of the step can be here yet: the last of it wakes the master.
            if let Err(e) = self.exchange.wait(&mut spell) {
                self.watchdog.done();
                return Err(vec![self.master_fault(e.to_string())]);
            }
        }
        loop {
            let mut i = 0;
            while i < waiting.len() {
                let (c, stage, instant, into_next) = expected[waiting[i]];
                match self.exchange.take_output(c, &mut self.scratch[c]) {
                    Ok(None) => i += 1,
                    Ok(Some(sample)) if sample.stage == Stage::Failed => {
                        waiting.swap_remove(i);
                        faults.push(self.failure(c, sample.instant));
                    }
                    Ok(Some(sample))
                        if sample.instant == instant
                            && (sample.stage == stage
                                || (stage == Stage::Step && sample.stage == Stage::Ended)) =>
                    {
                        waiting.swap_remove(i);
                        if sample.stage == Stage::Ended {
                            let reason = self.end_reason(c);
                            self.ended.push(EndRequest {
                                component: c,
                                at: sample.time,
                                reason,
                            });
                        }
                        let target = if into_next {
                            &mut next[c]
                        } else {
                            &mut outputs[c]
                        };
                        target.copy_from_slice(&self.scratch[c]);
                        self.compute[c].record_ns(sample.compute_ns);
                        spell.reset();
                    }
                    Ok(Some(sample)) => {
                        waiting.swap_remove(i);
                        let detail = format!(
                            "sent {:?} for instant {} where {stage:?} for instant {instant} was due",
                            sample.stage, sample.instant
                        );
                        faults.push(self.fault(c, FaultKind::Transport, detail));
                    }
                    Err(e) => {
                        waiting.swap_remove(i);
                        let detail =
                            format!("{e} (its outputs: {})", self.output_names[c].join(", "));
                        faults.push(self.fault(c, FaultKind::Transport, detail));
                    }
                }
            }
            if waiting.is_empty() {
                break;
            }
            let mut waiting_components: Vec<usize> =
                waiting.iter().map(|&w| expected[w].0).collect();
            let before = waiting_components.len();
            self.take_deaths(&mut waiting_components, &mut faults);
            if waiting_components.len() != before {
                waiting.retain(|&w| waiting_components.contains(&expected[w].0));
            }
            if !faults.is_empty() {
                // The others of the step may fail too: a short grace to name them all.
                let since = *first_fault.get_or_insert_with(Instant::now);
                if waiting.is_empty() || since.elapsed() >= FAILURE_GRACE {
                    break;
                }
            }
            if crate::signals::interrupted() {
                faults.push(interrupted_fault());
                break;
            }
            let now = Instant::now();
            if now >= deadline {
                faults.extend(self.timed_out(&waiting_components, what, now - started, &when_late));
                break;
            }
            // Late: remember how the late ones use the machine, and nudge them in case a
            // wake-up went astray.
            if now - last_nudge >= TICK {
                last_nudge = now;
                for &c in &waiting_components {
                    let pid = self.process(c).child.id();
                    when_late[c].get_or_insert_with(|| (ProcessLoad::of(pid), Instant::now()));
                    let _ = self.exchange.wake(c);
                }
            }
            if let Err(e) = self.exchange.wait(&mut spell) {
                faults.push(self.master_fault(e.to_string()));
                break;
            }
        }
        self.watchdog.done();
        ordered(&self.wiring, faults)
    }

    /// The faults of the components still `late` at the step's timeout, `waited` after it
    /// began: each marked hung (shutdown kills it), with what its process did meanwhile;
    /// one that waits for another late one says so (and [`ordered`] names it after).
    pub(super) fn timed_out(
        &mut self,
        late: &[usize],
        what: &str,
        waited: Duration,
        when_late: &[Option<(ProcessLoad, Instant)>],
    ) -> Vec<Fault> {
        let mut faults = Vec::new();
        for &c in late {
            let pid = self.process(c).child.id();
            self.process_mut(c).hung = true;
            let during = when_late[c]
                .map(|(load, since)| (ProcessLoad::of(pid).since(&load), since.elapsed()));
            let mut detail = timeout_detail(what, waited, pid, during);
            let holders: Vec<String> = holders_up(&self.wiring, c, late)
                .map(|b| format!("'{}'", self.wiring.components[b].name))
                .collect();
            if !holders.is_empty() {
                detail.push_str(&format!(
                    "; it waits for {}, late too",
                    holders.join(" and ")
                ));
            }
            faults.push(self.fault(c, FaultKind::TimedOut, detail));
        }
        faults
    }

    /// Why component `c` asks to end the simulation: its status report, published before
    /// its `Ended` sample, says so.
    pub(super) fn end_reason(&mut self, c: usize) -> String {
        let mut reason = None;
        while let Ok(Some(status)) = self.exchange.take_status(c) {
            if status.kind == StatusKind::EndRequested {
                reason = Some(status.message);
            }
        }
        reason.unwrap_or_else(|| "it asked to end the simulation".to_string())
    }

    /// The fault of a component that published a failed step: its status report says why.
    pub(super) fn failure(&mut self, c: usize, instant: u64) -> Fault {
        // The report is published before the failed sample, so it is here.
        let mut message = None;
        while let Ok(Some(status)) = self.exchange.take_status(c) {
            if status.kind == StatusKind::Failed {
                message = Some(status.message);
            }
        }
        let mut detail = message.unwrap_or_else(|| format!("failed at instant {instant}"));
        // A corrupt sample a component refused: say which signals it carried.
        let name = |p: usize| self.wiring.components[p].name.as_str();
        if let Some(producer) = (0..self.wiring.components.len())
            .find(|&p| detail.contains(&format!("'{}/out'", name(p))))
        {
            detail.push_str(&format!(
                " (the outputs of '{}': {})",
                name(producer),
                self.output_names[producer].join(", ")
            ));
        }
        self.fault(c, FaultKind::Failed, detail)
    }
}

fn interrupted_fault() -> Fault {
    Fault {
        component: "orchestrator".into(),
        kind: FaultKind::Interrupted,
        detail: "a signal asked to stop".into(),
    }
}

/// The components among `late` that hold `c` up within a step: those it reads or follows
/// that come before it in the step's sequence (a producer that comes after it delivered
/// what `c` reads before the step began).
fn holders_up<'a>(
    wiring: &'a Wiring,
    c: usize,
    late: &'a [usize],
) -> impl Iterator<Item = usize> + 'a {
    let position = wiring.sequence_position(c);
    wiring.components[c]
        .upstream()
        .into_iter()
        .filter_map(|name| wiring.index(name))
        .filter(move |b| late.contains(b) && wiring.sequence_position(*b) < position)
}

/// The faults of a wait in the order a reader wants them: the orchestrator's first, then
/// the components in the order of a step, except that a timed-out component that only
/// waited for another timed-out one comes after the one that held it up.
pub(super) fn ordered(wiring: &Wiring, mut faults: Vec<Fault>) -> Result<(), Vec<Fault>> {
    let timed_out: Vec<usize> = faults
        .iter()
        .filter(|f| f.kind == FaultKind::TimedOut)
        .filter_map(|f| wiring.index(&f.component))
        .collect();
    let key = |f: &Fault| match wiring.index(&f.component) {
        None => (false, 0),
        Some(c) => {
            let held_up =
                f.kind == FaultKind::TimedOut && holders_up(wiring, c, &timed_out).next().is_some();
            (held_up, 1 + wiring.sequence_position(c))
        }
    };
    faults.sort_by_key(key);
    faults.dedup();
    if faults.is_empty() {
        Ok(())
    } else {
        Err(faults)
    }
}

fn stderr_tail(path: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(path) else {
        return String::new();
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return String::new();
    }
    let tail = &lines[lines.len().saturating_sub(3)..];
    format!("; its stderr ends: {}", tail.join(" | "))
}
