//! The checks a verdict can make (`check = "<name>"`), one file per check or per family:
//! each has a [`CheckKind`] (its name, its keys, how its table is read, its statistic's
//! unit) and a [`Check`] (what it computes from its samples, as a [`Statistic`], and what
//! it says about them). The config reader and the evaluator know checks only through
//! these traits and [`KINDS`].
//!
//! A new check is a file here and one line in the `checks!` list below. A check reads its
//! table through [`CheckTable`] (which the config reader implements) and nothing here
//! depends on the evaluator.

use std::fmt::Debug;

use crate::verdict::spec::{number, DisplayUnit, Event, Quantity, Source, Tolerance};
use cosim::display::time_text;

/// Declares each check's file and registers its kinds, in the order errors list them.
macro_rules! checks {
    ($($file:ident: $($kind:ident),+;)*) => {
        $(pub mod $file;)*

        /// Every check, in the order a config error lists them.
        pub static KINDS: &[&dyn CheckKind] = &[$($(&$file::$kind),+),*];
    };
}

checks! {
    extreme: MIN, MAX, ABS_MAX;
    final_value: Kind;
    at: Kind;
    within: Kind;
    settling_time: Kind;
    overshoot: Kind;
    count: Kind;
    rate: Kind;
    gap: TIME_GAP, TIME_TO_COLLISION;
    sequence: Kind;
    at_event: Kind;
    ratio_to_peak: Kind;
}

/// The check named `name`.
pub fn kind(name: &str) -> Option<&'static dyn CheckKind> {
    KINDS.iter().copied().find(|k| k.name() == name)
}

/// A check as a config names it: the keys its table takes, and how it is read.
pub trait CheckKind: Sync {
    /// `check = "<name>"`.
    fn name(&self) -> &'static str;

    /// The keys it takes besides `check`, `description`, `enabled` and `unit` (those that
    /// are numbers may carry a unit suffix: `max_deg`, `from_s`). A check without `signal`
    /// samples no signal; one with `reference` may subtract one.
    fn keys(&self) -> &'static [&'static str];

    /// Those of its own keys (not the bounds or the window) that are numbers with a unit,
    /// and so may carry a unit suffix.
    fn quantities(&self) -> &'static [&'static str] {
        &[]
    }

    /// The statistic's SI unit, given the signal's (`s` when there is no signal).
    fn unit(&self, signal_unit: &str) -> String {
        signal_unit.to_string()
    }

    /// The check's own keys, read after the signal, the window, the condition and the
    /// bounds; `None` when they are wrong (then reported).
    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>>;
}

/// A verdict's table as a check reads it. Every method reports what is wrong with the key
/// it reads, at that key, and returns `None` for a key that is absent or wrong.
pub trait CheckTable {
    /// Whether the table has the key (under any unit suffix).
    fn has(&self, key: &str) -> bool;

    /// An error about the whole table.
    fn error(&mut self, message: &str);

    /// An error at `key` (at the table when absent).
    fn key_error(&mut self, key: &str, message: &str);

    /// A string.
    fn string(&mut self, key: &str) -> Option<String>;

    /// A number in the signal's unit, and the unit it was written in.
    fn in_signal_unit(&mut self, key: &str) -> Option<(f64, Option<&'static str>)>;

    /// Shows the statistic in `unit` (the unit a number was written in), unless a bound or
    /// an earlier number gave one.
    fn note_unit(&mut self, unit: Option<&'static str>);

    /// A time [s]: a number, a constant of the run, or one with an offset.
    fn time(&mut self, key: &str) -> Option<f64>;

    /// A duration as a whole number of steps, at most [`crate::verdict::spec::MAX_BUFFERED_SAMPLES`].
    fn steps(&mut self, key: &str) -> Option<usize>;

    /// `tolerance`, in the signal's unit or in % of the target.
    fn tolerance(&mut self) -> Option<Tolerance>;

    /// A speed signal in m/s.
    fn speed(&mut self, key: &str) -> Option<Source>;

    /// The number of items of an array, `None` when the key is absent or not an array.
    fn array_len(&self, key: &str) -> Option<usize>;

    /// An event: the key's table, or item `index` of its array.
    fn event(&mut self, key: &str, index: Option<usize>) -> Option<Event>;

    /// Reports a time before the run's start.
    fn not_before_start(&mut self, key: &str, time: f64);

    /// The window as it is sampled: its start and end [s] (the run's when not given).
    fn window(&self) -> (f64, f64);

    /// The run's step [s].
    fn step_size(&self) -> f64;

    /// The sampled signal's name and SI unit (empty and `s` without a signal).
    fn signal(&self) -> (&str, &str);
}

/// A check, read: what a verdict computes from its samples.
pub trait Check: CloneCheck + Debug + Send + Sync {
    /// The check's name as a config writes it.
    fn name(&self) -> &'static str;

    /// The last time whose sample the check needs, given the window's end (`None`: the
    /// run's end).
    fn needs_until(&self, until: Option<f64>) -> Option<f64> {
        until
    }

    /// The band the samples must stay in, for a check that is its own bound (then the
    /// verdict's `min` and `max` do not apply).
    fn band(&self) -> Option<(f64, f64)> {
        None
    }

    /// A fresh running state, before the window's first sample.
    fn start(&self) -> Box<dyn Statistic>;
}

/// A check's running state: it sees the window's samples, then says what it found.
pub trait Statistic: Send {
    fn sample(&mut self, sample: &Sample);

    /// Whether what it found cannot change any more (every event has happened), so that
    /// a run that stops early does not leave it unevaluated.
    fn decided(&self) -> bool {
        false
    }

    fn found(&self, report: &Report) -> Found;
}

/// So that a boxed [`Check`] clones.
pub trait CloneCheck {
    fn clone_box(&self) -> Box<dyn Check>;
}

impl<T: Check + Clone + 'static> CloneCheck for T {
    fn clone_box(&self) -> Box<dyn Check> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Check> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// One sample of a verdict's window.
pub struct Sample<'a> {
    pub time: f64,
    /// The verdict's quantity (0 for a check without a signal).
    pub value: f64,
    /// Every output, for the check's other signals.
    pub outputs: &'a [Vec<f64>],
    /// Whether the verdict's condition holds.
    pub gated: bool,
}

/// What a check's message is made of, besides its statistic.
pub struct Report<'a> {
    /// How the statistic is shown (the verdict's display unit).
    pub display: &'a DisplayUnit,
    /// The sampled quantity (none without a signal).
    pub quantity: Option<&'a Quantity>,
    /// The run's step [s].
    pub step_size: f64,
    /// The sampled quantity's name (empty without a signal).
    pub name: String,
    /// ` from 5 s to 10 s`, as far as the window was given or observed.
    pub window: String,
    /// ` while scc.mode = 1`, for a condition.
    pub gate: String,
    /// The window's first sample time.
    pub first_time: Option<f64>,
}

