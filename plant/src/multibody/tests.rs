use super::*;
use crate::commonroad::tire;

fn bmw() -> VehicleParameters {
    VehicleParameters::bmw_320i()
}

fn plant(steering: Steering, speed: f64) -> MultiBody {
    let vehicle = bmw();
    MultiBody {
        state: initial_state(&vehicle, 0.0, 0.0, 0.0, speed, 0.0, 0.0, 0.0),
        vehicle,
        steering,
        substeps: 1,
    }
}

fn inputs() -> Inputs {
    Inputs {
        delta_f: 0.0,
        delta_f_dot: 0.0,
        a_cmd: 0.0,
        t_b_lf: 0.0,
        t_b_rf: 0.0,
        t_b_lr: 0.0,
        t_b_rr: 0.0,
    }
}

/// Runs `seconds` at 1 ms and returns the last outputs.
fn run(p: &mut MultiBody, u: Inputs, seconds: f64) -> Outputs {
    let h = 1e-3;
    let mut out = p.initialize(0.0, u).unwrap().unwrap();
    for k in 0..(seconds / h).round() as usize {
        out = p.step(k as f64 * h, h, u).unwrap();
    }
    out
}

#[test]
fn straight_coasting_stays_straight_and_settles() {
    let mut p = plant(Steering::Angle, 20.0);
    let out = run(&mut p, inputs(), 2.0);
    let c = p.calculated();
    let seen = format!(
        "Y = {}, gamma = {}, roll = {}, z = {}, F_z_LF = {} (static {})",
        out.y, out.gamma, out.roll, out.z, out.f_z_lf, c.f_z0_front
    );
    // No input: hardly any lateral motion. Not none: CommonRoad's combined-slip tire has
    // a lateral force from longitudinal slip (r_vy1) of the same sign on both sides, and
    // the rolling wheels have a small slip (p_hx1), so the car drifts slowly.
    assert!(out.y.abs() < 0.01, "{seen}");
    assert!(out.gamma.abs() < 5e-3, "{seen}");
    assert!(out.roll.abs() < 1e-3, "{seen}");
    // init_mb's start is near, not at, equilibrium: the body settles by centimetres.
    assert!(out.z.abs() < 0.03, "{seen}");
    assert!(
        (out.f_z_lf - c.f_z0_front).abs() < 0.1 * c.f_z0_front,
        "{seen}"
    );
    // Coasting without rolling resistance loses little speed in 2 s.
    assert!(out.v_x < 20.0 && out.v_x > 19.5, "v_x = {}", out.v_x);
    assert!((out.x - 40.0).abs() < 0.5, "X = {}", out.x);
}

#[test]
fn a_brake_torque_adds_to_its_wheel_only() {
    let v = bmw();
    let x = initial_state(&v, 0.0, 0.0, 0.05, 20.0, 0.0, 0.1, 0.02);
    let free = Input {
        steering_rate: 0.1,
        acceleration: -2.0,
        brake_torque: [0.0; 4],
    };
    let (f0, _) = derivative(&v, &x, &free);
    for w in 0..4 {
        let mut braked = free;
        braked.brake_torque[w] = 340.0;
        let (f, _) = derivative(&v, &x, &braked);
        for i in 0..N {
            let expected = if i == OMEGA + w {
                f0[i] - 340.0 / v.i_y_w
            } else {
                f0[i]
            };
            assert!(
                (f[i] - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                "wheel {w}, state {i}: {} vs {expected}",
                f[i]
            );
        }
    }
}

#[test]
fn braking_one_side_yaws_the_car_towards_it() {
    // CommonRoad's axes are SAE's (z down, y to the right): braking the right wheels
    // gives a positive yaw rate, the left ones a negative one, mirror images.
    let right = Inputs {
        t_b_rf: 400.0,
        t_b_rr: 200.0,
        ..inputs()
    };
    let left = Inputs {
        t_b_lf: 400.0,
        t_b_lr: 200.0,
        ..inputs()
    };
    let r = run(&mut plant(Steering::Angle, 20.0), right, 1.0);
    let l = run(&mut plant(Steering::Angle, 20.0), left, 1.0);
    assert!(r.gamma > 0.005, "yaw rate {}", r.gamma);
    assert!(r.y > 0.0 && l.y < 0.0);
    // Mirror images but for the tire's asymmetry (see the coasting test).
    assert!(
        (r.gamma + l.gamma).abs() < 0.03 * r.gamma.abs(),
        "{} {}",
        r.gamma,
        l.gamma
    );
    assert!(r.omega_rf < r.omega_lf && r.kappa_rf > 0.0);
    // And the car slows.
    assert!(r.v_x < 19.9);
}

#[test]
fn angle_steering_holds_the_input_within_the_limits() {
    let mut p = plant(Steering::Angle, 15.0);
    let out = run(
        &mut p,
        Inputs {
            delta_f: 0.05,
            ..inputs()
        },
        0.5,
    );
    assert_eq!(out.delta, 0.05);
    assert!(out.gamma > 0.0 && out.beta.abs() < 0.1);
    let out = run(
        &mut p,
        Inputs {
            delta_f: 1.5,
            ..inputs()
        },
        0.001,
    );
    assert_eq!(out.delta, bmw().steering.max);
}

#[test]
fn rate_steering_obeys_commonroads_rate_limit() {
    let mut p = plant(Steering::Rate, 15.0);
    let out = run(
        &mut p,
        Inputs {
            delta_f_dot: 2.0,
            ..inputs()
        },
        0.1,
    );
    // 0.4 rad/s for 0.1 s.
    assert!((out.delta - 0.04).abs() < 1e-12, "delta = {}", out.delta);
}

#[test]
fn bad_inputs_are_refused() {
    let mut p = plant(Steering::Angle, 15.0);
    p.initialize(0.0, inputs()).unwrap();
    let e = p
        .step(
            0.0,
            1e-3,
            Inputs {
                t_b_lr: -1.0,
                ..inputs()
            },
        )
        .err()
        .unwrap();
    assert!(
        e.message
            .contains("T_b_LR must be a finite brake torque >= 0"),
        "{e:?}"
    );
    let e = p
        .step(
            0.0,
            1e-3,
            Inputs {
                a_cmd: f64::NAN,
                ..inputs()
            },
        )
        .err()
        .unwrap();
    assert!(e.message.contains("a_cmd must be finite"), "{e:?}");
}

#[test]
fn tires_have_the_magic_formulas_slopes() {
    let t = bmw().tire;
    let f_z = 3000.0;
    // Small slip: F ≈ K·slip with K = p_k·F_z (B·C·D = K), less the small shifts.
    let k = 1e-4;
    let f_x = tire::longitudinal(-k, 0.0, f_z, &t) - tire::longitudinal(k, 0.0, f_z, &t);
    assert!(
        (f_x / (2.0 * k) - t.p_kx1 * f_z).abs() < 1e-3 * t.p_kx1 * f_z,
        "{f_x}"
    );
    let (plus, mu) = tire::lateral(k, 0.0, f_z, &t);
    let (minus, _) = tire::lateral(-k, 0.0, f_z, &t);
    assert!(((plus - minus) / (2.0 * k) - t.p_ky1 * f_z).abs() < 1e-3 * (t.p_ky1 * f_z).abs());
    assert_eq!(mu, t.p_dy1);
    // Pure slip: the combined-slip reductions are 1 at zero of the other slip.
    let f0 = tire::longitudinal(-0.05, 0.0, f_z, &t);
    let combined = tire::longitudinal_combined(-0.05, 0.0, f0, &t);
    assert!((combined - f0).abs() < 1e-3 * f0.abs());
}
