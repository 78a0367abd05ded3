//! `[hosts.NAME]` and `host = "NAME"`: components on other machines. The scenario's
//! mistakes are refused by `check` with file, line and key; a component without a host
//! (or on `host = "local"`) runs here exactly as before.

mod common;

use common::Bounded;
use common::{orchestrator, run, scratch, write};

const SCENARIO: &str = r#"
connections = ["driver.delta_f -> plant.delta_f"]

[run]
stop_time = 0.5

[hosts.ecu]
endpoint = "tcp/192.0.2.7:7447"

[components.plant]
kind = "linear_bicycle"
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

struct Checked {
    code: Option<i32>,
    stderr: String,
    path: String,
}

fn check(name: &str, text: &str, overrides: &[&str]) -> Checked {
    let dir = scratch(name);
    let path = write(&dir, "scenario.toml", text);
    let mut command = orchestrator();
    command.arg("check").arg(&path);
    for o in overrides {
        command.arg("--set").arg(o);
    }
    let output = command.bounded_output().expect("orchestrator runs");
    Checked {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        path: path.display().to_string(),
    }
}

/// `SCENARIO` with `from` (which must occur) replaced.
fn with(from: &str, to: &str) -> String {
    assert!(SCENARIO.contains(from), "{from}");
    SCENARIO.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

/// Asserts a refusal with exit code 2 at the line holding `line_needle`, naming `key`,
/// saying `message`.
fn assert_refused(name: &str, text: &str, line_needle: &str, key: &str, message: &str) {
    let c = check(name, text, &[]);
    assert_eq!(c.code, Some(2), "{name}: {}", c.stderr);
    let at = format!("{}:{}:", c.path, line_of(text, line_needle));
    let found = c
        .stderr
        .lines()
        .any(|l| l.contains(&at) && l.contains(&format!("key '{key}'")) && l.contains(message));
    assert!(
        found,
        "{name}: expected '{at}' key '{key}' '{message}' in:\n{}",
        c.stderr
    );
}

const DRIVER: &str = "form = \"constant\"";

#[test]
fn a_component_on_a_known_host_passes_check() {
    let text = with(DRIVER, "form = \"constant\"\nhost = \"ecu\"");
    let c = check("hosts_valid", &text, &[]);
    assert_eq!(c.code, Some(0), "{}", c.stderr);
    let tls = with(
        "endpoint = \"tcp/192.0.2.7:7447\"",
        "endpoint = \"tls/[2001:db8::7]:7447\"\ncertificate = \"run.pem\"\nkey = \"run.key\"\nca = \"ca.pem\"",
    );
    let dir = scratch("hosts_valid_tls");
    // Real keys: `check` reads the run's certificate's dates.
    init_keys(&dir, &["2001:db8::7"]);
    let path = write(&dir, "scenario.toml", &tls);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .arg("--set")
        .arg("components.plant.host=\"ecu\"")
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The keys of `agent --init` for host `ecu` in `dir` (as the library makes them).
fn init_keys(dir: &std::path::Path, names: &[&str]) -> net::pki::Initialized {
    net::pki::init(
        dir,
        &net::pki::AgentInit {
            host: "ecu".into(),
            names: names.iter().map(|n| n.to_string()).collect(),
            port: 7447,
            valid_for: net::pki::DEFAULT_VALIDITY,
        },
    )
    .expect("init")
}

#[test]
fn an_unknown_host_is_refused_with_a_suggestion() {
    let text = with(DRIVER, "form = \"constant\"\nhost = \"ecv\"");
    assert_refused(
        "hosts_unknown",
        &text,
        "host = \"ecv\"",
        "components.driver.host",
        "unknown host 'ecv'; known hosts: ecu; did you mean 'ecu'?",
    );
}

#[test]
fn a_host_set_on_the_command_line_is_checked_too() {
    let c = check(
        "hosts_set_unknown",
        SCENARIO,
        &["components.driver.host=\"rig\""],
    );
    assert_eq!(c.code, Some(2), "{}", c.stderr);
    assert!(
        c.stderr.contains("unknown host 'rig'") && c.stderr.contains("--set #1"),
        "{}",
        c.stderr
    );
    let c = check(
        "hosts_set_endpoint",
        SCENARIO,
        &["hosts.ecu.endpoint=\"tcp/192.0.2.7\""],
    );
    assert_eq!(c.code, Some(2), "{}", c.stderr);
    assert!(c.stderr.contains("the port is missing"), "{}", c.stderr);
}

#[test]
fn bad_locators_are_refused() {
    for (name, endpoint, message) in [
        (
            "hosts_udp",
            "udp/192.0.2.7:7447",
            "protocol 'udp' is not one the bench links over",
        ),
        ("hosts_no_proto", "192.0.2.7:7447", "is not a zenoh locator"),
        ("hosts_port", "tcp/192.0.2.7:99999", "is not a port"),
        ("hosts_ip", "tcp/192.0.2.777:7447", "is not an IPv4 address"),
    ] {
        let text = with("tcp/192.0.2.7:7447", endpoint);
        assert_refused(name, &text, "endpoint =", "hosts.ecu.endpoint", message);
    }
}

#[test]
fn tls_needs_all_three_files_and_tcp_takes_none() {
    let text = with("tcp/192.0.2.7:7447", "tls/192.0.2.7:7447");
    assert_refused(
        "hosts_tls_missing",
        &text,
        "[hosts.ecu]",
        "hosts.ecu.certificate",
        "'certificate' is missing: a tls/ endpoint needs the run's certificate",
    );
    let text = with(
        "tcp/192.0.2.7:7447\"",
        "tcp/192.0.2.7:7447\"\nca = \"ca.pem\"",
    );
    assert_refused(
        "hosts_tcp_tls",
        &text,
        "ca = ",
        "hosts.ecu.ca",
        "is a TLS setting, but the endpoint is tcp/",
    );
    let text = with(
        "tcp/192.0.2.7:7447\"",
        "tls/192.0.2.7:7447\"\ncertificate = \"nowhere.pem\"\nkey = \"k\"\nca = \"c\"",
    );
    let c = check("hosts_tls_nofile", &text, &[]);
    assert_eq!(c.code, Some(2), "{}", c.stderr);
    assert!(c.stderr.contains("nowhere.pem"), "{}", c.stderr);
}

#[test]
fn host_table_mistakes_are_refused() {
    let text = with("[hosts.ecu]\n", "[hosts.ecu]\nendpiont = \"x\"\n");
    assert_refused(
        "hosts_key",
        &text,
        "endpiont",
        "hosts.ecu.endpiont",
        "did you mean 'endpoint'?",
    );
    let text = with("endpoint = \"tcp/192.0.2.7:7447\"\n", "");
    assert_refused(
        "hosts_no_endpoint",
        &text,
        "[hosts.ecu]",
        "hosts.ecu",
        "'endpoint' is missing",
    );
    let text = with("[hosts.ecu]", "[hosts.local]");
    assert_refused(
        "hosts_local",
        &text,
        "[hosts.local]",
        "hosts.local",
        "is this machine's name",
    );
    let text = with(
        DRIVER,
        "form = \"constant\"\nhost = \"ecu\"\nhosting = \"in-process\"",
    );
    assert_refused(
        "hosts_in_process",
        &text,
        "host = \"ecu\"",
        "components.driver.host",
        "cannot also be hosted in-process",
    );
}

#[test]
fn a_remote_component_is_refused_before_anything_starts_naming_it_and_its_host() {
    let dir = scratch("hosts_run_remote");
    let text = with(DRIVER, "form = \"constant\"\nhost = \"ecu\"");
    let path = write(&dir, "scenario.toml", &text);
    let out = dir.join("runs");
    let output = orchestrator()
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains("'driver'") && stderr.contains("host 'ecu' (tcp/192.0.2.7:7447)"),
        "{stderr}"
    );
}

#[test]
fn a_component_on_the_local_host_runs_as_one_without_a_host() {
    let dir = scratch("hosts_local_run");
    let plain = write(&dir, "plain.toml", SCENARIO);
    let local = write(
        &dir,
        "local.toml",
        &with(DRIVER, "form = \"constant\"\nhost = \"local\""),
    );
    let a = run(&plain, &[]);
    a.assert_ok();
    let b = run(&local, &[]);
    b.assert_ok();
    assert_eq!(a.log_bytes(), b.log_bytes(), "the logs differ");
    // And a remote component brought back with --set.
    let remote = write(
        &dir,
        "remote.toml",
        &with(DRIVER, "form = \"constant\"\nhost = \"ecu\""),
    );
    let c = run(&remote, &["--set", "components.driver.host=\"local\""]);
    c.assert_ok();
    assert_eq!(a.log_bytes(), c.log_bytes(), "the logs differ");
}

/// An override may hold a remote component's inputs and outputs (on this side of the
/// link), not set its tunable parameters: the agent sets none during a run.
#[test]
fn a_remote_components_tunable_parameter_is_not_overridden() {
    let dir = scratch("hosts_tunable_remote");
    let hw4 = common::config("hw4_s1");
    let text = format!(
        "extends = {:?}\n\n[hosts.ecu]\nendpoint = \"tcp/192.0.2.7:7447\"\n\n[components.controller]\nhost = \"ecu\"\n\n[[overrides]]\nat = 1.0\nsignal = \"controller.K\"\nvalue = 20.0\n",
        hw4.display().to_string()
    );
    let path = write(&dir, "remote_tunable.toml", &text);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("component 'controller' runs on host 'ecu', and a tunable parameter is set only on components of this machine"),
        "{stderr}"
    );
    // Its output, held here, is fine.
    let output_held = text.replace("controller.K", "controller.M_z");
    let path = write(&dir, "remote_output.toml", &output_held);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("orchestrator runs");
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// `SCENARIO` with the driver on `ecu` over TLS with `certificate`, `key` and `ca`.
fn over_tls(certificate: &str, key: &str) -> String {
    with(DRIVER, "form = \"constant\"\nhost = \"ecu\"").replacen(
        "endpoint = \"tcp/192.0.2.7:7447\"",
        &format!("endpoint = \"tls/192.0.2.7:7447\"\ncertificate = \"{certificate}\"\nkey = \"{key}\"\nca = \"ca.pem\""),
        1,
    )
}

/// The real binary: `agent --init`, then `agent --issue-run` signs another run
/// certificate with the same authority into another folder, prints where each file goes
/// and the table, and a scenario beside those files passes `check`; it never replaces a
/// file, and a certificate may not outlive its authority.
#[test]
fn agent_issue_run_signs_another_run_certificate_and_never_replaces_one() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("agent_issue_run");
    let keys = dir.join("keys");
    let init = orchestrator()
        .args(["agent", "--init"])
        .arg(&keys)
        .args(["--host", "ecu", "--names", "192.0.2.7", "--days", "60"])
        .bounded_output()
        .expect("agent --init");
    assert!(
        init.status.success(),
        "{}",
        String::from_utf8_lossy(&init.stderr)
    );
    assert!(keys.join("agent.json").is_file());
    let laptop = dir.join("laptop");
    let issue = |days: &str| {
        orchestrator()
            .args(["agent", "--issue-run"])
            .arg(&keys)
            .args(["--name", "laptop-anna", "--days", days, "--out"])
            .arg(&laptop)
            .bounded_output()
            .expect("agent --issue-run")
    };
    let issued = issue("20");
    let stdout = String::from_utf8_lossy(&issued.stdout);
    assert!(
        issued.status.success(),
        "{}",
        String::from_utf8_lossy(&issued.stderr)
    );
    let table = "[hosts.ecu]\nendpoint = \"tls/192.0.2.7:7447\"\ncertificate = \"run-laptop-anna.pem\"\nkey = \"run-laptop-anna.key\"\nca = \"ca.pem\"\n";
    for needle in [
        table,
        "run-laptop-anna.key",
        "PRIVATE",
        "no revocation",
        "laptop",
    ] {
        assert!(stdout.contains(needle), "'{needle}' not in:\n{stdout}");
    }
    let key = laptop.join("run-laptop-anna.key");
    assert_eq!(
        std::fs::metadata(&key).unwrap().permissions().mode() & 0o777,
        0o600
    );
    assert_eq!(
        std::fs::read(laptop.join("ca.pem")).unwrap(),
        std::fs::read(keys.join("ca.pem")).unwrap()
    );
    // The folder is all a run needs; its certificate ends within 30 days: a note.
    let scenario = write(
        &laptop,
        "scenario.toml",
        &over_tls("run-laptop-anna.pem", "run-laptop-anna.key"),
    );
    let checked = orchestrator()
        .arg("check")
        .arg(&scenario)
        .bounded_output()
        .expect("check");
    let out = String::from_utf8_lossy(&checked.stdout);
    assert_eq!(
        checked.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&checked.stderr)
    );
    assert!(
        out.contains("note: hosts.ecu: the run's certificate expires on")
            && out.contains("--issue-run"),
        "{out}"
    );

    // Again: refused, exit 2, the key untouched.
    let before = std::fs::read(&key).unwrap();
    let again = issue("20");
    let why = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{why}");
    assert!(
        why.contains("exists already") && why.contains("nothing was written"),
        "{why}"
    );
    assert_eq!(std::fs::read(&key).unwrap(), before);
    // Longer than the authority (60 days): refused, nothing written.
    let other = orchestrator()
        .args(["agent", "--issue-run"])
        .arg(&keys)
        .args(["--name", "ci-runner-3", "--days", "90"])
        .bounded_output()
        .expect("agent --issue-run");
    let why = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{why}");
    assert!(why.contains("outlive its authority"), "{why}");
    assert!(!keys.join("run-ci-runner-3.pem").exists());
    // No --name: said so.
    let unnamed = orchestrator()
        .args(["agent", "--issue-run"])
        .arg(&keys)
        .bounded_output()
        .expect("agent --issue-run");
    let why = String::from_utf8_lossy(&unnamed.stderr);
    assert_eq!(unnamed.status.code(), Some(2), "{why}");
    assert!(why.contains("--name is missing"), "{why}");
}

