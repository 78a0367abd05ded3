//! Overrides where the components are: what each component has held ([`Held`]), applied
//! to its inputs before a step and to its outputs after it, and the tunable parameters
//! set since its last step, given to it before the step; the same code in the
//! orchestrator (in-process, and the components the master steps) and in a component
//! process ([`Overridable`]), so that both hostings give the same log.
//!
//! A component process learns of the overrides from the run's live file
//! (`components/overrides.live`, [`LIVE_FILE`]): the master appends an override's line
//! before it ticks the step the override applies from, and the process reads the lines
//! new since its last step before each step (one `fstat` per step; the file exists only
//! in runs that can have overrides). The tick, sent after the write, orders the two. A
//! program in another language that declares tunable parameters reads the same file
//! (its launch file names it, `overrides`) for its `p` lines (docs/PROTOCOL.md, 2.3).

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use cosim::{Component, ComponentError, ModelDescription, Parameters, Stepped, Value};
use scenario::overrides::{Override, Port};

/// The live file of a run of processes, in its components folder.
pub const LIVE_FILE: &str = "overrides.live";

/// What one component has held: per input and per output, the value it is held at; and
/// the tunable parameters to set before its next step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Held {
    inputs: Vec<Option<f64>>,
    outputs: Vec<Option<f64>>,
    /// Whether anything is held (the common case, nothing, costs one branch per step).
    any: bool,
    /// Per tunable parameter (description order): its name and the value it had before
    /// any override, which a release sets back (`None`: the component was given none).
    tunables: Vec<(String, Option<f64>)>,
    /// Tunable parameters set since the last step: `(index, value)`.
    retune: Vec<(usize, f64)>,
}

impl Held {
    pub fn new(inputs: usize, outputs: usize) -> Held {
        Held {
            inputs: vec![None; inputs],
            outputs: vec![None; outputs],
            ..Held::default()
        }
    }

    /// What a component of `description`, given `parameters`, can have held.
    pub fn of(description: &ModelDescription, parameters: &Parameters) -> Held {
        let tunables = description
            .tunables()
            .map(|v| {
                let given = match parameters.get(&v.name).or(v.start.as_ref()) {
                    Some(Value::Real(x)) => Some(*x),
                    Some(Value::Integer(n)) => Some(*n as f64),
                    _ => None,
                };
                (v.name.clone(), given)
            })
            .collect();
        Held {
            tunables,
            ..Held::new(description.inputs().count(), description.outputs().count())
        }
    }

    /// Holds `port` at `value`, or releases it (`None`); a tunable parameter is set
    /// before the next step, a release back to its value before the first override. A
    /// port out of range is an error (the master and the component disagree about the
    /// description).
    pub fn set(&mut self, port: Port, value: Option<f64>) -> Result<(), HeldError> {
        let slot = match port {
            Port::Input(i) => self.inputs.get_mut(i),
            Port::Output(i) => self.outputs.get_mut(i),
            Port::Parameter(i) => {
                let Some((name, before)) = self.tunables.get(i) else {
                    return Err(HeldError::NoSuchVariable(port));
                };
                let Some(x) = value.or(*before) else {
                    return Err(HeldError::NothingToReturnTo(name.clone()));
                };
                self.retune.retain(|(j, _)| *j != i);
                self.retune.push((i, x));
                return Ok(());
            }
        };
        let Some(slot) = slot else {
            return Err(HeldError::NoSuchVariable(port));
        };
        *slot = value;
        self.any = self.inputs.iter().chain(&self.outputs).any(Option::is_some);
        Ok(())
    }

    /// Gives `component` the tunable parameters set since its last step, in the order
    /// they were set. Called just before its step.
    pub fn retune(&mut self, component: &mut dyn Component) -> Result<(), ComponentError> {
        if self.retune.is_empty() {
            return Ok(());
        }
        for (i, x) in std::mem::take(&mut self.retune) {
            let name = &self.tunables[i].0;
            component.set_tunable(name, x).map_err(|e| {
                ComponentError::new(format!("setting parameter {name} = {x:?}: {e}"))
            })?;
        }
        Ok(())
    }

