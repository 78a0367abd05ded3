//! The `commonroad_mb` plant against CommonRoad's own `vehicle_dynamics_mb`
//! (commonroad-vehicle-models 3.0.2): the same initial state and input histories through
//! the bench (the real orchestrator, its log.csv) and through the package, states compared
//! over 6–7 s maneuvers. tests/python/commonroad_mb_check.py integrates the package's
//! derivative with the bench's method (RK4 at the bench's step, inputs held), which checks
//! the equations to rounding, and 4 times finer, which measures the bench's integration
//! error. Then the stability control on the sine with dwell: brakes keep a car that spins
//! alone (docs/SCENARIOS.md).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_hostings_agree, config, python, run, scratch, write, Bounded};

/// A maneuver: the plant's set-up and the inputs it gets, as a function of time.
struct Maneuver {
    name: &'static str,
    steering: &'static str,
    v_0: f64,
    stop_time: f64,
    /// Inputs by name at `t`: those of the plant's inputs the maneuver drives.
    inputs: &'static [&'static str],
    signal: fn(f64) -> Vec<f64>,
}

const STEP: f64 = 1e-3;

/// A ramp from 0 at `t0` to `to` at `t1`, held.
fn ramp(t: f64, t0: f64, t1: f64, to: f64) -> f64 {
    to * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
}

/// The road-wheel rate of a sine with dwell of road-wheel amplitude `a` [rad] at 0.7 Hz
/// from 1 s with 0.5 s dwell: the derivative of controllers/src/sine_with_dwell.rs's angle.
fn sine_with_dwell_rate(t: f64, a: f64) -> f64 {
    let (f, dwell, t0) = (0.7, 0.5, 1.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let s = t - t0;
    let quarter3 = 0.75 / f;
    if s < 0.0 {
        0.0
    } else if s < quarter3 {
        a * w * (w * s).cos()
    } else if s < quarter3 + dwell {
        0.0
    } else if s < 1.0 / f + dwell {
        a * w * (w * (s - dwell)).cos()
    } else {
        0.0
    }
}

const MANEUVERS: &[Maneuver] = &[
    // Step steer at 80 km/h: 0.04 rad road-wheel angle ramped in over 0.1 s.
    Maneuver {
        name: "step_steer",
        steering: "angle",
        v_0: 80.0 / 3.6,
        stop_time: 6.0,
        inputs: &["delta_f"],
        signal: |t| vec![ramp(t, 1.0, 1.1, 0.04)],
    },
    // Sine with dwell of 0.06 rad at the road wheels (about 50 deg at the steering wheel),
    // steered by rate as CommonRoad's input u1 is (within its 0.4 rad/s limit).
    Maneuver {
        name: "sine_with_dwell",
        steering: "rate",
        v_0: 80.0 / 3.6,
        stop_time: 7.0,
        inputs: &["delta_f_dot"],
        signal: |t| vec![sine_with_dwell_rate(t, 0.06)],
    },
    // Braking in a turn: 0.05 rad at 60 km/h, then -3 m/s² from 2 to 5 s (CommonRoad's
    // torque split) and 300 N*m more on the right front wheel from 3 s (the bench's brake
    // input).
    Maneuver {
        name: "braking_in_a_turn",
        steering: "angle",
        v_0: 60.0 / 3.6,
        stop_time: 6.0,
        inputs: &["delta_f", "a_cmd", "T_b_RF"],
        signal: |t| {
            vec![
                ramp(t, 0.5, 0.8, 0.05),
                if (2.0..5.0).contains(&t) { -3.0 } else { 0.0 },
                if t >= 3.0 { 300.0 } else { 0.0 },
            ]
        },
    },
];

fn unit(input: &str) -> &'static str {
    match input {
        "delta_f" => "rad",
        "delta_f_dot" => "rad/s",
        "a_cmd" => "m/s^2",
        _ => "N*m",
    }
}

/// The inputs as a CSV that a replay component plays, one row per step.
fn inputs_csv(m: &Maneuver) -> String {
    let mut text = String::from("time [s]");
    for i in m.inputs {
        text += &format!(",{i} [{}]", unit(i));
    }
    text += "\n";
    let n = (m.stop_time / STEP).round() as usize;
    for k in 0..=n {
        let t = k as f64 * STEP;
        text += &format!("{t}");
        for v in (m.signal)(t) {
            text += &format!(",{v}");
        }
        text += "\n";
    }
    text
}

fn scenario(m: &Maneuver, dir: &Path) -> PathBuf {
    write(dir, "inputs.csv", &inputs_csv(m));
    let vehicle = config("vehicles/bmw_320i").display().to_string();
    let outputs: Vec<String> = m.inputs.iter().map(|i| format!("{i} = \"{i}\"")).collect();
    let connections: Vec<String> = m
        .inputs
        .iter()
        .map(|i| format!("\"inputs.{i} -> plant.{i}\""))
        .collect();
    write(
        dir,
        "scenario.toml",
        &format!(
            r#"extends = "{vehicle}"
connections = [{connections}]

[run]
stop_time = {stop}
step_size = {STEP}

[components.plant]
kind = "commonroad_mb"
steering = "{steering}"
v_0 = {v_0}

[components.inputs]
kind = "replay"
file = "inputs.csv"
outputs = {{ {outputs} }}
"#,
            connections = connections.join(", "),
            stop = m.stop_time,
            steering = m.steering,
            v_0 = m.v_0,
            outputs = outputs.join(", "),
        ),
    )
}

