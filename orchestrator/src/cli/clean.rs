//! `clean`: removes old results folders, keeping the newest of each scenario.
//!
//! What it removes, and only that:
//!
//! * **Whole results folders the bench made**, each recognised by its marker at its top: a
//!   run's `summary.json`; a study's `study.json` (a sweep, phase plane, report, test
//!   campaign or soak, written when it starts); or, of an older bench's finished studies,
//!   `sweep.json`, `phase_plane.json`, `results.json` or `report.md` with `report.html`.
//!   A results folder is never looked into for others: a sweep goes with its variants, a
//!   report with its sections, or not at all.
//! * **Only where runs are written**: in DIR (`runs/` by default) and in its folders (the
//!   scenario folders), two levels and no deeper; never through a symbolic link, never
//!   into `target/` or a hidden folder. A folder named like a results folder
//!   (`<date-time>-<pid>`) without a marker is left and named.
//! * **Never a run still going**: one whose reservation names its orchestrator by pid and
//!   start time ([`engine::owner`]) while that process lives. An older bench's reservation
//!   names no process: its run is taken for dead when the pid in the folder's name is
//!   gone, or when nothing in the folder changed for [`STALE_AFTER`]; else it is kept.
//!
//! More than [`ASK_ABOVE`] folders are removed only after a yes on a terminal, or with
//! `--yes`.

use std::collections::BTreeMap;
use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use engine::owner::{pid_liveness, Liveness, Owner, PidState};
use engine::run_dir::{
    MEASURES_FOLDER, PHASE_PLANE_FILE, PLOTS_FOLDER, REPORT_HTML_FILE, REPORT_MD_FILE,
    RESULTS_FILE, STUDY_FILE, SUMMARY_FILE, SWEEP_FILE,
};
use engine::summary::Reservation;
use engine::summary::Summary;

use super::common::{EXIT_CONFIG, EXIT_IO};

/// Removing more folders than this asks first (or needs `--yes`).
const ASK_ABOVE: usize = 5;

/// An older bench's reservation (naming no process) whose folder has not changed for this
/// long is a dead run's: a live run appends to its log every few seconds at the least.
const STALE_AFTER: Duration = Duration::from_secs(24 * 3600);

/// The files a finished run or study leaves at its top; the newest of them dates it.
const MARKERS: &[&str] = &[
    SUMMARY_FILE,
    STUDY_FILE,
    SWEEP_FILE,
    PHASE_PLANE_FILE,
    RESULTS_FILE,
    REPORT_MD_FILE,
    REPORT_HTML_FILE,
];

/// A `summary.json` (or other marker) larger than this is not one the bench wrote.
const MARKER_BYTES: u64 = 4 << 20;

#[derive(Debug, Clone, clap::Args)]
pub struct CleanArgs {
    /// The folder the results are in: results folders directly in it, or in its scenario
    /// folders (two levels deep, no deeper).
    #[arg(default_value = "runs")]
    dir: PathBuf,
    /// Keep the N newest results folders of each scenario (0: remove them all).
    #[arg(long, value_name = "N", default_value_t = 0)]
    keep: usize,
    /// Print what would be removed, and remove nothing.
    #[arg(long)]
    dry_run: bool,
    /// Remove more than a few folders without asking (needed when stdin is not a terminal).
    #[arg(long, short = 'y')]
    yes: bool,
}

/// Whether a results folder may be removed.
#[derive(Debug, Clone, PartialEq, Eq)]
enum State {
    /// Finished, or its writer is dead: it may go.
    Done,
    /// Kept whatever `--keep` says, for this reason (its run may still be going).
    Kept(String),
}

/// A results folder the bench made.
#[derive(Debug)]
struct Unit {
    path: PathBuf,
    /// `run`, `sweep`, `phase-plane`, `report`, `test`, `bench-realtime`.
    kind: String,
    scenario: Option<String>,
    /// When its newest marker was written (a run's summary at its end).
    time: SystemTime,
    bytes: u64,
    state: State,
}

