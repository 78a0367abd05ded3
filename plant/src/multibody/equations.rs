//! The right-hand side of CommonRoad's multi-body model, `vehicle_dynamics_mb` of
//! `commonroad-vehicle-models` 3.0.2 (Althoff and Würsching, "CommonRoad: Vehicle
//! Models", 2020, section 5), term by term, with per-wheel brake torques added to the
//! wheel equations. Its quirks are kept so that the bench and the package agree to
//! rounding (docs/MODELS.md lists them).

use nalgebra::SVector;

use crate::commonroad::parameters::VehicleParameters as Vehicle;
use crate::commonroad::tire;

/// CommonRoad's gravity (not the bench's standard 9.80665: the package's equations and
/// its static initial state use 9.81).
pub const G: f64 = 9.81;

/// Number of states.
pub const N: usize = 29;
pub type State = SVector<f64, N>;

// State indices (CommonRoad's x1 … x29, zero-based).
pub const SX: usize = 0;
pub const SY: usize = 1;
pub const DELTA: usize = 2;
pub const VX: usize = 3;
pub const PSI: usize = 4;
pub const YAW_RATE: usize = 5;
pub const ROLL: usize = 6;
pub const ROLL_RATE: usize = 7;
pub const PITCH: usize = 8;
pub const PITCH_RATE: usize = 9;
pub const VY: usize = 10;
pub const Z: usize = 11;
pub const VZ: usize = 12;
pub const ROLL_F: usize = 13;
pub const Z_F: usize = 16;
pub const ROLL_R: usize = 18;
pub const Z_R: usize = 21;
/// First wheel speed; the order is left front, right front, left rear, right rear.
pub const OMEGA: usize = 23;

/// Below this `|v_x|` [m/s] CommonRoad switches to its kinematic model.
pub const KINEMATIC_BELOW: f64 = 0.1;

/// Inputs held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input {
    /// Steering rate `u1` before CommonRoad's steering constraints [rad/s].
    pub steering_rate: f64,
    /// Longitudinal acceleration `u2` before the acceleration constraints [m/s²].
    pub acceleration: f64,
    /// Extra brake torque per wheel (LF, RF, LR, RR), ≥ 0, against the wheel's rotation
    /// on top of the model's own split of `u2` [N·m].
    pub brake_torque: [f64; 4],
}

/// What the tires do at one state: per wheel in the order LF, RF, LR, RR.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tires {
    pub f_z: [f64; 4],
    /// Longitudinal slip `1 − R_w ω/u_w` [1].
    pub slip: [f64; 4],
    /// Slip angle in CommonRoad's sign (positive for a tire pushed left by the road) [rad].
    pub alpha: [f64; 4],
    pub f_x: [f64; 4],
    pub f_y: [f64; 4],
}

/// CommonRoad's `steering_constraints`: the rate is zero at an angle limit and limited.
pub fn steering_constraints(v: &Vehicle, angle: f64, rate: f64) -> f64 {
    let s = &v.steering;
    if (angle <= s.min && rate <= 0.0) || (angle >= s.max && rate >= 0.0) {
        0.0
    } else if rate <= s.v_min {
        s.v_min
    } else if rate >= s.v_max {
        s.v_max
    } else {
        rate
    }
}

/// CommonRoad's `acceleration_constraints`: engine power above `v_switch`, speed limits.
pub fn acceleration_constraints(v: &Vehicle, velocity: f64, acceleration: f64) -> f64 {
    let l = &v.longitudinal;
    let pos_limit = if velocity > l.v_switch {
        l.a_max * l.v_switch / velocity
    } else {
        l.a_max
    };
    if (velocity <= l.v_min && acceleration <= 0.0) || (velocity >= l.v_max && acceleration >= 0.0)
    {
        0.0
    } else if acceleration <= -l.a_max {
        -l.a_max
    } else if acceleration >= pos_limit {
        pos_limit
    } else {
        acceleration
    }
}

