//! Virtual environments for the tests that need Python packages: made under the target
//! folder from a pinned requirements file in tests/python/ on first use, and reused while
//! their record of the requirements matches the file. Without PyPI this fails the test,
//! saying so; it never passes silently.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::Bounded;

use super::repo;

/// `target/<name>`: beside the test binaries' own folder.
pub fn venv_dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the target folder")
        .join(name)
}

fn run_checked(command: &mut Command, what: &str) -> Result<(), String> {
    let output = command
        .bounded_output()
        .map_err(|e| format!("{what}: cannot start {command:?}: {e}"))?;
    if output.status.success() {
        return Ok(());
    }
    Err(format!(
        "{what} failed ({}):\n{}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    ))
}

/// The Python of the virtual environment `target/<name>` with the packages of
/// `tests/python/<requirements>` installed: `Err` says what failed (creating it needs
/// `python3 -m venv`, or `SIMBENCH_PYTHON`, and PyPI).
pub fn venv(name: &str, requirements: &str, what: &str) -> Result<PathBuf, String> {
    let venv = venv_dir(name);
    let requirements = repo().join("tests/python").join(requirements);
    let wanted = std::fs::read_to_string(&requirements)
        .map_err(|e| format!("{}: {e}", requirements.display()))?;
    let stamp = venv.join("simbench-requirements.txt");
    let python = venv.join("bin/python");
    if python.is_file() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(&*wanted) {
        return Ok(python);
    }
    let _ = std::fs::remove_dir_all(&venv);
    let base = std::env::var("SIMBENCH_PYTHON").unwrap_or_else(|_| "python3".into());
    run_checked(
        Command::new(&base).arg("-m").arg("venv").arg(&venv),
        &format!(
            "creating the virtual environment {} with `{base} -m venv` (Debian: apt-get install python3-venv)",
            venv.display()
        ),
    )?;
    run_checked(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--disable-pip-version-check",
                "--no-input",
            ])
            .args(["--timeout", "60", "--retries", "2", "-r"])
            .arg(&requirements),
        &format!(
            "installing {what} from PyPI into the test's virtual environment (is PyPI reachable?)"
        ),
    )?;
    std::fs::write(&stamp, &wanted).map_err(|e| e.to_string())?;
    Ok(python)
}
