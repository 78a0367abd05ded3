//! Where a run's results land: `runs/<scenario>/<UTC date-time>-<pid>/` unless the user
//! names a folder. A named folder that holds something already is refused — the files of
//! two runs must never mix — unless the user asks for it to be cleared first. Run folders
//! are private (0700): their files say what a component was given.
//!
//! A study — a sweep, a phase plane, a report, a test campaign, a real-time soak — is one
//! results folder holding runs of its own. Its command marks the folder at once with
//! [`STUDY_FILE`], naming the study and the process writing it, so that the folder is
//! known as one unit (never its runs one by one) even while it is going or after it was
//! killed: its other files (`sweep.json`, `report.md`, …) are only written at its end.

use std::os::unix::fs::DirBuilderExt;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::owner::Owner;

pub use scenario::run_folder::*;

/// A run folder's file could not be read back.
#[derive(Debug, thiserror::Error)]
pub enum RunFolderError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Never quoting the file: its line and column only.
    #[error("{}: not a run's summary ({} at line {}, column {})", path.display(), what(source), source.line(), source.column())]
    Malformed {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// JSON, but no run's summary: it names no status.
    #[error("{}: not a run's summary (it names no status)", path.display())]
    NoStatus { path: PathBuf },
}

/// What kind of mistake a JSON file holds, without quoting it.
fn what(e: &serde_json::Error) -> &'static str {
    match e.classify() {
        serde_json::error::Category::Data => "a field missing or of another type",
        serde_json::error::Category::Io => "unreadable",
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => "not JSON",
    }
}

impl RunFolderError {
    /// The file it is about.
    pub fn path(&self) -> &Path {
        match self {
            RunFolderError::Read { path, .. }
            | RunFolderError::Malformed { path, .. }
            | RunFolderError::NoStatus { path } => path,
        }
    }
}

/// What [`STUDY_FILE`] holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Study {
    /// `sweep`, `phase-plane`, `report`, `test` or `bench-realtime`.
    pub study: String,
    /// The scenario (or report, or campaign) the folder is of.
    pub scenario: String,
    /// The orchestrator that writes it (`None` where `/proc` could not be read).
    pub owner: Option<Owner>,
}

/// Marks `dir` as the folder of a `study` of `scenario`, written by this process.
pub fn mark_study(dir: &Path, study: &str, scenario: &str) -> Result<(), RunDirError> {
    let marker = Study {
        study: study.to_string(),
        scenario: scenario.to_string(),
        owner: Owner::this_process(),
    };
    let path = dir.join(STUDY_FILE);
    let text = serde_json::to_string_pretty(&marker).map_err(RunDirError::Marker)? + "\n";
    std::fs::write(&path, text).map_err(|source| RunDirError::Write { path, source })
}

/// The study `dir` is the folder of, if it holds a readable [`STUDY_FILE`].
pub fn read_study(dir: &Path) -> Option<Study> {
    let text = std::fs::read_to_string(dir.join(STUDY_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

/// A results folder could not be made ready, or a study's marker written.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// A named folder holds files and is not to be cleared.
    #[error("{} already holds files (of an earlier run?); choose another folder, or --force to clear it first", dir.display())]
    NotEmpty { dir: PathBuf },
    #[error("cannot clear {}: {source}", path.display())]
    Clear {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Marker(serde_json::Error),
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// As an I/O error of the same kind and text, for a run's error (a folder that is not
/// empty: `AlreadyExists`).
impl From<RunDirError> for std::io::Error {
    fn from(e: RunDirError) -> std::io::Error {
        let kind = match &e {
            RunDirError::NotEmpty { .. } => std::io::ErrorKind::AlreadyExists,
            RunDirError::Clear { source, .. }
            | RunDirError::Create { source, .. }
            | RunDirError::Write { source, .. } => source.kind(),
            RunDirError::Marker(_) => std::io::ErrorKind::Other,
        };
        std::io::Error::new(kind, e.to_string())
    }
}

/// What to do with a named results folder that is not empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Existing {
    /// Refuse it (the default).
    #[default]
    Refuse,
    /// Remove what it holds first (`--force`).
    Clear,
}

/// Makes the folder for results: `out`, or a new one under `runs/` named after `scenario`.
pub fn create(out: Option<&Path>, scenario: &str) -> Result<PathBuf, RunDirError> {
    create_with(out, scenario, Existing::Refuse)
}

pub fn create_with(
    out: Option<&Path>,
    scenario: &str,
    existing: Existing,
) -> Result<PathBuf, RunDirError> {
    let dir = match out {
        Some(dir) => {
            prepare(dir, existing)?;
            dir.to_path_buf()
        }
        None => {
            let seconds = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            Path::new("runs").join(scenario).join(format!(
                "{}-{}",
                utc_stamp(seconds),
                std::process::id()
            ))
        }
    };
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(&dir)
        .map_err(|source| RunDirError::Create {
            path: dir.clone(),
            source,
        })?;
    Ok(dir)
}

/// Checks a named folder: absent or empty is fine; otherwise it is refused or cleared.
fn prepare(dir: &Path, existing: Existing) -> Result<(), RunDirError> {
    let Ok(mut entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    if entries.next().is_none() {
        return Ok(());
    }
    match existing {
        Existing::Refuse => Err(RunDirError::NotEmpty {
            dir: dir.to_path_buf(),
        }),
        Existing::Clear => {
            let named = |path: &Path, source: std::io::Error| RunDirError::Clear {
                path: path.to_path_buf(),
                source,
            };
            for entry in std::fs::read_dir(dir).map_err(|e| named(dir, e))?.flatten() {
                let path = entry.path();
                let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
                let removed = if is_dir {
                    std::fs::remove_dir_all(&path)
                } else {
                    std::fs::remove_file(&path)
                };
                removed.map_err(|e| named(&path, e))?;
            }
            Ok(())
        }
    }
}

/// `YYYYmmdd-HHMMSS` of a Unix time, UTC.
fn utc_stamp(unix_seconds: u64) -> String {
    let (year, month, day, h, m, s) = utc_civil(unix_seconds);
    format!("{year:04}{month:02}{day:02}-{h:02}{m:02}{s:02}")
}

/// `YYYY-mm-ddTHH:MM:SS` of a Unix time, UTC: ISO 8601 as JUnit's `timestamp` takes it
/// (its schema has no zone designator).
pub fn utc_iso8601(unix_seconds: u64) -> String {
    let (year, month, day, h, m, s) = utc_civil(unix_seconds);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}")
}

/// The UTC date and time of a Unix time (civil-from-days, proleptic Gregorian).
fn utc_civil(unix_seconds: u64) -> (i64, i64, i64, u64, u64, u64) {
    let days = (unix_seconds / 86_400) as i64;
    let secs = unix_seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day, secs / 3600, secs % 3600 / 60, secs % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_study_marker_names_this_process() {
        let dir = std::env::temp_dir().join(format!("study-marker-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        mark_study(&dir, "sweep", "hw1_step_sweep").unwrap();
        let study = read_study(&dir).unwrap();
        assert_eq!(
            (study.study.as_str(), study.scenario.as_str()),
            ("sweep", "hw1_step_sweep")
        );
        assert_eq!(study.owner, Owner::this_process());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn known_dates() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000");
        assert_eq!(utc_stamp(1_797_059_723), "20261212-071523");
        assert_eq!(utc_iso8601(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(utc_iso8601(1_797_059_723), "2026-12-12T07:15:23");
    }
}
