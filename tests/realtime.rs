//! Real-time pacing: it never changes a result (the log of a paced run is the golden one,
//! under every overrun policy), it reports the way a rig does, it takes the real-time
//! privileges Linux permits and says plainly, once, when it cannot. Timing figures are
//! read for their presence and consistency, never compared with a target.

mod common;

use std::process::Command;

use common::Bounded;
use common::{config, orchestrator, run, scratch, write, Run};
use sha2::{Digest, Sha256};

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn golden_hash(name: &str) -> String {
    let text = std::fs::read_to_string(common::repo().join("tests/golden/logs.sha256"))
        .expect("tests/golden/logs.sha256");
    text.lines()
        .find_map(|l| {
            let (hash, n) = l.split_once("  ")?;
            (n.trim() == name).then(|| hash.to_string())
        })
        .unwrap_or_else(|| panic!("no golden hash for {name}"))
}

fn realtime(run: &Run) -> serde_json::Value {
    run.summary()["realtime"].clone()
}

/// Whether this process is root with CAP_SYS_NICE (as in the development VM).
fn privileged() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("CapEff:"))
                .and_then(|v| u64::from_str_radix(v.trim(), 16).ok())
        })
        .is_some_and(|caps| caps & (1 << 23) != 0)
}

/// A run at SCHED_FIFO owns its CPU: a chain at priority 40 on CPU 0 (or the spinners
/// below) leaves nothing of it to a run beside it, which then times out. So the tests of
/// this file that take real-time priority hold the CPUs alone, the others share them: a
/// lock file of the machine, so that it holds across the threads of this binary and
/// across two runs of the suite on one machine.
struct CpuLock(#[allow(dead_code)] nix::fcntl::Flock<std::fs::File>);

fn cpu_lock(exclusive: bool) -> CpuLock {
    use nix::fcntl::{Flock, FlockArg};
    let path = std::env::temp_dir().join("simbench-tests-realtime.lock");
    let how = if exclusive {
        FlockArg::LockExclusiveNonblock
    } else {
        FlockArg::LockSharedNonblock
    };
    let started = std::time::Instant::now();
    loop {
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .or_else(|_| std::fs::File::open(&path))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        match Flock::lock(file, how) {
            Ok(lock) => return CpuLock(lock),
            Err((_, nix::errno::Errno::EWOULDBLOCK)) => {}
            Err((_, e)) => panic!("flock {}: {e}", path.display()),
        }
        assert!(
            started.elapsed().as_secs() < 900,
            "waited 15 min for {} (held by another real-time test on this machine)",
            path.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn holding_the_cpus() -> CpuLock {
    cpu_lock(true)
}

fn sharing_the_cpus() -> CpuLock {
    cpu_lock(false)
}

fn have(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .bounded_output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn a_paced_log_is_the_golden_log_under_every_overrun_policy() {
    let _cpus = sharing_the_cpus();
    // hw4_s1 at ten times real time: 100 us per step, so steps overrun and each policy's
    // rule is exercised.
    let name = config("hw4_s1");
    let golden = golden_hash("hw4_s1");
    for (policy, extra) in [
        ("warn", None),
        ("skip", None),
        ("warn", Some("--in-process")),
    ] {
        let mut args = vec!["--realtime=10", "--overrun", policy, "-q"];
        args.extend(extra);
        let paced = run(&name, &args);
        paced.assert_ok();
        assert_eq!(
            sha256(&paced.log_bytes()),
            golden,
            "overrun = {policy} {extra:?} changed the log"
        );
        assert_eq!(realtime(&paced)["overrun"], policy);
    }
    // Abort stops at the first miss: the log is then the golden run's first rows.
    let aborted = run(&name, &["--realtime=10", "--overrun", "abort", "-q"]);
    let unpaced = run(&name, &["-q"]);
    unpaced.assert_ok();
    if aborted.code() == Some(1) {
        assert!(
            aborted.stderr().contains("after its real-time deadline"),
            "{}",
            aborted.stderr()
        );
        let log = aborted.log_bytes();
        assert!(unpaced.log_bytes().starts_with(&log) && !log.is_empty());
    } else {
        aborted.assert_ok();
        assert_eq!(sha256(&aborted.log_bytes()), golden);
    }
}

#[test]
fn skip_gives_the_lost_time_up_and_warn_makes_it_up() {
    let _cpus = sharing_the_cpus();
    // A microsecond per step: every step overruns.
    let name = config("hw1_step_50kph");
    let base = ["--realtime=1000", "--set", "run.stop_time=0.5", "-q"];
    let unpaced = run(&name, &["--set", "run.stop_time=0.5", "-q"]);
    let mut logs = Vec::new();
    for policy in ["skip", "warn"] {
        let mut args = base.to_vec();
        args.extend(["--overrun", policy]);
        let paced = run(&name, &args);
        paced.assert_ok();
        let r = realtime(&paced);
        assert!(r["deadline_misses"].as_u64().unwrap() > 0, "{r}");
        let slipped = r["slipped_us"].as_f64().unwrap();
        match policy {
            "skip" => assert!(slipped > 0.0, "skip re-bases the schedule: {r}"),
            _ => assert_eq!(slipped, 0.0, "warn keeps the absolute schedule: {r}"),
        }
        logs.push(paced.log_bytes());
    }
    assert!(logs.iter().all(|l| *l == unpaced.log_bytes()));
}

#[test]
fn a_paced_run_reports_like_a_rig() {
    let _cpus = sharing_the_cpus();
    let name = config("hw1_step_50kph");
    let paced = run(&name, &["--realtime=2", "--set", "run.stop_time=1.0"]);
    paced.assert_ok();
    let r = realtime(&paced);
    let steps = 1000;
    assert_eq!(r["start_jitter"]["count"], steps, "{r}");
    assert_eq!(r["slack"]["count"], steps, "{r}");
    let slack = &r["slack"];
    for key in [
        "p50_us", "p90_us", "p99_us", "p999_us", "p9999_us", "min_us",
    ] {
        assert!(slack[key].as_f64().unwrap() >= 0.0, "{key}: {slack}");
    }
    assert!(slack["p50_us"].as_f64() >= slack["p99_us"].as_f64());
    let counted: u64 = r["slack_histogram"]["buckets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b[1].as_u64().unwrap())
        .sum();
    assert_eq!(counted, steps);
    for key in [
        "p50_us", "p90_us", "p99_us", "p999_us", "p9999_us", "max_us",
    ] {
        assert!(r["start_jitter"][key].as_f64().is_some(), "{key}");
    }
    // The worst ten, least slack first, with their step numbers and times.
    let worst = r["worst_steps"].as_array().unwrap();
    assert_eq!(worst.len(), 10);
    let slacks: Vec<f64> = worst
        .iter()
        .map(|w| w["slack_us"].as_f64().unwrap())
        .collect();
    assert!(slacks.windows(2).all(|w| w[0] <= w[1]), "{slacks:?}");
    for w in worst {
        let step = w["step"].as_u64().unwrap();
        assert!(step < steps);
        assert!((w["time_s"].as_f64().unwrap() - step as f64 * 1e-3).abs() < 1e-9);
    }
    let misses = r["deadline_misses"].as_u64().unwrap();
    assert_eq!(misses > 0, slacks[0] < 0.0);
    let out = paced.stdout();
    for part in [
        "start jitter p50",
        "p99.99",
        "slack",
        "worst steps",
        "    step ",
    ] {
        assert!(out.contains(part), "{part} in:\n{out}");
    }
    // timing.csv: one row per wall-clock second, every step in one, plot-able.
    assert_eq!(r["timing_file"], "timing.csv");
    let timing = paced.dir.join("timing.csv");
    let log = common::Log::read(&timing);
    assert_eq!(log.header[0], "time");
    assert!(log.header.contains(&"pacing.start_jitter_max".to_string()));
    let steps_column = log.column("pacing.steps");
    assert_eq!(steps_column.iter().sum::<f64>(), steps as f64);
    assert_eq!(
        log.column("pacing.misses").iter().sum::<f64>(),
        misses as f64
    );
    let plots = paced.dir.join("timing-plots");
    let output = orchestrator()
        .arg("plot")
        .arg(&timing)
        .args(["--signals", "pacing.start_jitter_max,pacing.slack_min"])
        .arg("--out")
        .arg(&plots)
        .args(["--name", "jitter", "--format", "png"])
        .bounded_output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    assert!(plots.join("jitter.png").exists());
    // An unpaced run has none of it.
    let unpaced = run(&name, &["--set", "run.stop_time=0.1", "-q"]);
    assert!(!unpaced.dir.join("timing.csv").exists());
}

#[test]
fn real_time_privileges_are_taken_where_permitted() {
    let _cpus = holding_the_cpus();
    if !privileged() {
        eprintln!("skipped: not root with CAP_SYS_NICE");
        return;
    }
    let name = config("hw1_step_50kph");
    let paced = run(
        &name,
        &[
            "--realtime=2",
            "--realtime-priority",
            "auto",
            "--set",
            "run.stop_time=0.5",
        ],
    );
    paced.assert_ok();
    let p = &realtime(&paced)["privileges"];
    assert_eq!(p["scheduler"], "SCHED_FIFO 40", "{p}");
    assert_eq!(p["component_priority"], 39, "{p}");
    assert_eq!(p["memory_locked"], "current and future", "{p}");
    assert!(p["not_granted"].as_array().unwrap().is_empty(), "{p}");
    assert!(
        !paced.stderr().contains("not granted"),
        "{}",
        paced.stderr()
    );
    // Only when asked for: not for pacing alone, nor for being root; off means off; and a
    // polling wait never runs under SCHED_FIFO.
    for args in [
        &[][..],
        &["--realtime-priority", "off"][..],
        &["--realtime-priority", "auto", "--wait", "yield"][..],
    ] {
        let mut all = vec!["--realtime=2", "--set", "run.stop_time=0.2", "-q"];
        all.extend(args);
        let normal = run(&name, &all);
        normal.assert_ok();
        let r = realtime(&normal);
        assert_eq!(r["privileges"]["scheduler"], "SCHED_OTHER", "{args:?}: {r}");
        assert!(r["requested_priority"].is_null());
    }
}

#[test]
fn without_the_privilege_the_run_goes_on_and_says_once_what_to_do() {
    let _cpus = sharing_the_cpus();
    if !privileged() || !have("setpriv") || !have("prlimit") {
        eprintln!("skipped: needs root, setpriv and prlimit to drop the privileges");
        return;
    }
    // As root without CAP_SYS_NICE and CAP_IPC_LOCK, RLIMIT_RTPRIO 0, 64 KiB lockable.
    let name = config("hw1_step_50kph");
    let dir = scratch("not-granted");
    let output = Command::new("prlimit")
        .args(["--rtprio=0:0", "--memlock=65536:65536", "--"])
        .args([
            "setpriv",
            "--bounding-set=-sys_nice,-ipc_lock",
            "--inh-caps=-sys_nice,-ipc_lock",
        ])
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .arg(&name)
        .arg("--out")
        .arg(&dir)
        .args(["--realtime=2", "--realtime-priority", "auto"])
        .args(["--set", "run.stop_time=0.5"])
        .current_dir(common::repo())
        .bounded_output()
        .expect("prlimit runs");
    let dropped = Run {
        output,
        dir,
        config: "hw1_step_50kph".into(),
    };
    dropped.assert_ok();
    let stderr = dropped.stderr();
    assert_eq!(
        stderr.matches("SCHED_FIFO 40 not granted").count(),
        1,
        "{stderr}"
    );
    for part in [
        "no CAP_SYS_NICE, RLIMIT_RTPRIO 0",
        "the run goes on at normal priority",
        "setcap cap_sys_nice,cap_ipc_lock+ep",
        "ulimit -r 40",
        "rtkit",
    ] {
        assert!(stderr.contains(part), "{part} in:\n{stderr}");
    }
    assert_eq!(stderr.matches("memory not locked").count(), 1, "{stderr}");
    let p = &realtime(&dropped)["privileges"];
    assert_eq!(p["scheduler"], "SCHED_OTHER", "{p}");
    assert!(p["component_priority"].is_null(), "{p}");
    assert_eq!(p["memory_locked"], "no", "{p}");
    assert_eq!(p["not_granted"].as_array().unwrap().len(), 2, "{p}");
    let unpaced = run(&name, &["--set", "run.stop_time=0.5", "-q"]);
    assert!(dropped.log_bytes() == unpaced.log_bytes());
}

#[test]
fn realtime_settings_are_checked_with_file_and_line() {
    let _cpus = sharing_the_cpus();
    let dir = scratch("realtime-config");
    let scenario = |extra: &str| {
        format!(
            "connections = [\"driver.delta_f -> plant.delta_f\"]\n[run]\nstop_time = 1.0\n{extra}\n[components.plant]\nkind = \"linear_bicycle\"\nm = 1723.8\nI_z = 4175\nL = 2.7\nl_f = 1.24\nC_f = 67248\nC_r = 53248\nv_x_kph = 50\n[components.driver]\nkind = \"steering_maneuver\"\nform = \"constant\"\ninitial_deg = 1.0\n"
        )
    };
    for (i, (extra, key, message)) in [
        (
            "realtime_factor = 1.0\nrealtime_priority = 120",
            "run.realtime_priority",
            "a SCHED_FIFO priority from 2 to 98",
        ),
        (
            "realtime_factor = 1.0\nrealtime_priority = \"high\"",
            "run.realtime_priority",
            "must be \"auto\", \"off\"",
        ),
        (
            "realtime_factor = 1.0\nwait = \"yield\"\nrealtime_priority = 40",
            "run.realtime_priority",
            "needs wait = \"blocking\"",
        ),
        (
            "realtime_priority = 40",
            "run.realtime_priority",
            "has no effect without realtime_factor",
        ),
        (
            "realtime_factor = 1.0\noverrun = \"later\"",
            "run.overrun",
            "'later' is not one of: warn, abort, skip",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let text = scenario(extra);
        let path = write(&dir, &format!("case{i}.toml"), &text);
        let output = orchestrator()
            .arg("check")
            .arg(&path)
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{extra}: {stderr}");
        let needle = extra.lines().last().unwrap();
        let line = text.lines().position(|l| l == needle).unwrap() + 1;
        let at = format!("{}:{line}:", path.display());
        assert!(
            stderr.lines().any(|l| l.contains(&at)
                && l.contains(&format!("key '{key}'"))
                && l.contains(message)),
            "{extra}: expected {at} {key} {message} in:\n{stderr}"
        );
    }
    for fine in [
        "realtime_factor = 1.0\nrealtime_priority = \"off\"\nwait = \"yield\"",
        "realtime_factor = 1.0\nrealtime_priority = 2\noverrun = \"skip\"",
    ] {
        let path = write(&dir, "fine.toml", &scenario(fine));
        let output = orchestrator()
            .arg("check")
            .arg(&path)
            .bounded_output()
            .unwrap();
        assert!(output.status.success(), "{fine}: {output:?}");
    }
    // The command line's flag is checked by the same code.
    let bad_flag = orchestrator()
        .arg(config("hw1_step_50kph"))
        .args(["--realtime", "--realtime-priority", "120"])
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&bad_flag.stderr);
    assert_eq!(bad_flag.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--realtime-priority") && stderr.contains("from 2 to 98"),
        "{stderr}"
    );
}

#[test]
fn bench_realtime_measures_wake_ups_and_soaks_for_a_bounded_time() {
    let _cpus = holding_the_cpus();
    let dir = scratch("bench-realtime");
    let output = orchestrator()
        .args(["bench", "--realtime", "--duration", "0.5"])
        .args([
            "--wake-samples",
            "20",
            "--set",
            "run.step_timeout=1.5",
            "--out",
        ])
        .arg(&dir)
        .arg(config("hw1_step_50kph"))
        .bounded_output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{output:?}");
    for part in [
        "wake-up latency",
        "sleep ",
        "nanosleep ",
        "nanosleep+spin 100",
        "soak: hw1_step_50kph paced at real time for 0.5 s, realtime_priority = off, run.step_timeout=1.5",
        "realtime_priority = auto",
        "worst steps (least slack first)",
    ] {
        assert!(stdout.contains(part), "{part} in:\n{stdout}");
    }
    for variant in ["priority-off", "priority-auto"] {
        assert!(dir.join(variant).join("timing.csv").exists(), "{variant}");
    }
    let refused = orchestrator()
        .args(["bench", "--realtime", "--duration", "0"])
        .bounded_output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2), "{refused:?}");
}

/// Kills the process it holds when dropped, whatever the test did.
struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits at most 120 s for `run` (its stderr piped) to end, looking at `meanwhile` every
/// 20 ms; its exit status and stderr. `hung` is the failure if it does not end.
fn ended(
    mut run: KillOnDrop,
    hung: &str,
    mut meanwhile: impl FnMut(),
) -> (std::process::ExitStatus, String) {
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = run.0.try_wait().unwrap() {
            break status;
        }
        assert!(started.elapsed().as_secs() < 120, "{hung}");
        meanwhile();
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut stderr = String::new();
    use std::io::Read;
    run.0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    (status, stderr)
}

/// A component that describes itself, then spins for ever instead of connecting.
/// A program that describes itself and then, for the run, spins without ever connecting.
fn spinner() -> String {
    format!(
        "import sys, json\nif '--describe' in sys.argv:\n    print(json.dumps({{'protocol': {}, 'kind': 'spinner', 'role': 'source', 'timing': 'discrete', 'variables': [{{'name': 'x', 'causality': 'output'}}]}}))\nelse:\n    while True:\n        pass\n",
        transport::samples::PROTOCOL_VERSION
    )
}

#[test]
fn a_component_spinning_under_sched_fifo_cannot_hang_the_run() {
    let _cpus = holding_the_cpus();
    if !privileged() || !have("python3") {
        eprintln!("skipped: needs root and python3");
        return;
    }
    // The whole run on CPU 0 with real-time priority, one component spinning instead of
    // connecting: it is raised to FIFO only once connected, so it spins at normal
    // priority, and the master times it out and kills it.
    let dir = scratch("fifo-spinner");
    let program = toml::Value::String(spinner()).to_string();
    let config = write(
        &dir,
        "spinner.toml",
        &format!(
            "extends = \"{}\"\n[run]\nstartup_timeout = 1.0\n[components.spinner]\nkind = \"external\"\ncommand = [\"python3\", \"-c\", {program}]\n",
            config("hw1_step_50kph").display()
        ),
    );
    let out = dir.join("run");
    let child = orchestrator()
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .args([
            "--realtime",
            "--realtime-priority",
            "auto",
            "--cpus",
            "0",
            "-q",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (status, stderr) = ended(
        KillOnDrop(child),
        "the run hung beside its spinning component",
        || {},
    );
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("spinner"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
}

/// Waits (at most 60 s) until the run's log `argv[1]` holds 16 KiB (the run steps, its
/// components at SCHED_FIFO), then holds CPU 0 at SCHED_FIFO 39 for at most 20 s.
const CPU_HOLDER: &str = r#"
import os, sys, time
log, deadline = sys.argv[1], time.time() + 60
def size():
    try:
        return os.path.getsize(log)
    except OSError:
        return 0
while size() < 16384:
    if time.time() > deadline:
        sys.exit('the run logged no 16 KiB within 60 s')
    time.sleep(0.01)
os.sched_setaffinity(0, {0})
os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(39))
end = time.time() + 20
while time.time() < end:
    pass
"#;

#[test]
fn a_component_starved_by_another_real_time_task_names_that_task() {
    if !privileged() || !have("python3") {
        eprintln!("skipped: needs root and python3");
        return;
    }
    let _cpus = holding_the_cpus();
    // The run on CPU 0, its components at FIFO 39; once it steps, another process takes
    // CPU 0 at FIFO 39 too and does not yield it for 20 s: the component waiting for a CPU
    // is named with the task that holds it, and the run ends while it still holds it.
    let dir = scratch("fifo-holder");
    let run = orchestrator()
        .arg(config("hw1_step_50kph"))
        .arg("--out")
        .arg(dir.join("run"))
        .args([
            "--realtime",
            "--realtime-priority",
            "auto",
            "--cpus",
            "0",
            "-q",
        ])
        .args(["--set", "run.stop_time=60", "--set", "run.step_timeout=1.0"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let log = dir.join("run").join("log.csv");
    let holder = std::process::Command::new("python3")
        .arg("-c")
        .arg(CPU_HOLDER)
        .arg(&log)
        .spawn()
        .unwrap();
    let holder_pid = holder.id();
    let mut holder = KillOnDrop(holder);
    let (status, stderr) = ended(
        KillOnDrop(run),
        "the run went on beside a task holding its CPU",
        || {
            // Its components are killed off that CPU: none waits for it to end.
            if let Some(ended) = holder.0.try_wait().unwrap() {
                panic!("the run ended only once the CPU was free again (the holder {ended})");
            }
        },
    );
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "the machine did not schedule it; CPU 0 is held by pid {holder_pid} (python3) at SCHED_FIFO 39"
        )),
        "{stderr}"
    );
}

/// Holds CPU 0 at SCHED_FIFO 39 for at most 20 s.
const CPU_0_HOLDER: &str = r#"
import os, time
os.sched_setaffinity(0, {0})
os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(39))
end = time.time() + 20
while time.time() < end:
    pass
"#;

/// Whether `pid` runs at SCHED_FIFO on CPU 0 (fields 39 and 41 of its stat).
fn fifo_on_cpu_0(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            let fields: Vec<String> = s
                .rsplit_once(')')?
                .1
                .split_whitespace()
                .map(String::from)
                .collect();
            Some(fields.get(36)? == "0" && fields.get(38)? == "1")
        })
        .unwrap_or(false)
}

#[test]
fn automatic_placement_passes_over_a_cpu_another_real_time_task_holds() {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if !privileged() || !have("python3") || cpus < 2 {
        eprintln!("skipped: needs root, python3 and two CPUs");
        return;
    }
    let _cpus = holding_the_cpus();
    let holder = KillOnDrop(
        std::process::Command::new("python3")
            .args(["-c", CPU_0_HOLDER])
            .spawn()
            .unwrap(),
    );
    let started = std::time::Instant::now();
    while !fifo_on_cpu_0(holder.0.id()) {
        assert!(
            started.elapsed().as_secs() < 30,
            "the holder did not take CPU 0 at SCHED_FIFO within 30 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let name = config("hw1_step_50kph");
    let placed = run(&name, &["--set", "run.stop_time=0.3", "-q"]);
    placed.assert_ok();
    let summary = placed.summary();
    assert_eq!(
        summary["cpus_chosen_by"],
        "auto: one CPU for the whole lockstep chain"
    );
    let chosen = summary["cpus"].as_array().unwrap();
    assert!(
        chosen.len() == 1 && chosen[0] != 0,
        "placed on {chosen:?} beside the task holding CPU 0"
    );
}
