//! CommonRoad's multi-body vehicle model (MB; Althoff and Würsching, "CommonRoad: Vehicle
//! Models", 2020, section 5; `vehicle_dynamics_mb` of `commonroad-vehicle-models` 3.0.2)
//! as the plant kind `commonroad_mb`, with per-wheel brake torques on top of the model's
//! own torque split so that a stability controller can brake one side.
//!
//! 29 states: position, steering angle, `v_x`, yaw, yaw rate, the sprung mass's roll,
//! pitch, `v_y` and heave, each axle's unsprung roll, `v_y` and heave, four wheel speeds
//! and the two lateral joint deflections. The parameters are a CommonRoad vehicle
//! ([`crate::commonroad::parameters::VehicleParameters`]). docs/MODELS.md has the list.

pub mod equations;

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

use crate::commonroad::parameters::VehicleParameters;
use crate::integrate::rk4;
use crate::planar;
use equations::*;
pub use equations::{Input, State, Tires};

pub const KIND: Kind = cosim::typed::kind::<MultiBody>();

cosim::choice! {
    /// What the steering input is.
    pub enum Steering {
        /// `delta_f` sets the steering-angle state each step (rate limits not applied).
        Angle = "angle",
        /// `delta_f_dot` is CommonRoad's input `u1`, with its steering constraints.
        Rate = "rate",
    }
}

cosim::parameters! {
    pub struct Params {
        vehicle: VehicleParameters = params::group(),
        steering: Steering = params::choice(
            "steering",
            Steering::Angle,
            "steering input: angle (delta_f sets the steering state) or rate (delta_f_dot, CommonRoad's u1)",
        ),
        v_0: f64 = params::real("v_0", "m/s", "initial speed at the centre of mass")
            .range(0.0, 100.0).non_negative(),
        beta_0: f64 = params::real("beta_0", "rad", "initial body slip angle")
            .default(0.0).range(-1.5, 1.5).finite(),
        yaw_rate_0: f64 = params::real("yaw_rate_0", "rad/s", "initial yaw rate")
            .default(0.0).range(-10.0, 10.0).finite(),
        delta_0: f64 = params::real("delta_0", "rad", "initial steering angle (rate steering)")
            .default(0.0).range(-1.5, 1.5).finite(),
        psi_0: f64 = params::real("psi_0", "rad", "initial yaw angle")
            .default(0.0).range(-1e4, 1e4).finite(),
        x_0: f64 = params::real("X_0", "m", "initial position, x")
            .default(0.0).range(-1e9, 1e9).finite(),
        y_0: f64 = params::real("Y_0", "m", "initial position, y")
            .default(0.0).range(-1e9, 1e9).finite(),
        substeps: usize = planar::substeps(),
    }
}

cosim::ports! {
    #[derive(Debug, Default)]
    pub struct Calculated {
        f_z0_front: f64 = ports::calculated(
            "F_z0_front",
            "N",
            "static load of one front tire, (m_s g b/(a+b) + m_uf g)/2",
        ),
        f_z0_rear: f64 = ports::calculated(
            "F_z0_rear",
            "N",
            "static load of one rear tire, (m_s g a/(a+b) + m_ur g)/2",
        ),
    }
}

/// Largest brake torque one wheel takes [N·m]: far above any car's brakes (a few kN·m).
const MAX_BRAKE_TORQUE: f64 = 1e5;

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        pub delta_f: f64 = ports::input("delta_f", "rad", "front road-wheel angle (steering = angle)")
            .range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2).default(0.0),
        pub delta_f_dot: f64 = ports::input("delta_f_dot", "rad/s", "front steering rate (steering = rate)")
            .range(-100.0, 100.0).default(0.0),
        pub a_cmd: f64 = ports::input(
            "a_cmd",
            "m/s^2",
            "longitudinal acceleration command, CommonRoad's u2 (split into drive and brake torque)",
        )
        .range(-100.0, 100.0).default(0.0),
        pub t_b_lf: f64 = ports::input("T_b_LF", "N*m", "extra brake torque, left front wheel (>= 0)")
            .range(0.0, MAX_BRAKE_TORQUE).default(0.0),
        pub t_b_rf: f64 = ports::input("T_b_RF", "N*m", "extra brake torque, right front wheel (>= 0)")
            .range(0.0, MAX_BRAKE_TORQUE).default(0.0),
        pub t_b_lr: f64 = ports::input("T_b_LR", "N*m", "extra brake torque, left rear wheel (>= 0)")
            .range(0.0, MAX_BRAKE_TORQUE).default(0.0),
        pub t_b_rr: f64 = ports::input("T_b_RR", "N*m", "extra brake torque, right rear wheel (>= 0)")
            .range(0.0, MAX_BRAKE_TORQUE).default(0.0),
    }
}

