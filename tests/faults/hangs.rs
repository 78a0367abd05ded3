//! A component that stops answering (SIGSTOP: alive, but never replies).

use std::time::{Duration, Instant};

use crate::common::*;
use crate::support::*;

const STEP_TIMEOUT: Duration = Duration::from_millis(500);

fn long_hw1(dir: &std::path::Path) -> std::path::PathBuf {
    variant(
        dir,
        "hw1_step_50kph",
        "[run]\nstop_time = 120.0\nstep_timeout = 0.5\n",
    )
}

/// The step timeout catches it, and it is killed at once: no grace spent waiting for the
/// very process already known to be hung.
#[test]
fn a_hung_component_is_killed_when_its_step_times_out() {
    let _machine = crate::support::timed();
    let dir = scratch("hang-plant");
    let mut run = start(&long_hw1(&dir), &dir.join("run"), &[]);
    let plant = run.component("plant");
    let pid = run.pid();
    let stopped = Instant::now();
    send_signal(plant, "STOP");
    let ended = run.wait(stopped);
    // Not before its timeout; named within it + 1 s by the orchestrator's own clock (its
    // message says how long it waited), however loaded the machine.
    assert!(
        ended.after >= STEP_TIMEOUT - Duration::from_millis(50),
        "took {:?}",
        ended.after
    );
    let waited = waited_seconds(&ended.stderr);
    assert!(
        (STEP_TIMEOUT.as_secs_f64()..STEP_TIMEOUT.as_secs_f64() + 1.0).contains(&waited),
        "named after {waited} s: {}",
        ended.stderr
    );
    assert!(
        ended.stderr.contains("timed out") && ended.stderr.contains("stopped"),
        "{}",
        ended.stderr
    );
    assert_clean_failure(&ended, pid, "plant", 1e-3);
}

/// Ctrl-C is honoured while the master waits for a hung component: 130, not a timeout.
#[test]
fn ctrl_c_beats_a_hung_component() {
    let _machine = crate::support::timed();
    let dir = scratch("hang-ctrl-c");
    let config = variant(
        &dir,
        "hw1_step_50kph",
        "[run]\nstop_time = 120.0\nstep_timeout = 30.0\n",
    );
    let mut run = start(&config, &dir.join("run"), &[]);
    let plant = run.component("plant");
    let pid = run.pid();
    send_signal(plant, "STOP");
    std::thread::sleep(Duration::from_millis(200));
    let sent = Instant::now();
    send_signal(pid, "INT");
    let ended = run.wait(sent);
    assert_eq!(ended.code, Some(130), "{}", ended.stderr);
    assert!(ended.after < PROMPT, "took {:?}", ended.after);
    assert_eq!(ended.summary()["status"], "interrupted");
    assert_eq!(
        ended.summary()["rows_logged"].as_u64(),
        Some(ended.log().rows.len() as u64)
    );
    assert_nothing_left(pid);
}

/// A config that runs the misbehaving FMU (tests/common/misbehaving_fmu.rs) in `mode`
/// from step `at` on.
fn misbehaving(dir: &std::path::Path, mode: u32, at: u32, step_timeout: f64) -> std::path::PathBuf {
    let fmu = crate::common::misbehaving_fmu::build(dir);
    write(
        dir,
        &format!("mode{mode}.toml"),
        &format!(
            "[run]\nstop_time = 600.0\nstep_timeout = {step_timeout:?}\n[components.model]\nkind = \"fmu\"\nfmu = {:?}\nfail_at = {at}\nmode = {mode}\n",
            fmu.display().to_string()
        ),
    )
}

/// An FMU call that never returns (asleep or in a loop), in-process or in its process:
/// the run ends at the step timeout, naming the component, with every whole step in the
/// log and the summary written — in-process by the watchdog, although the master's
/// thread is still in the call.
#[test]
fn a_call_that_never_returns_is_named_at_its_timeout() {
    let _machine = crate::support::timed();
    let dir = scratch("hang-fmu");
    for (mode, hosting) in [(2, "--in-process"), (3, "--in-process"), (2, ""), (3, "")] {
        let config = misbehaving(&dir, mode, 500, 0.5);
        let out = dir.join(format!("run{mode}{hosting}"));
        let extra: &[&str] = if hosting.is_empty() { &[] } else { &[hosting] };
        let run = start(&config, &out, extra);
        let ended = run.wait(Instant::now());
        let mode = format!("mode {mode} {hosting}");
        assert_eq!(ended.code, Some(1), "{mode}: {}", ended.stderr);
        assert!(
            ended
                .stderr
                .contains("component 'model' timed out: no answer to its Step within")
                && ended.stderr.contains("step 500")
                && ended.stderr.contains("in-process") != hosting.is_empty(),
            "{mode}: {}",
            ended.stderr
        );
        // Named within the timeout + 1 s by the orchestrator's clock.
        let waited = waited_seconds(&ended.stderr);
        assert!(
            (0.5..1.5).contains(&waited),
            "{mode}: named after {waited} s"
        );
        // The FMU steps in the continuous stage: in its process, the row of t_500 (whose
        // every value is known) is logged before the master gives the stage up;
        // in-process the watchdog ends the run inside step 500, at the last row the
        // master's thread logged.
        let rows = if hosting.is_empty() { 501 } else { 500 };
        let log = ended.log();
        assert_eq!(log.rows.len(), rows, "{mode}: the steps before the hang");
        let summary = ended.summary();
        assert_eq!(summary["status"], "failed", "{mode}: {summary}");
        assert_eq!(summary["rows_logged"], rows, "{mode}");
        assert!(summary["error"].as_str().unwrap().contains("'model'"));
    }
}

