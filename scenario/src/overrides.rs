//! Overrides (libcosim's "manipulators"): a component's input or output held at a value
//! from a step boundary on, or released again; or a tunable parameter set from a step
//! boundary on (released: back to its value before the first override). They come from
//! the scenario's `[[overrides]]`, from an `overrides.csv` of an earlier run
//! (`--overrides FILE`), or from a run's control handle; every one applied is recorded in
//! the run folder's `overrides.csv`, which is also the file `--overrides` reads, so that a
//! re-run applies the same overrides at the same steps.

use std::path::{Path, PathBuf};

use crate::context::{join, Context};
use crate::document::{Entry, Node};
use crate::kinds::ProcessEntry;
use crate::model::{ComponentSpec, Hosting, RunSettings, Scenario};
use crate::suggest::did_you_mean;

pub use crate::held::{Override, Port, Target, BY_SCENARIO, CSV_HEADER, RELEASE};

/// Why an override cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    #[error("unknown signal '{signal}': {why}")]
    UnknownSignal { signal: String, why: String },
    #[error("'{signal}' cannot be overridden: {why}")]
    NotOverridable { signal: String, why: String },
    #[error("the value of '{signal}' must be a finite number, not {value}")]
    NotFinite { signal: String, value: f64 },
    #[error("who '{who}' must be one word of letters, digits, '_' or '-'")]
    BadWho { who: String },
    #[error("{}: {reason}", path.display())]
    File { path: PathBuf, reason: String },
    #[error("{}, line {line}: {reason}", path.display())]
    Line {
        path: PathBuf,
        line: usize,
        reason: String,
    },
}

/// Largest overrides file read [bytes].
const MAX_FILE_BYTES: u64 = 64 << 20;

/// What an override may name in one scenario: every component's inputs, outputs and
/// parameters, each with its port or why it cannot be overridden. Made once per run
/// (the control handle checks a name against it from any thread).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OverrideTable {
    components: Vec<TableComponent>,
}

#[derive(Debug, Clone, PartialEq)]
struct TableComponent {
    name: String,
    /// Per variable: its port, or why it cannot be overridden.
    variables: Vec<(String, Result<Port, String>)>,
}

impl OverrideTable {
    /// The variable `signal` (`component.input` or `component.output`) names, if an
    /// override can hold it.
    pub fn target(&self, signal: &str) -> Result<Target, OverrideError> {
        let unknown = |why: String| OverrideError::UnknownSignal {
            signal: signal.to_string(),
            why,
        };
        // The longest component name the signal starts with (names may hold dots).
        let found = self
            .components
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                signal.len() > c.name.len() + 1
                    && signal.starts_with(c.name.as_str())
                    && signal.as_bytes()[c.name.len()] == b'.'
            })
            .max_by_key(|(_, c)| c.name.len());
        let Some((c, spec)) = found else {
            let component = signal.split_once('.').map_or(signal, |(c, _)| c);
            let names = self.components.iter().map(|c| c.name.as_str());
            return Err(unknown(format!(
                "no component '{component}'{}; a signal is component.input, component.output or component.parameter (a tunable one)",
                did_you_mean(component, names)
            )));
        };
        let variable = &signal[spec.name.len() + 1..];
        match spec.variables.iter().find(|(name, _)| name == variable) {
            Some((_, Ok(port))) => Ok(Target {
                component: c,
                port: *port,
            }),
            Some((_, Err(why))) => Err(OverrideError::NotOverridable {
                signal: signal.into(),
                why: why.clone(),
            }),
            None => {
                let candidates = spec
                    .variables
                    .iter()
                    .filter(|(_, p)| p.is_ok())
                    .map(|(n, _)| n.as_str());
                Err(unknown(format!(
                    "component '{}' has no input, output or tunable parameter '{variable}'{}",
                    spec.name,
                    did_you_mean(variable, candidates)
                )))
            }
        }
    }

    /// Every signal an override can hold, in the components' order: inputs, outputs,
    /// then tunable parameters.
    pub fn names(&self) -> Vec<String> {
        self.components
            .iter()
            .flat_map(|c| {
                c.variables
                    .iter()
                    .filter(|(_, p)| p.is_ok())
                    .map(move |(v, _)| format!("{}.{v}", c.name))
            })
            .collect()
    }

    /// The override of `signal` to `value` (`None`: release) from step `step` on, by
    /// `who`, checked.
    pub fn make(
        &self,
        step: u64,
        signal: &str,
        value: Option<f64>,
        who: &str,
    ) -> Result<Override, OverrideError> {
        let target = self.target(signal)?;
        if let Some(v) = value.filter(|v| !v.is_finite()) {
            return Err(OverrideError::NotFinite {
                signal: signal.into(),
                value: v,
            });
        }
        let word = !who.is_empty()
            && who.len() <= 64
            && who
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !word {
            return Err(OverrideError::BadWho { who: who.into() });
        }
        Ok(Override {
            step,
            signal: signal.to_string(),
            target,
            value,
            who: who.to_string(),
        })
    }
}

