//! CommonRoad's single-track drift model (STD, `vehicle_dynamics_std.py`): a single track
//! whose speed varies, with wheel spin states, the Pacejka Magic Formula with combined
//! slip and load transfer from the longitudinal acceleration, blended into the kinematic
//! single track at walking speed.
//!
//! State (CommonRoad's order) `[X, Y, δ, v, ψ, ψ̇, β, ω_f, ω_r]`. Steering is CommonRoad's
//! rate `δ̇` or an ideal angle `δ`; drive is CommonRoad's acceleration `a` (turned into
//! torques `m R_w a`) or the wheel torques themselves. [`derivative`] is the right-hand
//! side, the same function CommonRoad's is; docs/MODELS.md has the equations.

use cosim::typed::{params, ports, Choice, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};
use nalgebra::SVector;

use super::parameters::{LongitudinalParameters, SteeringParameters, VehicleParameters};
use super::tire;
use crate::integrate::rk4;
use crate::planar;

pub const KIND: Kind = cosim::typed::kind::<SingleTrackDrift>();

/// Gravity as CommonRoad's models take it [m/s²] (not the standard 9.80665: the check
/// against the package holds to rounding only with its value).
pub const GRAVITY: f64 = 9.81;
/// Centre of the blend between the dynamic and the kinematic model [m/s].
const V_S: f64 = 0.2;
/// Width of that blend [m/s].
const V_B: f64 = 0.05;
/// Below this speed the slip angles and `β̇` of the dynamic model are 0 [m/s].
const V_MIN: f64 = V_S / 2.0;
/// Time constant that ties the wheel speeds to rolling in the kinematic model [s].
const WHEEL_LAG: f64 = 0.02;

/// `[X, Y, δ, v, ψ, ψ̇, β, ω_f, ω_r]`.
pub type State = SVector<f64, 9>;
pub const X: usize = 0;
pub const Y: usize = 1;
pub const DELTA: usize = 2;
pub const V: usize = 3;
pub const PSI: usize = 4;
pub const PSI_DOT: usize = 5;
pub const BETA: usize = 6;
pub const OMEGA_F: usize = 7;
pub const OMEGA_R: usize = 8;

cosim::choice! {
    /// What the steering input is.
    pub enum SteeringInput {
        /// CommonRoad's: the steering rate `delta_dot`, limited in rate and angle.
        Rate = "rate",
        /// An ideal steering actuator: the road-wheel angle `delta`, limited in angle only.
        Angle = "angle",
    }
}

cosim::choice! {
    /// What drives and brakes the wheels.
    pub enum DriveInput {
        /// CommonRoad's: a longitudinal acceleration `a`, limited as CommonRoad limits it,
        /// turned into drive or brake torque `m R_w a`.
        Acceleration = "acceleration",
        /// The torques at the wheels, `T_drive` and `T_brake`, split by `T_se` and `T_sb`.
        Torque = "torque",
    }
}

/// The inputs held over one step. CommonRoad limits its inputs at every evaluation of
/// the right-hand side (by the state there), so [`derivative`] applies the limits, not the
/// step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Steering rate [rad/s] before the limits; `None` with an ideal angle (rate 0).
    pub steering_rate: Option<f64>,
    pub drive: Drive,
}

/// What drives the wheels over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// CommonRoad's acceleration [m/s²] before the limits.
    Acceleration(f64),
    /// Drive torque `t_e` and brake torque `t_b` ≤ 0 of the whole car [N·m]
    /// (CommonRoad's signs), with the acceleration that stands for them in the load
    /// transfer and the kinematic model [m/s²].
    Torque {
        t_e: f64,
        t_b: f64,
        acceleration: f64,
    },
}

/// CommonRoad's `steering_constraints`: no rate past an angle limit, the rate clamped.
pub fn steering_constraints(delta: f64, rate: f64, p: &SteeringParameters) -> f64 {
    if (delta <= p.min && rate <= 0.0) || (delta >= p.max && rate >= 0.0) {
        0.0
    } else {
        rate.clamp(p.v_min, p.v_max)
    }
}

