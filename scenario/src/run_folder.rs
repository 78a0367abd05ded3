//! The names of a run folder's files and folders, declared once. They live here, at the
//! bottom, because every layer writes into the folder: the scenario's records of what
//! each component was given, the hosting's launch files, the engine's log and summary,
//! the studies' results.

/// The log of a run: one row per step, every logged signal.
pub const LOG_FILE: &str = "log.csv";
/// The MDF 4 copy of the log, with `[log] format = ["csv", "mf4"]`.
pub const MF4_FILE: &str = "log.mf4";
/// The run's summary (`engine::summary::Summary`), reserved when it starts.
pub const SUMMARY_FILE: &str = "summary.json";
/// The per-second series of a paced run's timing.
pub const TIMING_FILE: &str = "timing.csv";
/// The overrides applied, of a run that could have some (`scenario::overrides`).
pub const OVERRIDES_FILE: &str = "overrides.csv";
/// The folder of what each component was given: [`params_file_name`],
/// [`inputs_file_name`] and [`launch_file_name`] of each.
pub const COMPONENTS_FOLDER: &str = "components";

/// The marker of a study's folder (see the module's description).
pub const STUDY_FILE: &str = "study.json";
/// What a sweep writes at its end: every variant's outcome.
pub const SWEEP_FILE: &str = "sweep.json";
/// The subfolder of a sweep's folder where its measuring scenarios run.
pub const MEASURES_FOLDER: &str = "measures";
/// What a test campaign (or a shard of one) writes at its end.
pub const RESULTS_FILE: &str = "results.json";
/// What a phase plane writes at its end.
pub const PHASE_PLANE_FILE: &str = "phase_plane.json";
/// The pages a report writes at its end.
pub const REPORT_MD_FILE: &str = "report.md";
pub const REPORT_HTML_FILE: &str = "report.html";
/// The figures of a study (or of the runs plotted).
pub const PLOTS_FOLDER: &str = "plots";

/// `<component>.params.toml` in [`COMPONENTS_FOLDER`]: the parameters it was given.
pub fn params_file_name(component: &str) -> String {
    format!("{component}.params.toml")
}

/// `<component>.inputs.toml` in [`COMPONENTS_FOLDER`]: what fed each of its inputs.
pub fn inputs_file_name(component: &str) -> String {
    format!("{component}.inputs.toml")
}

/// `<component>.launch.toml` in [`COMPONENTS_FOLDER`]: what its process was told.
pub fn launch_file_name(component: &str) -> String {
    format!("{component}.launch.toml")
}