/// The state CommonRoad's `init_mb` builds from position, steering angle, speed, yaw
/// angle, yaw rate and body slip angle: the sprung and unsprung masses at their static
/// heights, the wheels rolling.
#[allow(clippy::too_many_arguments)]
pub fn initial_state(
    v: &Vehicle,
    sx: f64,
    sy: f64,
    delta: f64,
    speed: f64,
    psi: f64,
    yaw_rate: f64,
    beta: f64,
) -> State {
    let f_z_f = v.m_s * G * v.b / (v.a + v.b) + v.m_uf * G;
    let f_z_r = v.m_s * G * v.a / (v.a + v.b) + v.m_ur * G;
    let mut x = State::zeros();
    x[SX] = sx;
    x[SY] = sy;
    x[DELTA] = delta;
    x[VX] = beta.cos() * speed;
    x[PSI] = psi;
    x[YAW_RATE] = yaw_rate;
    x[VY] = beta.sin() * speed;
    x[15] = beta.sin() * speed + v.a * yaw_rate;
    x[Z_F] = f_z_f / (2.0 * v.k_zt);
    x[20] = beta.sin() * speed - v.b * yaw_rate;
    x[Z_R] = f_z_r / (2.0 * v.k_zt);
    for w in 0..4 {
        x[OMEGA + w] = x[VX] / v.r_w;
    }
    x
}

/// Body slip angle `atan(v_y/v_x)`, zero in the kinematic range as CommonRoad has it.
pub fn body_slip(x: &State) -> f64 {
    if x[VX].abs() < KINEMATIC_BELOW {
        0.0
    } else {
        (x[VY] / x[VX]).atan()
    }
}

/// Tire loads, slips and forces at `x`.
pub fn tires(p: &Vehicle, x: &State) -> Tires {
    let (sd, cd) = x[DELTA].sin_cos();
    let kinematic = x[VX].abs() < KINEMATIC_BELOW;
    let load = |z: f64, roll: f64, track: f64, side: f64| {
        (z + p.r_w * (roll.cos() - 1.0) + side * 0.5 * track * roll.sin()) * p.k_zt
    };
    let f_z = [
        load(x[Z_F], x[ROLL_F], p.t_f, -1.0),
        load(x[Z_F], x[ROLL_F], p.t_f, 1.0),
        load(x[Z_R], x[ROLL_R], p.t_r, -1.0),
        load(x[Z_R], x[ROLL_R], p.t_r, 1.0),
    ];
    let r = x[YAW_RATE];
    // Wheel-plane speeds; a negative one is forbidden (CommonRoad sets it to zero).
    let u_w = [
        (x[VX] + 0.5 * p.t_f * r) * cd + (x[VY] + p.a * r) * sd,
        (x[VX] - 0.5 * p.t_f * r) * cd + (x[VY] + p.a * r) * sd,
        x[VX] + 0.5 * p.t_r * r,
        x[VX] - 0.5 * p.t_r * r,
    ]
    .map(|u| u.max(0.0));
    let (slip, alpha) = if kinematic {
        ([0.0; 4], [0.0; 4])
    } else {
        let slip = std::array::from_fn(|w| 1.0 - p.r_w * x[OMEGA + w] / u_w[w]);
        let v_front = x[VY] + p.a * r - x[14] * (p.r_w - x[Z_F]);
        let v_rear = x[VY] - p.b * r - x[19] * (p.r_w - x[Z_R]);
        let alpha = [
            (v_front / (x[VX] + 0.5 * p.t_f * r)).atan() - x[DELTA],
            (v_front / (x[VX] - 0.5 * p.t_f * r)).atan() - x[DELTA],
            (v_rear / (x[VX] + 0.5 * p.t_r * r)).atan(),
            (v_rear / (x[VX] - 0.5 * p.t_r * r)).atan(),
        ];
        (slip, alpha)
    };
    let z_s = suspension_travel(p, x);
    let camber = [
        x[ROLL] + p.d_f * z_s[0] + p.e_f * z_s[0] * z_s[0],
        x[ROLL] - p.d_f * z_s[1] - p.e_f * z_s[1] * z_s[1],
        x[ROLL] + p.d_r * z_s[2] + p.e_r * z_s[2] * z_s[2],
        x[ROLL] - p.d_r * z_s[3] - p.e_r * z_s[3] * z_s[3],
    ];
    let mut t = Tires {
        f_z,
        slip,
        alpha,
        ..Tires::default()
    };
    for w in 0..4 {
        let f0_x = tire::longitudinal(slip[w], camber[w], f_z[w], &p.tire);
        let (f0_y, mu_y) = tire::lateral(alpha[w], camber[w], f_z[w], &p.tire);
        t.f_x[w] = tire::longitudinal_combined(slip[w], alpha[w], f0_x, &p.tire);
        t.f_y[w] =
            tire::lateral_combined(slip[w], alpha[w], camber[w], mu_y, f_z[w], f0_y, &p.tire);
    }
    t
}

