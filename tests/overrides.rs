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
        "key 'overrides[0].signal': unknown signal 'road.muu': component 'road' has no input, output or tunable parameter 'muu'; did you mean 'mu'?",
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
        "line 2: unknown signal 'road.mux': component 'road' has no input, output or tunable parameter 'mux'; did you mean 'mu'?",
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

/// The sliding gain K of hw4_s1's controller (2, a tunable parameter) set to 20 from 2 s
/// on and released at 3 s.
const TUNED: &str = r#"
[[overrides]]
at = 2.0
signal = "controller.K"
value = 20.0

[[overrides]]
at = 3.0
signal = "controller.K"
release = true
"#;

/// `I_z·K` as the controller's logged outputs show it at each row of `rows` where the law
/// is neither at its limit nor at s = 0: M_z = M_z_eq − I_z·K·sat(s/Φ), Φ = 0.05 rad/s.
fn gain_seen(log: &Log, rows: std::ops::Range<usize>) -> Vec<f64> {
    let (m_z, m_z_eq, s) = (
        log.column("controller.M_z"),
        log.column("controller.M_z_eq"),
        log.column("controller.s"),
    );
    rows.filter_map(|r| {
        let sat = (s[r] / 0.05).clamp(-1.0, 1.0);
        (m_z[r].abs() < 9_999.0 && sat.abs() >= 1e-6).then(|| (m_z_eq[r] - m_z[r]) / sat)
    })
    .collect()
}

#[test]
fn a_tunable_parameter_changes_the_log_from_its_step_in_both_hostings_and_reruns_alike() {
    let dir = scratch("tuned-overrides");
    let plain = run(&config("hw4_s1"), &[]);
    completed(&plain);
    let tuned = run(&hw4_with(&dir, TUNED), &[]);
    completed(&tuned);
    let (a, b) = (
        text_of(&plain.dir.join("log.csv")),
        text_of(&tuned.dir.join("log.csv")),
    );
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    assert_eq!(a.len(), b.len());
    // Line k + 1 is the row of step k: the discrete controller's step 2000 is the first
    // with K = 20.
    assert_eq!(
        a[..2001],
        b[..2001],
        "a row before the override's step changed"
    );
    assert_ne!(a[2001], b[2001], "the row of step 2000 shows no new K");
    // The law's own terms give I_z·K at every row: K = 2 before 2 s and after the
    // release at 3 s, K = 20 between.
    let log = tuned.log();
    let before = gain_seen(&log, 0..2000);
    let during = gain_seen(&log, 2000..3000);
    let after = gain_seen(&log, 3000..log.rows.len());
    for (name, seen) in [("before", &before), ("during", &during), ("after", &after)] {
        assert!(
            seen.len() >= 100,
            "{name}: only {} rows show the gain",
            seen.len()
        );
    }
    let i_z_k = before[0];
    let near = |x: f64, expected: f64| ((x - expected) / expected).abs() < 1e-6;
    assert!(
        before.iter().chain(&after).all(|&g| near(g, i_z_k)),
        "K = 2 outside 2-3 s"
    );
    assert!(
        during.iter().all(|&g| near(g, 10.0 * i_z_k)),
        "K = 20 within 2-3 s"
    );
    let recorded = tuned.dir.join("overrides.csv");
    assert_eq!(
        text_of(&recorded),
        "step,time,signal,value,who\n\
         2000,2,controller.K,20.0,scenario\n\
         3000,3,controller.K,release,scenario\n"
    );
    let listed = tuned.summary()["overrides"].clone();
    assert_eq!(listed[0]["signal"], "controller.K");
    assert_eq!(listed[0]["value"], 20.0);
    assert_eq!(listed[1]["value"], serde_json::Value::Null);
    // The same in-process, and re-run from the recorded file in both hostings.
    let in_process = run(&hw4_with(&dir, TUNED), &["--in-process"]);
    completed(&in_process);
    let bytes = tuned.log_bytes();
    assert!(bytes == in_process.log_bytes(), "the hostings differ");
    let recorded_arg = recorded.to_str().expect("a UTF-8 path");
    for hosting in [&[][..], &["--in-process"][..]] {
        let mut extra = vec!["--overrides", recorded_arg];
        extra.extend_from_slice(hosting);
        let rerun = run(&config("hw4_s1"), &extra);
        completed(&rerun);
        assert!(bytes == rerun.log_bytes(), "the re-run {hosting:?} differs");
        assert_eq!(
            text_of(&rerun.dir.join("overrides.csv")),
            text_of(&recorded)
        );
    }
}

