//! One FMU instance: a component of the kind in the FMU's resources, its values by value
//! reference, and the Co-Simulation state machine common to FMI 2 and 3. Safe Rust; the
//! C APIs in [`crate::fmi2`] and [`crate::fmi3`] translate to and from it.

use std::path::{Path, PathBuf};

use cosim::{Component, Kind, ModelDescription, Parameters, Value, VariableType};

use cosim::ComponentError;

use crate::layout::{self, Binding, FmiValue, FmiVariable, LayoutError, Variability};
use crate::settings::{self, Settings, SettingsError, SETTINGS_FILE};
use crate::FmiVersion;

/// Where an instance is in its life (FMI Co-Simulation, without event mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// A call failed; only getters, reset and free are left.
    Error,
}

/// Why an instance cannot be made, or refuses a call; its message is what the C APIs
/// log.
#[derive(Debug, thiserror::Error)]
pub enum InstanceError {
    #[error("cannot read the FMU's settings {}: {source}", path.display())]
    ReadSettings {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("the FMU's settings {} are broken: {source}", path.display())]
    BrokenSettings {
        path: PathBuf,
        source: SettingsError,
    },
    #[error("the FMU's description has token {given}, its resources {expected}: the files do not belong together")]
    Token { given: String, expected: String },
    #[error("this library has no component kind '{kind}': export the FMU again with this build")]
    UnknownKind { kind: String },
    #[error("the FMU was exported for another model description of '{kind}' (fingerprint {exported}, this library's {ours}): export it again with this build")]
    Fingerprint {
        kind: String,
        exported: String,
        ours: String,
    },
    #[error("{0}")]
    Layout(#[from] LayoutError),
    #[error("no variable has value reference {0}")]
    UnknownValueReference(u32),
    #[error("the start time can be set only once instantiated, not in {0:?}")]
    StartTimeState(State),
    #[error("the start time must be finite, got {0}")]
    StartTime(f64),
    #[error("cannot enter initialisation mode in {0:?}")]
    EnterInitialization(State),
    #[error("cannot exit initialisation mode in {0:?}")]
    ExitInitialization(State),
    #[error("cannot step in {0:?}: {hint}", hint = step_hint(*.0))]
    StepState(State),
    #[error("cannot step from t = {t} by h = {h}")]
    Step { t: f64, h: f64 },
    #[error("cannot terminate in {0:?}")]
    TerminateState(State),
    #[error("{kind} refuses its parameters: {source}")]
    Parameters {
        kind: &'static str,
        source: ComponentError,
    },
    #[error("{kind} cannot initialise: {source}")]
    Initialize {
        kind: &'static str,
        source: ComponentError,
    },
    #[error("{kind} failed at t = {t} s: {source}")]
    DoStep {
        kind: &'static str,
        t: f64,
        source: ComponentError,
    },
    #[error("{kind} cannot terminate: {source}")]
    Terminate {
        kind: &'static str,
        source: ComponentError,
    },
    #[error("'{variable}' ({causality}) cannot be set")]
    NotSettable {
        variable: String,
        causality: &'static str,
    },
    #[error("'{variable}' ({causality}) cannot be set in {state:?}{}", if *state == State::Step { fixed_once_initialised(tunable) } else { String::new() })]
    NotSettableNow {
        variable: String,
        causality: &'static str,
        state: State,
        /// The FMU's tunable parameters, which can be set while stepping.
        tunable: Vec<String>,
    },
    #[error("{kind} refuses {variable} = {value} while stepping: {source}")]
    Retune {
        kind: &'static str,
        variable: String,
        value: f64,
        source: ComponentError,
    },
    #[error("'{0}' is not a real")]
    NotReal(String),
    #[error("'{0}' is a real")]
    Real(String),
    #[error("'{0}' is fixed at export (orchestrator export-fmu --set {0}=…)")]
    FixedAtExport(String),
    #[error("'{0}' is not of this type")]
    OtherType(String),
    #[error("resource location '{0}' is not a local file: URI")]
    NotLocalUri(String),
    #[error("resource location '{0}' has a bad %-escape")]
    BadEscape(String),
    #[error("resource location '{0}' is not UTF-8")]
    NotUtf8(String),
}

/// What to do about a step refused in `state`.
fn step_hint(state: State) -> &'static str {
    if state == State::Error {
        "a call failed (reset or free the instance)"
    } else {
        "initialise first"
    }
}

