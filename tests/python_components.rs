//! Components in another language: the HW4 sliding-mode controller written in Python
//! (examples/python/vsc_sliding_mode.py over iceoryx2's Python binding, pinned in
//! tests/python/requirements-iceoryx2.txt and installed by this test into
//! target/python-venv-iceoryx2) joins hw4_s1 and hw4_s2 as `kind = "external"` in place of
//! the Rust controller, and its logs must equal the Rust controller's byte for byte.
//!
//! Tolerance: none. The Python controller evaluates the same formulas as
//! controllers/src/sliding_mode.rs and plant/src/tire.rs in the same order of IEEE double
//! operations (the aligning-moment table is read and interpolated the same way, and
//! `math.atan` and Rust's `f64::atan` are the same C library's `atan`), so every output
//! agrees to the last bit, every step; the logs are byte-identical, and a difference is a
//! bug. Should a platform's libraries ever differ, the failure prints the worst
//! difference per signal.
//!
//! Also: `check-component` passes the Python controller and a built-in kind; a Python
//! component that dies, hangs, sends a sample with a bad CRC or of the wrong length, or
//! reports a failure is named in the error within the timeout, and the log keeps every
//! whole step (equal to the reference log's first rows); a program whose `--describe`
//! is wrong is refused when the config is loaded, with the file and the key.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use common::Bounded;
use common::{config, orchestrator, repo, scratch, write, Log, EXIT_VERDICT};

/// The virtual environment's `bin` folder, with `python3` and the iceoryx2 package.
fn venv_bin() -> PathBuf {
    static BIN: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let python = BIN
        .get_or_init(|| {
            common::python::venv(
                "python-venv-iceoryx2",
                "requirements-iceoryx2.txt",
                "iceoryx2's Python binding",
            )
        })
        .clone()
        .unwrap_or_else(|e| {
            panic!("iceoryx2's Python binding is needed to run the Python components and could not be set up:\n{e}")
        });
    python
        .parent()
        .expect("the venv's bin folder")
        .to_path_buf()
}

/// The orchestrator with the venv's `python3` first on `PATH`, as a user who activated it.
fn with_python() -> Command {
    let bin = venv_bin();
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut paths = vec![bin];
    paths.extend(std::env::split_paths(&path));
    let mut command = orchestrator();
    command.env("PATH", std::env::join_paths(paths).expect("PATH"));
    command
}

fn run_in(command: &mut Command, config: &Path, out: &Path, extra: &[&str]) -> Output {
    command
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs")
}