/// What the search found.
#[derive(Default)]
struct Found {
    units: Vec<Unit>,
    /// Folders left alone that a reader might have expected to go, and why.
    left: Vec<(PathBuf, &'static str)>,
    problems: Vec<String>,
}

pub fn clean(args: &CleanArgs) -> i32 {
    let dir = &args.dir;
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(m) if m.file_type().is_symlink() => {
            eprintln!(
                "error: {} is a symbolic link, which clean does not follow; give the folder it points to",
                dir.display()
            );
            return EXIT_CONFIG;
        }
        Ok(_) => {
            eprintln!("error: {} is not a folder", dir.display());
            return EXIT_CONFIG;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            println!("nothing to clean: {} does not exist", dir.display());
            return 0;
        }
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", dir.display());
            return EXIT_IO;
        }
    }
    if let Some(message) = inside_a_results_folder(dir) {
        eprintln!("error: {message}");
        return EXIT_CONFIG;
    }
    let mut found = Found::default();
    search(dir, &mut found);
    for (path, why) in &found.left {
        println!("left {} ({why})", path.display());
    }
    if found.units.is_empty() {
        println!(
            "nothing to clean: no results folders of the bench in {} or its folders (looked two levels deep)",
            dir.display()
        );
        return report_problems(&found.problems);
    }
    let (chosen, kept) = choose(found.units, args.keep);
    for unit in &kept {
        if let State::Kept(why) = &unit.state {
            println!("kept {} ({why})", unit.path.display());
        }
    }
    let total: u64 = chosen.iter().map(|u| u.bytes).sum();
    let list = |verb: &str| {
        for unit in &chosen {
            println!(
                "{verb} {} ({}, {})",
                unit.path.display(),
                unit.kind,
                size(unit.bytes)
            );
        }
    };
    let counted = |n: usize| format!("{n} results folder{}", if n == 1 { "" } else { "s" });
    let plan = || {
        list("would remove");
        println!(
            "would remove {}, would free {}; kept {}",
            counted(chosen.len()),
            size(total),
            kept.len()
        );
    };
    if args.dry_run {
        plan();
        return report_problems(&found.problems);
    }
    if chosen.len() > ASK_ABOVE && !args.yes {
        plan();
        if !std::io::stdin().is_terminal() {
            eprintln!(
                "error: clean would remove {} ({}), and stdin is not a terminal to ask: \
                 pass --yes to remove them (or --dry-run to list them only); nothing was removed",
                counted(chosen.len()),
                size(total)
            );
            return EXIT_CONFIG;
        }
        if !confirmed(&format!("remove these {}?", counted(chosen.len()))) {
            println!("nothing removed");
            return report_problems(&found.problems);
        }
    }
    let mut removed = (0usize, 0u64);
    for unit in &chosen {
        // Looked at again just before: a link put in its place is not followed.
        if !std::fs::symlink_metadata(&unit.path).is_ok_and(|m| m.is_dir()) {
            found.problems.push(format!(
                "{} changed since it was looked at (now not a folder): not removed",
                unit.path.display()
            ));
            continue;
        }
        if let Err(e) = std::fs::remove_dir_all(&unit.path) {
            let whole = if unit.path.exists() {
                " (part of it may be gone)"
            } else {
                ""
            };
            found
                .problems
                .push(format!("cannot remove {}: {e}{whole}", unit.path.display()));
            continue;
        }
        if let Some(parent) = unit.path.parent().filter(|p| *p != dir.as_path()) {
            // The scenario's folder, once it holds nothing more (fails if it does).
            let _ = std::fs::remove_dir(parent);
        }
        println!(
            "removed {} ({}, {})",
            unit.path.display(),
            unit.kind,
            size(unit.bytes)
        );
        removed.0 += 1;
        removed.1 += unit.bytes;
    }
    println!(
        "removed {}, freed {}; kept {}",
        counted(removed.0),
        size(removed.1),
        kept.len()
    );
    report_problems(&found.problems)
}