/// The Python with CommonRoad's package: the shared venv if it has the package, else the
/// one tests/python/requirements-commonroad.txt makes.
fn commonroad_python() -> PathBuf {
    let python = python::venv_dir("python-venv-commonroad").join("bin/python");
    let has_package = Command::new(&python)
        .args(["-c", "import vehiclemodels.vehicle_dynamics_mb"])
        .bounded_output()
        .is_ok_and(|o| o.status.success());
    if has_package {
        return python;
    }
    python::venv(
        "python-venv-commonroad",
        "requirements-commonroad.txt",
        "commonroad-vehicle-models",
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// States compared, with the bound on the bench's integration error against the fine
/// solution as a share of the state's peak.
const STATES: &[&str] = &[
    "X",
    "Y",
    "v_x",
    "v_y",
    "psi",
    "gamma",
    "phi",
    "phi_dot",
    "theta",
    "theta_dot",
    "z",
    "omega_LF",
    "omega_RF",
    "omega_LR",
    "omega_RR",
];

/// Same equations, same integrator: rounding only.
const SAME_STEP_TOLERANCE: f64 = 1e-9;
/// The bench's RK4 at 1 ms against a 4 times finer one, relative to the peak.
const REFERENCE_TOLERANCE: f64 = 1e-3;

fn check(m: &Maneuver, python: &Path) -> Vec<String> {
    let dir = scratch(&format!("commonroad_mb-{}", m.name));
    let r = run(&scenario(m, &dir), &["--in-process"]);
    r.assert_ok();
    let mut command = Command::new(python);
    command
        .arg(common::repo().join("tests/python/commonroad_mb_check.py"))
        .arg(r.dir.join("log.csv"))
        .args(["--vehicle", "2", "--steering", m.steering])
        .args(["--step", &STEP.to_string(), "--reference-substeps", "4"])
        .arg(format!("--init=v_0={}", m.v_0));
    for i in m.inputs {
        command.arg(format!("--input={i}=inputs.{i}"));
    }
    let out = command.bounded_output().expect("python runs");
    assert!(
        out.status.success(),
        "{}: {}",
        m.name,
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let mut failures = Vec::new();
    for s in STATES {
        let peak = report["peak"][s].as_f64().unwrap().max(1e-3);
        let same = report["errors"]["same_step"][s].as_f64().unwrap();
        let reference = report["errors"]["reference"][s].as_f64().unwrap();
        eprintln!(
            "{:<18} {s:<10} peak {peak:10.4e}  |bench - CommonRoad, same step| {same:9.2e}  |bench - CommonRoad, h/4| {reference:9.2e}",
            m.name
        );
        if same > SAME_STEP_TOLERANCE * peak.max(1.0) {
            failures.push(format!(
                "{}: {s} differs by {same} at the same step",
                m.name
            ));
        }
        if reference > REFERENCE_TOLERANCE * peak {
            failures.push(format!(
                "{}: {s} differs by {reference} from the fine solution (peak {peak})",
                m.name
            ));
        }
    }
    failures
}

#[test]
fn the_bench_integrates_commonroads_multi_body_equations() {
    let python = commonroad_python();
    // The maneuvers in parallel: each is a run and a pure-Python integration.
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = MANEUVERS
            .iter()
            .map(|m| s.spawn(|| check(m, &python)))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a maneuver's check panicked"))
            .collect()
    });
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn brake_stability_control_keeps_the_car_that_spins_alone() {
    // The shipped controlled config passes every criterion at 80 deg.
    let controlled = run(&config("cr_mb_swd_esc"), &["--in-process"]);
    controlled.assert_ok();
    let log = controlled.log();
    let torque = log.column("brakes.T_b_RF");
    assert!(
        torque
            .iter()
            .chain(log.column("brakes.T_b_LF").iter())
            .any(|t| *t > 100.0),
        "the controller never brakes"
    );
    // Alone, at the same amplitude, the car spins: its yaw rate passes 2 rad/s (then it
    // rolls over and the model stops, docs/MODELS.md).
    let open = run(
        &config("cr_mb_swd"),
        &[
            "--in-process",
            "--set",
            "components.driver.amplitude={value=80,unit=\"deg\"}",
            "--set",
            "run.stop_time=2.95",
        ],
    );
    let gamma = open.log().column("plant.gamma");
    let peak = gamma.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    assert!(peak > 2.0, "open loop peak yaw rate {peak} rad/s");
    let controlled_peak = log
        .column("plant.gamma")
        .iter()
        .fold(0.0f64, |m, g| m.max(g.abs()));
    assert!(
        controlled_peak < 1.0,
        "controlled peak yaw rate {controlled_peak}"
    );
}

#[test]
fn the_multi_body_configs_give_identical_logs_in_process_and_as_processes() {
    for name in ["cr_mb_swd", "cr_mb_swd_esc"] {
        assert_hostings_agree(name);
    }
}