    pub fn apply_inputs(&self, inputs: &mut [f64]) {
        if self.any {
            hold(&self.inputs, inputs);
        }
    }

    pub fn apply_outputs(&self, outputs: &mut [f64]) {
        if self.any {
            hold(&self.outputs, outputs);
        }
    }
}

fn hold(held: &[Option<f64>], values: &mut [f64]) {
    for (value, held) in values.iter_mut().zip(held) {
        if let Some(x) = held {
            *value = *x;
        }
    }
}

/// A live file's line: `step,component,port,index,value` with port `i`, `o` or `p` (a
/// tunable parameter) and value
/// a number or `release`.
pub fn live_line(o: &Override) -> String {
    let (port, index) = match o.target.port {
        Port::Input(i) => ('i', i),
        Port::Output(i) => ('o', i),
        Port::Parameter(i) => ('p', i),
    };
    let value = o.value.map_or_else(
        || scenario::overrides::RELEASE.to_string(),
        |v| format!("{v:?}"),
    );
    format!("{},{},{port},{index},{value}\n", o.step, o.target.component)
}

/// What can go wrong holding overrides or carrying them through the live file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HeldError {
    /// The master and the component disagree about the description.
    #[error("override of {0:?}: the component has no such variable")]
    NoSuchVariable(Port),
    /// A release of a tunable parameter the component was never given a value of.
    #[error("release of parameter {0}: it had no value before the override to return to")]
    NothingToReturnTo(String),
    #[error("bad line in {LIVE_FILE}: '{0}'")]
    BadLine(String),
    #[error("cannot {doing} {}: {source}", path.display())]
    Io {
        doing: &'static str,
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}

/// One line of the live file, read back: `(step, component, port, value)`.
fn parse_live_line(line: &str) -> Result<(u64, usize, Port, Option<f64>), HeldError> {
    let bad = || HeldError::BadLine(line.to_string());
    let fields: Vec<&str> = line.split(',').collect();
    let [step, component, port, index, value] = fields[..] else {
        return Err(bad());
    };
    let step = step.parse().map_err(|_| bad())?;
    let component = component.parse().map_err(|_| bad())?;
    let index = index.parse().map_err(|_| bad())?;
    let port = match port {
        "i" => Port::Input(index),
        "o" => Port::Output(index),
        "p" => Port::Parameter(index),
        _ => return Err(bad()),
    };
    let value = match value {
        scenario::overrides::RELEASE => None,
        v => Some(v.parse::<f64>().map_err(|_| bad())?),
    };
    Ok((step, component, port, value))
}

/// The master's end of the live file.
pub struct LiveWriter {
    path: PathBuf,
    file: File,
}

impl LiveWriter {
    /// Creates the (empty) live file in `dir`, before any component process starts.
    pub fn create(dir: &Path) -> std::io::Result<LiveWriter> {
        let path = dir.join(LIVE_FILE);
        let file = File::create(&path)?;
        Ok(LiveWriter { path, file })
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `o`'s line; written (not buffered) when this returns.
    pub fn write(&mut self, o: &Override) -> Result<(), HeldError> {
        self.file
            .write_all(live_line(o).as_bytes())
            .map_err(|source| HeldError::Io {
                doing: "write",
                path: self.path.clone(),
                source,
            })
    }
}

/// A component process's end of the live file: the lines for its component.
pub struct LiveFeed {
    file: File,
    path: PathBuf,
    component: usize,
    read: u64,
    partial: String,
    /// Read but for a later step (never, as the master writes them; kept to be exact).
    pending: Vec<(u64, Port, Option<f64>)>,
}

impl LiveFeed {
    /// The feed of component `component` from the live file beside `launch_file`, if the
    /// run has one.
    pub fn open(launch_file: &Path, component: usize) -> Option<LiveFeed> {
        let path = launch_file.parent()?.join(LIVE_FILE);
        let file = File::open(&path).ok()?;
        Some(LiveFeed {
            file,
            path,
            component,
            read: 0,
            partial: String::new(),
            pending: Vec::new(),
        })
    }