fn report_problems(problems: &[String]) -> i32 {
    for p in problems {
        eprintln!("error: {p}");
    }
    if problems.is_empty() {
        0
    } else {
        EXIT_IO
    }
}

/// Asks on the terminal; only `y` or `yes` is a yes.
fn confirmed(question: &str) -> bool {
    eprint!("{question} [y/N] ");
    let _ = std::io::stderr().flush();
    let mut answer = String::new();
    if std::io::stdin().lock().read_line(&mut answer).is_err() {
        return false;
    }
    matches!(answer.trim().to_ascii_lowercase().as_str(), "y" | "yes")
}

/// Refuses a DIR that is a results folder or inside one: its runs go only with it.
fn inside_a_results_folder(dir: &Path) -> Option<String> {
    let outer = std::fs::canonicalize(dir).ok().and_then(|real| {
        real.ancestors()
            .skip(1)
            .filter_map(|above| identify(above).map(|unit| (above.to_path_buf(), unit)))
            .last()
    });
    if let Some((above, unit)) = outer {
        return Some(format!(
            "{} is inside the results folder {} (a {}), which goes whole or not at all: \
             give the folder that holds it",
            dir.display(),
            above.display(),
            unit.kind
        ));
    }
    identify(dir).map(|unit| {
        format!(
            "{} is itself a results folder (a {}); clean removes the results folders in the \
             folder it is given: give the folder that holds it",
            dir.display(),
            unit.kind
        )
    })
}

/// The results folders in `dir` and in its folders, two levels deep and no deeper.
fn search(dir: &Path, found: &mut Found) {
    for (path, name) in folders_in(dir, found) {
        if let Some(unit) = unit_at(&path) {
            found.units.push(unit);
        } else if stamp_pid(&name).is_some() {
            found.left.push((path, MARKERLESS));
        } else if looks_like_a_study(&path) {
            found.left.push((path, STUDY_LIKE));
        } else {
            // A scenario's folder: the results folders in it, and nothing below them.
            for (inner, inner_name) in folders_in(&path, found) {
                if let Some(unit) = unit_at(&inner) {
                    found.units.push(unit);
                } else if stamp_pid(&inner_name).is_some() {
                    found.left.push((inner, MARKERLESS));
                }
            }
        }
    }
}

/// An older bench's study killed before its end left no marker; its runs must not be
/// taken one by one for a scenario's. The folders only a study holds give it away.
fn looks_like_a_study(dir: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|entry| {
        let name = entry.file_name().to_string_lossy().into_owned();
        entry.file_type().is_ok_and(|t| t.is_dir())
            && ([PLOTS_FOLDER, "fonts", MEASURES_FOLDER].contains(&name.as_str())
                || name.starts_with("section-")
                // A sweep's variant: `v_x_kph=30`.
                || name.contains('='))
    })
}

const STUDY_LIKE: &str = "holds a study's folders (plots, sections, variants) but no marker: \
                          a study an older bench did not finish; not removed, nor its runs";

const MARKERLESS: &str = "named like a results folder but holds no marker of the bench: \
                          figures of `plot`, or a study an older bench did not finish; not removed";

/// The folders in `dir`, sorted, without symbolic links (named in `found.left`), build
/// trees (`target`) and hidden folders (`.git`).
fn folders_in(dir: &Path, found: &mut Found) -> Vec<(PathBuf, String)> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => {
            found
                .problems
                .push(format!("cannot read {}: {e}", dir.display()));
            return Vec::new();
        }
    };
    let mut folders = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        // `file_type` of a directory entry does not follow a symbolic link.
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        if kind.is_symlink() {
            if entry.path().is_dir() {
                found
                    .left
                    .push((entry.path(), "a symbolic link: not followed, not removed"));
            }
            continue;
        }
        if !kind.is_dir() || name == "target" || name.starts_with('.') {
            continue;
        }
        folders.push((entry.path(), name));
    }
    folders.sort();
    folders
}