impl OverrideTable {
    /// What overrides may name among `components`, hosted as their own `hosting` or
    /// else the run's says.
    pub fn of<'c>(
        components: impl IntoIterator<Item = &'c ComponentSpec>,
        run_hosting: Hosting,
    ) -> OverrideTable {
        let components = components
            .into_iter()
            .map(|spec| {
                let d = &spec.description;
                let program = matches!(spec.kind.process(), ProcessEntry::Program { .. })
                    && spec.hosting.unwrap_or(run_hosting) == Hosting::Processes;
                let reachable = |port: Port| {
                    if program {
                        Err(format!(
                            "component '{}' is a program of its own, which the bench cannot reach into (only its tunable parameters can be overridden)",
                            spec.name
                        ))
                    } else {
                        Ok(port)
                    }
                };
                let mut variables: Vec<(String, Result<Port, String>)> = Vec::new();
                for (i, v) in d.inputs().enumerate() {
                    variables.push((v.name.clone(), reachable(Port::Input(i))));
                }
                for (i, v) in d.outputs().enumerate() {
                    variables.push((v.name.clone(), reachable(Port::Output(i))));
                }
                for (i, v) in d.tunables().enumerate() {
                    // The agent sets no parameter mid-run: its inputs and outputs are held
                    // here, on this side of the link.
                    let port = match &spec.host {
                        Some(host) => Err(format!(
                            "component '{}' runs on host '{host}', and a tunable parameter is set only on components of this machine (its inputs and outputs can be overridden)",
                            spec.name
                        )),
                        // A program reads its tunable parameters' lines of the live
                        // file itself (docs/PROTOCOL.md, section 2.3).
                        None => Ok(Port::Parameter(i)),
                    };
                    variables.push((v.name.clone(), port));
                }
                let tunable: Vec<&str> = d.tunables().map(|v| v.name.as_str()).collect();
                let not_tunable = if tunable.is_empty() {
                    format!(
                        "it is a parameter that is not tunable, and component '{}' has no tunable parameter; only inputs, outputs and tunable parameters can be overridden (set a parameter with --set before the run)",
                        spec.name
                    )
                } else {
                    format!(
                        "it is a parameter that is not tunable; the tunable parameters of component '{}' are {} (set another parameter with --set before the run)",
                        spec.name,
                        tunable.join(", ")
                    )
                };
                for v in &d.variables {
                    if v.causality == cosim::Causality::Parameter && !v.is_tunable() {
                        variables.push((v.name.clone(), Err(not_tunable.clone())));
                    }
                }
                TableComponent {
                    name: spec.name.clone(),
                    variables,
                }
            })
            .collect();
        OverrideTable { components }
    }
}

impl Scenario {
    /// What overrides of this scenario may name.
    pub fn override_table(&self) -> OverrideTable {
        OverrideTable::of(&self.components, self.run.hosting)
    }

    /// The overrides of an `overrides.csv` (an earlier run's), checked against this
    /// scenario: each at the step the file gives, which must be at the same time here.
    pub fn read_overrides(&self, path: &Path) -> Result<Vec<Override>, OverrideError> {
        self.read_overrides_of(path, None)
    }

