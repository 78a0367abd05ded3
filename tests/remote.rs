//! Components on another machine: an `orchestrator agent` in one network namespace, the
//! run in another, joined by a veth pair (192.0.2.1 and .2, TEST-NET), as two machines on
//! a cable. hw4_s1 with the controller, then the plant, on the other host gives the log
//! of the same run on one machine byte for byte, and so do an FMU the run sends to an
//! agent that has no copy of it and the Python controller (an external program,
//! described and run on the agent); faults (a kind or a command not allowed, a run of
//! another build, a component or the agent killed, the link cut, the orchestrator
//! killed) are named within bounds.
//! Skipped, saying why, where namespaces cannot be made (not root, no `ip`).

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use common::{
    alive, children, config, repo, scratch, send_signal, variant, wait_until, write, Bounded,
};

const COMMAND_TIMEOUT: Duration = Duration::from_secs(20);
const AGENT_ADDRESS: &str = "192.0.2.1";
const PLANT_KIND: &str = "nonlinear_bicycle";
const CONTROLLER_KIND: &str = "sliding_mode_yaw";
/// hw4_s1's step timeout [s] (the default).
const STEP_TIMEOUT: Duration = Duration::from_secs(2);

fn ip(args: &[&str]) -> Result<String, String> {
    let mut child = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("ip {args:?}: {e}"))?;
    let deadline = Instant::now() + COMMAND_TIMEOUT;
    while child.try_wait().map_err(|e| e.to_string())?.is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "ip {args:?} did not end within {COMMAND_TIMEOUT:?}"
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let output = child.wait_with_output().map_err(|e| e.to_string())?;
    if output.status.success() {
        Ok(String::from_utf8_lossy(&output.stdout).into_owned())
    } else {
        Err(format!(
            "ip {args:?}: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ))
    }
}

/// Two namespaces joined by a veth pair: `agent` at 192.0.2.1, `run` at 192.0.2.2;
/// deleted when dropped, whatever happened (the veth ends and what runs there go too).
struct Namespaces {
    agent: String,
    run: String,
    /// The veth end in `agent`.
    agent_end: String,
    created: Vec<String>,
}

impl Namespaces {
    fn create() -> Result<Namespaces, String> {
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let id = format!(
            "{}{}",
            std::process::id() % 100_000,
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        // Interface names are at most 15 bytes.
        let (va, vb) = (format!("sr{id}a"), format!("sr{id}b"));
        let mut ns = Namespaces {
            agent: format!("simbench-r{id}-a"),
            run: format!("simbench-r{id}-b"),
            agent_end: va.clone(),
            created: Vec::new(),
        };
        for name in [ns.agent.clone(), ns.run.clone()] {
            ip(&["netns", "add", &name])?;
            ns.created.push(name);
        }
        ip(&[
            "link", "add", &va, "netns", &ns.agent, "type", "veth", "peer", "name", &vb, "netns",
            &ns.run,
        ])?;
        for (name, dev, address) in [
            (&ns.agent, &va, "192.0.2.1/24"),
            (&ns.run, &vb, "192.0.2.2/24"),
        ] {
            ip(&["-n", name, "addr", "add", address, "dev", dev])?;
            ip(&["-n", name, "link", "set", dev, "up"])?;
            ip(&["-n", name, "link", "set", "lo", "up"])?;
        }
        Ok(ns)
    }

    fn cut(&self) {
        ip(&["-n", &self.agent, "link", "set", &self.agent_end, "down"]).expect("link down");
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for name in &self.created {
            if let Err(e) = ip(&["netns", "del", name]) {
                eprintln!("could not delete namespace {name}: {e}");
            }
        }
    }
}

fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

/// Namespaces, or `None` after saying why the test is skipped.
fn namespaces() -> Option<Namespaces> {
    if !is_root() {
        eprintln!("skipped: network namespaces cannot be made here (not root)");
        return None;
    }
    match Namespaces::create() {
        Ok(ns) => Some(ns),
        Err(why) => {
            eprintln!("skipped: network namespaces cannot be made here ({why})");
            None
        }
    }
}

/// An agent in its namespace, killed when dropped.
struct Agent {
    child: Child,
    work: PathBuf,
    stderr: PathBuf,
}

impl Agent {
    /// An agent on `tcp/` (`--insecure`).
    fn start(ns: &Namespaces, allow: &str, dir: &Path) -> Agent {
        let listen = format!("tcp/{AGENT_ADDRESS}:7447");
        Agent::start_with(ns, allow, dir, &["--listen", &listen, "--insecure"])
    }

    /// An agent listening as `listen` says (`--listen …` and its TLS files).
    fn start_with(ns: &Namespaces, allow: &str, dir: &Path, listen: &[&str]) -> Agent {
        Agent::start_masked(ns, allow, dir, listen, &[])
    }

    /// An agent that cannot see what is in the folders `hidden` (each under an empty
    /// tmpfs, in a mount namespace of its own).
    fn start_masked(
        ns: &Namespaces,
        allow: &str,
        dir: &Path,
        listen: &[&str],
        hidden: &[&Path],
    ) -> Agent {
        let args: Vec<&str> = listen.iter().copied().chain(["--allow", allow]).collect();
        Agent::launch(ns, dir, &args, None, hidden)
    }

    /// An agent on `tcp/` with `allow` (its `--allow…` options), the folder `path` first
    /// on its `PATH` if given.
    fn start_allowing(ns: &Namespaces, dir: &Path, allow: &[&str], path: Option<&Path>) -> Agent {
        let listen = format!("tcp/{AGENT_ADDRESS}:7447");
        let args: Vec<&str> = ["--listen", &listen, "--insecure"]
            .into_iter()
            .chain(allow.iter().copied())
            .collect();
        Agent::launch(ns, dir, &args, path, &[])
    }

    fn launch(
        ns: &Namespaces,
        dir: &Path,
        args: &[&str],
        path: Option<&Path>,
        hidden: &[&Path],
    ) -> Agent {
        let work = dir.join("agent-work");
        let stderr = dir.join("agent.stderr");
        let mut command = Command::new("ip");
        if let Some(first) = path {
            let path = std::env::var_os("PATH").unwrap_or_default();
            let paths = std::iter::once(first.to_path_buf()).chain(std::env::split_paths(&path));
            command.env("PATH", std::env::join_paths(paths).expect("PATH"));
        }
        command.args(["netns", "exec", &ns.agent]);
        if !hidden.is_empty() {
            // unshare and sh exec: the agent keeps this process's pid.
            command
                .args(["unshare", "--mount", "--propagation", "private", "sh", "-c"])
                .arg(
                    "set -e; while [ \"$1\" != -- ]; do mount -t tmpfs tmpfs \"$1\"; shift; done; shift; exec \"$@\"",
                )
                .arg("sh")
                .args(hidden)
                .arg("--");
        }
        let mut child = command
            .arg(env!("CARGO_BIN_EXE_orchestrator"))
            .arg("agent")
            .args(args)
            .arg("--work-dir")
            .arg(&work)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&stderr).expect("agent stderr"))
            .spawn()
            .expect("the agent starts");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { return };
                if tx.send(line).is_err() {
                    return;
                }
            }
        });
        let agent = Agent {
            child,
            work,
            stderr,
        };
        let line = rx.recv_timeout(Duration::from_secs(30));
        assert!(
            line.as_deref().is_ok_and(|l| l.starts_with("listening on")),
            "the agent did not listen within 30 s: {line:?}\n{}",
            agent.stderr_text()
        );
        agent
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    fn stderr_text(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }

    /// The agent's process hosting `instance`.
    fn component(&self, instance: &str) -> Option<u32> {
        let needle = format!("--instance {instance} ");
        children(self.pid())
            .into_iter()
            .find(|(_, cmd)| cmd.contains(&needle))
            .map(|(pid, _)| pid)
    }
}