/// What kind of results folder a folder is, from its markers.
struct Identified {
    kind: String,
    scenario: Option<String>,
    /// Its writer, as its marker names it; `None` if the marker names none (an older
    /// bench's reservation, or one written without `/proc`).
    owner: Option<Owner>,
    /// A finished summary, or the file a study writes at its end, says it is done; else
    /// it is going while its writer lives.
    finished: bool,
}

fn identify(dir: &Path) -> Option<Identified> {
    if marker_text(dir, STUDY_FILE).is_some() {
        let study = engine::run_dir::read_study(dir);
        let done = [SWEEP_FILE, PHASE_PLANE_FILE, RESULTS_FILE, REPORT_HTML_FILE]
            .iter()
            .any(|m| dir.join(m).is_file());
        return Some(match study {
            Some(s) => Identified {
                kind: s.study,
                scenario: Some(s.scenario),
                // A writer it names tells; without one, only the study's end files do.
                finished: s.owner.is_none() && done,
                owner: s.owner,
            },
            // Our marker's name, but not what we write: taken for a study whose writer is
            // unknown (kept while it may be going).
            None => Identified {
                kind: "study".into(),
                scenario: None,
                owner: None,
                finished: done,
            },
        });
    }
    if let Some(text) = marker_text(dir, SUMMARY_FILE) {
        if let Some(reservation) = Reservation::parse(&text) {
            return Some(Identified {
                kind: "run".into(),
                scenario: reservation.scenario,
                owner: reservation.owner,
                finished: false,
            });
        }
        let summary = Summary::parse(&text, &dir.join(SUMMARY_FILE)).ok()?;
        return Some(Identified {
            kind: "run".into(),
            scenario: Some(summary.scenario).filter(|s| !s.is_empty()),
            owner: None,
            finished: true,
        });
    }
    // An older bench's finished studies: the files they write at their end.
    let json = |name: &str| -> Option<serde_json::Value> {
        serde_json::from_str(&marker_text(dir, name)?).ok()
    };
    let finished = |kind: &str| {
        Some(Identified {
            kind: kind.into(),
            scenario: None,
            owner: None,
            finished: true,
        })
    };
    if marker_text(dir, REPORT_MD_FILE).is_some_and(|md| md.contains("orchestrator report"))
        && dir.join(REPORT_HTML_FILE).is_file()
    {
        return finished("report");
    }
    if json(SWEEP_FILE).is_some_and(|v| v.is_array()) {
        return finished("sweep");
    }
    if json(RESULTS_FILE).is_some_and(|v| v.get("cases").is_some_and(|c| c.is_array())) {
        return finished("test");
    }
    if json(PHASE_PLANE_FILE).is_some_and(|v| v.get("equilibria").is_some()) {
        return finished("phase-plane");
    }
    None
}

/// The text of marker `name` in `dir`: a regular file (not a link), of a marker's size.
fn marker_text(dir: &Path, name: &str) -> Option<String> {
    let path = dir.join(name);
    let meta = std::fs::symlink_metadata(&path).ok()?;
    if !meta.is_file() || meta.len() > MARKER_BYTES {
        return None;
    }
    std::fs::read_to_string(path).ok()
}

