//! `rate`: the largest rate of change, averaged over `window` (a duration; one step when
//! not given), rising, falling or both.

use std::collections::VecDeque;

use super::{at_time, keep_max, Check, CheckKind, CheckTable, Extreme, Found, Report, Sample, Statistic};
use cosim::display::time_text;
use crate::verdict::spec::MAX_BUFFERED_SAMPLES;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "rate"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "from",
            "until",
            "window",
            "direction",
            "min",
            "max",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["window"]
    }

    fn unit(&self, signal_unit: &str) -> String {
        per_second(signal_unit)
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let samples = if table.has("window") {
            table.steps("window")?
        } else {
            1
        };
        let direction = match table.string("direction").as_deref() {
            None if !table.has("direction") => Direction::Both,
            Some("both") => Direction::Both,
            Some("rising") => Direction::Rising,
            Some("falling") => Direction::Falling,
            Some(other) => {
                table.key_error(
                    "direction",
                    &format!("'{other}' is not one of: rising, falling, both"),
                );
                return None;
            }
            None => return None,
        };
        Some(Box::new(Rate { samples, direction }))
    }
}

/// `rad` → `rad/s`, `m/s^2` → `m/s^3`, `1` → `1/s`.
fn per_second(unit: &str) -> String {
    if unit == "1" {
        "1/s".into()
    } else if let Some(base) = unit.strip_suffix("/s^2") {
        format!("{base}/s^3")
    } else if let Some(base) = unit.strip_suffix("/s") {
        format!("{base}/s^2")
    } else {
        format!("{unit}/s")
    }
}

/// Which way a rate is limited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Rising,
    Falling,
    Both,
}

/// The largest rate of change averaged over `samples` steps, in `direction`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rate {
    pub samples: usize,
    pub direction: Direction,
}

impl Check for Rate {
    fn name(&self) -> &'static str {
        "rate"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            window: VecDeque::with_capacity((self.samples + 1).min(MAX_BUFFERED_SAMPLES)),
            best: None,
        })
    }
}

struct State {
    check: Rate,
    window: VecDeque<(f64, f64)>,
    best: Option<Extreme>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let (t, x) = (s.time, s.value);
        let samples = self.check.samples;
        self.window.push_back((t, x));
        if self.window.len() > samples + 1 {
            self.window.pop_front();
        }
        if self.window.len() == samples + 1 {
            if let Some(&(t0, x0)) = self.window.front() {
                let rate = (x - x0) / (t - t0);
                let value = match self.check.direction {
                    Direction::Rising => rate,
                    Direction::Falling => -rate,
                    Direction::Both => rate.abs(),
                };
                keep_max(&mut self.best, value, t);
            }
        }
    }

    fn found(&self, r: &Report) -> Found {
        let (name, window) = (&r.name, &r.window);
        let samples = self.check.samples;
        let Some(e) = self.best else {
            return Found::nothing(format!("fewer than {} samples{window}", samples + 1));
        };
        let what = match self.check.direction {
            Direction::Rising => "largest rise",
            Direction::Falling => "largest fall",
            Direction::Both => "largest rate of change",
        };
        let over = time_text(samples as f64 * r.step_size);
        Found::value(
            e.value,
            Some(e.time),
            format!(
                "{what} of {name}{window}, averaged over {over} s, = {} (in the {over} s ending {})",
                r.show(e.value),
                at_time(e.time)
            ),
        )
    }
}
