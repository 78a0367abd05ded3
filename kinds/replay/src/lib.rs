//! Replay: recorded signals as a component, and a finished run's component re-run against
//! what it was given.
//!
//! `kind = "replay"` is a source that plays chosen columns of a CSV file — a run's
//! `log.csv`, or any CSV with a time column and units in its header — as its outputs,
//! sampled at each `t_k` (zero-order hold: the last row at or before `t_k`, exact at the
//! rows' own times; the last row is held after the end):
//!
//! ```toml
//! [components.plant]
//! kind = "replay"
//! file = "recorded/log.csv"          # relative to the config
//! outputs = { beta = "plant.beta", gamma = "plant.gamma" }   # output = column
//! # time_column = "time"             # the default
//! ```
//!
//! Its model description depends on the config (which columns, their units), so, like an
//! FMU's, its [`ComponentKind`] is made when the scenario is loaded — the file is read then, so that a malformed row is a config
//! error with its file and line. A component process rebuilds the same kind from the
//! parameters it is given (the file, the columns and the file's SHA-256, which must still
//! match). [`rerun`] is `orchestrator replay`.

pub mod recording;
pub mod rerun;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cosim::{
    Causality, Component, ComponentError, ModelDescription, Parameters, Role, StepTiming, Stepped,
    Value, Variable, VariableType,
};

use recording::Recording;

use scenario::kinds::{ComponentKind, KindError, KindProvider, ProcessEntry};

/// The kind's name in a config.
pub const REPLAY_KIND: &str = "replay";
/// The keys of a replay component's table besides `kind`.
pub const KEYS: &[&str] = &["file", "outputs", "time_column"];
const DEFAULT_TIME_COLUMN: &str = "time";

/// Times within this of a row's time are that row's (`t_k = t_0 + k·h` is rounded).
fn tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// What `kind = "replay"` takes before its columns are known.
pub fn kind_description() -> ModelDescription {
    ModelDescription {
        kind: REPLAY_KIND.into(),
        role: Role::Source,
        timing: StepTiming::Discrete,
        summary: "plays columns of a recorded CSV (a run's log.csv) as its outputs, zero-order hold; its outputs are the config's".into(),
        variables: vec![
            Variable::file(
                "file",
                "the CSV: a time column and 'name [unit]' headers, relative to the config",
            ),
            Variable::new(
                "outputs",
                Causality::Parameter,
                "1",
                "output = \"column\" pairs: { beta = \"plant.beta\" }; each output has its column's unit, in SI",
            )
            .with_type(VariableType::Choice(Vec::new())),
            Variable::new(
                "time_column",
                Causality::Parameter,
                "1",
                "the time column's name",
            )
            .with_type(VariableType::Choice(vec![DEFAULT_TIME_COLUMN.into()]))
            .with_start(Value::Text(DEFAULT_TIME_COLUMN.into())),
        ],
    }
}

/// A replay ready to be instantiated: the file read, its columns chosen.
#[derive(Debug, Clone)]
pub struct ReplayKind {
    pub file: PathBuf,
    pub time_column: String,
    /// `(output, column)`, in output order.
    pub outputs: Vec<(String, String)>,
    pub recording: Arc<Recording>,
    description: ModelDescription,
}

/// `beta=plant.beta;gamma=plant.gamma`: the columns as one parameter value.
fn outputs_text(outputs: &[(String, String)]) -> String {
    outputs
        .iter()
        .map(|(o, c)| format!("{o}={c}"))
        .collect::<Vec<_>>()
        .join(";")
}

