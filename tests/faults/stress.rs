//! Under load: runs and sweeps side by side with CPU hogs, for a minute; and a scenario
//! of forty component processes.

use std::time::{Duration, Instant};

use crate::common::*;

const STRESS: Duration = Duration::from_secs(60);

/// A minute of process-hosted runs and sweeps, two at a time, beside two CPU hogs: not
/// one fails, and every log is byte for byte the one a quiet machine gives.
#[test]
fn runs_and_sweeps_under_load_all_complete_with_the_same_logs() {
    let _machine = crate::support::loading();
    let dir = scratch("stress");
    let hw4 = run(&config("hw4_s1"), &["--in-process"]);
    let hw1 = run(&config("hw1_step_50kph"), &["--in-process"]);
    let (hw4, hw1) = (hw4.assert_ok().log_bytes(), hw1.assert_ok().log_bytes());
    let hogs = CpuHogs::start(2);
    let started = Instant::now();
    let workers: Vec<_> = (0..2)
        .map(|worker| {
            let dir = dir.clone();
            let (hw4, hw1) = (hw4.clone(), hw1.clone());
            std::thread::spawn(move || {
                let mut done = 0;
                while started.elapsed() < STRESS {
                    let out = dir.join(format!("w{worker}-{done}"));
                    if worker == 0 {
                        let output = orchestrator()
                            .arg(config("hw4_s1"))
                            .arg("--out")
                            .arg(&out)
                            .output()
                            .unwrap();
                        let stderr = String::from_utf8_lossy(&output.stderr);
                        assert!(completed(&output), "run {done}: {stderr}");
                        assert!(
                            std::fs::read(out.join("log.csv")).unwrap() == hw4,
                            "run {done}"
                        );
                    } else {
                        let output = orchestrator()
                            .arg("sweep")
                            .arg(config("hw1_step_sweep"))
                            .arg("--out")
                            .arg(&out)
                            .output()
                            .unwrap();
                        let stderr = String::from_utf8_lossy(&output.stderr);
                        assert!(completed(&output), "sweep {done}: {stderr}");
                        let variant = std::fs::read(out.join("v_x_kph=50/log.csv")).unwrap();
                        assert!(variant == hw1, "sweep {done}");
                    }
                    done += 1;
                }
                done
            })
        })
        .collect();
    let done: Vec<usize> = workers.into_iter().map(|w| w.join().unwrap()).collect();
    drop(hogs);
    eprintln!("under load: {} runs, {} sweeps", done[0], done[1]);
    assert!(done[0] >= 3 && done[1] >= 3, "{done:?}");
    // Every run folder has been compared with the quiet run's: not kept once checked.
    let _ = std::fs::remove_dir_all(&dir);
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

/// Whether a run (or sweep) completed: exit 0, or 4 when only verdicts failed (hw4_s1's
/// fail by design; the logs are compared byte for byte anyway).
fn completed(output: &std::process::Output) -> bool {
    matches!(output.status.code(), Some(0) | Some(EXIT_VERDICT))
}
