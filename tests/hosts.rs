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
    for f in ["run.pem", "run.key", "ca.pem"] {
        write(&dir, f, "-----BEGIN CERTIFICATE-----\n");
    }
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
