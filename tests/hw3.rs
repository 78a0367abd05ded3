//! HW3 through the real binaries: the nonlinear single track's tires and aligning-moment
//! table seen in its outputs, and the phase-plane analysis.

mod common;

use common::*;

/// The `hw3` set (SCENARIOS.md), restated so the checks do not go through the configs.
const M: f64 = 2450.0;
const L: f64 = 2.85;
const L_F: f64 = 1.070;
const C_F: f64 = 73305.0;
const G: f64 = 9.80665;

/// One step of the open-loop plant from rest with a given road-wheel angle; the first row
/// holds the tire outputs at t_0.
fn tires_at(delta_f_deg: f64) -> Log {
    let dir = scratch("hw3-tires");
    let path = variant(
        &dir,
        "hw3_100kph_0deg",
        &format!(
            "[run]\nstop_time = 0.001\n[components.plant.start]\ndelta_f_deg = {delta_f_deg}\n"
        ),
    );
    let r = run(&path, &[]);
    r.assert_ok();
    r.log()
}

/// `M_z(α, F_z)` read from the shipped table by hand: bilinear in F_z at a row of α.
fn table_at_row(alpha_deg: f64, f_z: f64) -> f64 {
    let text = std::fs::read_to_string(repo().join("configs/sat_table.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let loads: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|c| c[3..].parse().unwrap())
        .collect();
    for line in lines {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        if cells[0] == alpha_deg {
            let j = loads.iter().position(|&l| l > f_z).unwrap();
            let w = (f_z - loads[j - 1]) / (loads[j] - loads[j - 1]);
            return cells[j] * (1.0 - w) + cells[j + 1] * w;
        }
    }
    panic!("no row {alpha_deg}");
}

#[test]
fn the_arctan_tire_starts_with_the_cornering_stiffness() {
    let log = tires_at(1e-4);
    let (alpha, force) = (log.column("plant.alpha_f")[0], log.column("plant.F_yf")[0]);
    assert!((alpha - 1e-4f64.to_radians()).abs() < 1e-18);
    assert!(
        relative_error(force / alpha, C_F) < 1e-6,
        "slope {}",
        force / alpha
    );
}

#[test]
fn the_aligning_moment_table_is_exact_at_breakpoints_and_clamped_outside() {
    // With β = γ = 0 the rear slip is zero, so M_z_tires = 2·M_z(δ_f, F_zf).
    let f_zf = M * G * (L - L_F) / (2.0 * L);
    for alpha_deg in [-10.0, -1.0, 2.0, 4.0, 15.0] {
        let log = tires_at(alpha_deg);
        let expected = 2.0 * table_at_row(alpha_deg, f_zf);
        let got = log.column("plant.M_z_tires")[0];
        assert!(
            (got - expected).abs() < 1e-9,
            "{alpha_deg} deg: {got} vs {expected}"
        );
    }
    let at_edge = tires_at(20.0).column("plant.M_z_tires")[0];
    let outside = tires_at(35.0).column("plant.M_z_tires")[0];
    assert_eq!(at_edge, outside, "clamped beyond the last row");
}

fn phase_plane(name: &str) -> serde_json::Value {
    let dir = scratch(name);
    succeed(
        orchestrator()
            .args(["phase-plane"])
            .arg(config(name))
            .arg("--out")
            .arg(&dir),
    );
    let text = std::fs::read_to_string(dir.join("phase_plane.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn equilibria(report: &serde_json::Value) -> &Vec<serde_json::Value> {
    report["equilibria"].as_array().unwrap()
}

#[test]
fn at_zero_steer_the_origin_is_the_only_equilibrium_and_stable() {
    for name in ["hw3_100kph_0deg", "hw3_70kph_0deg", "hw3_150kph_0deg"] {
        let report = phase_plane(name);
        let found = equilibria(&report);
        assert_eq!(found.len(), 1, "{name}: {found:?}");
        let state = found[0]["state"].as_array().unwrap();
        assert!(
            state.iter().all(|x| x.as_f64().unwrap().abs() < 1e-9),
            "{name}"
        );
        assert!(
            found[0]["type"].as_str().unwrap().starts_with("stable"),
            "{name}"
        );
        // The grid's start at the origin stays there.
        assert!(report["converged"].as_u64().unwrap() >= 1);
    }
}

#[test]
fn equilibria_are_true_roots_and_steering_shrinks_the_stable_region() {
    let mut converged = Vec::new();
    for deg in [0, 3, 6] {
        let report = phase_plane(&format!("hw3_100kph_{deg}deg"));
        assert_eq!(report["total"], 169, "13 x 13 starts of 0.25 over ±1.5");
        for e in equilibria(&report) {
            assert!(e["residual"].as_f64().unwrap() < 1e-10, "{deg} deg: {e}");
        }
        let stable: Vec<_> = equilibria(&report)
            .iter()
            .filter(|e| e["type"] == "stable_focus")
            .collect();
        assert_eq!(stable.len(), 1, "{deg} deg: one stable focus");
        converged.push(report["converged"].as_u64().unwrap());
    }
    assert!(
        converged[0] > converged[1] && converged[1] > converged[2],
        "{converged:?}"
    );
}

#[test]
fn phase_planes_are_reproducible() {
    let a = scratch("pp-a");
    let b = scratch("pp-b");
    for dir in [&a, &b] {
        succeed(
            orchestrator()
                .arg("phase-plane")
                .arg(config("hw3_100kph_3deg"))
                .arg("--out")
                .arg(dir),
        );
    }
    for file in ["phase_plane.csv", "phase_plane.json"] {
        assert!(
            std::fs::read(a.join(file)).unwrap() == std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn a_swept_phase_plane_equals_the_single_ones() {
    let dir = scratch("pp-sweep");
    succeed(
        orchestrator()
            .arg("phase-plane")
            .arg(config("hw3_100kph_sweep"))
            .arg("--out")
            .arg(&dir),
    );
    for deg in [0, 3, 6] {
        let single = scratch("pp-single");
        succeed(
            orchestrator()
                .arg("phase-plane")
                .arg(config(&format!("hw3_100kph_{deg}deg")))
                .arg("--out")
                .arg(&single),
        );
        let swept = dir.join(format!(
            "hw3_100kph_sweep/delta_f_deg={deg}/phase_plane.csv"
        ));
        assert!(
            std::fs::read(swept).unwrap() == std::fs::read(single.join("phase_plane.csv")).unwrap(),
            "{deg} deg"
        );
    }
}