/// A replay cannot be made again from the parameters a component process was given.
#[derive(Debug, thiserror::Error)]
pub enum ReplayParametersError {
    #[error("replay: parameter '{name}' is missing")]
    Missing { name: &'static str },
    #[error("replay: '{pair}' is not output=column")]
    NotAPair { pair: String },
    /// The file no longer reads as a recording: every mistake, joined by `; `.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))]
    Recording(Vec<recording::RecordingError>),
    #[error("{} changed since the scenario was loaded", file.display())]
    Changed { file: PathBuf },
}

impl ReplayKind {
    /// Reads `file` and describes the component: one output per `(output, column)`.
    pub fn new(
        file: &Path,
        time_column: &str,
        outputs: Vec<(String, String)>,
    ) -> Result<ReplayKind, Vec<recording::RecordingError>> {
        let columns: Vec<&str> = outputs.iter().map(|(_, c)| c.as_str()).collect();
        let recording = recording::read(file, time_column, &columns)?;
        let shown = file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let mut variables = vec![
            Variable::file("file", "the CSV played")
                .with_start(Value::Text(file.to_string_lossy().into_owned())),
            choice_parameter(
                "outputs",
                &outputs_text(&outputs),
                "the columns played, output=column",
            ),
            choice_parameter("time_column", time_column, "the time column"),
            choice_parameter(
                "sha256",
                &recording.digest,
                "SHA-256 of the file when the scenario was loaded",
            ),
        ];
        for ((output, column), data) in outputs.iter().zip(&recording.columns) {
            variables.push(Variable::new(
                output.clone(),
                Causality::Output,
                data.unit.clone(),
                format!("column '{column}' of {shown}"),
            ));
        }
        let description = ModelDescription {
            kind: REPLAY_KIND.into(),
            role: Role::Source,
            timing: StepTiming::Discrete,
            summary: format!("plays {} columns of {shown}", outputs.len()),
            variables,
        };
        Ok(ReplayKind {
            file: file.to_path_buf(),
            time_column: time_column.to_string(),
            outputs,
            recording: Arc::new(recording),
            description,
        })
    }

