//! Every way importing or driving an FMU can fail, as one error type.
//!
//! One enum for the whole crate, because the adapter above it reports these to a person
//! and rarely branches on them; each variant carries what that person needs to find the
//! cause: the file, the XML line and column, the C function, its status and the time.

use std::fmt;
use std::path::PathBuf;

use crate::attributes::VariableType;
use crate::state::InstanceState;

/// The status an FMI function returned (`fmi2Status` / `fmi3Status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The call succeeded.
    Ok,
    /// The call succeeded, but something is questionable; the FMU logged why.
    Warning,
    /// The call failed, but the instance may still be read (and, after `doStep`, terminated).
    Discard,
    /// The call failed; the instance can only be freed (values read are for diagnostics only).
    Error,
    /// Every instance of this FMU is corrupted; no further FMI call is allowed.
    Fatal,
    /// FMI 2 only: an asynchronous `doStep` is still running (never requested by this crate).
    Pending,
    /// A value outside the standard's enumeration; treated like [`Status::Error`].
    Unknown(i32),
}

impl Status {
    pub(crate) fn from_fmi2(code: i32) -> Status {
        match code {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Unknown(other),
        }
    }

    pub(crate) fn from_fmi3(code: i32) -> Status {
        match code {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            other => Status::Unknown(other),
        }
    }

    /// OK and Warning let the simulation go on; everything else stops it.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Ok => f.write_str("OK"),
            Status::Warning => f.write_str("Warning"),
            Status::Discard => f.write_str("Discard"),
            Status::Error => f.write_str("Error"),
            Status::Fatal => f.write_str("Fatal"),
            Status::Pending => f.write_str("Pending"),
            Status::Unknown(code) => write!(f, "unknown status {code}"),
        }
    }
}

/// Why an FMU could not be unpacked, read, loaded or driven.
/// Why an array variable's shape is not known.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ShapeError {
    /// A fixed dimension too large for this machine.
    TooLarge(u64),
    /// A dimension names a value reference no scalar variable has.
    NoSuchDimension(u32),
    /// A dimension names a variable without a whole start value.
    NoWholeStart(String),
}

impl std::fmt::Display for ShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShapeError::TooLarge(n) => write!(f, "a dimension of {n} elements is too large"),
            ShapeError::NoSuchDimension(vr) => write!(
                f,
                "its dimension names value reference {vr}, which no scalar variable has"
            ),
            ShapeError::NoWholeStart(name) => {
                write!(
                    f,
                    "its dimension is '{name}', which has no whole start value"
                )
            }
        }
    }
}

impl std::error::Error for ShapeError {}

