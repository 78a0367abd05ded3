//! HW1 through the real binaries: step steer against the closed-form steady state, and
//! the design inverses against their targets.

mod common;

use common::{config, relative_error, run};

/// The `hw1` set, restated here so that the test does not trust the configs' numbers
/// through the code under test.
const M: f64 = 1723.8;
const L: f64 = 2.7;
const L_F: f64 = 1.24;
const C_F: f64 = 67248.0;
const C_R: f64 = 53248.0;
const STEERING_RATIO: f64 = 15.0;
const G: f64 = 9.80665;

/// Steady state of the linear single track with per-tire stiffness C (axle 2C):
/// setting β̇ = γ̇ = 0 and eliminating gives
///   γ/δ = v / (L + K·v²),   K = m/L·(l_r/(2C_f) − l_f/(2C_r)),
///   β/δ = (l_r − m·l_f·v²/(2C_r·L)) / (L + K·v²).
fn steady_state(v: f64, delta: f64, l_f: f64, c_f: f64, c_r: f64) -> (f64, f64) {
    let l_r = L - l_f;
    let k = M / L * (l_r / (2.0 * c_f) - l_f / (2.0 * c_r));
    let denominator = L + k * v * v;
    let beta = (l_r - M * l_f * v * v / (2.0 * c_r * L)) * delta / denominator;
    (beta, v * delta / denominator)
}

#[test]
fn step_steer_ends_in_the_closed_form_steady_state() {
    let delta_f = 20f64.to_radians() / STEERING_RATIO;
    for kph in [30, 50, 70] {
        let r = run(&config(&format!("hw1_step_{kph}kph")), &[]);
        r.assert_ok();
        let log = r.log();
        let v = kph as f64 / 3.6;
        let (beta, gamma) = steady_state(v, delta_f, L_F, C_F, C_R);
        assert!(relative_error(log.last("driver.delta_f"), delta_f) < 1e-12);
        let (b, g) = (log.last("plant.beta"), log.last("plant.gamma"));
        assert!(
            relative_error(b, beta) < 1e-6,
            "{kph} km/h: beta {b} vs {beta}"
        );
        assert!(
            relative_error(g, gamma) < 1e-6,
            "{kph} km/h: gamma {g} vs {gamma}"
        );
        // Six seconds at h = 1 ms: rows for t = 0 … 6 s.
        assert_eq!(log.rows.len(), 6001);
        assert_eq!(log.last("time"), 6.0);
    }
}

#[test]
fn step_steer_starts_at_one_second_and_ramps_for_two_tenths() {
    let log = run(&config("hw1_step_50kph"), &[]).assert_ok().log();
    let time = log.column("time");
    let delta_sw = log.column("driver.delta_sw");
    for (t, d) in time.iter().zip(&delta_sw) {
        let expected = 20f64.to_radians() * ((t - 1.0) / 0.2).clamp(0.0, 1.0);
        assert!((d - expected).abs() < 1e-12, "t = {t}: {d} vs {expected}");
    }
    // The plant does not move before the steering does.
    let gamma = log.column("plant.gamma");
    assert!(time.iter().zip(&gamma).all(|(t, g)| *t > 1.0 || *g == 0.0));
}

fn understeer_deg_per_g(l_f: f64, c_f: f64, c_r: f64) -> f64 {
    let k = M / L * ((L - l_f) / (2.0 * c_f) - l_f / (2.0 * c_r));
    k.to_degrees() * G
}

#[test]
fn design_inverses_reproduce_their_targets() {
    for (name, target) in [("neutral", 0.0), ("us2", 2.0), ("os1", -1.0)] {
        for design in ["lf", "split"] {
            let r = run(&config(&format!("hw1_{design}_{name}")), &[]);
            r.assert_ok();
            let summary = r.summary();
            let calculated = &summary["components"][0]["calculated_parameters"];
            let l_f = calculated["l_f_used"].as_f64().expect("l_f_used");
            let c_f = calculated["C_f_used"].as_f64().expect("C_f_used");
            let c_r = calculated["C_r_used"].as_f64().expect("C_r_used");
            let achieved = understeer_deg_per_g(l_f, c_f, c_r);
            assert!(
                (achieved - target).abs() <= 1e-9 * target.abs().max(1.0),
                "{design} {name}: {achieved}"
            );
            if design == "lf" {
                assert_eq!(
                    (c_f, c_r),
                    (C_F, C_R),
                    "the l_f design keeps the stiffnesses"
                );
            } else {
                assert_eq!(l_f, L_F, "the split design keeps the CoG");
                assert!(
                    (c_f + c_r - 1.2e5).abs() < 1e-6,
                    "the split keeps C_f + C_r"
                );
            }
        }
    }
}

#[test]
fn neutral_steer_designs_balance_the_axles() {
    let r = run(&config("hw1_lf_neutral"), &[]);
    let calculated = &r.assert_ok().summary()["components"][0]["calculated_parameters"];
    let l_f = calculated["l_f_used"].as_f64().unwrap();
    // l_f·C_f = l_r·C_r  ⇔  l_f = L·C_r/(C_f + C_r).
    assert!(relative_error(l_f, L * C_R / (C_F + C_R)) < 1e-12);
    let r = run(&config("hw1_split_neutral"), &[]);
    let calculated = &r.assert_ok().summary()["components"][0]["calculated_parameters"];
    let c_f = calculated["C_f_used"].as_f64().unwrap();
    // C_f = l_r·(C_f + C_r)/L.
    assert!(relative_error(c_f, (L - L_F) * 1.2e5 / L) < 1e-12);
}
