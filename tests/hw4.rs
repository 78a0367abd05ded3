//! HW4 vehicle stability control through the real binaries.

mod common;

use std::time::Duration;

use common::*;

/// The HW4 boundary layer Φ [rad/s] (the controller's default, SCENARIOS.md).
const PHI: f64 = 0.05;

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn open_loop_spins() {
    let log = run(&config("hw4_open"), &[]).assert_ok().log();
    assert!(
        log.last("plant.beta").abs() > 1.0,
        "beta ends at {}",
        log.last("plant.beta")
    );
    // The road: 0.85, ramp over 5.0–5.5 s to 0.5, sampled at t_k.
    let (time, mu) = (log.column("time"), log.column("road.mu"));
    for (t, m) in time.iter().zip(&mu) {
        let expected = 0.85 + (0.5 - 0.85) * ((t - 5.0) / 0.5).clamp(0.0, 1.0);
        assert!((m - expected).abs() < 1e-12, "t = {t}");
    }
}

#[test]
fn s1_holds_the_yaw_rate_in_the_boundary_layer_s2_holds_the_slip_angle() {
    let open = run(&config("hw4_open"), &[]).assert_ok().log();
    let s1 = run(&config("hw4_s1"), &[]).assert_ok().log();
    let s2 = run(&config("hw4_s2"), &[]).assert_ok().log();
    // s1: once |γ − γ_des| ≤ Φ it stays there.
    let (gamma, gamma_des) = (s1.column("plant.gamma"), s1.column("controller.gamma_des"));
    let error: Vec<f64> = gamma.iter().zip(&gamma_des).map(|(g, d)| g - d).collect();
    let reached = error
        .iter()
        .position(|e| e.abs() <= PHI)
        .expect("s1 reaches the boundary layer");
    assert!(
        error[reached..].iter().all(|e| e.abs() <= PHI + 1e-9),
        "s1 leaves the boundary layer"
    );
    let mode = s1.column("controller.mode");
    assert!(
        mode[reached..].iter().all(|m| *m == 2.0),
        "mode 2 in the boundary layer"
    );
    // The spec's start state has γ₀ = γ_des(t_0) (within 1e-4 rad/s): s1 starts inside
    // the layer. From γ₀ = 0 it must reach it, in mode 1 until then, then stay.
    assert_eq!(reached, 0, "the spec's start is inside the boundary layer");
    let from_rest = run(
        &config("hw4_s1"),
        &["--set", "components.plant.start.gamma=0.0"],
    )
    .assert_ok()
    .log();
    let error: Vec<f64> = from_rest
        .column("plant.gamma")
        .iter()
        .zip(&from_rest.column("controller.gamma_des"))
        .map(|(g, d)| g - d)
        .collect();
    let reached = error.iter().position(|e| e.abs() <= PHI).unwrap();
    let mode = from_rest.column("controller.mode");
    assert!(
        reached > 0,
        "from gamma = 0 the error starts outside the layer"
    );
    assert!(
        mode[..reached].iter().all(|m| *m == 1.0),
        "mode 1 while reaching"
    );
    assert!(
        error[reached..].iter().all(|e| e.abs() <= PHI + 1e-9)
            && mode[reached..].iter().all(|m| *m == 2.0),
        "s1 stays in the boundary layer once it has reached it"
    );
    // s2 keeps β well below open loop and s1; s1 lets it drift. (All start at β = 0.3 rad:
    // compare from the friction drop at 5 s on.)
    let from = s1.column("time").iter().position(|t| *t >= 5.0).unwrap();
    let late_beta = |log: &Log| max_abs(&log.column("plant.beta")[from..]);
    let (b_open, b_s1, b_s2) = (late_beta(&open), late_beta(&s1), late_beta(&s2));
    assert!(
        b_s2 < 0.5 * b_s1 && b_s2 < 0.1 * b_open,
        "max |beta|: open {b_open}, s1 {b_s1}, s2 {b_s2}"
    );
    assert!(s1.last("plant.beta").abs() > s2.last("plant.beta").abs());
    // The command respects its limit.
    for log in [&s1, &s2] {
        assert!(max_abs(&log.column("controller.M_z")) <= 10_000.0);
    }
}

#[test]
fn linear_equivalent_control_overestimates_and_spins() {
    for surface in ["s1", "s2"] {
        let nonlinear = run(&config(&format!("hw4_{surface}")), &[])
            .assert_ok()
            .log();
        let linear = run(&config(&format!("hw4_{surface}_linear")), &[])
            .assert_ok()
            .log();
        if surface == "s1" {
            // s1's equivalent control is the cancelled tire moment itself.
            let ratio =
                linear.column("controller.M_z_eq")[0] / nonlinear.column("controller.M_z_eq")[0];
            assert!(
                (10.0..40.0).contains(&ratio),
                "the linear model predicts {ratio}x the tire moment"
            );
        }
        assert!(
            linear.last("plant.beta").abs() > 1.0,
            "{surface}: the linear form spins the car"
        );
        assert!(
            nonlinear.last("plant.beta").abs() < 0.5,
            "{surface}: the nonlinear form does not"
        );
    }
}

#[test]
fn hostings_agree_for_stability_control() {
    for name in ["hw4_s2", "hw4_open"] {
        let processes = run(&config(name), &[]);
        let in_process = run(&config(name), &["--in-process"]);
        assert!(
            processes.assert_ok().log_bytes() == in_process.assert_ok().log_bytes(),
            "{name}"
        );
    }
}

