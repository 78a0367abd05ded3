//! Config mistakes are refused before anything starts, each with file, line and key.

mod common;

use common::Bounded;
use common::{config, orchestrator, scratch, write};

/// A valid scenario; each case below breaks one thing in it.
const VALID: &str = r#"
connections = ["driver.delta_f -> plant.delta_f"]

[run]
stop_time = 1.0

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

fn check(name: &str, text: &str) -> Checked {
    let dir = scratch(name);
    let path = write(&dir, "scenario.toml", text);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .bounded_output()
        .expect("orchestrator runs");
    Checked {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        path: path.display().to_string(),
    }
}

/// Replaces `from` (which must occur) in the valid scenario.
fn broken(from: &str, to: &str) -> String {
    assert!(VALID.contains(from), "{from}");
    VALID.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

/// Asserts a refusal with exit code 2, at `file:line`, naming `key`, saying `message`.
fn assert_refused(name: &str, text: &str, line_needle: &str, key: &str, message: &str) {
    let c = check(name, text);
    assert_eq!(c.code, Some(2), "{name}: {}", c.stderr);
    let line = line_of(text, line_needle);
    let at = format!("{}:{line}:", c.path);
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

#[test]
fn the_valid_scenario_passes() {
    let c = check("valid", VALID);
    assert_eq!(c.code, Some(0), "{}", c.stderr);
}

#[test]
fn unknown_component_in_a_connection() {
    let text = broken(
        "\"driver.delta_f -> plant.delta_f\"",
        "\"drvr.delta_f -> plant.delta_f\"",
    );
    assert_refused(
        "unknown-component",
        &text,
        "drvr.delta_f",
        "connections[0]",
        "unknown component 'drvr'",
    );
}

#[test]
fn unknown_variable_in_a_connection() {
    let text = broken("-> plant.delta_f", "-> plant.steer");
    assert_refused(
        "unknown-variable",
        &text,
        "plant.steer",
        "connections[0]",
        "unknown variable 'steer' of component 'plant'",
    );
}

#[test]
fn unknown_unit() {
    let text = broken("v_x_kph = 50", "v_x = { value = 50, unit = \"furlong/h\" }");
    assert_refused(
        "unknown-unit",
        &text,
        "furlong",
        "components.plant.v_x",
        "unknown unit 'furlong/h'",
    );
}

#[test]
fn unit_of_the_wrong_dimension() {
    let text = broken("v_x_kph = 50", "v_x_deg = 50");
    assert_refused(
        "wrong-dimension",
        &text,
        "v_x_deg",
        "components.plant.v_x_deg",
        "cannot be converted to 'm/s'",
    );
}

#[test]
fn unconnected_input() {
    let text = broken("connections = [\"driver.delta_f -> plant.delta_f\"]", "");
    assert_refused(
        "unconnected",
        &text,
        "[components.plant]",
        "components.plant",
        "input plant.delta_f [rad]",
    );
}

#[test]
fn type_mismatch() {
    let text = broken("m = 1723.8", "m = \"heavy\"");
    assert_refused(
        "type",
        &text,
        "heavy",
        "components.plant.m",
        "must be a number",
    );
}

/// A number in quotes has a dot, like a reference "<component>.<variable>": it was read as
/// one ("no component '2'"); it is told as a number written as a string.
#[test]
fn a_number_in_quotes_is_not_a_reference() {
    let text = broken("L = 2.7", "L = \"2.7\"");
    assert_refused(
        "quoted-number",
        &text,
        "\"2.7\"",
        "components.plant.L",
        "'L' must be a number in m, not the string \"2.7\" (write L = 2.7)",
    );
    let text = broken("v_x_kph = 50", "v_x_kph = \"50.0\"");
    assert_refused(
        "quoted-number-suffix",
        &text,
        "\"50.0\"",
        "components.plant.v_x_kph",
        "'v_x_kph' must be a number in km/h, not the string \"50.0\" (write v_x_kph = 50.0)",
    );
    // A reference is still one.
    let text = broken("L = 2.7", "L = \"nobody.L\"");
    assert_refused(
        "reference",
        &text,
        "nobody.L",
        "components.plant.L",
        "no component 'nobody'",
    );
}

#[test]
fn causality_mismatch_in_a_connection() {
    let text = broken("-> plant.delta_f", "-> plant.beta");
    assert_refused(
        "causality-to",
        &text,
        "plant.beta",
        "connections[0]",
        "causality mismatch: plant.beta is an output",
    );
    let text = broken(
        "\"driver.delta_f -> plant.delta_f\"",
        "\"plant.delta_f -> plant.delta_f\"",
    );
    assert_refused(
        "causality-from",
        &text,
        "plant.delta_f -> plant",
        "connections[0]",
        "plant.delta_f is an input",
    );
}

#[test]
fn an_output_set_as_a_parameter() {
    let text = broken("m = 1723.8", "m = 1723.8\nbeta = 0.1");
    assert_refused(
        "causality-param",
        &text,
        "beta = 0.1",
        "components.plant.beta",
        "is an output of linear_bicycle, not a parameter",
    );
}

#[test]
fn unit_mismatch_in_a_connection() {
    let text = broken("-> plant.delta_f", "-> plant.M_z");
    assert_refused(
        "unit-mismatch",
        &text,
        "plant.M_z",
        "connections[0]",
        "unit mismatch",
    );
}

#[test]
fn unknown_kind_and_unknown_parameter() {
    let text = broken("kind = \"steering_maneuver\"", "kind = \"steering_wheel\"");
    assert_refused(
        "unknown-kind",
        &text,
        "steering_wheel",
        "components.driver.kind",
        "unknown component kind 'steering_wheel'",
    );
    let text = broken("I_z = 4175", "Iz = 4175");
    assert_refused(
        "unknown-parameter",
        &text,
        "Iz = 4175",
        "components.plant.Iz",
        "has no parameter 'Iz'",
    );
}

#[test]
fn missing_parameter_and_bad_choice() {
    let text = broken("m = 1723.8\n", "");
    assert_refused(
        "missing",
        &text,
        "[components.plant]",
        "components.plant",
        "parameter 'm' [kg]",
    );
    let text = broken("form = \"constant\"", "form = \"zigzag\"");
    assert_refused(
        "choice",
        &text,
        "zigzag",
        "components.driver.form",
        "'zigzag' is not one of",
    );
}

#[test]
fn run_settings() {
    let text = broken("stop_time = 1.0", "stop_time = 1.0005\nstep_size = 0.001");
    assert_refused(
        "steps",
        &text,
        "stop_time",
        "run.stop_time",
        "not a whole number of steps",
    );
    let text = broken("stop_time = 1.0", "stop_time = 1.0\nstep = 0.001");
    assert_refused("run-key", &text, "step = 0.001", "run.step", "unknown key");
}

#[test]
fn invalid_toml_points_at_the_line() {
    let text = broken("L = 2.7", "L = 2.7.1");
    let c = check("toml", &text);
    assert_eq!(c.code, Some(2));
    let line = line_of(&text, "L = 2.7.1");
    assert!(
        c.stderr.contains(&format!("{}:{line}:", c.path)),
        "{}",
        c.stderr
    );
    assert!(c.stderr.contains("invalid TOML"), "{}", c.stderr);
}

#[test]
fn a_missing_base_is_named_with_its_line() {
    let text = format!("extends = \"nowhere.toml\"\n{VALID}");
    assert_refused("extends", &text, "nowhere", "extends", "base config");
}

#[test]
fn the_component_refuses_impossible_parameters() {
    // A CoG behind the rear axle: the component's own validation, still before any run.
    let text = broken("l_f = 1.24", "l_f = 3.5");
    assert_refused(
        "component-refuses",
        &text,
        "[components.plant]",
        "components.plant",
        "must lie inside the wheelbase",
    );
}

#[test]
fn every_mistake_is_reported_at_once() {
    let text = broken("m = 1723.8", "m = \"heavy\"").replace("-> plant.delta_f", "-> plant.steer");
    let c = check("several", &text);
    assert_eq!(c.code, Some(2));
    assert!(
        c.stderr.contains("must be a number") && c.stderr.contains("unknown variable 'steer'"),
        "{}",
        c.stderr
    );
}

#[test]
fn a_run_with_a_bad_config_starts_nothing() {
    let dir = scratch("bad-run");
    let path = write(
        &dir,
        "scenario.toml",
        &broken("m = 1723.8", "m = \"heavy\""),
    );
    let out = dir.join("out");
    let output = orchestrator()
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .bounded_output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(!out.exists(), "no run folder for a refused config");
}

#[test]
fn a_wrong_override_names_itself() {
    let dir = scratch("override");
    let path = write(&dir, "scenario.toml", VALID);
    let output = orchestrator()
        .arg(&path)
        .args(["--set", "components.plant.v_x_kph=\"fast\""])
        .bounded_output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("--set #1:1:") && stderr.contains("must be a number"),
        "{stderr}"
    );
}

#[test]
fn run_options_are_checked() {
    let text = broken("stop_time = 1.0", "stop_time = 1.0\nwait = \"busy\"");
    assert_refused(
        "wait",
        &text,
        "busy",
        "run.wait",
        "unknown wait strategy 'busy'",
    );
    let text = broken("stop_time = 1.0", "stop_time = 1.0\nevents = \"pipes\"");
    assert_refused(
        "events",
        &text,
        "pipes",
        "run.events",
        "'pipes' is not one of: semaphore, datagram",
    );
    let text = broken("stop_time = 1.0", "stop_time = 1.0\ncpus = \"all\"");
    assert_refused(
        "cpus word",
        &text,
        "all",
        "run.cpus",
        "must be \"auto\", \"any\" or a list of CPU numbers",
    );
    let text = broken("stop_time = 1.0", "stop_time = 1.0\ncpus = [0, 99999]");
    assert_refused(
        "cpus",
        &text,
        "99999",
        "run.cpus",
        "a list of CPU numbers this process may use",
    );
    let text = broken("stop_time = 1.0", "stop_time = 1.0\nrealtime_factor = -2");
    assert_refused(
        "realtime",
        &text,
        "realtime_factor",
        "run.realtime_factor",
        "must be between 1e-6 and 1e6",
    );
    let text = broken(
        "stop_time = 1.0",
        "stop_time = 1.0\non_non_finite = \"ignore\"",
    );
    assert_refused(
        "non-finite",
        &text,
        "ignore",
        "run.on_non_finite",
        "'ignore' is not one of: stop, continue",
    );
}

#[test]
fn shared_parameters_name_an_existing_component() {
    let text = broken(
        "form = \"constant\"",
        "form = \"constant\"\nparameters_from = \"car\"",
    );
    assert_refused(
        "parameters-from",
        &text,
        "\"car\"",
        "components.driver.parameters_from",
        "no component 'car'",
    );
}

#[test]
fn sweeps_and_phase_planes_are_checked() {
    let text = format!("{VALID}\n[sweep]\nkey = \"components.plant.v_x_kph\"\n");
    assert_refused(
        "sweep",
        &text,
        "key = \"components",
        "sweep",
        "'key' and 'values' go together",
    );
    let text = format!("{VALID}\n[phase_plane]\nplant = \"driver\"\n");
    assert_refused(
        "phase-plane",
        &text,
        "[phase_plane]",
        "phase_plane",
        "needs a settable state 'beta'",
    );
}

/// Refusals of values no vehicle has, run lengths no machine holds, and names the bench
/// keeps for itself: `check` refuses all that `run` would, each at its line.
#[test]
fn implausible_values_are_refused_naming_the_range() {
    let cases = [
        (
            "m = 1723.8",
            "m = 1e-300",
            "components.plant.m",
            "m = 1e-300 kg is outside its plausible range 10 to 100000 kg",
        ),
        (
            "m = 1723.8",
            "m = 1e300",
            "components.plant.m",
            "outside its plausible range",
        ),
        (
            "I_z = 4175",
            "I_z = 1e-300",
            "components.plant.I_z",
            "outside its plausible range",
        ),
        (
            "v_x_kph = 50",
            "v_x_kph = 1e300",
            "components.plant.v_x_kph",
            "v_x = 2.777777777777778e299 m/s is outside its plausible range 0.1 to 150 m/s",
        ),
        (
            "L = 2.7",
            "L = 1e9",
            "components.plant.L",
            "L = 1000000000 m is outside",
        ),
        (
            "L = 2.7",
            "L = nan",
            "components.plant.L",
            "outside its plausible range",
        ),
    ];
    for (i, (from, to, key, message)) in cases.into_iter().enumerate() {
        let text = broken(from, to);
        assert_refused(&format!("implausible-{i}"), &text, to, key, message);
    }
    let text = broken("v_x_kph = 50", "v_x_kph = 50\nstart.beta = 1e300");
    assert_refused(
        "start beta",
        &text,
        "start.beta",
        "components.plant.start.beta",
        "outside its plausible range",
    );
    let text = broken("v_x_kph = 50", "v_x_kph = 50\nstart.beta = nan");
    assert_refused(
        "start nan",
        &text,
        "start.beta",
        "components.plant.start.beta",
        "must be finite",
    );
    // Both ways of placing the centre of mass at once: which one would win?
    let text = broken("l_f = 1.24", "l_f = 1.24\nm_front = -1");
    let c = check("l_f and m_front", &text);
    assert_eq!(c.code, Some(2), "{}", c.stderr);
    assert!(
        c.stderr.contains("l_f") && c.stderr.contains("m_front"),
        "{}",
        c.stderr
    );
    // `describe` shows each range, and `describe --json` gives it as numbers.
    let output = orchestrator()
        .args(["describe", "linear_bicycle", "--json"])
        .bounded_output()
        .unwrap();
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let m = json["variables"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "m")
        .unwrap();
    assert_eq!(m["range"], serde_json::json!([10.0, 100000.0]));
}

#[test]
fn run_lengths_and_times_no_machine_holds_are_refused_by_check() {
    let cases = [
        (
            "stop_time = 1.0",
            "stop_time = 1e308",
            "run.stop_time",
            "steps of 0.001 s; at most 1e12",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1.0\nstep_size = 1e-320",
            "run.stop_time",
            "has inf steps of 1e-320 s",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1000000000001.0\nstart_time = 1e12\nstep_size = 1e-4",
            "run.step_size",
            "a step of 0.0001 s is too small for times up to 1000000000001 s",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1.0\nstart_time = -9.2e18",
            "run.stop_time",
            "at most 1e12",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1.0\nrealtime_factor = 1e-320",
            "run.realtime_factor",
            "between 1e-6 and 1e6",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1.0\nstep_timeout = 1e-9",
            "run.step_timeout",
            "must be between 0.001 and 86400 s, got 1e-9",
        ),
    ];
    for (i, (from, to, key, message)) in cases.into_iter().enumerate() {
        let text = broken(from, to);
        let needle = match key {
            "run.stop_time" => "stop_time",
            _ => key.trim_start_matches("run."),
        };
        assert_refused(&format!("run-limit-{i}"), &text, needle, key, message);
    }
    // A long run is no reason to refuse: 1e8 steps pass (memory does not grow with them).
    let c = check("long", &broken("stop_time = 1.0", "stop_time = 1e5"));
    assert_eq!(c.code, Some(0), "{}", c.stderr);
}

#[test]
fn the_name_master_is_the_orchestrators() {
    let text = VALID
        .replace("[components.driver]", "[components.master]")
        .replace("driver.delta_f", "master.delta_f");
    assert_refused(
        "master",
        &text,
        "[components.master]",
        "components.master",
        "'master' is the orchestrator's name",
    );
}

/// 21 files, each extending the next twice: merged once each, they are checked at once,
/// with a bounded number of errors shown.
#[test]
fn an_extends_bomb_is_merged_once_each_and_fast() {
    let dir = scratch("extends-bomb");
    for i in 0..21 {
        let text = if i == 20 {
            VALID.to_string()
        } else {
            format!("extends = [\"f{}.toml\", \"f{}.toml\"]\n", i + 1, i + 1)
        };
        write(&dir, &format!("f{i}.toml"), &text);
    }
    let started = std::time::Instant::now();
    let output = orchestrator()
        .arg("check")
        .arg(dir.join("f0.toml"))
        .bounded_output()
        .unwrap();
    // Linear: a quadratic merge took tens of seconds; far less even at load 10.
    assert!(
        started.elapsed() < std::time::Duration::from_secs(20),
        "took {:?}",
        started.elapsed()
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.lines().count() <= 60,
        "{} lines",
        stderr.lines().count()
    );
    assert!(
        matches!(output.status.code(), Some(0) | Some(2)),
        "{stderr}"
    );
    // Many mistakes at once: the first fifty are shown, then how many more.
    let mut text = VALID.to_string();
    for i in 0..80 {
        text.push_str(&format!("\n[components.extra{i}]\nkind = \"warp_drive\"\n"));
    }
    let c = check("many-errors", &text);
    assert_eq!(c.code, Some(2));
    assert!(c.stderr.contains("... and 30 more"), "{}", c.stderr);
}

#[test]
fn a_data_file_is_bounded_in_size() {
    let dir = scratch("big-table");
    let big = dir.join("big.csv");
    let file = std::fs::File::create(&big).unwrap();
    file.set_len(17 << 20).unwrap();
    let text = VALID.replace(
        "[components.plant]\nkind = \"linear_bicycle\"",
        "[components.plant]\nkind = \"nonlinear_bicycle\"\nsat_table = \"big.csv\"",
    );
    write(&dir, "scenario.toml", &text);
    let started = std::time::Instant::now();
    let output = orchestrator()
        .arg("check")
        .arg(dir.join("scenario.toml"))
        .bounded_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("at most 16777216 bytes"), "{stderr}");
    // Refused by its size, not read: at once, even at load 10.
    assert!(
        started.elapsed() < std::time::Duration::from_secs(10),
        "took {:?}",
        started.elapsed()
    );
}

