//! Verdicts end to end: every check on signals whose values are known in closed form, the
//! table and the exit code, config errors with file, line and key, a run that stops
//! early, a verdict on a signal the log does not select, and verdicts evaluated from what
//! the master observed agreeing with the log. Short runs, in-process.

mod common;

use common::Bounded;
use common::{orchestrator, run, scratch, write, EXIT_VERDICT};
use serde_json::Value;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// A driver whose steering-wheel angle is 0 to 1 s, ramps to 10 deg at 2 s, holds it to
/// 3 s and is back at 0 at 3.5 s (a table, linear between), with a preceding vehicle 40 m
/// ahead at 20 m/s and a "speed" of 10 m/s for the gap checks; 4 s at h = 10 ms.
const SCENARIO: &str = r#"
[run]
stop_time = 4.0
step_size = 0.01
hosting = "in-process"

[components.driver]
kind = "steering_maneuver"
form = "table"
table = { units = ["s", "deg"], rows = [[0, 0], [1, 0], [2, 10], [3, 10], [3.5, 0]] }

[components.lead]
kind = "preceding_vehicle"
form = "constant"
initial = 20

[components.lead.start]
s_p = 40

[components.speed]
kind = "set_speed"
form = "constant"
initial = 10
"#;

const VERDICTS: &str = r#"
[verdicts.min]
signal = "driver.delta_sw"
check = "min"
min_deg = -0.001

[verdicts.max]
signal = "driver.delta_sw"
check = "max"
max_deg = 9
unit = "deg"

[verdicts.abs_max]
signal = "driver.delta_sw"
check = "abs_max"
from = 1.5
until_s = 2.5
max = { value = 10, unit = "deg" }

[verdicts.final]
signal = "driver.delta_sw"
check = "final"
max_deg = 0

[verdicts.at]
signal = "driver.delta_sw"
check = "at"
at = 1.505
min_deg = 5.0
max_deg = 5.1

[verdicts.within]
signal = "driver.delta_sw"
check = "within"
lower_deg = 0
upper_deg = 10.000001

[verdicts.within_fails]
signal = "driver.delta_sw"
check = "within"
from = 2.0
target_deg = 9.5
tolerance_deg = 0.25

[verdicts.settling]
signal = "driver.delta_sw"
check = "settling_time"
from = 1.0
until = 3.0
target_deg = 10
tolerance_deg = 0.55
max_s = 1

[verdicts.never_settles]
signal = "driver.delta_sw"
check = "settling_time"
from = 1.0
target_deg = 10
tolerance_percent = 5

[verdicts.overshoot]
signal = "driver.delta_sw"
check = "overshoot"
from = 1.0
until = 3.0
target_deg = 8
max_percent = 30

[verdicts.count]
signal = "driver.delta_sw"
check = "count"
level_deg = 5
min = 2
max = 2

[verdicts.changes]
signal = "lead.v_p"
check = "count"
max = 0

[verdicts.rate_rising]
signal = "driver.delta_sw"
check = "rate"
window = 0.5
direction = "rising"
max_deg_per_s = 10.000001

[verdicts.rate_falling]
signal = "driver.delta_sw"
check = "rate"
window_ms = 200
direction = "falling"

[verdicts.time_gap]
signal = "lead.s_p"
speed = "speed.v_set"
check = "time_gap"
min_s = 4

[verdicts.ttc]
signal = "lead.s_p"
speed = "speed.v_set"
lead_speed = "lead.v_p"
check = "time_to_collision"
min_s = 1

[verdicts.sequence]
check = "sequence"
events = [{ signal = "driver.delta_sw", level_deg = 5 }, { signal = "driver.delta_f", level_deg = 9 }]
max_s = 0.5

[verdicts.out_of_order]
check = "sequence"
events = [{ signal = "driver.delta_sw", level_deg = 9 }, { signal = "driver.delta_sw", level_deg = 5 }]

[verdicts.at_event]
signal = "driver.delta_f"
check = "at_event"
event = { signal = "driver.delta_sw", level_deg = 2.5 }
unit = "deg"

[verdicts.ratio]
signal = "driver.delta_sw"
check = "ratio_to_peak"
at = 3.25
peak_from = 1.0
peak_until = 3.0
max_percent = 50.000001