/// A run certificate past its validity is named by `check` and by the run (before any
/// connection, which over TLS would only time out), with the date it expired on.
#[test]
fn an_expired_run_certificate_is_named_at_check_and_at_run() {
    let dir = scratch("hosts_expired");
    let keys = init_keys(&dir, &["192.0.2.7"]);
    let now = net::pki::now().unwrap();
    let day = std::time::Duration::from_secs(24 * 3600);
    let expired = net::pki::issue_run(
        &keys.dir,
        &net::pki::IssueRun {
            name: "old".into(),
            lifetime: net::pki::Lifetime::Between {
                not_before: now - day * 10,
                not_after: now - day * 2,
            },
            out: None,
        },
    )
    .expect("an expired certificate");
    let on = net::pki::day(expired.validity.not_after);
    // A start-up timeout longer than the test's bound below: a refusal found only by
    // waiting for the agent would take that long.
    let text = over_tls("run-old.pem", "run-old.key").replacen(
        "stop_time = 0.5",
        "stop_time = 0.5\nstartup_timeout = 60",
        1,
    );
    let path = write(&dir, "scenario.toml", &text);
    let checked = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("check");
    let stderr = String::from_utf8_lossy(&checked.stderr);
    assert_eq!(checked.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("hosts.ecu: the run's certificate")
            && stderr.contains(&format!("expired on {on}"))
            && stderr.contains("--issue-run"),
        "{stderr}"
    );
    let started = std::time::Instant::now();
    let ran = orchestrator()
        .arg(&path)
        .arg("--out")
        .arg(dir.join("runs"))
        .bounded_output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert!(!ran.status.success(), "{stderr}");
    assert!(
        stderr.contains("'driver'")
            && stderr.contains("host 'ecu'")
            && stderr.contains(&format!("expired on {on}")),
        "{stderr}"
    );
    // Said before any wait for an answer (the start-up timeout is 60 s).
    assert!(
        started.elapsed() < std::time::Duration::from_secs(30),
        "{:?}",
        started.elapsed()
    );
}

