//! What the subcommands share: the exit codes, loading a scenario with its errors
//! printed, results folders and study markers.

use std::path::{Path, PathBuf};

use scenario::{RunFlags, Scenario};

pub use engine::execution::exit::{
    CONFIG as EXIT_CONFIG, FAILED as EXIT_FAILED, IO as EXIT_IO, VERDICT as EXIT_VERDICT,
};

/// Loads and validates a scenario, printing every error.
pub fn load(path: &Path, overrides: &[String], flags: &RunFlags) -> Option<Scenario> {
    match Scenario::load_with_flags(path, overrides, flags) {
        Ok(s) => Some(s),
        Err(errors) => {
            eprintln!("{errors}");
            None
        }
    }
}

/// A results folder: the one given (refused if it holds files, unless `force` clears it),
/// or a new one under `runs/` named after `scenario`.
pub fn results_folder(out: Option<&Path>, scenario: &str, force: bool) -> Result<PathBuf, i32> {
    let existing = if force {
        engine::run_dir::Existing::Clear
    } else {
        engine::run_dir::Existing::Refuse
    };
    engine::run_dir::create_with(out, scenario, existing).map_err(|e| {
        if matches!(e, engine::run_dir::RunDirError::NotEmpty { .. }) {
            eprintln!("error: --out {e}");
            return EXIT_CONFIG;
        }
        let shown = out.map_or_else(|| format!("runs/{scenario}"), |p| p.display().to_string());
        eprintln!("error: cannot create the results folder {shown}: {e}");
        EXIT_IO
    })
}

/// Marks a study's folder as one results folder with its runs (`study.json`), before
/// any of them starts: `clean` then never takes them one by one.
pub fn mark_study(dir: &Path, study: &str, scenario: &str) -> Result<(), i32> {
    engine::run_dir::mark_study(dir, study, scenario).map_err(|e| {
        eprintln!("error: cannot write the study's marker {e}");
        EXIT_IO
    })
}

/// The running `orchestrator`, which `check-component` starts a built-in kind from.
pub fn this_executable() -> Result<PathBuf, i32> {
    std::env::current_exe().map_err(|e| {
        eprintln!("error: cannot find the orchestrator executable: {e}");
        EXIT_IO
    })
}

/// The slice `--shard` names (`I/N`, `auto`, `auto/N`), told on stderr when a scheduler's
/// environment gave it; a bad one is the config exit code.
pub fn shard(arg: Option<&str>) -> Result<Option<studies::campaign::Shard>, i32> {
    let Some(text) = arg else {
        return Ok(None);
    };
    match studies::campaign::Shard::resolve(text, |name| std::env::var(name).ok()) {
        Ok(resolved) => {
            if text.trim().starts_with("auto") {
                eprintln!("shard {} ({})", resolved.shard, resolved.source);
            }
            Ok(Some(resolved.shard))
        }
        Err(e) => {
            eprintln!("error: {e}");
            Err(EXIT_CONFIG)
        }
    }
}