impl Drop for Agent {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The variant of hw4_s1 with `component` on the agent's host, over `tcp/`.
fn remote_variant(dir: &Path, component: &str, extra: &str) -> PathBuf {
    let host = format!("[hosts.ecu]\nendpoint = \"tcp/{AGENT_ADDRESS}:7447\"\n");
    variant(dir, "hw4_s1", &on_host(&host, component, extra))
}

/// A `[hosts.ecu]` table, then `component` on it.
fn on_host(host: &str, component: &str, extra: &str) -> String {
    format!("{host}\n[components.{component}]\nhost = \"ecu\"\n{extra}")
}

/// The orchestrator in the run's namespace.
fn orchestrator_in(ns: &Namespaces, config: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut command = Command::new("ip");
    command
        .args(["netns", "exec", &ns.run])
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .current_dir(common::repo());
    command
}

fn verdicts(summary: &serde_json::Value) -> Vec<(String, String)> {
    summary["verdicts"]
        .as_array()
        .map(|list| {
            list.iter()
                .map(|v| (v["name"].to_string(), v["status"].to_string()))
                .collect()
        })
        .unwrap_or_default()
}

fn summary_of(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary is JSON")
}

/// hw4_s1 on this machine, into `dir/local`: that folder and its exit code (4: one of
/// its verdicts fails by design).
fn run_locally(dir: &Path) -> (PathBuf, Option<i32>) {
    let local = dir.join("local");
    let output = common::orchestrator()
        .arg(config("hw4_s1"))
        .arg("--out")
        .arg(&local)
        .bounded_output()
        .expect("the local run");
    let code = output.status.code();
    assert!(
        matches!(code, Some(0 | 4)),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    (local, code)
}

/// hw4_s1 with `component` remote gives the local run's log.csv byte for byte and the
/// same verdicts; the network part of its hand-offs is in the summary.
fn same_as_local(component: &str) {
    let Some(ns) = namespaces() else { return };
    let dir = scratch(&format!("remote-{component}"));
    let (local, local_code) = run_locally(&dir);
    let agent = Agent::start(&ns, &format!("{PLANT_KIND},{CONTROLLER_KIND}"), &dir);
    let remote = dir.join("remote");
    let config = remote_variant(&dir, component, "");
    let output = orchestrator_in(&ns, &config, &remote, &[])
        .bounded_output()
        .expect("the remote run");
    assert_eq!(
        output.status.code(),
        local_code,
        "{}\nagent:\n{}",
        String::from_utf8_lossy(&output.stderr),
        agent.stderr_text()
    );
    let local_log = std::fs::read(local.join("log.csv")).expect("local log");
    let remote_log = std::fs::read(remote.join("log.csv")).expect("remote log");
    assert!(local_log.len() > 1000);
    assert!(
        local_log == remote_log,
        "log.csv differs with the {component} remote"
    );
    let (local_summary, remote_summary) = (summary_of(&local), summary_of(&remote));
    assert_eq!(verdicts(&local_summary), verdicts(&remote_summary));
    assert!(!verdicts(&remote_summary).is_empty());
    let network = &remote_summary["network"]["ecu"];
    eprintln!("{component} remote, network part of a hand-off: {network}");
    let hand_offs = network["hand_offs"].as_u64().expect("hand-offs");
    // 10 s at 1 ms: one hand-off per step (the plant skips the last instant).
    assert!(hand_offs >= 9_999, "{network}");
    let (p50, p99) = (
        network["p50_us"].as_f64().expect("p50"),
        network["p99_us"].as_f64().expect("p99"),
    );
    let floor = network["floor_p50_us"].as_f64().expect("floor");
    assert!(p50 > 0.0 && p50 <= p99 && floor > 0.0, "{network}");
    // The agent removed its run's folder.
    assert!(
        wait_until(Duration::from_secs(10), || std::fs::read_dir(&agent.work)
            .map(|d| d.count() == 0)
            .unwrap_or(true)),
        "the agent's work folder still holds a run"
    );
}

#[test]
fn hw4_s1_with_the_controller_remote_is_byte_identical() {
    same_as_local("controller");
}

#[test]
fn hw4_s1_with_the_plant_remote_is_byte_identical() {
    same_as_local("plant");
}

#[test]
fn a_kind_not_allowed_is_refused_at_the_start() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-refused");
    let agent = Agent::start(&ns, PLANT_KIND, &dir);
    let config = remote_variant(&dir, "controller", "");
    let output = orchestrator_in(&ns, &config, &dir.join("out"), &[])
        .bounded_output()
        .expect("the run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(matches!(output.status.code(), Some(1 | 2)), "{stderr}");
    let expected = format!(
        "host 'ecu' refuses component 'controller': kind '{CONTROLLER_KIND}' is not allowed there (allowed: {PLANT_KIND})"
    );
    assert!(stderr.contains(&expected), "{stderr}");
    assert!(agent.component("controller").is_none());
}

/// What happens during a long run with the controller remote: `fault` is done once the
/// remote component runs, and the run must end within the step timeout + 1 s, naming
/// the host and the component, its log kept.
fn fault_mid_run(name: &str, fault: impl FnOnce(&Namespaces, &mut Agent, u32), says: &[&str]) {
    let Some(ns) = namespaces() else { return };
    let dir = scratch(name);
    let agent = Agent::start(&ns, &format!("{PLANT_KIND},{CONTROLLER_KIND}"), &dir);
    let config = remote_variant(&dir, "controller", "");
    fault_in_run(
        &ns,
        &dir,
        agent,
        &config,
        |a| a.component("controller"),
        fault,
        says,
    );
}

/// As [`fault_mid_run`], with `agent` serving `config`'s remote controller, found among
/// the agent's processes by `find`.
fn fault_in_run(
    ns: &Namespaces,
    dir: &Path,
    mut agent: Agent,
    config: &Path,
    find: impl Fn(&Agent) -> Option<u32>,
    fault: impl FnOnce(&Namespaces, &mut Agent, u32),
    says: &[&str],
) {
    let name = dir.display().to_string();
    let out = dir.join("out");
    let mut run = orchestrator_in(ns, config, &out, &["--set", "run.stop_time=600"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the run starts");
    let mut component = None;
    assert!(
        wait_until(Duration::from_secs(60), || {
            component = find(&agent);
            component.is_some()
        }),
        "the remote controller did not start:\n{}",
        agent.stderr_text()
    );
    let component = component.expect("found");
    stepping(&out, &agent);
    let at = Instant::now();
    fault(ns, &mut agent, component);
    let ended = wait_until(STEP_TIMEOUT + Duration::from_secs(30), || {
        matches!(run.try_wait(), Ok(Some(_)))
    });
    let took = at.elapsed();
    if !ended {
        let _ = run.kill();
    }
    let output = run.wait_with_output().expect("the run's output");
    let stderr = String::from_utf8_lossy(&output.stderr);
    eprintln!("{name}: the run ended {took:?} after the fault:\n{stderr}");
    assert!(ended, "the run did not end");
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        took <= STEP_TIMEOUT + Duration::from_secs(1),
        "{took:?} after the fault"
    );
    for s in ["'controller'", "host 'ecu'"].iter().chain(says) {
        assert!(stderr.contains(s), "no {s} in:\n{stderr}");
    }
    let log = std::fs::read_to_string(out.join("log.csv")).expect("log.csv kept");
    assert!(log.lines().count() > 10, "{} lines", log.lines().count());
}

/// Waits until the run in `out` steps: its log has rows on disk.
fn stepping(out: &Path, agent: &Agent) {
    let log = out.join("log.csv");
    assert!(
        wait_until(Duration::from_secs(60), || std::fs::metadata(&log)
            .is_ok_and(|m| m.len() > 20_000)),
        "the run does not step:\n{}",
        agent.stderr_text()
    );
}

#[test]
fn a_remote_component_killed_mid_run_is_named() {
    fault_mid_run(
        "remote-component-killed",
        |_, _, component| send_signal(component, "KILL"),
        &["died", "SIGKILL"],
    );
}

/// Stopped by SIGSTOP on the agent's side, the remote component hangs: the agent gives
/// it up at the step timeout and the run names it.
#[test]
fn a_remote_component_that_hangs_is_named() {
    fault_mid_run(
        "remote-component-hangs",
        |_, _, component| send_signal(component, "STOP"),
        &["timed out"],
    );
}

#[test]
fn the_agent_killed_mid_run_is_named() {
    let mut orphan = None;
    fault_mid_run(
        "remote-agent-killed",
        |_, agent, component| {
            orphan = Some(component);
            send_signal(agent.pid(), "KILL");
        },
        &["lost"],
    );
    // Its component process dies with it.
    if let Some(pid) = orphan {
        assert!(wait_until(Duration::from_secs(10), || !alive(pid)));
    }
}

#[test]
fn a_cut_link_mid_run_is_named() {
    fault_mid_run("remote-link-cut", |ns, _, _| ns.cut(), &["lost"]);
}

#[test]
fn the_agent_ends_the_component_when_the_orchestrator_is_killed() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-orchestrator-killed");
    let agent = Agent::start(&ns, &format!("{PLANT_KIND},{CONTROLLER_KIND}"), &dir);
    let config = remote_variant(&dir, "controller", "");
    let mut run = orchestrator_in(
        &ns,
        &config,
        &dir.join("out"),
        &["--set", "run.stop_time=600"],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("the run starts");
    let mut component = None;
    assert!(
        wait_until(Duration::from_secs(60), || {
            component = agent.component("controller");
            component.is_some()
        }),
        "the remote controller did not start:\n{}",
        agent.stderr_text()
    );
    let component = component.expect("found");
    stepping(&dir.join("out"), &agent);
    // `ip netns exec` became the orchestrator.
    let at = Instant::now();
    send_signal(run.id(), "KILL");
    let _ = run.wait();
    // The link's lease is 1 s; on a busy machine allow more, but not zenoh's default 10 s.
    let bound = Duration::from_secs(5);
    assert!(
        wait_until(bound, || !alive(component)),
        "the remote component still runs {bound:?} after its orchestrator was killed:\n{}",
        agent.stderr_text()
    );
    eprintln!(
        "the remote component ended {:?} after its orchestrator",
        at.elapsed()
    );
    assert!(
        wait_until(Duration::from_secs(10), || std::fs::read_dir(&agent.work)
            .map(|d| d.count() == 0)
            .unwrap_or(true)),
        "the agent kept the run's folder"
    );
}

/// `agent --init` into `dir/name` for host `ecu` at the agent's address: the folder.
fn init_keys(dir: &Path, name: &str) -> PathBuf {
    let keys = dir.join(name);
    let output = common::orchestrator()
        .args(["agent", "--init"])
        .arg(&keys)
        .args(["--host", "ecu", "--names", AGENT_ADDRESS])
        .bounded_output()
        .expect("agent --init");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains(&format!(
            "[hosts.ecu]\nendpoint = \"tls/{AGENT_ADDRESS}:7447\""
        )),
        "{stdout}"
    );
    keys
}

/// The `[hosts.ecu]` table over mutual TLS with the run's certificate and key from
/// `run_keys`, trusting the authority of `agent_keys`.
fn tls_host(run_keys: &Path, agent_keys: &Path) -> String {
    format!(
        "[hosts.ecu]\nendpoint = \"tls/{AGENT_ADDRESS}:7447\"\ncertificate = {:?}\nkey = {:?}\nca = {:?}\n",
        run_keys.join("run.pem").display().to_string(),
        run_keys.join("run.key").display().to_string(),
        agent_keys.join("ca.pem").display().to_string()
    )
}

/// With the keys `agent --init` made (a second `--init` in the same folder replaces
/// nothing), hw4_s1 with the controller on an agent over mutual TLS gives the local log
/// byte for byte; a run whose certificate another authority signed gets no component
/// started there, and says which host refused it.
#[test]
fn over_mutual_tls_the_log_is_the_same_and_a_stranger_gets_nothing() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-tls");
    let keys = init_keys(&dir, "keys");
    let again = common::orchestrator()
        .args(["agent", "--init"])
        .arg(&keys)
        .args(["--host", "ecu", "--names", AGENT_ADDRESS])
        .bounded_output()
        .expect("a second agent --init");
    let why = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{why}");
    assert!(
        why.contains("exists already") && why.contains("nothing was written"),
        "{why}"
    );
    let (local, local_code) = run_locally(&dir);
    let listen = format!("tls/{AGENT_ADDRESS}:7447");
    let file = |name: &str| keys.join(name).display().to_string();
    let (certificate, key, ca) = (file("agent.pem"), file("agent.key"), file("ca.pem"));
    let agent = Agent::start_with(
        &ns,
        CONTROLLER_KIND,
        &dir,
        &[
            "--listen",
            &listen,
            "--certificate",
            &certificate,
            "--key",
            &key,
            "--ca",
            &ca,
        ],
    );
    let trusted = variant(
        &dir,
        "hw4_s1",
        &on_host(&tls_host(&keys, &keys), "controller", ""),
    );
    let remote = dir.join("remote");
    let output = orchestrator_in(&ns, &trusted, &remote, &[])
        .bounded_output()
        .expect("the run over TLS");
    assert_eq!(
        output.status.code(),
        local_code,
        "{}\nagent:\n{}",
        String::from_utf8_lossy(&output.stderr),
        agent.stderr_text()
    );
    assert!(
        std::fs::read(local.join("log.csv")).expect("local log")
            == std::fs::read(remote.join("log.csv")).expect("remote log"),
        "log.csv differs over TLS"
    );
    // A stranger: its own authority signed its certificate; it trusts the agent's. And a
    // run that trusts another authority than the agent's. Each is told at once which side
    // refused which certificate, not after the start-up timeout (60 s here) that zenoh's
    // connect alone would take to say only that time ran out.
    let other = init_keys(&dir, "other-keys");
    let patient = "[run]\nstartup_timeout = 60\n";
    for (name, host, says) in [
        (
            "stranger",
            tls_host(&other, &keys),
            "its agent refused this run's certificate",
        ),
        (
            "distrustful",
            tls_host(&keys, &other),
            "this run does not trust the agent's certificate",
        ),
    ] {
        let run_dir = scratch(&format!("remote-tls-{name}"));
        let config = variant(&run_dir, "hw4_s1", &on_host(&host, "controller", patient));
        let started = Instant::now();
        let output = orchestrator_in(&ns, &config, &run_dir.join("out"), &[])
            .bounded_output()
            .expect("the run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        eprintln!("{name} refused in {:?}: {stderr}", started.elapsed());
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert!(
            stderr.contains("'controller'")
                && stderr.contains("host 'ecu'")
                && stderr.contains(says),
            "{name}: {stderr}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{name}: refused after {:?}",
            started.elapsed()
        );
    }
    assert!(agent.component("controller").is_none());
}

/// `agent --listen tls/… ` with the agent's files from `keys`.
fn tls_listen(keys: &Path) -> Vec<String> {
    let file = |name: &str| keys.join(name).display().to_string();
    vec![
        "--listen".into(),
        format!("tls/{AGENT_ADDRESS}:7447"),
        "--certificate".into(),
        file("agent.pem"),
        "--key".into(),
        file("agent.key"),
        "--ca".into(),
        file("ca.pem"),
    ]
}

/// The Reference FMU BouncingBall on the agent's host: the run sends it (over mutual TLS,
/// the only way an agent takes an FMU) to an agent that cannot see the FMU's folder, and
/// the log is the local run's byte for byte; the copy goes with the run's folder.
#[test]
fn an_fmu_sent_to_an_agent_without_it_gives_the_local_log() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-fmu");
    let fmu = common::repo().join("tests/fixtures/fmus/fmi3/BouncingBall.fmu");
    assert!(fmu.is_file(), "{}", fmu.display());
    let local = dir.join("local");
    let output = common::orchestrator()
        .arg(config("fmu_bouncing_ball"))
        .arg("--out")
        .arg(&local)
        .bounded_output()
        .expect("the local run");
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let keys = init_keys(&dir, "keys");
    let listen = tls_listen(&keys);
    let listen: Vec<&str> = listen.iter().map(String::as_str).collect();
    let hidden = fmu.parent().expect("its folder");
    let agent = Agent::start_masked(&ns, "fmu", &dir, &listen, &[hidden]);
    let remote = dir.join("remote");
    let config = variant(
        &dir,
        "fmu_bouncing_ball",
        &on_host(&tls_host(&keys, &keys), "ball", ""),
    );
    let output = orchestrator_in(&ns, &config, &remote, &[])
        .bounded_output()
        .expect("the remote run");
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}\nagent:\n{}",
        String::from_utf8_lossy(&output.stderr),
        agent.stderr_text()
    );
    let local_log = std::fs::read(local.join("log.csv")).expect("local log");
    let remote_log = std::fs::read(remote.join("log.csv")).expect("remote log");
    assert!(local_log.len() > 1000);
    assert!(
        local_log == remote_log,
        "log.csv differs with the FMU remote"
    );
    let network = &summary_of(&remote)["network"]["ecu"];
    eprintln!("FMU remote, network part of a hand-off: {network}");
    // 3 s at 10 ms.
    assert!(
        network["hand_offs"].as_u64().expect("hand-offs") >= 299,
        "{network}"
    );
    assert!(
        wait_until(Duration::from_secs(10), || std::fs::read_dir(&agent.work)
            .map(|d| d.count() == 0)
            .unwrap_or(true)),
        "the agent's work folder still holds a run"
    );
}

