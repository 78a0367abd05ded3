//! The `[run]` table: step, stop time, timeouts, waiting, CPUs, pacing and real-time
//! priority, read into [`RunSettings`].

use std::time::Duration;

use cosim::display::exact;
use transport::{EventFlavor, WaitStrategy};

use crate::context::{join, Context};
use crate::document::{Entry, Item, Node, Origin, Replaced, Table};
use crate::error::ConfigError;
use crate::model::{
    CpuPlacement, Hosting, NonFinitePolicy, Overrun, Pacing, RealtimePriority, RunSettings,
    DEFAULT_STARTUP_TIMEOUT, DEFAULT_STEP_SIZE, DEFAULT_STEP_TIMEOUT,
};
use crate::{components, wiring};

use crate::plan::Plan;

const EVENTS: &[&str] = &["semaphore", "datagram"];
const ON_NON_FINITE: &[&str] = &["stop", "continue"];
const OVERRUNS: &[&str] = &["warn", "abort", "skip"];

/// The most steps a run may have: at a microsecond each, eleven days.
const MAX_STEPS: f64 = 1e12;
/// The largest |t| / h: beyond it, consecutive step times round to the same double
/// (whose precision is 2^-52 ≈ 2.2e-16 relative), with a margin.
const MAX_TIME_PER_STEP: f64 = 1e15;
/// Pacing factors a run may be given, and the longest wall-clock step pacing may ask for [s].
const MIN_REALTIME_FACTOR: f64 = 1e-6;
const MAX_REALTIME_FACTOR: f64 = 1e6;
const MAX_PACED_STEP: f64 = 3600.0;
/// `SCHED_FIFO` priorities a run may ask for: the components run one below the master,
/// and 99 is left to the kernel's own watchdog threads.
const MIN_REALTIME_PRIORITY: i64 = 2;
const MAX_REALTIME_PRIORITY: i64 = 98;
/// Timeouts a run may be given [s]: a millisecond to a day.
const MIN_TIMEOUT: f64 = 1e-3;
const MAX_TIMEOUT: f64 = 86_400.0;

