//! The same config gives byte-identical logs: run after run, and whether the components
//! run as processes or inside the orchestrator.

mod common;

use common::{config, run};

#[test]
fn repeated_runs_give_identical_logs() {
    let first = run(&config("hw1_step_70kph"), &[]);
    let second = run(&config("hw1_step_70kph"), &[]);
    first.assert_ok();
    second.assert_ok();
    assert!(first.log_bytes() == second.log_bytes(), "two runs differ");
}

#[test]
fn process_and_in_process_hosting_give_identical_logs() {
    for name in ["hw1_step_30kph", "hw1_lf_us2", "hw1_split_os1"] {
        let processes = run(&config(name), &[]);
        let in_process = run(&config(name), &["--in-process"]);
        processes.assert_ok();
        in_process.assert_ok();
        assert_eq!(processes.summary()["hosting"], "processes");
        assert_eq!(in_process.summary()["hosting"], "in-process");
        assert!(
            processes.log_bytes() == in_process.log_bytes(),
            "{name}: hostings differ"
        );
    }
}

#[test]
fn the_summary_records_the_run() {
    let r = run(&config("hw1_step_50kph"), &[]);
    let s = r.assert_ok().summary();
    assert_eq!(s["status"], "completed");
    assert_eq!(s["steps_planned"], 6000);
    assert_eq!(s["rows_logged"], 6001);
    assert_eq!(s["config_hash"].as_str().map(str::len), Some(64));
    assert!(s["step_latency"]["p50_us"].as_f64().unwrap() > 0.0);
    assert!(
        s["step_latency"]["p99_us"].as_f64().unwrap()
            >= s["step_latency"]["p50_us"].as_f64().unwrap()
    );
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
    let pids: Vec<_> = s["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["pid"].as_u64())
        .collect();
    assert!(
        pids.iter().all(Option::is_some),
        "process hosting records the pids: {pids:?}"
    );
    assert!(
        r.stdout().contains(&r.dir.display().to_string()),
        "the run folder is printed"
    );
}

#[test]
fn a_command_line_override_equals_the_variant_file() {
    let overridden = run(
        &config("hw1_step_50kph"),
        &["--set", "components.plant.v_x_kph=30"],
    );
    let variant = run(&config("hw1_step_30kph"), &[]);
    overridden.assert_ok();
    variant.assert_ok();
    assert!(overridden.log_bytes() == variant.log_bytes());
}