    /// [`Scenario::read_overrides`], keeping only those of component `only` if given
    /// (the re-run of one component of a run).
    pub fn read_overrides_of(
        &self,
        path: &Path,
        only: Option<&str>,
    ) -> Result<Vec<Override>, OverrideError> {
        let file = |reason: String| OverrideError::File {
            path: path.to_path_buf(),
            reason,
        };
        let metadata = std::fs::metadata(path).map_err(|e| file(e.to_string()))?;
        if !metadata.is_file() || metadata.len() > MAX_FILE_BYTES {
            return Err(file(format!(
                "not a regular file of at most {} MiB",
                MAX_FILE_BYTES >> 20
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| file(e.to_string()))?;
        let mut lines = text.lines();
        if lines.next() != Some(CSV_HEADER) {
            return Err(file(format!(
                "not an overrides.csv: its first line must be '{CSV_HEADER}'"
            )));
        }
        let table = self.override_table();
        let mut out: Vec<Override> = Vec::new();
        for (i, line) in lines.enumerate() {
            let bad = |reason: String| OverrideError::Line {
                path: path.to_path_buf(),
                line: i + 2,
                reason,
            };
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() < 5 {
                return Err(bad(format!(
                    "{} fields where '{CSV_HEADER}' has 5",
                    fields.len()
                )));
            }
            // Only the signal may hold commas (a matrix element, `m.D[1,2]`): the two
            // fields before it and the two after it are numbers and words.
            let n = fields.len();
            let (step, time, value, who) = (fields[0], fields[1], fields[n - 2], fields[n - 1]);
            let signal = &line[fields[0].len() + fields[1].len() + 2
                ..line.len() - fields[n - 1].len() - fields[n - 2].len() - 2];
            let of = |c: &str| {
                signal.len() > c.len()
                    && signal.starts_with(c)
                    && signal.as_bytes()[c.len()] == b'.'
            };
            if only.is_some_and(|c| !of(c)) {
                continue;
            }
            let step: u64 = step
                .parse()
                .map_err(|_| bad(format!("step '{step}' is not a whole number")))?;
            if step > self.run.steps {
                return Err(bad(format!(
                    "step {step} is beyond this run's last step {}",
                    self.run.steps
                )));
            }
            if out.last().is_some_and(|o| o.step > step) {
                return Err(bad(format!("step {step} comes after a later step")));
            }
            let time: f64 = time
                .parse()
                .map_err(|_| bad(format!("time '{time}' is not a number")))?;
            let here = self.run.time(step);
            if (here - time).abs() > 1e-9 * here.abs().max(1.0) {
                return Err(bad(format!(
                    "step {step} is at t = {} s in this run, the file says {} s: was it recorded with another step size or start time?",
                    cosim::display::time_text(here),
                    cosim::display::time_text(time)
                )));
            }
            let value = match value {
                RELEASE => None,
                v => Some(v.parse::<f64>().map_err(|_| {
                    bad(format!("value '{v}' is neither a number nor '{RELEASE}'"))
                })?),
            };
            let made = table
                .make(step, signal, value, who)
                .map_err(|e| bad(e.to_string()))?;
            out.push(made);
        }
        Ok(out)
    }
}

/// The overrides of `[[overrides]]` checked against the components (every mistake an
/// error at its place), in step order; two of one step apply in the config's order.
pub(crate) fn check_declared(
    cx: &mut Context,
    declared: Vec<Declared>,
    table: &OverrideTable,
    run: Option<&RunSettings>,
) -> Vec<Override> {
    let mut overrides = Vec::new();
    for d in declared {
        let step = run.map_or(0, |r| first_step_at(r.start_time, r.step_size, d.at));
        match table.make(step, &d.signal, d.value, BY_SCENARIO) {
            Ok(o) => overrides.push(o),
            Err(e) => cx.error(d.origin, &d.key, e.to_string()),
        }
    }
    overrides.sort_by_key(|o| o.step);
    overrides
}

/// The first step whose instant is at or after `at` (to round-off).
pub fn first_step_at(start_time: f64, step_size: f64, at: f64) -> u64 {
    let k = ((at - start_time) / step_size - 1e-9).ceil();
    if k <= 0.0 {
        0
    } else {
        k as u64
    }
}

/// What `[[overrides]]` says: `at`, `signal`, and `value` or `release = true`.
pub(crate) struct Declared {
    pub at: f64,
    pub signal: String,
    pub value: Option<f64>,
    pub origin: crate::document::Origin,
    pub key: String,
}

/// Reads `[[overrides]]` (checked against the components once the scenario is made).
pub(crate) fn read(
    cx: &mut Context,
    entry: Option<&Entry>,
    run: Option<&RunSettings>,
) -> Vec<Declared> {
    let Some(entry) = entry else {
        return Vec::new();
    };
    let Node::Array(items) = &entry.item.node else {
        let message = "must be an array of tables: [[overrides]] at = 2.0, signal = \"road.mu\", value = 0.4 (or release = true)";
        cx.error(entry.item.origin, "overrides", message);
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let key = format!("overrides[{i}]");
        let Some(table) = cx.table_item(item, &key) else {
            continue;
        };
        cx.check_keys(table, &key, &["at", "signal", "value", "release"]);
        let at = match table.get("at") {
            Some(e) => cx.number(&e.item, &join(&key, "at")),
            None => {
                cx.error(
                    item.origin,
                    &key,
                    "an override needs 'at', the time [s] it applies from",
                );
                None
            }
        };
        let signal = match table.get("signal") {
            Some(e) => cx
                .string(&e.item, &join(&key, "signal"))
                .map(str::to_string),
            None => {
                cx.error(
                    item.origin,
                    &key,
                    "an override needs 'signal', the \"component.variable\" it holds",
                );
                None
            }
        };
        let value = table.get("value");
        let release = table.get("release");
        let value = match (value, release) {
            (Some(v), None) => match cx.number(&v.item, &join(&key, "value")) {
                Some(x) if x.is_finite() => Some(Some(x)),
                Some(x) => {
                    cx.error(
                        v.item.origin,
                        &join(&key, "value"),
                        format!("must be finite, not {x}"),
                    );
                    None
                }
                None => None,
            },
            (None, Some(r)) => match r.item.node {
                Node::Bool(true) => Some(None),
                _ => {
                    let message = "must be true (leave it out to set a value)";
                    cx.error(r.item.origin, &join(&key, "release"), message);
                    None
                }
            },
            (Some(_), Some(r)) => {
                let message = "an override either sets a 'value' or is a 'release', not both";
                cx.error(r.key_origin, &join(&key, "release"), message);
                None
            }
            (None, None) => {
                let message = "an override needs 'value' (a number) or 'release = true'";
                cx.error(item.origin, &key, message);
                None
            }
        };
        if let (Some(at), Some(run)) = (at, run) {
            let stop = run.time(run.steps);
            if !(run.start_time..=stop).contains(&at) {
                let message = format!(
                    "at = {at} s is outside the run ({} s to {} s)",
                    cosim::display::time_text(run.start_time),
                    cosim::display::time_text(stop)
                );
                let origin = table.get("at").map_or(item.origin, |e| e.item.origin);
                cx.error(origin, &join(&key, "at"), message);
                continue;
            }
        }
        if let (Some(at), Some(signal), Some(value)) = (at, signal, value) {
            let origin = table.get("signal").map_or(item.origin, |e| e.item.origin);
            out.push(Declared {
                at,
                signal,
                value,
                origin,
                key: join(&key, "signal"),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_instant_on_the_grid_is_its_own_step_and_one_between_the_next() {
        assert_eq!(first_step_at(0.0, 0.001, 2.0), 2000);
        assert_eq!(first_step_at(0.0, 0.001, 2.0005), 2001);
        assert_eq!(first_step_at(0.0, 0.001, 0.0), 0);
        assert_eq!(first_step_at(1.0, 0.1, 1.3), 3);
    }
}
