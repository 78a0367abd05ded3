//! Verdicts evaluated as the run goes: an observer that sees every step the master
//! observes and keeps only what its verdicts need. Everything streams in constant memory
//! per verdict, except the windows a config asks for — a moving average or a rate over
//! `n` steps keeps `n` samples, and a settling time to the final value keeps its window —
//! whose size the config check bounds ([`MAX_BUFFERED_SAMPLES`]). A run of 10⁸ steps costs
//! the verdicts no more memory than one of 10³.

use std::collections::VecDeque;

use super::outcome::{Outcome, Status};
use super::spec::{Check, Direction, Event, Quantity, Target, VerdictSpec, MAX_BUFFERED_SAMPLES};
use crate::master::{time_text, StepObserver};

/// Times within this of each other are the same instant (`t_k = t_0 + k·h` is a rounded
/// product).
fn tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// How the run ended, for the verdicts that need data it may not have produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    /// Whether every planned step was observed.
    pub completed: bool,
    /// The planned end `t_N` [s].
    pub planned_end: f64,
}

/// The observer: every verdict of a scenario and its running state.
pub struct VerdictObserver {
    running: Vec<Running>,
    /// The last instant observed.
    last_time: Option<f64>,
}

struct Running {
    spec: VerdictSpec,
    state: State,
    /// The window's first sample time.
    first_time: Option<f64>,
}

impl VerdictObserver {
    pub fn new(specs: &[VerdictSpec]) -> Self {
        VerdictObserver {
            running: specs
                .iter()
                .map(|spec| Running {
                    state: State::new(spec),
                    spec: spec.clone(),
                    first_time: None,
                })
                .collect(),
            last_time: None,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.running.is_empty()
    }

    /// Sees the signals of one instant.
    pub fn sample(&mut self, time: f64, outputs: &[Vec<f64>]) {
        self.last_time = Some(time);
        for r in &mut self.running {
            if !r.spec.in_window(time) {
                continue;
            }
            if r.first_time.is_none() {
                r.first_time = Some(time);
            }
            let gated = r.spec.when.as_ref().is_none_or(|c| c.holds(outputs));
            r.state.sample(&r.spec, time, outputs, gated);
        }
    }

    /// Every verdict's outcome, in the order of the specs.
    pub fn finish(self, end: RunEnd) -> Vec<Outcome> {
        let last = self.last_time;
        self.running
            .into_iter()
            .map(|r| r.finish(last, end))
            .collect()
    }
}

impl StepObserver for VerdictObserver {
    fn observe(&mut self, _step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), String> {
        self.sample(time, outputs);
        Ok(())
    }
}

impl VerdictSpec {
    fn in_window(&self, t: f64) -> bool {
        self.from.is_none_or(|f| t >= f - tolerance(f))
            && self.until.is_none_or(|u| t <= u + tolerance(u))
    }
}

/// A moving average over the last `n` samples.
struct Average {
    n: usize,
    values: VecDeque<f64>,
    sum: f64,
    pushed: usize,
}

impl Average {
    fn new(n: usize) -> Self {
        Average {
            n,
            values: VecDeque::with_capacity(n.min(MAX_BUFFERED_SAMPLES)),
            sum: 0.0,
            pushed: 0,
        }
    }

    /// Adds `x`; the average of the last `n` samples once there are `n`.
    fn push(&mut self, x: f64) -> Option<f64> {
        if self.n <= 1 {
            return Some(x);
        }
        self.values.push_back(x);
        self.sum += x;
        if self.values.len() > self.n {
            self.sum -= self.values.pop_front().unwrap_or(0.0);
        }
        self.pushed += 1;
        // The running sum is summed afresh once per window, so that rounding cannot
        // accumulate over a long run.
        if self.pushed.is_multiple_of(self.n) {
            self.sum = self.values.iter().sum();
        }
        (self.values.len() == self.n).then(|| self.sum / self.n as f64)
    }
}

/// The first time a quantity reaches a level.
struct Watch {
    side: Option<f64>,
    previous: Option<(f64, f64)>,
    /// When it fired: the time (between steps) and where between the two steps (0..1).
    fired: Option<(f64, f64)>,
}

impl Watch {
    fn new() -> Self {
        Watch {
            side: None,
            previous: None,
            fired: None,
        }
    }