/// CommonRoad's `acceleration_constraints`: above `v_switch` the positive limit falls as
/// `a_max v_switch / v` (the drive's power), none past the speed limits.
pub fn acceleration_constraints(v: f64, a: f64, p: &LongitudinalParameters) -> f64 {
    let pos_limit = if v > p.v_switch {
        p.a_max * p.v_switch / v
    } else {
        p.a_max
    };
    if (v <= p.v_min && a <= 0.0) || (v >= p.v_max && a >= 0.0) {
        0.0
    } else if a <= -p.a_max {
        -p.a_max
    } else if a >= pos_limit {
        pos_limit
    } else {
        a
    }
}

/// What the model computes besides the rates: slips, loads and tire forces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// Steering rate after the limits [rad/s].
    pub steering_rate: f64,
    /// Acceleration after the limits [m/s²] (the torques' stand-in with torques).
    pub acceleration: f64,
    pub alpha_f: f64,
    pub alpha_r: f64,
    pub s_f: f64,
    pub s_r: f64,
    pub f_zf: f64,
    pub f_zr: f64,
    pub f_xf: f64,
    pub f_xr: f64,
    pub f_yf: f64,
    pub f_yr: f64,
}

/// The right-hand side of CommonRoad's `vehicle_dynamics_std` at state `x` with the inputs
/// after their limits, term by term as its code (including that it takes the wheel speeds
/// as at least 0 for the kinematic model), and the tire forces on the way.
pub fn derivative(p: &VehicleParameters, x: &State, command: &Command) -> (State, Forces) {
    let g = GRAVITY;
    let steering_rate = command.steering_rate.map_or(0.0, |rate| {
        steering_constraints(x[DELTA], rate, &p.steering)
    });
    let (acceleration, t_e, t_b) = match command.drive {
        Drive::Acceleration(a) => {
            let a = acceleration_constraints(x[V], a, &p.longitudinal);
            // CommonRoad's acceleration as torques: `m R_w a` on the drive or the brakes.
            let torque = p.m * p.r_w * a;
            if a > 0.0 {
                (a, torque, 0.0)
            } else {
                (a, 0.0, torque)
            }
        }
        Drive::Torque {
            t_e,
            t_b,
            acceleration,
        } => (acceleration, t_e, t_b),
    };
    let (lf, lr) = (p.a, p.b);
    let lwb = p.wheelbase();
    let m = p.m;
    let (delta, v, psi, psi_dot, beta) = (x[DELTA], x[V], x[PSI], x[PSI_DOT], x[BETA]);

    let dynamic = v > V_MIN;
    let (alpha_f, alpha_r) = if dynamic {
        let along = v * beta.cos();
        (
            ((v * beta.sin() + psi_dot * lf) / along).atan() - delta,
            ((v * beta.sin() - psi_dot * lr) / along).atan(),
        )
    } else {
        (0.0, 0.0)
    };

    let f_zf = m * (-acceleration * p.h_s + g * lr) / lwb;
    let f_zr = m * (acceleration * p.h_s + g * lf) / lwb;

    let u_wf =
        (v * beta.cos() * delta.cos() + (v * beta.sin() + lf * psi_dot) * delta.sin()).max(0.0);
    let u_wr = (v * beta.cos()).max(0.0);
    let s_f = 1.0 - p.r_w * x[OMEGA_F] / u_wf.max(V_MIN);
    let s_r = 1.0 - p.r_w * x[OMEGA_R] / u_wr.max(V_MIN);

    let t = &p.tire;
    let f0_xf = tire::longitudinal(s_f, 0.0, f_zf, t);
    let f0_xr = tire::longitudinal(s_r, 0.0, f_zr, t);
    let (f0_yf, mu_yf) = tire::lateral(alpha_f, 0.0, f_zf, t);
    let (f0_yr, mu_yr) = tire::lateral(alpha_r, 0.0, f_zr, t);
    let f_xf = tire::longitudinal_combined(s_f, alpha_f, f0_xf, t);
    let f_xr = tire::longitudinal_combined(s_r, alpha_r, f0_xr, t);
    let f_yf = tire::lateral_combined(s_f, alpha_f, 0.0, mu_yf, f_zf, f0_yf, t);
    let f_yr = tire::lateral_combined(s_r, alpha_r, 0.0, mu_yr, f_zr, f0_yr, t);

    let d_v = 1.0 / m
        * (-f_yf * (delta - beta).sin()
            + f_yr * beta.sin()
            + f_xr * beta.cos()
            + f_xf * (delta - beta).cos());
    let dd_psi = 1.0 / p.i_z * (f_yf * delta.cos() * lf - f_yr * lr + f_xf * delta.sin() * lf);
    let d_beta = if dynamic {
        -psi_dot
            + 1.0 / (m * v)
                * (f_yf * (delta - beta).cos() + f_yr * beta.cos() - f_xr * beta.sin()
                    + f_xf * (delta - beta).sin())
    } else {
        0.0
    };

    // A wheel turning backwards is held (CommonRoad forbids negative spin).
    let d_omega_f = if x[OMEGA_F] >= 0.0 {
        1.0 / p.i_y_w * (-p.r_w * f_xf + p.t_sb * t_b + p.t_se * t_e)
    } else {
        0.0
    };
    let d_omega_r = if x[OMEGA_R] >= 0.0 {
        1.0 / p.i_y_w * (-p.r_w * f_xr + (1.0 - p.t_sb) * t_b + (1.0 - p.t_se) * t_e)
    } else {
        0.0
    };
    let (omega_f, omega_r) = (x[OMEGA_F].max(0.0), x[OMEGA_R].max(0.0));

    // The kinematic single track about the CoG, blended in around V_S.
    let beta_ks = (delta.tan() * lr / lwb).atan();
    let d_psi_ks = v * beta_ks.cos() * delta.tan() / lwb;
    let tan_d = delta.tan();
    let d_beta_ks = (lr * steering_rate)
        / (lwb * delta.cos().powi(2) * (1.0 + (tan_d.powi(2) * lr / lwb).powi(2)));
    let dd_psi_ks = 1.0 / lwb
        * (acceleration * beta.cos() * tan_d - v * beta.sin() * d_beta_ks * tan_d
            + v * beta.cos() * steering_rate / delta.cos().powi(2));
    let d_omega_f_ks = (u_wf / p.r_w - omega_f) / WHEEL_LAG;
    let d_omega_r_ks = (u_wr / p.r_w - omega_r) / WHEEL_LAG;

    let w_std = 0.5 * (((v - V_S) / V_B).tanh() + 1.0);
    let w_ks = 1.0 - w_std;
    let rates = State::from([
        v * (beta + psi).cos(),
        v * (beta + psi).sin(),
        steering_rate,
        w_std * d_v + w_ks * acceleration,
        w_std * psi_dot + w_ks * d_psi_ks,
        w_std * dd_psi + w_ks * dd_psi_ks,
        w_std * d_beta + w_ks * d_beta_ks,
        w_std * d_omega_f + w_ks * d_omega_f_ks,
        w_std * d_omega_r + w_ks * d_omega_r_ks,
    ]);
    let forces = Forces {
        steering_rate,
        acceleration,
        alpha_f,
        alpha_r,
        s_f,
        s_r,
        f_zf,
        f_zr,
        f_xf,
        f_xr,
        f_yf,
        f_yr,
    };
    (rates, forces)
}