cosim::ports! {
    #[derive(Debug)]
    pub struct Outputs {
        pub beta: f64 = ports::output("beta", "rad", "body slip angle atan(v_y/v_x)"),
        pub gamma: f64 = ports::output("gamma", "rad/s", "yaw rate"),
        pub x: f64 = ports::output("X", "m", "global position, x"),
        pub y: f64 = ports::output("Y", "m", "global position, y"),
        pub psi: f64 = ports::output("psi", "rad", "yaw angle"),
        pub delta: f64 = ports::output("delta", "rad", "front steering angle (state)"),
        pub v_x: f64 = ports::output("v_x", "m/s", "longitudinal speed of the centre of mass"),
        pub v_y: f64 = ports::output("v_y", "m/s", "lateral speed of the sprung mass"),
        pub speed: f64 = ports::output("v", "m/s", "speed, sqrt(v_x^2 + v_y^2)"),
        pub a_x: f64 = ports::output("a_x", "m/s^2", "longitudinal acceleration, dv_x/dt - gamma v_y"),
        pub a_y: f64 = ports::output("a_y", "m/s^2", "lateral acceleration of the sprung mass, dv_y/dt + gamma v_x"),
        pub gamma_dot: f64 = ports::output("gamma_dot", "rad/s^2", "yaw acceleration"),
        pub roll: f64 = ports::output("phi", "rad", "roll angle of the sprung mass"),
        pub roll_rate: f64 = ports::output("phi_dot", "rad/s", "roll rate of the sprung mass"),
        pub pitch: f64 = ports::output("theta", "rad", "pitch angle of the sprung mass"),
        pub pitch_rate: f64 = ports::output("theta_dot", "rad/s", "pitch rate of the sprung mass"),
        pub z: f64 = ports::output("z", "m", "heave of the sprung mass (down positive, 0 at rest)"),
        pub omega_lf: f64 = ports::output("omega_LF", "rad/s", "wheel speed, left front"),
        pub omega_rf: f64 = ports::output("omega_RF", "rad/s", "wheel speed, right front"),
        pub omega_lr: f64 = ports::output("omega_LR", "rad/s", "wheel speed, left rear"),
        pub omega_rr: f64 = ports::output("omega_RR", "rad/s", "wheel speed, right rear"),
        pub kappa_lf: f64 = ports::output("kappa_LF", "1", "longitudinal slip 1 - R_w omega/u_w, left front (braking > 0)"),
        pub kappa_rf: f64 = ports::output("kappa_RF", "1", "longitudinal slip, right front"),
        pub kappa_lr: f64 = ports::output("kappa_LR", "1", "longitudinal slip, left rear"),
        pub kappa_rr: f64 = ports::output("kappa_RR", "1", "longitudinal slip, right rear"),
        pub alpha_lf: f64 = ports::output("alpha_LF", "rad", "slip angle, left front (CommonRoad's sign)"),
        pub alpha_rf: f64 = ports::output("alpha_RF", "rad", "slip angle, right front"),
        pub alpha_lr: f64 = ports::output("alpha_LR", "rad", "slip angle, left rear"),
        pub alpha_rr: f64 = ports::output("alpha_RR", "rad", "slip angle, right rear"),
        pub f_x_lf: f64 = ports::output("F_x_LF", "N", "longitudinal tire force, left front"),
        pub f_x_rf: f64 = ports::output("F_x_RF", "N", "longitudinal tire force, right front"),
        pub f_x_lr: f64 = ports::output("F_x_LR", "N", "longitudinal tire force, left rear"),
        pub f_x_rr: f64 = ports::output("F_x_RR", "N", "longitudinal tire force, right rear"),
        pub f_y_lf: f64 = ports::output("F_y_LF", "N", "lateral tire force, left front"),
        pub f_y_rf: f64 = ports::output("F_y_RF", "N", "lateral tire force, right front"),
        pub f_y_lr: f64 = ports::output("F_y_LR", "N", "lateral tire force, left rear"),
        pub f_y_rr: f64 = ports::output("F_y_RR", "N", "lateral tire force, right rear"),
        pub f_z_lf: f64 = ports::output("F_z_LF", "N", "vertical tire force, left front"),
        pub f_z_rf: f64 = ports::output("F_z_RF", "N", "vertical tire force, right front"),
        pub f_z_lr: f64 = ports::output("F_z_LR", "N", "vertical tire force, left rear"),
        pub f_z_rr: f64 = ports::output("F_z_RR", "N", "vertical tire force, right rear"),
    }
}

pub struct MultiBody {
    vehicle: VehicleParameters,
    steering: Steering,
    substeps: usize,
    state: State,
}

impl MultiBody {
    /// The model's input from the ports, refusing what it cannot take.
    fn input(&self, u: &Inputs) -> Result<Input, ComponentError> {
        let brake_torque = [u.t_b_lf, u.t_b_rf, u.t_b_lr, u.t_b_rr];
        for (name, t) in ["T_b_LF", "T_b_RF", "T_b_LR", "T_b_RR"]
            .iter()
            .zip(brake_torque)
        {
            if !(t.is_finite() && t >= 0.0) {
                return Err(ComponentError::new(format!(
                    "input {name} must be a finite brake torque >= 0 N*m, got {t}"
                )));
            }
        }
        for (name, x) in [
            ("delta_f", u.delta_f),
            ("delta_f_dot", u.delta_f_dot),
            ("a_cmd", u.a_cmd),
        ] {
            if !x.is_finite() {
                return Err(ComponentError::new(format!(
                    "input {name} must be finite, got {x}"
                )));
            }
        }
        Ok(Input {
            steering_rate: match self.steering {
                Steering::Angle => 0.0,
                Steering::Rate => u.delta_f_dot,
            },
            acceleration: u.a_cmd,
            brake_torque,
        })
    }