    /// Sees `x` at `t`; returns the crossing when this sample completes it.
    fn sample(&mut self, event: &Event, t: f64, x: f64) -> Option<(f64, f64)> {
        if self.fired.is_some() {
            return None;
        }
        let d = x - event.level;
        let crossed = match (self.side, self.previous) {
            _ if d == 0.0 => Some((t, 1.0)),
            (Some(side), Some((t0, x0))) if d.signum() != side => {
                let f = ((event.level - x0) / (x - x0)).clamp(0.0, 1.0);
                Some((t0 + f * (t - t0), f))
            }
            _ => None,
        };
        if self.side.is_none() {
            self.side = Some(d.signum());
        }
        self.previous = Some((t, x));
        if crossed.is_some() {
            self.fired = crossed;
        }
        crossed
    }
}

/// The extreme of a statistic and when it happened.
#[derive(Debug, Clone, Copy)]
struct Extreme {
    value: f64,
    time: f64,
}

fn keep_max(slot: &mut Option<Extreme>, value: f64, time: f64) {
    if slot.is_none_or(|e| value > e.value) {
        *slot = Some(Extreme { value, time });
    }
}

fn keep_min(slot: &mut Option<Extreme>, value: f64, time: f64) {
    if slot.is_none_or(|e| value < e.value) {
        *slot = Some(Extreme { value, time });
    }
}

/// Linear interpolation at `at` between the previous sample and `(t, x)`.
fn interpolate(previous: Option<(f64, f64)>, at: f64, t: f64, x: f64) -> f64 {
    match previous {
        Some((t0, x0)) if (t - at).abs() > tolerance(at) && t > t0 => {
            x0 + (x - x0) * (at - t0) / (t - t0)
        }
        _ => x,
    }
}

enum State {
    Extreme {
        average: Average,
        best: Option<Extreme>,
    },
    Last(Option<(f64, f64)>),
    At {
        previous: Option<(f64, f64)>,
        value: Option<f64>,
    },
    Within {
        worst: Option<Extreme>,
        first_outside: Option<f64>,
        samples: u64,
        range: Option<(f64, f64)>,
    },
    Settling {
        last_outside: Option<f64>,
        settled_at: Option<f64>,
        last_inside: bool,
        /// For a target of the final value, the window's samples.
        kept: Vec<(f64, f64)>,
    },
    Overshoot {
        start: Option<f64>,
        last: Option<f64>,
        max: Option<Extreme>,
        min: Option<Extreme>,
    },
    Count {
        previous: Option<f64>,
        side: Option<f64>,
        count: u64,
    },
    Rate {
        window: VecDeque<(f64, f64)>,
        best: Option<Extreme>,
    },
    Gap {
        best: Option<Extreme>,
        samples: u64,
    },
    Sequence {
        watches: Vec<Watch>,
    },
    AtEvent {
        watch: Watch,
        previous: Option<f64>,
        value: Option<(f64, f64)>,
    },
    Peak {
        peak: Option<(f64, f64)>,
        previous: Option<(f64, f64)>,
        value: Option<f64>,
    },
}

impl State {
    fn new(spec: &VerdictSpec) -> State {
        match &spec.check {
            Check::Min { average } | Check::Max { average } | Check::AbsMax { average } => {
                State::Extreme {
                    average: Average::new(*average),
                    best: None,
                }
            }
            Check::Final => State::Last(None),
            Check::At { .. } => State::At {
                previous: None,
                value: None,
            },
            Check::Within { .. } => State::Within {
                worst: None,
                first_outside: None,
                samples: 0,
                range: None,
            },
            Check::SettlingTime { .. } => State::Settling {
                last_outside: None,
                settled_at: None,
                last_inside: false,
                kept: Vec::new(),
            },
            Check::Overshoot { .. } => State::Overshoot {
                start: None,
                last: None,
                max: None,
                min: None,
            },
            Check::Count { .. } => State::Count {
                previous: None,
                side: None,
                count: 0,
            },
            Check::Rate { samples, .. } => State::Rate {
                window: VecDeque::with_capacity((samples + 1).min(MAX_BUFFERED_SAMPLES)),
                best: None,
            },
            Check::TimeGap { .. } | Check::TimeToCollision { .. } => State::Gap {
                best: None,
                samples: 0,
            },
            Check::Sequence { events } => State::Sequence {
                watches: events.iter().map(|_| Watch::new()).collect(),
            },
            Check::AtEvent { .. } => State::AtEvent {
                watch: Watch::new(),
                previous: None,
                value: None,
            },
            Check::RatioToPeak { .. } => State::Peak {
                peak: None,
                previous: None,
                value: None,
            },
        }
    }