/// The `bin` folder of the virtual environment with iceoryx2's Python binding (made by
/// tests/python_components.rs's helper if missing), for the agent's `PATH` only: the
/// run's side has no Python with iceoryx2, so a program described or run there fails.
fn python_bin() -> PathBuf {
    let python = common::python::venv(
        "python-venv-iceoryx2",
        "requirements-iceoryx2.txt",
        "iceoryx2's Python binding",
    )
    .unwrap_or_else(|e| panic!("the Python controller needs iceoryx2's Python binding:\n{e}"));
    python
        .parent()
        .expect("the venv's bin folder")
        .to_path_buf()
}

/// The Python controller's command line as python/hw4_s1_python resolves it, for
/// `--allow-command`.
fn python_command() -> String {
    let script = repo()
        .join("examples/python/vsc_sliding_mode.py")
        .canonicalize()
        .expect("the Python controller");
    format!("python3 {}", script.display())
}

/// python/hw4_s1_python with its (Python) controller on the agent's host.
fn python_remote(dir: &Path) -> PathBuf {
    let host = format!("[hosts.ecu]\nendpoint = \"tcp/{AGENT_ADDRESS}:7447\"\n");
    let text = format!(
        "extends = {:?}\n{}\n",
        config("python/hw4_s1_python").display().to_string(),
        on_host(&host, "controller", "")
    );
    write(dir, "hw4_s1_python_remote.toml", &text)
}