[verdicts.gated]
signal = "driver.delta_sw"
reference = "driver.delta_f"
check = "abs_max"
when = { signal = "driver.delta_sw", min_deg = 1 }
max = 0

[verdicts.disabled]
signal = "driver.delta_sw"
check = "max"
max = -1
enabled = false
"#;

fn verdicts(summary: &Value) -> Vec<Value> {
    summary["verdicts"].as_array().cloned().unwrap_or_default()
}

fn find<'a>(list: &'a [Value], name: &str) -> &'a Value {
    list.iter()
        .find(|v| v["name"] == name)
        .unwrap_or_else(|| panic!("no verdict {name}"))
}

fn close(actual: &Value, expected: f64) -> bool {
    actual
        .as_f64()
        .is_some_and(|a| (a - expected).abs() <= 1e-9 * expected.abs().max(1.0))
}

#[test]
fn every_check_gives_its_closed_form_value() {
    let dir = scratch("verdict-checks");
    let config = write(&dir, "checks.toml", &format!("{SCENARIO}{VERDICTS}"));
    let r = run(&config, &[]);
    assert_eq!(
        r.code(),
        Some(EXIT_VERDICT),
        "{}\n{}",
        r.stdout(),
        r.stderr()
    );
    let list = verdicts(&r.summary());
    let expect = |name: &str, status: &str, value: Option<f64>| {
        let v = find(&list, name);
        assert_eq!(v["status"], status, "{name}: {v}");
        if let Some(x) = value {
            assert!(close(&v["value"], x), "{name}: {} != {x}", v["value"]);
        }
    };
    expect("min", "pass", Some(0.0));
    expect("max", "fail", Some(10.0 * DEG));
    expect("abs_max", "pass", Some(10.0 * DEG));
    expect("final", "pass", Some(0.0));
    expect("at", "pass", Some(5.05 * DEG));
    expect("within", "pass", Some(0.0));
    // From 2 s the angle is 10 deg, outside 9.5 ± 0.25 deg, by 0.25 deg; then falls to 0.
    expect("within_fails", "fail", Some(9.25 * DEG));
    // In the band 9.45 ... 10.55 deg from 1.95 s on: 0.95 s after 1 s.
    expect("settling", "pass", Some(0.95));
    expect("never_settles", "fail", None);
    // 10 deg on a step of 8 deg (from 0): 25 % past the target.
    expect("overshoot", "pass", Some(25.0));
    expect("count", "pass", Some(2.0));
    expect("changes", "pass", Some(0.0));
    expect("rate_rising", "pass", Some(10.0 * DEG));
    expect("rate_falling", "measured", Some(20.0 * DEG));
    // 40 m ahead at t = 0, moving away: the gap is smallest at the start, 40 / 10 s.
    expect("time_gap", "pass", Some(4.0));
    // The lead drives away (20 > 10 m/s): never closing in.
    expect("ttc", "pass", None);
    // 5 deg at 1.5 s, 9 deg at 1.9 s.
    expect("sequence", "pass", Some(0.4));
    expect("out_of_order", "fail", None);
    expect("at_event", "measured", Some(2.5 * DEG));
    expect("ratio", "pass", Some(50.0));
    expect("gated", "pass", Some(0.0));
    assert!(list.iter().all(|v| v["name"] != "disabled"));
    assert_eq!(find(&list, "at_event")["shown"], "2.5 deg");
    assert!(
        find(&list, "max")["message"]
            .as_str()
            .unwrap()
            .contains("above 9 deg"),
        "{}",
        find(&list, "max")
    );
    // The table, and which failed.
    let out = r.stdout();
    assert!(out.contains("verdict ") && out.contains("FAIL"), "{out}");
    assert!(
        r.stderr()
            .contains("verdicts failed: max, within_fails, never_settles, out_of_order"),
        "{}",
        r.stderr()
    );
    // An override of a bound, as --set takes any key: now every bounded verdict passes.
    let fixed = run(
        &config,
        &[
            "--set",
            "verdicts.max.max_deg=10.000001",
            "--set",
            "verdicts.within_fails.enabled=false",
            "--set",
            "verdicts.never_settles.enabled=false",
            "--set",
            "verdicts.out_of_order.enabled=false",
        ],
    );
    assert_eq!(fixed.code(), Some(0), "{}", fixed.stderr());
}