/// Why a parameter or start value cannot change while stepping, and what can.
fn fixed_once_initialised(tunable: &[String]) -> String {
    let which = if tunable.is_empty() {
        "this FMU has no tunable parameter".to_string()
    } else {
        format!("the tunable parameters can: {}", tunable.join(", "))
    };
    format!(": fixed parameters and start values are fixed once initialised ({which})")
}

pub struct Instance {
    kind: Kind,
    description: ModelDescription,
    variables: Vec<FmiVariable>,
    /// Every parameter and state start (SI) as exported, file paths resolved.
    exported: Parameters,
    /// Current value per variable (reals only; NaN for the others), by value reference.
    values: Vec<f64>,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    component: Box<dyn Component>,
    state: State,
    start_time: f64,
    time: f64,
}

/// A variable's current value as a C API returns it.
#[derive(Debug, Clone, PartialEq)]
pub enum Fixed<'a> {
    Integer(i64),
    Boolean(bool),
    Text(&'a str),
}

impl Instance {
    /// An instance of the FMU whose resources are in `resources`, checked against the
    /// `token` (guid / instantiation token) the importer read from its description.
    pub fn new(
        resources: &Path,
        token: &str,
        version: FmiVersion,
    ) -> Result<Instance, InstanceError> {
        let path = resources.join(SETTINGS_FILE);
        let text =
            std::fs::read_to_string(&path).map_err(|source| InstanceError::ReadSettings {
                path: path.clone(),
                source,
            })?;
        let settings =
            Settings::from_toml(&text).map_err(|source| InstanceError::BrokenSettings {
                path: path.clone(),
                source,
            })?;
        let expected = settings::token(version, &text);
        if token != expected {
            return Err(InstanceError::Token {
                given: token.to_string(),
                expected,
            });
        }
        let kind = builtin_kind(&settings.kind).ok_or_else(|| InstanceError::UnknownKind {
            kind: settings.kind.clone(),
        })?;
        let description = (kind.describe)();
        let fingerprint = settings::fingerprint(&description);
        if fingerprint != settings.fingerprint {
            return Err(InstanceError::Fingerprint {
                kind: settings.kind.clone(),
                exported: settings.fingerprint.clone(),
                ours: fingerprint,
            });
        }
        let variables = layout::variables(&description, &settings)?;
        let mut exported = settings.parameters.clone();
        for v in &description.variables {
            if let (VariableType::File, Some(Value::Text(relative))) =
                (&v.ty, settings.parameters.get(&v.name))
            {
                let absolute: PathBuf = resources.join(relative);
                exported.set(
                    v.name.as_str(),
                    Value::Text(absolute.to_string_lossy().into_owned()),
                );
            }
        }
        let inputs = vec![0.0; description.inputs().count()];
        let outputs = vec![0.0; description.outputs().count()];
        let mut instance = Instance {
            component: (kind.instantiate)(),
            kind,
            description,
            variables,
            exported,
            values: Vec::new(),
            inputs,
            outputs,
            state: State::Instantiated,
            start_time: 0.0,
            time: 0.0,
        };
        instance.restart();
        Ok(instance)
    }

    /// Back to the values at instantiation, with a fresh component.
    fn restart(&mut self) {
        self.component = (self.kind.instantiate)();
        self.values = self
            .variables
            .iter()
            .map(|v| match &v.value {
                FmiValue::Real { start, .. } => start.unwrap_or(0.0),
                _ => f64::NAN,
            })
            .collect();
        self.sync_ports();
        self.state = State::Instantiated;
        self.start_time = 0.0;
        self.time = 0.0;
    }

    /// Copies the input and output values into the component's buffers.
    fn sync_ports(&mut self) {
        for (v, x) in self.variables.iter().zip(&self.values) {
            match v.binding {
                Binding::Input(i) => self.inputs[i] = *x,
                Binding::Output { index, .. } => self.outputs[index] = *x,
                _ => {}
            }
        }
    }