impl Context<'_> {
    /// The config's values a command line replaced are checked as if they stood, by the
    /// same code: a config whose `hosting` is wrong is wrong whatever flag runs it, so
    /// that `check` and a run with `--in-process` agree. Only values valid or not by
    /// themselves are: `cpus` is left out (a placement valid on one machine may not be
    /// on another, and `--cpus` is how a run moves it), as is `realtime_priority` (which
    /// depends on `wait`).
    pub(crate) fn check_replaced(&mut self, replaced: &[Replaced]) {
        for r in replaced {
            let before = self.errors.len();
            match r.key.as_str() {
                "run.hosting" => {
                    self.hosting(&r.item);
                }
                "run.wait" => {
                    self.wait_strategy(&r.item);
                }
                "run.events" => {
                    self.choice(&r.item, "run.events", EVENTS);
                }
                "run.on_non_finite" => {
                    self.choice(&r.item, "run.on_non_finite", ON_NON_FINITE);
                }
                "run.overrun" => {
                    self.choice(&r.item, "run.overrun", OVERRUNS);
                }
                "run.realtime_factor" => {
                    self.realtime_factor(&r.item);
                }
                "log.format" => {
                    wiring::format_list(self, &r.item);
                }
                key if key.starts_with("components.") && key.ends_with(".hosting") => {
                    self.hosting_at(&r.item, key);
                }
                _ => {}
            }
            for e in &mut self.errors[before..] {
                e.message.push_str(&format!(
                    " (the config's own value, which {} replaces)",
                    r.by
                ));
            }
        }
    }

    pub(crate) fn run_settings(&mut self, entry: Option<&Entry>) -> Option<RunSettings> {
        let Some(entry) = entry else {
            self.errors.push(ConfigError::new(
                None,
                "run",
                "the [run] table is missing (it needs at least stop_time)",
            ));
            return None;
        };
        let table = self.table(entry, "run")?;
        self.check_keys(
            table,
            "run",
            &[
                "start_time",
                "stop_time",
                "step_size",
                "step_timeout",
                "startup_timeout",
                "hosting",
                "wait",
                "events",
                "cpus",
                "on_non_finite",
                "realtime_factor",
                "overrun",
                "realtime_priority",
            ],
        );
        let seconds = |cx: &mut Self, key: &str, default: Option<f64>| -> Option<(f64, Origin)> {
            match table.get(key) {
                Some(e) => cx
                    .number(&e.item, &join("run", key))
                    .map(|x| (x, e.item.origin)),
                None if default.is_some() => default.map(|d| (d, entry.key_origin)),
                None => {
                    cx.error(
                        entry.key_origin,
                        &join("run", key),
                        "is required (in seconds)",
                    );
                    None
                }
            }
        };
        let start = seconds(self, "start_time", Some(0.0));
        let stop = seconds(self, "stop_time", None);
        let step = seconds(self, "step_size", Some(DEFAULT_STEP_SIZE));
        let step_timeout = seconds(self, "step_timeout", Some(DEFAULT_STEP_TIMEOUT));
        let startup_timeout = seconds(self, "startup_timeout", Some(DEFAULT_STARTUP_TIMEOUT));
        let hosting = match table.get("hosting") {
            None => Some(Hosting::Processes),
            Some(e) => self.hosting(&e.item),
        };
        let wait = match table.get("wait") {
            None => Some(WaitStrategy::Blocking),
            Some(e) => self.wait_strategy(&e.item),
        };
        let events = match self.word(table, "run.events", "events", EVENTS) {
            Some(word) => word.map_or(Some(EventFlavor::default()), EventFlavor::parse),
            None => None,
        };
        let cpus = match table.get("cpus") {
            None => Some(CpuPlacement::Auto),
            Some(e) => self.cpu_placement(&e.item),
        };
        let on_non_finite =
            match self.word(table, "run.on_non_finite", "on_non_finite", ON_NON_FINITE) {
                Some(Some("continue")) => Some(NonFinitePolicy::Continue),
                Some(_) => Some(NonFinitePolicy::Stop),
                None => None,
            };
        let overrun = match self.word(table, "run.overrun", "overrun", OVERRUNS) {
            Some(Some("abort")) => Some(Overrun::Abort),
            Some(Some("skip")) => Some(Overrun::Skip),
            Some(_) => Some(Overrun::Warn),
            None => None,
        };
        let priority = self.realtime_priority(table, wait);
        let pacing = match table.get("realtime_factor") {
            None => {
                for key in ["overrun", "realtime_priority"] {
                    if let Some(e) = table.get(key) {
                        let message = "has no effect without realtime_factor (or --realtime)";
                        self.error(e.item.origin, &join("run", key), message);
                    }
                }
                Some(None)
            }
            Some(e) => match self.realtime_factor(&e.item) {
                Some(factor) => overrun.zip(priority).map(|(overrun, priority)| {
                    Some(Pacing {
                        factor,
                        overrun,
                        priority,
                    })
                }),
                None => None,
            },
        };
        let ((start, _), (stop, stop_at), (step, step_at)) = (start?, stop?, step?);
        let mut valid = true;
        if !(step.is_finite() && step > 0.0) {
            self.error(
                step_at,
                "run.step_size",
                format!("must be > 0 s, got {step}"),
            );
            valid = false;
        }
        if !(start.is_finite() && stop.is_finite() && stop > start) {
            self.error(
                stop_at,
                "run.stop_time",
                format!("must be after start_time ({start} s), got {stop}"),
            );
            valid = false;
        }
        let timeout = |cx: &mut Self, value: Option<(f64, Origin)>, key: &str| {
            let (x, at) = value?;
            if (MIN_TIMEOUT..=MAX_TIMEOUT).contains(&x) {
                Some(Duration::from_secs_f64(x))
            } else {
                cx.error(
                    at,
                    &join("run", key),
                    format!(
                        "must be between {MIN_TIMEOUT} and {MAX_TIMEOUT} s, got {}",
                        exact(x)
                    ),
                );
                None
            }
        };
        let step_timeout = timeout(self, step_timeout, "step_timeout");
        let startup_timeout = timeout(self, startup_timeout, "startup_timeout");
        if !valid {
            return None;
        }
        let count = (stop - start) / step;
        let steps = count.round();
        if count > MAX_STEPS {
            let message = format!(
                "the run ({} s to {} s) has {count:e} steps of {} s; at most {MAX_STEPS:e}",
                exact(start),
                exact(stop),
                exact(step)
            );
            self.error(stop_at, "run.stop_time", message);
            return None;
        }
        // t_k = t_0 + k·h must tell every step from the next in a double.
        if start.abs().max(stop.abs()) / step > MAX_TIME_PER_STEP {
            let message = format!(
                "a step of {} s is too small for times up to {} s: consecutive steps would round to the same time",
                exact(step),
                exact(start.abs().max(stop.abs()))
            );
            self.error(step_at, "run.step_size", message);
            return None;
        }
        if (count - steps).abs() > 1e-6 * count.max(1.0) || steps < 1.0 {
            let message = format!(
                "the run ({start} s to {stop} s) is not a whole number of steps of {step} s"
            );
            self.error(stop_at, "run.stop_time", message);
            return None;
        }
        if let Some(Some(p)) = &pacing {
            if step / p.factor > MAX_PACED_STEP {
                let message = format!(
                    "a step of {step} s at {} times real time lasts {} s; at most {MAX_PACED_STEP} s",
                    p.factor,
                    step / p.factor
                );
                self.error(stop_at, "run.realtime_factor", message);
                return None;
            }
        }
        Some(RunSettings {
            start_time: start,
            step_size: step,
            steps: steps as u64,
            step_timeout: step_timeout?,
            startup_timeout: startup_timeout?,
            hosting: hosting?,
            wait: wait?,
            events: events?,
            cpus: cpus?,
            on_non_finite: on_non_finite?,
            pacing: pacing?,
        })
    }

    /// `realtime_priority = "auto"`, `"off"` or a `SCHED_FIFO` priority; a priority needs
    /// `wait = "blocking"` (`wait` as read, if it could be).
    fn realtime_priority(
        &mut self,
        table: &Table,
        wait: Option<WaitStrategy>,
    ) -> Option<RealtimePriority> {
        const KEY: &str = "run.realtime_priority";
        let Some(e) = table.get("realtime_priority") else {
            return Some(RealtimePriority::Off);
        };
        let priority = match &e.item.node {
            Node::Str(s) if s == "auto" => RealtimePriority::Auto,
            Node::Str(s) if s == "off" => RealtimePriority::Off,
            Node::Int(n) if (MIN_REALTIME_PRIORITY..=MAX_REALTIME_PRIORITY).contains(n) => {
                RealtimePriority::Fifo(*n as u8)
            }
            _ => {
                let message = format!(
                    "must be \"auto\", \"off\" or a SCHED_FIFO priority from {MIN_REALTIME_PRIORITY} to {MAX_REALTIME_PRIORITY}"
                );
                self.error(e.item.origin, KEY, message);
                return None;
            }
        };
        if let (RealtimePriority::Fifo(_), Some(w)) = (priority, wait) {
            if w != WaitStrategy::Blocking {
                let message = format!(
                    "needs wait = \"blocking\": a process that polls ('{}') under SCHED_FIFO holds its CPU",
                    w.as_str()
                );
                self.error(e.item.origin, KEY, message);
                return None;
            }
        }
        Some(priority)
    }

    /// `run.hosting`.
    fn hosting(&mut self, item: &Item) -> Option<Hosting> {
        self.hosting_at(item, "run.hosting")
    }

    /// A hosting at `key`: `run.hosting`, or a component's own `hosting`.
    pub(crate) fn hosting_at(&mut self, item: &Item, key: &str) -> Option<Hosting> {
        match self.string(item, key)? {
            "processes" => Some(Hosting::Processes),
            "in-process" => Some(Hosting::InProcess),
            other => {
                let message =
                    format!("unknown hosting '{other}'; expected 'processes' or 'in-process'");
                self.error(item.origin, key, message);
                None
            }
        }
    }

    /// `run.wait`.
    fn wait_strategy(&mut self, item: &Item) -> Option<WaitStrategy> {
        let text = self.string(item, "run.wait")?;
        WaitStrategy::parse(text).or_else(|| {
            let message =
                format!("unknown wait strategy '{text}'; expected 'blocking', 'yield' or 'spin'");
            self.error(item.origin, "run.wait", message);
            None
        })
    }

    /// `run.realtime_factor`.
    fn realtime_factor(&mut self, item: &Item) -> Option<f64> {
        let f = self.number(item, "run.realtime_factor")?;
        if (MIN_REALTIME_FACTOR..=MAX_REALTIME_FACTOR).contains(&f) {
            return Some(f);
        }
        self.error(
            item.origin,
            "run.realtime_factor",
            format!(
                "must be between {MIN_REALTIME_FACTOR:e} and {MAX_REALTIME_FACTOR:e} (simulated seconds per wall-clock second), got {}",
                exact(f)
            ),
        );
        None
    }

    /// `cpus = [0, 1]` (indices of CPUs this process may use), `"auto"` or `"any"`.
    fn cpu_placement(&mut self, item: &Item) -> Option<CpuPlacement> {
        let allowed = usable_cpus();
        let wrong = |cx: &mut Self, origin| {
            let message = format!(
                "must be \"auto\", \"any\" or a list of CPU numbers this process may use: {allowed:?}"
            );
            cx.error(origin, "run.cpus", message);
            None
        };
        let items = match &item.node {
            Node::Str(s) if s == "auto" => return Some(CpuPlacement::Auto),
            Node::Str(s) if s == "any" => return Some(CpuPlacement::Any),
            Node::Array(items) if !items.is_empty() => items,
            _ => return wrong(self, item.origin),
        };
        let mut cpus = Vec::new();
        for i in items {
            match i.node {
                Node::Int(n) if n >= 0 && allowed.contains(&(n as usize)) => cpus.push(n as usize),
                _ => return wrong(self, i.origin),
            }
        }
        Some(CpuPlacement::Cpus(cpus))
    }

    pub(crate) fn finish_plan(&mut self, components: &[components::Resolved]) -> Option<Plan> {
        let timings: Vec<_> = components
            .iter()
            .map(|c| c.spec.description.timing)
            .collect();
        let inputs: Vec<_> = components.iter().map(|c| c.spec.inputs.clone()).collect();
        match Plan::new(&timings, &inputs) {
            Ok(plan) => Some(plan),
            Err(cycle) => {
                let names: Vec<_> = cycle
                    .iter()
                    .map(|&i| components[i].spec.name.as_str())
                    .collect();
                let origin = components[cycle[0]].origin;
                let message = format!(
                    "algebraic loop: the discrete components {} feed each other within one step",
                    names.join(" -> ")
                );
                self.error(origin, "connections", message);
                None
            }
        }
    }
}

/// The CPUs this process may run on (its affinity mask).
pub fn usable_cpus() -> Vec<usize> {
    match nix::sched::sched_getaffinity(nix::unistd::Pid::from_raw(0)) {
        Ok(set) => (0..nix::sched::CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect(),
        Err(_) => (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect(),
    }
}