    fn sample(&mut self, spec: &VerdictSpec, t: f64, outputs: &[Vec<f64>], gated: bool) {
        let x = spec.quantity.as_ref().map_or(0.0, |q| q.value(outputs));
        match (self, &spec.check) {
            (State::Extreme { average, best }, check) => {
                if !gated {
                    return;
                }
                let Some(value) = average.push(x) else {
                    return;
                };
                match check {
                    Check::Min { .. } => keep_min(best, value, t),
                    Check::AbsMax { .. } => keep_max(best, value.abs(), t),
                    _ => keep_max(best, value, t),
                }
            }
            (State::Last(last), _) => *last = Some((t, x)),
            (State::At { previous, value }, Check::At { time }) => {
                if value.is_none() && t >= time - tolerance(*time) {
                    *value = Some(interpolate(*previous, *time, t, x));
                }
                *previous = Some((t, x));
            }
            (
                State::Within {
                    worst,
                    first_outside,
                    samples,
                    range,
                },
                Check::Within { lower, upper },
            ) => {
                if !gated {
                    return;
                }
                *samples += 1;
                *range = Some(range.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x))));
                let excess = (lower - x).max(x - upper).max(0.0);
                if excess > 0.0 && first_outside.is_none() {
                    *first_outside = Some(t);
                }
                keep_max(worst, excess, t);
            }
            (
                State::Settling {
                    last_outside,
                    settled_at,
                    last_inside,
                    kept,
                },
                Check::SettlingTime { target, tolerance },
            ) => match target {
                Target::Final => kept.push((t, x)),
                Target::Value(target) => {
                    let inside = (x - target).abs() <= tolerance.around(*target);
                    if !inside {
                        *last_outside = Some(t);
                        *settled_at = None;
                    } else if settled_at.is_none() {
                        *settled_at = Some(t);
                    }
                    *last_inside = inside;
                }
            },
            (
                State::Overshoot {
                    start,
                    last,
                    max,
                    min,
                },
                _,
            ) => {
                if start.is_none() {
                    *start = Some(x);
                }
                *last = Some(x);
                keep_max(max, x, t);
                keep_min(min, x, t);
            }
            (
                State::Count {
                    previous,
                    side,
                    count,
                },
                Check::Count { level },
            ) => match level {
                None => {
                    if previous.is_some_and(|p| p != x) {
                        *count += 1;
                    }
                    *previous = Some(x);
                }
                Some(level) => {
                    let d = x - level;
                    if d != 0.0 {
                        if side.is_some_and(|s| s != d.signum()) {
                            *count += 1;
                        }
                        *side = Some(d.signum());
                    }
                }
            },
            (State::Rate { window, best }, Check::Rate { samples, direction }) => {
                window.push_back((t, x));
                if window.len() > samples + 1 {
                    window.pop_front();
                }
                if window.len() == samples + 1 {
                    if let Some(&(t0, x0)) = window.front() {
                        let rate = (x - x0) / (t - t0);
                        let value = match direction {
                            Direction::Rising => rate,
                            Direction::Falling => -rate,
                            Direction::Both => rate.abs(),
                        };
                        keep_max(best, value, t);
                    }
                }
            }
            (State::Gap { best, samples }, check) => {
                if !gated {
                    return;
                }
                let closing = match check {
                    Check::TimeGap { speed } => speed.value(outputs),
                    Check::TimeToCollision { speed, lead_speed } => {
                        speed.value(outputs) - lead_speed.value(outputs)
                    }
                    _ => return,
                };
                *samples += 1;
                if closing > 0.0 {
                    keep_min(best, x / closing, t);
                }
            }
            (State::Sequence { watches }, Check::Sequence { events }) => {
                for (watch, event) in watches.iter_mut().zip(events) {
                    watch.sample(event, t, event.quantity.value(outputs));
                }
            }
            (
                State::AtEvent {
                    watch,
                    previous,
                    value,
                },
                Check::AtEvent { event },
            ) => {
                if let Some((at, f)) = watch.sample(event, t, event.quantity.value(outputs)) {
                    let before = previous.unwrap_or(x);
                    *value = Some((before + f * (x - before), at));
                }
                *previous = Some(x);
            }
            (
                State::Peak {
                    peak,
                    previous,
                    value,
                },
                Check::RatioToPeak {
                    at,
                    peak_from,
                    peak_until,
                },
            ) => {
                if t >= peak_from - tolerance(*peak_from)
                    && t <= peak_until + tolerance(*peak_until)
                    && peak.is_none_or(|(p, _)| x.abs() > p.abs())
                {
                    *peak = Some((x, t));
                }
                if value.is_none() && t >= at - tolerance(*at) {
                    *value = Some(interpolate(*previous, *at, t, x));
                }
                *previous = Some((t, x));
            }
            _ => {}
        }
    }
}