    pub fn kind(&self) -> &str {
        self.kind.name
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Marks the instance failed (after an error or a panic).
    pub fn fail(&mut self) {
        self.state = State::Error;
    }

    fn variable(&self, vr: u32) -> Result<&FmiVariable, InstanceError> {
        self.variables
            .get(vr as usize)
            .ok_or(InstanceError::UnknownValueReference(vr))
    }

    fn before_initialization_ends(&self) -> bool {
        matches!(self.state, State::Instantiated | State::Initialization)
    }

    /// `fmi2SetupExperiment` (FMI 2), or the start time of `fmi3EnterInitializationMode`.
    pub fn setup(&mut self, start_time: f64) -> Result<(), InstanceError> {
        if self.state != State::Instantiated {
            return Err(InstanceError::StartTimeState(self.state));
        }
        if !start_time.is_finite() {
            return Err(InstanceError::StartTime(start_time));
        }
        self.start_time = start_time;
        self.time = start_time;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Result<(), InstanceError> {
        if self.state != State::Instantiated {
            return Err(InstanceError::EnterInitialization(self.state));
        }
        self.state = State::Initialization;
        Ok(())
    }

    /// The parameters the component is given: the exported ones with the real
    /// parameters and state starts as set now.
    fn parameters(&self) -> Parameters {
        let mut p = self.exported.clone();
        for (v, x) in self.variables.iter().zip(&self.values) {
            match &v.binding {
                // NaN marks an optional parameter left unset: the component sees none.
                Binding::Parameter(_) if x.is_nan() => {}
                Binding::Parameter(name) => p.set(name.as_str(), Value::Real(*x)),
                Binding::Output { state: true, .. } => p.set(v.name.as_str(), Value::Real(*x)),
                _ => {}
            }
        }
        p
    }

    fn store_calculated(&mut self, calculated: &[(String, f64)]) {
        for (v, x) in self.variables.iter().zip(self.values.iter_mut()) {
            if let Binding::Calculated(name) = &v.binding {
                if let Some((_, value)) = calculated.iter().find(|(n, _)| n == name) {
                    *x = *value;
                }
            }
        }
    }

    /// Configures the component with the parameters as set, and initialises it at the
    /// start time with the inputs as set: the outputs at `t_0`.
    pub fn exit_initialization(&mut self) -> Result<(), InstanceError> {
        if self.state != State::Initialization {
            return Err(InstanceError::ExitInitialization(self.state));
        }
        let parameters = self.parameters();
        self.component
            .set_parameters(&parameters)
            .map_err(|source| InstanceError::Parameters {
                kind: self.kind.name,
                source,
            })?;
        let calculated = self.component.calculated_parameters();
        self.store_calculated(&calculated);
        self.sync_ports();
        // As the bench does: outputs start at 0, then initialize leaves those at t_0 (a
        // discrete component's first do_step produces its outputs).
        self.outputs.iter_mut().for_each(|y| *y = 0.0);
        self.component
            .initialize(self.start_time, &self.inputs, &mut self.outputs)
            .map_err(|source| InstanceError::Initialize {
                kind: self.kind.name,
                source,
            })?;
        self.store_outputs();
        self.time = self.start_time;
        self.state = State::Step;
        Ok(())
    }

    fn store_outputs(&mut self) {
        for (v, x) in self.variables.iter().zip(self.values.iter_mut()) {
            if let Binding::Output { index, .. } = v.binding {
                *x = self.outputs[index];
            }
        }
    }

    /// One communication step: `do_step(t, h)` with the inputs as set.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), InstanceError> {
        if self.state != State::Step {
            return Err(InstanceError::StepState(self.state));
        }
        if !(t.is_finite() && h.is_finite() && h >= 0.0) {
            return Err(InstanceError::Step { t, h });
        }
        self.sync_ports_inputs();
        self.component
            .do_step(t, h, &self.inputs, &mut self.outputs)
            .map_err(|source| InstanceError::DoStep {
                kind: self.kind.name,
                t,
                source,
            })?;
        self.store_outputs();
        self.time = t + h;
        Ok(())
    }

    fn sync_ports_inputs(&mut self) {
        for (v, x) in self.variables.iter().zip(&self.values) {
            if let Binding::Input(i) = v.binding {
                self.inputs[i] = *x;
            }
        }
    }

    pub fn terminate(&mut self) -> Result<(), InstanceError> {
        if !matches!(self.state, State::Step | State::Initialization) {
            return Err(InstanceError::TerminateState(self.state));
        }
        self.state = State::Terminated;
        self.component
            .terminate()
            .map_err(|source| InstanceError::Terminate {
                kind: self.kind.name,
                source,
            })
    }

    pub fn reset(&mut self) {
        self.restart();
    }

    /// Sets a real: a parameter or a state start before initialisation ends, an input at
    /// any time before termination, a tunable parameter also while stepping (the
    /// component takes it for its next step; if it refuses, nothing changes).
    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<(), InstanceError> {
        let v = self.variable(vr)?;
        let settable = match &v.binding {
            Binding::Input(_) => matches!(
                self.state,
                State::Instantiated | State::Initialization | State::Step
            ),
            Binding::Parameter(name)
                if v.variability == Variability::Tunable && self.state == State::Step =>
            {
                let name = name.clone();
                self.component
                    .set_tunable(&name, x)
                    .map_err(|source| InstanceError::Retune {
                        kind: self.kind.name,
                        variable: name,
                        value: x,
                        source,
                    })?;
                true
            }
            Binding::Parameter(_) | Binding::Output { state: true, .. } => {
                self.before_initialization_ends()
            }
            _ => {
                return Err(InstanceError::NotSettable {
                    variable: v.name.clone(),
                    causality: v.causality.as_str(),
                })
            }
        };
        if !settable {
            let v = self.variable(vr)?;
            return Err(InstanceError::NotSettableNow {
                variable: v.name.clone(),
                causality: v.causality.as_str(),
                state: self.state,
                tunable: self
                    .variables
                    .iter()
                    .filter(|v| v.variability == Variability::Tunable)
                    .map(|v| v.name.clone())
                    .collect(),
            });
        }
        self.values[vr as usize] = x;
        Ok(())
    }

    /// A real's current value. A calculated parameter is known once initialised; read
    /// during initialisation it is computed from the parameters as set so far.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, InstanceError> {
        let v = self.variable(vr)?;
        match &v.binding {
            Binding::Time => Ok(self.time),
            Binding::Constant => Err(InstanceError::NotReal(v.name.clone())),
            Binding::Calculated(_) if self.before_initialization_ends() => {
                let mut probe = (self.kind.instantiate)();
                probe.set_parameters(&self.parameters()).map_err(|source| {
                    InstanceError::Parameters {
                        kind: self.kind.name,
                        source,
                    }
                })?;
                let calculated = probe.calculated_parameters();
                self.store_calculated(&calculated);
                Ok(self.values[vr as usize])
            }
            _ => Ok(self.values[vr as usize]),
        }
    }