/// Fails unless the run completed: exit 0, or 4 when only verdicts failed (hw4_s1's
/// `beta_small` fails by design; the logs, from which the verdicts are judged, are
/// compared byte for byte).
fn assert_ok(output: &Output, what: &str) {
    assert!(
        matches!(output.status.code(), Some(0) | Some(EXIT_VERDICT)),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The worst difference of each signal between two logs of the same header.
fn worst_differences(a: &Log, b: &Log) -> String {
    let mut lines = Vec::new();
    for (i, name) in a.header.iter().enumerate() {
        let worst = a
            .rows
            .iter()
            .zip(&b.rows)
            .map(|(x, y)| (x[i] - y[i]).abs())
            .fold(0.0, f64::max);
        if worst > 0.0 {
            lines.push(format!("  {name}: {worst:e}"));
        }
    }
    lines.join("\n")
}

#[test]
fn the_python_controller_reproduces_the_rust_controller_byte_for_byte() {
    let cases: [(&str, &str, &[&str]); 4] = [
        ("python/hw4_s1_python", "hw4_s1", &[]),
        // The sources inside the orchestrator, the Python controller and the plant in
        // processes: the master publishes the sources' samples for them.
        (
            "python/hw4_s1_python",
            "hw4_s1",
            &[
                "--set",
                "components.driver.hosting=\"in-process\"",
                "--set",
                "components.road.hosting=\"in-process\"",
            ],
        ),
        ("python/hw4_s2_python", "hw4_s2", &[]),
        (
            "python/hw4_s1_python",
            "hw4_s1_linear",
            &[
                "--set",
                "components.controller.equivalent_control=\"linear\"",
            ],
        ),
    ];
    let dir = scratch("python-controller");
    for (i, (python_config, rust_config, extra)) in cases.into_iter().enumerate() {
        let py_out = dir.join(format!("{i}-{rust_config}-python"));
        let rs_out = dir.join(format!("{i}-{rust_config}-rust"));
        let py = run_in(&mut with_python(), &config(python_config), &py_out, extra);
        assert_ok(&py, python_config);
        let stdout = String::from_utf8_lossy(&py.stdout);
        assert!(
            stdout.contains("transport  datagram events (external component 'controller'"),
            "the summary says why the events are datagrams:\n{stdout}"
        );
        let rs = run_in(&mut orchestrator(), &config(rust_config), &rs_out, &[]);
        assert_ok(&rs, rust_config);
        let (py_log, rs_log) = (
            std::fs::read(py_out.join("log.csv")).expect("log"),
            std::fs::read(rs_out.join("log.csv")).expect("log"),
        );
        if py_log != rs_log {
            let (a, b) = (
                Log::read(&py_out.join("log.csv")),
                Log::read(&rs_out.join("log.csv")),
            );
            panic!(
                "{python_config} {extra:?}: the log differs from {rust_config}'s (headers equal: {}, rows {} and {}); worst differences:\n{}",
                a.header == b.header,
                a.rows.len(),
                b.rows.len(),
                worst_differences(&a, &b)
            );
        }
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(py_out.join("summary.json")).expect("summary"),
        )
        .expect("JSON");
        assert_eq!(summary["events"], "datagram");
        let controller = &summary["components"][3];
        assert_eq!(controller["kind"], "external vsc_sliding_mode", "{summary}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `controller.K` overridden to 6 from 2 s and released at 3 s, over `base`.
fn with_k_overridden(dir: &Path, name: &str, base: &str) -> PathBuf {
    write(
        dir,
        &format!("{name}.toml"),
        &format!(
            "extends = {:?}\n\n[[overrides]]\nat = 2.0\nsignal = \"controller.K\"\nvalue = 6.0\n\n[[overrides]]\nat = 3.0\nsignal = \"controller.K\"\nrelease = true\n",
            config(base).display().to_string()
        ),
    )
}

/// The Python controller declares K, Phi, rho and M_z_max tunable like the built-in: with
/// `controller.K` overridden from 2 s and released at 3 s, its log equals the built-in's
/// with the same override byte for byte (the tolerance of the test above: none), also
/// re-run from the recorded overrides.csv with the sources hosted in the orchestrator;
/// the log differs from the run without the override from 2 s on, and only there. A
/// value the controller refuses ends the run naming the component and the parameter,
/// and an input of a program, which the bench cannot reach into, is refused at load.
#[test]
fn the_python_controller_takes_an_override_of_its_gain_like_the_built_in() {
    let dir = scratch("python-tunable");
    let py_config = with_k_overridden(&dir, "python", "python/hw4_s1_python");
    let rs_config = with_k_overridden(&dir, "rust", "hw4_s1");
    let py_out = dir.join("python");
    let py = run_in(&mut with_python(), &py_config, &py_out, &[]);
    assert_ok(&py, "the Python controller with K overridden");
    let launch = std::fs::read_to_string(py_out.join("components/controller.launch.toml"))
        .expect("launch file");
    assert!(
        launch.contains("overrides = ") && launch.contains("overrides.live"),
        "the launch file names the live file:\n{launch}"
    );
    let rs_out = dir.join("rust");
    let rs = run_in(&mut orchestrator(), &rs_config, &rs_out, &[]);
    assert_ok(&rs, "the built-in controller with K overridden");
    let records = std::fs::read_to_string(py_out.join("overrides.csv")).expect("overrides.csv");
    assert_eq!(
        records,
        "step,time,signal,value,who\n2000,2,controller.K,6.0,scenario\n3000,3,controller.K,release,scenario\n"
    );
    let same = |a: &Path, b: &Path, what: &str| {
        let (x, y) = (
            std::fs::read(a.join("log.csv")).expect("log"),
            std::fs::read(b.join("log.csv")).expect("log"),
        );
        if x != y {
            let (a, b) = (Log::read(&a.join("log.csv")), Log::read(&b.join("log.csv")));
            panic!(
                "{what}: the logs differ (rows {} and {}); worst differences:\n{}",
                a.rows.len(),
                b.rows.len(),
                worst_differences(&a, &b)
            );
        }
    };
    same(&py_out, &rs_out, "Python and built-in, K overridden");
    // The same overrides from the recorded file, the sources in the orchestrator.
    let replay_out = dir.join("python-replayed");
    let recorded = py_out.join("overrides.csv");
    let replayed = run_in(
        &mut with_python(),
        &config("python/hw4_s1_python"),
        &replay_out,
        &[
            "--overrides",
            recorded.to_str().expect("UTF-8"),
            "--set",
            "components.driver.hosting=\"in-process\"",
            "--set",
            "components.road.hosting=\"in-process\"",
        ],
    );
    assert_ok(
        &replayed,
        "the Python controller re-run with the recorded overrides",
    );
    same(&py_out, &replay_out, "re-run from overrides.csv");
    // The override changed the log from its step on, and not before.
    let plain_out = dir.join("python-plain");
    let plain = run_in(
        &mut with_python(),
        &config("python/hw4_s1_python"),
        &plain_out,
        &[],
    );
    assert_ok(&plain, "the Python controller without overrides");
    let (overridden, plain) = (
        Log::read(&py_out.join("log.csv")),
        Log::read(&plain_out.join("log.csv")),
    );
    let first = overridden
        .column("controller.M_z")
        .iter()
        .zip(plain.column("controller.M_z"))
        .position(|(a, b)| a.to_bits() != b.to_bits())
        .expect("the override changed M_z");
    assert_eq!(first, 2000, "M_z changes at the override's step");
    // A value the controller refuses (s2 needs rho < 0), or one outside the range it
    // declares, ends the run at the override's step, naming the component and parameter.
    let refusals = [
        (
            "python/hw4_s2_python",
            "rho",
            "0.0",
            "at step 1000 (t = 1 s): component 'controller' failed: setting parameter rho = 0.0: surface s2 needs rho < 0",
        ),
        (
            "python/hw4_s1_python",
            "K",
            "20000.0",
            "at step 1000 (t = 1 s): component 'controller' failed: setting parameter K = 20000.0: parameter K = 20000.0 is outside its plausible range 0.0 to 10000.0",
        ),
    ];
    for (i, (base, signal, value, expected)) in refusals.into_iter().enumerate() {
        let refused = write(
            &dir,
            &format!("refused-{i}.toml"),
            &format!(
                "extends = {:?}\n\n[[overrides]]\nat = 1.0\nsignal = \"controller.{signal}\"\nvalue = {value}\n",
                config(base).display().to_string()
            ),
        );
        let out = dir.join(format!("refused-{i}"));
        let output = run_in(&mut with_python(), &refused, &out, &[]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !matches!(output.status.code(), Some(0) | Some(EXIT_VERDICT)),
            "{stderr}"
        );
        assert!(stderr.contains(expected), "{stderr}");
    }
    // Its inputs stay out of reach: refused when the config is loaded.
    let input = write(
        &dir,
        "input.toml",
        &format!(
            "extends = {:?}\n\n[[overrides]]\nat = 1.0\nsignal = \"controller.beta\"\nvalue = 0.0\n",
            config("python/hw4_s1_python").display().to_string()
        ),
    );
    let output = run_in(&mut with_python(), &input, &dir.join("input"), &[]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("only its tunable parameters can be overridden"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_component(args: &[&str]) -> Output {
    with_python()
        .arg("check-component")
        .args(args)
        .bounded_output()
        .expect("orchestrator runs")
}

/// `tunable`: the component declares tunable parameters, which the check sets.
fn assert_all_passed(output: &Output, what: &str, tunable: bool) {
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{what}:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for step in [
        "describe",
        "start",
        "handshake",
        "initialize",
        "step 0",
        "step 2",
        "last instant",
        "terminate",
        "bad CRC tick",
        "idle timeout",
    ] {
        assert!(
            stdout.contains(&format!("PASS  {step}")),
            "{what}: no pass for '{step}':\n{stdout}"
        );
    }
    assert_eq!(
        stdout.contains("PASS  tunables"),
        tunable,
        "{what}: the tunables check:\n{stdout}"
    );
    let passed = if tunable { 12 } else { 11 };
    assert!(
        stdout.contains(&format!("{passed} passed, 0 failed")),
        "{what}:\n{stdout}"
    );
}

#[test]
fn check_component_passes_the_python_controller_and_built_in_kinds() {
    let python = check_component(&[
        "--config",
        "configs/python/hw4_s1_python.toml",
        "--component",
        "controller",
    ]);
    assert_all_passed(&python, "the Python controller from its config", true);
    let settings = [
        "--set",
        "m=2450",
        "--set",
        "I_z=4331.6",
        "--set",
        "L=2.85",
        "--set",
        "l_f=1.07",
        "--set",
        "C_f=73305",
        "--set",
        "C_r=58850",
        "--set",
        "sat_table=\"configs/sat_table.csv\"",
        "--set",
        "v_x_kph=100",
        "--set",
        "start.delta_f=0.1",
        "--set",
        "start.mu=0.85",
        "--set",
        "start.gamma=0.3",
    ];
    let mut args: Vec<&str> = settings.to_vec();
    args.extend(["--", "python3", "examples/python/vsc_sliding_mode.py"]);
    let python = check_component(&args);
    assert_all_passed(&python, "the Python controller from its command", true);
    // The same inputs give the Rust controller's outputs.
    let mut args: Vec<&str> = vec!["--kind", "sliding_mode_yaw"];
    args.extend(settings);
    let rust = check_component(&args);
    assert_all_passed(&rust, "sliding_mode_yaw", true);
    let step0 = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .find(|l| l.starts_with("PASS  step 0"))
            .map(|l| l.split(" -> ").nth(1).unwrap_or_default().to_string())
            .unwrap_or_default()
    };
    assert!(
        step0(&python).contains("M_z = -4539."),
        "{}",
        step0(&python)
    );
    assert_eq!(step0(&python), step0(&rust));
    // A continuous kind: it must not step at the last instant.
    let plant = check_component(&["--config", "configs/hw4_s1.toml", "--component", "plant"]);
    assert_all_passed(&plant, "nonlinear_bicycle", false);
    assert!(String::from_utf8_lossy(&plant.stdout).contains("nothing published"));
}

#[test]
fn check_component_fails_a_component_that_breaks_the_protocol() {
    // A Python component that publishes its step 1 one value short.
    let dir = scratch("check-broken");
    let broken = write(
        &dir,
        "broken.toml",
        &misbehaving_config("wrong_length", 1, 2.0),
    );
    let output = check_component(&[
        "--config",
        broken.to_str().expect("UTF-8"),
        "--component",
        "controller",
        "--timeout",
        "2",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL  step 1") && stdout.contains("4 values where 5 outputs are declared"),
        "{stdout}"
    );
    assert!(stdout.contains("PASS  step 0"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A config of hw4_s1 whose controller is the misbehaving Python component.
fn misbehaving_config(fault: &str, at_step: u64, stop_time: f64) -> String {
    let repo = repo();
    format!(
        "extends = \"{}\"\n[run]\nstop_time = {stop_time}\nstep_timeout = 0.5\n\
         [components.controller]\nkind = \"external\"\n\
         command = [\"python3\", \"{}\"]\nparameters_from = \"plant\"\nsurface = \"s1\"\n\
         fault = \"{fault}\"\nat_step = {at_step}\n",
        repo.join("configs/base/hw4_stability_control.toml")
            .display(),
        repo.join("tests/python/misbehaving_component.py").display(),
    )
}

/// The seconds of `… no answer to its Step within 0.502 s …`.
fn waited_seconds(stderr: &str) -> Option<f64> {
    let rest = stderr.split("no answer to its Step within ").nth(1)?;
    rest.split(' ').next()?.parse().ok()
}

/// A Python component that asks to end the simulation after its step 500 (at 0.5 s):
/// the run ends there, completed (exit 0), its log the first rows of the full run's, in
/// its own process and with the sources hosted in the orchestrator alike.
#[test]
fn a_python_component_that_asks_to_end_ends_the_run_cleanly() {
    const AT: usize = 500;
    let dir = scratch("python-ends");
    let reference = dir.join("reference");
    let rs = run_in(&mut orchestrator(), &config("hw4_s1"), &reference, &[]);
    assert!(rs.status.code() == Some(0) || rs.status.code() == Some(4));
    let reference = std::fs::read_to_string(reference.join("log.csv")).expect("log");
    // The header and the rows of steps 0 … AT.
    let prefix: String = reference.split_inclusive('\n').take(AT + 2).collect();
    let mut text = misbehaving_config("end", AT as u64, 10.0);
    // Verdicts over the whole 10 s have no data after 0.5 s: not what this checks.
    for verdict in [
        "beta_small",
        "in_boundary_layer",
        "tracks_gamma_des",
        "yaw_moment_limit",
    ] {
        text.push_str(&format!("[verdicts.{verdict}]\nenabled = false\n"));
    }
    let path = write(&dir, "ends.toml", &text);
    let hosted = [
        "--set",
        "components.driver.hosting=\"in-process\"",
        "--set",
        "components.road.hosting=\"in-process\"",
    ];
    for (i, extra) in [&[][..], &hosted[..]].into_iter().enumerate() {
        let out = dir.join(format!("ends-{i}"));
        let output = run_in(&mut with_python(), &path, &out, extra);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(0), "{extra:?}: {stderr}");
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("summary.json")).expect("summary"),
        )
        .expect("JSON");
        assert_eq!(summary["status"], "completed", "{summary}");
        assert_eq!(summary["ended_by"]["component"], "controller", "{summary}");
        assert_eq!(summary["ended_by"]["time_s"], 0.5, "{summary}");
        assert_eq!(
            summary["ended_by"]["reason"], "the test sequence is over at step 500",
            "{summary}"
        );
        assert_eq!(summary["rows_logged"], AT + 1, "{summary}");
        let log = std::fs::read_to_string(out.join("log.csv")).expect("log");
        assert!(
            log == prefix,
            "{extra:?}: the log is not the full run's first rows"
        );
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            stdout.contains("ended      by component 'controller' at t = 0.5 s"),
            "{stdout}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_misbehaving_python_component_is_named_and_the_log_keeps_every_whole_step() {
    const AT: usize = 500;
    let dir = scratch("misbehaving");
    let reference = dir.join("reference");
    let rs = run_in(
        &mut orchestrator(),
        &config("hw4_s1"),
        &reference,
        &["--in-process"],
    );
    assert_ok(&rs, "hw4_s1");
    let reference = std::fs::read_to_string(reference.join("log.csv")).expect("log");
    // The header and the rows of steps 0 … AT − 1.
    let prefix: String = reference.split_inclusive('\n').take(AT + 1).collect();
    let cases = [
        (
            "die",
            "died",
            "exited with code 9; its stderr ends: misbehaving: dying on purpose at step 500",
        ),
        (
            "hang",
            "timed out",
            "waiting for something that did not come",
        ),
        ("spin", "timed out", "busy, not waiting"),
        (
            "bad_crc",
            "lost its connection",
            "integrity check failed on 'controller/out': sample for instant 500: CRC",
        ),
        (
            "wrong_length",
            "lost its connection",
            "protocol error on 'controller/out': 4 values where 5 outputs are declared",
        ),
        ("error", "failed", "failing on purpose at step 500"),
    ];
    for (fault, what, detail) in cases {
        let path = write(
            &dir,
            &format!("{fault}.toml"),
            &misbehaving_config(fault, AT as u64, 2.0),
        );
        let out = dir.join(format!("out-{fault}"));
        // A busy loop is named at its timeout even while the machine is loaded: two CPU
        // hogs, one per core, while it spins.
        let hogs = (fault == "spin").then(|| common::CpuHogs::start(2));
        let output = run_in(&mut with_python(), &path, &out, &[]);
        drop(hogs);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{fault}: {stderr}");
        assert!(
            stderr.contains(&format!(
                "at step {AT} (t = 0.5 s): component 'controller' {what}: "
            )) && stderr.contains(detail),
            "{fault}: {stderr}"
        );
        if what == "timed out" {
            // Named within the step timeout (0.5 s) + 1 s, by the orchestrator's clock
            // (its message says how long it waited), however loaded the machine is.
            let waited = waited_seconds(&stderr)
                .unwrap_or_else(|| panic!("{fault}: no waited time in {stderr}"));
            assert!(
                (0.5..1.5).contains(&waited),
                "{fault}: named after {waited} s"
            );
        }
        let log = std::fs::read_to_string(out.join("log.csv")).expect("log");
        assert!(
            log == prefix,
            "{fault}: the log is not the reference's first {AT} steps ({} lines)",
            log.lines().count()
        );
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("summary.json")).expect("summary"),
        )
        .expect("JSON");
        assert_eq!(summary["status"], "failed", "{fault}");
        assert_eq!(summary["rows_logged"], AT, "{fault}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_program_that_describes_itself_wrongly_is_refused_at_load() {
    let dir = scratch("bad-describe");
    let cases = [
        ("print('not json')", "printed no valid description".to_string()),
        ("import sys; print('broken', file=sys.stderr); sys.exit(4)", "exited with code 4; its stderr ends: broken".to_string()),
        (
            "import json; print(json.dumps({'protocol': 1, 'kind': 'x', 'role': 'controller', 'timing': 'discrete', 'variables': []}))",
            format!(
                "it speaks protocol 1, this orchestrator {}",
                transport::samples::PROTOCOL_VERSION
            ),
        ),
    ];
    for (i, (program, expected)) in cases.iter().enumerate() {
        let text = format!(
            "extends = \"{}\"\n[components.controller]\nkind = \"external\"\ncommand = [\"python3\", \"-c\", {}]\nparameters_from = \"plant\"\n",
            repo().join("configs/base/hw4_stability_control.toml").display(),
            toml_string(program)
        );
        let path = write(&dir, &format!("bad{i}.toml"), &text);
        let output = orchestrator()
            .arg("check")
            .arg(&path)
            .bounded_output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("bad{i}.toml:4:"))
                && stderr.contains("components.controller.command")
                && stderr.contains(expected.as_str()),
            "{program}: {stderr}"
        );
    }
    // An external component does not run in-process, and says so.
    let out = dir.join("in-process");
    let output = run_in(
        &mut with_python(),
        &config("python/hw4_s1_python"),
        &out,
        &["--in-process"],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("runs only under process hosting"),
        "{stderr}"
    );
    // Nor can its own table ask for it: refused by the check, at the key.
    let output = with_python()
        .arg("check")
        .arg(config("python/hw4_s1_python"))
        .args(["--set", "components.controller.hosting=\"in-process\""])
        .bounded_output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("components.controller.hosting")
            && stderr.contains("runs only in a process of its own"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn toml_string(text: &str) -> String {
    toml::Value::String(text.to_string()).to_string()
}

#[test]
fn describe_shows_an_external_component() {
    let output = with_python()
        .args(["describe", "--external", "--", "python3"])
        .arg(repo().join("examples/python/vsc_sliding_mode.py"))
        .bounded_output()
        .expect("runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}");
    assert!(
        stdout.starts_with("vsc_sliding_mode (controller, Discrete):"),
        "{stdout}"
    );
    assert!(stdout.contains("  fingerprint 0x"), "{stdout}");
    // The same variables, in the same order and units, as the Rust controller's, less its
    // calculated parameter.
    let rust = orchestrator()
        .args(["describe", "sliding_mode_yaw"])
        .bounded_output()
        .expect("runs");
    let columns = |text: &str| -> Vec<String> {
        text.lines()
            .skip(1)
            .filter(|l| !l.contains("calculated parameter") && !l.contains("fingerprint"))
            .map(|l| l.split_whitespace().take(4).collect::<Vec<_>>().join(" "))
            .collect()
    };
    assert_eq!(
        columns(&stdout),
        columns(&String::from_utf8_lossy(&rust.stdout))
    );
}