#[test]
fn replay_reapplies_the_overrides_of_the_replayed_component() {
    let dir = scratch("replay-overrides");
    let extra =
        format!("{TUNED}\n[[overrides]]\nat = 2.5\nsignal = \"plant.delta_f\"\nvalue = 0.05\n");
    let recorded = run(&hw4_with(&dir, &extra), &[]);
    completed(&recorded);
    for component in ["controller", "plant"] {
        let out = dir.join(format!("replay-{component}"));
        let output = orchestrator()
            .arg("replay")
            .arg(&recorded.dir)
            .args(["--component", component])
            .arg("--out")
            .arg(&out)
            .bounded_output()
            .expect("orchestrator runs");
        let (stdout, stderr) = (
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr),
        );
        assert_eq!(
            output.status.code(),
            Some(0),
            "{component}:\n{stdout}\n{stderr}"
        );
        assert!(
            stdout.contains("identical  10001 rows"),
            "{component}: {stdout}"
        );
        // The replay applied what the run recorded of this component, no more.
        let applied = text_of(&out.join("overrides.csv"));
        let of_it = text_of(&recorded.dir.join("overrides.csv"))
            .lines()
            .filter(|l| l.starts_with("step,") || l.contains(&format!(",{component}.")))
            .map(|l| format!("{l}\n"))
            .collect::<String>();
        assert_eq!(applied, of_it, "{component}");
    }
}

#[test]
fn a_parameter_that_is_not_tunable_is_refused_naming_the_tunable_ones() {
    let dir = scratch("untunable-overrides");
    refused(
        &hw4_with(&dir, "[[overrides]]\nat = 1.0\nsignal = \"controller.v_x\"\nvalue = 20\n"),
        &[],
        "'controller.v_x' cannot be overridden: it is a parameter that is not tunable; the tunable parameters of component 'controller' are K, Phi, rho, M_z_max",
    );
    refused(
        &hw4_with(
            &dir,
            "[[overrides]]\nat = 1.0\nsignal = \"plant.m\"\nvalue = 1500\n",
        ),
        &[],
        "component 'plant' has no tunable parameter",
    );
    let file = write(
        &dir,
        "untunable.csv",
        "step,time,signal,value,who\n5,0.005,controller.surface,1,file\n",
    );
    refused(
        &config("hw4_s1"),
        &["--overrides", file.to_str().unwrap()],
        "line 2: 'controller.surface' cannot be overridden: it is a parameter that is not tunable",
    );
}

/// The Reference FMU StateSpace (FMI 3, arrays) with its tunable matrices set by
/// `parameters` and `[[overrides]]`, 2 s at 0.1 s, in `dir`.
fn state_space(dir: &Path, name: &str, parameters: &str, overrides: &str) -> PathBuf {
    let fmu = common::fmu::fixture("fmi3", "StateSpace");
    write(
        dir,
        &format!("{name}.toml"),
        &format!(
            "[run]\nstop_time = 2.0\nstep_size = 0.1\n\n[components.m]\nkind = \"fmu\"\nfmu = {:?}\n{parameters}\n{overrides}",
            fmu.display().to_string()
        ),
    )
}

/// D[1,1] (tunable) set to 3 at 1 s and released at 1.5 s.
const D_OVERRIDES: &str = r#"
[[overrides]]
at = 1.0
signal = "m.D[1,1]"
value = 3.0

[[overrides]]
at = 1.5
signal = "m.D[1,1]"
release = true
"#;

/// FMI 3 (fmi3SetFloat64 of an array element) in Co-Simulation and Model Exchange, both
/// hostings: with A = B = C = 0 the StateSpace FMU is y = D·u, u = (1, 2, 3) held, so
/// y[1] = D[1,1]: 1, then 3 from the override's step (the FMU's outputs after the step
/// from 1 s, the row of 1.1 s), then 1 again after the release.
#[test]
fn an_fmu_tunable_parameter_overridden_mid_run_changes_its_output() {
    let dir = scratch("fmu-tunable");
    let zeros = "A = [0, 0, 0, 0, 0, 0, 0, 0, 0]\nB = [0, 0, 0, 0, 0, 0, 0, 0, 0]\nC = [0, 0, 0, 0, 0, 0, 0, 0, 0]\n";
    let mut logs = Vec::new();
    for interface in ["co-simulation", "model-exchange"] {
        let parameters = format!("interface = \"{interface}\"\n{zeros}");
        let path = state_space(&dir, interface, &parameters, D_OVERRIDES);
        for hosting in [&[][..], &["--in-process"][..]] {
            let done = run(&path, hosting);
            assert_eq!(
                done.code(),
                Some(0),
                "{interface} {hosting:?}:\n{}",
                done.stderr()
            );
            let log = done.log();
            let (time, y1, y2) = (
                log.column("time"),
                log.column("m.y[1]"),
                log.column("m.y[2]"),
            );
            for (r, &t) in time.iter().enumerate() {
                let expected = if (11..=15).contains(&r) { 3.0 } else { 1.0 };
                assert_eq!(y1[r], expected, "{interface} {hosting:?}: y[1] at t = {t}");
                assert_eq!(y2[r], 2.0, "{interface} {hosting:?}: y[2] at t = {t}");
            }
            assert_eq!(
                text_of(&done.dir.join("overrides.csv")),
                "step,time,signal,value,who\n10,1,m.D[1,1],3.0,scenario\n15,1.5,m.D[1,1],release,scenario\n"
            );
            logs.push((done.log_bytes(), done.dir.join("overrides.csv")));
        }
    }
    assert!(logs[0].0 == logs[1].0, "Co-Simulation: the hostings differ");
    assert!(
        logs[2].0 == logs[3].0,
        "Model Exchange: the hostings differ"
    );
    // The recorded file (its signal holds a comma) re-runs to the same log.
    let path = state_space(
        &dir,
        "rerun",
        &format!("interface = \"co-simulation\"\n{zeros}"),
        "",
    );
    let recorded = logs[0].1.to_str().expect("a UTF-8 path").to_string();
    let rerun = run(&path, &["--overrides", &recorded]);
    assert_eq!(rerun.code(), Some(0), "{}", rerun.stderr());
    assert!(rerun.log_bytes() == logs[0].0, "the re-run differs");
}