impl Report<'_> {
    /// A value of the statistic as shown.
    pub fn show(&self, x: f64) -> String {
        self.display.show(x)
    }

    /// A value of the signal as shown (in SI).
    pub fn signal_show(&self, x: f64) -> String {
        match self.quantity {
            Some(q) => DisplayUnit::si(&q.unit).show(x),
            None => self.show(x),
        }
    }

    /// The band `[lower, upper]` as shown, and a range of values.
    pub fn band(&self, lower: f64, upper: f64) -> String {
        self.display.band(lower, upper)
    }

    /// `-1.2 to 3.4 m`.
    pub fn range(&self, lo: f64, hi: f64) -> String {
        format!("{} to {}", number(lo / self.display.factor), self.show(hi))
    }
}

/// A statistic and what to say about it.
pub struct Found {
    /// How to show the statistic, when not as its value (a band check shows the range).
    pub shown: Option<String>,
    pub value: Option<f64>,
    pub time: Option<f64>,
    /// What was found, without the verdict's judgement.
    pub text: String,
    /// Set when the check itself fails (an event that never happens, a signal that never
    /// settles), whatever the bounds say.
    pub failure: Option<String>,
    /// Set when there is nothing to judge (no sample where the condition holds).
    pub nothing: Option<String>,
}

impl Found {
    pub fn value(value: f64, time: Option<f64>, text: String) -> Self {
        Found {
            shown: None,
            value: Some(value),
            time,
            text,
            failure: None,
            nothing: None,
        }
    }

    pub fn failure(text: String) -> Self {
        Found {
            shown: None,
            value: None,
            time: None,
            text: text.clone(),
            failure: Some(text),
            nothing: None,
        }
    }

    pub fn nothing(text: String) -> Self {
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

/// Times within this of each other are the same instant (`t_k = t_0 + k·h` is a rounded
/// product).
pub fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// `at 1.5 s`.
pub fn at_time(t: f64) -> String {
    format!("at {} s", time_text(t))
}

/// Linear interpolation at `at` between the previous sample and `(t, x)`.
pub fn interpolate(previous: Option<(f64, f64)>, at: f64, t: f64, x: f64) -> f64 {
    match previous {
        Some((t0, x0)) if (t - at).abs() > time_tolerance(at) && t > t0 => {
            x0 + (x - x0) * (at - t0) / (t - t0)
        }
        _ => x,
    }
}

/// The extreme of a statistic and when it happened.
#[derive(Debug, Clone, Copy)]
pub struct Extreme {
    pub value: f64,
    pub time: f64,
}

pub fn keep_max(slot: &mut Option<Extreme>, value: f64, time: f64) {
    if slot.is_none_or(|e| value > e.value) {
        *slot = Some(Extreme { value, time });
    }
}

pub fn keep_min(slot: &mut Option<Extreme>, value: f64, time: f64) {
    if slot.is_none_or(|e| value < e.value) {
        *slot = Some(Extreme { value, time });
    }
}

/// The first time a quantity reaches a level.
#[derive(Default)]
pub struct Watch {
    side: Option<f64>,
    previous: Option<(f64, f64)>,
    /// When it fired: the time (between steps) and where between the two steps (0..1).
    pub fired: Option<(f64, f64)>,
}

impl Watch {
    /// Sees `x` at `t`; returns the crossing when this sample completes it.
    pub fn sample(&mut self, event: &Event, t: f64, x: f64) -> Option<(f64, f64)> {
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

#[cfg(test)]
mod tests {
    use super::KINDS;

    #[test]
    fn every_check_is_registered_once_and_takes_its_numbers() {
        for (i, kind) in KINDS.iter().enumerate() {
            let name = kind.name();
            assert!(KINDS[..i].iter().all(|k| k.name() != name), "{name} twice");
            for key in kind.quantities() {
                assert!(kind.keys().contains(key), "{name} does not take {key}");
            }
        }
    }
}
