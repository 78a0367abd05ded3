//! Other local processes of the same user: one that overwrites samples in shared memory,
//! one that tries to join a run's services, one that reads a run's files.

use std::os::unix::fs::{FileExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::common::*;
use crate::support::*;

/// 6 deg in rad, the HW4 driver's road-wheel angle, as it lies in a sample.
const SIX_DEG: f64 = 0.10471975511965978;

/// The files of a run's data segments (where the published samples live).
fn data_segments(prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with(prefix) && name.ends_with(".data")
        })
        .collect()
}

/// Overwrites every 6 deg found in the files with 12 deg; how many it changed.
fn overwrite_six_degrees(files: &[PathBuf]) -> usize {
    let wanted = SIX_DEG.to_ne_bytes();
    let forged = (2.0 * SIX_DEG).to_ne_bytes();
    let mut changed = 0;
    for path in files {
        let Ok(bytes) = std::fs::read(path) else {
            continue;
        };
        let Ok(file) = std::fs::OpenOptions::new().write(true).open(path) else {
            continue;
        };
        for offset in (0..bytes.len().saturating_sub(7)).step_by(8) {
            if bytes[offset..offset + 8] == wanted
                && file.write_all_at(&forged, offset as u64).is_ok()
            {
                changed += 1;
            }
        }
    }
    changed
}

/// End-to-end protection: a sample altered in shared memory stops the run naming the
/// producer and the signal, and nothing altered reaches the plant or the log.
#[test]
fn a_sample_altered_in_shared_memory_stops_the_run() {
    let dir = scratch("tamper");
    let config = variant(&dir, "hw4_s1", "[run]\nstop_time = 60.0\n");
    let reference = run(&config, &["--in-process"]);
    reference.assert_ok();
    // Paced at real time, so that the run is still going while the forger works.
    let mut run = start(&config, &dir.join("run"), &["--realtime=1"]);
    assert!(run.logged_more_than(300, RUN_BOUND));
    let pid = run.pid();
    let segments = data_segments(&run_prefix(&run.out));
    assert!(
        !segments.is_empty(),
        "no data segment of the run in /dev/shm"
    );
    let started = Instant::now();
    let mut forged = 0;
    while run.child.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(20) {
        forged += overwrite_six_degrees(&segments);
    }
    assert!(forged > 0, "the forger found no sample to alter");
    let ended = run.wait(started);
    assert_eq!(ended.code, Some(1), "{}", ended.stderr);
    assert!(
        ended.stderr.contains("integrity check failed") && ended.stderr.contains("'driver'"),
        "{}",
        ended.stderr
    );
    assert!(
        ended.stderr.contains("delta_f") || ended.stderr.contains("delta_sw"),
        "the signal is named: {}",
        ended.stderr
    );
    // Every row logged is the untouched run's row: nothing forged got through.
    let logged = std::fs::read(ended.out.join("log.csv")).unwrap();
    let expected = reference.log_bytes();
    assert!(
        logged.len() > 300 && expected.starts_with(&logged),
        "the log diverged"
    );
    assert_clean_failure(&ended, pid, "driver", 1e-3);
}