#[test]
fn mistakes_are_config_errors_with_file_line_and_key_all_at_once() {
    let dir = scratch("verdict-errors");
    let bad = r#"
[verdicts.unknown_check]
signal = "driver.delta_sw"
check = "maximum"

[verdicts.unknown_signal]
signal = "driver.delta_sv"
check = "max"

[verdicts.unknown_component]
signal = "drivr.delta_sw"
check = "max"

[verdicts.wrong_unit]
signal = "lead.s_p"
check = "max"
max_deg = 1

[verdicts.unknown_unit]
signal = "lead.s_p"
check = "max"
max = { value = 1, unit = "furlong" }

[verdicts.unknown_key]
signal = "lead.s_p"
check = "max"
maximum = 3

[verdicts.empty_window]
signal = "lead.s_p"
check = "max"
from = 3
until = 2

[verdicts.within_with_max]
signal = "lead.s_p"
check = "within"
lower = 0
max = 3

[verdicts."no spaces"]
signal = "lead.s_p"
check = "max"
"#;
    let config = write(&dir, "bad.toml", &format!("{SCENARIO}{bad}"));
    let output = orchestrator()
        .arg("check")
        .arg(&config)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let file = config.display().to_string();
    let text = std::fs::read_to_string(&config).unwrap();
    let line_of = |needle: &str| {
        1 + text
            .lines()
            .position(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("no line with {needle}"))
    };
    for (needle, key, message) in [
        (
            "check = \"maximum\"",
            "verdicts.unknown_check.check",
            "unknown check 'maximum'",
        ),
        (
            "delta_sv",
            "verdicts.unknown_signal.signal",
            "'driver' has no variable 'delta_sv'",
        ),
        (
            "drivr",
            "verdicts.unknown_component.signal",
            "no component 'drivr'",
        ),
        (
            "max_deg = 1",
            "verdicts.wrong_unit.max_deg",
            "unit 'deg' cannot be converted to 'm'",
        ),
        (
            "furlong",
            "verdicts.unknown_unit.max",
            "unknown unit 'furlong'",
        ),
        ("maximum = 3", "verdicts.unknown_key.maximum", "unknown key"),
        (
            "until = 2",
            "verdicts.empty_window.until",
            "the window must end after it starts",
        ),
        ("max = 3", "verdicts.within_with_max.max", "unknown key"),
        (
            "no spaces",
            "verdicts.no spaces",
            "a verdict name is letters",
        ),
    ] {
        let expected = format!("{file}:{}:", line_of(needle));
        assert!(
            stderr.lines().any(|l| l.contains(&expected)
                && l.contains(&format!("key '{key}'"))
                && l.contains(message)),
            "no error '{expected} key '{key}': {message}' in:\n{stderr}"
        );
    }
    // Nothing runs: the same config is refused by `run` with the same errors.
    let r = run(&config, &[]);
    assert_eq!(r.code(), Some(2));
    assert!(!r.dir.join("log.csv").exists());
}

#[test]
fn a_run_that_stops_early_leaves_the_verdicts_that_need_later_data_not_evaluated() {
    let dir = scratch("verdict-early-stop");
    // delta_f = delta_sw / 0.1 overflows at 1.01 s: the run stops there with a
    // non-finite output, after the row of 1 s.
    let text = r#"
[run]
stop_time = 3.0
step_size = 0.01
hosting = "in-process"

[components.driver]
kind = "steering_maneuver"
i_s = 0.1
form = "table"
table = [[0, 0], [1, 0], [1.01, 1.7e308]]

[verdicts.early]
signal = "driver.delta_sw"
check = "max"
until = 0.5
max = 0

[verdicts.at_half]
signal = "driver.delta_sw"
check = "at"
at = 0.5
max = 0

[verdicts.whole_run]
signal = "driver.delta_sw"
check = "max"
max = 0

[verdicts.later]
signal = "driver.delta_sw"
check = "at"
at = 2.0
max = 1

[verdicts.final]
signal = "driver.delta_sw"
check = "final"
"#;
    let config = write(&dir, "early.toml", text);
    let r = run(&config, &[]);
    assert_eq!(r.code(), Some(1), "a failed run exits 1:\n{}", r.stderr());
    let list = verdicts(&r.summary());
    let status = |name: &str| find(&list, name)["status"].as_str().unwrap().to_string();
    assert_eq!(status("early"), "pass");
    assert_eq!(status("at_half"), "pass");
    for name in ["whole_run", "later", "final"] {
        assert_eq!(status(name), "not_evaluated", "{name}");
        let message = find(&list, name)["message"].as_str().unwrap().to_string();
        assert!(message.contains("the run stopped at 1 s"), "{message}");
    }
}

