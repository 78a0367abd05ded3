//! `[log] decimate` / `rate_hz` and `[log.groups.NAME]`: a decimated log keeps steps 0,
//! N, 2N, … of the full-rate log, row for row; verdicts are judged at full rate all the
//! same; each group is its own CSV and its own data group in log.mf4, which asammdf reads
//! (tests/python/mdf4_groups_check.py) with the variables' descriptions as channel
//! comments, the run's identity in the header and the enumerated signals as text.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::Bounded;
use common::{config, orchestrator, repo, scratch, write};

fn python() -> PathBuf {
    common::python::venv("python-venv-asammdf", "requirements-asammdf.txt", "asammdf")
        .unwrap_or_else(|e| panic!("asammdf is needed to read the MDF 4 logs:\n{e}"))
}

fn run_to(config: &Path, out: &Path) -> std::process::Output {
    orchestrator()
        .arg("run")
        .arg(config)
        .arg("--out")
        .arg(out)
        .bounded_output()
        .expect("orchestrator runs")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn a_decimated_run_keeps_every_nth_row_and_the_same_verdicts() {
    let dir = scratch("log-rates");
    let full = dir.join("full");
    let out = run_to(&config("hw5_speed"), &full);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 1 kHz steps: 100 Hz keeps every 10th step; the group every 100th.
    let cfg = write(
        &dir,
        "decimated.toml",
        &format!(
            "extends = \"{}\"\n[log]\nformat = [\"csv\", \"mf4\"]\nrate_hz = 100\n\
             [log.groups.slow]\nsignals = [\"plant.gear\", \"scc.mode\", \"plant.v\"]\ndecimate = 100\n",
            config("hw5_speed").display()
        ),
    );
    let decimated = dir.join("decimated");
    let out = run_to(&cfg, &decimated);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (s_full, s_dec) = (summary(&full), summary(&decimated));
    assert_eq!(
        s_full["verdicts"], s_dec["verdicts"],
        "verdicts judged at full rate"
    );
    assert!(s_full["verdicts"].as_array().is_some_and(|v| !v.is_empty()));
    assert_eq!(s_full["rows_logged"], s_dec["rows_logged"]);
    assert_eq!(s_dec["log_every"], 10);
    // The kept rows are the full log's, byte for byte: header, then steps 0, 10, 20, …
    let (all, kept) = (
        lines(&full.join("log.csv")),
        lines(&decimated.join("log.csv")),
    );
    assert_eq!(all[0], kept[0]);
    let expected: Vec<&String> = all[1..].iter().step_by(10).collect();
    assert_eq!(kept.len() - 1, expected.len());
    assert!(
        kept[1..].iter().zip(&expected).all(|(a, b)| a == *b),
        "rows differ"
    );
    assert_eq!(s_dec["log_rows"].as_u64(), Some(expected.len() as u64));
    // The group: its own signals, every 100th step, its own time column.
    let slow = lines(&decimated.join("log-slow.csv"));
    assert_eq!(
        slow[0],
        "time [s],plant.gear [1],scc.mode [1],plant.v [m/s]"
    );
    assert_eq!(slow.len() - 1, all[1..].iter().step_by(100).count());

    let out = Command::new(python())
        .arg(repo().join("tests/python/mdf4_groups_check.py"))
        .arg(&decimated)
        .args(["log.csv", "log-slow.csv"])
        .bounded_output()
        .expect("python starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "asammdf disagrees with the CSVs:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let p = &read["properties"];
    assert_eq!(p["scenario"], "decimated");
    assert_eq!(p["config_hash"], s_dec["config_hash"]);
    assert_eq!(p["bench_version"], env!("CARGO_PKG_VERSION"));
    assert!(p["commit"].as_str().is_some_and(|c| !c.is_empty()), "{p}");
    let groups = read["groups"].as_array().unwrap();
    assert_eq!(groups[0]["rows"].as_u64(), Some(expected.len() as u64));
    let slow_group = &groups[1];
    assert_eq!(
        slow_group["comments"]["plant.gear"],
        "engaged gear (1 = lowest)"
    );
    assert_eq!(
        slow_group["comments"]["scc.mode"],
        "upper level: 0 speed mode, 1 distance mode"
    );
    assert_eq!(groups[0]["comments"]["plant.v"], "speed (never below 0)");
    // Every gear and mode value logged reads as its name.
    for (signal, names) in [
        (
            "plant.gear",
            &["1st", "2nd", "3rd", "4th", "5th", "6th"][..],
        ),
        ("scc.mode", &["speed", "distance"][..]),
    ] {
        let texts = slow_group["texts"][signal].as_array().expect(signal);
        assert!(!texts.is_empty(), "{signal}");
        for pair in texts {
            let value = pair[0].as_f64().unwrap() as usize;
            let first = if signal == "plant.gear" { 1 } else { 0 };
            assert_eq!(pair[1], names[value - first], "{signal}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_log_rates_and_groups_are_config_errors() {
    let dir = scratch("log-rates-bad");
    for (body, says) in [
        (
            "[log]\nrate_hz = 300\n",
            "300 Hz does not divide the step rate 1000 Hz",
        ),
        ("[log]\ndecimate = 0\n", "must be at least 1"),
        (
            "[log]\ndecimate = 2\nrate_hz = 500\n",
            "give 'decimate' or 'rate_hz', not both",
        ),
        (
            "[log.groups.slow]\nsignals = []\n",
            "an empty group logs nothing",
        ),
        (
            "[log.groups.slow]\nsignals = [\"plant.nope\"]\n",
            "'plant.nope' matches no output",
        ),
        (
            "[log.groups.\"a/b\"]\nsignals = [\"plant.v\"]\n",
            "is not a file-safe word",
        ),
        (
            "[log.groups.slow]\nrate_hz = 10\n",
            "a log group needs 'signals'",
        ),
    ] {
        let cfg = write(
            &dir,
            "bad.toml",
            &format!("extends = \"{}\"\n{body}", config("hw5_speed").display()),
        );
        let out = run_to(&cfg, &dir.join("out"));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{body}: {stderr}");
        assert!(stderr.contains(says), "{body}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
