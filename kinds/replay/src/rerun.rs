//! `orchestrator replay RUN --component NAME`: re-runs one component of a finished run
//! against what it was given, and compares its outputs with those recorded — a regression
//! test for a change to that component.
//!
//! From the run folder it takes the component's kind (`summary.json`), its parameters
//! (`components/<name>.params.toml`), what fed each of its inputs
//! (`components/<name>.inputs.toml`) and the recorded signals (`log.csv`). The inputs are
//! played by a replay source from the log's columns, so the log must hold every output
//! that fed the component (the default `[log]`, every output, does); when it does not,
//! nothing runs and the missing columns are named. The component's outputs that the log
//! holds are compared cell by cell, as text: the log writes the shortest decimal that
//! reads back to the same `f64`, so equal text is equal bits — the same build gives
//! byte-identical columns, anything else the first step and signal that differ.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::time::Duration;

use cosim::data_file;
use cosim::Causality;
use transport::{EventFlavor, WaitStrategy};

use super::recording::split_header;
use super::ReplayKind;
use engine::run_dir::{
    inputs_file_name, params_file_name, COMPONENTS_FOLDER, LOG_FILE, SUMMARY_FILE,
};
use engine::summary::Summary;
use scenario::inputs_file::{self, InputRecord};
use scenario::kinds::{self, ComponentKind};
use scenario::plan::Plan;
use scenario::{
    ComponentSpec, CpuPlacement, Hosting, InputSource, NonFinitePolicy, RunSettings, Scenario,
    Signal,
};

/// Why a run cannot be re-run, or its logs compared.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    /// A file of the run cannot be read as a data file.
    #[error("{0}")]
    File(#[from] data_file::DataFileError),
    /// A TOML record is invalid: its line and what the parser expected, never its text.
    #[error("{}:{line}: not a record of the bench's (invalid TOML: {expected})", path.display())]
    InvalidToml {
        path: PathBuf,
        line: usize,
        expected: String,
    },
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:1: is not a CSV file: its first line is not a header of names ('name [unit]', separated by commas)", path.display())]
    NotCsv { path: PathBuf },
    #[error("{0}")]
    Summary(#[from] engine::run_dir::RunFolderError),
    #[error("the run has no component '{component}' (it has: {})", names.join(", "))]
    NoComponent {
        component: String,
        names: Vec<String>,
    },
    #[error("'{component}' is a {kind}: only the bench's built-in kinds can be replayed")]
    NotReplayable { component: String, kind: String },
    #[error("{}: {source}", path.display())]
    Parameters {
        path: PathBuf,
        source: scenario::params_file::ParamsFileError,
    },
    #[error("{} is missing: the run did not record what fed '{component}' (runs record it since verdicts came in)", path.display())]
    InputsNotRecorded { path: PathBuf, component: String },
    #[error("{}: {source}", path.display())]
    Inputs {
        path: PathBuf,
        source: inputs_file::InputsFileError,
    },
    /// `missing` names each source column with the input it feeds.
    #[error("the log of {} does not hold what fed '{component}': {}; run it again with these outputs in its [log] (the default logs every output)", run_dir.display(), missing.join(", "))]
    SourcesNotLogged {
        run_dir: PathBuf,
        component: String,
        missing: Vec<String>,
    },
    #[error("the log of {} holds none of '{component}''s outputs: nothing to compare", run_dir.display())]
    NothingToCompare { run_dir: PathBuf, component: String },
    /// The log does not read as the source's recording: every mistake, a line each.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Recording(Vec<super::recording::RecordingError>),
    #[error("{} does not say what fed input '{input}'", path.display())]
    InputNotSaid { path: PathBuf, input: String },
    #[error("'{component}' refuses its recorded parameters: {error}")]
    RefusesParameters {
        component: String,
        error: cosim::ComponentError,
    },
    #[error("the re-run has a loop")]
    Loop,
    /// The run's overrides.csv does not apply to the re-run.
    #[error("{0}")]
    Overrides(scenario::overrides::OverrideError),
    #[error("the summary has no step size")]
    NoStepSize,
    #[error("the run's log keeps every {every}-th step only ([log] decimate or rate_hz): a replay needs every step")]
    Decimated { every: u64 },
    #[error("the run logged {rows} rows: nothing to replay")]
    TooFewRows { rows: u64 },
    #[error("{signal} is not in both logs")]
    NotInBothLogs { signal: String },
    #[error("{}:{line}: {signal} is not a number", path.display())]
    NotANumber {
        path: PathBuf,
        line: usize,
        signal: String,
    },
    #[error("--tolerance '{text}': {why} (write ABS,REL: --tolerance 1e-6,1e-3)")]
    BadTolerance { text: String, why: String },
    /// A `--set` that is not one of the replayed component's parameters, or not its type.
    #[error("--set '{text}': {why}")]
    Set { text: String, why: String },
}

/// The replay source's name in the re-run.
const SOURCE: &str = "recorded";

/// A re-run prepared from a run folder.
#[derive(Debug, Clone)]
pub struct Rerun {
    /// The scenario: the replay source and the component.
    pub scenario: Scenario,
    /// The recorded log.
    pub recorded_log: PathBuf,
    /// The component's outputs compared (`controller.M_z`, …), as the log names them.
    pub compared: Vec<String>,
    /// Its outputs the log does not hold (not compared).
    pub not_logged: Vec<String>,
}

/// The first cell where the re-run differs from the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The row (the step `k`, from 0).
    pub step: u64,
    /// The time as recorded.
    pub time: String,
    pub signal: String,
    pub recorded: String,
    pub replayed: String,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "first difference at step {} (t = {} s): {} recorded {}, replayed {}",
            self.step, self.time, self.signal, self.recorded, self.replayed
        )
    }
}