/// The agent's process running the Python controller.
fn python_process(agent: &Agent) -> Option<u32> {
    children(agent.pid())
        .into_iter()
        .find(|(_, cmd)| cmd.contains("vsc_sliding_mode.py") && cmd.contains("--launch"))
        .map(|(pid, _)| pid)
}

/// The Python controller, an external program, described and run on the agent (the
/// run's side has no Python that could): hw4_s1 gives the log of the same scenario run
/// on one machine byte for byte, with the same summary of its components and events.
#[test]
fn the_python_controller_on_the_agent_gives_the_local_log_byte_for_byte() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-python");
    let bin = python_bin();
    let local = dir.join("local");
    let path = std::env::var_os("PATH").unwrap_or_default();
    let local_path =
        std::env::join_paths(std::iter::once(bin.clone()).chain(std::env::split_paths(&path)))
            .expect("PATH");
    let local_run = common::orchestrator()
        .env("PATH", &local_path)
        .arg(config("python/hw4_s1_python"))
        .arg("--out")
        .arg(&local)
        .bounded_output()
        .expect("the local run");
    let local_code = local_run.status.code();
    assert!(
        matches!(local_code, Some(0 | 4)),
        "{}",
        String::from_utf8_lossy(&local_run.stderr)
    );
    let allowed = python_command();
    let agent = Agent::start_allowing(&ns, &dir, &["--allow-command", &allowed], Some(&bin));
    let remote = dir.join("remote");
    let output = orchestrator_in(&ns, &python_remote(&dir), &remote, &[])
        .bounded_output()
        .expect("the remote run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        local_code,
        "{stderr}\nagent:\n{}",
        agent.stderr_text()
    );
    let local_log = std::fs::read(local.join("log.csv")).expect("local log");
    let remote_log = std::fs::read(remote.join("log.csv")).expect("remote log");
    assert!(local_log.len() > 1000);
    assert!(
        local_log == remote_log,
        "log.csv differs with the Python controller remote"
    );
    let events = "transport  datagram events (external component 'controller'";
    for (what, stdout) in [("local", &local_run.stdout), ("remote", &output.stdout)] {
        let stdout = String::from_utf8_lossy(stdout);
        assert!(stdout.contains(events), "{what}:\n{stdout}");
    }
    let (local_summary, remote_summary) = (summary_of(&local), summary_of(&remote));
    assert_eq!(verdicts(&local_summary), verdicts(&remote_summary));
    assert_eq!(remote_summary["events"], "datagram");
    assert_eq!(
        remote_summary["components"][3]["kind"],
        "external vsc_sliding_mode"
    );
    // Their kinds, roles, design results and final outputs (not their times or pids).
    let described = |summary: &serde_json::Value| -> Vec<String> {
        let fields = [
            "name",
            "kind",
            "role",
            "calculated_parameters",
            "final_outputs",
        ];
        let list = summary["components"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        list.iter()
            .flat_map(|c| fields.map(|f| c[f].to_string()))
            .collect()
    };
    assert_eq!(described(&local_summary), described(&remote_summary));
    assert!(described(&remote_summary).len() >= 20);
    let network = &remote_summary["network"]["ecu"];
    eprintln!("the Python controller remote, network part of a hand-off: {network}");
    assert!(
        network["hand_offs"].as_u64().expect("hand-offs") >= 9_999,
        "{network}"
    );
    let agent_log = agent.stderr_text();
    assert!(
        agent_log.contains("described 'controller' of host 'ecu'"),
        "{agent_log}"
    );
    assert!(
        wait_until(Duration::from_secs(10), || std::fs::read_dir(&agent.work)
            .map(|d| d.count() == 0)
            .unwrap_or(true)),
        "the agent's work folder still holds a run"
    );
}