/// An agent given a certificate past its dates says so and does not listen: every run's
/// handshake would refuse it, which a run sees only as silence.
#[test]
fn an_agent_with_an_expired_certificate_says_so_and_does_not_listen() {
    let dir = scratch("hosts_agent_expired");
    let keys = init_keys(&dir, &["192.0.2.7"]);
    let now = net::pki::now().unwrap();
    let day = std::time::Duration::from_secs(24 * 3600);
    let expired = net::pki::issue_run(
        &keys.dir,
        &net::pki::IssueRun {
            name: "old".into(),
            lifetime: net::pki::Lifetime::Between {
                not_before: now - day * 10,
                not_after: now - day * 2,
            },
            out: None,
        },
    )
    .expect("an expired certificate");
    let on = net::pki::day(expired.validity.not_after);
    let agent = |certificate: &str, key: &str| {
        orchestrator()
            .args([
                "agent",
                "--listen",
                "tls/127.0.0.1:7447",
                "--allow",
                "nonlinear_bicycle",
            ])
            .arg("--certificate")
            .arg(keys.dir.join(certificate))
            .arg("--key")
            .arg(keys.dir.join(key))
            .arg("--ca")
            .arg(keys.dir.join(net::pki::CA_CERTIFICATE))
            .arg("--work-dir")
            .arg(dir.join("agent-work"))
            .bounded_output()
            .expect("agent")
    };
    let refused = agent("run-old.pem", "run-old.key");
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the agent's certificate (--certificate)")
            && stderr.contains(&format!("expired on {on}"))
            && stderr.contains("--init"),
        "{stderr}"
    );
    assert!(
        !String::from_utf8_lossy(&refused.stdout).contains("listening on"),
        "it did not listen"
    );
}
