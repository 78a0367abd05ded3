//! What the page may ask of a running run. The server only parses a request into a
//! [`Command`] and hands it to the [`RunControl`] it was given; whoever owns the run
//! (the command line) decides what each does. A command this build cannot carry out is
//! refused with [`ControlError::NotAvailable`], and the page shows it disabled.

use serde_json::Value;

/// One request to change a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Pause,
    Resume,
    /// One step, then paused again.
    Step,
    /// Run on to simulated time `t` [s], then pause.
    RunTo(f64),
    /// End the run at the next step boundary.
    Stop,
    /// Hold `signal` (`component.variable`, an input or a tunable parameter) at `value`
    /// from the next step boundary on.
    SetOverride {
        signal: String,
        value: f64,
    },
    /// Let `signal` go back to what the run gives it.
    ReleaseOverride {
        signal: String,
    },
}

/// Every command's name, as the page and the JSON body name it.
pub const COMMANDS: [&str; 7] = [
    "pause",
    "resume",
    "step",
    "run_to",
    "stop",
    "set_override",
    "release_override",
];

impl Command {
    pub fn name(&self) -> &'static str {
        match self {
            Command::Pause => "pause",
            Command::Resume => "resume",
            Command::Step => "step",
            Command::RunTo(_) => "run_to",
            Command::Stop => "stop",
            Command::SetOverride { .. } => "set_override",
            Command::ReleaseOverride { .. } => "release_override",
        }
    }

    /// The command a request's JSON body names: `{"command": "run_to", "time": 2.5}`,
    /// `{"command": "set_override", "signal": "road.mu", "value": 0.4}`.
    pub fn from_json(body: &Value) -> Result<Command, ControlError> {
        let bad = |why: String| ControlError::BadRequest(why);
        let name = body
            .get("command")
            .and_then(Value::as_str)
            .ok_or_else(|| bad("expected a JSON object with \"command\"".into()))?;
        let number = |key: &str| {
            body.get(key)
                .and_then(Value::as_f64)
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("\"{name}\" needs a finite number \"{key}\"")))
        };
        let signal = || {
            body.get("signal")
                .and_then(Value::as_str)
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .ok_or_else(|| {
                    bad(format!(
                        "\"{name}\" needs a \"signal\" (component.variable)"
                    ))
                })
        };
        Ok(match name {
            "pause" => Command::Pause,
            "resume" => Command::Resume,
            "step" => Command::Step,
            "run_to" => Command::RunTo(number("time")?),
            "stop" => Command::Stop,
            "set_override" => Command::SetOverride {
                signal: signal()?,
                value: number("value")?,
            },
            "release_override" => Command::ReleaseOverride { signal: signal()? },
            other => {
                return Err(bad(format!(
                    "unknown command \"{other}\"; known: {}",
                    COMMANDS.join(", ")
                )))
            }
        })
    }
}

/// Why a command was not carried out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The request does not name a command correctly.
    #[error("{0}")]
    BadRequest(String),
    /// This build has no way to do it yet.
    #[error("{0} is not available in this build")]
    NotAvailable(&'static str),
    /// No run to change (the browser of finished runs, or a run that ended).
    #[error("no run is going on")]
    NoRun,
    /// The run refused it (an unknown signal, a time in the past, ...).
    #[error("{0}")]
    Refused(String),
}

/// What carries out the page's commands on a run.
pub trait RunControl: Send + Sync {
    /// Whether `command` (one of [`COMMANDS`]) can be carried out at all in this build.
    fn available(&self, command: &str) -> bool;
    /// Carries `command` out; the text says what was done.
    fn command(&self, command: &Command) -> Result<String, ControlError>;
    /// What the run's owner knows of it beyond the feed, laid over the feed's status:
    /// e.g. `{"state": "paused", "overrides": [...]}`. None: nothing more.
    fn status(&self) -> Option<Value> {
        None
    }
}

/// The control of no run: the browser of finished runs.
pub struct NoControl;

impl RunControl for NoControl {
    fn available(&self, _: &str) -> bool {
        false
    }

    fn command(&self, _: &Command) -> Result<String, ControlError> {
        Err(ControlError::NoRun)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn commands_are_read_from_json() {
        let read = |v: Value| Command::from_json(&v);
        assert_eq!(read(json!({"command": "pause"})), Ok(Command::Pause));
        assert_eq!(
            read(json!({"command": "run_to", "time": 2.5})),
            Ok(Command::RunTo(2.5))
        );
        assert_eq!(
            read(json!({"command": "set_override", "signal": "road.mu", "value": 0.4})),
            Ok(Command::SetOverride {
                signal: "road.mu".into(),
                value: 0.4
            })
        );
        for bad in [
            json!({}),
            json!({"command": "jump"}),
            json!({"command": "run_to"}),
            json!({"command": "set_override", "value": 1.0}),
            json!({"command": "set_override", "signal": "a.b"}),
        ] {
            let e = read(bad.clone()).unwrap_err();
            assert!(matches!(e, ControlError::BadRequest(_)), "{bad}: {e:?}");
        }
        // Every name read is listed, and back.
        for name in COMMANDS {
            let body = json!({"command": name, "time": 1.0, "signal": "a.b", "value": 1.0});
            assert_eq!(read(body).unwrap().name(), name);
        }
    }
}