/// CommonRoad's `init_std`: the wheels rolling at the start speed.
pub fn rolling_wheels(p: &VehicleParameters, x: &mut State) {
    x[OMEGA_F] = x[V] * x[BETA].cos() * x[DELTA].cos() / p.r_w;
    x[OMEGA_R] = x[V] * x[BETA].cos() / p.r_w;
}

cosim::parameters! {
    pub struct Params {
        vehicle: VehicleParameters = params::group(),
        steering_input: SteeringInput = params::choice(
            "steering_input",
            SteeringInput::Rate,
            "steering input: rate (delta_dot, CommonRoad's, rate- and angle-limited) or angle (delta_f, an ideal actuator, angle-limited)",
        ),
        drive_input: DriveInput = params::choice(
            "drive_input",
            DriveInput::Acceleration,
            "drive input: acceleration (acceleration, CommonRoad's, limited and turned into m R_w a) or torque (T_drive, T_brake at the wheels)",
        ),
        rolling_start: bool = params::boolean(
            "rolling_start",
            "start the wheel speeds rolling at the start speed (CommonRoad's init_std); false: the start values of omega_f, omega_r",
        )
        .default(true),
        substeps: usize = planar::substeps(),
        start: StateOutputs = params::start_values(),
    }
}

cosim::ports! {
    /// The state as outputs, each with its start value.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct StateOutputs {
        pub x: f64 = ports::output("X", "m", "global position of the CoG, x")
            .range(-1e9, 1e9).state(0.0),
        pub y: f64 = ports::output("Y", "m", "global position of the CoG, y")
            .range(-1e9, 1e9).state(0.0),
        pub delta: f64 = ports::output("delta", "rad", "front road-wheel angle")
            .range(-1.6, 1.6).state(0.0),
        pub v: f64 = ports::output("v", "m/s", "speed of the CoG")
            .range(-100.0, 100.0).state(0.0),
        pub psi: f64 = ports::output("psi", "rad", "yaw angle")
            .range(-1e4, 1e4).state(0.0),
        pub gamma: f64 = ports::output("gamma", "rad/s", "yaw rate")
            .range(-10.0, 10.0).state(0.0),
        pub beta: f64 = ports::output("beta", "rad", "body slip angle at the CoG")
            .range(-std::f64::consts::PI, std::f64::consts::PI).state(0.0),
        pub omega_f: f64 = ports::output("omega_f", "rad/s", "front wheel speed")
            .range(0.0, 1000.0).state(0.0),
        pub omega_r: f64 = ports::output("omega_r", "rad/s", "rear wheel speed")
            .range(0.0, 1000.0).state(0.0),
    }
}