    /// With angle steering the input is the steering state, within the vehicle's limits.
    fn hold_steering(&mut self, u: &Inputs) {
        if self.steering == Steering::Angle {
            let s = &self.vehicle.steering;
            self.state[DELTA] = u.delta_f.max(s.min).min(s.max);
        }
    }

    fn outputs(&self, input: &Input) -> Outputs {
        let x = &self.state;
        let (f, t) = derivative(&self.vehicle, x, input);
        Outputs {
            beta: body_slip(x),
            gamma: x[YAW_RATE],
            x: x[SX],
            y: x[SY],
            psi: x[PSI],
            delta: x[DELTA],
            v_x: x[VX],
            v_y: x[VY],
            speed: x[VX].hypot(x[VY]),
            a_x: f[VX] - x[YAW_RATE] * x[VY],
            a_y: f[VY] + x[YAW_RATE] * x[VX],
            gamma_dot: f[YAW_RATE],
            roll: x[ROLL],
            roll_rate: x[ROLL_RATE],
            pitch: x[PITCH],
            pitch_rate: x[PITCH_RATE],
            z: x[Z],
            omega_lf: x[OMEGA],
            omega_rf: x[OMEGA + 1],
            omega_lr: x[OMEGA + 2],
            omega_rr: x[OMEGA + 3],
            kappa_lf: t.slip[0],
            kappa_rf: t.slip[1],
            kappa_lr: t.slip[2],
            kappa_rr: t.slip[3],
            alpha_lf: t.alpha[0],
            alpha_rf: t.alpha[1],
            alpha_lr: t.alpha[2],
            alpha_rr: t.alpha[3],
            f_x_lf: t.f_x[0],
            f_x_rf: t.f_x[1],
            f_x_lr: t.f_x[2],
            f_x_rr: t.f_x[3],
            f_y_lf: t.f_y[0],
            f_y_rf: t.f_y[1],
            f_y_lr: t.f_y[2],
            f_y_rr: t.f_y[3],
            f_z_lf: t.f_z[0],
            f_z_rf: t.f_z[1],
            f_z_lr: t.f_z[2],
            f_z_rr: t.f_z[3],
        }
    }
}

impl Model for MultiBody {
    const NAME: &'static str = "commonroad_mb";
    const ROLE: Role = Role::Plant;
    const TIMING: StepTiming = StepTiming::Continuous;
    const SUMMARY: &'static str =
        "CommonRoad multi-body model (29 states, Pacejka combined slip) with per-wheel brake torques";
    type Params = Params;
    type Calculated = Calculated;
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        let v = p.vehicle;
        if v.m_s + v.m_uf + v.m_ur > v.m * (1.0 + 1e-9) {
            return Err(ComponentError::new(format!(
                "m_s + m_uf + m_ur = {} kg is more than m = {} kg",
                v.m_s + v.m_uf + v.m_ur,
                v.m
            )));
        }
        let state = initial_state(
            &v,
            p.x_0,
            p.y_0,
            p.delta_0,
            p.v_0,
            p.psi_0,
            p.yaw_rate_0,
            p.beta_0,
        );
        Ok(MultiBody {
            vehicle: v,
            steering: p.steering,
            substeps: p.substeps,
            state,
        })
    }

    fn calculated(&self) -> Calculated {
        let v = &self.vehicle;
        Calculated {
            f_z0_front: (v.m_s * G * v.b / (v.a + v.b) + v.m_uf * G) / 2.0,
            f_z0_rear: (v.m_s * G * v.a / (v.a + v.b) + v.m_ur * G) / 2.0,
        }
    }

    fn initialize(&mut self, _t0: f64, u: Inputs) -> Result<Option<Outputs>, ComponentError> {
        let input = self.input(&u)?;
        self.hold_steering(&u);
        Ok(Some(self.outputs(&input)))
    }

    fn step(&mut self, t: f64, h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        let input = self.input(&u)?;
        self.hold_steering(&u);
        let vehicle = &self.vehicle;
        let next = rk4(&self.state, h, self.substeps, |x| {
            derivative(vehicle, x, &input).0
        });
        if let Some(i) = next.iter().position(|x| !x.is_finite()) {
            return Err(ComponentError::new(format!(
                "the MB state {i} is not finite after the step from t = {t} s (v_x = {} m/s, \
                 yaw rate = {} rad/s): a wheel moving backwards or a step too long for the \
                 stiff suspension; try more substeps",
                self.state[VX], self.state[YAW_RATE]
            )));
        }
        self.state = next;
        Ok(self.outputs(&input))
    }
}

#[cfg(test)]
mod tests;