/// A statistic and what to say about it.
struct Found {
    /// How to show the statistic, when not as its value (a band check shows the range).
    shown: Option<String>,
    value: Option<f64>,
    time: Option<f64>,
    /// What was found, without the verdict's judgement.
    text: String,
    /// Set when the check itself fails (an event that never happens, a signal that never
    /// settles), whatever the bounds say.
    failure: Option<String>,
    /// Set when there is nothing to judge (no sample where the condition holds).
    nothing: Option<String>,
}

impl Found {
    fn value(value: f64, time: Option<f64>, text: String) -> Self {
        Found {
            shown: None,
            value: Some(value),
            time,
            text,
            failure: None,
            nothing: None,
        }
    }

    fn failure(text: String) -> Self {
        Found {
            shown: None,
            value: None,
            time: None,
            text: text.clone(),
            failure: Some(text),
            nothing: None,
        }
    }

    fn nothing(text: String) -> Self {
        Found {
            shown: None,
            value: None,
            time: None,
            text: text.clone(),
            failure: None,
            nothing: Some(text),
        }
    }
}

fn at_time(t: f64) -> String {
    format!("at {} s", time_text(t))
}

impl Running {
    fn finish(self, last: Option<f64>, end: RunEnd) -> Outcome {
        let spec = &self.spec;
        let mut outcome = Outcome {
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
        };
        if let Some(reason) = self.missing_data(last, end) {
            outcome.message = reason;
            return outcome;
        }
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
        let decided = match &self.state {
            State::Sequence { watches } => watches.iter().all(|w| w.fired.is_some()),
            State::AtEvent { value, .. } => value.is_some(),
            _ => false,
        };
        if decided {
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
            Some(t) if last < t - tolerance(t) => {
                Some(format!("needs data up to {} s; {ended}", time_text(t)))
            }
            None if !end.completed => Some(format!("needs data up to the run's end; {ended}")),
            _ => None,
        }
    }

