//! HW5's engine, automatic gearbox and brakes as an actuator: throttle and brake pressure
//! in, torques at the wheels out, for a plant that takes wheel torques (the CommonRoad
//! single track with `drive_input = "torque"`).
//!
//! `T_drive = T_e(θ, n_e)·i_g·i_0·η` with `n_e = max(idle, ω·i_g·i_0)` from the driven
//! wheels' speed `ω`, and `T_brake = K_brake·P_b`: the same engine, shift schedule and
//! brakes as [`crate::longitudinal`], without its body. The gear is chosen at `t_k` from
//! that instant's throttle and wheel speed and held over the step.

use cosim::typed::{params, ports, Model};
use cosim::{ComponentError, Kind, Role, StepTiming};

use crate::longitudinal::{BRAKE_PRESSURE_MAX, THROTTLE_MAX};
use crate::powertrain::{Powertrain, ShiftSchedule};

pub const KIND: Kind = cosim::typed::kind::<Drivetrain>();

cosim::parameters! {
    pub struct Params {
        powertrain: Powertrain = params::group(),
        shifts: ShiftSchedule = ShiftSchedule::parameters(),
        k_brake: f64 = params::real(
            "K_brake",
            "N*m/Pa",
            "brake torque per brake pressure, all wheels",
        )
        .range(0.0, 0.1)
        .positive(),
        start_speed: f64 = params::real(
            "start_wheel_speed",
            "rad/s",
            "driven wheels' speed that picks the start gear (the plant's at t_0)",
        )
        .range(0.0, 1000.0)
        .default(0.0)
        .non_negative(),
    }
}

cosim::ports! {
    #[derive(Debug, Clone, Copy)]
    pub struct Inputs {
        throttle: f64 = ports::input("throttle", "%", "throttle angle, clamped to [0, 100]")
            .range(-1000.0, 1000.0)
            .default(0.0),
        p_b: f64 = ports::input("P_b", "Pa", "brake pressure, clamped to [0, 20 MPa]")
            .range(-1e9, 1e9)
            .default(0.0),
        omega: f64 = ports::input("omega", "rad/s", "speed of the driven wheels")
            .range(-1000.0, 1000.0),
    }
}

cosim::ports! {
    #[derive(Debug)]
    pub struct Outputs {
        t_drive: f64 = ports::output("T_drive", "N*m", "drive torque at the wheels, T_e i_g i_0 eta"),
        t_brake: f64 = ports::output("T_brake", "N*m", "brake torque at the wheels, K_brake P_b"),
        gear: f64 = ports::output("gear", "1", "engaged gear (1 = lowest)"),
        n_e: f64 = ports::output("n_e", "rad/s", "engine speed"),
        t_e: f64 = ports::output("T_e", "N*m", "engine torque"),
    }
}

pub struct Drivetrain {
    powertrain: Powertrain,
    shifts: ShiftSchedule,
    k_brake: f64,
    gear: usize,
    last_shift: Option<f64>,
}

fn finite(name: &str, x: f64) -> Result<f64, ComponentError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ComponentError::new(format!("input '{name}' is {x}")))
    }
}

impl Drivetrain {
    fn outputs(&self, u: &Inputs) -> Result<Outputs, ComponentError> {
        let throttle = finite("throttle", u.throttle)?.clamp(0.0, THROTTLE_MAX);
        let p_b = finite("P_b", u.p_b)?.clamp(0.0, BRAKE_PRESSURE_MAX);
        let omega = finite("omega", u.omega)?.max(0.0);
        let pt = &self.powertrain;
        let n_e = pt.engine_speed(omega, self.gear);
        let t_e = pt.engine_torque(throttle, n_e);
        Ok(Outputs {
            t_drive: t_e * pt.torque_ratio(self.gear),
            t_brake: self.k_brake * p_b,
            gear: self.gear as f64,
            n_e,
            t_e,
        })
    }
}

impl Model for Drivetrain {
    const NAME: &'static str = "drivetrain";
    const ROLE: Role = Role::Plant;
    const TIMING: StepTiming = StepTiming::Discrete;
    const SUMMARY: &'static str =
        "HW5 engine map, 6-speed automatic and brakes as wheel torques (throttle, P_b in)";
    type Params = Params;
    type Calculated = ();
    type Inputs = Inputs;
    type Outputs = Outputs;

    fn new(p: Params) -> Result<Self, ComponentError> {
        let gear = p.shifts.start_gear(&p.powertrain, p.start_speed);
        Ok(Drivetrain {
            powertrain: p.powertrain,
            shifts: p.shifts,
            k_brake: p.k_brake,
            gear,
            last_shift: None,
        })
    }

    fn calculated(&self) {}

    fn initialize(&mut self, _t0: f64, u: Inputs) -> Result<Option<Outputs>, ComponentError> {
        self.outputs(&u).map(Some)
    }

    fn step(&mut self, t: f64, _h: f64, u: Inputs) -> Result<Outputs, ComponentError> {
        let throttle = finite("throttle", u.throttle)?.clamp(0.0, THROTTLE_MAX);
        let omega = finite("omega", u.omega)?.max(0.0);
        let pt = &self.powertrain;
        let n_e = pt.engine_speed(omega, self.gear);
        let gear = self
            .shifts
            .next_gear(self.gear, pt.gears(), n_e, throttle, t, self.last_shift);
        if gear != self.gear {
            self.gear = gear;
            self.last_shift = Some(t);
        }
        self.outputs(&u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::fixtures;
    use cosim::typed::ParameterSet;

    fn drivetrain(start_speed: f64) -> Drivetrain {
        let mut p = fixtures::hw5();
        p.set("K_brake", cosim::Value::Real(9.6e-4));
        p.set("start_wheel_speed", cosim::Value::Real(start_speed));
        Drivetrain::new(Params::from_parameters(&p).unwrap()).unwrap()
    }

    #[test]
    fn torques_are_the_longitudinal_models() {
        let mut d = drivetrain(50.0);
        let u = Inputs {
            throttle: 40.0,
            p_b: 2e6,
            omega: 50.0,
        };
        let out = d.step(0.0, 1e-3, u).unwrap();
        let pt = &d.powertrain;
        let n_e = pt.engine_speed(50.0, d.gear);
        let t_e = pt.engine_torque(40.0, n_e);
        assert_eq!(out.t_drive, t_e * pt.torque_ratio(d.gear));
        assert_eq!(out.t_brake, 9.6e-4 * 2e6);
        assert!(out.t_drive > 0.0);
    }

    #[test]
    fn shifts_up_as_the_wheels_speed_up_and_refuses_nan() {
        let mut d = drivetrain(0.0);
        assert_eq!(d.gear, 1);
        let mut t = 0.0;
        for k in 0..20_000 {
            let omega = k as f64 * 0.01;
            d.step(
                t,
                1e-3,
                Inputs {
                    throttle: 50.0,
                    p_b: 0.0,
                    omega,
                },
            )
            .unwrap();
            t += 1e-3;
        }
        assert!(d.gear >= 4, "gear {}", d.gear);
        let e = d
            .step(
                t,
                1e-3,
                Inputs {
                    throttle: f64::NAN,
                    p_b: 0.0,
                    omega: 1.0,
                },
            )
            .unwrap_err();
        assert!(e.message.contains("'throttle' is NaN"), "{e:?}");
    }
}
