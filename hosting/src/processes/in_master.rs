//! The components a run of processes hosts in the orchestrator: the master steps each in
//! its place of the step's sequence and publishes its outputs on its service, as its
//! process would.

use transport::samples::{Op, Stage};

use super::super::{EndRequest, Fault, StepRequest};
use super::Processes;

impl Processes {
    /// Steps `locals[l]` with its inputs of the instant from `outputs` and publishes its
    /// outputs for the processes that read them (a failure too, so that none waits).
    pub(super) fn step_local(
        &mut self,
        l: usize,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let c = self.locals[l].index;
        let gathered = self.locals[l].gather(outputs);
        let (into, instant, time) = if self.is_continuous(c) {
            (next, request.step + 1, request.time + request.step_size)
        } else {
            (outputs, request.step, request.time)
        };
        let stepped =
            gathered.and_then(|()| self.locals[l].step(request, &mut into[c], &self.calls));
        match stepped {
            Ok((took, end)) => {
                self.compute[c].record(took);
                let ns = took.as_nanos().min(u64::MAX as u128) as u64;
                let (stage, time) = match &end {
                    Some(end) => (Stage::Ended, end.at),
                    None => (Stage::Step, time),
                };
                self.ended.extend(end);
                self.publish(c, stage, instant, time, ns, into)
                    .map_err(|f| vec![f])
            }
            Err(fault) => {
                let _ = self
                    .exchange
                    .publish(c, Stage::Failed, instant, time, 0, &[]);
                Err(vec![fault])
            }
        }
    }

    /// Publishes the outputs in `from[c]` of component `c`, which the master steps.
    pub(super) fn publish(
        &mut self,
        c: usize,
        stage: Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        from: &[Vec<f64>],
    ) -> Result<(), Fault> {
        self.exchange
            .publish(c, stage, instant, time, compute_ns, &from[c])
            .map_err(|e| self.master_fault(e.to_string()))
    }
}

impl Processes {
    /// Steps remote component `remotes[r]`: its inputs of the instant from `outputs` sent
    /// with the tick, its outputs awaited and published for the processes that read them
    /// (a failure too, so that none waits).
    pub(super) fn step_remote(
        &mut self,
        r: usize,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let remotes = self.remotes.as_mut().expect("a run with remote components");
        let c = remotes.component(r);
        let sent = remotes.gather(r, outputs).and_then(|()| {
            remotes.send(
                r,
                Op::Step,
                request.step,
                request.time,
                request.step_size,
                request.continuous,
            )
        });
        let (into, instant, time) = if self.is_continuous(c) {
            (next, request.step + 1, request.time + request.step_size)
        } else {
            (outputs, request.step, request.time)
        };
        let remotes = self.remotes.as_mut().expect("a run with remote components");
        let answer = sent.and_then(|()| remotes.receive(r, Stage::Step, instant, &mut into[c]));
        match answer {
            Ok(answer) => {
                self.compute[c].record_ns(answer.compute_ns);
                if let Some(reason) = answer.ended {
                    self.ended.push(EndRequest {
                        component: c,
                        at: answer.time,
                        reason,
                    });
                }
                self.publish(
                    c,
                    answer.stage,
                    instant,
                    answer.time,
                    answer.compute_ns,
                    into,
                )
                .map_err(|f| vec![f])
            }
            Err(fault) => {
                let _ = self
                    .exchange
                    .publish(c, Stage::Failed, instant, time, 0, &[]);
                Err(vec![fault])
            }
        }
    }

    /// Awaits remote component `remotes[r]`'s initial outputs (its tick was sent) and
    /// publishes them.
    pub(super) fn initialize_remote(
        &mut self,
        r: usize,
        t0: f64,
        outputs: &mut [Vec<f64>],
    ) -> Result<(), Fault> {
        let remotes = self.remotes.as_mut().expect("a run with remote components");
        let c = remotes.component(r);
        let answer = remotes.receive(r, Stage::Init, 0, &mut outputs[c])?;
        self.publish(c, Stage::Init, 0, t0, answer.compute_ns, outputs)
    }
}