/// `--allow fmu` over tcp/ is refused: anyone reaching the port could send native code.
#[test]
fn an_agent_takes_fmus_only_over_tls() {
    let output = common::orchestrator()
        .args(["agent", "--listen", "tcp/127.0.0.1:7447", "--insecure"])
        .args(["--allow", &format!("{CONTROLLER_KIND},fmu")])
        .bounded_output()
        .expect("the agent");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--allow fmu") && stderr.contains("tls/"),
        "{stderr}"
    );
}

/// Where a run of another build would send its request: a relay in the agent's
/// namespace that forwards to the agent and alters each `"fingerprint":N` the run sends.
const RELAY_PORT: u16 = 7448;

/// The bytes of a run's side of a link, with the last digit of each fingerprint in a
/// request changed (same length: zenoh over tcp/ frames by length, with no checksum of
/// its own); a possible beginning of one is held until its end comes (or a short wait).
#[derive(Default)]
struct Alter {
    held: Vec<u8>,
    altered: usize,
}

impl Alter {
    const PATTERN: &'static [u8] = b"\"fingerprint\":";

    /// What may go on now of what came.
    fn push(&mut self, chunk: &[u8]) -> Vec<u8> {
        self.held.extend_from_slice(chunk);
        let find = |hay: &[u8]| {
            hay.windows(Self::PATTERN.len())
                .position(|w| w == Self::PATTERN)
        };
        let mut from = 0;
        let mut open = None;
        while let Some(at) = find(&self.held[from..]).map(|p| p + from) {
            let digits = at + Self::PATTERN.len();
            let end = digits
                + self.held[digits..]
                    .iter()
                    .take_while(|b| b.is_ascii_digit())
                    .count();
            if end == self.held.len() {
                open = Some(at);
                break;
            }
            if end > digits {
                // Down by one (0 up): never beyond u64.
                let d = &mut self.held[end - 1];
                *d = if *d > b'0' { *d - 1 } else { b'1' };
                self.altered += 1;
            }
            from = end;
        }
        let keep = open.unwrap_or_else(|| {
            let len = self.held.len();
            (1..Self::PATTERN.len())
                .rev()
                .find(|&n| len >= n && self.held.ends_with(&Self::PATTERN[..n]))
                .map_or(len, |n| len - n)
        });
        self.held.drain(..keep).collect()
    }

