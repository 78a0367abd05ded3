//! `sequence`: events happen, in order; the statistic is the time from the first to the
//! last.

use super::{at_time, Check, CheckKind, CheckTable, Found, Report, Sample, Statistic, Watch};
use crate::verdict::spec::Event;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "sequence"
    }

    fn keys(&self) -> &'static [&'static str] {
        &["events", "from", "until", "min", "max"]
    }

    fn unit(&self, _: &str) -> String {
        "s".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        if !table.has("events") {
            table.error(
                "'events' is missing: events = [{ signal = \"a.b\", level = 1 }, …], at least two, in the order they must happen",
            );
            return None;
        }
        let n = match table.array_len("events") {
            Some(n) if n >= 2 => n,
            _ => {
                table.key_error(
                    "events",
                    "must be an array of at least two events, in the order they must happen",
                );
                return None;
            }
        };
        let events: Vec<Option<Event>> = (0..n).map(|i| table.event("events", Some(i))).collect();
        Some(Box::new(Sequence {
            events: events.into_iter().collect::<Option<Vec<_>>>()?,
        }))
    }
}

/// The events happen, in this order.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    pub events: Vec<Event>,
}

impl Check for Sequence {
    fn name(&self) -> &'static str {
        "sequence"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            watches: self.events.iter().map(|_| Watch::default()).collect(),
            events: self.events.clone(),
        })
    }
}

struct State {
    events: Vec<Event>,
    watches: Vec<Watch>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        for (watch, event) in self.watches.iter_mut().zip(&self.events) {
            watch.sample(event, s.time, event.quantity.value(s.outputs));
        }
    }

    fn decided(&self) -> bool {
        self.watches.iter().all(|w| w.fired.is_some())
    }

    fn found(&self, r: &Report) -> Found {
        let mut times = Vec::new();
        for (watch, event) in self.watches.iter().zip(&self.events) {
            match watch.fired {
                Some((t, _)) => times.push((t, &event.text)),
                None => {
                    return Found::failure(format!("{} never happens{}", event.text, r.window))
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
}