/// The largest summary or TOML record of a run folder read [bytes]. The folder is the
/// user's to name: each file is checked for what it is (never a FIFO or a device), read
/// bounded, and none of it is quoted in an error.
const MAX_RUN_FILE_BYTES: u64 = 16 << 20;
/// The longest header line of a log read [bytes].
const MAX_HEADER_BYTES: u64 = 1 << 20;

/// A TOML record of a run folder; an error gives the line and what is expected, not the
/// line's text (which the parser's own message would quote).
fn read_toml(path: &Path) -> Result<toml::Table, RerunError> {
    let text = data_file::read_text(path, MAX_RUN_FILE_BYTES)?;
    toml::from_str(&text).map_err(|e| {
        let start = e.span().map_or(0, |s| s.start.min(text.len()));
        let line = text.as_bytes()[..start]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        RerunError::InvalidToml {
            path: path.to_path_buf(),
            line,
            expected: e.message().lines().next().unwrap_or_default().to_string(),
        }
    })
}

/// The column names of a log's header (without units).
fn header(path: &Path) -> Result<Vec<String>, RerunError> {
    let (file, _) = data_file::open(path)?;
    let mut line = String::new();
    BufReader::new(file)
        .take(MAX_HEADER_BYTES)
        .read_line(&mut line)
        .map_err(|source| RerunError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    if !data_file::is_header_of_names(line.trim_end_matches('\n')) {
        return Err(RerunError::NotCsv {
            path: path.to_path_buf(),
        });
    }
    Ok(line
        .trim_end()
        .split(',')
        .map(|c| split_header(c).0)
        .collect())
}

/// Lays `sets` (`components.<component>.<parameter>=<value>`, the value in TOML syntax
/// and in the parameter's SI unit, under its own name, as the run's params file records
/// it) over the recorded `parameters`; each is checked against the `description`.
fn apply_sets(
    component: &str,
    description: &cosim::ModelDescription,
    parameters: &mut cosim::Parameters,
    sets: &[String],
) -> Result<(), RerunError> {
    use cosim::{Value, VariableType};
    for text in sets {
        let refuse = |why: String| RerunError::Set {
            text: text.clone(),
            why,
        };
        let Some((key, value)) = text.split_once('=') else {
            return Err(refuse("not of the form key=value".into()));
        };
        let parts = scenario::document::split_key(key.trim()).unwrap_or_default();
        let name = match parts.as_slice() {
            [components, c, name] if components == "components" && c == component => name,
            _ => {
                return Err(refuse(format!(
                    "a replay changes only the replayed component's parameters: components.{component}.<parameter>=<value>"
                )))
            }
        };
        let is_parameter = |v: &&cosim::Variable| v.causality == Causality::Parameter;
        let Some(var) = description
            .variables
            .iter()
            .filter(is_parameter)
            .find(|v| v.name == *name)
        else {
            let names: Vec<&str> = description
                .variables
                .iter()
                .filter(is_parameter)
                .map(|v| v.name.as_str())
                .collect();
            return Err(refuse(format!(
                "'{component}' has no parameter '{name}' (it has: {}){}",
                names.join(", "),
                scenario::suggest::did_you_mean(name, names.iter().copied())
            )));
        };
        let parsed: Option<toml::Value> =
            toml::from_str::<toml::Table>(&format!("v = {}", value.trim()))
                .ok()
                .and_then(|mut t| t.remove("v"));
        let wanted = match &var.ty {
            VariableType::Real => format!("a number in {} (SI)", var.unit),
            VariableType::Integer => "an integer".into(),
            VariableType::Boolean => "true or false".into(),
            VariableType::Choice(words) if words.is_empty() => "a string".into(),
            VariableType::Choice(words) => format!("one of \"{}\"", words.join("\", \"")),
            VariableType::Table(_) | VariableType::File => {
                return Err(refuse(format!(
                    "'{name}' is a {}: a replay sets numbers, integers, Booleans and choices",
                    var.ty.name()
                )))
            }
        };
        let converted = match (&var.ty, parsed) {
            (VariableType::Real, Some(toml::Value::Float(x))) => Some(Value::Real(x)),
            (VariableType::Real, Some(toml::Value::Integer(i))) => Some(Value::Real(i as f64)),
            (VariableType::Integer, Some(toml::Value::Integer(i))) => Some(Value::Integer(i)),
            (VariableType::Boolean, Some(toml::Value::Boolean(b))) => Some(Value::Boolean(b)),
            (VariableType::Choice(words), Some(toml::Value::String(w)))
                if words.is_empty() || words.contains(&w) =>
            {
                Some(Value::Text(w))
            }
            _ => None,
        };
        let Some(converted) = converted else {
            return Err(refuse(format!(
                "'{name}' must be {wanted}, not {}",
                value.trim()
            )));
        };
        if let Some(why) = var.out_of_range_value(&converted) {
            return Err(refuse(why));
        }
        parameters.set(var.name.as_str(), converted);
    }
    Ok(())
}

/// Prepares the re-run of `component` of the run in `run_dir`, with its parameters
/// changed by `sets` (see [`apply_sets`]).
pub fn prepare(run_dir: &Path, component: &str, sets: &[String]) -> Result<Rerun, RerunError> {
    let summary_path = run_dir.join(SUMMARY_FILE);
    let text = data_file::read_text(&summary_path, MAX_RUN_FILE_BYTES)?;
    let summary = Summary::parse(&text, &summary_path)?;
    let components = &summary.components;
    let Some(entry) = components.iter().find(|c| c.name == component) else {
        return Err(RerunError::NoComponent {
            component: component.to_string(),
            names: components.iter().map(|c| c.name.clone()).collect(),
        });
    };
    let label = entry.kind.as_str();
    let refused = || RerunError::NotReplayable {
        component: component.to_string(),
        kind: label.to_string(),
    };
    let dir = run_dir.join(COMPONENTS_FOLDER);
    let params_path = dir.join(params_file_name(component));
    let parameters =
        scenario::params_file::from_table(&read_toml(&params_path)?).map_err(|source| {
            RerunError::Parameters {
                path: params_path.clone(),
                source,
            }
        })?;
    // The kind again from its name and parameters, as its component process made it.
    let kind = kinds::find(label)
        .and_then(|provider| provider.in_component_process(label, &[], &parameters).ok())
        .filter(|kind| kind.checked_in_orchestrator() && kind.name() == label)
        .ok_or_else(refused)?;
    let description = kind.description().clone();
    let mut parameters = parameters;
    apply_sets(component, &description, &mut parameters, sets)?;
    let inputs_path = dir.join(inputs_file_name(component));
    if matches!(
        data_file::check(&inputs_path),
        Err(data_file::DataFileError::Missing { .. })
    ) {
        return Err(RerunError::InputsNotRecorded {
            path: inputs_path,
            component: component.to_string(),
        });
    }
    let records = inputs_file::from_table(&read_toml(&inputs_path)?).map_err(|source| {
        RerunError::Inputs {
            path: inputs_path.clone(),
            source,
        }
    })?;
    let recorded_log = run_dir.join(LOG_FILE);
    let columns = header(&recorded_log)?;
    // Every connected input's source must be a column of the log.
    let mut sources: Vec<String> = Vec::new();
    let mut missing = Vec::new();
    for (input, record) in &records {
        if let InputRecord::Connected { from, .. } = record {
            if !columns.contains(from) {
                missing.push(format!("{from} (feeds {component}.{input})"));
            } else if !sources.contains(from) {
                sources.push(from.clone());
            }
        }
    }
    if !missing.is_empty() {
        return Err(RerunError::SourcesNotLogged {
            run_dir: run_dir.to_path_buf(),
            component: component.to_string(),
            missing,
        });
    }
    let (compared, not_logged): (Vec<String>, Vec<String>) = description
        .outputs()
        .map(|v| format!("{component}.{}", v.name))
        .partition(|name| columns.contains(name));
    if compared.is_empty() {
        return Err(RerunError::NothingToCompare {
            run_dir: run_dir.to_path_buf(),
            component: component.to_string(),
        });
    }
    // The source: one output per source column (`plant.beta` as `plant_beta`).
    let source_name = if component == SOURCE {
        format!("{SOURCE}_log")
    } else {
        SOURCE.to_string()
    };
    let outputs: Vec<(String, String)> = sources
        .iter()
        .map(|c| (c.replace(['.', '-'], "_"), c.clone()))
        .collect();
    let source_kind = if outputs.is_empty() {
        None
    } else {
        let time = columns.first().cloned().unwrap_or_else(|| "time".into());
        Some(
            ReplayKind::new(&recorded_log, &time, outputs.clone())
                .map_err(RerunError::Recording)?,
        )
    };
    let mut specs = Vec::new();
    if let Some(source) = source_kind {
        let kind: std::sync::Arc<dyn ComponentKind> = std::sync::Arc::new(source);
        let description = kind.description().clone();
        specs.push(ComponentSpec {
            name: source_name,
            parameters: description.default_parameters(),
            inputs: Vec::new(),
            input_starts: Vec::new(),
            calculated: Vec::new(),
            description,
            kind,
            hosting: None,
            host: None,
        });
    }
    let index = specs.len();
    let mut inputs = Vec::new();
    let mut input_starts = Vec::new();
    for v in description.inputs() {
        let record = records.iter().find(|(n, _)| *n == v.name).map(|(_, r)| r);
        match record {
            Some(InputRecord::Connected {
                from,
                start,
                transform,
            }) => {
                let output = sources.iter().position(|s| s == from).unwrap_or(0);
                inputs.push(InputSource::Connected {
                    component: 0,
                    output,
                    transform: transform.clone(),
                });
                input_starts.push(*start);
            }
            Some(InputRecord::Fixed(x)) => {
                inputs.push(InputSource::Fixed(*x));
                input_starts.push(*x);
            }
            None => {
                return Err(RerunError::InputNotSaid {
                    path: inputs_path,
                    input: v.name.clone(),
                })
            }
        }
    }
    let mut instance = kind.instantiate(component);
    instance
        .set_parameters(&parameters)
        .map_err(|error| RerunError::RefusesParameters {
            component: component.to_string(),
            error,
        })?;
    specs.push(ComponentSpec {
        name: component.to_string(),
        calculated: instance.calculated_parameters(),
        kind,
        description: description.clone(),
        parameters,
        inputs,
        input_starts,
        hosting: None,
        host: None,
    });
    let timings: Vec<_> = specs.iter().map(|s| s.description.timing).collect();
    let wiring: Vec<_> = specs.iter().map(|s| s.inputs.clone()).collect();
    let plan = Plan::new(&timings, &wiring).map_err(|_| RerunError::Loop)?;
    let logged = description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .enumerate()
        .filter(|(_, v)| compared.contains(&format!("{component}.{}", v.name)))
        .map(|(output, v)| Signal {
            component: index,
            output,
            name: format!("{component}.{}", v.name),
            unit: v.unit.clone(),
            description: v.description.clone(),
            labels: v.labels.clone(),
        })
        .collect();
    let start_time = summary.start_time_s;
    let step_size = Some(summary.step_size_s)
        .filter(|h| *h > 0.0)
        .ok_or(RerunError::NoStepSize)?;
    if summary.log_every > 1 {
        return Err(RerunError::Decimated {
            every: summary.log_every,
        });
    }
    let rows = summary.rows_logged;
    if rows < 2 {
        return Err(RerunError::TooFewRows { rows });
    }
    let run = RunSettings {
        start_time,
        step_size,
        steps: rows - 1,
        step_timeout: Duration::from_secs_f64(scenario::DEFAULT_STEP_TIMEOUT),
        startup_timeout: Duration::from_secs_f64(scenario::DEFAULT_STARTUP_TIMEOUT),
        hosting: Hosting::InProcess,
        wait: WaitStrategy::Blocking,
        events: EventFlavor::default(),
        cpus: CpuPlacement::Auto,
        on_non_finite: NonFinitePolicy::Continue,
        pacing: None,
    };
    let scenario_name = Some(summary.scenario.as_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("run");
    let mut scenario = Scenario {
        name: format!("{scenario_name}-replay-{component}"),
        path: run_dir.to_path_buf(),
        config_hash: String::new(),
        run,
        components: specs,
        plan,
        logged,
        phase_plane: None,
        sweep: Vec::new(),
        sweep_metrics: Vec::new(),
        verdicts: Vec::new(),
        log_mf4: false,
        log_every: 1,
        log_groups: Vec::new(),
        hosts: Vec::new(),
        load_time: std::time::Duration::ZERO,
        notes: Vec::new(),
        overrides: Vec::new(),
    };
    // What overrides held of this component in the run, it is held at again.
    let overrides_path = run_dir.join(scenario::run_folder::OVERRIDES_FILE);
    if overrides_path.exists() {
        scenario.overrides = scenario
            .read_overrides_of(&overrides_path, Some(component))
            .map_err(RerunError::Overrides)?;
    }
    Ok(Rerun {
        scenario,
        recorded_log,
        compared,
        not_logged,
    })
}

/// How close a replayed cell must be to the recorded one: `|replayed − recorded| ≤ abs +
/// rel·|recorded|`. The default (0, 0) asks for equal numbers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tolerance {
    pub abs: f64,
    pub rel: f64,
}

impl Tolerance {
    /// `ABS,REL` (`1e-6,1e-3`), or `ABS` alone (no relative part); both finite, ≥ 0.
    pub fn parse(text: &str) -> Result<Tolerance, RerunError> {
        let bad = |why: &str| RerunError::BadTolerance {
            text: text.to_string(),
            why: why.to_string(),
        };
        let mut parts = text.split(',').map(str::trim);
        let number = |part: Option<&str>| -> Result<f64, RerunError> {
            let Some(part) = part else { return Ok(0.0) };
            let x: f64 = part
                .parse()
                .map_err(|_| bad(&format!("'{part}' is not a number")))?;
            if !x.is_finite() || x < 0.0 {
                return Err(bad(&format!("{part} is not a finite number ≥ 0")));
            }
            Ok(x)
        };
        let abs = number(parts.next())?;
        let rel = number(parts.next())?;
        if parts.next().is_some() {
            return Err(bad("it is ABS,REL: two numbers at most"));
        }
        Ok(Tolerance { abs, rel })
    }

    /// Whether `error` (finite or not) is within the tolerance of `recorded`.
    fn allows(&self, error: f64, recorded: f64) -> bool {
        error == 0.0 || (error.is_finite() && error <= self.abs + self.rel * recorded.abs())
    }
}

/// One compared signal's error (replayed − recorded) over the rows, in its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalErrors {
    pub signal: String,
    /// The largest `|error|` (infinite where one side is not finite and the other is).
    pub max_abs: f64,
    pub rms: f64,
    /// The recorded time of the first row with the largest error; `None` when it is 0.
    pub time_of_max: Option<f64>,
    /// Rows outside the tolerance.
    pub rows_outside: u64,
}

