//! The CommonRoad models against CommonRoad's own Python implementation
//! (`commonroad-vehicle-models` 3.0.2 in target/python-venv-commonroad): the shipped
//! parameter bases value by value, and the single-track drift model (`commonroad_std`)
//! over four maneuvers, the same start state and input histories through the bench (the
//! orchestrator, log.csv) and through CommonRoad's `vehicle_dynamics_std`
//! (tests/python/commonroad_check.py). docs/MODELS.md states the tolerances and why.

mod common;

use std::path::Path;
use std::process::Command;

use common::{repo, run, scratch, write, Bounded};

fn python() -> std::path::PathBuf {
    common::python::venv(
        "python-venv-commonroad",
        "requirements-commonroad.txt",
        "commonroad-vehicle-models",
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn check(args: &[&str]) -> serde_json::Value {
    let output = Command::new(python())
        .arg(repo().join("tests/python/commonroad_check.py"))
        .args(args)
        .bounded_output()
        .expect("the check script starts");
    assert!(
        output.status.success(),
        "commonroad_check.py {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("the script prints JSON")
}

#[test]
fn vehicle_bases_are_commonroads_parameter_sets() {
    let dir = repo().join("configs/vehicles");
    let result = check(&["parameters", dir.to_str().unwrap()]);
    assert_eq!(result["mismatches"], serde_json::json!([]), "{result}");
    // 82 parameters in each of the three sets.
    assert_eq!(result["checked"], 246, "{result}");
}

/// `configs/base/hw5_drivetrain.toml` holds the HW5 powertrain and brakes as
/// `configs/base/hw5_vehicle.toml` does: the cruise scenario's car has the homework's
/// drivetrain.
#[test]
fn drivetrain_base_has_the_hw5_numbers() {
    let read = |path: &str, component: &str| -> toml::Table {
        let text = std::fs::read_to_string(repo().join(path)).expect(path);
        let mut doc: toml::Table = text.parse().expect("TOML");
        let components = doc.remove("components").expect("components");
        let toml::Value::Table(mut components) = components else {
            panic!("{path}: components is not a table")
        };
        match components.remove(component) {
            Some(toml::Value::Table(t)) => t,
            _ => panic!("{path}: no components.{component}"),
        }
    };
    let drivetrain = read("configs/base/hw5_drivetrain.toml", "drivetrain");
    let vehicle = read("configs/base/hw5_vehicle.toml", "plant");
    let mut compared = 0;
    for (key, value) in &drivetrain {
        if key == "kind" {
            continue;
        }
        assert_eq!(
            Some(value),
            vehicle.get(key),
            "'{key}' differs from hw5_vehicle.toml"
        );
        compared += 1;
    }
    // K_brake, idle speed, final drive, efficiency, dwell, ratios and the four curves.
    assert_eq!(compared, 10);
}

/// One maneuver: a CommonRoad vehicle, its start speed, and the inputs by time.
struct Maneuver {
    name: &'static str,
    vehicle: u8,
    v0: f64,
    stop: f64,
    step: f64,
    substeps: usize,
    /// How many times finer CommonRoad's reference solution steps.
    finer: usize,
    /// `(δ̇ [rad/s], a [m/s²])` at `t`.
    inputs: fn(f64) -> (f64, f64),
}

const BASES: [&str; 3] = ["ford_escort", "bmw_320i", "vw_vanagon"];

/// The inputs as a replay table, one row per step, and the bench's run of them.
fn run_bench(m: &Maneuver, dir: &Path) -> std::path::PathBuf {
    let steps = (m.stop / m.step).round() as usize;
    let mut csv = String::from("time [s],delta_dot [rad/s],acceleration [m/s^2]\n");
    for k in 0..=steps {
        let t = k as f64 * m.step;
        let (rate, a) = (m.inputs)(t);
        csv.push_str(&format!("{t},{rate},{a}\n"));
    }
    write(dir, "inputs.csv", &csv);
    let base = repo()
        .join("configs/vehicles")
        .join(format!("{}.toml", BASES[m.vehicle as usize - 1]));
    let config = write(
        dir,
        &format!("{}.toml", m.name),
        &format!(
            r#"extends = {base:?}
connections = ["inputs.delta_dot -> plant.delta_dot", "inputs.acceleration -> plant.acceleration"]

[run]
stop_time = {stop}
step_size = {step}

[components.inputs]
kind = "replay"
file = "inputs.csv"
outputs = {{ delta_dot = "delta_dot", acceleration = "acceleration" }}

[components.plant]
kind = "commonroad_std"
substeps = {substeps}

[components.plant.start]
v = {v0}
"#,
            stop = m.stop,
            step = m.step,
            substeps = m.substeps,
            v0 = m.v0,
        ),
    );
    let bench = run(&config, &[]);
    bench.assert_ok();
    bench.dir.join("log.csv")
}

fn sine_with_dwell(t: f64) -> (f64, f64) {
    // 0.7 Hz, 0.08 rad at the road wheels: three quarters of a period, 0.5 s dwell, the
    // last quarter (peak rate 0.35 rad/s, inside the 0.4 rad/s limit).
    let (amplitude, w) = (0.08, 2.0 * std::f64::consts::PI * 0.7);
    let quarter = 0.25 / 0.7;
    let (start, dwell) = (1.0, 0.5);
    let rate = |tau: f64| amplitude * w * (w * tau).cos();
    let r = if t < start {
        0.0
    } else if t < start + 3.0 * quarter {
        rate(t - start)
    } else if t < start + 3.0 * quarter + dwell {
        0.0
    } else if t < start + 4.0 * quarter + dwell {
        rate(t - start - dwell)
    } else {
        0.0
    };
    (r, 0.0)
}

const MANEUVERS: [Maneuver; 4] = [
    Maneuver {
        name: "step_steer",
        vehicle: 1,
        v0: 20.0,
        stop: 6.0,
        step: 1e-3,
        substeps: 1,
        finer: 4,
        // 0.04 rad in 0.1 s from 1 s.
        inputs: |t| (if (1.0..1.1).contains(&t) { 0.4 } else { 0.0 }, 0.0),
    },
    Maneuver {
        name: "sine_with_dwell",
        vehicle: 2,
        v0: 22.0,
        stop: 6.0,
        step: 1e-3,
        substeps: 1,
        finer: 4,
        inputs: sine_with_dwell,
    },
    Maneuver {
        name: "braking_in_a_turn",
        vehicle: 3,
        v0: 20.0,
        stop: 6.0,
        step: 1e-3,
        substeps: 1,
        finer: 4,
        // 0.025 rad by 0.75 s (a_y ≈ 4 m/s²), then −3 m/s² from 2 s to 6 s (20 → 8 m/s).
        inputs: |t| {
            let rate = if (0.5..0.75).contains(&t) { 0.1 } else { 0.0 };
            let a = if t >= 2.0 { -3.0 } else { 0.0 };
            (rate, a)
        },
    },
    Maneuver {
        name: "acceleration_from_rest",
        vehicle: 1,
        v0: 0.0,
        stop: 5.0,
        step: 1e-3,
        substeps: 10,
        finer: 2,
        // 2.5 m/s² from 0.5 s, through the kinematic blend; 0.02 rad of steering at 3 s.
        inputs: |t| {
            let rate = if (3.0..3.2).contains(&t) { 0.1 } else { 0.0 };
            (rate, if t >= 0.5 { 2.5 } else { 0.0 })
        },
    },
];

/// Largest difference of each state against CommonRoad with the bench's own fixed step:
/// the equations are the same to rounding.
const SAME_STEP: [(&str, f64); 9] = [
    ("X", 1e-9),
    ("Y", 1e-9),
    ("delta", 1e-12),
    ("v", 1e-10),
    ("psi", 1e-10),
    ("gamma", 1e-10),
    ("beta", 1e-10),
    ("omega_f", 1e-9),
    ("omega_r", 1e-9),
];

/// Against CommonRoad at a finer step: the bench's integration error.
const FINE_STEP: [(&str, f64); 9] = [
    ("X", 1e-3),
    ("Y", 1e-3),
    ("delta", 1e-9),
    ("v", 1e-4),
    ("psi", 1e-4),
    ("gamma", 1e-4),
    ("beta", 1e-4),
    ("omega_f", 1e-2),
    ("omega_r", 1e-2),
];

fn compare(m: &Maneuver) {
    let dir = scratch(&format!("commonroad-{}", m.name));
    let log = run_bench(m, &dir);
    let result = check(&[
        "std",
        &m.vehicle.to_string(),
        log.to_str().unwrap(),
        &m.step.to_string(),
        &m.substeps.to_string(),
        &m.finer.to_string(),
    ]);
    println!("{}: {result}", m.name);
    assert_eq!(result["finite"], true, "{}: {result}", m.name);
    let rows = (m.stop / m.step).round() as u64 + 1;
    assert_eq!(result["rows"], rows, "{}", m.name);
    for (which, limits) in [("fixed_step", SAME_STEP), ("fine_step", FINE_STEP)] {
        for (state, limit) in limits {
            let d = result[which][state].as_f64().expect("a number");
            assert!(
                d <= limit,
                "{}: {state} differs from CommonRoad's ({which}) by {d:e} > {limit:e}: {result}",
                m.name
            );
        }
    }
}

#[test]
fn std_step_steer_matches_commonroad() {
    compare(&MANEUVERS[0]);
}

#[test]
fn std_sine_with_dwell_matches_commonroad() {
    compare(&MANEUVERS[1]);
}

#[test]
fn std_braking_in_a_turn_matches_commonroad() {
    compare(&MANEUVERS[2]);
}

#[test]
fn std_acceleration_from_rest_matches_commonroad() {
    compare(&MANEUVERS[3]);
}