/// The results folder at `path`, with its size and whether it may go.
fn unit_at(path: &Path) -> Option<Unit> {
    let identified = identify(path)?;
    let time = MARKERS
        .iter()
        .filter_map(|m| std::fs::symlink_metadata(path.join(m)).ok())
        .filter(|m| m.is_file())
        .filter_map(|m| m.modified().ok())
        .max()
        .unwrap_or(SystemTime::UNIX_EPOCH);
    let mut walk = Walk::default();
    walk.visit(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut state = if identified.finished {
        State::Done
    } else {
        match &identified.owner {
            Some(owner) => owner_state(owner),
            None => ownerless_state(&name, walk.changed),
        }
    };
    // A run inside that is going keeps it all, whatever its own marker says (a child
    // orchestrator outliving its study by a moment); so does a part that cannot be read,
    // where one might be.
    if state == State::Done {
        if let Some(pid) = walk.live_inside {
            state = State::Kept(format!("a run in it, pid {pid}, is still going"));
        } else if let Some(e) = walk.unreadable {
            state = State::Kept(format!("part of it cannot be read, {e}"));
        }
    }
    Some(Unit {
        path: path.to_path_buf(),
        kind: identified.kind,
        scenario: identified.scenario,
        time,
        bytes: walk.bytes,
        state,
    })
}

fn owner_state(owner: &Owner) -> State {
    match owner.liveness() {
        Liveness::Alive => State::Kept(format!(
            "still going: its orchestrator, pid {}, is running",
            owner.pid
        )),
        Liveness::Dead => State::Done,
        Liveness::Unknown => State::Kept(format!(
            "its orchestrator, pid {}, may be running: /proc cannot be read to tell",
            owner.pid
        )),
    }
}

/// An older bench's reservation, naming no process.
fn ownerless_state(name: &str, changed: Option<SystemTime>) -> State {
    if let Some(pid) = stamp_pid(name) {
        if pid_liveness(pid) == PidState::Gone {
            return State::Done;
        }
    }
    let age = changed
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .unwrap_or_default();
    if age > STALE_AFTER {
        return State::Done;
    }
    State::Kept(format!(
        "may still be going: its reservation (of an older bench) names no process, and it \
         changed {} ago, less than {} h",
        duration(age),
        STALE_AFTER.as_secs() / 3600
    ))
}

/// What is under a results folder, not following symbolic links.
#[derive(Default)]
struct Walk {
    bytes: u64,
    /// When anything under it last changed.
    changed: Option<SystemTime>,
    /// The pid of a run under it whose reservation names a live orchestrator.
    live_inside: Option<u32>,
    /// The first folder under it that could not be read, and why.
    unreadable: Option<String>,
}

impl Walk {
    fn visit(&mut self, dir: &Path) {
        let entries = match std::fs::read_dir(dir) {
            Ok(entries) => entries,
            Err(e) => {
                self.unreadable
                    .get_or_insert_with(|| format!("{}: {e}", dir.display()));
                return;
            }
        };
        for entry in entries.flatten() {
            // `DirEntry::metadata` does not follow a symbolic link.
            let Ok(meta) = entry.metadata() else {
                continue;
            };
            if let Ok(modified) = meta.modified() {
                self.changed = self.changed.max(Some(modified));
            }
            if meta.is_dir() {
                self.visit(&entry.path());
                continue;
            }
            self.bytes += meta.len();
            if meta.is_file() && entry.file_name() == SUMMARY_FILE && self.live_inside.is_none() {
                let owner = marker_text(dir, SUMMARY_FILE)
                    .and_then(|t| Reservation::parse(&t))
                    .and_then(|r| r.owner);
                if let Some(owner) = owner.filter(|o| o.liveness() != Liveness::Dead) {
                    self.live_inside = Some(owner.pid);
                }
            }
        }
    }
}

/// Which results folders go: in each group (the folder they are in, their kind and
/// scenario), all but the `keep` newest of those not going. Gives (removed, kept), each
/// sorted by path.
fn choose(units: Vec<Unit>, keep: usize) -> (Vec<Unit>, Vec<Unit>) {
    let mut groups: BTreeMap<(PathBuf, String, Option<String>), Vec<Unit>> = BTreeMap::new();
    for unit in units {
        let parent = unit
            .path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        groups
            .entry((parent, unit.kind.clone(), unit.scenario.clone()))
            .or_default()
            .push(unit);
    }
    let (mut chosen, mut kept) = (Vec::new(), Vec::new());
    for (_, mut group) in groups {
        // Newest first; the name (a UTC date-time) breaks ties.
        group.sort_by(|a, b| b.time.cmp(&a.time).then_with(|| b.path.cmp(&a.path)));
        let mut finished = 0;
        for unit in group {
            if unit.state != State::Done {
                kept.push(unit);
            } else if finished < keep {
                finished += 1;
                kept.push(unit);
            } else {
                chosen.push(unit);
            }
        }
    }
    chosen.sort_by(|a, b| a.path.cmp(&b.path));
    kept.sort_by(|a, b| a.path.cmp(&b.path));
    (chosen, kept)
}

/// The pid in a results folder's name as the bench gives it, `[sweep-]YYYYmmdd-HHMMSS-PID`.
fn stamp_pid(name: &str) -> Option<u32> {
    let stamp = name.strip_prefix("sweep-").unwrap_or(name);
    let mut parts = stamp.split('-');
    let (date, time, pid) = (parts.next()?, parts.next()?, parts.next()?);
    let digits = |s: &str, n: usize| s.len() == n && s.bytes().all(|b| b.is_ascii_digit());
    if parts.next().is_some() || !digits(date, 8) || !digits(time, 6) {
        return None;
    }
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// A duration for a person: `40 s`, `12 min`, `5 h`.
fn duration(d: Duration) -> String {
    let s = d.as_secs();
    if s < 120 {
        format!("{s} s")
    } else if s < 7200 {
        format!("{} min", s / 60)
    } else {
        format!("{} h", s / 3600)
    }
}

/// Bytes for a person: `312 B`, `4.2 kB`, `91.3 MB`.
fn size(bytes: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < units.len() {
        value /= 1000.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", units[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(size(312), "312 B");
        assert_eq!(size(4_200), "4.2 kB");
        assert_eq!(size(91_300_000), "91.3 MB");
    }

    #[test]
    fn folder_names_of_the_bench() {
        assert_eq!(stamp_pid("20261212-063800-9966"), Some(9966));
        assert_eq!(stamp_pid("sweep-20261212-063800-9966"), Some(9966));
        for other in [
            "hw4_s1",
            "section-1",
            "20261212-063800",
            "2026121-063800-1",
            "20261212-063800-x",
            "20261212-063800-1-2",
            "run-20261212-063800-1",
        ] {
            assert_eq!(stamp_pid(other), None, "{other}");
        }
    }

    fn unit(path: &str, kind: &str, age_s: u64, state: State) -> Unit {
        Unit {
            path: PathBuf::from(path),
            kind: kind.into(),
            scenario: Some("s".into()),
            time: SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000 - age_s),
            bytes: 1,
            state,
        }
    }

    /// The newest N finished folders of each scenario folder and kind stay; one still
    /// going stays and does not count among them.
    #[test]
    fn the_newest_of_each_group_are_kept() {
        let going = State::Kept("going".into());
        let units = vec![
            unit("runs/a/3", "run", 10, going),
            unit("runs/a/2", "run", 20, State::Done),
            unit("runs/a/1", "run", 30, State::Done),
            unit("runs/a/sweep-1", "sweep", 40, State::Done),
            unit("runs/b/1", "run", 50, State::Done),
        ];
        let (chosen, kept) = choose(units, 1);
        let paths = |v: &[Unit]| {
            v.iter()
                .map(|u| u.path.display().to_string())
                .collect::<Vec<_>>()
        };
        assert_eq!(paths(&chosen), ["runs/a/1"]);
        assert_eq!(
            paths(&kept),
            ["runs/a/2", "runs/a/3", "runs/a/sweep-1", "runs/b/1"]
        );
    }

    #[test]
    fn an_ownerless_reservation_goes_when_its_pid_is_gone_or_it_is_stale() {
        let now = Some(SystemTime::now());
        let old = Some(SystemTime::now() - STALE_AFTER - Duration::from_secs(60));
        // Above the kernel's largest pid: gone.
        assert_eq!(ownerless_state("20261212-063800-4194305", now), State::Done);
        let me = format!("20261212-063800-{}", std::process::id());
        assert!(matches!(ownerless_state(&me, now), State::Kept(_)));
        assert_eq!(ownerless_state(&me, old), State::Done);
        assert!(matches!(ownerless_state("my-run", now), State::Kept(_)));
        assert_eq!(ownerless_state("my-run", old), State::Done);
    }
}