    fn flush(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.held)
    }
}

#[test]
fn the_relay_alters_fingerprints_across_reads() {
    let text = br#"{"x":1,"fingerprint":1234567,"y":"fingerprint","fingerprint":90}"#;
    for cut in 0..text.len() {
        let mut alter = Alter::default();
        let mut out = alter.push(&text[..cut]);
        out.extend(alter.push(&text[cut..]));
        out.extend(alter.flush());
        assert_eq!(
            out, br#"{"x":1,"fingerprint":1234566,"y":"fingerprint","fingerprint":91}"#,
            "cut at {cut}"
        );
        assert_eq!(alter.altered, 2);
    }
}

/// The relay: its thread enters the agent's network namespace (only that thread) and
/// serves each connection with two more; all end when it is dropped.
struct Relay {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    altered: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Relay {
    fn start(ns: &Namespaces) -> Relay {
        use std::net::{TcpListener, TcpStream};
        use std::sync::atomic::{AtomicBool, AtomicUsize};
        use std::sync::Arc;
        let stop = Arc::new(AtomicBool::new(false));
        let altered = Arc::new(AtomicUsize::new(0));
        let netns = PathBuf::from("/var/run/netns").join(&ns.agent);
        let (tx, rx) = std::sync::mpsc::channel();
        let (s, a) = (stop.clone(), altered.clone());
        let thread = std::thread::spawn(move || {
            let listener = (|| -> std::io::Result<TcpListener> {
                let file = std::fs::File::open(&netns)?;
                nix::sched::setns(&file, nix::sched::CloneFlags::CLONE_NEWNET)?;
                let listener = TcpListener::bind((AGENT_ADDRESS, RELAY_PORT))?;
                listener.set_nonblocking(true)?;
                Ok(listener)
            })();
            let listener = match listener {
                Ok(l) => {
                    let _ = tx.send(Ok(()));
                    l
                }
                Err(e) => {
                    let _ = tx.send(Err(e.to_string()));
                    return;
                }
            };
            let mut pipes = Vec::new();
            while !s.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((run, _)) => {
                        // Made on this thread: in the agent's namespace.
                        let Ok(agent) = TcpStream::connect((AGENT_ADDRESS, 7447)) else {
                            continue;
                        };
                        let (Ok(run2), Ok(agent2)) = (run.try_clone(), agent.try_clone()) else {
                            continue;
                        };
                        let (s1, s2, a1) = (s.clone(), s.clone(), a.clone());
                        pipes.push(std::thread::spawn(move || {
                            forward(run, agent, &s1, Some(&a1))
                        }));
                        pipes.push(std::thread::spawn(move || forward(agent2, run2, &s2, None)));
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(10))
                    }
                    Err(_) => break,
                }
            }
            for p in pipes {
                let _ = p.join();
            }
        });
        let ready = rx.recv_timeout(COMMAND_TIMEOUT).expect("the relay starts");
        ready.expect("the relay listens in the agent's namespace");
        Relay {
            stop,
            altered,
            thread: Some(thread),
        }
    }

    fn altered(&self) -> usize {
        self.altered.load(Ordering::Relaxed)
    }
}