#[test]
fn a_verdict_needs_no_logged_signal_and_changes_no_log() {
    let dir = scratch("verdict-unlogged");
    let base = r#"
[run]
stop_time = 2.0
hosting = "in-process"

[components.driver]
kind = "steering_maneuver"
i_s = 15
form = "ramp"
target_deg = 20
start_time = 0.5
end_time = 0.7

[components.plant]
kind = "linear_bicycle"
m = 1723.8
I_z = 4175
L = 2.7
l_f = 1.24
C_f = 67248
C_r = 53248
v_x_kph = 50

connections = ["driver.delta_f -> plant.delta_f"]

[log]
signals = ["driver.delta_sw"]
"#
    .replace("connections = [\"driver.delta_f -> plant.delta_f\"]\n", "");
    let base = format!("connections = [\"driver.delta_f -> plant.delta_f\"]\n{base}");
    let plain = write(&dir, "plain.toml", &base);
    let judged = write(
        &dir,
        "judged.toml",
        &format!(
            "{base}\n[verdicts.turns]\nsignal = \"plant.gamma\"\ncheck = \"final\"\nmin = 0.1\n"
        ),
    );
    let without = run(&plain, &[]);
    let with = run(&judged, &[]);
    without.assert_ok();
    with.assert_ok();
    assert!(
        with.log_bytes() == without.log_bytes(),
        "a verdict changed the log"
    );
    assert_eq!(with.log().header, vec!["time", "driver.delta_sw"]);
    let list = verdicts(&with.summary());
    assert_eq!(find(&list, "turns")["status"], "pass");
    assert!(find(&list, "turns")["value"].as_f64().unwrap() > 0.1);
    assert!(verdicts(&without.summary()).is_empty());
}

#[test]
fn verdicts_evaluated_as_the_run_goes_agree_with_its_log() {
    // hw4_s1 as processes: what the master observed, against what the log holds.
    let r = run(&common::config("hw4_s1"), &[]);
    r.assert_ok();
    let log = r.log();
    let list = verdicts(&r.summary());
    let time = log.column("time");
    let beta = log.column("plant.beta");
    let s = log.column("controller.s");
    let window = |from: f64, x: &[f64]| -> f64 {
        time.iter()
            .zip(x)
            .filter(|(t, _)| **t >= from - 1e-9)
            .map(|(_, v)| v.abs())
            .fold(0.0, f64::max)
    };
    assert_eq!(
        find(&list, "beta_small")["value"].as_f64(),
        Some(window(5.0, &beta))
    );
    assert_eq!(
        find(&list, "in_boundary_layer")["value"].as_f64(),
        Some(window(1.0, &s))
    );
    assert_eq!(r.failed_verdicts(), vec!["beta_small"]);
}