/// A tunable parameter that changes the dynamics, under Model Exchange: StateSpace with
/// A = B = C = D = I, x0 = 0 is x' = x + u, y = x + u; B[1,1] = 0 from t_1 = 1 s on
/// makes x[1]' = x[1]: x[1] = u_1 (e^t − 1) before t_1 and x[1](t_1) e^(t − t_1) after,
/// the closed form the bench's dopri5 gives to 1e-5, relative.
#[test]
fn an_fmu_tunable_parameter_changes_the_dynamics_as_the_closed_form_says() {
    let dir = scratch("fmu-tunable-dynamics");
    let overrides = "[[overrides]]\nat = 1.0\nsignal = \"m.B[1,1]\"\nvalue = 0.0\n";
    let path = state_space(
        &dir,
        "dynamics",
        "interface = \"model-exchange\"\n",
        overrides,
    );
    let done = run(&path, &[]);
    assert_eq!(done.code(), Some(0), "{}", done.stderr());
    let log = done.log();
    let (time, y1, y2) = (
        log.column("time"),
        log.column("m.y[1]"),
        log.column("m.y[2]"),
    );
    let x1_at_t1 = 1f64.exp() - 1.0;
    for (r, &t) in time.iter().enumerate() {
        let x1 = if t <= 1.0 + 1e-12 {
            t.exp() - 1.0
        } else {
            x1_at_t1 * (t - 1.0).exp()
        };
        let expected = x1 + 1.0;
        assert!(
            ((y1[r] - expected) / expected).abs() < 1e-5,
            "y[1] at t = {t}: {} vs {expected}",
            y1[r]
        );
        // x[2] keeps its input: y[2] = 2 (e^t − 1) + 2 = 2 e^t.
        let expected = 2.0 * t.exp();
        assert!(
            ((y2[r] - expected) / expected).abs() < 1e-5,
            "y[2] at t = {t}"
        );
    }
}

/// FMI 2 (fmi2SetReal): the Reference FMU BouncingBall's coefficient of restitution e
/// (tunable, 0.7) set to 0.9 at 0.2 s, before the first bounce (t = sqrt(2 h_0/g) =
/// 0.45 s): the log is the plain run's up to the bounce; after it the ball leaves
/// faster by (0.9 − 0.7)·v_impact, v_impact = sqrt(2 g h_0), and gravity adds the same
/// to both, so the speed difference stays constant until the next bounce.
#[test]
fn an_fmi2_tunable_parameter_changes_the_bounce() {
    let dir = scratch("fmu-tunable-fmi2");
    let fmu = common::fmu::fixture("fmi2", "BouncingBall");
    let base = format!(
        "[run]\nstop_time = 1.0\nstep_size = 0.01\n\n[components.ball]\nkind = \"fmu\"\nfmu = {:?}\n",
        fmu.display().to_string()
    );
    let plain = run(&write(&dir, "plain.toml", &base), &[]);
    assert_eq!(plain.code(), Some(0), "{}", plain.stderr());
    let overridden = format!("{base}\n[[overrides]]\nat = 0.2\nsignal = \"ball.e\"\nvalue = 0.9\n");
    let tuned = run(&write(&dir, "tuned.toml", &overridden), &[]);
    assert_eq!(tuned.code(), Some(0), "{}", tuned.stderr());
    let (a, b) = (plain.log(), tuned.log());
    let (va, vb, time) = (a.column("ball.v"), b.column("ball.v"), a.column("time"));
    // The first row after the bounce: the velocity points up.
    let bounce = va.iter().position(|&v| v > 0.0).expect("a bounce");
    assert!(
        (0.44..0.47).contains(&time[bounce]),
        "bounce at {}",
        time[bounce]
    );
    assert_eq!(
        a.rows[..bounce],
        b.rows[..bounce],
        "a row before the bounce changed"
    );
    let next = (bounce..va.len())
        .find(|&r| r > bounce && (va[r] > va[r - 1] + 0.5 || vb[r] > vb[r - 1] + 0.5))
        .unwrap_or(va.len());
    assert!(next > bounce + 10, "too few rows between the bounces");
    let difference = vb[bounce] - va[bounce];
    let g = 9.81;
    let expected = 0.2 * (2.0 * g * 1.0f64).sqrt();
    assert!(
        ((difference - expected) / expected).abs() < 0.02,
        "{difference} vs {expected}"
    );
    for r in bounce..next - 1 {
        assert!(
            (vb[r] - va[r] - difference).abs() < 1e-9,
            "at t = {}",
            time[r]
        );
    }
}
