//! FMI 2.0 and 3.0 FMUs as components of a run (`kind = "fmu"`): Co-Simulation FMUs step
//! themselves ([`component`]), Model Exchange FMUs are integrated by the bench
//! ([`model_exchange`], with [`solver`] and [`events`]); [`settings`] reads which.
//!
//! The orchestrator takes an FMU from the unpack cache ([`cache`]) when it loads the
//! scenario — unpacking it there once, the first time — and holds the cache entry for
//! as long as the scenario lives; its model description becomes the component's
//! ([`description`]), checked like any built-in kind's. Under process hosting the FMU's
//! library is loaded in the component's own process — an FMU that crashes ends that
//! process, not the run's log — which opens the same unpacked folder; `--in-process`
//! loads it in the orchestrator.

pub mod cache;
pub mod component;
pub mod description;
pub mod events;
pub mod model_exchange;
pub mod settings;
pub mod solver;
pub mod units;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use scenario::kinds::{ComponentKind, KindError, KindProvider, ProcessEntry, SentFileEntry};
use scenario::{join, Context, Entry, Table};

pub use component::FmuComponent;
pub use description::{FmuDescription, FMU_KIND};
pub use model_exchange::ModelExchangeComponent;
pub use settings::Run;

/// What `kind = "fmu"` takes before its FMU is known: the file. Its variables are then
/// the FMU's own (`orchestrator describe PATH.fmu`).
pub fn kind_description() -> cosim::ModelDescription {
    cosim::ModelDescription {
        kind: FMU_KIND.into(),
        role: cosim::Role::Fmu,
        timing: cosim::StepTiming::Continuous,
        summary: "an FMI 2.0 or 3.0 FMU, Co-Simulation or Model Exchange; its variables are the \
             FMU's (describe PATH.fmu)"
            .into(),
        variables: kind_variables(),
    }
}

/// The kind's own keys as `describe fmu` lists them (an FMU variable of the same name is
/// shadowed by them).
fn kind_variables() -> Vec<cosim::Variable> {
    use cosim::Variable;
    let mut interface = Variable::choice(
        settings::INTERFACE_KEY,
        &settings::INTERFACES,
        "co-simulation",
        "which interface runs: Co-Simulation when the FMU has it, else Model Exchange",
    );
    interface.start = None;
    interface.optional = true;
    vec![
        Variable::file("fmu", "the .fmu file, relative to the config that names it"),
        interface,
        Variable::choice(
            settings::SOLVER_KEY,
            &settings::SOLVERS,
            settings::DEFAULT_SOLVER,
            "Model Exchange: the bench's integrator (adaptive Dormand-Prince 5(4), or fixed-step)",
        ),
        Variable {
            ty: cosim::VariableType::Integer,
            ..Variable::parameter(
                settings::SUBSTEPS_KEY,
                "1",
                "Model Exchange, rk4 and euler: equal steps per communication step",
            )
            .default(1.0)
            .range(
                settings::SUBSTEPS_RANGE.0 as f64,
                settings::SUBSTEPS_RANGE.1 as f64,
            )
        },
        Variable::parameter(
            settings::RTOL_KEY,
            "1",
            "Model Exchange, dopri5: relative tolerance per step",
        )
        .default(settings::DEFAULT_RTOL)
        .range(settings::RTOL_RANGE.0, settings::RTOL_RANGE.1),
        Variable::parameter(
            settings::ATOL_KEY,
            "1",
            "Model Exchange, dopri5: absolute tolerance per step, in the states' units",
        )
        .default(settings::DEFAULT_ATOL)
        .range(settings::ATOL_RANGE.0, settings::ATOL_RANGE.1),
    ]
}

