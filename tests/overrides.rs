//! Overrides and run control (issue 26): a scenario's timed `[[overrides]]` change the
//! log from their step on and not before; a re-run with `--overrides` of the recorded
//! `overrides.csv` gives the same log byte for byte, in both hostings; mistakes are
//! told and exit 2; and a test thread drives the control handle of an in-process run
//! (pause, single step, override, run to, stop).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use common::*;
use engine::control::{RunControl, RunState, RunStatus};
use engine::execution::{execute, Ending, RunOptions};

/// hw4_s1 (1 kHz, 10 s) with `extra` TOML laid over it, in `dir`.
fn hw4_with(dir: &Path, extra: &str) -> PathBuf {
    let base = config("hw4_s1");
    write(
        dir,
        "hw4_overridden.toml",
        &format!("extends = {:?}\n{extra}", base.display().to_string()),
    )
}

const TIMED: &str = r#"
[[overrides]]
at = 2.0
signal = "road.mu"
value = 0.4

[[overrides]]
at = 3.0
signal = "road.mu"
release = true

[[overrides]]
at = 2.5
signal = "plant.delta_f"
value = 0.05
"#;

fn text_of(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The run's exit code, which must be a completed run's (its verdicts may fail: the
/// overrides break the controller's design on purpose).
fn completed(run: &Run) {
    assert!(
        matches!(run.code(), Some(0) | Some(4)),
        "the run did not complete ({:?}):\n{}",
        run.code(),
        run.stderr()
    );
}

#[test]
fn timed_overrides_change_the_log_from_their_step_on_and_not_before() {
    let dir = scratch("timed-overrides");
    let plain = run(&config("hw4_s1"), &[]);
    completed(&plain);
    let overridden = run(&hw4_with(&dir, TIMED), &[]);
    completed(&overridden);
    let (a, b) = (
        text_of(&plain.dir.join("log.csv")),
        text_of(&overridden.dir.join("log.csv")),
    );
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    assert_eq!(a.len(), b.len());
    // Line 0 is the header, line k + 1 the row of step k: up to step 1999 nothing differs.
    assert_eq!(
        a[..2001],
        b[..2001],
        "a row before the override's step changed"
    );
    assert_ne!(
        a[2001], b[2001],
        "the row of step 2000 (t = 2 s) shows no override"
    );
    let log = overridden.log();
    let mu = log.column("road.mu");
    let time = log.column("time");
    for (t, mu) in time.iter().zip(&mu) {
        let expected = if (2.0..3.0).contains(&(t + 1e-9)) {
            0.4
        } else if *t < 5.0 {
            0.85
        } else {
            continue;
        };
        assert_eq!(*mu, expected, "road.mu at t = {t}");
    }
    // An input override: what the plant is stepped with, not what the driver sends.
    let delta = log.column("driver.delta_f");
    assert!((delta[2600] - 6f64.to_radians()).abs() < 1e-12);
    let recorded = text_of(&overridden.dir.join("overrides.csv"));
    assert_eq!(
        recorded,
        "step,time,signal,value,who\n\
         2000,2,road.mu,0.4,scenario\n\
         2500,2.5,plant.delta_f,0.05,scenario\n\
         3000,3,road.mu,release,scenario\n"
    );
    let summary = overridden.summary();
    let listed = summary["overrides"]
        .as_array()
        .expect("overrides in summary.json");
    assert_eq!(listed.len(), 3);
    assert_eq!(listed[1]["signal"], "plant.delta_f");
    assert_eq!(listed[2]["value"], serde_json::Value::Null);
    // A run without overrides has neither the file nor the list.
    assert!(!plain.dir.join("overrides.csv").exists());
    assert!(plain.summary().get("overrides").is_none());
}

#[test]
fn a_rerun_with_the_recorded_overrides_gives_the_same_log_in_both_hostings() {
    let dir = scratch("rerun-overrides");
    let original = run(&hw4_with(&dir, TIMED), &[]);
    completed(&original);
    let recorded = original.dir.join("overrides.csv");
    let recorded_arg = recorded.to_str().expect("a UTF-8 path");
    let processes = run(&config("hw4_s1"), &["--overrides", recorded_arg]);
    completed(&processes);
    let in_process = run(
        &config("hw4_s1"),
        &["--overrides", recorded_arg, "--in-process"],
    );
    completed(&in_process);
    let log = original.log_bytes();
    assert!(log == processes.log_bytes(), "the re-run's log differs");
    assert!(
        log == in_process.log_bytes(),
        "the in-process re-run's log differs"
    );
    for rerun in [&processes, &in_process] {
        assert_eq!(
            text_of(&rerun.dir.join("overrides.csv")),
            text_of(&recorded),
            "the re-run applied other overrides"
        );
    }
    let original_in_process = run(&hw4_with(&dir, TIMED), &["--in-process"]);
    completed(&original_in_process);
    assert!(
        log == original_in_process.log_bytes(),
        "the hostings differ"
    );
}

/// Runs `config` with `extra` and expects a config error naming `expected`.
fn refused(config: &Path, extra: &[&str], expected: &str) {
    let run = run(config, extra);
    let stderr = run.stderr();
    assert_eq!(run.code(), Some(2), "not a config error:\n{stderr}");
    assert!(stderr.contains(expected), "no '{expected}' in:\n{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn bad_overrides_are_config_errors_with_their_place() {
    let dir = scratch("bad-overrides");
    let toml = |extra: &str| hw4_with(&dir, extra);
    refused(
        &toml("[[overrides]]\nat = 2.0\nsignal = \"road.muu\"\nvalue = 0.4\n"),
        &[],
        "key 'overrides[0].signal': unknown signal 'road.muu': component 'road' has no input or output 'muu'; did you mean 'mu'?",
    );
    refused(
        &toml("[[overrides]]\nat = 2.0\nsignal = \"road.mu\"\nvalue = \"low\"\n"),
        &[],
        "key 'overrides[0].value': must be a number, not a string",
    );
    refused(
        &toml("[[overrides]]\nat = 20.0\nsignal = \"road.mu\"\nvalue = 0.4\n"),
        &[],
        "at = 20 s is outside the run",
    );
    refused(
        &toml("[[overrides]]\nat = 1.0\nsignal = \"plant.m\"\nvalue = 1500\n"),
        &[],
        "'plant.m' cannot be overridden: it is a parameter",
    );
    refused(
        &toml("[[overrides]]\nat = 1.0\nsignal = \"road.mu\"\n"),
        &[],
        "an override needs 'value' (a number) or 'release = true'",
    );
    let file = |name: &str, text: &str| write(&dir, name, text);
    let header = "step,time,signal,value,who\n";
    let bad_signal = file(
        "signal.csv",
        &format!("{header}5,0.005,road.mux,0.3,file\n"),
    );
    refused(
        &config("hw4_s1"),
        &["--overrides", bad_signal.to_str().unwrap()],
        "line 2: unknown signal 'road.mux': component 'road' has no input or output 'mux'; did you mean 'mu'?",
    );
    let bad_value = file("value.csv", &format!("{header}5,0.005,road.mu,abc,file\n"));
    refused(
        &config("hw4_s1"),
        &["--overrides", bad_value.to_str().unwrap()],
        "line 2: value 'abc' is neither a number nor 'release'",
    );
    let other_grid = file("grid.csv", &format!("{header}5,0.05,road.mu,0.3,file\n"));
    refused(
        &config("hw4_s1"),
        &["--overrides", other_grid.to_str().unwrap()],
        "was it recorded with another step size or start time?",
    );
    let not_csv = file("not.csv", "hello\n");
    refused(
        &config("hw4_s1"),
        &["--overrides", not_csv.to_str().unwrap()],
        "not an overrides.csv",
    );
    let missing = dir.join("missing.csv");
    refused(
        &config("hw4_s1"),
        &["--overrides", missing.to_str().unwrap()],
        "missing.csv",
    );
}

/// Waits (bounded) until the status satisfies `until`, failing with the last status.
fn wait(control: &RunControl, what: &str, until: impl Fn(&RunStatus) -> bool) -> RunStatus {
    control
        .wait_for(Duration::from_secs(120), until)
        .unwrap_or_else(|| panic!("{what}: never; status {:?}", control.status()))
}

#[test]
fn a_thread_pauses_steps_overrides_and_stops_an_in_process_run() {
    let problems = {
        use scenario::kinds::builtin::BuiltinKinds;
        let builtin = BuiltinKinds::new(simbench_fmu::builtin_kinds());
        let problems = builtin.unit_problems();
        scenario::kinds::register(Arc::new(builtin));
        problems
    };
    assert!(problems.is_empty(), "{problems:?}");
    let flags = scenario::RunFlags {
        in_process: true,
        ..Default::default()
    };
    let scenario = scenario::Scenario::load_with_flags(&config("hw4_s1"), &[], &flags)
        .unwrap_or_else(|e| panic!("{e}"));
    let out = scratch("controlled");
    let control = RunControl::new();
    // Asked before the start: the run waits at step 0 already.
    control.pause();
    let options = RunOptions {
        out_dir: Some(out.clone()),
        existing: engine::run_dir::Existing::Clear,
        control: Some(control.clone()),
        ..RunOptions::default()
    };
    let run = std::thread::spawn(move || execute(&scenario, &options));

    let paused = wait(&control, "paused at the start", |s| {
        s.state == RunState::Paused
    });
    assert_eq!(paused.step, None);
    assert!(control.overridable().iter().any(|s| s == "road.mu"));
    let refused = control.set_override("road.muu", 0.3, "test").unwrap_err();
    assert!(
        refused.to_string().contains("did you mean 'mu'?"),
        "{refused}"
    );

    control.run_to(1.0);
    let at_one = wait(&control, "paused at 1 s", |s| {
        s.state == RunState::Paused && s.step.is_some()
    });
    assert_eq!(at_one.step, Some(1000));
    assert_eq!(at_one.time, 1.0);
    assert!(at_one.components.iter().all(|(_, state)| state == "idle"));
    // Paused, time stands still: a later look sees the same step.
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(control.status().step, Some(1000));

    control.step();
    let one_more = wait(&control, "one step", |s| {
        s.state == RunState::Paused && s.step == Some(1001)
    });
    assert!((one_more.time - 1.001).abs() < 1e-12, "{}", one_more.time);

    control.set_override("road.mu", 0.3, "test").unwrap();
    control.step();
    let overridden = wait(&control, "the overridden step", |s| s.step == Some(1002));
    assert_eq!(overridden.overrides.len(), 1);
    assert_eq!(overridden.overrides[0].step, 1002);

    control.run_to(2.0);
    wait(&control, "paused at 2 s", |s| {
        s.state == RunState::Paused && s.step == Some(2000)
    });
    control.stop("test");
    let ended = wait(&control, "the results", |s| s.results.is_some());
    assert_eq!(ended.state, RunState::Ended);
    assert!(ended
        .ended
        .as_deref()
        .unwrap()
        .starts_with("stopped by test"));
    let report = run.join().expect("the run's thread").expect("a run folder");
    assert_eq!(report.ending, Ending::Interrupted(2));
    assert_eq!(report.summary.status, "stopped");

    let log = Log::read(&out.join("log.csv"));
    assert_eq!(log.rows.len(), 2001, "steps 0 to 2000 logged");
    let mu = log.column("road.mu");
    assert_eq!(mu[1001], 0.85);
    assert!(mu[1002..].iter().all(|&m| m == 0.3));
    assert_eq!(
        text_of(&out.join("overrides.csv")),
        "step,time,signal,value,who\n1002,1.002,road.mu,0.3,test\n"
    );
    // Commands after the end are refused, never queued for nothing.
    assert!(control.set_override("road.mu", 0.2, "test").is_err());
}
