//! Verdicts evaluated as the run goes: an observer that sees every step the master
//! observes and keeps only what its verdicts need. Everything streams in constant memory
//! per verdict, except the windows a config asks for — a moving average or a rate over
//! `n` steps keeps `n` samples, and a settling time to the final value keeps its window —
//! whose size the config check bounds ([`MAX_BUFFERED_SAMPLES`]). A run of 10⁸ steps costs
//! the verdicts no more memory than one of 10³.
//!
//! What a check computes and says is its own (`scenario::verdict::checks`); the observer keeps each
//! verdict's window and condition, and judges the statistic against the bounds.
//!
//! [`MAX_BUFFERED_SAMPLES`]: scenario::verdict::spec::MAX_BUFFERED_SAMPLES

use std::sync::Arc;

use super::live::{Board, EarlyFailure, Known};
use super::outcome::{Outcome, Status};
use master::{time_text, ObserverError, StepObserver};
use scenario::verdict::checks::{time_tolerance, Found, Report, Sample, Statistic};
use scenario::verdict::spec::{DisplayUnit, Quantity};
use scenario::verdict::VerdictSpec;

/// How the run ended, for the verdicts that need data it may not have produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    /// Whether every planned step was observed.
    pub completed: bool,
    /// The planned end `t_N` [s].
    pub planned_end: f64,
}

/// A verdict observer that publishes to a [`Board`] looks at what it knows every this
/// many steps: a check's message is formatted to judge it, too dear for every step.
pub const PROBE_EVERY: u64 = 16;

/// The observer: every verdict of a scenario and its running state.
pub struct VerdictObserver {
    running: Vec<Running>,
    /// The last instant observed.
    last_time: Option<f64>,
    /// Where the results known before the end go (a live view), if anywhere.
    board: Option<Arc<Board>>,
    since_probe: u64,
}

struct Running {
    spec: VerdictSpec,
    state: Box<dyn Statistic>,
    /// The window's first sample time.
    first_time: Option<f64>,
    /// Put on the board already.
    settled: bool,
}

impl VerdictObserver {
    pub fn new(specs: &[VerdictSpec]) -> Self {
        VerdictObserver {
            running: specs
                .iter()
                .map(|spec| Running {
                    state: spec.check.start(),
                    spec: spec.clone(),
                    first_time: None,
                    settled: false,
                })
                .collect(),
            last_time: None,
            board: None,
            since_probe: 0,
        }
    }

    /// Puts each verdict's result on `board` as soon as it is known (see
    /// [`super::live`]); the results at the end are the same as without.
    pub fn publishing(mut self, board: Arc<Board>) -> Self {
        self.board = Some(board);
        self
    }

    /// Puts on the board what became known by `step`.
    pub fn probe(&mut self, step: u64) {
        let (Some(board), Some(last)) = (&self.board, self.last_time) else {
            return;
        };
        for (index, r) in self.running.iter_mut().enumerate() {
            if r.settled {
                continue;
            }
            if let Some(outcome) = r.known_early(last) {
                r.settled = true;
                board.settle(
                    index,
                    Known {
                        outcome,
                        step,
                        time: last,
                    },
                );
            }
        }
    }

    pub fn is_empty(&self) -> bool {
        self.running.is_empty()
    }

    /// Sees the signals of one instant.
    pub fn sample(&mut self, time: f64, outputs: &[Vec<f64>]) {
        self.last_time = Some(time);
        for r in &mut self.running {
            if !in_window(&r.spec, time) {
                continue;
            }
            if r.first_time.is_none() {
                r.first_time = Some(time);
            }
            let gated = r.spec.when.as_ref().is_none_or(|c| c.holds(outputs));
            let value = r.spec.quantity.as_ref().map_or(0.0, |q| q.value(outputs));
            r.state.sample(&Sample {
                time,
                value,
                outputs,
                gated,
            });
        }
    }

    /// Every verdict's outcome, in the order of the specs.
    pub fn finish(self, end: RunEnd) -> Vec<Outcome> {
        let last = self.last_time;
        self.running
            .into_iter()
            .map(|r| {
                let reason = r.spec.expect_failure.clone();
                r.finish(last, end).expecting(reason.as_deref())
            })
            .collect()
    }
}

