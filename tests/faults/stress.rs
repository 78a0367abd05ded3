//! Under load: three hundred short runs beside four CPU hogs and a fault suite; and a
//! scenario of forty component processes.

use std::time::{Duration, Instant};

use crate::common::*;

/// Short scenarios of every kind as processes, each with the `--set` that keeps it short.
const SHORT_RUNS: [(&str, &str); 5] = [
    ("hw1_step_50kph", "run.stop_time=0.3"),
    ("hw4_s1", "run.stop_time=0.3"),
    ("hw2_lp10", "run.stop_time=0.3"),
    ("hw5_follow", "run.stop_time=0.3"),
    ("fmu_bouncing_ball", "run.stop_time=1.0"),
];

/// How many short runs the stress test makes (two at a time).
const RUNS: usize = 300;

/// Three hundred short runs of five scenarios as processes, two at a time, beside four
/// CPU hogs and a fault suite of its own (components killed, stopped, runs interrupted,
/// on a full disk where namespaces allow): not one fails, and every log is byte for
/// byte the one a quiet in-process run gives. Every fault case meanwhile ends as it
/// should. The start-up stalls of a busy machine (a three-minute wait, components that
/// missed their 10 s connect timeout) showed as failures here.
#[test]
fn three_hundred_short_runs_under_four_hogs_and_a_fault_suite_all_complete() {
    let _machine = crate::support::loading();
    let dir = scratch("stress");
    let references: Vec<Vec<u8>> = SHORT_RUNS
        .iter()
        .map(|(name, set)| {
            // Cut short, a scenario may fail a verdict (exit 4); its log is whole.
            let quiet = run(&config(name), &["--in-process", "--set", set, "-q"]);
            assert!(
                matches!(quiet.code(), Some(0) | Some(EXIT_VERDICT)),
                "{name}: {}",
                quiet.stderr()
            );
            quiet.log_bytes()
        })
        .collect();
    let hogs = CpuHogs::start(4);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let faults = {
        let (dir, stop) = (dir.clone(), stop.clone());
        std::thread::spawn(move || fault_suite(&dir, &stop))
    };
    let next = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let workers: Vec<_> = (0..2)
        .map(|_| {
            let (dir, next, references) = (dir.clone(), next.clone(), references.clone());
            std::thread::spawn(move || {
                let mut failures = Vec::new();
                let mut slowest = Duration::ZERO;
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if i >= RUNS {
                        break (failures, slowest);
                    }
                    let (name, set) = SHORT_RUNS[i % SHORT_RUNS.len()];
                    let out = dir.join(format!("run-{i}"));
                    let started = Instant::now();
                    let ended = crate::support::start(&config(name), &out, &["--set", set, "-q"])
                        .wait(started);
                    slowest = slowest.max(ended.after);
                    let log = std::fs::read(out.join("log.csv")).unwrap_or_default();
                    if !matches!(ended.code, Some(0) | Some(EXIT_VERDICT)) {
                        failures.push(format!(
                            "run {i} ({name}): exit {:?}: {}",
                            ended.code, ended.stderr
                        ));
                    } else if log != references[i % SHORT_RUNS.len()] {
                        failures.push(format!(
                            "run {i} ({name}): the log differs from the quiet run's"
                        ));
                    } else {
                        let _ = std::fs::remove_dir_all(&out);
                    }
                }
            })
        })
        .collect();
    let mut failures = Vec::new();
    let mut slowest = Duration::ZERO;
    for worker in workers {
        let (f, s) = worker.join().unwrap();
        failures.extend(f);
        slowest = slowest.max(s);
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let fault_cases = faults.join().unwrap();
    drop(hogs);
    eprintln!(
        "under four hogs and {fault_cases} fault cases: {RUNS} runs, the slowest {slowest:?}"
    );
    assert!(
        failures.is_empty(),
        "{} of {RUNS} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(fault_cases > 0, "the fault suite ran no case");
}

/// Fault cases in turn until `stop`, each checked: a component killed, a component
/// stopped (its step times out), the orchestrator interrupted, a full disk (where
/// namespaces allow). Returns how many ran.
fn fault_suite(dir: &std::path::Path, stop: &std::sync::atomic::AtomicBool) -> usize {
    let long = variant(
        dir,
        "hw4_s1",
        "[run]\nstop_time = 600.0\nstep_timeout = 0.5\n",
    );
    let mut cases = 0;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let out = dir.join(format!("fault-{cases}"));
        match cases % 4 {
            0 | 1 => {
                let mut run = crate::support::start(&long, &out, &[]);
                let victim = if cases % 4 == 0 { "plant" } else { "driver" };
                let pid = run.component(victim);
                send_signal(pid, if cases % 4 == 0 { "KILL" } else { "STOP" });
                let ended = run.wait(Instant::now());
                assert_eq!(ended.code, Some(1), "fault case {cases}: {}", ended.stderr);
                assert!(
                    ended.stderr.contains(&format!("component '{victim}'")),
                    "fault case {cases}: {}",
                    ended.stderr
                );
            }
            2 => {
                let mut run = crate::support::start(&long, &out, &[]);
                run.component("plant");
                send_signal(run.pid(), "TERM");
                let ended = run.wait(Instant::now());
                assert_eq!(ended.code, Some(143), "fault case {cases}: {}", ended.stderr);
            }
            _ => {
                if let Some(mut command) = crate::support::in_private_mounts(&format!(
                    "mount -t tmpfs -o size=64k tmpfs {out}; code=0; \"$ORCHESTRATOR\" {long} --out {out}/run -q || code=$?; test $code = 3",
                    out = out.display(),
                    long = long.display()
                )) {
                    std::fs::create_dir_all(&out).unwrap();
                    let status = command.status().unwrap();
                    assert!(status.success(), "fault case {cases}: a full disk is not exit 3");
                }
            }
        }
        let _ = std::fs::remove_dir_all(&out);
        cases += 1;
    }
    cases
}

/// Forty components, twenty vehicles each with its driver, as forty processes: the log
/// equals the in-process run's.
#[test]
fn forty_component_processes_run_in_lockstep() {
    let _machine = crate::support::loading();
    let dir = scratch("forty");
    let mut connections = Vec::new();
    let mut components = String::new();
    for i in 0..20 {
        connections.push(format!("\"driver{i}.delta_f -> plant{i}.delta_f\""));
        components.push_str(&format!(
            "[components.plant{i}]\nkind = \"linear_bicycle\"\nm = 1723.8\nI_z = 4175\nL = 2.7\n\
             l_f = 1.24\nC_f = 67248\nC_r = 53248\nv_x_kph = {}\n\n\
             [components.driver{i}]\nkind = \"steering_maneuver\"\nform = \"constant\"\n\
             initial_deg = {}\n\n",
            30 + i,
            1 + i % 3
        ));
    }
    let text = format!(
        "connections = [{}]\n\n[run]\nstop_time = 1.0\n\n{components}",
        connections.join(", ")
    );
    let config = write(&dir, "forty.toml", &text);
    let alone = run(&config, &["--in-process"]);
    let processes = run(&config, &[]);
    processes.assert_ok();
    assert_eq!(
        processes.summary()["components"].as_array().unwrap().len(),
        40
    );
    assert!(processes.log_bytes() == alone.assert_ok().log_bytes());
}