/// Values that make a model meaningless, and counts that would make a step or a run
/// endless, are refused naming the bound, at the key's line.
#[test]
fn meaningless_values_and_endless_loops_are_refused() {
    let cases = [
        (
            "v_x_kph = 50",
            "v_x_kph = 50\nsubsteps = 9223372036854775807",
            "components.plant.substeps",
            "substeps = 9223372036854775807 is outside its plausible range 1 to 10000",
        ),
        (
            "v_x_kph = 50",
            "v_x_kph = 50\nsubsteps = 0",
            "components.plant.substeps",
            "substeps = 0 is outside its plausible range 1 to 10000",
        ),
        (
            "l_f = 1.24",
            "l_f = 1e-300",
            "components.plant.l_f",
            "l_f = 1e-300 m is outside its plausible range 0.01 to 30 m",
        ),
        (
            "C_f = 67248",
            "C_f = 1e-300",
            "components.plant.C_f",
            "outside its plausible range 100 to 10000000 N/rad",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1e300",
            "run.stop_time",
            "has 1e303 steps of 0.001 s; at most 1e12",
        ),
        (
            "stop_time = 1.0",
            "stop_time = 1.0\nstep_size = 1e-300",
            "run.stop_time",
            "e299 steps of 1e-300 s; at most 1e12",
        ),
    ];
    for (i, (from, to, key, message)) in cases.into_iter().enumerate() {
        let needle = match key {
            "run.stop_time" => "stop_time",
            _ => to.lines().last().unwrap_or(to),
        };
        assert_refused(
            &format!("meaningless-{i}"),
            &broken(from, to),
            needle,
            key,
            message,
        );
    }
    // A CoG a hair from the rear axle passes its range but not the wheelbase.
    assert_refused(
        "cog-at-the-axle",
        &broken("l_f = 1.24", "l_f = 2.695"),
        "[components.plant]",
        "components.plant",
        "must lie inside the wheelbase (0, 2.7 m), at least 0.01 m from either axle",
    );
    // The largest substeps passes.
    let c = check(
        "substeps-max",
        &broken("v_x_kph = 50", "v_x_kph = 50\nsubsteps = 10000"),
    );
    assert_eq!(c.code, Some(0), "{}", c.stderr);
    // A phase plane whose horizon never ends.
    let text = format!("{VALID}\n[phase_plane]\nhorizon = 1e300\n");
    assert_refused(
        "phase-plane-horizon",
        &text,
        "[phase_plane]",
        "phase_plane.horizon",
        "steps; at most 1e10",
    );
}