impl StepObserver for VerdictObserver {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        self.sample(time, outputs);
        if self.board.is_some() {
            self.since_probe += 1;
            if self.since_probe >= PROBE_EVERY {
                self.since_probe = 0;
                self.probe(step);
            }
        }
        Ok(())
    }
}

/// Whether time `t` lies in the window a verdict looks at.
fn in_window(spec: &VerdictSpec, t: f64) -> bool {
    spec.from.is_none_or(|f| t >= f - time_tolerance(f))
        && spec.until.is_none_or(|u| t <= u + time_tolerance(u))
}

impl Running {
    fn finish(self, last: Option<f64>, end: RunEnd) -> Outcome {
        if let Some(reason) = self.missing_data(last, end) {
            // Failed for good before the data ran out: no later sample could undo it.
            if let Some(mut failed) = last.and_then(|l| self.failed_for_good(l)) {
                failed.message = format!(
                    "{}; known before its data ran out: {reason}",
                    failed.message
                );
                return failed;
            }
            let mut outcome = self.empty_outcome();
            outcome.message = reason;
            return outcome;
        }
        self.judged(last)
    }

    /// The result, if it is known at `last` before the run's end (see [`super::live`]),
    /// with what the scenario expects of it.
    fn known_early(&self, last: f64) -> Option<Outcome> {
        let spec = &self.spec;
        let expecting = |o: Outcome| o.expecting(spec.expect_failure.as_deref());
        let complete = self.state.decided()
            || spec
                .needs_until()
                .is_some_and(|u| last >= u - time_tolerance(u));
        if complete {
            return Some(expecting(self.judged(Some(last))));
        }
        self.failed_for_good(last).map(expecting)
    }

    /// The verdict's failure at `last`, if no later sample can undo it ([`EarlyFailure`]).
    fn failed_for_good(&self, last: f64) -> Option<Outcome> {
        let spec = &self.spec;
        let early = EarlyFailure::of(spec)?;
        let outcome = self.judged(Some(last));
        let failed = outcome.status == Status::Fail
            && match early {
                EarlyFailure::AboveMax => outcome
                    .value
                    .zip(spec.max)
                    .is_some_and(|(v, max)| v.is_nan() || v > max),
                EarlyFailure::BelowMin => outcome
                    .value
                    .zip(spec.min)
                    .is_some_and(|(v, min)| v.is_nan() || v < min),
                EarlyFailure::LeavesBand => true,
            };
        failed.then_some(outcome)
    }

    /// Nothing known yet: not evaluated, no value.
    fn empty_outcome(&self) -> Outcome {
        let spec = &self.spec;
        Outcome {
            name: spec.name.clone(),
            description: spec.description.clone(),
            check: spec.check.name().to_string(),
            signal: spec
                .quantity
                .as_ref()
                .map_or_else(String::new, |q| q.name.clone()),
            status: Status::NotEvaluated,
            value: None,
            unit: spec.unit.clone(),
            shown: String::new(),
            time: None,
            min: spec.min,
            max: spec.max,
            limit: spec.limit_text(),
            message: String::new(),
            expect: Default::default(),
            reason: None,
            as_expected: true,
        }
    }

    /// What the samples so far give, judged against the bounds.
    fn judged(&self, last: Option<f64>) -> Outcome {
        let spec = &self.spec;
        let mut outcome = self.empty_outcome();
        let found = self.found(last);
        outcome.value = found.value;
        outcome.time = found.time;
        if let Some(v) = found.value {
            outcome.shown = spec.display.show(v);
        }
        if let Some(shown) = &found.shown {
            outcome.shown = shown.clone();
        }
        if let Some(reason) = found.nothing {
            outcome.message = reason;
            return outcome;
        }
        if let Some(reason) = found.failure {
            outcome.status = Status::Fail;
            outcome.message = reason;
            return outcome;
        }
        let Some(value) = found.value else {
            // A statistic without a value that passes: a time to collision that never
            // closes in, say.
            outcome.status = if spec.max.is_some() {
                Status::Fail
            } else if spec.is_bounded() {
                Status::Pass
            } else {
                Status::Measured
            };
            outcome.message = found.text;
            return outcome;
        };
        let (status, judgement) = judge(spec, value);
        outcome.status = status;
        outcome.message = match judgement {
            Some(j) => format!("{}: {j}", found.text),
            None => found.text,
        };
        outcome
    }