impl StateOutputs {
    fn of(x: &State) -> Self {
        StateOutputs {
            x: x[X],
            y: x[Y],
            delta: x[DELTA],
            v: x[V],
            psi: x[PSI],
            gamma: x[PSI_DOT],
            beta: x[BETA],
            omega_f: x[OMEGA_F],
            omega_r: x[OMEGA_R],
        }
    }

    fn state(&self) -> State {
        State::from([
            self.x,
            self.y,
            self.delta,
            self.v,
            self.psi,
            self.gamma,
            self.beta,
            self.omega_f,
            self.omega_r,
        ])
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        delta_dot: Option<f64> = ports::input(
            "delta_dot",
            "rad/s",
            "steering rate (steering_input = rate; unconnected: 0)",
        )
        .optional(),
        delta: Option<f64> = ports::input(
            "delta_f",
            "rad",
            "front road-wheel angle (steering_input = angle; unconnected: 0)",
        )
        .optional(),
        a: Option<f64> = ports::input(
            "acceleration",
            "m/s^2",
            "longitudinal acceleration command (drive_input = acceleration; unconnected: 0)",
        )
        .optional(),
        t_drive: Option<f64> = ports::input(
            "T_drive",
            "N*m",
            "drive torque at the wheels, whole car (drive_input = torque; unconnected: 0)",
        )
        .optional(),
        t_brake: Option<f64> = ports::input(
            "T_brake",
            "N*m",
            "brake torque at the wheels, whole car, >= 0 (drive_input = torque; unconnected: 0)",
        )
        .optional(),
    }
}