/// An FMU could not be made ready.
#[derive(Debug, thiserror::Error)]
pub enum FmuKindError {
    /// The unpack cache: its folder, a signal while the FMU was read.
    #[error("{0}")]
    Cache(#[from] cache::CacheError),
    /// The FMU itself: unpacking, its model description, its folder.
    #[error("{0}")]
    Fmu(#[from] fmi::FmuError),
}

impl From<cache::UnpackError> for FmuKindError {
    fn from(e: cache::UnpackError) -> Self {
        match e {
            cache::UnpackError::Cache(e) => FmuKindError::Cache(e),
            cache::UnpackError::Fmu(e) => FmuKindError::Fmu(e),
        }
    }
}

/// An FMU ready to be instantiated: unpacked, its description mapped.
#[derive(Debug, Clone)]
pub struct FmuKind {
    pub fmu: fmi::Fmu,
    /// The `.fmu` file.
    pub source: PathBuf,
    pub map: Arc<FmuDescription>,
    /// How long unpacking it took (zero for a folder another process unpacked).
    pub unpacked_in: std::time::Duration,
    /// Keeps the cache entry from eviction while any clone lives.
    pub lease: Option<Arc<cache::Lease>>,
    /// Which interface runs, and for Model Exchange how it is integrated.
    pub run: Run,
}

impl FmuKind {
    /// Takes `path` from the unpack cache (unpacking it there if it is not yet) and maps
    /// its description; refuses what the bench cannot run, with the reason.
    pub fn unpack(path: &Path) -> Result<FmuKind, FmuKindError> {
        let options = fmi::UnpackOptions {
            interrupted: Some(hosting::signals::interrupted),
            ..Default::default()
        };
        let started = std::time::Instant::now();
        let cached = cache::Cache::open()?.unpack(path, &options)?;
        Ok(FmuKind {
            unpacked_in: started.elapsed(),
            lease: Some(Arc::new(cached.lease)),
            ..Self::from_fmu(cached.fmu, path)
        })
    }

    /// Opens the folder another process unpacked `source` into (a component process),
    /// holding its cache entry while it is used.
    pub fn open_unpacked(directory: &Path, source: &Path) -> Result<FmuKind, FmuKindError> {
        let lease = cache::lease_of_directory(directory)?;
        let fmu = fmi::Fmu::open_unpacked(directory, source)?;
        Ok(FmuKind {
            lease: lease.map(Arc::new),
            ..Self::from_fmu(fmu, source)
        })
    }

    /// Unpacks `copy`, an archive of this process's own (the one an agent was sent), into
    /// a private folder beside it, removed with the kind: not into the shared cache.
    pub fn unpack_copy(copy: &Path) -> Result<FmuKind, FmuKindError> {
        let options = fmi::UnpackOptions {
            interrupted: Some(hosting::signals::interrupted),
            parent_directory: copy.parent().map(Path::to_path_buf),
            ..Default::default()
        };
        let started = std::time::Instant::now();
        let fmu = fmi::Fmu::unpack_with(copy, &options)?;
        Ok(FmuKind {
            unpacked_in: started.elapsed(),
            ..Self::from_fmu(fmu, copy)
        })
    }

    fn from_fmu(fmu: fmi::Fmu, source: &Path) -> FmuKind {
        let shown = source.file_name().map_or_else(
            || source.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let map = Arc::new(description::map(fmu.description(), &shown));
        FmuKind {
            run: Run::default_for(fmu.description()),
            fmu,
            source: source.to_path_buf(),
            map,
            unpacked_in: std::time::Duration::ZERO,
            lease: None,
        }
    }

    /// `FMU BouncingBall`, for messages and process listings.
    pub fn label(&self) -> String {
        match self.run {
            Run::CoSimulation => format!("FMU {}", self.fmu.description().model_name),
            Run::ModelExchange(_) => {
                format!("FMU {} (Model Exchange)", self.fmu.description().model_name)
            }
        }
    }

    pub fn instantiate(&self, instance: &str) -> Box<dyn cosim::Component> {
        match self.run {
            Run::CoSimulation => Box::new(FmuComponent::new(
                self.fmu.clone(),
                self.map.clone(),
                instance,
            )),
            Run::ModelExchange(method) => Box::new(ModelExchangeComponent::new(
                self.fmu.clone(),
                self.map.clone(),
                instance,
                method,
            )),
        }
    }
}

/// The key of an FMU component's file (`fmu = "models/X.fmu"`), relative to its config.
const FMU_KEY: &str = "fmu";
/// Every key of an FMU component's table that is the kind's, not the FMU's.
const KEYS: [&str; 6] = [
    FMU_KEY,
    settings::INTERFACE_KEY,
    settings::SOLVER_KEY,
    settings::SUBSTEPS_KEY,
    settings::RTOL_KEY,
    settings::ATOL_KEY,
];
/// The arguments that tell a component process where its FMU was unpacked.
const FMU_DIR_ARG: &str = "--fmu-dir";
const FMU_ARG: &str = "--fmu";
/// On another host: the agent's copy of the archive, which the process unpacks itself.
const FMU_COPY_ARG: &str = "--fmu-copy";

/// `kind = "fmu"`: Co-Simulation FMUs, each unpacked and described when the scenario is
/// read, so that its variables are checked like any kind's.
pub struct FmuKinds;

impl KindProvider for FmuKinds {
    fn names(&self) -> Vec<String> {
        vec![FMU_KIND.to_string()]
    }

    fn keys(&self) -> &[&'static str] {
        &KEYS
    }

    fn read(
        &self,
        _name: &str,
        cx: &mut Context,
        table: &Table,
        entry: &Entry,
        path: &str,
    ) -> Option<Arc<dyn ComponentKind>> {
        let (fmu_path, origin) = cx.required_file(
            table,
            entry,
            path,
            FMU_KEY,
            "a component of kind 'fmu' names its file: fmu = \"models/X.fmu\"",
        )?;
        match FmuKind::unpack(&fmu_path) {
            Ok(kind) => {
                let run = settings::read(cx, table, path, kind.fmu.description())?;
                Some(Arc::new(FmuKind { run, ..kind }))
            }
            Err(e) => {
                cx.error(origin, &join(path, FMU_KEY), e.to_string());
                None
            }
        }
    }

    fn descriptions(&self) -> Vec<cosim::ModelDescription> {
        vec![kind_description()]
    }

    fn describe(&self, target: &str) -> Option<Result<Arc<dyn ComponentKind>, KindError>> {
        let path = Path::new(target);
        (target.ends_with(".fmu") || path.is_file()).then(|| {
            FmuKind::unpack(path)
                .map(|kind| Arc::new(kind) as Arc<dyn ComponentKind>)
                .map_err(|e| KindError(format!("{target}: {e}")))
        })
    }

    fn in_component_process(
        &self,
        _name: &str,
        arguments: &[OsString],
        _parameters: &cosim::Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError> {
        let value = |key: &str| {
            arguments
                .iter()
                .position(|a| a == key)
                .and_then(|i| arguments.get(i + 1))
                .map(PathBuf::from)
                .ok_or_else(|| KindError(format!("missing {key}")))
        };
        let run = Run::from_arguments(arguments).map_err(|e| KindError(e.to_string()))?;
        let kind = match value(FMU_COPY_ARG) {
            Ok(copy) => FmuKind::unpack_copy(&copy),
            Err(_) => FmuKind::open_unpacked(&value(FMU_DIR_ARG)?, &value(FMU_ARG)?),
        };
        kind.map(|kind| Arc::new(FmuKind { run, ..kind }) as Arc<dyn ComponentKind>)
            .map_err(|e| KindError(e.to_string()))
    }
}

impl ComponentKind for FmuKind {
    fn name(&self) -> &str {
        FMU_KIND
    }

    fn label(&self) -> String {
        FmuKind::label(self)
    }

    fn description(&self) -> &cosim::ModelDescription {
        &self.map.description
    }

    fn unsupported(&self) -> &[(String, String)] {
        &self.map.unsupported
    }

    fn unpack_time(&self) -> std::time::Duration {
        self.unpacked_in
    }

    fn instantiate(&self, instance: &str) -> Box<dyn cosim::Component> {
        FmuKind::instantiate(self, instance)
    }

    fn process(&self) -> ProcessEntry {
        let mut arguments = vec![
            FMU_DIR_ARG.into(),
            self.fmu.directory().into(),
            FMU_ARG.into(),
            self.source.clone().into(),
        ];
        arguments.extend(self.run.to_arguments());
        ProcessEntry::Own { arguments }
    }

    /// The archive is sent; the agent's copy is unpacked by the component process (the
    /// orchestrator's cache folder is not there).
    fn on_another_host(&self) -> Option<SentFileEntry> {
        let mut arguments = vec![FMU_COPY_ARG.into(), self.source.clone().into()];
        arguments.extend(self.run.to_arguments());
        Some(SentFileEntry {
            file: self.source.clone(),
            arguments,
            file_argument: 1,
        })
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}