/// HW2's lane keeping: a gain of zero (or one that steers away) and no preview are no
/// controller; the shipped values pass.
#[test]
fn lane_keeping_gains_that_control_nothing_are_refused() {
    let base = format!("extends = {:?}\n", config("hw2_lp10").display().to_string());
    let cases = [
        (
            "controller",
            "K_LK = 0",
            "K_LK = 0 rad/m is outside its plausible range 0.001 to 10 rad/m",
        ),
        (
            "controller",
            "K_LK = -0.04",
            "K_LK = -0.04 rad/m is outside",
        ),
        (
            "controller",
            "delta_max = 1e-300",
            "delta_max = 1e-300 rad is outside",
        ),
        (
            "tracking",
            "L_p = 0",
            "L_p = 0 m is outside its plausible range 0.1 to 1000 m",
        ),
    ];
    for (i, (component, setting, message)) in cases.into_iter().enumerate() {
        let text = format!("{base}\n[components.{component}]\n{setting}\n");
        let name = setting.split(' ').next().unwrap_or(setting);
        let key = format!("components.{component}.{name}");
        assert_refused(&format!("lane-keeping-{i}"), &text, setting, &key, message);
    }
    let c = check("lane-keeping-ok", &base);
    assert_eq!(c.code, Some(0), "{}", c.stderr);
}