    fn found(&self, last: Option<f64>) -> Found {
        let spec = &self.spec;
        let name = spec
            .quantity
            .as_ref()
            .map_or_else(String::new, |q| q.name.clone());
        let show = |x: f64| spec.display.show(x);
        let signal_show = |x: f64| match &spec.quantity {
            Some(q) => crate::verdicts::spec::DisplayUnit::si(&q.unit).show(x),
            None => show(x),
        };
        let window = self.window_text(last);
        let gate = spec.when.as_ref().map_or_else(String::new, |c| {
            format!(" while {}", condition_text(&c.quantity, c.min, c.max))
        });
        match (&self.state, &spec.check) {
            (State::Extreme { best, .. }, check) => {
                let Some(e) = best else {
                    return Found::nothing(format!("no sample{window}{gate}"));
                };
                let (what, shown_name) = match check {
                    Check::Min { .. } => ("smallest", name.clone()),
                    Check::Max { .. } => ("largest", name.clone()),
                    _ => ("largest", format!("|{name}|")),
                };
                let averaged = match check {
                    Check::Min { average } | Check::Max { average } | Check::AbsMax { average }
                        if *average > 1 =>
                    {
                        format!(
                            " (moving average over {} s)",
                            time_text(*average as f64 * spec.step_size)
                        )
                    }
                    _ => String::new(),
                };
                Found::value(
                    e.value,
                    Some(e.time),
                    format!(
                        "{what} {shown_name}{averaged}{window}{gate} = {} {}",
                        show(e.value),
                        at_time(e.time)
                    ),
                )
            }
            (State::Last(last), _) => match last {
                Some((t, x)) => Found::value(
                    *x,
                    Some(*t),
                    format!("{name} = {} at the end ({} s)", show(*x), time_text(*t)),
                ),
                None => Found::nothing(format!("no sample{window}")),
            },
            (State::At { value, .. }, Check::At { time }) => match value {
                Some(x) => Found::value(
                    *x,
                    Some(*time),
                    format!("{name} = {} {}", show(*x), at_time(*time)),
                ),
                None => Found::nothing(format!("no sample at {} s", time_text(*time))),
            },
            (
                State::Within {
                    worst,
                    first_outside,
                    samples,
                    range,
                },
                Check::Within { lower, upper },
            ) => {
                if *samples == 0 {
                    return Found::nothing(format!("no sample{window}{gate}"));
                }
                let band = spec.display.band(*lower, *upper);
                let worst = worst.map_or(0.0, |w| w.value);
                let shown = range.map(|(lo, hi)| {
                    format!(
                        "{} to {}",
                        crate::verdicts::spec::number(lo / spec.display.factor),
                        show(hi)
                    )
                });
                let range_text = shown.clone().unwrap_or_default();
                match first_outside {
                    None => Found {
                        shown,
                        ..Found::value(
                            0.0,
                            None,
                            format!("{name} stays {band}{window}{gate} (from {range_text})"),
                        )
                    },
                    Some(t) => Found {
                        shown,
                        value: Some(worst),
                        time: Some(*t),
                        text: format!(
                            "{name} is not {band} {} (by up to {}){window}{gate}",
                            at_time(*t),
                            show(worst)
                        ),
                        failure: Some(format!(
                            "{name} is not {band} {} (by up to {}){window}{gate}",
                            at_time(*t),
                            show(worst)
                        )),
                        nothing: None,
                    },
                }
            }
            (
                State::Settling {
                    last_outside,
                    settled_at,
                    last_inside,
                    kept,
                },
                Check::SettlingTime { target, tolerance },
            ) => {
                let Some(start) = self.first_time else {
                    return Found::nothing(format!("no sample{window}"));
                };
                let (target_value, last_outside, settled_at, last_inside) = match target {
                    Target::Value(v) => (*v, *last_outside, *settled_at, *last_inside),
                    Target::Final => {
                        let Some(&(_, f)) = kept.last() else {
                            return Found::nothing(format!("no sample{window}"));
                        };
                        let band = tolerance.around(f);
                        let outside = kept.iter().rposition(|(_, x)| (x - f).abs() > band);
                        let settled = match outside {
                            None => kept.first().map(|s| s.0),
                            Some(i) => kept.get(i + 1).map(|s| s.0),
                        };
                        (f, outside.map(|i| kept[i].0), settled, true)
                    }
                };
                let band = format!(
                    "{} ± {}",
                    signal_show(target_value),
                    signal_show(tolerance.around(target_value))
                );
                match (settled_at, last_inside) {
                    (Some(t), true) => Found::value(
                        t - start,
                        Some(t),
                        format!(
                            "{name} is within {band} from {} s on ({} after {} s){}",
                            time_text(t),
                            show(t - start),
                            time_text(start),
                            last_outside.map_or_else(String::new, |o| format!(
                                "; last outside at {} s",
                                time_text(o)
                            ))
                        ),
                    ),
                    _ => Found::failure(format!(
                        "{name} does not settle within {band}{window}: still outside at {} s",
                        last_outside.map_or_else(|| "its end".into(), time_text)
                    )),
                }
            }
            (
                State::Overshoot {
                    start,
                    last,
                    max,
                    min,
                },
                Check::Overshoot { target },
            ) => {
                let (Some(x0), Some(last), Some(max), Some(min)) = (start, last, max, min) else {
                    return Found::nothing(format!("no sample{window}"));
                };
                let target = match target {
                    Target::Value(v) => *v,
                    Target::Final => *last,
                };
                let step = target - x0;
                if step == 0.0 {
                    return Found::failure(format!(
                        "{name} starts at its target {}: no step to overshoot",
                        signal_show(target)
                    ));
                }
                let peak = if step > 0.0 { max } else { min };
                let past = ((peak.value - target) * step.signum()).max(0.0);
                let percent = 100.0 * past / step.abs();
                Found::value(
                    percent,
                    Some(peak.time),
                    format!(
                        "{name} goes {} past its target {} (peak {} {}) on a step of {}",
                        signal_show(past),
                        signal_show(target),
                        signal_show(peak.value),
                        at_time(peak.time),
                        signal_show(step.abs())
                    ),
                )
            }
            (State::Count { count, .. }, Check::Count { level }) => {
                let what = match level {
                    None => "changes of value".to_string(),
                    Some(l) => format!("crossings of {}", signal_show(*l)),
                };
                Found::value(
                    *count as f64,
                    None,
                    format!("{count} {what} of {name}{window}"),
                )
            }
            (State::Rate { best, .. }, Check::Rate { samples, direction }) => {
                let Some(e) = best else {
                    return Found::nothing(format!("fewer than {} samples{window}", samples + 1));
                };
                let what = match direction {
                    Direction::Rising => "largest rise",
                    Direction::Falling => "largest fall",
                    Direction::Both => "largest rate of change",
                };
                Found::value(
                    e.value,
                    Some(e.time),
                    format!(
                        "{what} of {name}{window}, averaged over {} s, = {} (in the {} s ending {})",
                        time_text(*samples as f64 * spec.step_size),
                        show(e.value),
                        time_text(*samples as f64 * spec.step_size),
                        at_time(e.time)
                    ),
                )
            }
            (State::Gap { best, samples }, check) => {
                let what = if matches!(check, Check::TimeGap { .. }) {
                    "time gap"
                } else {
                    "time to collision"
                };
                if *samples == 0 {
                    return Found::nothing(format!("no sample{window}{gate}"));
                }
                match best {
                    Some(e) => Found::value(
                        e.value,
                        Some(e.time),
                        format!(
                            "smallest {what}{window}{gate} = {} {}",
                            show(e.value),
                            at_time(e.time)
                        ),
                    ),
                    None => Found {
                        shown: None,
                        value: None,
                        time: None,
                        text: format!("never closing in: no finite {what}{window}{gate}"),
                        failure: None,
                        nothing: None,
                    },
                }
            }
            (State::Sequence { watches }, Check::Sequence { events }) => {
                let mut times = Vec::new();
                for (watch, event) in watches.iter().zip(events) {
                    match watch.fired {
                        Some((t, _)) => times.push((t, &event.text)),
                        None => {
                            return Found::failure(format!("{} never happens{window}", event.text))
                        }
                    }
                }
                let listed: Vec<String> = times
                    .iter()
                    .map(|(t, text)| format!("{text} {}", at_time(*t)))
                    .collect();
                if let Some(pair) = times.windows(2).find(|w| w[1].0 < w[0].0) {
                    return Found::failure(format!(
                        "out of order: {} before {} ({})",
                        pair[1].1,
                        pair[0].1,
                        listed.join(", ")
                    ));
                }
                let (first, final_) = (times[0].0, times[times.len() - 1].0);
                Found::value(
                    final_ - first,
                    Some(final_),
                    format!("in order: {}", listed.join(", ")),
                )
            }
            (State::AtEvent { value, .. }, Check::AtEvent { event }) => match value {
                Some((x, t)) => Found::value(
                    *x,
                    Some(*t),
                    format!(
                        "{name} = {} when {} ({})",
                        show(*x),
                        event.text,
                        at_time(*t)
                    ),
                ),
                None => Found::failure(format!("{} never happens{window}", event.text)),
            },
            (
                State::Peak { peak, value, .. },
                Check::RatioToPeak {
                    at,
                    peak_from,
                    peak_until,
                },
            ) => {
                let (Some((p, tp)), Some(x)) = (peak, value) else {
                    return Found::nothing(format!(
                        "no sample between {} s and {} s",
                        time_text(*peak_from),
                        time_text(*peak_until)
                    ));
                };
                if *p == 0.0 {
                    return Found::failure(format!(
                        "{name} is 0 from {} s to {} s: no peak",
                        time_text(*peak_from),
                        time_text(*peak_until)
                    ));
                }
                let ratio = 100.0 * x / p;
                Found::value(
                    ratio,
                    Some(*at),
                    format!(
                        "{name} {} = {} is {} of its peak {} ({}, the largest magnitude from {} s to {} s)",
                        at_time(*at),
                        signal_show(*x),
                        show(ratio),
                        signal_show(*p),
                        at_time(*tp),
                        time_text(*peak_from),
                        time_text(*peak_until)
                    ),
                )
            }
            _ => Found::nothing("internal: the verdict's state does not match its check".into()),
        }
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
    let show = |x: f64| crate::verdicts::spec::DisplayUnit::si(&q.unit).show(x);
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
    if matches!(spec.check, Check::Within { .. }) {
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
    use crate::verdicts::spec::{DisplayUnit, Quantity, Source, Tolerance};

    const H: f64 = 0.01;

    /// A signal with some wiggle: x(t) = sin(3t) + 0.3 sin(17t + 1) + t/10.
    fn signal(t: f64) -> f64 {
        (3.0 * t).sin() + 0.3 * (17.0 * t + 1.0).sin() + t / 10.0
    }

    fn spec(check: Check, from: Option<f64>, until: Option<f64>) -> VerdictSpec {
        VerdictSpec {
            name: "v".into(),
            description: None,
            check,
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
            spec(Check::Min { average: 1 }, Some(1.0), Some(7.0)),
            spec(Check::Max { average: 1 }, Some(1.0), Some(7.0)),
            spec(Check::AbsMax { average: 1 }, None, None),
            spec(Check::Min { average: 50 }, Some(2.0), None),
            spec(
                Check::Rate {
                    samples: 20,
                    direction: Direction::Falling,
                },
                Some(1.0),
                Some(9.0),
            ),
            spec(Check::Count { level: Some(0.5) }, None, None),
            spec(Check::At { time: 3.333 }, None, None),
            spec(Check::Final, None, None),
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
                Check::SettlingTime {
                    target: Target::Value(target),
                    tolerance: band,
                },
                Some(1.0),
                None,
            ),
            spec(
                Check::SettlingTime {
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
        let mut bounded = spec(Check::Max { average: 1 }, Some(0.0), Some(2.0));
        bounded.max = Some(0.5);
        let specs = [
            bounded,
            spec(Check::Max { average: 1 }, Some(0.0), Some(6.0)),
            spec(Check::Final, None, None),
            spec(Check::At { time: 4.0 }, None, None),
            spec(
                Check::AtEvent {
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
        // The run stops at 5 s (500 steps) of its planned 10 s.
        let (outcomes, _) = evaluate(&specs, 500, false);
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

    #[test]
    fn the_moving_average_does_not_drift_over_a_long_run() {
        let mut average = Average::new(7);
        let mut last = None;
        for k in 0..2_000_000u64 {
            last = average.push(1e6 + (k % 13) as f64 * 0.1);
        }
        // The last 7 samples, summed afresh.
        let expected: f64 = (2_000_000u64 - 7..2_000_000)
            .map(|k| 1e6 + (k % 13) as f64 * 0.1)
            .sum::<f64>()
            / 7.0;
        assert!((last.unwrap() - expected).abs() < 1e-9);
    }
}