    /// Applies to `held` every override of its component from step `step` or before
    /// that the file holds now.
    pub fn update(&mut self, step: u64, held: &mut Held) -> Result<(), HeldError> {
        let cannot = |source| HeldError::Io {
            doing: "read",
            path: self.path.clone(),
            source,
        };
        let len = self.file.metadata().map_err(cannot)?.len();
        if len > self.read {
            let mut bytes = Vec::new();
            (&self.file)
                .take(len - self.read)
                .read_to_end(&mut bytes)
                .map_err(cannot)?;
            self.read += bytes.len() as u64;
            self.partial.push_str(&String::from_utf8_lossy(&bytes));
            while let Some(end) = self.partial.find('\n') {
                let line: String = self.partial.drain(..=end).collect();
                let (at, component, port, value) = parse_live_line(line.trim_end())?;
                if component == self.component {
                    self.pending.push((at, port, value));
                }
            }
        }
        let mut i = 0;
        while i < self.pending.len() {
            if self.pending[i].0 <= step {
                let (_, port, value) = self.pending.remove(i);
                held.set(port, value)?;
            } else {
                i += 1;
            }
        }
        Ok(())
    }
}

/// A component of a component process with the overrides of its live file applied.
pub struct Overridable<'a> {
    inner: &'a mut dyn Component,
    feed: Option<LiveFeed>,
    held: Held,
    inputs: Vec<f64>,
    t0: f64,
}

impl<'a> Overridable<'a> {
    /// `inner`, of `description`, was given `parameters`.
    pub fn new(
        inner: &'a mut dyn Component,
        feed: Option<LiveFeed>,
        description: &ModelDescription,
        parameters: &Parameters,
    ) -> Self {
        let inputs = description.inputs().count();
        Overridable {
            inner,
            feed,
            held: Held::of(description, parameters),
            inputs: vec![0.0; inputs],
            t0: 0.0,
        }
    }
}

