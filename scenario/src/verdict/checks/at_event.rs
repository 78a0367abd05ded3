//! `at_event`: the value when an event happens (between the steps around it).

use super::{at_time, Check, CheckKind, CheckTable, Found, Report, Sample, Statistic, Watch};
use crate::verdict::spec::Event;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "at_event"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "event",
            "from",
            "until",
            "min",
            "max",
        ]
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        if !table.has("event") {
            table.error(
                "'event' is missing: event = { signal = \"component.variable\", level = <number> }",
            );
            return None;
        }
        Some(Box::new(AtEvent {
            event: table.event("event", None)?,
        }))
    }
}

/// The value when the event happens.
#[derive(Debug, Clone, PartialEq)]
pub struct AtEvent {
    pub event: Event,
}

impl Check for AtEvent {
    fn name(&self) -> &'static str {
        "at_event"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            event: self.event.clone(),
            watch: Watch::default(),
            previous: None,
            value: None,
        })
    }
}

struct State {
    event: Event,
    watch: Watch,
    previous: Option<f64>,
    /// The value and when.
    value: Option<(f64, f64)>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let x = s.value;
        let level = self.event.quantity.value(s.outputs);
        if let Some((at, f)) = self.watch.sample(&self.event, s.time, level) {
            let before = self.previous.unwrap_or(x);
            self.value = Some((before + f * (x - before), at));
        }
        self.previous = Some(x);
    }

    fn decided(&self) -> bool {
        self.value.is_some()
    }

    fn found(&self, r: &Report) -> Found {
        match self.value {
            Some((x, t)) => Found::value(
                x,
                Some(t),
                format!(
                    "{} = {} when {} ({})",
                    r.name,
                    r.show(x),
                    self.event.text,
                    at_time(t)
                ),
            ),
            None => Found::failure(format!("{} never happens{}", self.event.text, r.window)),
        }
    }
}
