//! `orchestrator analyze` through the real binary: the lecture's practice session and
//! HW1's design inverses and item-4 numbers against closed forms written out here, and
//! per-axle against per-tire inputs.

mod common;

use std::path::Path;

use common::Bounded;
use common::{config, orchestrator, relative_error, scratch, write};
use serde_json::Value;

const G: f64 = 9.80665;
const DEG: f64 = std::f64::consts::PI / 180.0;

/// Runs `orchestrator analyze CONFIG --json EXTRA…` and returns the report.
fn analyze(config: &Path, extra: &[&str]) -> Value {
    let out = orchestrator()
        .arg("analyze")
        .arg(config)
        .arg("--json")
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        out.status.success(),
        "analyze failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the report is JSON")
}

/// `report[section][key][unit]`.
fn get(report: &Value, section: &str, key: &str, unit: &str) -> f64 {
    report[section][key][unit]
        .as_f64()
        .unwrap_or_else(|| panic!("no {section}.{key} in {unit}: {}", report[section]))
}

fn close(actual: f64, expected: f64, what: &str) {
    let e = if expected == 0.0 {
        actual.abs()
    } else {
        relative_error(actual, expected)
    };
    assert!(e < 1e-9, "{what}: {actual} vs {expected}");
}

// The lecture's practice session: m = 1600 kg, 880 kg front / 720 kg rear axle load,
// wheelbase 2.54 m, steering ratio 15, 3000 N/deg per axle front and rear.
const M: f64 = 1600.0;
const M_FA: f64 = 880.0;
const M_RA: f64 = 720.0;
const L: f64 = 2.54;
const I_S: f64 = 15.0;
const C_AXLE_DEG: f64 = 3000.0;