/// The same FMU hosted in-process in a run of processes (a source beside it in a process
/// of its own): the watchdog of calls names it at its timeout, and the source's process
/// and the run's shared memory go with the run.
#[test]
fn a_hung_call_of_a_component_hosted_in_process_among_processes_is_named_at_its_timeout() {
    let _machine = crate::support::timed();
    let dir = scratch("hang-fmu-mixed");
    let fmu = misbehaving(&dir, 2, 500, 0.5);
    let config = write(
        &dir,
        "mixed.toml",
        &format!(
            "extends = {:?}\n[components.model]\nhosting = \"in-process\"\n[components.source]\nkind = \"steering_maneuver\"\nform = \"constant\"\n",
            fmu.display().to_string()
        ),
    );
    let out = dir.join("run");
    let run = start(&config, &out, &[]);
    let pid = run.pid();
    let ended = run.wait(Instant::now());
    assert_eq!(ended.code, Some(1), "{}", ended.stderr);
    assert!(
        ended
            .stderr
            .contains("component 'model' timed out: no answer to its Step within")
            && ended.stderr.contains("in-process"),
        "{}",
        ended.stderr
    );
    let waited = waited_seconds(&ended.stderr);
    assert!((0.5..1.5).contains(&waited), "named after {waited} s");
    let summary = ended.summary();
    assert_eq!(summary["status"], "failed", "{summary}");
    assert_eq!(summary["hosting"], "mixed", "{summary}");
    assert_eq!(ended.log().rows.len(), 500, "the steps before the hang");
    assert_nothing_left(pid);
}

/// SIGTERM while an in-process call hangs (asleep in the FMU's `doStep`, a step timeout
/// of 30 s): the run ends at once as interrupted, 143, with its log and summary.
#[test]
fn a_signal_ends_a_hung_in_process_call() {
    let _machine = crate::support::timed();
    let dir = scratch("hang-in-process-signal");
    let config = misbehaving(&dir, 2, 0, 30.0);
    let run = start(&config, &dir.join("run"), &["--in-process"]);
    let pid = run.pid();
    assert!(
        wait_until(RUN_BOUND, || main_thread_syscall(pid)
            == Some(CLOCK_NANOSLEEP)),
        "the master's thread did not get into the FMU's sleep within {RUN_BOUND:?}"
    );
    let sent = Instant::now();
    send_signal(pid, "TERM");
    let ended = run.wait(sent);
    assert_eq!(ended.code, Some(143), "{}", ended.stderr);
    assert!(
        ended.after < PROMPT,
        "took {:?} after the signal",
        ended.after
    );
    assert_eq!(ended.summary()["status"], "interrupted");
    assert_nothing_left(pid);
}

/// A stopped source (SIGSTOP): its readers time out with it, since they wait for what it
/// never sends. The error names the stopped one first, says it is stopped, and says of
/// the others that they wait for it.
#[test]
fn a_stopped_source_is_named_before_the_readers_it_holds_up() {
    let _machine = crate::support::timed();
    let dir = scratch("stopped-source");
    let config = variant(
        &dir,
        "hw4_s1",
        "[run]\nstop_time = 600.0\nstep_timeout = 0.5\n",
    );
    let mut run = start(&config, &dir.join("run"), &[]);
    let driver = run.component("driver");
    let pid = run.pid();
    send_signal(driver, "STOP");
    let ended = run.wait(Instant::now());
    assert_eq!(ended.code, Some(1), "{}", ended.stderr);
    let error = ended.summary()["error"].as_str().unwrap().to_string();
    let first = error
        .split("component '")
        .nth(1)
        .and_then(|rest| rest.split('\'').next());
    assert_eq!(first, Some("driver"), "{error}");
    assert!(error.contains("is stopped"), "{error}");
    assert!(error.contains("it waits for 'driver', late too"), "{error}");
    assert_nothing_left(pid);
}
