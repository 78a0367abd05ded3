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
    #[error("the summary has no step size")]
    NoStepSize,
    #[error("the run logged {rows} rows: nothing to replay")]
    TooFewRows { rows: u64 },
    #[error("{signal} is not in both logs")]
    NotInBothLogs { signal: String },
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

/// Prepares the re-run of `component` of the run in `run_dir`.
pub fn prepare(run_dir: &Path, component: &str) -> Result<Rerun, RerunError> {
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
                linear,
            }) => {
                let output = sources.iter().position(|s| s == from).unwrap_or(0);
                inputs.push(InputSource::Connected {
                    component: 0,
                    output,
                    linear: *linear,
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
        })
        .collect();
    let start_time = summary.start_time_s;
    let step_size = Some(summary.step_size_s)
        .filter(|h| *h > 0.0)
        .ok_or(RerunError::NoStepSize)?;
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
    let scenario = Scenario {
        name: format!("{scenario_name}-replay-{component}"),
        path: run_dir.to_path_buf(),
        config_hash: String::new(),
        run,
        components: specs,
        plan,
        logged,
        phase_plane: None,
        sweep: Vec::new(),
        verdicts: Vec::new(),
        log_mf4: false,
        load_time: std::time::Duration::ZERO,
        notes: Vec::new(),
    };
    Ok(Rerun {
        scenario,
        recorded_log,
        compared,
        not_logged,
    })
}

/// Compares the `signals` of two logs cell by cell (and their times), streaming: the first
/// difference, or `None` when every compared cell is the same text.
pub fn compare(
    recorded: &Path,
    replayed: &Path,
    signals: &[String],
) -> Result<Option<Difference>, RerunError> {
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
    let mut step = 0u64;
    loop {
        let (ra, rb) = (read(a.next(), recorded)?, read(b.next(), replayed)?);
        match (ra, rb) {
            (None, None) => return Ok(None),
            (Some(ra), Some(rb)) => {
                let ca: Vec<&str> = ra.split(',').collect();
                let cb: Vec<&str> = rb.split(',').collect();
                for (ia, ib, name) in &pairs {
                    let (x, y) = (ca.get(*ia).copied(), cb.get(*ib).copied());
                    if x != y {
                        return Ok(Some(Difference {
                            step,
                            time: ca.first().copied().unwrap_or("?").to_string(),
                            signal: name.clone(),
                            recorded: x.unwrap_or("(none)").to_string(),
                            replayed: y.unwrap_or("(none)").to_string(),
                        }));
                    }
                }
            }
            (ra, _) => {
                let which = if ra.is_some() { "recording" } else { "replay" };
                return Ok(Some(Difference {
                    step,
                    time: "?".into(),
                    signal: "rows".into(),
                    recorded: format!("the {which} goes on"),
                    replayed: format!("the other ends after {step} rows"),
                }));
            }
        }
        step += 1;
    }
}