cosim::ports! {
    #[derive(Debug)]
    pub struct Outputs {
        pub state: StateOutputs = ports::group(),
        pub v_x: f64 = ports::output("v_x", "m/s", "longitudinal speed v cos(beta), body axes"),
        pub v_y: f64 = ports::output("v_y", "m/s", "lateral speed v sin(beta), body axes"),
        pub a_x: f64 = ports::output("a_x", "m/s^2", "longitudinal acceleration, body axes"),
        pub a_y: f64 = ports::output("a_y", "m/s^2", "lateral acceleration, body axes"),
        pub delta_dot_applied: f64 = ports::output(
            "delta_dot_applied",
            "rad/s",
            "steering rate after the limits (0 with steering_input = angle)",
        ),
        pub a_applied: f64 = ports::output(
            "a_applied",
            "m/s^2",
            "acceleration of the load transfer and the kinematic model, after the limits",
        ),
        pub alpha_f: f64 = ports::output("alpha_f", "rad", "front slip angle (CommonRoad's sign)"),
        pub alpha_r: f64 = ports::output("alpha_r", "rad", "rear slip angle (CommonRoad's sign)"),
        pub s_f: f64 = ports::output("s_f", "1", "front slip 1 - R_w omega_f / u_wf"),
        pub s_r: f64 = ports::output("s_r", "1", "rear slip 1 - R_w omega_r / u_wr"),
        pub f_zf: f64 = ports::output("F_zf", "N", "front axle load"),
        pub f_zr: f64 = ports::output("F_zr", "N", "rear axle load"),
        pub f_xf: f64 = ports::output("F_xf", "N", "front longitudinal tire force, wheel axes"),
        pub f_xr: f64 = ports::output("F_xr", "N", "rear longitudinal tire force"),
        pub f_yf: f64 = ports::output("F_yf", "N", "front lateral tire force, wheel axes"),
        pub f_yr: f64 = ports::output("F_yr", "N", "rear lateral tire force"),
    }
}

pub struct SingleTrackDrift {
    vehicle: VehicleParameters,
    steering_input: SteeringInput,
    drive_input: DriveInput,
    substeps: usize,
    state: State,
}

/// The value of an input the mode reads (0 unconnected), or an error if an input the mode
/// does not read is other than 0 (an FMU's importer may set every input to its start, 0).
fn mode_input(
    value: Option<f64>,
    name: &str,
    used: bool,
    setting: &str,
) -> Result<f64, ComponentError> {
    match (value, used) {
        (Some(x), true) if x.is_nan() => Err(ComponentError::new(format!("input '{name}' is NaN"))),
        (Some(x), true) => Ok(x),
        (None, _) => Ok(0.0),
        (Some(0.0), false) => Ok(0.0),
        (Some(x), false) => Err(ComponentError::new(format!(
            "input '{name}' = {x} but {setting} does not read it: connect the other input or change {setting}"
        ))),
    }
}

impl SingleTrackDrift {
    /// The command of one step; in angle mode the steering state takes the commanded
    /// angle (within its limits).
    fn command(&mut self, u: &Inputs) -> Result<Command, ComponentError> {
        let p = &self.vehicle;
        let angle = self.steering_input == SteeringInput::Angle;
        let steering = format!("steering_input = '{}'", self.steering_input.word());
        let rate = mode_input(u.delta_dot, "delta_dot", !angle, &steering)?;
        let delta = mode_input(u.delta, "delta_f", angle, &steering)?;
        let steering_rate = if angle {
            self.state[DELTA] = delta.clamp(p.steering.min, p.steering.max);
            None
        } else {
            Some(rate)
        };
        let torque = self.drive_input == DriveInput::Torque;
        let setting = format!("drive_input = '{}'", self.drive_input.word());
        let a = mode_input(u.a, "acceleration", !torque, &setting)?;
        let t_drive = mode_input(u.t_drive, "T_drive", torque, &setting)?;
        let t_brake = mode_input(u.t_brake, "T_brake", torque, &setting)?;
        let drive = if torque {
            if t_brake < 0.0 {
                return Err(ComponentError::new(format!(
                    "input 'T_brake' = {t_brake} N*m is negative: a brake only holds the wheels back"
                )));
            }
            // The acceleration the torques would give on grip, for the load transfer and
            // the kinematic model; within ±a_max, where the loads stay positive (`check`).
            let a_max = p.longitudinal.a_max;
            Drive::Torque {
                t_e: t_drive,
                t_b: -t_brake,
                acceleration: ((t_drive - t_brake) / (p.m * p.r_w)).clamp(-a_max, a_max),
            }
        } else {
            Drive::Acceleration(a)
        };
        Ok(Command {
            steering_rate,
            drive,
        })
    }

