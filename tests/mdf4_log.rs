//! `[log] format = ["csv", "mf4"]` and `run --log-format csv,mf4`: an ASAM MDF 4 copy of
//! the log, `log.mf4`, beside `log.csv`. asammdf (pinned in
//! tests/python/requirements-asammdf.txt, installed by this test into
//! target/python-venv-asammdf) reads it back without a warning, and every channel, its
//! unit and the time channel equal the CSV's bit for bit (tests/python/mdf4_check.py).
//! The CSV is the same bytes as without the MDF copy.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::Bounded;
use common::{config, orchestrator, repo, scratch, write};

/// The virtual environment with asammdf; without PyPI this fails the test, saying so.
fn python() -> PathBuf {
    static PYTHON: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    PYTHON
        .get_or_init(|| {
            common::python::venv("python-venv-asammdf", "requirements-asammdf.txt", "asammdf")
        })
        .clone()
        .unwrap_or_else(|e| {
            panic!("asammdf is needed to read the MDF 4 logs and could not be set up:\n{e}")
        })
}

fn check_with_asammdf(run_dir: &Path) {
    let out = Command::new(python())
        .arg(repo().join("tests/python/mdf4_check.py"))
        .arg(run_dir)
        .bounded_output()
        .expect("python starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "asammdf disagrees with log.csv in {}:\n{stdout}\n{}",
        run_dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.trim_end().ends_with("ok"), "{stdout}");
}

fn run_to(config: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    orchestrator()
        .arg("run")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs")
}

#[test]
fn the_mdf4_log_equals_the_csv_channel_by_channel() {
    let dir = scratch("mdf4");
    // From the config: HW1's step steer, every output logged.
    let cfg = write(
        &dir,
        "step.toml",
        &format!(
            "extends = \"{}\"\n[log]\nformat = [\"csv\", \"mf4\"]\n",
            config("hw1_step_50kph").display()
        ),
    );
    let with = dir.join("with");
    let out = run_to(&cfg, &with, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(with.join("log.mf4").is_file());
    check_with_asammdf(&with);
    // The CSV is the contract: the same bytes as a run without the MDF copy.
    let without = dir.join("without");
    let out = run_to(&config("hw1_step_50kph"), &without, &[]);
    assert!(out.status.success());
    assert!(!without.join("log.mf4").exists(), "mf4 only when asked for");
    assert!(
        std::fs::read(with.join("log.csv")).unwrap()
            == std::fs::read(without.join("log.csv")).unwrap(),
        "log.csv changed"
    );
    // From the command line, on HW5's cruise control (gear, %, MPa-range pressures).
    let flagged = dir.join("flagged");
    let out = run_to(&config("hw5_speed"), &flagged, &["--log-format", "csv,mf4"]);
    assert!(
        out.status.code().is_some(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        flagged.join("log.mf4").is_file(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    check_with_asammdf(&flagged);
}

#[test]
fn an_unknown_log_format_is_a_config_error() {
    let dir = scratch("mdf4-bad");
    let cfg = write(
        &dir,
        "bad.toml",
        &format!(
            "extends = \"{}\"\n[log]\nformat = [\"csv\", \"mdf3\"]\n",
            config("hw1_step_50kph").display()
        ),
    );
    let out = run_to(&cfg, &dir.join("out"), &[]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.toml:3:18: key 'log.format[1]': unknown log format 'mdf3'"),
        "{stderr}"
    );
    let out = run_to(
        &config("hw1_step_50kph"),
        &dir.join("out2"),
        &["--log-format", "csv,xlsx"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("unknown log format 'xlsx'"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Peak resident memory [kB] of `orchestrator ARGS…`, measured by Python's
/// `getrusage(RUSAGE_CHILDREN)` around the one child.
fn peak_kb(args: &[&str]) -> u64 {
    let script = "import resource, subprocess, sys\n\
                  subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)\n\
                  print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n";
    let out = Command::new("python3")
        .current_dir(repo())
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .args(args)
        .bounded_output()
        .expect("python3 starts");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("a number")
}

#[test]
fn a_million_rows_stream_in_bounded_memory() {
    let dir = scratch("mdf4-long");
    let run = |formats: &str, out: &Path| {
        let out = out.to_str().unwrap_or("").to_string();
        peak_kb(&[
            "run",
            "configs/hw1_step_50kph.toml",
            "--set",
            "run.stop_time=1000",
            "--in-process",
            "--log-format",
            formats,
            "--out",
            &out,
            "-q",
        ])
    };
    let csv_only = run("csv", &dir.join("csv"));
    let with_mf4 = run("csv,mf4", &dir.join("mf4"));
    // 1 000 001 records of 11 channels: 88 MB of MDF, written with no more memory than
    // the run itself needs (a few MB of slack for the buffers).
    let size = std::fs::metadata(dir.join("mf4/log.mf4")).unwrap().len();
    assert!(size > 1_000_001 * 11 * 8, "{size} bytes");
    assert!(
        with_mf4 < csv_only + 8 * 1024,
        "peak memory {with_mf4} kB with log.mf4, {csv_only} kB without"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
