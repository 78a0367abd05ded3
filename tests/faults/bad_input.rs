//! Bad input, from outside testers: each is a config error (exit 2, file:line:key, nothing
//! started), never a panic, a hang or a quadratic wait. A data file that is a FIFO or a
//! device is named as such without being opened; a file that is not a CSV file is not
//! quoted; 100 000 duplicate connections are refused in well under a second.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::common::*;
use crate::support::*;

/// The longest a refusal may take before the test calls it hung: generous for a machine
/// at load 10, and far below a read blocked on a FIFO (forever) or the quadratic
/// validation that took a minute for 100 000 connections.
const REFUSAL_BOUND: Duration = Duration::from_secs(30);
/// A refusal of 100 000 entries is linear: 0.2 s here; the quadratic code took 35 to
/// 112 s. Room for a machine at load 10.
const LINEAR_BOUND: Duration = Duration::from_secs(20);

/// A scenario each case changes one thing in: the plant's `{plant}` lines, the steering
/// source as is.
const SCENARIO: &str = r#"connections = ["driver.delta_f -> plant.delta_f"]

[run]
stop_time = 1.0

[components.plant]
{plant}
m = 1723.8
I_z = 4175
L = 2.7
l_f = 1.24
C_f = 67248
C_r = 53248
v_x_kph = 50

[components.driver]
kind = "steering_maneuver"
form = "constant"
initial_deg = 1.0
"#;

fn scenario(dir: &Path, name: &str, plant: &str) -> PathBuf {
    write(dir, name, &SCENARIO.replace("{plant}", plant))
}

/// The HW3 plant reading its tire table from `file`.
fn with_tire_table(dir: &Path, file: &str) -> PathBuf {
    let plant = format!("kind = \"nonlinear_bicycle\"\nsat_table = {file:?}\nstart.mu = 0.9");
    scenario(dir, "tire_table.toml", &plant)
}

/// A replay source playing column `a` of `file`.
fn with_recording(dir: &Path, file: &str) -> PathBuf {
    let text = format!(
        "[run]\nstop_time = 1.0\n\n[components.recorded]\nkind = \"replay\"\nfile = {file:?}\noutputs = {{ a = \"a\" }}\n"
    );
    write(dir, "recording.toml", &text)
}

fn check(config: &Path, what: &str) -> Finished {
    let mut command = orchestrator();
    command.arg("check").arg(config);
    finish_within(command, REFUSAL_BOUND, &format!("check of {what}"))
}

/// Runs `config` with `extra` flags: refused with exit 2 and no run folder.
fn refused_run(config: &Path, extra: &[&str], what: &str) -> Finished {
    let out = config.with_file_name("run");
    let mut command = orchestrator();
    command.arg(config).arg("--out").arg(&out).args(extra);
    let finished = finish_within(command, REFUSAL_BOUND, &format!("a run of {what}"));
    assert_eq!(finished.code, Some(2), "{what}: {}", finished.stderr);
    assert!(!out.exists(), "{what}: a refused run left a folder");
    finished
}

/// `(path, line)`: where an error must point.
fn at(config: &Path, needle: &str) -> String {
    let text = std::fs::read_to_string(config).expect("the config");
    let line = text
        .lines()
        .position(|l| l.contains(needle))
        .expect("the needle is in the config")
        + 1;
    format!("{}:{line}:", config.display())
}

fn assert_error(finished: &Finished, at: &str, key: &str, message: &str) {
    assert_eq!(finished.code, Some(2), "{}", finished.stderr);
    let found = finished
        .stderr
        .lines()
        .any(|l| l.contains(at) && l.contains(&format!("key '{key}'")) && l.contains(message));
    assert!(
        found,
        "expected '{at}' key '{key}' '{message}' in:\n{}",
        finished.stderr
    );
}

fn mkfifo(path: &Path) {
    nix::unistd::mkfifo(
        path,
        nix::sys::stat::Mode::S_IRUSR | nix::sys::stat::Mode::S_IWUSR,
    )
    .expect("mkfifo");
}

