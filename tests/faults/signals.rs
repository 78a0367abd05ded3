//! The orchestrator asked to stop: Ctrl-C (SIGINT), SIGTERM, a closed terminal (SIGHUP),
//! also in the middle of a long pacing wait.

use std::time::{Duration, Instant};

use crate::common::*;
use crate::support::*;

/// Sends `signal` to a running HW1 run and checks a clean interrupted end with `code`.
fn interrupt(name: &str, signal: &str, code: i32, extra: &[&str]) {
    let _machine = crate::support::timed();
    let dir = scratch(name);
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 600.0\n");
    let mut run = start(&config, &dir.join("run"), extra);
    assert!(
        run.logged_more_than(500, RUN_BOUND),
        "the run did not log 500 rows within {RUN_BOUND:?}"
    );
    let pid = run.pid();
    let sent = Instant::now();
    send_signal(pid, signal);
    let ended = run.wait(sent);
    assert_eq!(ended.code, Some(code), "{}", ended.stderr);
    assert!(ended.after < PROMPT, "took {:?}", ended.after);
    let summary = ended.summary();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(
        summary["rows_logged"].as_u64(),
        Some(ended.log().rows.len() as u64)
    );
    assert_nothing_left(pid);
}

#[test]
fn ctrl_c_stops_the_run_cleanly() {
    interrupt("sigint", "INT", 130, &[]);
}

#[test]
fn sigterm_stops_the_run_cleanly() {
    interrupt("sigterm", "TERM", 143, &[]);
}

/// A closed terminal: the summary is written and nothing is left, as for SIGTERM.
#[test]
fn sighup_stops_the_run_cleanly() {
    interrupt("sighup", "HUP", 129, &[]);
}

/// At 1/10000 of real time a 1 ms step lasts 10 s: the signal must cut the wait short.
#[test]
fn ctrl_c_cuts_a_pacing_wait_short() {
    let _machine = crate::support::timed();
    let dir = scratch("sigint-paced");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 10.0\n");
    let run = start(&config, &dir.join("run"), &["--realtime=0.0001"]);
    let pid = run.pid();
    // Into a step's pacing wait: the master's thread asleep in clock_nanosleep (it naps
    // at most 10 ms at a time, so it may be caught between naps: then once more).
    assert!(
        wait_until(RUN_BOUND, || main_thread_syscall(pid)
            == Some(CLOCK_NANOSLEEP)),
        "the master did not get into a pacing wait within {RUN_BOUND:?}"
    );
    let sent = Instant::now();
    send_signal(pid, "INT");
    let ended = run.wait(sent);
    assert_eq!(ended.code, Some(130), "{}", ended.stderr);
    assert!(ended.after < PROMPT, "took {:?}", ended.after);
    assert_nothing_left(pid);
}

/// A signal at any moment of the start-up, 5 to 200 ms after the launch (reading the
/// config, the sweep, the services, spawning, the handshake, the first steps): the run
/// ends as interrupted with 128 + n, never as failed, its summary (once it has one) says
/// so, and nothing is left behind.
#[test]
fn a_signal_during_start_up_is_an_interruption() {
    let dir = scratch("sig-start-up");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 600.0\n");
    let mut rng = Rng::new(0x51_6e_a1);
    let signals = [("INT", 2), ("TERM", 15), ("HUP", 1)];
    for trial in 0..15 {
        let (name, number) = signals[trial % signals.len()];
        let run = start(&config, &dir.join(format!("trial-{trial}")), &[]);
        let pid = run.pid();
        let delay = Duration::from_millis(5 + rng.below(196));
        // The moment of the fault, not a wait for an event.
        std::thread::sleep(delay);
        send_signal(pid, name);
        let ended = run.wait(Instant::now());
        let what = format!("trial {trial}: SIG{name} {delay:?} after the launch");
        // Before its handler is installed, the signal's default ends the process: the
        // same interruption, told by the kernel instead.
        let interrupted = ended.code == Some(128 + number) || ended.signal == Some(number);
        assert!(
            interrupted,
            "{what}: exit {:?}, signal {:?}: {}",
            ended.code, ended.signal, ended.stderr
        );
        assert!(!ended.stderr.contains("failed"), "{what}: {}", ended.stderr);
        if let Ok(text) = std::fs::read_to_string(ended.out.join("summary.json")) {
            let summary: serde_json::Value =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{what}: {e}: {text}"));
            assert_eq!(summary["status"], "interrupted", "{what}: {summary}");
        }
        assert_nothing_left(pid);
    }
}