#[test]
fn a_foreign_process_cannot_join_or_disturb_a_run() {
    use iceoryx2::prelude::*;
    let dir = scratch("foreign");
    let config = variant(&dir, "hw1_step_70kph", "[run]\nstop_time = 30.0\n");
    let reference = run(&config, &["--in-process"]);
    reference.assert_ok();
    let mut run = start(&config, &dir.join("run"), &["--realtime=10"]);
    assert!(run.logged_more_than(100, RUN_BOUND));
    let run_prefix =
        transport::RunPrefix::join(&run_prefix(&run.out), &run_root(&run.out)).unwrap();
    let node = NodeBuilder::new()
        .config(&run_prefix.config().unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<transport::semaphore_ipc::Service>()
        .unwrap();
    let name: ServiceName = "plant/out".try_into().unwrap();
    // The wrong sample type is refused.
    assert!(node
        .service_builder(&name)
        .publish_subscribe::<u64>()
        .open()
        .is_err());
    let clock: ServiceName = "master/clock".try_into().unwrap();
    assert!(node
        .service_builder(&clock)
        .publish_subscribe::<[u8; 64]>()
        .open()
        .is_err());
    // The right type, but the run's ports are all taken: no publisher, no subscriber.
    if let Ok(service) = node
        .service_builder(&name)
        .publish_subscribe::<[f64]>()
        .user_header::<transport::samples::OutputHeader>()
        .open()
    {
        assert!(
            service.publisher_builder().create().is_err(),
            "a second publisher is refused"
        );
        assert!(
            service.subscriber_builder().create().is_err(),
            "a second subscriber is refused"
        );
    }
    drop(node);
    let ended = run.wait(Instant::now());
    assert_eq!(ended.code, Some(0), "{}", ended.stderr);
    assert!(
        std::fs::read(ended.out.join("log.csv")).unwrap() == reference.log_bytes(),
        "the run was disturbed"
    );
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o777
}

/// A run's folder, its files and its shared memory are the user's alone.
#[test]
fn run_files_are_private() {
    let dir = scratch("private");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 30.0\n");
    let mut run = start(&config, &dir.join("run"), &["--realtime=10"]);
    assert!(run.logged_more_than(100, RUN_BOUND));
    let prefix = run_prefix(&run.out);
    let root = run_root(&run.out);
    let mut shared = Vec::new();
    collect_prefixed(Path::new(transport::SHM_DIR), &prefix, &mut shared);
    assert!(!shared.is_empty());
    // The run's root folder is the user's alone: what iceoryx2 makes in it cannot be
    // reached by anyone else, whatever its own mode.
    assert_eq!(mode(&root) & 0o077, 0, "root {:o}", mode(&root));
    assert!(
        !walk(&root).is_empty(),
        "iceoryx2 keeps the run's files in its root"
    );
    for path in &shared {
        assert_eq!(
            mode(path) & 0o077,
            0,
            "{} is {:o}",
            path.display(),
            mode(path)
        );
    }
    send_signal(run.pid(), "INT");
    let ended = run.wait(Instant::now());
    assert_eq!(ended.code, Some(130));
    let out = &ended.out;
    assert_eq!(mode(out) & 0o077, 0, "run folder {:o}", mode(out));
    for entry in walk(out) {
        assert_eq!(
            mode(&entry) & 0o077,
            0,
            "{} is {:o}",
            entry.display(),
            mode(&entry)
        );
    }
}

/// The files directly in `dir` whose names start with `prefix`.
fn collect_prefixed(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(entry.path());
        }
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if entry.file_type().unwrap().is_dir() {
            found.extend(walk(&path));
        }
        found.push(path);
    }
    found
}

/// Shared memory of a run altered by a process of the same user — random bytes, zeros,
/// truncated segments — makes the orchestrator crash inside iceoryx2 (SIGSEGV, SIGABRT,
/// SIGBUS). The run still ends as a named failure, its summary saying so, and the next
/// run sweeps what it left. (The same user can do anything to its own runs: the point is
/// a failure that says what happened, not a defence.)
#[test]
fn altered_shared_memory_ends_the_run_as_a_named_failure_and_the_next_run_sweeps_it() {
    let _machine = crate::support::timed();
    let dir = scratch("altered-shm");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 60.0\n");
    let mut rng = Rng::new(0xa17e_4ed5);
    for how in ["random", "zero", "truncate"] {
        let mut run = start(&config, &dir.join(how), &["--realtime=10"]);
        assert!(
            run.logged_more_than(100, RUN_BOUND),
            "{how}: the run did not log 100 rows within {RUN_BOUND:?}"
        );
        let pid = run.pid();
        let prefix = run_prefix(&run.out);
        let mut segments = Vec::new();
        collect_prefixed(Path::new(transport::SHM_DIR), &prefix, &mut segments);
        assert!(!segments.is_empty(), "{how}: no segments of {prefix}");
        for path in &segments {
            let Ok(file) = std::fs::OpenOptions::new().write(true).open(path) else {
                continue;
            };
            let len = file.metadata().map_or(0, |m| m.len()) as usize;
            let bytes: Vec<u8> = match how {
                "random" => (0..len).map(|_| rng.next() as u8).collect(),
                _ => vec![0; len],
            };
            if how == "truncate" {
                let _ = file.set_len(0);
            } else {
                let _ = std::os::unix::fs::FileExt::write_all_at(&file, &bytes, 0);
            }
        }
        let ended = run.wait(Instant::now());
        assert_eq!(ended.code, Some(1), "{how}: {}", ended.stderr);
        let summary = ended.summary();
        assert_eq!(summary["status"], "failed", "{how}: {summary}");
        let error = summary["error"].as_str().unwrap_or_default();
        assert!(
            error.contains("shared memory of the run was altered or removed")
                || error.contains("lost its connection")
                || error.contains("integrity check failed"),
            "{how}: {error}"
        );
        // The next run sweeps what the crashed one left.
        run_quietly(&config_of_short_run(&dir));
        assert!(
            shared_memory_of(pid).is_empty(),
            "{how}: left behind: {:?}",
            shared_memory_of(pid)
        );
    }
}