/// Opening a FIFO for reading blocks until a writer comes: the file is told for what it
/// is without being opened, by `check` and by a run, as a tire table and as a recording.
#[test]
fn a_fifo_or_a_device_as_a_data_file_is_named_and_never_opened() {
    let dir = scratch("bad-input-fifo");
    mkfifo(&dir.join("table.csv"));
    for (file, what) in [
        ("table.csv", "is a FIFO (named pipe), not a regular file"),
        ("/dev/zero", "is a character device, not a regular file"),
    ] {
        for config in [with_tire_table(&dir, file), with_recording(&dir, file)] {
            let key = if config.ends_with("tire_table.toml") {
                "components.plant.sat_table"
            } else {
                "components.recorded.file"
            };
            let finished = check(&config, file);
            assert_error(&finished, &at(&config, file), key, what);
            let finished = refused_run(&config, &[], file);
            assert!(finished.stderr.contains(what), "{}", finished.stderr);
        }
    }
}

/// A path to a secret gets an error that says what is wrong and quotes none of it: a
/// password file is "not a CSV file", an environment (NUL-separated) is binary, and a
/// long cell of a real CSV is counted, not shown.
#[test]
fn a_secret_named_as_a_data_file_is_never_echoed() {
    const SECRET: &str = "c2VjcmV0LXBhc3N3b3JkLWhhc2g";
    let dir = scratch("bad-input-secret");
    let files = [
        (
            "shadow",
            format!("root:$6$salt${SECRET}:19000:0:99999:7:::\nuser:*:19000:0:99999:7:::\n"),
            "is not a CSV file: its first line is not a header of names",
        ),
        (
            "environ",
            format!("HOME=/root\0API_TOKEN={SECRET}\0PATH=/bin\0"),
            "is binary (it holds NUL bytes), not text",
        ),
        (
            "token.csv",
            format!("time [s],a [m]\n0,{SECRET}\n"),
            "<27 characters> is not a number",
        ),
    ];
    for (name, contents, message) in files {
        std::fs::write(dir.join(name), contents).unwrap();
        let configs = [with_recording(&dir, name), with_tire_table(&dir, name)];
        for config in configs {
            let finished = check(&config, name);
            assert_eq!(finished.code, Some(2), "{name}: {}", finished.stderr);
            for leaked in [SECRET, &SECRET[..8], "$6$salt", "API_TOKEN", "HOME="] {
                assert!(
                    !finished.stderr.contains(leaked),
                    "{name}: '{leaked}' is echoed:\n{}",
                    finished.stderr
                );
            }
            // A CSV file, but not a tire table: refused before its cells are read.
            let message = match (name, config.ends_with("tire_table.toml")) {
                ("token.csv", true) => "the header must start with 'alpha_deg'",
                _ => message,
            };
            assert!(
                finished.stderr.contains(message),
                "{name}: no '{message}' in:\n{}",
                finished.stderr
            );
        }
    }
}