#[test]
fn lecture_practice_session_answers() {
    let r = analyze(&config("lecture"), &["--radius", "100", "--ay", "4"]);

    // 1. CoG: moments about the front axle, m·g·l_FA = m_RA·g·L.
    let l_f = L * M_RA / M;
    close(get(&r, "vehicle", "l_f", "m"), l_f, "l_f");
    close(
        get(&r, "axle_loads", "l_f", "m"),
        l_f,
        "l_FA from the loads",
    );
    close(
        get(&r, "axle_loads", "front", "kg"),
        M_FA,
        "front axle load",
    );
    close(get(&r, "axle_loads", "rear", "kg"), M_RA, "rear axle load");
    close(
        get(&r, "vehicle", "i_s", "1"),
        I_S,
        "steering ratio from driver.i_s",
    );
    // Per axle as given, per tire half of it.
    close(
        get(&r, "vehicle", "C_f_axle", "N/deg"),
        C_AXLE_DEG,
        "front axle stiffness",
    );
    close(
        get(&r, "vehicle", "C_r", "N/deg"),
        C_AXLE_DEG / 2.0,
        "rear tire stiffness",
    );

    // 2. Ackermann angle for R = 100 m: δ_A = L/R.
    close(
        get(&r, "cornering", "ackermann_road_wheel", "rad"),
        L / 100.0,
        "Ackermann",
    );
    close(
        get(&r, "cornering", "ackermann_road_wheel", "deg"),
        L / 100.0 / DEG,
        "Ackermann [deg]",
    );
    close(
        get(&r, "cornering", "ackermann_steering_wheel", "deg"),
        I_S * L / 100.0 / DEG,
        "Ackermann at the steering wheel",
    );

    // 3. EG from the axle loads over the axle stiffnesses: with F_y,axle = C·α and
    //    F_y,FA = m_FA·a_y, α_FA − α_RA = (m_FA/C_FA − m_RA/C_RA)·a_y; in deg/(m/s²)
    //    when C is in N/deg.
    let eg_deg = M_FA / C_AXLE_DEG - M_RA / C_AXLE_DEG;
    close(get(&r, "understeer", "K_us", "deg/(m/s^2)"), eg_deg, "EG");
    close(
        get(&r, "understeer", "K_us", "rad/(m/s^2)"),
        eg_deg * DEG,
        "EG [rad]",
    );
    close(
        get(&r, "understeer", "K_us", "deg/g"),
        eg_deg * G,
        "K_us [deg/g]",
    );
    close(
        get(&r, "understeer", "EG_steering_wheel", "deg/(m/s^2)"),
        I_S * eg_deg,
        "EG at the steering wheel",
    );
    assert_eq!(r["understeer"]["behaviour"]["text"], "understeer (EG > 0)");
    close(
        get(&r, "understeer", "characteristic_speed", "m/s"),
        (L / (eg_deg * DEG)).sqrt(),
        "characteristic speed",
    );

    // 5. Steering angle at a_y = 4 m/s² on the 100 m circle: δ = L/R + EG·a_y.
    let delta_deg = L / 100.0 / DEG + eg_deg * 4.0;
    close(
        get(&r, "cornering", "steering_road_wheel", "deg"),
        delta_deg,
        "road-wheel angle",
    );
    close(
        get(&r, "cornering", "steering_steering_wheel", "deg"),
        I_S * delta_deg,
        "steering-wheel angle",
    );
    close(
        get(&r, "cornering", "speed", "m/s"),
        (4.0f64 * 100.0).sqrt(),
        "speed on the circle",
    );

    // 6. What halves EG, one measure at a time (EG/2 = 80/3000 deg/(m/s²)).
    let half = eg_deg / 2.0;
    let measures = r["halve_eg"].as_array().expect("halve_eg table");
    let needed = |quantity: &str, measure_part: &str, unit: &str| -> f64 {
        measures
            .iter()
            .find(|row| {
                row["quantity"] == quantity
                    && row["measure"]
                        .as_str()
                        .is_some_and(|m| m.contains(measure_part))
            })
            .and_then(|row| row["needed"][unit].as_f64())
            .unwrap_or_else(|| panic!("no '{measure_part}' row for {quantity} in {unit}"))
    };
    // CoG rearward: with equal axle stiffness EG = (m_FA − m_RA)/C, so m_FA − m_RA halves:
    // m_FA = (m + (m_FA − m_RA)/2)/2, and l_f = L·m_RA/m.
    let m_fa = (M + (M_FA - M_RA) / 2.0) / 2.0;
    close(
        needed("front axle load", "CoG", "kg"),
        m_fa,
        "front axle load for EG/2",
    );
    close(
        needed("l_f", "CoG", "m"),
        L * (M - m_fa) / M,
        "l_f for EG/2",
    );
    // Stiffer front axle: m_FA/C_FA' = EG/2 + m_RA/C_RA.
    close(
        needed("C_f per axle", "front axle", "N/deg"),
        M_FA / (half + M_RA / C_AXLE_DEG),
        "C_FA for EG/2",
    );
    // Softer rear axle: m_RA/C_RA' = m_FA/C_FA − EG/2.
    close(
        needed("C_r per axle", "rear axle", "N/deg"),
        M_RA / (M_FA / C_AXLE_DEG - half),
        "C_RA for EG/2",
    );
    // Split with C_FA + C_RA = S kept: m_FA/x − m_RA/(S − x) = EG/2, i.e.
    // (EG/2)·x² − (m_FA + m_RA + (EG/2)·S)·x + m_FA·S = 0, the smaller root.
    let s = 2.0 * C_AXLE_DEG;
    let (a, b, c) = (half, -(M_FA + M_RA + half * s), M_FA * s);
    let x = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    close(
        needed("C_f per axle", "shift", "N/deg"),
        x,
        "C_FA of the split",
    );
    close(
        needed("C_r per axle", "shift", "N/deg"),
        s - x,
        "C_RA of the split",
    );
    // Every measure's vehicle has half the gradient.
    for row in measures {
        close(
            row["EG_after"]["deg/(m/s^2)"].as_f64().unwrap_or(f64::NAN),
            half,
            &format!("EG after '{}'", row["measure"]),
        );
    }
}

#[test]
fn the_table_says_the_same_as_the_json() {
    let out = orchestrator()
        .args(["analyze", "configs/lecture.toml"])
        .bounded_output()
        .expect("orchestrator runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for expected in [
        "l_FA = L*m_RA/m",
        "1.143 m",
        "0.053333 deg/(m/s^2)",
        "0.8 deg/(m/s^2)",
        "1.4553 deg",
        "25.03 deg",
        "characteristic speed",
        "3300 N/deg",
        "2700 N/deg",
        "840 kg",
    ] {
        assert!(text.contains(expected), "no '{expected}' in:\n{text}");
    }
    // --out writes the JSON that --json prints.
    let dir = scratch("analysis-out");
    let file = dir.join("lecture.json");
    let out = orchestrator()
        .args(["analyze", "configs/lecture.toml", "--out"])
        .arg(&file)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(out.status.success());
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("json written")).expect("json");
    assert!(
        written == analyze(Path::new("configs/lecture.toml"), &[]),
        "--out and --json differ"
    );
}

