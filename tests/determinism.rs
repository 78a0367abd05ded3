//! The same config gives byte-identical logs: run after run, and whether the components
//! run as processes or inside the orchestrator.

mod common;

use common::{assert_hostings_agree, config, run};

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
    for name in [
        "hw1_step_30kph",
        "hw1_lf_us2",
        "hw1_split_os1",
        "cr_std_cruise",
    ] {
        assert_hostings_agree(name);
    }
}

/// Some components hosted in the orchestrator, the others in processes: wherever in the
/// step's sequence they come (the sources first, the controller between processes, the
/// plant last), the log is the one of processes and of in-process hosting.
#[test]
fn components_hosted_in_process_among_processes_give_identical_logs() {
    let config = config("hw4_s1");
    let processes = run(&config, &[]);
    let expected = processes.log_bytes();
    assert_eq!(processes.summary()["hosting"], "processes");
    for hosted in [&["driver", "road"][..], &["controller"], &["plant"]] {
        let sets: Vec<String> = hosted
            .iter()
            .map(|c| format!("components.{c}.hosting=\"in-process\""))
            .collect();
        let args: Vec<&str> = sets.iter().flat_map(|s| ["--set", s.as_str()]).collect();
        let mixed = run(&config, &args);
        let summary = mixed.summary();
        assert_eq!(summary["hosting"], "mixed", "{hosted:?}");
        assert_eq!(summary["status"], "completed", "{hosted:?}: {summary}");
        for c in summary["components"].as_array().unwrap() {
            let in_orchestrator = hosted.contains(&c["name"].as_str().unwrap());
            assert_eq!(c["pid"].is_null(), in_orchestrator, "{hosted:?}: {c}");
            assert_eq!(
                c["hosting"],
                if in_orchestrator {
                    "in-process"
                } else {
                    "processes"
                }
            );
        }
        assert!(mixed.log_bytes() == expected, "{hosted:?}: the log differs");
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

#[test]
fn wait_strategies_and_pinning_give_identical_logs() {
    let name = config("hw1_lf_os1");
    let reference = run(&name, &[]);
    reference.assert_ok();
    for extra in [
        &["--wait", "yield"][..],
        &["--cpus", "0"],
        &["--cpus", "0", "--wait", "yield"],
        &["--cpus", "0,1"],
    ] {
        let other = run(&name, extra);
        other.assert_ok();
        assert_eq!(
            other.summary()["wait"],
            if extra.contains(&"yield") {
                "yield"
            } else {
                "blocking"
            }
        );
        assert!(
            reference.log_bytes() == other.log_bytes(),
            "{extra:?} differs"
        );
    }
}

#[test]
fn a_cpu_hog_does_not_change_the_log() {
    let name = config("hw1_step_70kph");
    let reference = run(&name, &["--in-process"]);
    let mut hogs: Vec<_> = (0..2)
        .map(|_| {
            std::process::Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .expect("hog starts")
        })
        .collect();
    let loaded = run(&name, &[]);
    let loaded_yield = run(&name, &["--wait", "yield"]);
    for hog in &mut hogs {
        let _ = hog.kill();
        let _ = hog.wait();
    }
    loaded.assert_ok();
    loaded_yield.assert_ok();
    assert!(reference.log_bytes() == loaded.log_bytes());
    assert!(reference.log_bytes() == loaded_yield.log_bytes());
}

#[test]
fn four_concurrent_runs_of_one_config_do_not_meet() {
    let name = config("hw1_split_us2");
    let reference = run(&name, &["--in-process"]);
    reference.assert_ok();
    let runs: Vec<_> = (0..4)
        .map(|i| {
            let dir = common::scratch(&format!("concurrent-{i}"));
            let child = common::orchestrator()
                .arg(&name)
                .arg("--out")
                .arg(&dir)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("orchestrator starts");
            (child, dir)
        })
        .collect();
    for (child, dir) in runs {
        let output = child.wait_with_output().unwrap();
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let log = std::fs::read(dir.join("log.csv")).unwrap();
        assert!(log == reference.log_bytes(), "a concurrent run differs");
    }
}

#[test]
fn realtime_pacing_keeps_to_the_wall_clock_and_the_log() {
    // One second of the HW1 run at 10x real time: at least 0.1 s of wall time.
    let name = config("hw1_step_50kph");
    let paced = run(&name, &["--realtime=10", "--set", "run.stop_time=1.0"]);
    let unpaced = run(&name, &["--set", "run.stop_time=1.0"]);
    paced.assert_ok();
    unpaced.assert_ok();
    assert!(paced.log_bytes() == unpaced.log_bytes());
    let s = paced.summary();
    let wall = s["wall_time_s"].as_f64().unwrap();
    assert!(
        wall >= 0.099,
        "1 s at 10x real time takes at least 0.1 s, took {wall}"
    );
    let realtime = &s["realtime"];
    assert_eq!(realtime["factor"], 10.0);
    assert!(realtime["deadline_misses"].as_u64().is_some());
    assert!(realtime["start_jitter"]["count"].as_u64().unwrap() >= 1000);
    assert!(unpaced.summary()["realtime"].is_null());
}