#[test]
fn a_scenario_without_components_is_refused() {
    let text = "components = {}\n\n[run]\nstop_time = 1.0\n";
    assert_refused(
        "no-components",
        text,
        "components = {}",
        "components",
        "has no component: a scenario needs at least one [components.<name>] table",
    );
}

/// A command line that replaces a wrong value does not make the config valid: `check
/// --set` refuses what `check` refuses, at the config's line.
#[test]
fn a_value_the_command_line_replaces_is_still_checked() {
    let text = broken(
        "stop_time = 1.0",
        "stop_time = 1.0\nhosting = \"in-proces\"",
    );
    let dir = scratch("replaced-hosting");
    let path = write(&dir, "scenario.toml", &text);
    let output = orchestrator()
        .arg("check")
        .arg(&path)
        .args(["--set", "run.hosting=\"processes\""])
        .bounded_output()
        .expect("orchestrator runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let at = format!("{}:{}:", path.display(), line_of(&text, "in-proces"));
    assert!(
        stderr.contains(&at)
            && stderr.contains("key 'run.hosting': unknown hosting 'in-proces'")
            && stderr.contains("(the config's own value, which --set #1 replaces)"),
        "{stderr}"
    );
}

/// A data file that is not a file (a directory, a missing one, a broken link) is named as
/// what it is, at the key's line.
#[test]
fn a_data_file_is_named_as_what_it_is() {
    let dir = scratch("data-file-kinds");
    std::fs::create_dir_all(dir.join("folder.csv")).unwrap();
    std::os::unix::fs::symlink(dir.join("gone.csv"), dir.join("link.csv")).unwrap();
    let cases = [
        ("folder.csv", "is a directory, not a regular file"),
        ("missing.csv", "does not exist"),
        (
            "link.csv",
            "is a symbolic link to something that does not exist",
        ),
    ];
    for (file, message) in cases {
        let text = VALID.replace(
            "[components.plant]\nkind = \"linear_bicycle\"",
            &format!("[components.plant]\nkind = \"nonlinear_bicycle\"\nsat_table = \"{file}\""),
        );
        let path = write(&dir, "scenario.toml", &text);
        let output = orchestrator()
            .arg("check")
            .arg(&path)
            .bounded_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{file}: {stderr}");
        let at = format!("{}:{}:", path.display(), line_of(&text, "sat_table"));
        assert!(
            stderr.lines().any(|l| l.contains(&at)
                && l.contains("key 'components.plant.sat_table'")
                && l.contains(message)),
            "{file}: expected '{message}' at {at} in:\n{stderr}"
        );
    }
}

/// A component's own `hosting` is checked as the run's is.
#[test]
fn a_components_hosting_is_checked() {
    let text = broken(
        "kind = \"steering_maneuver\"",
        "kind = \"steering_maneuver\"\nhosting = \"in-orchestrator\"",
    );
    assert_refused(
        "component-hosting",
        &text,
        "in-orchestrator",
        "components.driver.hosting",
        "unknown hosting 'in-orchestrator'; expected 'processes' or 'in-process'",
    );
}

/// `--in-process` hosts every component in the orchestrator, one whose table says
/// `hosting = "processes"` too.
#[test]
fn in_process_on_the_command_line_hosts_every_component_in_process() {
    let text = broken(
        "kind = \"steering_maneuver\"",
        "kind = \"steering_maneuver\"\nhosting = \"processes\"",
    );
    let dir = scratch("in-process-flag-hosting");
    let path = write(&dir, "scenario.toml", &text);
    let out = dir.join("run");
    let output = orchestrator()
        .arg(&path)
        .args(["--in-process", "-q", "--out"])
        .arg(&out)
        .bounded_output()
        .expect("orchestrator runs");
    assert_eq!(output.status.code(), Some(0), "{output:?}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"hosting\": \"in-process\""), "{summary}");
    assert!(!summary.contains("\"hosting\": \"processes\""), "{summary}");
}

