//! `time_gap` and `time_to_collision`: the smallest clearance (the signal, in m) over a
//! speed, or over the speed at which it closes in on a lead (`speed − lead_speed`).

use super::{at_time, keep_min, Check, CheckKind, CheckTable, Extreme, Found, Report, Sample, Statistic};
use crate::verdict::spec::Source;

/// `time_to_collision` when it has a lead, else `time_gap`.
pub struct Kind {
    lead: bool,
}

pub const TIME_GAP: Kind = Kind { lead: false };
pub const TIME_TO_COLLISION: Kind = Kind { lead: true };

fn name(lead: bool) -> &'static str {
    if lead {
        "time_to_collision"
    } else {
        "time_gap"
    }
}

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        name(self.lead)
    }

    fn keys(&self) -> &'static [&'static str] {
        if self.lead {
            &[
                "signal",
                "speed",
                "lead_speed",
                "from",
                "until",
                "when",
                "min",
                "max",
            ]
        } else {
            &["signal", "speed", "from", "until", "when", "min", "max"]
        }
    }

    fn unit(&self, _: &str) -> String {
        "s".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let (signal_name, signal_unit) = table.signal();
        if signal_unit != "m" {
            let message = format!(
                "{signal_name} is in {signal_unit}; a {} divides a clearance in m by a speed",
                self.name()
            );
            table.key_error("signal", &message);
        }
        let speed = table.speed("speed")?;
        let lead_speed = if self.lead {
            Some(table.speed("lead_speed")?)
        } else {
            None
        };
        Some(Box::new(Gap { speed, lead_speed }))
    }
}

/// The smallest `quantity / speed` (while the speed is positive), or with a lead, the
/// smallest `quantity / (speed − lead_speed)` (while closing in).
#[derive(Debug, Clone, PartialEq)]
pub struct Gap {
    pub speed: Source,
    pub lead_speed: Option<Source>,
}

impl Check for Gap {
    fn name(&self) -> &'static str {
        name(self.lead_speed.is_some())
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            best: None,
            samples: 0,
        })
    }
}

struct State {
    check: Gap,
    best: Option<Extreme>,
    samples: u64,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        if !s.gated {
            return;
        }
        let speed = self.check.speed.value(s.outputs);
        let closing = match &self.check.lead_speed {
            None => speed,
            Some(lead) => speed - lead.value(s.outputs),
        };
        self.samples += 1;
        if closing > 0.0 {
            keep_min(&mut self.best, s.value / closing, s.time);
        }
    }

    fn found(&self, r: &Report) -> Found {
        let (window, gate) = (&r.window, &r.gate);
        let what = if self.check.lead_speed.is_none() {
            "time gap"
        } else {
            "time to collision"
        };
        if self.samples == 0 {
            return Found::nothing(format!("no sample{window}{gate}"));
        }
        match self.best {
            Some(e) => Found::value(
                e.value,
                Some(e.time),
                format!(
                    "smallest {what}{window}{gate} = {} {}",
                    r.show(e.value),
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
}
