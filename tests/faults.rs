//! Failure safety with real processes: a component killed or hung mid-run, the
//! orchestrator killed, and what the next run finds.

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use common::*;

/// A long HW1 run (two minutes of simulated time) with a short step timeout.
fn long_run(dir: &std::path::Path) -> std::path::PathBuf {
    variant(
        dir,
        "hw1_step_50kph",
        "[run]\nstop_time = 120.0\nstep_timeout = 0.5\n",
    )
}

fn start(config: &std::path::Path, out: &std::path::Path) -> Child {
    orchestrator()
        .arg(config)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("orchestrator starts")
}

/// Waits until the run is stepping (its log has grown), returns the component's pid.
fn running_component(orchestrator: &Child, out: &std::path::Path, instance: &str) -> u32 {
    let pid = orchestrator.id();
    let mut component = None;
    let stepping = wait_until(Duration::from_secs(20), || {
        component = component_pid(pid, instance);
        let log_size = std::fs::metadata(out.join("log.csv")).map_or(0, |m| m.len());
        component.is_some() && log_size > 200_000
    });
    assert!(stepping, "the run did not start stepping");
    component.expect("component process")
}

struct Ended {
    code: Option<i32>,
    stderr: String,
    after: Duration,
}

fn wait_for_end(child: Child, since: Instant) -> Ended {
    let output = child.wait_with_output().expect("orchestrator ends");
    Ended {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        after: since.elapsed(),
    }
}

fn assert_clean_failure(ended: &Ended, out: &std::path::Path, orchestrator_pid: u32, named: &str) {
    assert_eq!(
        ended.code,
        Some(1),
        "a failed run exits with 1: {}",
        ended.stderr
    );
    assert!(
        ended.stderr.contains(&format!("component '{named}'")),
        "the error names {named}: {}",
        ended.stderr
    );
    // Every row of the log is complete (Log::read checks) and the summary agrees.
    let log = Log::read(&out.join("log.csv"));
    assert!(
        log.rows.len() > 1000,
        "the log holds the steps before the failure"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["rows_logged"].as_u64(), Some(log.rows.len() as u64));
    assert!(summary["error"].as_str().unwrap().contains(named));
    // Time in the log goes on in steps of h to the last complete step.
    let time = log.column("time");
    assert!(time.windows(2).all(|w| ((w[1] - w[0]) - 1e-3).abs() < 1e-9));
    assert!(
        children(orchestrator_pid)
            .iter()
            .all(|(pid, _)| !alive(*pid)),
        "no component outlives the run"
    );
    assert!(
        shared_memory_of(orchestrator_pid).is_empty(),
        "no shared memory left: {:?}",
        shared_memory_of(orchestrator_pid)
    );
}

/// Kills one component of a running HW1 scenario with SIGKILL and checks the outcome.
fn kill_and_check(instance: &str) {
    let dir = scratch(&format!("kill-{instance}"));
    let out = dir.join("run");
    let child = start(&long_run(&dir), &out);
    let victim = running_component(&child, &out, instance);
    let killed = Instant::now();
    send_signal(victim, "KILL");
    let pid = child.id();
    let ended = wait_for_end(child, killed);
    assert!(
        ended.after < Duration::from_secs(3),
        "took {:?}",
        ended.after
    );
    assert!(ended.stderr.contains("SIGKILL"), "{}", ended.stderr);
    assert_clean_failure(&ended, &out, pid, instance);
    run(&config("hw1_step_30kph"), &[]).assert_ok();
}

#[test]
fn killing_the_plant_stops_the_run_naming_it() {
    kill_and_check("plant");
}

#[test]
fn killing_the_driver_stops_the_run_naming_it() {
    kill_and_check("driver");
}

#[test]
fn a_hung_component_is_caught_by_the_step_timeout() {
    let dir = scratch("hang-plant");
    let out = dir.join("run");
    let child = start(&long_run(&dir), &out);
    let plant = running_component(&child, &out, "plant");
    let stopped = Instant::now();
    send_signal(plant, "STOP");
    let pid = child.id();
    let ended = wait_for_end(child, stopped);
    // The step timeout is 0.5 s; a hung process is then killed.
    assert!(
        ended.after >= Duration::from_millis(450),
        "took {:?}",
        ended.after
    );
    assert!(
        ended.after < Duration::from_secs(4),
        "took {:?}",
        ended.after
    );
    assert!(
        ended.stderr.contains("timed out") && ended.stderr.contains("stopped"),
        "{}",
        ended.stderr
    );
    assert_clean_failure(&ended, &out, pid, "plant");
}

#[test]
fn components_die_with_a_killed_orchestrator_and_the_next_run_sweeps_up() {
    let dir = scratch("kill-orchestrator");
    let out = dir.join("run");
    let mut child = start(&long_run(&dir), &out);
    running_component(&child, &out, "plant");
    let pid = child.id();
    let components: Vec<u32> = children(pid).iter().map(|(p, _)| *p).collect();
    assert_eq!(components.len(), 2, "plant and driver run as processes");
    send_signal(pid, "KILL");
    let _ = child.wait();
    let gone = wait_until(Duration::from_secs(3), || {
        components.iter().all(|p| !alive(*p))
    });
    assert!(gone, "components outlived the orchestrator");
    // The log the killed run wrote holds complete rows only.
    let log = Log::read(&out.join("log.csv"));
    assert!(!log.rows.is_empty());
    // The killed run could not clean up; the next run removes what it left.
    run(&config("hw1_step_30kph"), &[]).assert_ok();
    assert!(
        shared_memory_of(pid).is_empty(),
        "stale shared memory: {:?}",
        shared_memory_of(pid)
    );
}

#[test]
fn sigterm_stops_the_run_cleanly() {
    let dir = scratch("sigterm");
    let out = dir.join("run");
    let child = start(&long_run(&dir), &out);
    running_component(&child, &out, "plant");
    let pid = child.id();
    let sent = Instant::now();
    send_signal(pid, "TERM");
    let ended = wait_for_end(child, sent);
    assert_eq!(ended.code, Some(128 + 15), "{}", ended.stderr);
    assert!(ended.after < Duration::from_secs(3));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let log = Log::read(&out.join("log.csv"));
    assert_eq!(summary["rows_logged"].as_u64(), Some(log.rows.len() as u64));
    assert!(children(pid).iter().all(|(p, _)| !alive(*p)));
    assert!(shared_memory_of(pid).is_empty());
}