#[test]
fn closed_loop_phase_planes() {
    let dir = scratch("hw4-pp");
    let mut converged = Vec::new();
    for name in [
        "hw3_100kph_6deg",
        "hw4_phase_plane_s1",
        "hw4_phase_plane_s2",
    ] {
        let out = dir.join(name);
        succeed(
            orchestrator()
                .arg("phase-plane")
                .arg(config(name))
                .arg("--out")
                .arg(&out),
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("phase_plane.json")).unwrap())
                .unwrap();
        converged.push(report["converged"].as_u64().unwrap());
    }
    // s2 stabilises every start of the grid; open loop at 6 deg almost none converge in 5 s.
    assert_eq!(converged[2], 169, "{converged:?}");
    assert!(converged[0] < 10, "{converged:?}");
}

/// The command a newcomer types first, from the repository root, no flags.
#[test]
fn the_first_command_runs_plant_and_controller_as_separate_processes() {
    let mut child = orchestrator()
        .arg("configs/hw4_s1.toml")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut seen = std::collections::BTreeSet::new();
    wait_until(Duration::from_secs(120), || {
        for (child_pid, cmdline) in children(pid) {
            let comm =
                std::fs::read_to_string(format!("/proc/{child_pid}/comm")).unwrap_or_default();
            seen.insert((
                comm.trim().to_string(),
                cmdline.contains("--instance controller"),
            ));
        }
        seen.contains(&("plant".to_string(), false))
            && seen.contains(&("controller".to_string(), true))
            || matches!(child.try_wait(), Ok(Some(_)))
    });
    let output = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    // The run completes; its verdict beta_small fails by design (s1 lets beta drift), as
    // the config expects: the run passes.
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("verdicts failed as expected (by design): beta_small; the run passes")
            && stdout.contains("fail (expected: s1 holds gamma on gamma_des"),
        "{stdout}"
    );
    assert!(
        seen.contains(&("plant".to_string(), false)),
        "no plant process seen: {seen:?}"
    );
    assert!(
        seen.contains(&("controller".to_string(), true)),
        "no controller process seen: {seen:?}"
    );
    let folder = stdout
        .lines()
        .find_map(|l| l.strip_prefix("results: "))
        .expect("the run folder is printed");
    let folder = repo().join(folder.trim());
    assert!(
        folder.starts_with(repo().join("runs/hw4_s1")),
        "{}",
        folder.display()
    );
    assert!(Log::read(&folder.join("log.csv")).rows.len() == 10_001);
    std::fs::remove_dir_all(&folder).unwrap();
}

/// FMVSS 126 on the HW4 car: the slowly increasing steer measures A, the sine-with-dwell
/// series runs 1.5 A … 6.5 A for open loop, s1 and s2 (`orchestrator test`, in-process),
/// and the standard's criteria give what docs/SCENARIOS.md reports.
#[test]
fn sine_with_dwell_series_for_open_loop_s1_and_s2() {
    let out = scratch("swd");
    let output = orchestrator()
        .arg("test")
        .args(["hw4_swd_open", "hw4_swd_s1", "hw4_swd_s2"].map(config))
        .arg("--out")
        .arg(&out)
        .arg("--in-process")
        .bounded_output()
        .expect("orchestrator runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    // Open loop fails both yaw-rate criteria from 4 A on, as its config expects.
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(
            "33 cases: 33 passed (12 verdicts failed as expected), 0 failed, 0 errors, 0 skipped"
        ),
        "{stdout}"
    );
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    // A: the steering-wheel angle at 0.3 g in the slowly increasing steer.
    let sis: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("hw4_swd_open/measures/hw4_sis/summary.json")).unwrap(),
    )
    .unwrap();
    let a = sis["verdicts"][0]["value"].as_f64().unwrap();
    assert!(
        (a.to_degrees() - 27.41).abs() < 0.005,
        "A = {} deg",
        a.to_degrees()
    );
    let deg = std::f64::consts::PI / 180.0;
    for case in results["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let (suite, variant) = name.split_once('/').unwrap();
        let multiple: f64 = variant.trim_end_matches('A').parse().unwrap();
        // The amplitude is multiple · A, below the 270 deg cap.
        let amplitude = case["overrides"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|o| o.as_str()?.strip_prefix("components.driver.amplitude="))
            .map(|v| v.parse::<f64>().unwrap())
            .next()
            .unwrap();
        assert!((amplitude - multiple * a).abs() < 1e-12 && amplitude < 270.0 * deg);
        let verdicts = case["verdicts"].as_array().unwrap();
        let status = |v: &str| {
            verdicts
                .iter()
                .find(|x| x["name"] == v)
                .map(|x| x["status"].as_str().unwrap().to_string())
        };
        // The lateral displacement counts from 5 A on, and every car makes it.
        if multiple >= 5.0 {
            assert_eq!(
                status("lateral_displacement").as_deref(),
                Some("pass"),
                "{name}"
            );
        } else {
            assert_eq!(status("lateral_displacement"), None, "{name}");
        }
        // Open loop keeps yawing from 4 A on; with either controller every run passes.
        let yaw = if suite == "hw4_swd_open" && multiple >= 4.0 {
            "fail"
        } else {
            "pass"
        };
        for v in ["yaw_rate_1s", "yaw_rate_1_75s"] {
            assert_eq!(status(v).as_deref(), Some(yaw), "{name} {v}");
            let verdict = verdicts.iter().find(|x| x["name"] == v).unwrap();
            assert_eq!(verdict["expect"], yaw, "{name} {v}");
            assert_eq!(verdict["as_expected"], true, "{name} {v}");
        }
    }
}