    fn outputs(&self, u: &Command) -> Outputs {
        let x = &self.state;
        let (f, forces) = derivative(&self.vehicle, x, u);
        let (sin_b, cos_b) = x[BETA].sin_cos();
        let v = x[V];
        // Body-axes acceleration from the speed's magnitude, direction and the yaw rate.
        let turn = v * (f[BETA] + f[PSI]);
        Outputs {
            state: StateOutputs::of(x),
            v_x: v * cos_b,
            v_y: v * sin_b,
            a_x: f[V] * cos_b - turn * sin_b,
            a_y: f[V] * sin_b + turn * cos_b,
            delta_dot_applied: forces.steering_rate,
            a_applied: forces.acceleration,
            alpha_f: forces.alpha_f,
            alpha_r: forces.alpha_r,
            s_f: forces.s_f,
            s_r: forces.s_r,
            f_zf: forces.f_zf,
            f_zr: forces.f_zr,
            f_xf: forces.f_xf,
            f_xr: forces.f_xr,
            f_yf: forces.f_yf,
            f_yr: forces.f_yr,
        }
    }
}

/// Refuses parameters with which the model's loads or limits make no sense.
fn check(p: &VehicleParameters) -> Result<(), ComponentError> {
    let a_max = p.longitudinal.a_max;
    // Loads stay positive up to ±a_max: m(g l_r ∓ a h_s)/L > 0.
    let lift = GRAVITY * p.a.min(p.b) / p.h_s;
    if a_max >= lift {
        return Err(ComponentError::new(format!(
            "a_max = {a_max} m/s^2 would lift an axle (load transfer h_s = {} m, g·min(a, b)/h_s = {lift:.3} m/s^2)",
            p.h_s
        )));
    }
    let s = &p.steering;
    if s.min >= s.max || s.v_min >= s.v_max {
        return Err(ComponentError::new(format!(
            "steering limits must be ordered: steering_min = {} < steering_max = {}, steering_v_min = {} < steering_v_max = {}",
            s.min, s.max, s.v_min, s.v_max
        )));
    }
    let l = &p.longitudinal;
    if l.v_min >= l.v_max {
        return Err(ComponentError::new(format!(
            "speed limits must be ordered: v_min = {} < v_max = {}",
            l.v_min, l.v_max
        )));
    }
    Ok(())
}