impl SignalErrors {
    pub fn within(&self) -> bool {
        self.rows_outside == 0
    }
}

/// The re-run's outputs against the recorded ones.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The rows compared.
    pub rows: u64,
    /// The first cell whose text differs (time included); `None`: byte for byte the same.
    pub first_difference: Option<Difference>,
    /// Whether both logs have the same rows at the same times (else no error is meaningful).
    pub aligned: bool,
    pub signals: Vec<SignalErrors>,
}

impl Comparison {
    pub fn identical(&self) -> bool {
        self.first_difference.is_none()
    }

    /// Every signal within the tolerance at every row, on the same rows and times.
    pub fn within_tolerance(&self) -> bool {
        self.aligned && self.signals.iter().all(SignalErrors::within)
    }
}

/// Compares the `signals` of two logs, streaming: the first cell whose text differs (the
/// log writes the shortest decimal that reads back to the same `f64`, so equal text is
/// equal bits) and each signal's error statistics against `tolerance`.
pub fn compare(
    recorded: &Path,
    replayed: &Path,
    signals: &[String],
    tolerance: Tolerance,
) -> Result<Comparison, RerunError> {
    let open = |p: &Path| -> Result<_, RerunError> { Ok(BufReader::new(data_file::open(p)?.0)) };
    let (mut a, mut b) = (open(recorded)?.lines(), open(replayed)?.lines());
    let read =
        |line: Option<std::io::Result<String>>, p: &Path| -> Result<Option<String>, RerunError> {
            line.transpose().map_err(|source| RerunError::Read {
                path: p.to_path_buf(),
                source,
            })
        };
    let header_a = read(a.next(), recorded)?.unwrap_or_default();
    let header_b = read(b.next(), replayed)?.unwrap_or_default();
    let names = |h: &str| -> Vec<String> { h.split(',').map(|c| split_header(c).0).collect() };
    let (names_a, names_b) = (names(&header_a), names(&header_b));
    let mut pairs = vec![(0usize, 0usize, "time".to_string())];
    for s in signals {
        let ia = names_a.iter().position(|n| n == s);
        let ib = names_b.iter().position(|n| n == s);
        match (ia, ib) {
            (Some(ia), Some(ib)) => pairs.push((ia, ib, s.clone())),
            _ => return Err(RerunError::NotInBothLogs { signal: s.clone() }),
        }
    }
    let mut errors: Vec<SignalErrors> = signals
        .iter()
        .map(|s| SignalErrors {
            signal: s.clone(),
            max_abs: 0.0,
            rms: 0.0,
            time_of_max: None,
            rows_outside: 0,
        })
        .collect();
    let mut squares = vec![0.0f64; signals.len()];
    let mut first_difference = None;
    let mut aligned = true;
    let mut step = 0u64;
    loop {
        let (ra, rb) = (read(a.next(), recorded)?, read(b.next(), replayed)?);
        let (ra, rb) = match (ra, rb) {
            (None, None) => break,
            (Some(ra), Some(rb)) => (ra, rb),
            (ra, _) => {
                let which = if ra.is_some() { "recording" } else { "replay" };
                first_difference.get_or_insert(Difference {
                    step,
                    time: "?".into(),
                    signal: "rows".into(),
                    recorded: format!("the {which} goes on"),
                    replayed: format!("the other ends after {step} rows"),
                });
                aligned = false;
                break;
            }
        };
        let ca: Vec<&str> = ra.split(',').collect();
        let cb: Vec<&str> = rb.split(',').collect();
        let time_text = ca.first().copied().unwrap_or("?");
        let line = step as usize + 2;
        for (k, (ia, ib, name)) in pairs.iter().enumerate() {
            let (x, y) = (ca.get(*ia).copied(), cb.get(*ib).copied());
            if x == y {
                continue;
            }
            if first_difference.is_none() {
                first_difference = Some(Difference {
                    step,
                    time: time_text.to_string(),
                    signal: name.clone(),
                    recorded: x.unwrap_or("(none)").to_string(),
                    replayed: y.unwrap_or("(none)").to_string(),
                });
            }
            if k == 0 {
                aligned = false;
                continue;
            }
            let number = |cell: Option<&str>, path: &Path| -> Result<f64, RerunError> {
                cell.and_then(|c| c.trim().parse::<f64>().ok())
                    .ok_or_else(|| RerunError::NotANumber {
                        path: path.to_path_buf(),
                        line,
                        signal: name.clone(),
                    })
            };
            let (x, y) = (number(x, recorded)?, number(y, replayed)?);
            // Equal values in other spellings (0 and -0) are no error; a non-finite value
            // against another is an infinite one.
            let error = if x == y || (x.is_nan() && y.is_nan()) {
                0.0
            } else {
                Some((y - x).abs())
                    .filter(|e| e.is_finite())
                    .unwrap_or(f64::INFINITY)
            };
            let s = &mut errors[k - 1];
            squares[k - 1] += error * error;
            if error > s.max_abs {
                s.max_abs = error;
                s.time_of_max = Some(time_text.parse().unwrap_or(f64::NAN));
            }
            if !tolerance.allows(error, x) {
                s.rows_outside += 1;
            }
        }
        step += 1;
    }
    for (s, sum) in errors.iter_mut().zip(&squares) {
        s.rms = if step == 0 {
            0.0
        } else {
            (sum / step as f64).sqrt()
        };
    }
    Ok(Comparison {
        rows: step,
        first_difference,
        aligned,
        signals: errors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_are_read_and_refused() {
        assert_eq!(
            Tolerance::parse("1e-6,0.01").unwrap(),
            Tolerance {
                abs: 1e-6,
                rel: 0.01
            }
        );
        assert_eq!(Tolerance::parse("0.5").unwrap().rel, 0.0);
        for bad in ["x", "1,2,3", "-1", "inf", "1,nan", ""] {
            assert!(Tolerance::parse(bad).is_err(), "{bad}");
        }
        let t = Tolerance { abs: 0.1, rel: 0.5 };
        assert!(t.allows(1.05, 2.0) && !t.allows(1.2, 2.0) && t.allows(1.05, -2.0));
        assert!(!t.allows(f64::INFINITY, f64::INFINITY));
    }

    #[test]
    fn errors_per_signal() {
        let dir = std::env::temp_dir().join(format!("rerun-compare-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
        std::fs::write(&a, "time [s],c.x [m],c.y [m]\n0,1,0\n0.5,2,-0\n1,3,NaN\n").unwrap();
        std::fs::write(&b, "time [s],c.x [m],c.y [m]\n0,1,0\n0.5,2.5,0\n1,2,NaN\n").unwrap();
        let signals = ["c.x".to_string(), "c.y".to_string()];
        let c = compare(&a, &b, &signals, Tolerance::default()).unwrap();
        assert_eq!(c.rows, 3);
        assert!(c.aligned && !c.identical() && !c.within_tolerance());
        let d = c.first_difference.as_ref().unwrap();
        assert_eq!((d.step, d.signal.as_str()), (1, "c.x"));
        let x = &c.signals[0];
        assert_eq!(
            (x.max_abs, x.time_of_max, x.rows_outside),
            (1.0, Some(1.0), 2)
        );
        assert!((x.rms - (1.25f64 / 3.0).sqrt()).abs() < 1e-15);
        // -0 against 0 and NaN against NaN are no error.
        let y = &c.signals[1];
        assert_eq!((y.max_abs, y.time_of_max, y.rows_outside), (0.0, None, 0));
        let loose = Tolerance {
            abs: 0.0,
            rel: 0.34,
        };
        assert!(compare(&a, &b, &signals, loose).unwrap().within_tolerance());
        // A row fewer: not aligned, whatever the tolerance.
        std::fs::write(&b, "time [s],c.x [m],c.y [m]\n0,1,0\n0.5,2,-0\n").unwrap();
        let big = Tolerance { abs: 1e9, rel: 1.0 };
        let c = compare(&a, &b, &signals, big).unwrap();
        assert!(!c.aligned && !c.within_tolerance());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