/// A config of a short run, to make the next run sweep.
fn config_of_short_run(dir: &Path) -> PathBuf {
    variant(dir, "hw1_step_30kph", "[run]\nstop_time = 0.1\n")
}

/// Runs `config` to its end (at most [`RUN_BOUND`]) and checks it completed.
fn run_quietly(config: &Path) {
    let out = config.with_extension("run");
    let ended = start(config, &out, &["-q", "--force"]).wait(Instant::now());
    assert_eq!(ended.code, Some(0), "{}", ended.stderr);
}

/// Another local user watching `/dev/shm` (inotify) opens every file of the bench's the
/// moment it appears, read-write where it can: it gets none, so it can neither keep a
/// handle to a run's memory nor make a run fail; every run completes. (Needs root, to
/// run the watcher as another user, and a C compiler.)
#[test]
fn another_user_gets_no_handle_on_a_run_from_its_first_moment() {
    let root = nix::unistd::geteuid().is_root();
    let have = |program: &str| {
        std::process::Command::new(program)
            .arg("--version")
            .bounded_output()
            .is_ok_and(|o| o.status.success())
    };
    if !root || !have("setpriv") || !have("cc") {
        eprintln!("SKIPPED: needs root, setpriv and cc to watch as another user");
        return;
    }
    let dir = scratch("other-user");
    let source = dir.join("watcher.c");
    std::fs::write(&source, WATCHER).unwrap();
    let watcher = dir.join("watcher");
    let built = std::process::Command::new("cc")
        .args(["-O1", "-o"])
        .arg(&watcher)
        .arg(&source)
        .bounded_output()
        .unwrap();
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    // Where the user nobody may run the watcher and write its report.
    for path in [dir.as_path(), watcher.as_path()] {
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o777)).unwrap();
    }
    let report = dir.join("report.txt");
    let mut watching = KillOnDrop(
        std::process::Command::new("setpriv")
            .args(["--reuid", "65534", "--regid", "65534", "--clear-groups"])
            .arg(&watcher)
            .arg(&report)
            .spawn()
            .unwrap(),
    );
    assert!(
        wait_until(RUN_BOUND, || std::fs::read_to_string(&report)
            .is_ok_and(|t| t.starts_with("watching"))),
        "the watcher did not start watching /dev/shm within {RUN_BOUND:?}"
    );
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 0.5\n");
    for (i, events) in ["semaphore", "datagram", "semaphore", "datagram"]
        .iter()
        .enumerate()
    {
        let out = dir.join(format!("run{i}"));
        let set = format!("run.events=\"{events}\"");
        let ended = start(&config, &out, &["--set", &set]).wait(Instant::now());
        assert_eq!(ended.code, Some(0), "{events}: {}", ended.stderr);
    }
    let _ = watching.0.kill();
    let _ = watching.0.wait();
    let text = std::fs::read_to_string(&report).unwrap();
    let seen = text.lines().filter(|l| l.starts_with("saw ")).count();
    let held: Vec<&str> = text.lines().filter(|l| l.starts_with("held ")).collect();
    assert!(seen > 0, "the watcher saw none of the runs' files: {text}");
    assert!(held.is_empty(), "another user got a handle: {held:?}");
}

/// Kills its child when dropped.
struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Watches `/dev/shm` and opens each new `simbench_*` file read-write the moment it is
/// created or its mode changes, and each `simbench-*` root folder; writes what it saw and
/// what it got to the report file.
const WATCHER: &str = r#"
#include <sys/inotify.h>
#include <stdio.h>
#include <string.h>
#include <fcntl.h>
#include <unistd.h>
int main(int argc, char **argv) {
    FILE *report = fopen(argv[1], "w");
    int fd = inotify_init1(0);
    if (inotify_add_watch(fd, "/dev/shm", IN_CREATE | IN_ATTRIB | IN_MOVED_TO) < 0) return 1;
    fprintf(report, "watching\n"); fflush(report);
    char buf[65536];
    for (;;) {
        ssize_t n = read(fd, buf, sizeof buf);
        if (n <= 0) return 0;
        for (char *p = buf; p < buf + n; ) {
            struct inotify_event *e = (struct inotify_event *)p;
            p += sizeof(struct inotify_event) + e->len;
            if (!e->len || strncmp(e->name, "simbench", 8) != 0) continue;
            char path[600]; snprintf(path, sizeof path, "/dev/shm/%s", e->name);
            fprintf(report, "saw %s\n", e->name);
            int f = open(path, (e->mask & IN_ISDIR) ? O_RDONLY | O_DIRECTORY : O_RDWR);
            if (f >= 0) fprintf(report, "held %s\n", e->name);
            fflush(report);
        }
    }
}
"#;