/// Validation is linear: 100 000 duplicate connections, and as many log patterns that
/// match nothing, are refused in well under a second (they took 112 s and 94 s), with
/// the first errors shown and the rest counted; a base and a file of 60 000 keys each
/// merge as fast.
#[test]
fn a_hundred_thousand_mistakes_are_refused_fast() {
    let _machine = crate::support::timed();
    let dir = scratch("bad-input-many");
    let plant = "kind = \"linear_bicycle\"";
    let base = SCENARIO.replace("{plant}", plant);
    let duplicates: String = (0..100_000)
        .map(|_| "\"driver.delta_f -> plant.delta_f\",\n")
        .collect();
    let connections = base.replacen(
        "connections = [\"driver.delta_f -> plant.delta_f\"]",
        &format!("connections = [\n{duplicates}]"),
        1,
    );
    let patterns: String = (0..100_000).map(|i| format!("\"plant.x{i}\",\n")).collect();
    let signals = format!("{base}\n[log]\nsignals = [\n{patterns}]\n");
    for (name, text, message, more) in [
        (
            "connections.toml",
            connections,
            "input plant.delta_f is connected twice",
            "... and 99949 more errors",
        ),
        (
            "signals.toml",
            signals,
            "'plant.x0' matches no output",
            "... and 99950 more errors",
        ),
    ] {
        let config = write(&dir, name, &text);
        let finished = check(&config, name);
        assert_eq!(finished.code, Some(2), "{name}: {}", finished.stderr);
        assert!(
            finished.stderr.contains(message) && finished.stderr.contains(more),
            "{name}: {}",
            finished.stderr
        );
        assert!(
            finished.took < LINEAR_BOUND,
            "{name}: refused in {:?}",
            finished.took
        );
    }
    // A base and a file extending it, 60 000 keys of one table each: merged linearly
    // (it took 35 s), then refused for the keys it does not know.
    let keys =
        |prefix: &str| -> String { (0..60_000).map(|i| format!("{prefix}{i} = 1\n")).collect() };
    write(
        &dir,
        "base.toml",
        &format!("{base}\n[extra]\n{}", keys("a")),
    );
    let top = write(
        &dir,
        "top.toml",
        &format!("extends = \"base.toml\"\n\n[extra]\n{}", keys("b")),
    );
    let finished = check(&top, "a merge of 60 000 keys");
    assert_eq!(finished.code, Some(2), "{}", finished.stderr);
    assert!(
        finished.stderr.contains("key 'extra': unknown key"),
        "{}",
        finished.stderr
    );
    assert!(
        finished.took < LINEAR_BOUND,
        "the merge took {:?}",
        finished.took
    );
}

/// `components = {}` runs nothing: refused like a missing table, by `check` and a run.
#[test]
fn a_scenario_without_components_starts_nothing() {
    let dir = scratch("bad-input-no-components");
    let config = write(
        &dir,
        "empty.toml",
        "components = {}\n\n[run]\nstop_time = 1.0\n",
    );
    let finished = refused_run(&config, &[], "a scenario without components");
    assert_error(
        &finished,
        &at(&config, "components = {}"),
        "components",
        "has no component",
    );
    assert_eq!(check(&config, "empty.toml").code, Some(2));
}

/// `check` refuses a wrong `run.hosting`; `--in-process`, which replaces it, does not
/// make the config valid: the run is refused the same way, pointing at the config's line.
#[test]
fn in_process_does_not_hide_a_wrong_hosting() {
    let dir = scratch("bad-input-hosting");
    let text = SCENARIO
        .replace("{plant}", "kind = \"linear_bicycle\"")
        .replace(
            "stop_time = 1.0",
            "stop_time = 1.0\nhosting = \"in-proces\"",
        );
    let config = write(&dir, "hosting.toml", &text);
    let place = at(&config, "in-proces");
    let message = "unknown hosting 'in-proces'; expected 'processes' or 'in-process'";
    assert_error(
        &check(&config, "a wrong hosting"),
        &place,
        "run.hosting",
        message,
    );
    let finished = refused_run(&config, &["--in-process"], "a wrong hosting --in-process");
    assert_error(&finished, &place, "run.hosting", message);
    assert!(
        finished.stderr.contains("which --in-process replaces"),
        "{}",
        finished.stderr
    );
}

/// 1e8 RK4 sub-steps a step kept an in-process run busy for minutes a step; a count
/// beyond the bound is refused before anything runs.
#[test]
fn an_absurd_substep_count_is_refused_before_the_run() {
    let dir = scratch("bad-input-substeps");
    let config = scenario(
        &dir,
        "substeps.toml",
        "kind = \"linear_bicycle\"\nsubsteps = 100000000",
    );
    let finished = refused_run(&config, &["--in-process"], "1e8 substeps");
    assert_error(
        &finished,
        &at(&config, "substeps"),
        "components.plant.substeps",
        "substeps = 100000000 is outside its plausible range 1 to 10000",
    );
}