// HW1 (`hw1` set), per tire.
const HW1_M: f64 = 1723.8;
const HW1_I_Z: f64 = 4175.0;
const HW1_L: f64 = 2.7;
const HW1_L_F: f64 = 1.24;
const HW1_C_F: f64 = 67248.0;
const HW1_C_R: f64 = 53248.0;

fn hw1_k_us(l_f: f64, c_f: f64, c_r: f64) -> f64 {
    HW1_M / HW1_L * ((HW1_L - l_f) / (2.0 * c_f) - l_f / (2.0 * c_r))
}

#[test]
fn hw1_design_inverses_match_the_closed_forms() {
    let r = analyze(
        &config("hw1_step_50kph"),
        &["--targets-deg-per-g", "0,2,-1", "--stiffness-sum", "1.2e5"],
    );
    let designs = r["designs"].as_array().expect("designs table");
    assert_eq!(designs.len(), 3);
    let sum = 1.2e5;
    for (row, target_deg_per_g) in designs.iter().zip([0.0, 2.0, -1.0]) {
        let k = target_deg_per_g * DEG / G;
        close(
            row["target"]["rad/(m/s^2)"].as_f64().unwrap_or(f64::NAN),
            k,
            "target",
        );
        // l_f: 2L·K/m = (L − l_f)/C_f − l_f/C_r  ⇒  l_f = (L/C_f − 2LK/m)/(1/C_f + 1/C_r).
        let l_f = (HW1_L / HW1_C_F - 2.0 * HW1_L * k / HW1_M) / (1.0 / HW1_C_F + 1.0 / HW1_C_R);
        let got = row["l_f"]["m"].as_f64().unwrap_or(f64::NAN);
        close(got, l_f, "designed l_f");
        assert!((hw1_k_us(got, HW1_C_F, HW1_C_R) - k).abs() < 1e-12);
        // Split: with q = 2LK/m, q·C_f² − (q·S + L)·C_f + l_r·S = 0; the root through
        // C_f = l_r·S/L at neutral steer.
        let q = 2.0 * HW1_L * k / HW1_M;
        let l_r = HW1_L - HW1_L_F;
        let c_f = if q == 0.0 {
            l_r * sum / HW1_L
        } else {
            let b = q * sum + HW1_L;
            (b - (b * b - 4.0 * q * l_r * sum).sqrt()) / (2.0 * q)
        };
        let got_f = row["C_f"]["N/rad"].as_f64().unwrap_or(f64::NAN);
        let got_r = row["C_r"]["N/rad"].as_f64().unwrap_or(f64::NAN);
        close(got_f, c_f, "designed C_f");
        close(got_f + got_r, sum, "C_f + C_r");
        assert!((hw1_k_us(HW1_L_F, got_f, got_r) - k).abs() < 1e-12);
    }
    // The designed configs are analysed as simulated: the l_f the plant computes.
    let us2 = analyze(&config("hw1_lf_us2"), &[]);
    close(
        get(&us2, "understeer", "K_us", "deg/g"),
        2.0,
        "hw1_lf_us2 K_us",
    );
    close(
        get(&us2, "vehicle", "l_f", "m"),
        designs[1]["l_f"]["m"].as_f64().unwrap_or(f64::NAN),
        "hw1_lf_us2 l_f",
    );
    let split = analyze(&config("hw1_split_os1"), &[]);
    close(
        get(&split, "understeer", "K_us", "deg/g"),
        -1.0,
        "hw1_split_os1 K_us",
    );
    close(
        get(&split, "design", "stiffness_sum", "N/rad"),
        sum,
        "the config's stiffness_sum",
    );
}