/// Copies `from` to `to` until either ends or `stop`; alters fingerprints when `altered`
/// counts them.
fn forward(
    mut from: std::net::TcpStream,
    mut to: std::net::TcpStream,
    stop: &std::sync::atomic::AtomicBool,
    altered: Option<&std::sync::atomic::AtomicUsize>,
) {
    use std::io::{Read, Write};
    let _ = from.set_read_timeout(Some(Duration::from_millis(20)));
    let mut alter = Alter::default();
    let mut buffer = vec![0u8; 64 * 1024];
    while !stop.load(Ordering::Relaxed) {
        let out = match from.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) if altered.is_some() => alter.push(&buffer[..n]),
            Ok(n) => buffer[..n].to_vec(),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                alter.flush()
            }
            Err(_) => break,
        };
        if let Some(count) = altered {
            count.store(alter.altered, Ordering::Relaxed);
        }
        if !out.is_empty() && to.write_all(&out).is_err() {
            break;
        }
    }
    let _ = to.write_all(&alter.flush());
    let _ = to.shutdown(std::net::Shutdown::Both);
    let _ = from.shutdown(std::net::Shutdown::Both);
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A run whose request says another fingerprint than the agent's build gives its
/// component (a run of another build, as the relay makes it) is refused at the start:
/// exit 1 within the start-up timeout, naming the host and the component; nothing of it
/// stays on the agent.
#[test]
fn a_run_of_another_build_is_refused_at_the_start() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-fingerprint");
    let agent = Agent::start(&ns, CONTROLLER_KIND, &dir);
    let relay = Relay::start(&ns);
    let host = format!("[hosts.ecu]\nendpoint = \"tcp/{AGENT_ADDRESS}:{RELAY_PORT}\"\n");
    let config = variant(&dir, "hw4_s1", &on_host(&host, "controller", ""));
    let started = Instant::now();
    let output = orchestrator_in(&ns, &config, &dir.join("out"), &[])
        .bounded_output()
        .expect("the run");
    let took = started.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr);
    eprintln!("another build refused in {took:?}:\n{stderr}");
    assert!(relay.altered() >= 1, "the relay altered no fingerprint");
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("host 'ecu' refuses component 'controller'")
            && stderr.contains("model description differs"),
        "{stderr}\nagent:\n{}",
        agent.stderr_text()
    );
    // hw4_s1's start-up timeout (the default).
    assert!(took < Duration::from_secs(10), "{took:?}");
    assert!(
        wait_until(Duration::from_secs(10), || agent
            .component("controller")
            .is_none()
            && std::fs::read_dir(&agent.work)
                .map(|d| d.count() == 0)
                .unwrap_or(true)),
        "the agent kept the refused run's component or folder"
    );
}

/// A command the agent is not told to allow is refused when the scenario is loaded
/// (where it would be described), naming the host, the component and the allowed
/// commands; nothing is started there.
#[test]
fn an_external_program_not_allowed_is_refused_at_the_start() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-python-refused");
    let agent = Agent::start_allowing(
        &ns,
        &dir,
        &[
            "--allow",
            CONTROLLER_KIND,
            "--allow-command",
            "sh /opt/other.sh",
        ],
        None,
    );
    let output = orchestrator_in(&ns, &python_remote(&dir), &dir.join("out"), &[])
        .bounded_output()
        .expect("the run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    // A config error, as a program that cannot be described here is.
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let expected = format!(
        "host 'ecu' refuses component 'controller': command `{}` is not allowed there (allowed commands: `",
        python_command()
    );
    for s in [
        expected.as_str(),
        "components.controller.command",
        "sh /opt/other.sh`)",
    ] {
        assert!(stderr.contains(s), "no {s} in:\n{stderr}");
    }
    assert!(!dir.join("out").join("log.csv").exists());
    assert!(
        children(agent.pid()).is_empty(),
        "the agent started {:?}",
        children(agent.pid())
    );
    let left: Vec<_> = std::fs::read_dir(&agent.work)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "the agent's work folder holds {left:?}");
}