impl Component for Overridable<'_> {
    fn set_parameters(
        &mut self,
        parameters: &cosim::values::Parameters,
    ) -> Result<(), ComponentError> {
        self.inner.set_parameters(parameters)
    }

    fn calculated_parameters(&self) -> Vec<(String, f64)> {
        self.inner.calculated_parameters()
    }

    fn initialize(
        &mut self,
        t0: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        self.t0 = t0;
        self.inner.initialize(t0, inputs, outputs)
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError> {
        let Some(feed) = &mut self.feed else {
            return self.inner.do_step(t, h, inputs, outputs);
        };
        // The step from the time the master computed as t0 + k·h.
        let step = if h > 0.0 {
            ((t - self.t0) / h).round().max(0.0) as u64
        } else {
            0
        };
        feed.update(step, &mut self.held)
            .map_err(|e| ComponentError::new(e.to_string()))?;
        self.inputs.clear();
        self.inputs.extend_from_slice(inputs);
        self.held.apply_inputs(&mut self.inputs);
        self.held.retune(self.inner)?;
        let stepped = self.inner.do_step(t, h, &self.inputs, outputs)?;
        self.held.apply_outputs(outputs);
        Ok(stepped)
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        self.inner.terminate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::overrides::Target;

    fn o(step: u64, component: usize, port: Port, value: Option<f64>) -> Override {
        Override {
            step,
            signal: "x.y".into(),
            target: Target { component, port },
            value,
            who: "test".into(),
        }
    }

    #[test]
    fn held_values_replace_inputs_and_outputs_until_released() {
        let mut held = Held::new(2, 1);
        held.set(Port::Input(1), Some(0.4)).unwrap();
        let mut inputs = [1.0, 2.0];
        held.apply_inputs(&mut inputs);
        assert_eq!(inputs, [1.0, 0.4]);
        held.set(Port::Input(1), None).unwrap();
        let mut inputs = [1.0, 2.0];
        held.apply_inputs(&mut inputs);
        assert_eq!(inputs, [1.0, 2.0]);
        assert!(held.set(Port::Output(3), Some(1.0)).is_err());
    }

    /// A component that records the tunable parameters it is given.
    #[derive(Default)]
    struct Tuned(Vec<(String, f64)>);

    impl Component for Tuned {
        fn set_parameters(&mut self, _: &Parameters) -> Result<(), ComponentError> {
            Ok(())
        }

        fn do_step(
            &mut self,
            _: f64,
            _: f64,
            _: &[f64],
            _: &mut [f64],
        ) -> Result<Stepped, ComponentError> {
            Ok(Stepped::Done)
        }

        fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
            self.0.push((name.to_string(), value));
            Ok(())
        }
    }

    #[test]
    fn a_tunable_parameter_is_set_before_the_next_step_and_released_to_its_value_before() {
        let description = ModelDescription {
            kind: "k".into(),
            role: cosim::Role::Controller,
            timing: cosim::StepTiming::Discrete,
            summary: String::new(),
            variables: vec![
                cosim::Variable::parameter("fixed", "1", "").default(1.0),
                cosim::Variable::parameter("K", "1", "")
                    .default(2.0)
                    .tunable(),
                cosim::Variable::parameter("Phi", "1", "").tunable(),
            ],
        };
        let mut given = Parameters::new();
        given.set("K", Value::Real(2.5));
        let mut held = Held::of(&description, &given);
        let mut component = Tuned::default();
        held.retune(&mut component).unwrap();
        assert!(component.0.is_empty(), "nothing set, nothing given");
        held.set(Port::Parameter(0), Some(4.0)).unwrap();
        held.set(Port::Parameter(0), Some(5.0)).unwrap();
        held.retune(&mut component).unwrap();
        assert_eq!(
            component.0,
            [("K".to_string(), 5.0)],
            "the last value of a step"
        );
        held.set(Port::Parameter(0), None).unwrap();
        held.retune(&mut component).unwrap();
        held.retune(&mut component).unwrap();
        assert_eq!(
            component.0[1..],
            [("K".to_string(), 2.5)],
            "back to its value before"
        );
        // Phi was never given a value: a release has none to return to.
        let e = held.set(Port::Parameter(1), None).unwrap_err();
        assert!(e.to_string().contains("no value before"), "{e}");
        assert!(held.set(Port::Parameter(2), Some(1.0)).is_err());
        // Inputs and outputs are untouched by a parameter.
        let mut out = [7.0];
        held.apply_outputs(&mut out);
        assert_eq!(out, [7.0]);
        assert_eq!(
            parse_live_line("3,1,p,0,0.5").unwrap(),
            (3, 1, Port::Parameter(0), Some(0.5))
        );
    }

    #[test]
    fn the_feed_reads_only_its_components_lines_and_only_whole_ones() {
        let dir = std::env::temp_dir().join(format!("live-feed-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let launch = dir.join("a.launch.toml");
        let mut writer = LiveWriter::create(&dir).unwrap();
        let mut feed = LiveFeed::open(&launch, 1).unwrap();
        let mut held = Held::new(1, 1);
        writer.write(&o(3, 0, Port::Input(0), Some(9.0))).unwrap();
        writer.write(&o(3, 1, Port::Output(0), Some(0.25))).unwrap();
        feed.update(3, &mut held).unwrap();
        let mut out = [1.0];
        held.apply_outputs(&mut out);
        assert_eq!(out, [0.25]);
        let mut inputs = [5.0];
        held.apply_inputs(&mut inputs);
        assert_eq!(inputs, [5.0], "component 0's override is not component 1's");
        // Half a line is kept until its end arrives.
        std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join(LIVE_FILE))
            .unwrap()
            .write_all(b"4,1,o,0,rel")
            .unwrap();
        feed.update(4, &mut held).unwrap();
        let mut out = [1.0];
        held.apply_outputs(&mut out);
        assert_eq!(out, [0.25]);
        std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join(LIVE_FILE))
            .unwrap()
            .write_all(b"ease\n")
            .unwrap();
        feed.update(4, &mut held).unwrap();
        let mut out = [1.0];
        held.apply_outputs(&mut out);
        assert_eq!(out, [1.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
