//! Components on another machine: an `orchestrator agent` in one network namespace, the
//! run in another, joined by a veth pair (192.0.2.1 and .2, TEST-NET), as two machines on
//! a cable. hw4_s1 with the controller, then the plant, on the other host gives the log
//! of the same run on one machine byte for byte; faults (a kind not allowed, a component
//! or the agent killed, the link cut, the orchestrator killed) are named within bounds.
//! Skipped, saying why, where namespaces cannot be made (not root, no `ip`).

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use common::{alive, children, config, scratch, send_signal, variant, wait_until, Bounded};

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
        let work = dir.join("agent-work");
        let stderr = dir.join("agent.stderr");
        let mut child = Command::new("ip")
            .args(["netns", "exec", &ns.agent])
            .arg(env!("CARGO_BIN_EXE_orchestrator"))
            .arg("agent")
            .args(listen)
            .args(["--allow", allow])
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
    let mut agent = Agent::start(&ns, &format!("{PLANT_KIND},{CONTROLLER_KIND}"), &dir);
    let config = remote_variant(&dir, "controller", "");
    let out = dir.join("out");
    let mut run = orchestrator_in(&ns, &config, &out, &["--set", "run.stop_time=600"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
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
    stepping(&out, &agent);
    let at = Instant::now();
    fault(&ns, &mut agent, component);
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
    // A stranger: its own authority signed its certificate; it trusts the agent's.
    let other = init_keys(&dir, "other-keys");
    let stranger_dir = scratch("remote-tls-stranger");
    let stranger = variant(
        &stranger_dir,
        "hw4_s1",
        &on_host(&tls_host(&other, &keys), "controller", ""),
    );
    let started = Instant::now();
    let output = orchestrator_in(&ns, &stranger, &stranger_dir.join("out"), &[])
        .bounded_output()
        .expect("the stranger's run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    eprintln!("a stranger refused in {:?}: {stderr}", started.elapsed());
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("'ecu'") && stderr.contains("refusing this run's certificate"),
        "{stderr}"
    );
    assert!(agent.component("controller").is_none());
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