/// Suspension travel `z_S` per corner (LF, RF, LR, RR) [m].
fn suspension_travel(p: &Vehicle, x: &State) -> [f64; 4] {
    let c = x[ROLL].cos();
    let front = (p.h_s - p.r_w + x[Z_F] - x[Z]) / c - p.h_s + p.r_w + p.a * x[PITCH];
    let rear = (p.h_s - p.r_w + x[Z_R] - x[Z]) / c - p.h_s + p.r_w - p.b * x[PITCH];
    let df = 0.5 * (x[ROLL] - x[ROLL_F]) * p.t_f;
    let dr = 0.5 * (x[ROLL] - x[ROLL_R]) * p.t_r;
    [front + df, front - df, rear + dr, rear - dr]
}

/// `ẋ = f(x, u)` with the tire forces it comes from.
pub fn derivative(p: &Vehicle, x: &State, input: &Input) -> (State, Tires) {
    let u0 = steering_constraints(p, x[DELTA], input.steering_rate);
    let u1 = acceleration_constraints(p, x[VX], input.acceleration);
    let t = tires(p, x);
    let [f_x_lf, f_x_rf, f_x_lr, f_x_rr] = t.f_x;
    let [f_y_lf, f_y_rf, f_y_lr, f_y_rr] = t.f_y;
    let [f_z_lf, f_z_rf, f_z_lr, f_z_rr] = t.f_z;
    let (sd, cd) = x[DELTA].sin_cos();
    let (s_roll, c_roll) = x[ROLL].sin_cos();

    let z_s = suspension_travel(p, x);
    let dz_f = x[17] - x[VZ] + p.a * x[PITCH_RATE];
    let dz_r = x[22] - x[VZ] - p.b * x[PITCH_RATE];
    let ddf = 0.5 * (x[ROLL_RATE] - x[14]) * p.t_f;
    let ddr = 0.5 * (x[ROLL_RATE] - x[19]) * p.t_r;
    let dz_s = [dz_f + ddf, dz_f - ddf, dz_r + ddr, dz_r - ddr];

    // Compliant joints between sprung and unsprung masses.
    let delta_z_f = p.h_s - p.r_w + x[Z_F] - x[Z];
    let delta_z_r = p.h_s - p.r_w + x[Z_R] - x[Z];
    let delta_phi_f = x[ROLL] - x[ROLL_F];
    let delta_phi_r = x[ROLL] - x[ROLL_R];
    let dot_delta_phi_f = x[ROLL_RATE] - x[14];
    let dot_delta_phi_r = x[ROLL_RATE] - x[19];
    let dot_delta_z_f = x[17] - x[VZ];
    let dot_delta_z_r = x[22] - x[VZ];
    let dot_delta_y_f = x[VY] + p.a * x[YAW_RATE] - x[15];
    let dot_delta_y_r = x[VY] - p.b * x[YAW_RATE] - x[20];
    let delta_f = delta_z_f * s_roll - x[27] * c_roll - (p.h_raf - p.r_w) * delta_phi_f.sin();
    let delta_r = delta_z_r * s_roll - x[28] * c_roll - (p.h_rar - p.r_w) * delta_phi_r.sin();
    let dot_delta_f = (delta_z_f * c_roll + x[27] * s_roll) * x[ROLL_RATE] + dot_delta_z_f * s_roll
        - dot_delta_y_f * c_roll
        - (p.h_raf - p.r_w) * delta_phi_f.cos() * dot_delta_phi_f;
    let dot_delta_r = (delta_z_r * c_roll + x[28] * s_roll) * x[ROLL_RATE] + dot_delta_z_r * s_roll
        - dot_delta_y_r * c_roll
        - (p.h_rar - p.r_w) * delta_phi_r.cos() * dot_delta_phi_r;
    let f_raf = delta_f * p.k_ras + dot_delta_f * p.k_rad;
    let f_rar = delta_r * p.k_ras + dot_delta_r * p.k_rad;

    // Suspension forces (bump stops and squat/lift neglected, as in CommonRoad).
    let static_f = p.m_s * G * p.b / (2.0 * (p.a + p.b));
    let static_r = p.m_s * G * p.a / (2.0 * (p.a + p.b));
    let f_slf = static_f - z_s[0] * p.k_sf - dz_s[0] * p.k_sdf + delta_phi_f * p.k_tsf / p.t_f;
    let f_srf = static_f - z_s[1] * p.k_sf - dz_s[1] * p.k_sdf - delta_phi_f * p.k_tsf / p.t_f;
    let f_slr = static_r - z_s[2] * p.k_sr - dz_s[2] * p.k_sdr + delta_phi_r * p.k_tsr / p.t_r;
    let f_srr = static_r - z_s[3] * p.k_sr - dz_s[3] * p.k_sdr - delta_phi_r * p.k_tsr / p.t_r;

    // Sprung mass.
    let sum_x = f_x_lr + f_x_rr + (f_x_lf + f_x_rf) * cd - (f_y_lf + f_y_rf) * sd;
    let sum_n = (f_y_lf + f_y_rf) * p.a * cd
        + (f_x_lf + f_x_rf) * p.a * sd
        + (f_y_rf - f_y_lf) * 0.5 * p.t_f * sd
        + (f_x_lf - f_x_rf) * 0.5 * p.t_f * cd
        + (f_x_lr - f_x_rr) * 0.5 * p.t_r
        - (f_y_lr + f_y_rr) * p.b;
    let sum_springs = f_slf + f_slr + f_srf + f_srr;
    let sum_y_s = (f_raf + f_rar) * c_roll + sum_springs * s_roll;
    let sum_l = 0.5 * f_slf * p.t_f + 0.5 * f_slr * p.t_r
        - 0.5 * f_srf * p.t_f
        - 0.5 * f_srr * p.t_r
        - f_raf / c_roll * (p.h_s - x[Z] - p.r_w + x[Z_F] - (p.h_raf - p.r_w) * x[ROLL_F].cos())
        - f_rar / c_roll * (p.h_s - x[Z] - p.r_w + x[Z_R] - (p.h_rar - p.r_w) * x[ROLL_R].cos());
    let sum_z_s = sum_springs * c_roll - (f_raf + f_rar) * s_roll;
    let sum_m_s = p.a * (f_slf + f_srf) - p.b * (f_slr + f_srr)
        + ((f_x_lf + f_x_rf) * cd - (f_y_lf + f_y_rf) * sd + f_x_lr + f_x_rr) * (p.h_s - x[Z]);

    // Unsprung masses.
    let (s_rf, c_rf) = x[ROLL_F].sin_cos();
    let (s_rr, c_rr) = x[ROLL_R].sin_cos();
    let sum_l_uf = 0.5 * f_srf * p.t_f - 0.5 * f_slf * p.t_f - f_raf * (p.h_raf - p.r_w)
        + f_z_lf * (p.r_w * s_rf + 0.5 * p.t_f * c_rf - p.k_lt * f_y_lf)
        - f_z_rf * (-p.r_w * s_rf + 0.5 * p.t_f * c_rf + p.k_lt * f_y_rf)
        - ((f_y_lf + f_y_rf) * cd + (f_x_lf + f_x_rf) * sd) * (p.r_w - x[Z_F]);
    let sum_l_ur = 0.5 * f_srr * p.t_r - 0.5 * f_slr * p.t_r - f_rar * (p.h_rar - p.r_w)
        + f_z_lr * (p.r_w * s_rr + 0.5 * p.t_r * c_rr - p.k_lt * f_y_lr)
        - f_z_rr * (-p.r_w * s_rr + 0.5 * p.t_r * c_rr + p.k_lt * f_y_rr)
        - (f_y_lr + f_y_rr) * (p.r_w - x[Z_R]);
    let sum_z_uf = f_z_lf + f_z_rf + f_raf * s_roll - (f_slf + f_srf) * c_roll;
    let sum_z_ur = f_z_lr + f_z_rr + f_rar * s_roll - (f_slr + f_srr) * c_roll;
    let sum_y_uf =
        (f_y_lf + f_y_rf) * cd + (f_x_lf + f_x_rf) * sd - f_raf * c_roll - (f_slf + f_srf) * s_roll;
    let sum_y_ur = (f_y_lr + f_y_rr) - f_rar * c_roll - (f_slr + f_srr) * s_roll;

    let mut f = State::zeros();
    if x[VX].abs() < KINEMATIC_BELOW {
        // CommonRoad's kinematic single track about the centre of mass.
        let lwb = p.a + p.b;
        let beta = (x[DELTA].tan() * p.b / lwb).atan();
        f[SX] = x[VX] * (beta + x[PSI]).cos();
        f[SY] = x[VX] * (beta + x[PSI]).sin();
        f[DELTA] = u0;
        f[VX] = u1;
        f[PSI] = x[VX] * beta.cos() * x[DELTA].tan() / lwb;
        let tan_d = x[DELTA].tan();
        let d_beta = (p.b * u0) / (lwb * cd.powi(2) * (1.0 + (tan_d.powi(2) * p.b / lwb).powi(2)));
        // CommonRoad takes cos/sin of x[6], the roll angle, where the paper has β: kept.
        f[YAW_RATE] = 1.0 / lwb
            * (u1 * c_roll * tan_d - x[VX] * s_roll * d_beta * tan_d
                + x[VX] * c_roll * u0 / cd.powi(2));
    } else {
        let beta = body_slip(x);
        let vel = x[VX].hypot(x[VY]);
        f[SX] = (beta + x[PSI]).cos() * vel;
        f[SY] = (beta + x[PSI]).sin() * vel;
        f[DELTA] = u0;
        f[VX] = sum_x / p.m + x[YAW_RATE] * x[VY];
        f[PSI] = x[YAW_RATE];
        f[YAW_RATE] =
            (sum_n + p.i_xz_s / p.i_phi_s * sum_l) / (p.i_z - p.i_xz_s.powi(2) / p.i_phi_s);
    }
    f[ROLL] = x[ROLL_RATE];
    f[ROLL_RATE] = (p.i_xz_s / p.i_z * sum_n + sum_l) / (p.i_phi_s - p.i_xz_s.powi(2) / p.i_z);
    f[PITCH] = x[PITCH_RATE];
    f[PITCH_RATE] = sum_m_s / p.i_y_s;
    f[VY] = sum_y_s / p.m_s - x[YAW_RATE] * x[VX];
    f[Z] = x[VZ];
    f[VZ] = G - sum_z_s / p.m_s;
    f[ROLL_F] = x[14];
    f[14] = sum_l_uf / p.i_uf;
    f[15] = sum_y_uf / p.m_uf - x[YAW_RATE] * x[VX];
    f[Z_F] = x[17];
    f[17] = G - sum_z_uf / p.m_uf;
    f[ROLL_R] = x[19];
    f[19] = sum_l_ur / p.i_ur;
    f[20] = sum_y_ur / p.m_ur - x[YAW_RATE] * x[VX];
    f[Z_R] = x[22];
    f[22] = G - sum_z_ur / p.m_ur;

    // The acceleration input as brake or drive torque, split between the axles.
    let (t_b, t_e) = if u1 > 0.0 {
        (0.0, p.m * p.r_w * u1)
    } else {
        (p.m * p.r_w * u1, 0.0)
    };
    let front = 0.5 * p.t_sb * t_b + 0.5 * p.t_se * t_e;
    let rear = 0.5 * (1.0 - p.t_sb) * t_b + 0.5 * (1.0 - p.t_se) * t_e;
    let axle = [front, front, rear, rear];
    for w in 0..4 {
        // A negative wheel speed is forbidden: CommonRoad stops its change there.
        f[OMEGA + w] = if x[OMEGA + w] < 0.0 {
            0.0
        } else {
            (-p.r_w * t.f_x[w] + axle[w] - input.brake_torque[w]) / p.i_y_w
        };
    }
    f[27] = dot_delta_y_f;
    f[28] = dot_delta_y_r;
    (f, t)
}
