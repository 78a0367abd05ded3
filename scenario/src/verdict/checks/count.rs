//! `count`: changes of value, or crossings of `level`.

use super::{Check, CheckKind, CheckTable, Found, Report, Sample, Statistic};

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "count"
    }

    fn keys(&self) -> &'static [&'static str] {
        &["signal", "from", "until", "level", "min", "max"]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["level"]
    }

    fn unit(&self, _: &str) -> String {
        "1".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        Some(Box::new(Count {
            level: table.in_signal_unit("level").map(|l| l.0),
        }))
    }
}

/// Changes of value (`level` None) or crossings of `level`.
#[derive(Debug, Clone, PartialEq)]
pub struct Count {
    pub level: Option<f64>,
}

impl Check for Count {
    fn name(&self) -> &'static str {
        "count"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            level: self.level,
            previous: None,
            side: None,
            count: 0,
        })
    }
}

struct State {
    level: Option<f64>,
    previous: Option<f64>,
    side: Option<f64>,
    count: u64,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let x = s.value;
        match self.level {
            None => {
                if self.previous.is_some_and(|p| p != x) {
                    self.count += 1;
                }
                self.previous = Some(x);
            }
            Some(level) => {
                let d = x - level;
                if d != 0.0 {
                    if self.side.is_some_and(|s| s != d.signum()) {
                        self.count += 1;
                    }
                    self.side = Some(d.signum());
                }
            }
        }
    }

    fn found(&self, r: &Report) -> Found {
        let what = match self.level {
            None => "changes of value".to_string(),
            Some(l) => format!("crossings of {}", r.signal_show(l)),
        };
        let count = self.count;
        Found::value(
            count as f64,
            None,
            format!("{count} {what} of {}{}", r.name, r.window),
        )
    }
}
