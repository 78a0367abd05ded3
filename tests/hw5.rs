//! HW5 smart cruise control through the real binaries.

mod common;

use common::*;

const KPH: f64 = 1.0 / 3.6;
const BRAKE_MAX_PA: f64 = 20e6;
const THROTTLE_MAX_PCT: f64 = 100.0;

/// The HW5 vehicle (SCENARIOS.md), restated for the hand computation below.
const MASS: f64 = 1640.0;
const WHEEL_RADIUS: f64 = 0.32;
const FINAL_DRIVE: f64 = 3.36;
const EFFICIENCY: f64 = 0.9;
const C_AERO: f64 = 0.4224;
const F_R: f64 = 0.012;
const G: f64 = 9.80665;

/// Indices where a signal changes value.
fn changes(values: &[f64]) -> Vec<usize> {
    (1..values.len())
        .filter(|&i| values[i] != values[i - 1])
        .collect()
}

fn assert_actuators_are_sane(log: &Log) {
    let (throttle, brake) = (log.column("scc.throttle"), log.column("scc.P_b"));
    assert!(throttle
        .iter()
        .all(|t| (0.0..=THROTTLE_MAX_PCT).contains(t)));
    assert!(brake.iter().all(|b| (0.0..=BRAKE_MAX_PA).contains(b)));
    assert!(
        throttle
            .iter()
            .zip(&brake)
            .all(|(t, b)| *t == 0.0 || *b == 0.0),
        "throttle and brake together"
    );
    assert_eq!(log.last("plant.throttle_clamped"), 0.0);
    assert_eq!(log.last("plant.brake_clamped"), 0.0);
    // No gear change within 1 s of the previous one.
    let time = log.column("time");
    let shifts = changes(&log.column("plant.gear"));
    assert!(!shifts.is_empty());
    for pair in shifts.windows(2) {
        assert!(
            time[pair[1]] - time[pair[0]] >= 1.0 - 1e-9,
            "shifts at {} and {} s",
            time[pair[0]],
            time[pair[1]]
        );
    }
}

#[test]
fn speed_control_reaches_every_plateau() {
    let log = run(&config("hw5_speed"), &[]).assert_ok().log();
    let (time, v) = (log.column("time"), log.column("plant.v"));
    let v_set = log.column("driver.v_set");
    // Set speed [km/h] from each time on (SCENARIOS.md problem 1): 60, 80 at 5 s, 50 at 30 s, 70 at 55 s.
    let plateaus = [
        (0.0, 5.0, 60.0),
        (5.0, 30.0, 80.0),
        (30.0, 55.0, 50.0),
        (55.0, 80.0, 70.0),
    ];
    for (from, to, kph) in plateaus {
        for (i, t) in time.iter().enumerate() {
            if *t >= from && *t < to {
                assert!((v_set[i] - kph * KPH).abs() < 1e-12, "set speed at {t} s");
            }
        }
        // Within 1 km/h before the next change.
        let last = time.iter().rposition(|t| *t < to).unwrap();
        assert!(
            (v[last] - kph * KPH).abs() < 1.0 * KPH,
            "{kph} km/h: {} km/h at {} s",
            v[last] / KPH,
            time[last]
        );
    }
    assert_actuators_are_sane(&log);
    let switches = changes(&log.column("scc.actuator")).len();
    assert!(switches <= 6, "{switches} throttle/brake mode switches");
}

#[test]
fn following_keeps_its_distance_and_uses_both_modes() {
    let log = run(&config("hw5_follow"), &[]).assert_ok().log();
    let (time, clearance, desired) = (
        log.column("time"),
        log.column("scc.clearance"),
        log.column("scc.clearance_des"),
    );
    // Clearance from the positions, independently of the controller's output.
    let (s, s_p) = (log.column("plant.s"), log.column("lead.s_p"));
    for i in 0..time.len() {
        assert!((clearance[i] - (s_p[i] - s[i])).abs() < 1e-9);
        assert!(
            clearance[i] > 5.0,
            "closer than the standstill distance at {} s",
            time[i]
        );
    }
    let mode = log.column("scc.mode");
    assert!(
        mode.contains(&0.0) && mode.contains(&1.0),
        "both speed and distance mode"
    );
    // After the preceding vehicle's last change (70 s), the clearance error settles.
    let error: Vec<f64> = clearance
        .iter()
        .zip(&desired)
        .map(|(c, d)| (c - d).abs())
        .collect();
    let at = |t: f64| time.iter().position(|x| *x >= t).unwrap();
    let late = error[at(85.0)..].iter().fold(0.0f64, |m, e| m.max(*e));
    assert!(late < 0.1, "clearance error after 85 s: {late} m");
    assert!(
        late < 0.1
            * error[at(70.0)..at(75.0)]
                .iter()
                .fold(0.0f64, |m, e| m.max(*e))
    );
    assert_actuators_are_sane(&log);
}