/// A mistyped key gets the nearest known key suggested, after the message it always had:
/// at the top, in [run], a component's parameters and start values, [log], a verdict,
/// [sweep] and [phase_plane]; a key far from every known one gets none.
#[test]
fn a_mistyped_key_gets_the_nearest_suggested() {
    let cases = [
        (
            "top",
            format!("{VALID}\n[logg]\nsignals = [\"plant.beta\"]\n"),
            "[logg]",
            "logg",
            "unknown key; expected one of: run, components, connections, hosts, log, phase_plane, sweep, verdicts, overrides; did you mean 'log'?",
        ),
        (
            "run",
            broken("stop_time = 1.0", "stop_time = 1.0\nstep_sise = 0.001"),
            "step_sise",
            "run.step_sise",
            "did you mean 'step_size'?",
        ),
        (
            "parameter",
            broken("v_x_kph = 50", "v_x_kp = 50"),
            "v_x_kp",
            "components.plant.v_x_kp",
            "'linear_bicycle' has no parameter 'v_x_kp' (it has: ",
        ),
        (
            "parameter-suffix",
            broken("v_x_kph = 50", "v_x_kp = 50"),
            "v_x_kp",
            "components.plant.v_x_kp",
            "; did you mean 'v_x_kph'?",
        ),
        (
            "parameter-case",
            broken("I_z = 4175", "I_Z = 4175"),
            "I_Z",
            "components.plant.I_Z",
            "; did you mean 'I_z'?",
        ),
        (
            "start",
            format!("{VALID}\n[components.plant.start]\nbeat = 0.1\n"),
            "beat",
            "components.plant.start.beat",
            "has no variable 'beat'",
        ),
        (
            "start-suggested",
            format!("{VALID}\n[components.plant.start]\nbeat = 0.1\n"),
            "beat",
            "components.plant.start.beat",
            "; did you mean 'beta'?",
        ),
        (
            "log",
            format!("{VALID}\n[log]\nsignal = [\"plant.beta\"]\n"),
            "signal =",
            "log.signal",
            "; did you mean 'signals'?",
        ),
        (
            "verdict",
            format!(
                "{VALID}\n[verdicts.small]\ncheck = \"abs_max\"\nsignal = \"plant.beta\"\nmxa_deg = 5\n"
            ),
            "mxa_deg",
            "verdicts.small.mxa_deg",
            "; did you mean 'max_deg'?",
        ),
        (
            "sweep",
            format!("{VALID}\n[sweep]\nkey = \"components.plant.v_x_kph\"\nvalues = [30]\nvalue = [40]\n"),
            "value = [40]",
            "sweep.value",
            "; did you mean 'values'?",
        ),
        (
            "phase-plane",
            format!("{VALID}\n[phase_plane]\nbeta_rang = [-1, 1]\n"),
            "beta_rang",
            "phase_plane.beta_rang",
            "; did you mean 'beta_range'?",
        ),
        (
            "kind",
            broken("kind = \"steering_maneuver\"", "kind = \"steering_manuever\""),
            "steering_manuever",
            "components.driver.kind",
            "; did you mean 'steering_maneuver'?",
        ),
    ];
    for (name, text, line, key, message) in &cases {
        assert_refused(name, text, line, key, message);
    }
    // Names of variables and components, in connections and verdicts.
    let text = broken("-> plant.delta_f", "-> plant.delta_F");
    let c = check("variable-case", &text);
    assert!(
        c.stderr
            .contains("unknown variable 'delta_F' of component 'plant'")
            && c.stderr.contains("; did you mean 'delta_f'?"),
        "{}",
        c.stderr
    );
    let text = broken(
        "\"driver.delta_f -> plant.delta_f\"",
        "\"drivr.delta_f -> plant.delta_f\"",
    );
    let c = check("component-near", &text);
    assert!(
        c.stderr.contains("unknown component 'drivr'")
            && c.stderr.contains("did you mean 'driver'?"),
        "{}",
        c.stderr
    );
    let text = format!(
        "{VALID}\n[verdicts.small]\ncheck = \"abs_max\"\nsignal = \"plant.btea\"\nmax_deg = 5\n"
    );
    let c = check("verdict-signal", &text);
    assert!(
        c.stderr.contains("'plant' has no variable 'btea'")
            && c.stderr.contains("did you mean 'beta'?"),
        "{}",
        c.stderr
    );
    // Nothing near: no suggestion.
    let text = broken("stop_time = 1.0", "stop_time = 1.0\nbanana = 1");
    let c = check("far", &text);
    assert_eq!(c.code, Some(2), "{}", c.stderr);
    assert!(
        c.stderr.contains("key 'run.banana': unknown key") && !c.stderr.contains("did you mean"),
        "{}",
        c.stderr
    );
}