#[derive(Debug)]
#[non_exhaustive]
pub enum FmuError {
    /// A file or folder could not be read or written.
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    /// The file is not a readable zip archive, or one of its entries is damaged.
    Zip { archive: PathBuf, message: String },
    /// An entry would be written outside the unpack folder (absolute path or `..`), or is
    /// a symbolic link.
    UnsafeEntry {
        archive: PathBuf,
        entry: String,
        reason: &'static str,
    },
    /// The archive has more entries than allowed.
    TooManyEntries {
        archive: PathBuf,
        entries: usize,
        limit: usize,
    },
    /// The archive unpacks to more bytes than allowed.
    TooLarge { archive: PathBuf, limit: u64 },
    /// Unpacking was asked to stop (a signal) before it was done.
    Interrupted { archive: PathBuf },
    /// The archive has no `modelDescription.xml` at its root.
    MissingModelDescription { archive: PathBuf },
    /// `modelDescription.xml` is not well-formed XML (or not UTF-8).
    Xml {
        file: PathBuf,
        line: u32,
        column: u32,
        message: String,
    },
    /// `modelDescription.xml` is well-formed but breaks the standard: a missing or invalid
    /// attribute, an unknown element or value.
    InvalidModelDescription {
        file: PathBuf,
        line: u32,
        column: u32,
        element: String,
        message: String,
    },
    /// `fmiVersion` is neither 2.0 nor 3.0.
    UnsupportedFmiVersion { file: PathBuf, version: String },
    /// The FMU has neither a Co-Simulation nor a Model Exchange interface (Scheduled
    /// Execution only, or none).
    NoSupportedInterface { file: PathBuf, interfaces: String },
    /// A Co-Simulation instance of an FMU without that interface.
    NotCoSimulation { file: PathBuf, interfaces: String },
    /// A Model Exchange instance of an FMU without that interface.
    NotModelExchange { file: PathBuf, interfaces: String },
    /// This crate runs FMUs on linux x86_64 only.
    UnsupportedPlatform { platform: String },
    /// The FMU has no binary for this platform.
    MissingBinary {
        archive: PathBuf,
        expected: PathBuf,
        available_platforms: Vec<String>,
    },
    /// The shared library could not be loaded (a missing dependency, a wrong architecture).
    LoadLibrary { library: PathBuf, message: String },
    /// The binary in this platform's folder is not a shared object for this machine (read
    /// from its ELF header): `found` says what it is, `needed` what this machine runs.
    ForeignBinary {
        library: PathBuf,
        found: String,
        needed: &'static str,
    },
    /// The library leaves Python's C API undefined (`symbol`): it was made to be loaded
    /// into a Python process (pythonfmu and similar tools make such FMUs).
    NeedsPython { library: PathBuf, symbol: String },
    /// The shared library lacks a function the standard requires.
    MissingFunction {
        library: PathBuf,
        function: &'static str,
    },
    /// The FMU declares `canBeInstantiatedOnlyOncePerProcess` and is already instantiated.
    AlreadyInstantiated { model: String },
    /// `fmi2Instantiate` / `fmi3InstantiateCoSimulation` returned NULL.
    Instantiation {
        function: &'static str,
        instance: String,
        message: Option<String>,
    },
    /// An FMI function returned Discard, Error, Fatal (or Pending).
    Call {
        function: &'static str,
        status: Status,
        time: f64,
        /// The last error the FMU logged during the call, if it logged one.
        message: Option<String>,
    },
    /// The call is not allowed in the instance's current state.
    InvalidState {
        operation: &'static str,
        state: InstanceState,
        reason: String,
    },
    /// No variable of this kind has this value reference.
    UnknownValueReference {
        value_reference: u32,
        access: &'static str,
    },
    /// The variable belongs to another FMU (or another version of this one).
    ForeignVariable { variable: String },
    /// The variable cannot be set in this state (by its causality, variability, initial).
    NotSettable {
        variable: String,
        state: InstanceState,
        reason: String,
    },
    /// The variable's type cannot be read or written this way.
    TypeMismatch {
        variable: String,
        variable_type: VariableType,
        requested: &'static str,
    },
    /// An array variable used as a scalar signal.
    ArrayVariable { variable: String },
    /// A value cannot be converted exactly (an Int64 beyond 2^53 as f64, 0.5 as an integer).
    NotRepresentable {
        variable: String,
        value: String,
        target: &'static str,
    },
    /// A caller's argument is wrong (slice lengths differ, a NUL inside a string, h ≤ 0).
    InvalidArgument {
        operation: &'static str,
        message: String,
    },
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FmuError::Io {
                path,
                action,
                source,
            } => write!(f, "{}: cannot {action}: {source}", path.display()),
            FmuError::Zip { archive, message } => {
                write!(
                    f,
                    "{}: not a valid FMU archive: {message}",
                    archive.display()
                )
            }
            FmuError::UnsafeEntry {
                archive,
                entry,
                reason,
            } => write!(
                f,
                "{}: refusing entry '{entry}': {reason}",
                archive.display()
            ),
            FmuError::TooManyEntries {
                archive,
                entries,
                limit,
            } => write!(
                f,
                "{}: {entries} entries, more than the limit of {limit}",
                archive.display()
            ),
            FmuError::TooLarge { archive, limit } => write!(
                f,
                "{}: unpacks to more than the limit of {limit} bytes",
                archive.display()
            ),
            FmuError::Interrupted { archive } => {
                write!(f, "{}: unpacking was interrupted", archive.display())
            }
            FmuError::MissingModelDescription { archive } => write!(
                f,
                "{}: no modelDescription.xml at the root of the archive",
                archive.display()
            ),
            FmuError::Xml {
                file,
                line,
                column,
                message,
            } => write!(f, "{}:{line}:{column}: {message}", file.display()),
            FmuError::InvalidModelDescription {
                file,
                line,
                column,
                element,
                message,
            } => write!(
                f,
                "{}:{line}:{column}: <{element}>: {message}",
                file.display()
            ),
            FmuError::UnsupportedFmiVersion { file, version } => write!(
                f,
                "{}: fmiVersion \"{version}\" is not supported (only 2.0 and 3.0)",
                file.display()
            ),
            FmuError::NoSupportedInterface { file, interfaces } => write!(
                f,
                "{}: the FMU has neither a Co-Simulation nor a Model Exchange interface \
                 (it has: {interfaces}); only those two are supported",
                file.display()
            ),
            FmuError::NotCoSimulation { file, interfaces } => write!(
                f,
                "{}: the FMU has no Co-Simulation interface (it has: {interfaces})",
                file.display()
            ),
            FmuError::NotModelExchange { file, interfaces } => write!(
                f,
                "{}: the FMU has no Model Exchange interface (it has: {interfaces})",
                file.display()
            ),
            FmuError::UnsupportedPlatform { platform } => {
                write!(f, "FMUs can only be run on linux x86_64, not on {platform}")
            }
            FmuError::MissingBinary {
                archive,
                expected,
                available_platforms,
            } => {
                write!(
                    f,
                    "{}: no binary for this platform: expected {}; ",
                    archive.display(),
                    expected.display()
                )?;
                if available_platforms.is_empty() {
                    write!(f, "the FMU has no binaries")
                } else {
                    write!(
                        f,
                        "the FMU has binaries for: {}",
                        available_platforms.join(", ")
                    )
                }
            }
            FmuError::LoadLibrary { library, message } => {
                write!(f, "{}: cannot load: {message}", library.display())
            }
            FmuError::ForeignBinary {
                library,
                found,
                needed,
            } => write!(
                f,
                "{}: is {found}; this machine needs an {needed} shared object",
                library.display()
            ),
            FmuError::NeedsPython { library, symbol } => write!(
                f,
                "{}: cannot load: it needs the Python interpreter's symbol {symbol}: the FMU \
                 was made by pythonfmu or a similar tool and expects to be loaded into a \
                 Python process; the bench loads FMUs into processes of its own, without \
                 Python (run it with FMPy, or export it as a self-contained FMU)",
                library.display()
            ),
            FmuError::MissingFunction { library, function } => write!(
                f,
                "{}: the library does not export {function}",
                library.display()
            ),
            FmuError::AlreadyInstantiated { model } => write!(
                f,
                "{model} can be instantiated only once per process, and an instance exists"
            ),
            FmuError::Instantiation {
                function,
                instance,
                message,
            } => {
                write!(f, "{function} failed for instance '{instance}'")?;
                if let Some(message) = message {
                    write!(f, ": {message}")?;
                }
                Ok(())
            }
            FmuError::Call {
                function,
                status,
                time,
                message,
            } => {
                write!(f, "{function} returned {status} at t = {time}")?;
                if let Some(message) = message {
                    write!(f, ": {message}")?;
                }
                Ok(())
            }
            FmuError::InvalidState {
                operation,
                state,
                reason,
            } => write!(f, "{operation} is not allowed in state {state}: {reason}"),
            FmuError::UnknownValueReference {
                value_reference,
                access,
            } => write!(
                f,
                "no {access} variable has value reference {value_reference}"
            ),
            FmuError::ForeignVariable { variable } => write!(
                f,
                "variable '{variable}' is not one of this FMU's variables"
            ),
            FmuError::NotSettable {
                variable,
                state,
                reason,
            } => write!(
                f,
                "variable '{variable}' cannot be set in state {state}: {reason}"
            ),
            FmuError::TypeMismatch {
                variable,
                variable_type,
                requested,
            } => write!(
                f,
                "variable '{variable}' is {variable_type}, it cannot be accessed as {requested}"
            ),
            FmuError::ArrayVariable { variable } => write!(
                f,
                "variable '{variable}' is an array; arrays are not supported as signals"
            ),
            FmuError::NotRepresentable {
                variable,
                value,
                target,
            } => write!(
                f,
                "variable '{variable}': value {value} is not exactly representable as {target}"
            ),
            FmuError::InvalidArgument { operation, message } => {
                write!(f, "{operation}: {message}")
            }
        }
    }
}

impl std::error::Error for FmuError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FmuError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