impl Model for SingleTrackDrift {
    const NAME: &'static str = "commonroad_std";
    const ROLE: Role = Role::Plant;
    const TIMING: StepTiming = StepTiming::Continuous;
    const SUMMARY: &'static str =
        "CommonRoad single-track drift model: varying speed, wheel spin, Pacejka combined slip, load transfer";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        check(&p.vehicle)?;
        let mut state = p.start.state();
        if p.rolling_start {
            rolling_wheels(&p.vehicle, &mut state);
        }
        Ok(SingleTrackDrift {
            vehicle: p.vehicle,
            steering_input: p.steering_input,
            drive_input: p.drive_input,
            substeps: p.substeps,
            state,
        })
    }

    fn calculated(&self) {}

    fn initialize(&mut self, _t0: f64, u: Inputs) -> Result<Option<Outputs>, ComponentError> {
        let command = self.command(&u)?;
        Ok(Some(self.outputs(&command)))
    }

    fn step(&mut self, _t: f64, h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        let command = self.command(&u)?;
        let vehicle = self.vehicle;
        self.state = rk4(&self.state, h, self.substeps, |x| {
            derivative(&vehicle, x, &command).0
        });
        Ok(self.outputs(&command))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(v: f64) -> State {
        let p = VehicleParameters::ford_escort();
        let mut x = State::zeros();
        x[V] = v;
        rolling_wheels(&p, &mut x);
        x
    }

    fn coast() -> Command {
        Command {
            steering_rate: Some(0.0),
            drive: Drive::Acceleration(0.0),
        }
    }

    #[test]
    fn rolling_straight_at_constant_speed_stays_so() {
        let p = VehicleParameters::ford_escort();
        let x = straight(20.0);
        let (f, forces) = derivative(&p, &x, &coast());
        // Only the tire's small offsets (p_hx1, p_vx1, r_vy*) act at zero slip.
        assert!(f[V].abs() < 0.5, "{f:?}");
        assert!((f[X] - 20.0).abs() < 1e-12 && f[Y].abs() < 1e-12);
        assert!((forces.f_zf + forces.f_zr - p.m * GRAVITY).abs() < 1e-6);
    }

    #[test]
    fn braking_moves_load_forward_and_slows_the_car() {
        let p = VehicleParameters::ford_escort();
        let mut x = straight(20.0);
        let u = Command {
            steering_rate: Some(0.0),
            drive: Drive::Acceleration(-5.0),
        };
        let (_, f0) = derivative(&p, &x, &u);
        assert!(f0.f_zf > p.m * GRAVITY * p.b / p.wheelbase());
        for _ in 0..2000 {
            x = rk4(&x, 1e-3, 1, |x| derivative(&p, x, &u).0);
        }
        // 2 s at about −5 m/s²: 10 m/s lost within the tires' slip.
        assert!((x[V] - 10.0).abs() < 1.0, "{x:?}");
        assert!(x[OMEGA_F] > 0.0 && x[OMEGA_R] > 0.0);
    }

    #[test]
    fn steering_left_turns_left() {
        let p = VehicleParameters::bmw_320i();
        let mut x = straight(15.0);
        x[DELTA] = 0.05;
        rolling_wheels(&p, &mut x);
        let u = coast();
        for _ in 0..3000 {
            x = rk4(&x, 1e-3, 1, |x| derivative(&p, x, &u).0);
        }
        assert!(x[PSI_DOT] > 0.1 && x[Y] > 0.0, "{x:?}");
    }

    #[test]
    fn limits_are_commonroads() {
        let p = VehicleParameters::ford_escort();
        assert_eq!(steering_constraints(0.0, 1.0, &p.steering), 0.4);
        assert_eq!(steering_constraints(0.91, 0.1, &p.steering), 0.0);
        assert_eq!(steering_constraints(0.91, -0.1, &p.steering), -0.1);
        let l = &p.longitudinal;
        assert_eq!(acceleration_constraints(2.0, 20.0, l), 11.5);
        assert!((acceleration_constraints(20.0, 20.0, l) - 11.5 * 4.755 / 20.0).abs() < 1e-12);
        assert_eq!(acceleration_constraints(45.8, 1.0, l), 0.0);
        assert_eq!(acceleration_constraints(10.0, -20.0, l), -11.5);
    }

    #[test]
    fn inputs_of_the_other_mode_are_refused() {
        let p = VehicleParameters::ford_escort();
        let mut model = SingleTrackDrift {
            vehicle: p,
            steering_input: SteeringInput::Rate,
            drive_input: DriveInput::Torque,
            substeps: 1,
            state: straight(10.0),
        };
        let u = Inputs {
            delta_dot: None,
            delta: Some(0.1),
            a: None,
            t_drive: None,
            t_brake: None,
        };
        let e = model.command(&u).unwrap_err();
        assert!(
            e.message
                .contains("'delta_f' = 0.1 but steering_input = 'rate' does not read it"),
            "{e:?}"
        );
        // A 0 there is what an FMU importer sets every input to: no error.
        let zero = Inputs {
            delta: Some(0.0),
            ..u
        };
        assert!(model.command(&zero).is_ok());
        let u = Inputs {
            delta: None,
            t_brake: Some(-1.0),
            ..u
        };
        let e = model.command(&u).unwrap_err();
        assert!(
            e.message.contains("'T_brake' = -1 N*m is negative"),
            "{e:?}"
        );
        let u = Inputs {
            t_drive: Some(3.0 * p.m * p.r_w),
            t_brake: None,
            ..u
        };
        let c = model.command(&u).unwrap();
        let Drive::Torque {
            t_e,
            t_b,
            acceleration,
        } = c.drive
        else {
            panic!("{c:?}")
        };
        assert_eq!((t_e, t_b), (3.0 * p.m * p.r_w, 0.0));
        assert!((acceleration - 3.0).abs() < 1e-12, "{acceleration}");
    }

    #[test]
    fn an_axle_lifting_set_is_refused() {
        let mut p = VehicleParameters::ford_escort();
        p.h_s = 2.0;
        let e = check(&p).unwrap_err();
        assert!(e.message.contains("would lift an axle"), "{e:?}");
    }
}