    /// Why the verdict cannot be evaluated with the data the run produced, if it cannot.
    fn missing_data(&self, last: Option<f64>, end: RunEnd) -> Option<String> {
        let spec = &self.spec;
        // Events that have all happened need nothing more.
        if self.state.decided() {
            return None;
        }
        let Some(last) = last else {
            return Some("the run stopped before its first step".into());
        };
        let ended = if end.completed {
            format!("the run ends at {} s", time_text(end.planned_end))
        } else {
            format!("the run stopped at {} s", time_text(last))
        };
        match spec.needs_until() {
            Some(t) if last < t - time_tolerance(t) => {
                Some(format!("needs data up to {} s; {ended}", time_text(t)))
            }
            None if !end.completed => Some(format!("needs data up to the run's end; {ended}")),
            _ => None,
        }
    }

    fn found(&self, last: Option<f64>) -> Found {
        let spec = &self.spec;
        let report = Report {
            display: &spec.display,
            quantity: spec.quantity.as_ref(),
            step_size: spec.step_size,
            name: spec
                .quantity
                .as_ref()
                .map_or_else(String::new, |q| q.name.clone()),
            window: self.window_text(last),
            gate: spec.when.as_ref().map_or_else(String::new, |c| {
                format!(" while {}", condition_text(&c.quantity, c.min, c.max))
            }),
            first_time: self.first_time,
        };
        self.state.found(&report)
    }

    /// ` from 5 s to 10 s`, as far as the window was given or observed.
    fn window_text(&self, last: Option<f64>) -> String {
        let spec = &self.spec;
        match (spec.from, spec.until) {
            (None, None) => String::new(),
            (Some(f), None) => format!(
                " from {} s{}",
                time_text(f),
                last.map_or_else(String::new, |l| format!(" to {} s", time_text(l)))
            ),
            (None, Some(u)) => format!(" until {} s", time_text(u)),
            (Some(f), Some(u)) => format!(" from {} s to {} s", time_text(f), time_text(u)),
        }
    }
}

/// `scc.mode in [1, 1]`, `plant.v >= 1 m/s`.
fn condition_text(q: &Quantity, min: Option<f64>, max: Option<f64>) -> String {
    let show = |x: f64| DisplayUnit::si(&q.unit).show(x);
    match (min, max) {
        (Some(a), Some(b)) if a == b => format!("{} = {}", q.name, show(a)),
        (Some(a), Some(b)) => format!("{} in [{}, {}]", q.name, show(a), show(b)),
        (Some(a), None) => format!("{} >= {}", q.name, show(a)),
        (None, Some(b)) => format!("{} <= {}", q.name, show(b)),
        (None, None) => q.name.clone(),
    }
}