    /// The value of a constant (a non-real parameter fixed at export).
    pub fn get_fixed(&self, vr: u32) -> Result<Fixed<'_>, InstanceError> {
        let v = self.variable(vr)?;
        match &v.value {
            FmiValue::Integer(i) => Ok(Fixed::Integer(*i)),
            FmiValue::Boolean(b) => Ok(Fixed::Boolean(*b)),
            FmiValue::Text(s) => Ok(Fixed::Text(s)),
            FmiValue::Real { .. } => Err(InstanceError::Real(v.name.clone())),
        }
    }

    /// Every constant text by value reference (for the C APIs to keep as C strings).
    pub fn texts(&self) -> Vec<(u32, String)> {
        self.variables
            .iter()
            .filter_map(|v| match &v.value {
                FmiValue::Text(s) => Some((v.value_reference, s.clone())),
                _ => None,
            })
            .collect()
    }

    /// Why a setter of another type cannot set `vr`.
    pub fn refuse_set(&self, vr: u32) -> InstanceError {
        match self.variable(vr) {
            Ok(v) if v.binding == Binding::Constant => InstanceError::FixedAtExport(v.name.clone()),
            Ok(v) => InstanceError::OtherType(v.name.clone()),
            Err(e) => e,
        }
    }

    pub fn description(&self) -> &ModelDescription {
        &self.description
    }
}

/// A local path from an FMI 2 resource location: a `file:` URI (`file:///dir`,
/// `file:/dir`, `file://localhost/dir`), percent-encoded.
pub fn path_from_uri(uri: &str) -> Result<PathBuf, InstanceError> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| {
            uri.strip_prefix("file:/")
                .filter(|r| !r.starts_with('/'))
                .map(|r| format!("/{r}"))
        })
        .ok_or_else(|| InstanceError::NotLocalUri(uri.to_string()))?;
    let bytes = rest.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| InstanceError::BadEscape(uri.to_string()))?;
            decoded.push(hex);
            i += 3;
        } else {
            decoded.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(decoded).map_err(|_| InstanceError::NotUtf8(uri.to_string()))?;
    Ok(PathBuf::from(text))
}

/// The built-in model `name`, which an exported FMU runs: the library is its own process
/// inside another tool, with no orchestrator to register kinds.
fn builtin_kind(name: &str) -> Option<Kind> {
    crate::builtin_kinds().into_iter().find(|k| k.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            path_from_uri("file:///tmp/a%20b/resources/").unwrap(),
            PathBuf::from("/tmp/a b/resources/")
        );
        assert_eq!(
            path_from_uri("file:/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert_eq!(
            path_from_uri("file://localhost/tmp/x").unwrap(),
            PathBuf::from("/tmp/x")
        );
        assert!(path_from_uri("http://example.org/x").is_err());
        assert!(path_from_uri("file:///tmp/%zz").is_err());
    }
}