/// Ctrl-C while a large FMU is unpacked (1.5 GB of resources, seconds to write): the
/// unpacking stops, nothing was run, the exit is 130, and the half-unpacked folder (the
/// cache's fill) is gone.
#[test]
fn ctrl_c_during_an_fmu_s_unpacking_stops_it() {
    let _machine = crate::support::timed();
    let dir = scratch("sigint-unpack");
    let fmu = crate::common::misbehaving_fmu::build_with_resource(&dir, 1536 << 20);
    let config = write(
        &dir,
        "large.toml",
        &format!(
            "[run]\nstop_time = 1.0\n[components.model]\nkind = \"fmu\"\nfmu = {:?}\n",
            fmu.display().to_string()
        ),
    );
    // A cache of this test's own: the FMU is unpacked into it (a fill folder), never
    // found there from an earlier run.
    let cache = dir.join("cache");
    let mut command = crate::common::orchestrator();
    command
        .env("SIMBENCH_FMU_CACHE", &cache)
        .arg(&config)
        .arg("--out")
        .arg(dir.join("run"));
    let run = crate::support::spawn(command, &dir.join("run"));
    let pid = run.pid();
    // Into the unpacking: its folder holds part of the large file.
    let unpacked = cache.clone();
    let large_file_growing = || {
        walk_files(&unpacked)
            .iter()
            .any(|f| f.ends_with("large.bin") && std::fs::metadata(f).is_ok_and(|m| m.len() > 0))
    };
    assert!(
        wait_until(RUN_BOUND, || large_file_growing() || !alive(pid)),
        "the unpacking did not begin within {RUN_BOUND:?}"
    );
    let sent = Instant::now();
    send_signal(pid, "INT");
    let ended = run.wait(sent);
    assert_eq!(ended.code, Some(130), "{}", ended.stderr);
    assert!(
        ended.after < PROMPT,
        "took {:?} after the signal",
        ended.after
    );
    assert!(ended.stderr.contains("interrupted"), "{}", ended.stderr);
    assert!(!ended.out.join("summary.json").exists(), "nothing was run");
    assert!(
        !unpacked.exists() || walk_files(&unpacked).is_empty(),
        "the half-unpacked FMU is left: {:?}",
        walk_files(&unpacked)
    );
}

/// Every file below `dir` (none if it does not exist).
fn walk_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            found.extend(walk_files(&path));
        } else {
            found.push(path);
        }
    }
    found
}

/// Started with SIGHUP ignored (`nohup orchestrator …`), the run keeps it ignored: a
/// closed terminal does not stop it, a SIGTERM does.
#[test]
fn an_ignored_sighup_stays_ignored() {
    let dir = scratch("sighup-ignored");
    let config = variant(&dir, "hw1_step_50kph", "[run]\nstop_time = 600.0\n");
    let mut command = crate::common::orchestrator();
    command.arg(&config).arg("--out").arg(dir.join("run"));
    use std::os::unix::process::CommandExt;
    // SAFETY: only sigaction, async-signal-safe, between fork and exec (after the
    // defaults orchestrator() sets).
    unsafe {
        command.pre_exec(|| {
            use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};
            let ignore = SigAction::new(SigHandler::SigIgn, SaFlags::empty(), SigSet::empty());
            let _ = sigaction(Signal::SIGHUP, &ignore);
            Ok(())
        })
    };
    let mut run = crate::support::spawn(command, &dir.join("run"));
    let pid = run.pid();
    assert!(
        run.logged_more_than(100, crate::support::RUN_BOUND),
        "the run did not start logging"
    );
    send_signal(pid, "HUP");
    let rows = crate::support::log_rows(&run.out);
    assert!(
        run.logged_more_than(rows + 1000, crate::support::RUN_BOUND),
        "an ignored SIGHUP stopped the run (at {rows} rows)"
    );
    send_signal(pid, "TERM");
    let ended = run.wait(Instant::now());
    assert_eq!(ended.code, Some(143), "{}", ended.stderr);
}