/// Whether `value` is within the bounds, and what to say when it is not.
fn judge(spec: &VerdictSpec, value: f64) -> (Status, Option<String>) {
    if spec.check.band().is_some() {
        return (Status::Pass, None);
    }
    let show = |x: f64| spec.display.show(x);
    if let Some(min) = spec.min {
        if value.is_nan() || value < min {
            return (Status::Fail, Some(format!("below {}", show(min))));
        }
    }
    if let Some(max) = spec.max {
        if value.is_nan() || value > max {
            return (Status::Fail, Some(format!("above {}", show(max))));
        }
    }
    if spec.is_bounded() {
        (Status::Pass, None)
    } else {
        (Status::Measured, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::verdict::checks::at::At;
    use scenario::verdict::checks::at_event::AtEvent;
    use scenario::verdict::checks::count::Count;
    use scenario::verdict::checks::extreme::{Extreme, Which};
    use scenario::verdict::checks::final_value::Final;
    use scenario::verdict::checks::gap::Gap;
    use scenario::verdict::checks::overshoot::Overshoot;
    use scenario::verdict::checks::rate::{Direction, Rate};
    use scenario::verdict::checks::settling_time::SettlingTime;
    use scenario::verdict::checks::within::Within;
    use scenario::verdict::checks::Check;
    use scenario::verdict::spec::{Event, Source, Target, Tolerance};

    const H: f64 = 0.01;

    /// A signal with some wiggle: x(t) = sin(3t) + 0.3 sin(17t + 1) + t/10.
    fn signal(t: f64) -> f64 {
        (3.0 * t).sin() + 0.3 * (17.0 * t + 1.0).sin() + t / 10.0
    }

    fn spec(check: impl Check + 'static, from: Option<f64>, until: Option<f64>) -> VerdictSpec {
        VerdictSpec {
            name: "v".into(),
            description: None,
            expect_failure: None,
            check: Box::new(check),
            quantity: Some(Quantity {
                name: "c.x".into(),
                source: Source::Output {
                    component: 0,
                    output: 0,
                },
                reference: None,
                unit: "m".into(),
            }),
            from,
            until,
            when: None,
            min: None,
            max: None,
            unit: "m".into(),
            display: DisplayUnit::si("m"),
            step_size: H,
        }
    }

    /// Runs `specs` over the signal for `steps` steps; also returns the samples.
    fn evaluate(
        specs: &[VerdictSpec],
        steps: u64,
        completed: bool,
    ) -> (Vec<Outcome>, Vec<(f64, f64)>) {
        let mut observer = VerdictObserver::new(specs);
        let mut samples = Vec::new();
        for k in 0..=steps {
            let t = k as f64 * H;
            let x = signal(t);
            samples.push((t, x));
            observer.sample(t, &[vec![x]]);
        }
        let outcomes = observer.finish(RunEnd {
            completed,
            planned_end: 10.0,
        });
        (outcomes, samples)
    }

    fn window(samples: &[(f64, f64)], from: f64, until: f64) -> Vec<(f64, f64)> {
        samples
            .iter()
            .copied()
            .filter(|(t, _)| *t >= from - 1e-9 && *t <= until + 1e-9)
            .collect()
    }

    #[test]
    fn streamed_statistics_equal_those_of_the_whole_series() {
        let specs = [
            spec(
                Extreme {
                    which: Which::Min,
                    average: 1,
                },
                Some(1.0),
                Some(7.0),
            ),
            spec(
                Extreme {
                    which: Which::Max,
                    average: 1,
                },
                Some(1.0),
                Some(7.0),
            ),
            spec(
                Extreme {
                    which: Which::AbsMax,
                    average: 1,
                },
                None,
                None,
            ),
            spec(
                Extreme {
                    which: Which::Min,
                    average: 50,
                },
                Some(2.0),
                None,
            ),
            spec(
                Rate {
                    samples: 20,
                    direction: Direction::Falling,
                },
                Some(1.0),
                Some(9.0),
            ),
            spec(Count { level: Some(0.5) }, None, None),
            spec(At { time: 3.333 }, None, None),
            spec(Final, None, None),
        ];
        let (outcomes, samples) = evaluate(&specs, 1000, true);
        let w = window(&samples, 1.0, 7.0);
        let min = w.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
        let max = w.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
        let abs_max = samples.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
        assert_eq!(outcomes[0].value, Some(min));
        assert_eq!(outcomes[1].value, Some(max));
        assert_eq!(outcomes[2].value, Some(abs_max));
        let w = window(&samples, 2.0, 10.0);
        let averages: Vec<f64> = w
            .windows(50)
            .map(|s| s.iter().map(|x| x.1).sum::<f64>() / 50.0)
            .collect();
        let smallest = averages.iter().copied().fold(f64::INFINITY, f64::min);
        let streamed = outcomes[3].value.unwrap();
        assert!((streamed - smallest).abs() < 1e-12, "{streamed} {smallest}");
        let w = window(&samples, 1.0, 9.0);
        let fall = w
            .windows(21)
            .map(|s| -(s[20].1 - s[0].1) / (s[20].0 - s[0].0))
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(outcomes[4].value, Some(fall));
        let sides: Vec<bool> = samples.iter().map(|s| s.1 > 0.5).collect();
        let crossings = sides.windows(2).filter(|p| p[0] != p[1]).count();
        assert_eq!(outcomes[5].value, Some(crossings as f64));
        let (k, f) = (333, 0.3);
        let expected = samples[k].1 + f * (samples[k + 1].1 - samples[k].1);
        assert!((outcomes[6].value.unwrap() - expected).abs() < 1e-9);
        assert_eq!(outcomes[7].value, Some(samples[1000].1));
        assert!(outcomes.iter().all(|o| o.status == Status::Measured));
    }

    #[test]
    fn settling_to_a_target_streams_as_settling_to_the_final_value_keeps() {
        let target = signal(10.0);
        let band = Tolerance::Absolute(0.05);
        let specs = [
            spec(
                SettlingTime {
                    target: Target::Value(target),
                    tolerance: band,
                },
                Some(1.0),
                None,
            ),
            spec(
                SettlingTime {
                    target: Target::Final,
                    tolerance: band,
                },
                Some(1.0),
                None,
            ),
        ];
        let (outcomes, samples) = evaluate(&specs, 1000, true);
        let last_outside = samples
            .iter()
            .filter(|(t, x)| *t >= 1.0 - 1e-9 && (x - target).abs() > 0.05)
            .map(|s| s.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let settled = samples.iter().find(|s| s.0 > last_outside).map(|s| s.0);
        let expected = settled.map(|t| t - 1.0);
        assert_eq!(outcomes[0].value, expected);
        assert_eq!(outcomes[1].value, expected);
    }

    #[test]
    fn verdicts_that_need_data_past_a_stop_are_not_evaluated() {
        let mut bounded = spec(
            Extreme {
                which: Which::Max,
                average: 1,
            },
            Some(0.0),
            Some(2.0),
        );
        bounded.max = Some(0.5);
        let specs = [
            bounded,
            spec(
                Extreme {
                    which: Which::Max,
                    average: 1,
                },
                Some(0.0),
                Some(6.0),
            ),
            spec(Final, None, None),
            spec(At { time: 4.0 }, None, None),
            spec(
                AtEvent {
                    event: Event {
                        quantity: Quantity {
                            name: "c.x".into(),
                            source: Source::Output {
                                component: 0,
                                output: 0,
                            },
                            reference: None,
                            unit: "m".into(),
                        },
                        level: 1.0,
                        text: "c.x reaches 1 m".into(),
                    },
                },
                None,
                None,
            ),
        ];
        let mut failed_for_good = spec(
            Extreme {
                which: Which::Max,
                average: 1,
            },
            Some(0.0),
            Some(6.0),
        );
        failed_for_good.max = Some(0.5);
        let specs: Vec<VerdictSpec> = specs.into_iter().chain([failed_for_good]).collect();
        // The run stops at 5 s (500 steps) of its planned 10 s.
        let (outcomes, _) = evaluate(&specs, 500, false);
        // Above its max before the stop: no later sample could bring it back.
        assert_eq!(outcomes[5].status, Status::Fail, "{}", outcomes[5].message);
        assert!(
            outcomes[5]
                .message
                .contains("known before its data ran out: needs data up to 6 s"),
            "{}",
            outcomes[5].message
        );
        assert_eq!(outcomes[0].status, Status::Fail, "{}", outcomes[0].message);
        assert_eq!(outcomes[1].status, Status::NotEvaluated);
        assert!(outcomes[1].message.contains("needs data up to 6 s"));
        assert_eq!(outcomes[2].status, Status::NotEvaluated);
        assert_eq!(outcomes[3].status, Status::Measured);
        // The event happened before the stop: decided.
        assert_eq!(
            outcomes[4].status,
            Status::Measured,
            "{}",
            outcomes[4].message
        );
    }

    /// A bounded `spec`.
    fn bounded(
        check: impl Check + 'static,
        from: Option<f64>,
        until: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
    ) -> VerdictSpec {
        VerdictSpec {
            min,
            max,
            ..spec(check, from, until)
        }
    }

    /// Runs `specs` over the signal for `steps` steps (planned: 1000) as the master would,
    /// publishing to a board; what the board held before the end, and the results at the
    /// end, which must be those of an observer without a board.
    fn evaluate_live(
        specs: &[VerdictSpec],
        steps: u64,
        completed: bool,
    ) -> (Vec<Option<Known>>, Vec<Outcome>) {
        let board = Board::new(specs);
        let mut observer = VerdictObserver::new(specs).publishing(board.clone());
        let mut plain = VerdictObserver::new(specs);
        for k in 0..=steps {
            let t = k as f64 * H;
            let outputs = [vec![signal(t), 1.0]];
            observer.observe(k, t, &outputs).unwrap();
            plain.observe(k, t, &outputs).unwrap();
        }
        let known = (0..specs.len()).map(|i| board.known(i).cloned()).collect();
        let end = RunEnd {
            completed,
            planned_end: 10.0,
        };
        let outcomes = observer.finish(end);
        assert_eq!(outcomes, plain.finish(end), "the board changed a result");
        (known, outcomes)
    }

    /// The first step at which `broken` holds of the signal (from `from` on).
    fn first_step(from: f64, broken: impl Fn(f64) -> bool) -> u64 {
        (0..=1000u64)
            .find(|&k| k as f64 * H >= from - 1e-9 && broken(signal(k as f64 * H)))
            .expect("the signal breaks the bound")
    }

    fn extreme(which: Which) -> Extreme {
        Extreme { which, average: 1 }
    }

    /// Known as failed within a probe of `step`, with the final's reason.
    fn failed_near(known: &Option<Known>, step: u64, last: &Outcome) {
        let known = known.as_ref().expect("known before the end");
        assert_eq!(
            known.outcome.status,
            Status::Fail,
            "{}",
            known.outcome.message
        );
        assert!(
            known.step >= step && known.step < step + PROBE_EVERY,
            "known at step {}, broken at {step}",
            known.step
        );
        assert!(!known.outcome.message.is_empty());
        assert_eq!(last.status, Status::Fail, "{}", last.message);
        assert_eq!(known.outcome.check, last.check);
    }

    #[test]
    fn a_bound_a_monotone_statistic_breaks_fails_at_once() {
        let level = 1.5;
        let specs = [
            bounded(extreme(Which::Max), None, None, None, Some(level)),
            bounded(extreme(Which::AbsMax), None, None, None, Some(level)),
            bounded(extreme(Which::Min), Some(1.0), None, Some(-0.5), None),
            bounded(
                Rate {
                    samples: 20,
                    direction: Direction::Rising,
                },
                None,
                None,
                None,
                Some(2.0),
            ),
            bounded(Count { level: Some(0.5) }, None, None, None, Some(3.0)),
            spec(
                Within {
                    lower: -0.5,
                    upper: 1.5,
                },
                Some(1.0),
                None,
            ),
            bounded(
                Gap {
                    speed: Source::Output {
                        component: 0,
                        output: 1,
                    },
                    lead_speed: None,
                },
                None,
                None,
                Some(0.0),
                None,
            ),
        ];
        let (known, outcomes) = evaluate_live(&specs, 1000, true);
        failed_near(&known[0], first_step(0.0, |x| x > level), &outcomes[0]);
        failed_near(
            &known[1],
            first_step(0.0, |x| x.abs() > level),
            &outcomes[1],
        );
        failed_near(&known[2], first_step(1.0, |x| x < -0.5), &outcomes[2]);
        // The rate and the count: before the end, within a probe of the first rate over
        // 2 m/s (checked against the samples) and of the fourth crossing.
        let rising: Vec<f64> = (0..=1000u64).map(|k| signal(k as f64 * H)).collect();
        let rate_step = (20..=1000usize)
            .find(|&k| (rising[k] - rising[k - 20]) / (20.0 * H) > 2.0)
            .unwrap() as u64;
        failed_near(&known[3], rate_step, &outcomes[3]);
        let crossings: Vec<u64> = (1..=1000usize)
            .filter(|&k| (rising[k] > 0.5) != (rising[k - 1] > 0.5))
            .map(|k| k as u64)
            .collect();
        failed_near(&known[4], crossings[3], &outcomes[4]);
        failed_near(
            &known[5],
            first_step(1.0, |x| !(-0.5..=1.5).contains(&x)),
            &outcomes[5],
        );
        failed_near(&known[6], first_step(0.0, |x| x / 1.0 < 0.0), &outcomes[6]);
        assert!(known[6]
            .as_ref()
            .unwrap()
            .outcome
            .message
            .contains("time gap"));
    }

    #[test]
    fn what_later_samples_can_change_stays_pending() {
        let specs = [
            // The largest value is below 3 so far, but a later one may not be: only the
            // end says. The same of the smallest against its max, of a final value, a
            // settling time and an overshoot.
            bounded(extreme(Which::Max), None, None, Some(3.0), None),
            bounded(extreme(Which::Min), None, None, None, Some(-5.0)),
            bounded(Final, None, None, Some(5.0), None),
            bounded(
                SettlingTime {
                    target: Target::Value(10.0),
                    tolerance: Tolerance::Absolute(0.05),
                },
                None,
                None,
                None,
                Some(1.0),
            ),
            bounded(
                Overshoot {
                    target: Target::Value(0.5),
                },
                None,
                None,
                None,
                Some(1.0),
            ),
            // Passing so far is no pass: the maximum may still break its bound.
            bounded(extreme(Which::Max), None, None, None, Some(100.0)),
        ];
        let (known, outcomes) = evaluate_live(&specs, 1000, true);
        for (k, o) in known.iter().zip(&outcomes) {
            assert!(k.is_none(), "{} known early: {:?}", o.name, k);
        }
        // At the end, most of them fail (or pass) as before.
        assert_eq!(outcomes[0].status, Status::Fail);
        assert_eq!(outcomes[1].status, Status::Fail);
        assert_eq!(outcomes[2].status, Status::Fail);
        assert_eq!(outcomes[5].status, Status::Pass);
    }

    #[test]
    fn a_verdict_whose_data_is_all_in_is_known_pass_or_fail() {
        let at_event = AtEvent {
            event: Event {
                quantity: Quantity {
                    name: "c.x".into(),
                    source: Source::Output {
                        component: 0,
                        output: 0,
                    },
                    reference: None,
                    unit: "m".into(),
                },
                level: 1.0,
                text: "c.x reaches 1 m".into(),
            },
        };
        let specs = [
            // A window that ends at 2 s: judged there, passing.
            bounded(extreme(Which::Max), None, Some(2.0), None, Some(100.0)),
            // A value at 3 s, failing its bound (which no statistic could tell before).
            bounded(At { time: 3.0 }, None, None, Some(50.0), None),
            // An event's value, once it happened.
            bounded(at_event, None, None, Some(0.0), None),
        ];
        let (known, outcomes) = evaluate_live(&specs, 1000, true);
        let window = known[0].as_ref().expect("known at the window's end");
        assert_eq!(window.outcome.status, Status::Pass);
        assert!(
            window.step >= 200 && window.step < 200 + PROBE_EVERY,
            "{}",
            window.step
        );
        let at = known[1].as_ref().expect("known at its time");
        assert_eq!(at.outcome.status, Status::Fail);
        assert!(at.step >= 300 && at.step < 300 + PROBE_EVERY, "{}", at.step);
        let event = known[2].as_ref().expect("known once it happened");
        assert_eq!(event.outcome.status, Status::Pass);
        assert!(event.step < 1000);
        // The same as at the end, value and all.
        for (k, o) in known.iter().zip(&outcomes) {
            let k = &k.as_ref().unwrap().outcome;
            assert_eq!(
                (k.status, k.value, &k.message),
                (o.status, o.value, &o.message)
            );
        }
    }

    #[test]
    fn an_expected_failure_is_known_as_expected() {
        let mut expected = bounded(extreme(Which::Max), None, None, None, Some(1.5));
        expected.expect_failure = Some("by design".into());
        let (known, outcomes) = evaluate_live(&[expected], 1000, true);
        let k = &known[0].as_ref().unwrap().outcome;
        assert!(k.expected_failure() && k.as_expected, "{k:?}");
        assert!(outcomes[0].expected_failure());
    }
}
