//! `at`: the value at a time, linear between the steps around it.

use super::{
    at_time, interpolate, time_tolerance, Check, CheckKind, CheckTable, Found, Report, Sample,
    Statistic,
};
use cosim::display::time_text;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "at"
    }

    fn keys(&self) -> &'static [&'static str] {
        &["signal", "reference", "at", "min", "max"]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["at"]
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let Some(time) = table.time("at") else {
            if !table.has("at") {
                table.error("'at' is missing: the time of the value [s]");
            }
            return None;
        };
        table.not_before_start("at", time);
        Some(Box::new(At { time }))
    }
}

/// The value at `time`, linear between the steps around it.
#[derive(Debug, Clone, PartialEq)]
pub struct At {
    pub time: f64,
}

impl Check for At {
    fn name(&self) -> &'static str {
        "at"
    }

    fn needs_until(&self, _: Option<f64>) -> Option<f64> {
        Some(self.time)
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            time: self.time,
            previous: None,
            value: None,
        })
    }
}

struct State {
    time: f64,
    previous: Option<(f64, f64)>,
    value: Option<f64>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let (t, x) = (s.time, s.value);
        if self.value.is_none() && t >= self.time - time_tolerance(self.time) {
            self.value = Some(interpolate(self.previous, self.time, t, x));
        }
        self.previous = Some((t, x));
    }

    fn found(&self, r: &Report) -> Found {
        match self.value {
            Some(x) => Found::value(
                x,
                Some(self.time),
                format!("{} = {} {}", r.name, r.show(x), at_time(self.time)),
            ),
            None => Found::nothing(format!("no sample at {} s", time_text(self.time))),
        }
    }
}
