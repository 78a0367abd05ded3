//! Replay: a recorded log played as a component (a controller against a recorded plant,
//! no plant), byte-identical whichever the hosting; malformed CSVs as config errors with
//! their file and line; `orchestrator replay` re-running one component of a finished run
//! and finding the first step where a change makes it differ.

mod common;

use std::path::Path;

use common::Bounded;
use common::{config, orchestrator, run, scratch, write, EXIT_VERDICT};

fn replay(run_dir: &Path, component: &str, out: &Path) -> (Option<i32>, String, String) {
    let output = orchestrator()
        .arg("replay")
        .arg(run_dir)
        .args(["--component", component])
        .arg("--out")
        .arg(out)
        .bounded_output()
        .expect("orchestrator runs");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn a_controller_runs_against_a_recorded_plant() {
    let recorded = run(&config("hw2_lp10"), &["--in-process"]);
    recorded.assert_ok();
    let dir = scratch("replay-kind");
    // The lane-keeping controller alone, fed the recorded preview error; a verdict
    // compares its command with the one recorded, sample by sample.
    let text = format!(
        r#"connections = ["recorded.e_L -> controller.e_L"]

[run]
stop_time = 15.0

[components.recorded]
kind = "replay"
file = {:?}
outputs = {{ e_L = "tracking.e_L", delta_f_recorded = "controller.delta_f" }}

[components.controller]
kind = "lane_keeping"
K_LK = 0.04
delta_max = 0.5

[verdicts.same_command]
signal = "controller.delta_f"
reference = "recorded.delta_f_recorded"
check = "abs_max"
max = 0
"#,
        recorded.dir.join("log.csv").display().to_string()
    );
    let path = write(&dir, "lane_keeping_replayed.toml", &text);
    let processes = run(&path, &[]);
    let in_process = run(&path, &["--in-process"]);
    processes.assert_ok();
    in_process.assert_ok();
    assert!(processes.log_bytes() == in_process.log_bytes());
    let log = processes.log();
    assert_eq!(log.rows.len(), 15001);
    assert_eq!(
        log.column("controller.delta_f"),
        recorded.log().column("controller.delta_f"),
        "the replayed controller commands exactly what it recorded"
    );
    assert_eq!(
        log.column("recorded.e_L"),
        recorded.log().column("tracking.e_L")
    );
    // Each output has its column's unit.
    let header = std::fs::read_to_string(processes.dir.join("log.csv")).unwrap();
    assert!(header.starts_with("time [s],recorded.e_L [m],recorded.delta_f_recorded [rad]"));
}

#[test]
fn zero_order_hold_between_rows_and_the_last_row_held() {
    let dir = scratch("replay-hold");
    write(
        &dir,
        "slow.csv",
        "time [s],speed [km/h],flag\n0,36,a\n0.25,72,b\n0.5,108,c\n",
    );
    let path = write(
        &dir,
        "hold.toml",
        "[run]\nstop_time = 1.0\nstep_size = 0.1\nhosting = \"in-process\"\n\n\
         [components.recorded]\nkind = \"replay\"\nfile = \"slow.csv\"\noutputs = { v = \"speed\" }\n",
    );
    let r = run(&path, &[]);
    r.assert_ok();
    // Rows at 0, 0.25, 0.5 s in km/h, played in m/s at 0, 0.1, … 1.0 s.
    assert_eq!(
        r.log().column("recorded.v"),
        vec![10.0, 10.0, 10.0, 20.0, 20.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0]
    );
}

#[test]
fn malformed_recordings_are_config_errors_with_their_lines() {
    let dir = scratch("replay-errors");
    write(
        &dir,
        "bad.csv",
        "time [s],a [m],b [furlong]\n0,1,2\n0,2,3\n1,x,4\n2,3\n3,4,5\n",
    );
    let path = write(
        &dir,
        "bad.toml",
        "[run]\nstop_time = 1.0\n\n[components.recorded]\nkind = \"replay\"\nfile = \"bad.csv\"\noutputs = { a = \"a\" }\n",
    );
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let csv = dir
        .join("bad.csv")
        .canonicalize()
        .unwrap()
        .display()
        .to_string();
    for expected in [
        format!("{csv}:3: the time 0 s is not after the previous row's 0 s"),
        format!("{csv}:4: column 'a': 'x' is not a number"),
        format!("{csv}:5: 2 cells, the header has 3"),
    ] {
        assert!(stderr.contains(&expected), "no '{expected}' in:\n{stderr}");
    }
    assert!(
        stderr.contains("bad.toml:6:") && stderr.contains("key 'components.recorded.file'"),
        "{stderr}"
    );
    let missing = write(
        &dir,
        "missing.toml",
        "[run]\nstop_time = 1.0\n\n[components.recorded]\nkind = \"replay\"\nfile = \"bad.csv\"\noutputs = { b = \"b\", c = \"c\" }\n",
    );
    let output = orchestrator()
        .arg("check")
        .arg(&missing)
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr.contains("column 'b': unknown unit 'furlong'"),
        "{stderr}"
    );
    assert!(stderr.contains("no column 'c'"), "{stderr}");
}

#[test]
fn replaying_a_component_of_a_run_gives_its_outputs_byte_for_byte() {
    let recorded = run(&config("hw4_s1"), &[]);
    recorded.assert_ok();
    let dir = scratch("replay-rerun");
    for component in ["controller", "plant"] {
        let out = dir.join(component);
        let (code, stdout, stderr) = replay(&recorded.dir, component, &out);
        assert_eq!(code, Some(0), "{component}:\n{stdout}\n{stderr}");
        assert!(stdout.contains("identical  10001 rows"), "{stdout}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("replay.json")).unwrap())
                .unwrap();
        assert_eq!(report["identical"], true);
    }
    // A change to the controller (its gain K) shows at the first step it matters.
    let changed = dir.join("changed-run");
    let copy = |from: &Path, to: &Path| {
        std::fs::create_dir_all(to.join("components")).unwrap();
        for name in ["log.csv", "summary.json"] {
            std::fs::copy(from.join(name), to.join(name)).unwrap();
        }
        for entry in std::fs::read_dir(from.join("components"))
            .unwrap()
            .flatten()
        {
            std::fs::copy(entry.path(), to.join("components").join(entry.file_name())).unwrap();
        }
    };
    copy(&recorded.dir, &changed);
    let params = changed.join("components/controller.params.toml");
    let text = std::fs::read_to_string(&params).unwrap();
    assert!(text.contains("K = 2.0\n"), "{text}");
    std::fs::write(&params, text.replace("K = 2.0\n", "K = 2.5\n")).unwrap();
    let (code, stdout, stderr) = replay(&changed, "controller", &dir.join("changed"));
    assert_eq!(code, Some(EXIT_VERDICT), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("first difference at step 0 (t = 0 s): controller.M_z recorded"),
        "{stderr}"
    );
}

#[test]
fn a_log_without_the_inputs_cannot_be_replayed() {
    let recorded = run(
        &config("hw4_s1"),
        &["--in-process", "--set", "log.signals=[\"controller.*\"]"],
    );
    recorded.assert_ok();
    let (code, _, stderr) = replay(&recorded.dir, "controller", &scratch("replay-nolog"));
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("does not hold what fed 'controller': plant.beta (feeds controller.beta)"),
        "{stderr}"
    );
    let (code, _, stderr) = replay(&recorded.dir, "nobody", &scratch("replay-nobody"));
    assert_eq!(code, Some(2));
    assert!(stderr.contains("no component 'nobody'"), "{stderr}");
}