/// Without `unit` and with a bound that is a constant of the run (`max = "controller.Phi"`,
/// rad/s), a verdict is shown in the unit the sheets read it in (deg/s), as the run
/// summary's other numbers; summary.json keeps the SI value beside it.
#[test]
fn a_verdict_without_a_unit_is_shown_in_the_sheets_unit() {
    let r = run(&common::config("hw4_s2"), &["--in-process"]);
    // hw4_s2 fails tracks_gamma_des by design, as its config expects.
    assert_eq!(r.code(), Some(0), "{}", r.stderr());
    let summary = r.summary();
    let verdict = summary["verdicts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "in_boundary_layer")
        .expect("hw4_s2 has in_boundary_layer")
        .clone();
    assert_eq!(verdict["unit"], "rad/s");
    let shown = verdict["shown"].as_str().unwrap();
    let limit = verdict["limit"].as_str().unwrap();
    assert!(shown.ends_with(" deg/s"), "{shown}");
    assert_eq!(limit, "<= 2.865 deg/s");
    let value = verdict["value"].as_f64().unwrap();
    let number: f64 = shown.trim_end_matches(" deg/s").parse().unwrap();
    assert!((number - value.to_degrees()).abs() <= 5e-4 * number.abs());
    assert!(r.stdout().contains("<= 2.865 deg/s"), "{}", r.stdout());
}

/// `expect = "fail"` with its reason: a verdict that fails as expected leaves the run
/// passing (exit 0, the table says why), one that passes where it should fail fails it
/// (exit 4), and summary.json records the expectation and whether it held.
#[test]
fn expected_failures_pass_the_run_and_unexpected_passes_fail_it() {
    let dir = scratch("verdict-expect");
    // The steering-wheel angle peaks at 10 deg: above 5 deg, below 20 deg.
    let verdict = |max: u32| {
        format!(
            "{SCENARIO}\n[verdicts.peak]\nsignal = \"driver.delta_sw\"\ncheck = \"max\"\n\
             max_deg = {max}\nexpect = \"fail\"\nreason = \"the table peaks at 10 deg\"\n\n\
             [verdicts.holds]\nsignal = \"driver.delta_sw\"\ncheck = \"max\"\nmax_deg = 20\n"
        )
    };
    let entry = |r: &common::Run, name: &str| find(&verdicts(&r.summary()), name).clone();

    let failing = run(&write(&dir, "expected.toml", &verdict(5)), &[]);
    assert_eq!(failing.code(), Some(0), "{}", failing.stderr());
    let stdout = failing.stdout();
    assert!(
        stdout.contains("fail (expected: the table peaks at 10 deg)")
            && stdout.contains("1 failed (1 as expected)")
            && stdout.contains("verdicts failed as expected (by design): peak; the run passes"),
        "{stdout}"
    );
    let peak = entry(&failing, "peak");
    assert_eq!(peak["status"], "fail");
    assert_eq!(peak["expect"], "fail");
    assert_eq!(peak["reason"], "the table peaks at 10 deg");
    assert_eq!(peak["as_expected"], true);
    let holds = entry(&failing, "holds");
    assert_eq!(holds["expect"], "pass");
    assert_eq!(holds["as_expected"], true);
    assert!(holds.get("reason").is_none(), "{holds}");

    let passing = run(&write(&dir, "unexpected.toml", &verdict(20)), &[]);
    assert_eq!(passing.code(), Some(EXIT_VERDICT), "{}", passing.stderr());
    assert!(
        passing
            .stderr()
            .contains("verdicts passed that were expected to fail: peak"),
        "{}",
        passing.stderr()
    );
    assert!(
        passing.stdout().contains("PASS (expected to fail)"),
        "{}",
        passing.stdout()
    );
    let peak = entry(&passing, "peak");
    assert_eq!(peak["status"], "pass");
    assert_eq!(peak["as_expected"], false);

    // An override makes it expected to pass again.
    let overridden = run(
        &dir.join("unexpected.toml"),
        &["--set", "verdicts.peak.expect=\"pass\""],
    );
    assert_eq!(overridden.code(), Some(0), "{}", overridden.stderr());
}

/// A wrong expectation is a config error with its key: `expect = "fail"` without a reason,
/// a value other than pass or fail, a misspelt key.
#[test]
fn a_wrong_expectation_is_a_config_error() {
    let dir = scratch("verdict-expect-errors");
    let bad = r#"
[verdicts.no_reason]
signal = "driver.delta_sw"
check = "max"
expect = "fail"

[verdicts.misspelt_value]
signal = "driver.delta_sw"
check = "max"
expect = "fial"
reason = "x"

[verdicts.misspelt_key]
signal = "driver.delta_sw"
check = "max"
exepct = "fail"
"#;
    let config = write(&dir, "bad.toml", &format!("{SCENARIO}{bad}"));
    let output = orchestrator()
        .arg("check")
        .arg(&config)
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    for (key, message) in [
        (
            "verdicts.no_reason.reason",
            "expect = \"fail\" needs a reason",
        ),
        (
            "verdicts.misspelt_value.expect",
            "expect must be \"pass\" or \"fail\", not 'fial'; did you mean 'fail'?",
        ),
        (
            "verdicts.misspelt_key.exepct",
            "unknown key; expected one of: check, description, enabled, expect, reason",
        ),
    ] {
        assert!(
            stderr
                .lines()
                .any(|l| l.contains(&format!("key '{key}'")) && l.contains(message)),
            "no error for key '{key}': {message} in:\n{stderr}"
        );
    }
    assert!(stderr.contains("did you mean 'expect'?"), "{stderr}");
}