#[test]
fn hostings_agree_for_cruise_control() {
    let processes = run(&config("hw5_follow"), &[]);
    let in_process = run(&config("hw5_follow"), &["--in-process"]);
    assert!(processes.assert_ok().log_bytes() == in_process.assert_ok().log_bytes());
}

/// The plant alone, its inputs held at constant start values.
fn plant_alone(name: &str, starts: &str) -> Log {
    let dir = scratch(name);
    let text = format!(
        "extends = {:?}\n[run]\nstop_time = 10.0\n[components.plant.start]\n{starts}\n",
        repo()
            .join("configs/base/hw5_vehicle.toml")
            .display()
            .to_string()
    );
    run(&write(&dir, "plant.toml", &text), &[])
        .assert_ok()
        .log()
}

#[test]
fn road_load_throttle_holds_the_speed() {
    // At 60 km/h the car starts in 5th gear (i_g = 1): n_e = v/r·i_0 ≈ 1671 rpm, inside
    // the θ = 0 band [1200, 2000] rpm. Road load F = c_aero·v² + f_r·m·g needs
    // T_e = F·r/(i_g·i_0·η); T_e = θ/100·T_full(n_e) − (15 + 0.002·n_e), with T_full
    // linear between 1500 rpm (200 N·m) and 2500 rpm (230 N·m).
    let v = 60.0 * KPH;
    let n_e = v / WHEEL_RADIUS * FINAL_DRIVE * 60.0 / (2.0 * std::f64::consts::PI);
    let t_full = 200.0 + (230.0 - 200.0) * (n_e - 1500.0) / 1000.0;
    let road_load = C_AERO * v * v + F_R * MASS * G;
    let needed = road_load * WHEEL_RADIUS / (FINAL_DRIVE * EFFICIENCY);
    let throttle = (needed + 15.0 + 0.002 * n_e) / t_full * 100.0;
    let log = plant_alone("road-load", &format!("v_kph = 60\nthrottle = {throttle}"));
    assert!(log.column("plant.gear").iter().all(|g| *g == 5.0));
    let a_x = log.column("plant.a_x");
    assert!(
        a_x.iter().all(|a| a.abs() < 1e-3),
        "largest |a_x| {}",
        a_x.iter().fold(0.0f64, |m, a| m.max(a.abs()))
    );
    assert!((log.last("plant.v") - v).abs() < 1e-2);
}

#[test]
fn full_brake_stops_the_car_and_holds_it() {
    let log = plant_alone("full-brake", &format!("v_kph = 100\nP_b = {BRAKE_MAX_PA}"));
    let v = log.column("plant.v");
    assert!(v.iter().all(|x| *x >= 0.0), "never rolls backwards");
    let stopped = v.iter().position(|x| *x == 0.0).expect("the car stops");
    assert!(v[stopped..].iter().all(|x| *x == 0.0), "and stays stopped");
    assert!(log.column("plant.a_x")[stopped + 1..]
        .iter()
        .all(|a| *a == 0.0));
}

#[test]
fn out_of_range_inputs_are_clamped_and_counted_in_the_summary() {
    let dir = scratch("clamped");
    let text = format!(
        "extends = {:?}\n[run]\nstop_time = 1.0\n[components.plant.start]\nv_kph = 30\nthrottle = 150\n",
        repo().join("configs/base/hw5_vehicle.toml").display().to_string()
    );
    let r = run(&write(&dir, "plant.toml", &text), &[]);
    let log = r.assert_ok().log();
    assert!(log
        .column("plant.throttle_applied")
        .iter()
        .all(|t| *t == THROTTLE_MAX_PCT));
    let summary = r.summary();
    let plant = &summary["components"][0];
    assert_eq!(plant["name"], "plant");
    let counted = plant["final_outputs"]["throttle_clamped"].as_f64().unwrap();
    assert!(
        counted >= 1000.0,
        "every step's throttle was clamped: {counted}"
    );
    assert_eq!(plant["final_outputs"]["brake_clamped"], 0.0);
}
