//! Replay: a recorded log played as a component (a controller against a recorded plant,
//! no plant), byte-identical whichever the hosting; malformed CSVs as config errors with
//! their file and line; `orchestrator replay` re-running one component of a finished run
//! and finding the first step where a change makes it differ.

mod common;

use std::path::Path;

use common::Bounded;
use common::{config, orchestrator, run, scratch, write, EXIT_VERDICT};

fn replay(run_dir: &Path, component: &str, out: &Path) -> (Option<i32>, String, String) {
    replay_with(run_dir, component, out, &[])
}

fn replay_with(
    run_dir: &Path,
    component: &str,
    out: &Path,
    extra: &[&str],
) -> (Option<i32>, String, String) {
    let output = orchestrator()
        .arg("replay")
        .arg(run_dir)
        .args(["--component", component])
        .arg("--out")
        .arg(out)
        .args(extra)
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

/// `replay.csv`'s rows: signal → (max |error|, RMS error, within tolerance).
fn error_table(out: &Path) -> Vec<(String, f64, f64, bool)> {
    let text = std::fs::read_to_string(out.join("replay.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("signal,unit,max_abs_error,rms_error,time_of_max [s],rows_outside,within_tolerance")
    );
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), 7, "{l}");
            let within = match cells[6] {
                "yes" => true,
                "no" => false,
                other => panic!("within_tolerance '{other}'"),
            };
            (
                cells[0].to_string(),
                cells[2].parse().unwrap(),
                cells[3].parse().unwrap(),
                within,
            )
        })
        .collect()
}

#[test]
fn a_changed_gain_is_measured_per_signal_and_judged_by_the_tolerance() {
    let recorded = run(&config("hw4_s1"), &["--in-process"]);
    recorded.assert_ok();
    let dir = scratch("replay-tolerance");
    // As recorded: every error 0, exit 0.
    let same = dir.join("same");
    let (code, stdout, stderr) = replay(&recorded.dir, "controller", &same);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    let table = error_table(&same);
    assert!(!table.is_empty());
    for (signal, max, rms, within) in &table {
        assert!(
            *max == 0.0 && *rms == 0.0 && *within,
            "{signal}: {max} {rms}"
        );
        assert!(stdout.contains(signal.as_str()), "{stdout}");
    }
    // K from 2 to 2.5 on the command line: the moment command differs, exit 4.
    let set = ["--set", "components.controller.K=2.5"];
    let changed = dir.join("changed");
    let (code, stdout, stderr) = replay_with(&recorded.dir, "controller", &changed, &set);
    assert_eq!(code, Some(EXIT_VERDICT), "{stdout}\n{stderr}");
    let table = error_table(&changed);
    let (_, max, rms, within) = table
        .iter()
        .find(|(s, ..)| s == "controller.M_z")
        .expect("controller.M_z compared");
    assert!(
        *max > 0.0 && *rms > 0.0 && *rms <= *max && !within,
        "{table:?}"
    );
    // K scales the moment only: the other outputs, fed the recorded plant, stay the same.
    let outside: Vec<&str> = table
        .iter()
        .filter(|(.., w)| !w)
        .map(|(s, ..)| s.as_str())
        .collect();
    assert_eq!(outside, ["controller.M_z"], "{table:?}");
    let row = stdout
        .lines()
        .find(|l| l.starts_with("controller.M_z "))
        .unwrap_or_else(|| panic!("no table row in:\n{stdout}"));
    assert!(row.ends_with(" no"), "{row}");
    let params =
        std::fs::read_to_string(changed.join("components/controller.params.toml")).unwrap();
    assert!(
        params.contains("K = 2.5\n"),
        "the re-run records the gain it ran with"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(changed.join("replay.json")).unwrap())
            .unwrap();
    assert_eq!(report["identical"], false);
    assert_eq!(report["within_tolerance"], false);
    assert_eq!(report["set"][0], "components.controller.K=2.5");
    // A tolerance above the largest error: within it, exit 0 (though not identical).
    let loose = format!("{},0", max * 1.01);
    let within_dir = dir.join("within");
    let (code, stdout, stderr) = replay_with(
        &recorded.dir,
        "controller",
        &within_dir,
        &[set[0], set[1], "--tolerance", &loose],
    );
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("though not identical"), "{stdout}");
    assert!(error_table(&within_dir).iter().all(|(.., w)| *w));
    // Just below it, in relative terms too: not within.
    let tight = format!("{},0", max * 0.99);
    let (code, ..) = replay_with(
        &recorded.dir,
        "controller",
        &dir.join("tight"),
        &[set[0], set[1], "--tolerance", &tight],
    );
    assert_eq!(code, Some(EXIT_VERDICT));
    // Mistakes are told before anything runs.
    for (extra, message) in [
        (
            ["--set", "components.controller.k=2.5"],
            "'controller' has no parameter 'k'",
        ),
        (
            ["--set", "components.plant.m=1000"],
            "a replay changes only the replayed component's parameters",
        ),
        (
            ["--set", "components.controller.K=\"big\""],
            "'K' must be a number in",
        ),
        (
            ["--tolerance", "0.1,x"],
            "--tolerance '0.1,x': 'x' is not a number",
        ),
        (["--tolerance", "-1"], "is not a finite number"),
    ] {
        let (code, _, stderr) =
            replay_with(&recorded.dir, "controller", &dir.join("refused"), &extra);
        assert_eq!(code, Some(2), "{extra:?}: {stderr}");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
    }
}