#[test]
fn hw1_item_four_numbers_match_the_closed_forms() {
    let r = analyze(&config("hw1_step_50kph"), &["--speeds-kph", "30,50,70"]);
    let k = hw1_k_us(HW1_L_F, HW1_C_F, HW1_C_R);
    let (m, i_z, l, l_f, c_f, c_r) = (HW1_M, HW1_I_Z, HW1_L, HW1_L_F, HW1_C_F, HW1_C_R);
    let l_r = l - l_f;
    let gains = r["gains"].as_array().expect("gains");
    let modes = r["modes"].as_array().expect("modes");
    assert_eq!((gains.len(), modes.len()), (3, 3));
    for ((g, md), kph) in gains.iter().zip(modes).zip([30.0, 50.0, 70.0]) {
        let v = kph / 3.6;
        close(g["v"]["km/h"].as_f64().unwrap_or(f64::NAN), kph, "speed");
        // γ/δ = v/(L + K v²); β/δ = (l_r − m l_f v²/(2 C_r L))/(L + K v²).
        let d = l + k * v * v;
        close(
            g["yaw_rate_gain"]["1/s"].as_f64().unwrap_or(f64::NAN),
            v / d,
            "yaw-rate gain",
        );
        close(
            g["yaw_rate_gain_steering_wheel"]["1/s"]
                .as_f64()
                .unwrap_or(f64::NAN),
            v / d / 15.0,
            "yaw-rate gain at the steering wheel",
        );
        let beta = (l_r - m * l_f * v * v / (2.0 * c_r * l)) / d;
        close(
            g["slip_gain"]["1"].as_f64().unwrap_or(f64::NAN),
            beta,
            "slip gain",
        );
        // det A = 4 C_f C_r L²/(m I_z v²) + 2(l_r C_r − l_f C_f)/I_z = ω_n²,
        // −tr A = 2(C_f + C_r)/(m v) + 2(l_f² C_f + l_r² C_r)/(I_z v) = 2ζω_n.
        let det = 4.0 * c_f * c_r * l * l / (m * i_z * v * v) + 2.0 * (l_r * c_r - l_f * c_f) / i_z;
        let trace =
            -2.0 * (c_f + c_r) / (m * v) - 2.0 * (l_f * l_f * c_f + l_r * l_r * c_r) / (i_z * v);
        let w = det.sqrt();
        close(
            md["natural_frequency"]["rad/s"]
                .as_f64()
                .unwrap_or(f64::NAN),
            w,
            "omega_n",
        );
        close(
            md["damping_ratio"]["1"].as_f64().unwrap_or(f64::NAN),
            -trace / (2.0 * w),
            "zeta",
        );
        assert_eq!(md["stable"], "yes");
    }
    // β/δ = 0 where m l_f v² = 2 C_r L l_r.
    close(
        get(&r, "understeer", "beta_sign_change_speed", "m/s"),
        (2.0 * c_r * l * l_r / (m * l_f)).sqrt(),
        "beta sign change",
    );
    // The hw1 car oversteers a little: critical speed sqrt(L/|K|).
    assert_eq!(r["understeer"]["behaviour"]["text"], "oversteer (EG < 0)");
    close(
        get(&r, "understeer", "critical_speed", "m/s"),
        (l / -k).sqrt(),
        "critical speed",
    );
}

