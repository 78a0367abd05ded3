//! Long runs in bounded memory: nothing is kept per step (latencies go to a streaming
//! histogram, rows to the log file as they come).

use crate::common::*;

/// The orchestrator's peak resident memory [KiB] over a run of `stop_time` seconds: the
/// largest `VmHWM` its `/proc/<pid>/status` shows while it runs. (Not the `rusage` of a
/// reaped child, whose peak counts the memory of the forked test process before `exec` —
/// a test binary whose other tests hold large logs would inflate it.)
fn peak_rss_kib(dir: &std::path::Path, name: &str, stop_time: f64) -> i64 {
    // Without the scenario's settling verdict, which keeps its window's samples by design
    // (to the final value, bounded by the config check): what is measured is the bench.
    let config = variant(
        dir,
        "hw1_step_50kph",
        &format!(
            "[run]\nstop_time = {stop_time:?}\n[verdicts.yaw_rate_settles]\nenabled = false\n"
        ),
    );
    let out = dir.join(name);
    let mut child = orchestrator()
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.join(format!("{name}.stderr"))).unwrap())
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    // Bounded by a stall, not by a duration: a million steps beside other work may take
    // minutes, but a run whose log stops growing for RUN_BOUND is stuck.
    let log = out.join("log.csv");
    let mut logged = 0;
    let mut deadline = std::time::Instant::now() + crate::support::RUN_BOUND;
    let mut peak = 0;
    let mut samples = 0;
    let status = loop {
        if let Some(hwm) = std::fs::read_to_string(&status_file)
            .ok()
            .as_deref()
            .and_then(vm_hwm_kib)
        {
            peak = peak.max(hwm);
            samples += 1;
        }
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        let now_logged = std::fs::metadata(&log).map_or(0, |m| m.len());
        if now_logged > logged {
            logged = now_logged;
            deadline = std::time::Instant::now() + crate::support::RUN_BOUND;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{name}: its log did not grow for {:?} (at {logged} bytes)",
                crate::support::RUN_BOUND
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    assert!(
        status.success(),
        "{name}: {}",
        std::fs::read_to_string(dir.join(format!("{name}.stderr"))).unwrap_or_default()
    );
    assert!(samples > 0, "{name}: its memory was never read");
    peak
}

/// `VmHWM` of a `/proc/<pid>/status` text [KiB] (a zombie has none).
fn vm_hwm_kib(status: &str) -> Option<i64> {
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
}

/// The number of rows in a run's log.
fn logged_rows(dir: &std::path::Path, name: &str) -> usize {
    Log::read(&dir.join(name).join("log.csv")).rows.len()
}

/// Ten times the steps, the same memory: 1e5 and 1e6 steps of HW1 (a per-step record
/// of 80 bytes would add 70 MiB).
#[test]
fn memory_stays_flat_over_a_million_steps() {
    let dir = scratch("flat-memory");
    let short = peak_rss_kib(&dir, "short", 100.0);
    let long = peak_rss_kib(&dir, "long", 1000.0);
    assert_eq!(logged_rows(&dir, "short"), 100_001);
    assert_eq!(logged_rows(&dir, "long"), 1_000_001);
    eprintln!("peak RSS: 1e5 steps {short} KiB, 1e6 steps {long} KiB");
    assert!(
        long < short + 8 * 1024,
        "memory grows with the steps: {short} KiB, then {long} KiB"
    );
    // 1.1e6 rows of log: not kept once checked.
    let _ = std::fs::remove_dir_all(&dir);
}