    /// The same kind, from the parameters the orchestrator gave a component process: the
    /// file is read again and must be the one the scenario was loaded with.
    pub fn from_parameters(parameters: &Parameters) -> Result<ReplayKind, ReplayParametersError> {
        let text = |name: &'static str| match parameters.get(name) {
            Some(Value::Text(s)) => Ok(s.clone()),
            _ => Err(ReplayParametersError::Missing { name }),
        };
        let outputs = text("outputs")?
            .split(';')
            .filter(|p| !p.is_empty())
            .map(|pair| {
                pair.split_once('=')
                    .map(|(o, c)| (o.to_string(), c.to_string()))
                    .ok_or_else(|| ReplayParametersError::NotAPair {
                        pair: pair.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let file = PathBuf::from(text("file")?);
        let kind = ReplayKind::new(&file, &text("time_column")?, outputs)
            .map_err(ReplayParametersError::Recording)?;
        let digest = text("sha256")?;
        if kind.recording.digest != digest {
            return Err(ReplayParametersError::Changed { file });
        }
        Ok(kind)
    }

    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// `replay (log.csv)`.
    pub fn label(&self) -> String {
        let shown = self.file.file_name().map_or_else(
            || self.file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        format!("{REPLAY_KIND} ({shown})")
    }

    pub fn instantiate(&self) -> Box<dyn Component> {
        Box::new(Replay {
            recording: self.recording.clone(),
            row: 0,
            file: self.file.clone(),
        })
    }
}

fn choice_parameter(name: &str, value: &str, description: &str) -> Variable {
    Variable::new(name.to_string(), Causality::Parameter, "1", description)
        .with_type(VariableType::Choice(vec![value.to_string()]))
        .with_start(Value::Text(value.to_string()))
}

/// A replay running: the recording and the row last played.
struct Replay {
    recording: Arc<Recording>,
    row: usize,
    file: PathBuf,
}

impl Component for Replay {
    fn set_parameters(&mut self, _parameters: &Parameters) -> Result<(), ComponentError> {
        Ok(())
    }

    fn initialize(
        &mut self,
        t0: f64,
        _inputs: &[f64],
        _outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        let first = self
            .recording
            .times
            .first()
            .copied()
            .unwrap_or(f64::INFINITY);
        if t0 < first - tolerance(first) {
            return Err(ComponentError::new(format!(
                "the run starts at {t0} s, before the first row of {} ({first} s)",
                self.file.display()
            )));
        }
        self.row = 0;
        Ok(())
    }

    fn do_step(
        &mut self,
        t: f64,
        _h: f64,
        _inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError> {
        let times = &self.recording.times;
        // The rows only move forward; a step back in time (a new run) starts over.
        if times.get(self.row).is_some_and(|&r| r > t + tolerance(t)) {
            self.row = 0;
        }
        while times
            .get(self.row + 1)
            .is_some_and(|&next| next <= t + tolerance(t))
        {
            self.row += 1;
        }
        if times.get(self.row).is_none_or(|&r| r > t + tolerance(t)) {
            return Err(ComponentError::new(format!(
                "t = {t} s is before the first row of {}",
                self.file.display()
            )));
        }
        for (out, column) in outputs.iter_mut().zip(&self.recording.columns) {
            *out = column.values.get(self.row).copied().unwrap_or(f64::NAN);
        }
        Ok(Stepped::Done)
    }
}

/// Reads the `file`, `outputs` and `time_column` keys of a `kind = "replay"` table into
/// its kind; every mistake is reported (with the file's own lines for its rows).
pub fn read_config(
    cx: &mut scenario::Context,
    table: &scenario::Table,
    entry: &scenario::Entry,
    path: &str,
) -> Option<Arc<dyn ComponentKind>> {
    use scenario::{join, Node};
    let key = join(path, "file");
    let (file_path, file_origin) = cx.required_file(
        table,
        entry,
        path,
        "file",
        "a replay names its CSV: file = \"recorded/log.csv\"",
    )?;
    let file_path = file_path.canonicalize().unwrap_or(file_path);
    let time_column = match table.get("time_column") {
        Some(e) => cx.string(&e.item, &join(path, "time_column"))?.to_string(),
        None => DEFAULT_TIME_COLUMN.to_string(),
    };
    let outputs_key = join(path, "outputs");
    let Some(outputs) = table.get("outputs") else {
        cx.error(
            entry.key_origin,
            &outputs_key,
            "a replay declares its outputs: outputs = { beta = \"plant.beta\" } (output = column)",
        );
        return None;
    };
    let outputs_table = cx.table(outputs, &outputs_key)?;
    let mut pairs = Vec::new();
    for e in &outputs_table.entries {
        let key = join(&outputs_key, &e.key);
        let valid = e.key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && e.key
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic());
        if !valid {
            cx.error(
                e.key_origin,
                &key,
                "an output name is a letter followed by letters, digits or '_'",
            );
            continue;
        }
        match &e.item.node {
            Node::Str(column) if !column.contains(';') && !column.contains('=') => {
                pairs.push((e.key.clone(), column.clone()));
            }
            _ => cx.error(
                e.item.origin,
                &key,
                "must be the name of a column (a string)",
            ),
        }
    }
    if pairs.is_empty() {
        cx.error(
            outputs.item.origin,
            &outputs_key,
            "a replay needs at least one output",
        );
        return None;
    }
    match ReplayKind::new(&file_path, &time_column, pairs) {
        Ok(kind) => Some(Arc::new(kind)),
        Err(messages) => {
            for m in messages {
                cx.error(file_origin, &key, m.to_string());
            }
            None
        }
    }
}

/// `kind = "replay"`: recorded columns played back, read when the scenario is loaded.
pub struct ReplayKinds;

impl KindProvider for ReplayKinds {
    fn names(&self) -> Vec<String> {
        vec![REPLAY_KIND.to_string()]
    }

    fn keys(&self) -> &[&'static str] {
        KEYS
    }

    fn read(
        &self,
        _name: &str,
        cx: &mut scenario::Context,
        table: &scenario::Table,
        entry: &scenario::Entry,
        path: &str,
    ) -> Option<Arc<dyn ComponentKind>> {
        read_config(cx, table, entry, path)
    }

    fn descriptions(&self) -> Vec<ModelDescription> {
        vec![kind_description()]
    }

    /// Made again from its parameters: its outputs are the config's.
    fn in_component_process(
        &self,
        _name: &str,
        _arguments: &[std::ffi::OsString],
        parameters: &Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError> {
        ReplayKind::from_parameters(parameters)
            .map(|kind| Arc::new(kind) as Arc<dyn ComponentKind>)
            .map_err(|e| KindError(e.to_string()))
    }
}

impl ComponentKind for ReplayKind {
    fn name(&self) -> &str {
        REPLAY_KIND
    }

    fn label(&self) -> String {
        ReplayKind::label(self)
    }

    fn description(&self) -> &ModelDescription {
        ReplayKind::description(self)
    }

    fn checked_in_orchestrator(&self) -> bool {
        true
    }

    fn instantiate(&self, _instance: &str) -> Box<dyn Component> {
        ReplayKind::instantiate(self)
    }

    fn process(&self) -> ProcessEntry {
        ProcessEntry::Own {
            arguments: Vec::new(),
        }
    }
}