/// Numbers of two reports, compared leaf by leaf (strings that name the config aside).
fn assert_same_numbers(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: Vec<_> = x.keys().collect();
            assert_eq!(keys, y.keys().collect::<Vec<_>>(), "keys of {path}");
            for k in keys {
                if ["config", "scenario", "label", "notes"].contains(&k.as_str()) {
                    continue;
                }
                assert_same_numbers(&x[k], &y[k], &format!("{path}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "length of {path}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                assert_same_numbers(p, q, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(p), Value::Number(q)) => {
            let (p, q) = (
                p.as_f64().unwrap_or(f64::NAN),
                q.as_f64().unwrap_or(f64::NAN),
            );
            assert!(
                (p - q).abs() <= 1e-12 * p.abs().max(q.abs()) + 1e-300,
                "{path}: {p} vs {q}"
            );
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn per_axle_and_per_tire_inputs_give_the_same_numbers() {
    let dir = scratch("analysis-axle-tire");
    let common = "[run]\nstop_time = 1.0\n\n[components.plant]\nkind = \"linear_bicycle\"\nm = 1600\nI_z = 2800\nL = 2.54\nv_x_kph = 72\n";
    let start = "\n[components.plant.start]\ndelta_f = 0.0\n";
    let axle = write(
        &dir,
        "per_axle.toml",
        &format!(
            "{common}m_front = 880\nC_f_axle = {{ value = 3000, unit = \"N/deg\" }}\nC_r_axle = {{ value = 3000, unit = \"N/deg\" }}\n{start}"
        ),
    );
    let tire = write(
        &dir,
        "per_tire.toml",
        &format!(
            "{common}l_f = 1.143\nC_f = {{ value = 1500, unit = \"N/deg\" }}\nC_r = {{ value = 1500, unit = \"N/deg\" }}\n{start}"
        ),
    );
    let per_rad = 1500.0 / DEG;
    let si = write(
        &dir,
        "per_tire_si.toml",
        &format!("{common}m_front = 880\nC_f = {per_rad}\nC_r = {per_rad}\n{start}"),
    );
    let flags = ["--steering-ratio", "15"];
    let a = analyze(&axle, &flags);
    let b = analyze(&tire, &flags);
    let c = analyze(&si, &flags);
    assert_same_numbers(&a, &b, "report");
    assert_same_numbers(&a, &c, "report");
    // And the same as the shipped lecture config (whose i_s comes from its driver).
    assert_same_numbers(
        &a,
        &analyze(&config("lecture"), &["--speeds-kph", "30,50,70,72,100,130"]),
        "report",
    );
    close(
        get(&a, "understeer", "K_us", "deg/(m/s^2)"),
        (880.0 - 720.0) / 3000.0,
        "EG",
    );
}

fn analyze_fails(args: &[&str]) -> String {
    let out = orchestrator()
        .arg("analyze")
        .args(args)
        .bounded_output()
        .expect("orchestrator runs");
    assert_eq!(
        out.status.code(),
        Some(2),
        "{args:?} should fail with exit code 2"
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn bad_requests_are_clear_errors() {
    let e = analyze_fails(&["configs/lecture.toml", "--component", "nope"]);
    assert!(
        e.contains("no component 'nope'") && e.contains("plant") && e.contains("driver"),
        "{e}"
    );
    let e = analyze_fails(&["configs/lecture.toml", "--component", "driver"]);
    assert!(
        e.contains("'driver'") && e.contains("no single-track vehicle parameters"),
        "{e}"
    );
    let e = analyze_fails(&["configs/lecture.toml", "--radius", "0"]);
    assert!(e.contains("--radius"), "{e}");
    let e = analyze_fails(&["configs/lecture.toml", "--speeds-kph", "50,-3"]);
    assert!(e.contains("--speeds-kph"), "{e}");
    let e = analyze_fails(&["configs/does_not_exist.toml"]);
    assert!(e.contains("does_not_exist.toml"), "{e}");
    // A target no CoG position can reach is reported, not a crash.
    let r = analyze(&config("lecture"), &["--targets-deg-per-g", "100"]);
    assert_eq!(r["designs"][0]["l_f"], "not reachable");
    assert!(
        r["notes"].to_string().contains("no CoG position"),
        "{}",
        r["notes"]
    );
}

/// The neutral designs leave a round-off gradient (±1e-18): they read neutral, with no
/// characteristic or critical speed, and nothing to halve.
#[test]
fn neutral_designs_read_neutral() {
    for name in ["hw1_lf_neutral", "hw1_split_neutral"] {
        let r = analyze(&config(name), &[]);
        let k = get(&r, "understeer", "K_us", "rad/(m/s^2)");
        assert!(k.abs() < 1e-15, "{name}: {k}");
        assert_eq!(
            r["understeer"]["behaviour"]["text"], "neutral (EG = 0)",
            "{name}"
        );
        assert_eq!(
            r["understeer"]["characteristic_speed"]["text"], "none (neutral steer)",
            "{name}"
        );
        assert!(r["understeer"].get("critical_speed").is_none(), "{name}");
        let notes = r["notes"].to_string();
        assert!(notes.contains("steers neutrally"), "{name}: {notes}");
    }
}

/// Eigenvalues are numbers in the JSON, `{"re": …, "im": …}`, as in the table's text.
#[test]
fn eigenvalues_are_numbers() {
    let r = analyze(&config("lecture"), &[]);
    let modes = r["modes"].as_array().expect("modes");
    assert!(!modes.is_empty());
    for m in modes {
        let values = m["eigenvalues"]
            .as_array()
            .expect("an array of eigenvalues");
        assert_eq!(values.len(), 2, "{m}");
        let (re0, im0) = (
            values[0]["re"].as_f64().unwrap(),
            values[0]["im"].as_f64().unwrap(),
        );
        let (re1, im1) = (
            values[1]["re"].as_f64().unwrap(),
            values[1]["im"].as_f64().unwrap(),
        );
        // A complex pair is conjugate; two real ones have no imaginary part.
        if im0 != 0.0 {
            assert_eq!((re0, im0), (re1, -im1), "{m}");
        } else {
            assert_eq!(im1, 0.0, "{m}");
        }
        // Their sum is the trace: -2ζω_n.
        if let (Some(z), Some(w)) = (
            m["damping_ratio"]["1"].as_f64(),
            m["natural_frequency"]["rad/s"].as_f64(),
        ) {
            close(re0 + re1, -2.0 * z * w, "trace");
        }
    }
}
