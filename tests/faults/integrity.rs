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
    assert!(run.logged_more_than(300, Duration::from_secs(30)));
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
    assert!(run.logged_more_than(100, Duration::from_secs(20)));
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
    assert!(run.logged_more_than(100, Duration::from_secs(20)));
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