/// The Python controller killed, then stopped, on the agent: named with the host and
/// the component within the step timeout + 1 s, as a remote built-in kind is.
#[test]
fn the_python_controller_on_the_agent_that_dies_or_hangs_is_named() {
    for (signal, says) in [
        ("KILL", &["died", "SIGKILL"][..]),
        ("STOP", &["timed out"][..]),
    ] {
        let Some(ns) = namespaces() else { return };
        let dir = scratch(&format!("remote-python-{signal}"));
        let bin = python_bin();
        let allowed = python_command();
        let agent = Agent::start_allowing(&ns, &dir, &["--allow-command", &allowed], Some(&bin));
        let config = python_remote(&dir);
        fault_in_run(
            &ns,
            &dir,
            agent,
            &config,
            python_process,
            |_, _, component| send_signal(component, signal),
            says,
        );
    }
}

/// An external component on a host the scenario has no table for is named at load (its
/// program would be described there), not described here; no namespaces needed.
#[test]
fn an_external_program_on_an_unknown_host_is_named_at_load() {
    let dir = scratch("remote-python-unknown-host");
    let text = format!(
        "extends = {:?}\n[components.controller]\nhost = \"nowhere\"\n",
        config("python/hw4_s1_python").display().to_string()
    );
    let config = write(&dir, "unknown_host.toml", &text);
    let output = common::orchestrator()
        .arg("check")
        .arg(&config)
        .bounded_output()
        .expect("check");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    for s in [
        "components.controller.host",
        "unknown host 'nowhere' (an external program is described on its host)",
        "no [hosts.NAME] table",
    ] {
        assert!(stderr.contains(s), "no {s} in:\n{stderr}");
    }
}

/// The agent's allowlist of commands is checked before it listens: `external` is no
/// kind for `--allow`, and a command line that cannot be split or whose program is not
/// found is named (exit 2, nothing bound).
#[test]
fn an_agent_refuses_a_command_allowlist_it_cannot_use() {
    let dir = scratch("agent-allow-command");
    for (allow, says) in [
        (
            &["--allow", "external"][..],
            "--allow-command 'python3 /opt/ctl.py'",
        ),
        (&["--allow-command", "sh 'x"][..], "a quote is not closed"),
        (
            &["--allow-command", "no-such-program-here /x.py"][..],
            "program 'no-such-program-here' is not found on the agent's PATH",
        ),
    ] {
        let output = common::orchestrator()
            .args(["agent", "--listen", "tcp/127.0.0.1:7447", "--insecure"])
            .args(allow)
            .arg("--work-dir")
            .arg(dir.join("work"))
            .bounded_output()
            .expect("the agent");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{allow:?}: {stderr}");
        assert!(stderr.contains(says), "{allow:?}: no {says} in:\n{stderr}");
        assert!(output.stdout.is_empty(), "it listened: {allow:?}");
    }
}

/// One row of bench's network table: its host and its figures (hand-offs, p50, p99,
/// floor p50, floor p99, x floor, p99 x), read from the right (a hosting's label may hold
/// spaces).
fn network_row(line: &str) -> Option<(String, [f64; 7])> {
    let words: Vec<&str> = line.split_whitespace().collect();
    if words.len() < 9 {
        return None;
    }
    let numbers: Vec<f64> = words[words.len() - 7..]
        .iter()
        .map(|w| w.parse().ok())
        .collect::<Option<_>>()?;
    let host = words[words.len() - 8].to_string();
    Some((host, numbers.try_into().ok()?))
}

/// `bench CONFIG` of hw4_s1 with the controller on the agent's host prints, for each way
/// it hosts the run, the network part of a hand-off to the host beside zenoh's own round
/// trip over the same link measured in the same runs, and their ratio.
#[test]
fn bench_prints_the_network_part_beside_zenohs_floor() {
    let Some(ns) = namespaces() else { return };
    let dir = scratch("remote-bench");
    let agent = Agent::start(&ns, &format!("{PLANT_KIND},{CONTROLLER_KIND}"), &dir);
    // 2 s at 1 ms: two thousand hand-offs per run.
    let config = remote_variant(&dir, "controller", "[run]\nstop_time = 2.0\n");
    let mut command = Command::new("ip");
    command
        .args(["netns", "exec", &ns.run])
        .arg(env!("CARGO_BIN_EXE_orchestrator"))
        .arg("bench")
        .arg(&config)
        .args([
            "--quick",
            "--rounds",
            "2",
            "--components",
            "0",
            "--steps",
            "1000",
        ])
        .current_dir(common::repo());
    let output = command.bounded_output().expect("bench");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}\nagent:\n{}",
        String::from_utf8_lossy(&output.stderr),
        agent.stderr_text()
    );
    eprintln!("{stdout}");
    let table = stdout
        .split("network part of a hand-off to another host")
        .nth(1)
        .unwrap_or_else(|| panic!("no network table:\n{stdout}"));
    let rows: Vec<(String, String, [f64; 7])> = table
        .lines()
        .skip(2)
        .map_while(|l| network_row(l).map(|(host, n)| (l.to_string(), host, n)))
        .collect();
    // defaults, the sources in-process, in-process (the controller stays remote).
    assert_eq!(rows.len(), 3, "{table}");
    assert!(rows[0].0.starts_with("defaults"), "{table}");
    for (line, host, n) in &rows {
        let [hand_offs, p50, p99, floor_p50, floor_p99, ratio, ratio_p99] = *n;
        assert_eq!(host, "ecu", "{line}");
        // Two rounds of two thousand steps each.
        assert!((3998.0..=4002.0).contains(&hand_offs), "{line}");
        assert!(0.0 < p50 && p50 <= p99, "{line}");
        assert!(0.0 < floor_p50 && floor_p50 <= floor_p99, "{line}");
        assert!((ratio - p50 / floor_p50).abs() < 0.01, "{line}");
        assert!((ratio_p99 - p99 / floor_p99).abs() < 0.01, "{line}");
    }
}
